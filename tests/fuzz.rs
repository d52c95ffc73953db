//! A seeded mutation fuzzer over the library's reader entry points (issue 15
//! item 6), in process (no process per case): PLY (ascii, binary, mesh,
//! range_grid), EXR, LAS/LAZ (1.2, 1.4 with an EVLR, layered LAZ), and the depth
//! images (16-bit PNG, PGM, TIFF, `.npy`).
//!
//! Each case takes a valid seed file, applies one to four mutations (bit flips,
//! byte overwrites, truncation, cut or repeated ranges, header counts and lengths
//! replaced by hostile numbers, PLY properties retyped, NaN/inf written over
//! samples, degenerate point sets), and reads it with
//! `read_views_from_bytes`; a view that reads is also run through every stage
//! (`stages::process_view`), which exercises the triangulation on degenerate
//! sets. Every case must end in `Ok` or a clean one-line error naming the input:
//! a panic fails the test, and the counting allocator (`tests/common/alloc.rs`)
//! refuses any single allocation over 256 MiB, which aborts the test binary.
//! Before each case its bytes are written to `target/fuzz-last-case.bin`, so the
//! input of an abort is kept.
//!
//! * `cargo test --test fuzz`: a fixed budget, [`CASES`] cases per format from
//!   fixed seeds (deterministic), plus every file in `tests/regressions/`.
//! * Long mode: `LACUNA_FUZZ_SECONDS=3600 cargo test --release --test fuzz --
//!   --ignored --nocapture` (`LACUNA_FUZZ_SEED` picks the first seed; default
//!   1; `LACUNA_FUZZ_FORMATS=las,laz` only the formats whose names start so).
//!   It prints the cases and outcomes per format every 5 minutes and at the end.

#[path = "common/alloc.rs"]
mod alloc;
mod common;

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use lacuna::config::Config;
use lacuna::io::{ReadParams, read_views_from_bytes};

#[global_allocator]
static ALLOC: alloc::Counting = alloc::Counting;

/// Cases per format in `cargo test`.
const CASES: u64 = 2000;

/// SplitMix64: small, seeded, deterministic.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that break parsers: zero, one, signs, powers of two at type limits.
const HOSTILE: [u64; 14] = [
    0,
    1,
    2,
    3,
    0x7f,
    0xff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    1 << 32,
    1 << 40,
    0x7fff_ffff_ffff_ffff,
    u64::MAX,
];

const HOSTILE_TEXT: [&str; 12] = [
    "0",
    "1",
    "-1",
    "2",
    "65536",
    "2147483648",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999999",
    "1e308",
    "nan",
    "-inf",
];

/// One seed format of the fuzzer.
struct Seed {
    format: &'static str,
    bytes: Vec<u8>,
    /// Text header (PLY, PGM): numbers in it are replaced, properties retyped.
    text_header: bool,
    /// PNG: chunk CRCs recomputed after mutating, so the mutations reach the
    /// header checks instead of stopping at the CRC.
    fix_png_crc: bool,
}

