//! LAS/LAZ reader (crate `las` with LAZ support).
//!
//! One view per file ([`InputKind::Las`]), or with [`SplitBy::Source`] one view per
//! point source id, ordered by id and named `source-<id>`. Points carry the real
//! (scaled and offset) coordinates.
//!
//! Hostile files: the `las` and `laz` crates allocate what the file announces
//! before reading it (a VLR or EVLR body, the chunk table, a LAZ layer, a batch
//! of points). So before either crate sees the bytes, [`check_layout`] walks
//! the header, every VLR, every EVLR, the LAZ item list and the layered LAZ
//! chunks, and checks every length, count and offset against the file's size:
//! a forged one is refused with `LAS: <field> of <n> exceeds the file (<size>
//! bytes)`, and nothing larger than the file is ever allocated. Points are then
//! decoded in batches of at most [`BATCH_BYTES`], whatever the point count says.

use std::collections::BTreeMap;
use std::io::Cursor;

use ::las::{PointDataBuilder, Reader};

use super::{ReadError, ReadParams, Returns, SplitBy, one_line};
use crate::view::{InputKind, RangeView, ViewBuilder};

/// Upper bound of the bytes of one batch of decoded point records.
pub const BATCH_BYTES: u64 = 16 << 20;

/// Points decoded per batch, at most (fewer for long records).
pub const BATCH: u64 = 65_536;

/// Points per decoded batch for records of `record_length` bytes: `BATCH`, or
/// fewer so that a batch holds at most `BATCH_BYTES`.
pub fn batch_points(record_length: u64) -> u64 {
    (BATCH_BYTES / record_length.max(1)).clamp(1, BATCH)
}

/// Reads one LAS/LAZ file (already in memory) into its views.
pub(super) fn read(
    name: &str,
    bytes: Vec<u8>,
    params: &ReadParams,
) -> Result<Vec<RangeView>, ReadError> {
    let err = |message: String| ReadError::Las {
        path: name.to_string(),
        message,
    };
    let layout = check_layout(&bytes).map_err(err)?;
    // A LAZ decoder starts from the chunk table at the end of the point data: a
    // truncated file has lost it, and no point can be decoded.
    let cut = layout.compressed.then(|| table_past_end(&bytes)).flatten();
    let mut reader = guarded(|| Reader::new(Cursor::new(bytes))).map_err(|e| match cut {
        Some((table, size)) => err(format!(
            "point 0 of {}: the file ends at byte {size}, before the LAZ chunk table at byte {table} (truncated): {e}",
            layout.points
        )),
        None => err(e),
    })?;
    let total = reader.header().number_of_points();
    let batch_points = batch_points(layout.record_length);
    // Without --viewpoint the origin is only assumed (it is rarely where an
    // airborne scanner was): the report says so and distances from it are not used.
    let new_view = || {
        let mut b = ViewBuilder::new(InputKind::Las, params.viewpoint.unwrap_or([0.0; 3]));
        if params.viewpoint.is_none() {
            b.viewpoint_assumed();
        }
        b
    };
    let mut views: BTreeMap<u16, ViewBuilder> = BTreeMap::new();
    let mut batch = PointDataBuilder::new().for_header(reader.header()).build();
    let mut read = 0u64;
    while read < total {
        let n = guarded(|| reader.fill_points(batch_points, &mut batch))
            .map_err(|e| err(format!("point {read} of {total}: {e}")))?;
        if n == 0 {
            return Err(err(format!("file ends at point {read} of {total}")));
        }
        read += n;
        let xyz = batch.x().zip(batch.y()).zip(batch.z());
        let points = xyz.zip(batch.point_source_id()).zip(batch.return_number());
        for ((((x, y), z), source), number) in points {
            if params.returns == Returns::First && number > 1 {
                continue;
            }
            let key = match params.split_by {
                SplitBy::None => 0,
                SplitBy::Source => source,
            };
            views.entry(key).or_insert_with(new_view).push([x, y, z]);
        }
    }
    if views.is_empty() {
        views.insert(0, new_view());
    }
    views
        .into_iter()
        .map(|(id, mut b)| {
            if params.split_by == SplitBy::Source {
                b.name(format!("source-{id}"));
            }
            b.finish().map_err(|source| ReadError::View {
                path: name.to_string(),
                source,
            })
        })
        .collect()
}

