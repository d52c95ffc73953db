//! LAS/LAZ files for the tests, written with the `las` crate: a few points with
//! two point source ids, LAS 1.2 (point format 0) or LAS 1.4 (point format 6,
//! whose LAZ is layered, like COPC), with an optional EVLR; and the byte offsets
//! of the header fields the hostile-file tests forge.

use std::io::Cursor;

/// `(point, source id)` of the fixtures: ids 7 and 1 interleaved.
pub fn points() -> Vec<([f64; 3], u16)> {
    (0..7)
        .map(|i| {
            let f = i as f64;
            (
                [500_000.25 + f, 4_000_000.5 + f * f, 12.125 + 0.5 * f],
                if i % 2 == 0 { 7 } else { 1 },
            )
        })
        .collect()
}

/// A LAS 1.2 file (point format 0), LAZ when `compressed`.
pub fn bytes(compressed: bool) -> Vec<u8> {
    write((1, 2), 0, compressed, false)
}

/// A LAS 1.4 file (point format 6; layered LAZ when `compressed`), with one EVLR
/// of 16 bytes when `evlr`.
pub fn bytes14(compressed: bool, evlr: bool) -> Vec<u8> {
    write((1, 4), 6, compressed, evlr)
}

fn write(version: (u8, u8), format: u8, compressed: bool, evlr: bool) -> Vec<u8> {
    let mut builder = las::Builder::from(version);
    builder.point_format = las::point::Format::new(format).expect("a point format");
    builder.point_format.is_compressed = compressed;
    let t = |offset| las::Transform {
        scale: 0.001,
        offset,
    };
    builder.transforms = las::Vector {
        x: t(500_000.0),
        y: t(4_000_000.0),
        z: t(0.0),
    };
    if evlr {
        builder.evlrs.push(las::Vlr {
            user_id: "lacuna-test".into(),
            record_id: 1,
            description: "an extended record".into(),
            data: vec![7; 16],
        });
    }
    let header = builder.into_header().expect("a header");
    let mut w = las::Writer::new(Cursor::new(Vec::new()), header).expect("a writer");
    for (p, source) in points() {
        let point = las::Point {
            x: p[0],
            y: p[1],
            z: p[2],
            point_source_id: source,
            gps_time: (format >= 6).then_some(1.0),
            ..Default::default()
        };
        w.write_point(point).expect("a point");
    }
    w.into_inner().expect("the file").into_inner()
}

/// Byte offsets of LAS header fields (all versions unless noted).
pub mod at {
    /// `header size`, u16.
    pub const HEADER_SIZE: usize = 94;
    /// `offset to point data`, u32.
    pub const POINT_DATA: usize = 96;
    /// `number of VLRs`, u32.
    pub const VLR_COUNT: usize = 100;
    /// `point data record length`, u16.
    pub const RECORD_LENGTH: usize = 105;
    /// legacy `number of point records`, u32.
    pub const POINT_COUNT: usize = 107;
    /// LAS 1.4: `start of first EVLR`, u64.
    pub const EVLR_START: usize = 235;
    /// LAS 1.4: `number of EVLRs`, u32.
    pub const EVLR_COUNT: usize = 243;
    /// LAS 1.4: `number of point records`, u64.
    pub const POINT_COUNT_14: usize = 247;
}

/// Little-endian field accessors over file bytes.
pub fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

/// The u32 at `at`.
pub fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

/// The u64 at `at`.
pub fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// Overwrites the bytes at `at`.
pub fn put(b: &mut [u8], at: usize, value: &[u8]) {
    b[at..at + value.len()].copy_from_slice(value);
}

/// The offset of the first VLR (the header's end).
pub fn first_vlr(b: &[u8]) -> usize {
    usize::from(u16_at(b, at::HEADER_SIZE))
}

/// The offset of the laszip VLR's body.
pub fn laszip_vlr_body(b: &[u8]) -> usize {
    let mut at = first_vlr(b);
    for _ in 0..u32_at(b, at::VLR_COUNT) {
        let len = usize::from(u16_at(b, at + 20));
        if b[at + 2..at + 18].starts_with(b"laszip encoded") {
            return at + 54;
        }
        at += 54 + len;
    }
    panic!("no laszip VLR")
}