/// CRC-32 (IEEE) of PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// Recomputes the CRC of every whole chunk of a PNG.
fn fix_png_crcs(b: &mut [u8]) {
    let mut at = 8;
    while at + 12 <= b.len() {
        let len = u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e + 4 <= b.len()) else {
            return;
        };
        let crc = crc32(&b[at + 4..end]);
        b[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}

fn grid_points(n: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Vec<[f32; 3]> {
    (0..n * n).map(|i| f(i % n, i / n)).collect()
}

fn ply_mesh() -> Vec<u8> {
    let n = 6;
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        n * n,
        (n - 1) * (n - 1)
    );
    for v in 0..n {
        for u in 0..n {
            s += &format!("{} {} {}\n", u as f32 * 0.1, v as f32 * 0.1, 2.0);
        }
    }
    for v in 0..n - 1 {
        for u in 0..n - 1 {
            let i = v * n + u;
            s += &format!("4 {} {} {} {}\n", i, i + 1, i + n + 1, i + n);
        }
    }
    s.into_bytes()
}

fn ply_range_grid() -> Vec<u8> {
    let (w, h) = (5, 4);
    let mut s = format!(
        "ply\nformat ascii 1.0\nobj_info num_cols {w}\nobj_info num_rows {h}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement range_grid {}\nproperty list uchar int vertex_indices\nend_header\n",
        w * h - 2,
        w * h
    );
    for i in 0..w * h - 2 {
        s += &format!("{} {} 1.5\n", (i % w) as f32 * 0.01, (i / w) as f32 * 0.01);
    }
    for i in 0..w * h {
        s += &if i < w * h - 2 {
            format!("1 {i}\n")
        } else {
            "0\n".into()
        };
    }
    s.into_bytes()
}

fn depth_samples(w: u32, h: u32) -> Vec<u16> {
    (0..w * h)
        .map(|i| {
            if i % 7 == 3 {
                0
            } else {
                1000 + (i % w) as u16 * 10 + (i / w) as u16
            }
        })
        .collect()
}

fn seeds() -> Vec<Seed> {
    let (w, h) = (12u32, 9u32);
    let depth = depth_samples(w, h);
    let metres: Vec<f32> = depth.iter().map(|&d| f32::from(d) / 1000.0).collect();
    let plane = grid_points(10, |u, v| [u as f32 * 0.01, v as f32 * 0.01, 2.0]);
    let collinear = grid_points(6, |u, v| {
        let t = (u + 6 * v) as f32;
        [t, 2.0 * t, 3.0]
    });
    let same = vec![[1.0f32, 1.0, 1.0]; 9];
    let text = |format, bytes: Vec<u8>| Seed {
        format,
        bytes,
        text_header: true,
        fix_png_crc: false,
    };
    let binary = |format, bytes: Vec<u8>| Seed {
        format,
        bytes,
        text_header: false,
        fix_png_crc: false,
    };
    let mut pgm = format!("P5\n{w} {h}\n65535\n").into_bytes();
    pgm.extend(depth.iter().flat_map(|d| d.to_be_bytes()));
    let plain: Vec<String> = depth.iter().map(u16::to_string).collect();
    let pgm_plain = format!("P2\n{w} {h}\n65535\n{}\n", plain.join(" ")).into_bytes();
    let npy_data: Vec<u8> = depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    vec![
        text("ply-ascii", common::plane_ply(12, 0.03).into_bytes()),
        text(
            "ply-binary",
            lacuna::synth::encode_points_ply(&plane, "fuzz"),
        ),
        text(
            "ply-degenerate",
            [
                lacuna::synth::encode_points_ply(&collinear, "collinear"),
                lacuna::synth::encode_points_ply(&same, "same"),
            ]
            .concat(),
        ),
        text("ply-mesh", ply_mesh()),
        text("ply-range-grid", ply_range_grid()),
        binary(
            "exr",
            lacuna::synth::encode_exr(w, h, &metres).expect("an EXR"),
        ),
        binary("las", common::lasfile::bytes(false)),
        binary("laz", common::lasfile::bytes(true)),
        binary("las-1.4-evlr", common::lasfile::bytes14(false, true)),
        binary("laz-1.4-layered", common::lasfile::bytes14(true, true)),
        binary("png", common::images::png16(w, h, &depth)),
        Seed {
            format: "png-crc-fixed",
            bytes: common::images::png16(w, h, &depth),
            text_header: false,
            fix_png_crc: true,
        },
        text("pgm", pgm),
        text("pgm-plain", pgm_plain),
        binary(
            "tiff",
            common::images::tiff::<tiff::encoder::colortype::Gray16>(w, h, &depth),
        ),
        binary(
            "npy",
            common::images::npy("<u2", false, &format!("({h}, {w})"), &npy_data),
        ),
    ]
}

/// Replaces one number token in the text header (the part before `end_header`
/// or the first 64 bytes), or retypes a PLY property.
fn mutate_text_header(b: &mut Vec<u8>, rng: &mut Rng) {
    let end = b
        .windows(10)
        .position(|w| w == b"end_header")
        .unwrap_or(b.len().min(64));
    let head = String::from_utf8_lossy(&b[..end]).into_owned();
    if rng.below(3) == 0 && head.contains("property ") {
        let types = [
            "char",
            "uchar",
            "short",
            "int",
            "uint",
            "float",
            "double",
            "list uchar int",
        ];
        let lines: Vec<&str> = head.split('\n').collect();
        let props: Vec<usize> = (0..lines.len())
            .filter(|&i| lines[i].starts_with("property "))
            .collect();
        // an earlier mutation of this case may have cut every property line
        if props.is_empty() {
            return;
        }
        let i = *rng.pick(&props);
        let name = lines[i].rsplit(' ').next().unwrap_or("x");
        let mut new: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        new[i] = format!("property {} {name}", rng.pick(&types));
        let mut out = new.join("\n").into_bytes();
        out.extend_from_slice(&b[end..]);
        *b = out;
        return;
    }
    let numbers: Vec<(usize, usize)> = {
        let bytes = &b[..end];
        let mut v = Vec::new();
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i].is_ascii_digit() {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                    i += 1;
                }
                v.push((start, i));
            } else {
                i += 1;
            }
        }
        v
    };
    if numbers.is_empty() {
        return;
    }
    let (s, e) = *rng.pick(&numbers);
    let mut out = b[..s].to_vec();
    out.extend_from_slice(rng.pick(&HOSTILE_TEXT).as_bytes());
    out.extend_from_slice(&b[e..]);
    *b = out;
}