/// Runs a call into the `las`/`laz` crates: their error, or a panic in them
/// (a file [`check_layout`] did not foresee), becomes a one-line message.
/// The LAZ chunk table's offset and the file size, when the table lies past the
/// end of the file.
fn table_past_end(bytes: &[u8]) -> Option<(u64, u64)> {
    let at = usize::try_from(u32::from_le_bytes(bytes.get(96..100)?.try_into().ok()?)).ok()?;
    let table = i64::from_le_bytes(bytes.get(at..at.checked_add(8)?)?.try_into().ok()?);
    let (table, size) = (u64::try_from(table).ok()?, bytes.len() as u64);
    (table.saturating_add(8) > size).then_some((table, size))
}

fn guarded<T>(f: impl FnOnce() -> ::las::Result<T>) -> Result<T, String> {
    match crate::isolate::catch("the LAS/LAZ decoder", f) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(one_line(e)),
        Err(panic) => Err(format!("the LAS/LAZ decoder failed: {}", panic.message)),
    }
}

/// What [`check_layout`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Point data record length, bytes.
    pub record_length: u64,
    /// Points announced by the header.
    pub points: u64,
    /// Whether the points are LAZ-compressed.
    pub compressed: bool,
    /// Number of VLRs.
    pub vlrs: u32,
    /// Number of EVLRs.
    pub evlrs: u32,
}

/// Little-endian reads that fail with "the file ends inside <what>".
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn get<const N: usize>(&self, at: u64, what: &str) -> Result<[u8; N], String> {
        usize::try_from(at)
            .ok()
            .and_then(|a| self.0.get(a..a.checked_add(N)?))
            .map(|b| b.try_into().unwrap_or([0; N]))
            .ok_or_else(|| {
                format!(
                    "the file ends inside the {what} at byte {at} ({} bytes)",
                    self.0.len()
                )
            })
    }
    fn u8(&self, at: u64, what: &str) -> Result<u8, String> {
        self.get::<1>(at, what).map(|b| b[0])
    }
    fn u16(&self, at: u64, what: &str) -> Result<u16, String> {
        self.get(at, what).map(u16::from_le_bytes)
    }
    fn u32(&self, at: u64, what: &str) -> Result<u32, String> {
        self.get(at, what).map(u32::from_le_bytes)
    }
    fn u64(&self, at: u64, what: &str) -> Result<u64, String> {
        self.get(at, what).map(u64::from_le_bytes)
    }
    fn len(&self) -> u64 {
        self.0.len() as u64
    }
    /// `field of n exceeds the file (size bytes)` unless `start + n <= len`.
    fn fits(&self, field: &str, start: u64, n: u64) -> Result<(), String> {
        match start.checked_add(n) {
            Some(end) if end <= self.len() => Ok(()),
            _ => Err(self.exceeds(field, n)),
        }
    }
    fn exceeds(&self, field: &str, n: impl std::fmt::Display) -> String {
        format!("{field} of {n} exceeds the file ({} bytes)", self.len())
    }
}

/// VLR header: reserved, user id (16), record id, length (u16), description (32).
const VLR_HEADER: u64 = 54;
/// EVLR header: as a VLR's, with a u64 length.
const EVLR_HEADER: u64 = 60;
/// The laszip VLR's record id (user id `laszip encoded`).
const LASZIP_RECORD_ID: u16 = 22204;

