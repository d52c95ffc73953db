//! LAS/LAZ reader (crate `las` with LAZ support).
//!
//! One view per file ([`InputKind::Las`]), or with [`SplitBy::Source`] one view per
//! point source id, ordered by id and named `source-<id>`. Points carry the real
//! (scaled and offset) coordinates. Points are read in batches of
//! [`BATCH`] records, so a header announcing more points than the file holds
//! costs no memory: the read fails at the end of the data. For LAZ, the chunk
//! table's announced size is checked against the file size first (the `laz`
//! crate reserves room for it).

use std::collections::BTreeMap;
use std::io::Cursor;

use ::las::{PointDataBuilder, Reader};

use super::{ReadError, ReadParams, SplitBy, one_line};
use crate::view::{InputKind, RangeView, ViewBuilder};

/// Points decoded per batch.
pub const BATCH: u64 = 65_536;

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
    check_laz_chunk_table(&bytes).map_err(err)?;
    let mut reader = Reader::new(Cursor::new(bytes)).map_err(|e| err(one_line(e)))?;
    let total = reader.header().number_of_points();
    let viewpoint = params.viewpoint.unwrap_or([0.0; 3]);
    let mut views: BTreeMap<u16, ViewBuilder> = BTreeMap::new();
    let mut batch = PointDataBuilder::new().for_header(reader.header()).build();
    let mut read = 0u64;
    while read < total {
        let n = reader
            .fill_points(BATCH, &mut batch)
            .map_err(|e| err(format!("point {read} of {total}: {}", one_line(e))))?;
        if n == 0 {
            return Err(err(format!("file ends at point {read} of {total}")));
        }
        read += n;
        let xyz = batch.x().zip(batch.y()).zip(batch.z());
        for (((x, y), z), source) in xyz.zip(batch.point_source_id()) {
            let key = match params.split_by {
                SplitBy::None => 0,
                SplitBy::Source => source,
            };
            views
                .entry(key)
                .or_insert_with(|| ViewBuilder::new(InputKind::Las, viewpoint))
                .push([x, y, z]);
        }
    }
    if views.is_empty() {
        views.insert(0, ViewBuilder::new(InputKind::Las, viewpoint));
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

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// For LAZ (point format with the compression bit, 0x80 or 0x40), the point data
/// starts with the offset of the chunk table, which starts with its version and
/// number of chunks. Each chunk takes at least one byte of the file, so more
/// chunks than file bytes is a forged count.
fn check_laz_chunk_table(bytes: &[u8]) -> Result<(), String> {
    let Some(&format) = bytes.get(104) else {
        return Ok(()); // too short: the las crate reports it
    };
    if format & 0xC0 == 0 {
        return Ok(());
    }
    let Some(data_start) = le_u32(bytes, 96) else {
        return Ok(());
    };
    let at = data_start as usize;
    let Some(raw) = bytes.get(at..at.saturating_add(8)) else {
        return Ok(());
    };
    let table = i64::from_le_bytes([
        raw[0], raw[1], raw[2], raw[3], raw[4], raw[5], raw[6], raw[7],
    ]);
    let Some(table) = usize::try_from(table).ok() else {
        return Ok(()); // -1: no table written; laz finds it at the end
    };
    if let Some(chunks) = le_u32(bytes, table.saturating_add(4))
        && chunks as usize > bytes.len()
    {
        return Err(format!(
            "LAZ chunk table announces {chunks} chunks but the file holds {} bytes",
            bytes.len()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forged_laz_chunk_count_is_refused() {
        let mut b = vec![0u8; 400];
        b[104] = 0x80; // compressed point format 0
        b[96..100].copy_from_slice(&200u32.to_le_bytes()); // point data at 200
        b[200..208].copy_from_slice(&300i64.to_le_bytes()); // chunk table at 300
        b[304..308].copy_from_slice(&1000u32.to_le_bytes());
        assert!(
            check_laz_chunk_table(&b)
                .unwrap_err()
                .contains("1000 chunks")
        );
        b[304..308].copy_from_slice(&3u32.to_le_bytes());
        assert!(check_laz_chunk_table(&b).is_ok());
        b[104] = 0; // uncompressed: not looked at
        b[304..308].copy_from_slice(&1000u32.to_le_bytes());
        assert!(check_laz_chunk_table(&b).is_ok());
    }
}
