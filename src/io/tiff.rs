//! TIFF depth images (crate `tiff`, deflate and LZW compression): 16-bit
//! unsigned integer (default scale 1000, millimetres) or 32-bit float
//! (default scale 1, metres) single-channel images, the first image of the
//! file. PCL's grabbers and many capture tools write depth this way.
//!
//! * Other colour types and sample formats are refused with what the file is.
//! * Hostile headers: `width x height x bytes per sample` must be at most
//!   [`MAX_EXPANSION`] x file size + 1 MiB before anything is decoded (LZW
//!   cannot expand more than about 2730:1, deflate 1032:1), and the crate's own
//!   decoding buffers are held to the same limit. Every tag of the first IFD must
//!   fit in the file (count x type size) before the crate reads it.

use std::io::Cursor;

use ::tiff::decoder::{Decoder, DecodingResult, Limits};

use super::depth::{self, DepthImage, Layout, Samples};
use super::{ReadError, ReadParams, one_line};
use crate::view::{InputKind, RangeView};

/// Largest ratio of pixel bytes to file bytes that is believed (plus 1 MiB).
pub const MAX_EXPANSION: u64 = 2800;

/// Whether `bytes` start with a TIFF (or BigTIFF) byte-order mark and magic.
pub fn is_tiff(bytes: &[u8]) -> bool {
    bytes.starts_with(b"II*\0")
        || bytes.starts_with(b"MM\0*")
        || bytes.starts_with(b"II+\0")
        || bytes.starts_with(b"MM\0+")
}

/// Reads one TIFF depth image (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let image = decode(name, bytes)?;
    depth::to_view(name, InputKind::Tiff, image, Layout::Tiff, params)
}

/// Decodes the first image of a TIFF into its raw samples.
pub fn decode(name: &str, bytes: &[u8]) -> Result<DepthImage, ReadError> {
    let err = |message: String| ReadError::Image {
        path: name.to_string(),
        format: "TIFF",
        message,
    };
    check_first_ifd(bytes).map_err(|m| err(format!("bad header: {m}")))?;
    let limit = MAX_EXPANSION
        .saturating_mul(bytes.len() as u64)
        .saturating_add(1 << 20);
    let cap = usize::try_from(limit).unwrap_or(usize::MAX);
    let mut limits = Limits::default();
    limits.decoding_buffer_size = limits.decoding_buffer_size.min(cap);
    limits.intermediate_buffer_size = limits.intermediate_buffer_size.min(cap);
    let mut d = Decoder::new(Cursor::new(bytes))
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?
        .with_limits(limits);
    let (width, height) = d
        .dimensions()
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?;
    let color = d
        .colortype()
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?;
    let bits = match color {
        ::tiff::ColorType::Gray(b) => b,
        other => {
            return Err(err(format!(
                "{other:?} image, not a depth image (depth TIFFs are single-channel 16-bit integer or 32-bit float)"
            )));
        }
    };
    let needed = u64::from(width)
        .saturating_mul(u64::from(height))
        .saturating_mul(u64::from(bits.max(8) / 8));
    if needed > limit {
        return Err(err(format!(
            "{width}x{height} pixels need {needed} bytes, implausible for a file of {} bytes (limit {limit})",
            bytes.len()
        )));
    }
    let samples = match d
        .read_image()
        .map_err(|e| err(format!("bad pixel data: {}", one_line(e))))?
    {
        DecodingResult::U16(v) => Samples::U16(v),
        DecodingResult::F32(v) => Samples::F32(v),
        other => {
            return Err(err(format!(
                "{}-bit {} samples; depth TIFFs are 16-bit unsigned integer or 32-bit float",
                bits,
                sample_kind(&other)
            )));
        }
    };
    if samples.len() as u64 != u64::from(width) * u64::from(height) {
        return Err(err(format!(
            "{} samples decoded for {width}x{height} pixels",
            samples.len()
        )));
    }
    Ok(DepthImage {
        width,
        height,
        samples,
    })
}