/// Checks every length, count and offset of the header, the VLRs, the EVLRs and
/// the LAZ items and chunks of a LAS/LAZ file against its size, without
/// allocating. The error is one line (without the `LAS:` prefix).
///
/// ```
/// // 227 bytes of LAS 1.2 header announcing one VLR of 60,000 bytes
/// let mut b = vec![0u8; 227];
/// b[..4].copy_from_slice(b"LASF");
/// b[24] = 1;
/// b[25] = 2;
/// b[94..96].copy_from_slice(&227u16.to_le_bytes());
/// b[96..100].copy_from_slice(&227u32.to_le_bytes());
/// b[100..104].copy_from_slice(&1u32.to_le_bytes());
/// b[105..107].copy_from_slice(&20u16.to_le_bytes());
/// b.extend_from_slice(&[0u8; 54]);
/// b[227 + 20..227 + 22].copy_from_slice(&60_000u16.to_le_bytes());
/// let e = lacuna::io::check_las_layout(&b).unwrap_err();
/// assert_eq!(e, "VLR 0 length of 60000 exceeds the file (281 bytes)");
/// ```
pub fn check_layout(bytes: &[u8]) -> Result<Layout, String> {
    let b = Bytes(bytes);
    let size = b.len();
    if size < 227 {
        return Err(format!(
            "the file holds {size} bytes, less than the 227 of a LAS header"
        ));
    }
    let (major, minor) = (b.u8(24, "header")?, b.u8(25, "header")?);
    if major != 1 || minor > 4 {
        return Err(format!("unsupported LAS version {major}.{minor}"));
    }
    let version_header: u64 = match minor {
        0..=2 => 227,
        3 => 235,
        _ => 375,
    };
    let header_size = u64::from(b.u16(94, "header")?);
    b.fits("header size", 0, header_size.max(version_header))?;
    let point_data = u64::from(b.u32(96, "header")?);
    b.fits("offset to point data", 0, point_data)?;
    let vlr_count = b.u32(100, "header")?;
    if u64::from(vlr_count) * VLR_HEADER > size {
        return Err(b.exceeds("number of VLRs", vlr_count));
    }
    let format = b.u8(104, "header")?;
    let compressed = format & 0xC0 != 0;
    let record_length = u64::from(b.u16(105, "header")?);
    let legacy_points = u64::from(b.u32(107, "header")?);
    let points = if minor >= 4 && legacy_points == 0 {
        b.u64(247, "header")?
    } else {
        legacy_points
    };

    // The VLRs follow the header; the las crate reads them one after another.
    let mut at = header_size.max(version_header);
    let mut laszip = None;
    for i in 0..vlr_count {
        b.fits(
            &format!("VLR {i} header at byte {at}, size"),
            at,
            VLR_HEADER,
        )
        .map_err(|_| {
            format!("VLR {i} of {vlr_count} starts past the end of the file ({size} bytes)")
        })?;
        let length = u64::from(b.u16(at + 20, "VLR header")?);
        b.fits(&format!("VLR {i} length"), at + VLR_HEADER, length)?;
        let user = &bytes[at as usize + 2..at as usize + 18];
        if user.starts_with(b"laszip encoded") && b.u16(at + 18, "VLR header")? == LASZIP_RECORD_ID
        {
            laszip = Some((at + VLR_HEADER, length));
        }
        at += VLR_HEADER + length;
    }

    if !compressed {
        let data = points.checked_mul(record_length).ok_or_else(|| {
            b.exceeds(
                "point count x record length",
                format!("{points} x {record_length}"),
            )
        })?;
        if data > size - point_data.min(size) {
            return Err(b.exceeds(
                "point count x record length",
                format!("{points} x {record_length} = {data}"),
            ));
        }
    }

    // EVLRs (LAS 1.4): start and count in the header, u64 lengths.
    let mut evlrs = 0;
    if minor >= 4 {
        let start = b.u64(235, "header")?;
        let count = b.u32(243, "header")?;
        if start > 0 && count > 0 {
            b.fits("start of first EVLR", start, EVLR_HEADER)?;
            if u64::from(count) * EVLR_HEADER > size - start {
                return Err(b.exceeds("number of EVLRs", count));
            }
            let mut at = start;
            for i in 0..count {
                b.fits(
                    &format!("EVLR {i} header at byte {at}, size"),
                    at,
                    EVLR_HEADER,
                )
                .map_err(|_| {
                    format!("EVLR {i} of {count} starts past the end of the file ({size} bytes)")
                })?;
                let length = b.u64(at + 20, "EVLR header")?;
                b.fits(&format!("EVLR {i} length"), at + EVLR_HEADER, length)?;
                at += EVLR_HEADER + length;
            }
            evlrs = count;
        }
    }

    if compressed && let Some((vlr_at, vlr_len)) = laszip {
        check_laz(&b, vlr_at, vlr_len, point_data, record_length, points)?;
    }
    Ok(Layout {
        record_length,
        points,
        compressed,
        vlrs: vlr_count,
        evlrs,
    })
}

