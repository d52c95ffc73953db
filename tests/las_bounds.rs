//! Hostile LAS/LAZ headers (issue 15 item 1): every forged length, count and
//! offset of the header, the VLRs, the EVLRs and the LAZ items and chunks is
//! refused with a one-line error naming the field, before the `las` crate
//! allocates what it announces. A counting allocator refuses any single
//! allocation over 256 MiB (the test binary would abort), and each case's peak
//! memory is checked.

#[path = "common/alloc.rs"]
mod alloc;
mod common;

use common::lasfile::{self, at, put, u32_at, u64_at};
use lacuna::io::{ReadParams, read_views_from_bytes};

#[global_allocator]
static ALLOC: alloc::Counting = alloc::Counting;

/// Peak memory a forged file may cost.
const PEAK: usize = 100 << 20;

fn le64(v: u64) -> [u8; 8] {
    v.to_le_bytes()
}

fn le32(v: u32) -> [u8; 4] {
    v.to_le_bytes()
}

/// The forged cases: name, bytes, what the error must say.
fn cases() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let mut out = Vec::new();
    let mut case = |name, base: Vec<u8>, forge: &dyn Fn(&mut Vec<u8>), want| {
        let mut b = base;
        forge(&mut b);
        out.push((name, b, want));
    };
    let evlr = |b: &[u8]| u64_at(b, at::EVLR_START) as usize;
    for (name, len) in [
        ("EVLR length 2 GiB", 2u64 << 30),
        ("EVLR length 16 GiB", 16 << 30),
        ("EVLR length 7e18", 7_000_000_000_000_000_000),
    ] {
        case(
            name,
            lasfile::bytes14(false, true),
            &|b| {
                let e = evlr(b);
                put(b, e + 20, &le64(len))
            },
            "EVLR 0 length of",
        );
        case(
            name,
            lasfile::bytes14(true, true),
            &|b| {
                let e = evlr(b);
                put(b, e + 20, &le64(len))
            },
            "EVLR 0 length of",
        );
    }
    case(
        "EVLR start past the end",
        lasfile::bytes14(false, true),
        &|b| put(b, at::EVLR_START, &le64(1 << 40)),
        "start of first EVLR",
    );
    case(
        "EVLR count 4e9",
        lasfile::bytes14(false, true),
        &|b| put(b, at::EVLR_COUNT, &le32(u32::MAX)),
        "number of EVLRs of 4294967295 exceeds the file",
    );
    case(
        "VLR count 4e9",
        lasfile::bytes(false),
        &|b| put(b, at::VLR_COUNT, &le32(u32::MAX)),
        "number of VLRs of 4294967295 exceeds the file",
    );
    case(
        "VLR length 65535",
        lasfile::bytes(true),
        &|b| {
            let first = lasfile::first_vlr(b);
            put(b, first + 20, &65535u16.to_le_bytes());
        },
        "VLR 0 length of 65535 exceeds the file",
    );
    case(
        "65,536 points x 65,535 bytes",
        lasfile::bytes(false),
        &|b| {
            put(b, at::POINT_COUNT, &le32(65_536));
            put(b, at::RECORD_LENGTH, &65_535u16.to_le_bytes());
        },
        "point count x record length of 65536 x 65535",
    );
    case(
        "LAS 1.4 point count 2^63",
        lasfile::bytes14(false, false),
        &|b| {
            put(b, at::POINT_COUNT, &le32(0));
            put(b, at::POINT_COUNT_14, &le64(1 << 63));
        },
        "point count x record length",
    );
    case(
        "offset to point data past the end",
        lasfile::bytes(false),
        &|b| put(b, at::POINT_DATA, &le32(u32::MAX)),
        "offset to point data of 4294967295 exceeds the file",
    );
    case(
        "header size 65535",
        lasfile::bytes(false),
        &|b| put(b, at::HEADER_SIZE, &65_535u16.to_le_bytes()),
        "header size of 65535 exceeds the file",
    );
    case(
        "LAZ chunk count 4e9",
        lasfile::bytes(true),
        &|b| {
            let data = u32_at(b, at::POINT_DATA) as usize;
            let table = u64_at(b, data) as usize;
            put(b, table + 4, &le32(u32::MAX));
        },
        "LAZ chunk table count of 4294967295 exceeds the file",
    );
    case(
        "LAZ item size",
        lasfile::bytes(true),
        &|b| {
            let body = lasfile::laszip_vlr_body(b);
            put(b, body + 34 + 2, &21u16.to_le_bytes());
        },
        "has size 21, expected 20",
    );
    case(
        "LAZ item count",
        lasfile::bytes(true),
        &|b| {
            let body = lasfile::laszip_vlr_body(b);
            put(b, body + 32, &60_000u16.to_le_bytes());
        },
        "laszip VLR item count of 60000 exceeds its record",
    );
    case(
        "LAZ record length",
        lasfile::bytes(true),
        &|b| put(b, at::RECORD_LENGTH, &65_535u16.to_le_bytes()),
        "do not match the point record length of 65535",
    );
    case(
        "layered LAZ layer size 2 GiB",
        lasfile::bytes14(true, false),
        &|b| {
            // chunk: offset of the chunk table (8), the first point raw (30),
            // the point count (4), then the nine layer sizes of Point14
            let data = u32_at(b, at::POINT_DATA) as usize;
            put(b, data + 8 + 30 + 4, &le32(0x7fff_ffff));
        },
        "LAZ chunk 0 layer sizes of",
    );
    case(
        "layered LAZ point-wise layer size 1 GiB",
        lasfile::bytes14(true, false),
        &|b| {
            // compressor 1 (point-wise): no chunk table offset, the layered
            // stream starts at the point data; the decoder is chosen by the
            // items' version (3), not by the compressor (found by tests/fuzz.rs)
            let body = lasfile::laszip_vlr_body(b);
            put(b, body, &1u16.to_le_bytes());
            let data = u32_at(b, at::POINT_DATA) as usize;
            put(b, data + 30 + 4, &le32(1 << 30));
        },
        "LAZ chunk 0 layer sizes of",
    );
    case(
        "layered LAZ second chunk layer size 1 GiB",
        lasfile::bytes14(true, false),
        &|b| {
            // chunks of one point: the decoder starts chunk 1 after the first
            // point, where the chunk table lies, whatever chunk 0's count says
            let body = lasfile::laszip_vlr_body(b);
            put(b, body + 12, &le32(1));
            let data = u32_at(b, at::POINT_DATA) as usize;
            let table = u64_at(b, data) as usize;
            b.resize(table + 80, 0);
            put(b, table + 30 + 4, &le32(1 << 30));
        },
        "LAZ chunk 1 layer sizes of",
    );
    case(
        "LAZ chunk table found at the end, count 4e9",
        lasfile::bytes(true),
        &|b| {
            // no offset at the start of the point data: the laz crate then takes
            // the chunk table's offset from the file's last 8 bytes
            let data = u32_at(b, at::POINT_DATA) as usize;
            let table = u64_at(b, data);
            put(b, data, &le64(0));
            put(b, table as usize + 4, &le32(u32::MAX));
            b.extend_from_slice(&le64(table));
        },
        "LAZ chunk table count of 4294967295 exceeds the file",
    );
    out
}