/// One random mutation.
fn mutate(seed: &Seed, b: &mut Vec<u8>, rng: &mut Rng) {
    if b.is_empty() {
        b.push(rng.next() as u8);
        return;
    }
    let len = b.len();
    match rng.below(if seed.text_header { 9 } else { 8 }) {
        0 => {
            let i = rng.below(len);
            b[i] ^= 1 << rng.below(8);
        }
        1 => {
            let i = rng.below(len);
            b[i] = rng.next() as u8;
        }
        2 => b.truncate(rng.below(len)),
        3 => {
            // cut a range
            let i = rng.below(len);
            let n = rng.below((len - i).min(64)) + 1;
            b.drain(i..(i + n).min(len));
        }
        4 => {
            // repeat a range
            let i = rng.below(len);
            let n = rng.below((len - i).min(256)) + 1;
            let piece = b[i..(i + n).min(len)].to_vec();
            let at = rng.below(len);
            b.splice(at..at, piece);
        }
        5 | 6 => {
            // a hostile 2, 4 or 8-byte number (a count, a length, an offset),
            // little or big endian; near the start more often (the headers)
            let width = *rng.pick(&[2usize, 4, 8]);
            if len < width {
                return;
            }
            let span = if rng.below(2) == 0 { len.min(400) } else { len };
            let i = rng.below(span.saturating_sub(width) + 1);
            let v = *rng.pick(&HOSTILE);
            let le = v.to_le_bytes();
            let be = v.to_be_bytes();
            let bytes = if rng.below(2) == 0 {
                &le[..width]
            } else {
                &be[8 - width..]
            };
            b[i..i + width].copy_from_slice(bytes);
        }
        7 => {
            // NaN or infinity over a sample (aligned to 4 bytes)
            let v: [u8; 4] = *rng.pick(&[
                f32::NAN.to_le_bytes(),
                f32::INFINITY.to_le_bytes(),
                f32::NEG_INFINITY.to_le_bytes(),
                1e38f32.to_le_bytes(),
                f32::MIN_POSITIVE.to_le_bytes(),
            ]);
            if len >= 4 {
                let i = rng.below(len / 4) * 4;
                b[i..i + 4].copy_from_slice(&v);
            }
        }
        _ => mutate_text_header(b, rng),
    }
}

/// What a case ended in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    /// Read, and processed by every stage.
    Processed,
    /// Read; the triangulation refused the view with a clean error.
    Refused,
    /// A clean one-line read error.
    Error,
}

fn last_case_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-last-case.bin")
}

/// Runs one input; panics (failing the test) unless it ends cleanly.
fn run_case(name: &str, bytes: Vec<u8>, keep: bool) -> Outcome {
    if keep {
        let _ = std::fs::write(last_case_path(), &bytes);
    }
    let config = Config::default();
    let result = catch_unwind(AssertUnwindSafe(|| {
        match read_views_from_bytes(name, bytes, &ReadParams::default()) {
            Err(e) => {
                let line = e.to_string();
                assert!(
                    line.starts_with(name) && !line.contains('\n'),
                    "not one line naming the input: {line:?}"
                );
                Outcome::Error
            }
            Ok(views) => {
                let mut outcome = Outcome::Processed;
                for v in views.into_iter().filter(|v| v.points.len() <= 20_000) {
                    match lacuna::stages::process_view(v, &config) {
                        Ok(_) => {}
                        Err(e) => {
                            assert!(!e.to_string().contains('\n'), "{e}");
                            outcome = Outcome::Refused;
                        }
                    }
                }
                outcome
            }
        }
    }));
    match result {
        Ok(outcome) => outcome,
        Err(p) => {
            let _ = std::fs::write(last_case_path(), b"");
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{name}: panicked: {msg} (input kept in target/fuzz-last-case.bin)")
        }
    }
}