/// LAZ item types whose size is fixed, with that size; `Byte`/`Byte14` (0, 14)
/// take the size the file gives.
fn fixed_item_size(item_type: u16) -> Option<u16> {
    match item_type {
        6 => Some(20),      // Point10
        7 => Some(8),       // GpsTime
        8 | 11 => Some(6),  // RGB12, RGB14
        9 | 13 => Some(29), // WavePacket13, WavePacket14
        10 => Some(30),     // Point14
        12 => Some(8),      // RGBNIR14
        _ => None,
    }
}

/// Layers of a LAS 1.4 (layered) LAZ item: Point14 has nine, RGB14 one, RGBNIR14
/// two, WavePacket14 one, Byte14 one per byte.
fn layers_of(item_type: u16, size: u16) -> Option<u64> {
    match item_type {
        10 => Some(9),
        11 | 13 => Some(1),
        12 => Some(2),
        14 => Some(u64::from(size)),
        _ => None,
    }
}

/// The laszip VLR's items against the record length, the chunk table's count
/// against the point data, and each layered chunk's layer sizes against the
/// file, where the `laz` decoder will find them.
fn check_laz(
    b: &Bytes<'_>,
    vlr_at: u64,
    vlr_len: u64,
    point_data: u64,
    record_length: u64,
    points: u64,
) -> Result<(), String> {
    // compressor u16, coder u16, version 4, options u32, chunk size u32,
    // special EVLR count i64 and offset i64, item count u16, items of 6 bytes
    // (type, size, version).
    if vlr_len < 34 {
        return Err(format!(
            "laszip VLR of {vlr_len} bytes is shorter than its 34-byte header"
        ));
    }
    let compressor = b.u16(vlr_at, "laszip VLR")?;
    let chunk_size = b.u32(vlr_at + 12, "laszip VLR")?;
    let items = u64::from(b.u16(vlr_at + 32, "laszip VLR")?);
    if 34 + 6 * items > vlr_len {
        return Err(format!(
            "laszip VLR item count of {items} exceeds its record ({vlr_len} bytes)"
        ));
    }
    let mut total = 0u64;
    let mut layers = Some(0u64);
    let mut first_version = None;
    for k in 0..items {
        let at = vlr_at + 34 + 6 * k;
        let (item_type, item_size) = (b.u16(at, "laszip VLR")?, b.u16(at + 2, "laszip VLR")?);
        first_version = first_version.or(Some(b.u16(at + 4, "laszip VLR")?));
        match fixed_item_size(item_type) {
            Some(want) if want != item_size => {
                return Err(format!(
                    "laszip VLR item {k} (type {item_type}) has size {item_size}, expected {want}"
                ));
            }
            None if item_size == 0 => {
                return Err(format!("laszip VLR item {k} (type {item_type}) has size 0"));
            }
            _ => {}
        }
        total += u64::from(item_size);
        layers = layers
            .zip(layers_of(item_type, item_size))
            .map(|(a, l)| a + l);
    }
    if total == 0 || total != record_length {
        return Err(format!(
            "LAZ items of {total} bytes per point do not match the point record length of {record_length}"
        ));
    }
    let chunked = match compressor {
        1 => false,         // point-wise: one stream, no chunk table
        2 | 3 => true,      // chunked: the offset of the chunk table comes first
        _ => return Ok(()), // the laz crate refuses other compressors
    };
    let data_start = if chunked { point_data + 8 } else { point_data };
    // The laz crate reads a chunk size of 0 as variable-sized chunks.
    let variable = chunk_size == u32::MAX || chunk_size == 0;
    let table = if chunked {
        chunk_table(b, point_data, data_start, record_length, variable)?
    } else {
        None
    };
    // The decoder is chosen by the first item's version, whatever the
    // compressor says: versions 3 and 4 are layered (LAS 1.4 point formats).
    // A layered chunk holds the first point raw, the chunk's point count, the
    // size of each layer, then the layers; the laz crate allocates each
    // layer's size before reading it. Its chunks follow one another in the
    // stream, and a new one starts after the number of points the decoder
    // expects (the chunk size, or the chunk table's count when variable).
    let (Some(3 | 4), Some(layers)) = (first_version, layers) else {
        return Ok(());
    };
    let chunk_points = |k: usize| -> Option<u64> {
        match (chunked, variable, &table) {
            (false, false, _) => Some(u64::from(u32::MAX)),
            (true, false, _) => Some(u64::from(chunk_size)),
            // variable: the table's count (0: the rest of the points); past the
            // table's end, or without one, the decoder stops after this chunk
            (true, true, Some(counts)) => counts.get(k).copied().filter(|&n| n > 0),
            _ => None,
        }
    };
    let size = b.len();
    let header = total + 4 + 4 * layers;
    let (mut at, mut seen, mut chunk) = (data_start, 0u64, 0usize);
    while seen < points {
        if at.checked_add(header).is_none_or(|e| e > size) {
            break; // truncated: the laz crate reports it
        }
        let mut sum = 0u64;
        for l in 0..layers {
            sum += u64::from(b.u32(at + total + 4 + 4 * l, "LAZ chunk")?);
        }
        b.fits(&format!("LAZ chunk {chunk} layer sizes"), at + header, sum)?;
        at += header + sum;
        match chunk_points(chunk) {
            Some(n) => seen = seen.saturating_add(n),
            None => break,
        }
        chunk += 1;
    }
    Ok(())
}