/// Checks the first IFD's entries against the file before the `tiff` crate
/// reads them: a tag whose values (count x type size) cannot fit in the file is
/// refused, so a forged count cannot make the crate reserve memory for it.
/// BigTIFF is left to the crate's own limits.
fn check_first_ifd(bytes: &[u8]) -> Result<(), String> {
    let little = bytes.starts_with(b"II*\0");
    if !little && !bytes.starts_with(b"MM\0*") {
        return Ok(());
    }
    // The unsigned integer of `n` bytes at `at`, in the file's byte order.
    let uint_at = |at: usize, n: usize| -> Option<u64> {
        let b = bytes.get(at..at.checked_add(n)?)?;
        let big_first = |v: u64, &x: &u8| (v << 8) | u64::from(x);
        Some(if little {
            b.iter().rev().fold(0, big_first)
        } else {
            b.iter().fold(0, big_first)
        })
    };
    let u16_at = |at: usize| uint_at(at, 2);
    let u32_at = |at: usize| uint_at(at, 4);
    let len = bytes.len() as u64;
    let Some(ifd) = u32_at(4) else {
        return Ok(());
    };
    let Some(entries) = usize::try_from(ifd).ok().and_then(u16_at) else {
        return Ok(());
    };
    for i in 0..entries {
        let at = ifd + 2 + 12 * i;
        let (Some(tag), Some(kind), Some(count)) = (
            usize::try_from(at).ok().and_then(u16_at),
            usize::try_from(at + 2).ok().and_then(u16_at),
            usize::try_from(at + 4).ok().and_then(u32_at),
        ) else {
            return Ok(()); // truncated: the crate says so
        };
        let size: u64 = match kind {
            3 | 8 => 2,
            4 | 9 | 11 | 13 => 4,
            5 | 10 | 12 | 16 | 17 | 18 => 8,
            _ => 1,
        };
        let need = count.saturating_mul(size);
        if need > len {
            return Err(format!(
                "tag {tag} holds {count} values ({need} bytes), more than the file's {len} bytes"
            ));
        }
    }
    Ok(())
}

fn sample_kind(r: &DecodingResult) -> &'static str {
    match r {
        DecodingResult::U8(_)
        | DecodingResult::U16(_)
        | DecodingResult::U32(_)
        | DecodingResult::U64(_) => "unsigned integer",
        DecodingResult::I8(_)
        | DecodingResult::I16(_)
        | DecodingResult::I32(_)
        | DecodingResult::I64(_) => "signed integer",
        DecodingResult::F16(_) | DecodingResult::F32(_) | DecodingResult::F64(_) => "float",
    }
}

/// Encodes raw samples as an uncompressed single-image TIFF of the same sample
/// type (the repaired-depth writer).
pub fn encode(image: &DepthImage) -> Result<Vec<u8>, String> {
    let mut out = Cursor::new(Vec::new());
    {
        let mut enc = ::tiff::encoder::TiffEncoder::new(&mut out).map_err(one_line)?;
        let (w, h) = (image.width, image.height);
        match &image.samples {
            Samples::U16(s) => enc
                .write_image::<::tiff::encoder::colortype::Gray16>(w, h, s)
                .map_err(one_line)?,
            Samples::F32(s) => enc
                .write_image::<::tiff::encoder::colortype::Gray32Float>(w, h, s)
                .map_err(one_line)?,
            Samples::F64(s) => enc
                .write_image::<::tiff::encoder::colortype::Gray64Float>(w, h, s)
                .map_err(one_line)?,
        }
    }
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u16_and_f32_round_trip() {
        for samples in [
            Samples::U16((0..12).map(|i| i * 1000).collect()),
            Samples::F32((0..12).map(|i| i as f32 * 0.25).collect()),
        ] {
            let img = DepthImage {
                width: 4,
                height: 3,
                samples,
            };
            let bytes = encode(&img).unwrap();
            assert!(is_tiff(&bytes));
            assert_eq!(decode("t.tif", &bytes).unwrap(), img);
        }
    }
}