#[test]
fn forged_las_and_laz_are_refused_cheaply_naming_the_field() {
    for (name, bytes, want) in cases() {
        let size = bytes.len();
        let (result, usage) =
            alloc::measure(|| read_views_from_bytes("forged.las", bytes, &ReadParams::default()));
        let e = result.map(|_| ()).expect_err(name).to_string();
        assert!(
            e.starts_with("forged.las: LAS: ") && e.contains(want) && !e.contains('\n'),
            "{name}: {e}"
        );
        if want.contains("exceeds the file") || want.ends_with(" of") {
            assert!(
                e.ends_with(&format!("exceeds the file ({size} bytes)")),
                "{name}: {e}"
            );
        }
        assert!(usage.peak < PEAK, "{name}: peak {} bytes", usage.peak);
    }
}

#[test]
fn valid_las_and_laz_of_every_layout_still_read() {
    let want = lasfile::points().len();
    for (name, bytes) in [
        ("1.2", lasfile::bytes(false)),
        ("1.2 LAZ", lasfile::bytes(true)),
        ("1.4 EVLR", lasfile::bytes14(false, true)),
        ("1.4 layered LAZ EVLR", lasfile::bytes14(true, true)),
        ("1.4 layered LAZ", lasfile::bytes14(true, false)),
    ] {
        let layout = lacuna::io::check_las_layout(&bytes).expect(name);
        assert_eq!(layout.points, want as u64, "{name}");
        let views = read_views_from_bytes(name, bytes, &ReadParams::default()).expect(name);
        assert_eq!(views[0].points.len(), want, "{name}");
    }
    let real = std::fs::read(common::data("autzen_trim.laz")).expect("the sample");
    let (views, usage) = alloc::measure(|| {
        read_views_from_bytes("autzen_trim.laz", real, &ReadParams::default()).expect("autzen")
    });
    assert!(views[0].points.len() > 100_000, "{}", views[0].points.len());
    assert!(
        usage.largest <= 16 << 20,
        "largest allocation {}",
        usage.largest
    );
}

/// Long records: the points are decoded in batches of at most 16 MiB, so a
/// file with legitimately long records never asks for a batch of gigabytes.
#[test]
fn batches_of_long_records_stay_small() {
    assert_eq!(lacuna::io::las_batch_points(65_535), 256);
    assert_eq!(lacuna::io::las_batch_points(20), 65_536);
    assert_eq!(lacuna::io::las_batch_points(0), 65_536);
}

/// Writes the forged files into `tests/regressions/` (run by hand after
/// changing them: `cargo test --test las_bounds -- --ignored`); the fuzz
/// harness reads every file there.
#[test]
#[ignore]
fn write_regression_files() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (name, bytes, _)) in cases().into_iter().enumerate() {
        let slug: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect();
        std::fs::write(dir.join(format!("las-{i:02}-{slug}.las")), bytes).unwrap();
    }
}