/// The LAZ chunk table as the laz crate finds it: its offset is the first 8
/// bytes of the point data or, when that is not past them, the file's last 8
/// bytes. Its count is checked against the point data (each chunk starts with
/// one raw point record) before the laz crate reserves an entry per chunk.
/// With variable-sized chunks, the point count of each chunk (decoded with the
/// laz crate's own reader, so it finds what the decoder finds). `None`: no
/// readable table (the laz crate then refuses the file or reads one chunk).
fn chunk_table(
    b: &Bytes<'_>,
    point_data: u64,
    data_start: u64,
    record_length: u64,
    variable: bool,
) -> Result<Option<Vec<u64>>, String> {
    let size = b.len();
    let mut offset = b.u64(point_data, "LAZ chunk table offset")? as i64;
    if offset <= point_data as i64 {
        offset = b.u64(size - 8, "LAZ chunk table offset")? as i64;
        if offset <= point_data as i64 {
            return Ok(None);
        }
    }
    let t = offset as u64;
    if t.checked_add(8).is_none_or(|end| end > size) {
        return Ok(None); // a table past the end: the laz crate fails to read it
    }
    let chunks = u64::from(b.u32(t + 4, "LAZ chunk table")?);
    // every chunk starts with its first point raw; one empty chunk is allowed
    if chunks > t.saturating_sub(data_start) / record_length.max(1) + 1 {
        return Err(b.exceeds("LAZ chunk table count", chunks));
    }
    if !variable {
        return Ok(None);
    }
    let mut cursor = Cursor::new(&b.0[t as usize..]);
    match laz::laszip::ChunkTable::read(&mut cursor, true) {
        Ok(table) => Ok(Some(table.as_ref().iter().map(|e| e.point_count).collect())),
        Err(_) => Ok(None),
    }
}
