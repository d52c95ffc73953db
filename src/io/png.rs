//! 16-bit PNG depth images (crate `png`): TUM, Redwood, RealSense, Azure
//! Kinect, ScanNet, 7-Scenes and most RGB-D datasets store depth this way.
//!
//! * Single-channel 16-bit grayscale only (any interlacing, any filter); other
//!   colour types and bit depths are refused with a message saying what the
//!   file is (an 8-bit or colour PNG is a picture, not a depth image).
//! * Samples are read as stored (big-endian per the PNG spec) into a
//!   [`DepthImage`] of `u16`, then converted to metres by [`depth::to_view`].
//! * Hostile headers: `width x height x 2` must fit within what deflate can
//!   expand the file to (`depth::deflate_limit`: 1032 x file size + 1 MiB)
//!   before anything is allocated; the decoder's own buffers are held to the
//!   same limit.

use std::io::Cursor;

use super::depth::{self, DepthImage, Samples};
use super::{ReadError, ReadParams, one_line};
use crate::view::{InputKind, RangeView};

/// The PNG signature.
pub const MAGIC: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// Reads one PNG depth image (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let image = decode(name, bytes)?;
    depth::to_view(name, InputKind::Png, image, depth::Layout::Png, params)
}

/// Decodes a 16-bit grayscale PNG into its raw samples.
pub fn decode(name: &str, bytes: &[u8]) -> Result<DepthImage, ReadError> {
    let err = |message: String| ReadError::Image {
        path: name.to_string(),
        format: "PNG",
        message,
    };
    let limit = depth::deflate_limit(bytes.len());
    let limits = ::png::Limits {
        bytes: usize::try_from(limit).unwrap_or(usize::MAX),
    };
    let mut decoder = ::png::Decoder::new_with_limits(Cursor::new(bytes), limits);
    decoder.set_transformations(::png::Transformations::IDENTITY);
    let header = decoder
        .read_header_info()
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?;
    let (width, height) = (header.width, header.height);
    let (color, bits) = (header.color_type, header.bit_depth);
    if color != ::png::ColorType::Grayscale || bits != ::png::BitDepth::Sixteen {
        return Err(err(format!(
            "{}-bit {} image, not a depth image (depth PNGs are 16-bit single-channel grayscale)",
            bits as u8,
            color_name(color)
        )));
    }
    let needed = u64::from(width)
        .saturating_mul(u64::from(height))
        .saturating_mul(2);
    if needed > limit {
        return Err(err(format!(
            "{width}x{height} pixels need {needed} bytes, implausible for a file of {} bytes (limit {limit})",
            bytes.len()
        )));
    }
    let mut reader = decoder
        .read_info()
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| err(format!("{width}x{height} pixels do not fit in memory")))?;
    let mut buf = vec![0u8; size];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| err(format!("bad pixel data: {}", one_line(e))))?;
    let (w, h) = (frame.width as usize, frame.height as usize);
    let stride = frame.line_size;
    let mut samples = Vec::with_capacity(w * h);
    for row in buf.chunks_exact(stride).take(h) {
        samples.extend(
            row[..2 * w]
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]])),
        );
    }
    Ok(DepthImage {
        width: frame.width,
        height: frame.height,
        samples: Samples::U16(samples),
    })
}

fn color_name(c: ::png::ColorType) -> &'static str {
    match c {
        ::png::ColorType::Grayscale => "grayscale",
        ::png::ColorType::Rgb => "RGB",
        ::png::ColorType::Indexed => "palette",
        ::png::ColorType::GrayscaleAlpha => "grayscale+alpha",
        ::png::ColorType::Rgba => "RGBA",
    }
}

/// Encodes raw 16-bit samples as a grayscale PNG (the repaired-depth writer).
pub fn encode_u16(width: u32, height: u32, samples: &[u16]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = ::png::Encoder::new(&mut out, width, height);
        enc.set_color(::png::ColorType::Grayscale);
        enc.set_depth(::png::BitDepth::Sixteen);
        let mut w = enc.write_header().map_err(one_line)?;
        let bytes: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
        w.write_image_data(&bytes).map_err(one_line)?;
        w.finish().map_err(one_line)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_every_sample() {
        let samples: Vec<u16> = (0..12u16).map(|i| i * 5000 + 1).collect();
        let bytes = encode_u16(4, 3, &samples).unwrap();
        assert!(bytes.starts_with(&MAGIC));
        let img = decode("t.png", &bytes).unwrap();
        assert_eq!((img.width, img.height), (4, 3));
        assert_eq!(img.samples, Samples::U16(samples));
    }
}