/// Fuzzes every format (or those whose name starts with one of `only`) for
/// `cases` cases each (or until `deadline`, printing the table every
/// [`PROGRESS`] meanwhile, so that an abort keeps the counts so far), from seed
/// `first`; returns the outcomes per format.
fn fuzz(
    first: u64,
    cases: u64,
    deadline: Option<Instant>,
    only: &[String],
) -> BTreeMap<&'static str, BTreeMap<Outcome, u64>> {
    let mut seeds = seeds();
    if !only.is_empty() {
        seeds.retain(|s| only.iter().any(|o| s.format.starts_with(o.as_str())));
        assert!(!seeds.is_empty(), "no seed format starts with {only:?}");
    }
    let t0 = Instant::now();
    let mut printed = t0;
    let mut table: BTreeMap<&'static str, BTreeMap<Outcome, u64>> = BTreeMap::new();
    // Every seed reads cleanly as it is.
    for s in &seeds {
        let o = run_case(s.format, s.bytes.clone(), false);
        assert_ne!(o, Outcome::Error, "the {} seed does not read", s.format);
    }
    let mut case = 0;
    while case < cases && deadline.is_none_or(|d| Instant::now() < d) {
        for (k, s) in seeds.iter().enumerate() {
            let mut rng = Rng(first.wrapping_mul(1_000_003) ^ (case << 8) ^ k as u64);
            let mut b = s.bytes.clone();
            for _ in 0..=rng.below(4) {
                mutate(s, &mut b, &mut rng);
            }
            if s.fix_png_crc {
                fix_png_crcs(&mut b);
            }
            let (outcome, usage) = alloc::measure(|| run_case(s.format, b, deadline.is_some()));
            assert!(usage.peak < alloc::CAP, "{}: peak {}", s.format, usage.peak);
            *table
                .entry(s.format)
                .or_default()
                .entry(outcome)
                .or_default() += 1;
        }
        case += 1;
        if deadline.is_some() && printed.elapsed() >= PROGRESS {
            print(&table, t0.elapsed().as_secs_f64());
            printed = Instant::now();
        }
    }
    table
}

/// How often the long mode prints its table.
const PROGRESS: Duration = Duration::from_secs(300);

fn print(table: &BTreeMap<&'static str, BTreeMap<Outcome, u64>>, seconds: f64) {
    println!(
        "| format | cases | read and processed | refused by triangulation | clean read error |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for (format, outcomes) in table {
        let n = |o| outcomes.get(&o).copied().unwrap_or(0);
        let total: u64 = outcomes.values().sum();
        println!(
            "| {format} | {total} | {} | {} | {} |",
            n(Outcome::Processed),
            n(Outcome::Refused),
            n(Outcome::Error)
        );
    }
    println!(
        "{seconds:.1} s, no panic, no allocation over {} MiB",
        alloc::CAP >> 20
    );
}

#[test]
fn fixed_budget_every_case_ends_cleanly() {
    let t0 = Instant::now();
    let table = fuzz(1, CASES, None, &[]);
    for (format, outcomes) in &table {
        assert_eq!(outcomes.values().sum::<u64>(), CASES, "{format}");
        // the mutations reach past the first check: some cases still read
        assert!(
            outcomes.len() >= 2 || format.starts_with("pgm"),
            "{format}: {outcomes:?}"
        );
    }
    print(&table, t0.elapsed().as_secs_f64());
}

/// The minimized crashers of earlier runs (and of issue 15's forged files) in
/// `tests/regressions/`: each ends in `Ok` or a clean error.
#[test]
fn regression_files_end_cleanly() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/regressions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("tests/regressions") {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            continue;
        }
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let (_, usage) = alloc::measure(|| run_case(&name, std::fs::read(&p).unwrap(), false));
        assert!(usage.peak < 100 << 20, "{name}: peak {}", usage.peak);
        n += 1;
    }
    assert!(n >= 5, "only {n} regression files");
}

/// Long mode: `LACUNA_FUZZ_SECONDS` (default 600) of cases from seed
/// `LACUNA_FUZZ_SEED` (default 1), over the formats whose names start with one
/// of the comma-separated `LACUNA_FUZZ_FORMATS` (default: all).
#[test]
#[ignore]
fn long_mode() {
    let seconds: u64 = std::env::var("LACUNA_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600);
    let first: u64 = std::env::var("LACUNA_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let only: Vec<String> = std::env::var("LACUNA_FUZZ_FORMATS")
        .map(|s| s.split(',').map(str::to_string).collect())
        .unwrap_or_default();
    let t0 = Instant::now();
    let table = fuzz(
        first,
        u64::MAX,
        Some(t0 + Duration::from_secs(seconds)),
        &only,
    );
    print(&table, t0.elapsed().as_secs_f64());
}
