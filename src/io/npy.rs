//! NumPy `.npy` depth arrays: the header (a Python dict literal) is parsed by
//! the crate `npyz`, the samples are decoded here from the bytes that follow.
//!
//! * dtypes `uint16` (default scale 1000, millimetres), `float32` and
//!   `float64` (default scale 1, metres), either byte order.
//! * Shapes `(H, W)`, `(H, W, 1)` or `(1, H, W)`; C or Fortran order (Fortran
//!   arrays are transposed into rows).
//! * Hostile headers: the data must be exactly `H x W x item size` bytes,
//!   checked before anything is allocated.

use super::depth::{self, DepthImage, Layout, Samples};
use super::{ReadError, ReadParams, one_line};
use crate::view::{InputKind, RangeView};

/// The `.npy` magic string.
pub const MAGIC: &[u8] = b"\x93NUMPY";

/// Reads one `.npy` depth array (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let (image, layout) = decode(name, bytes)?;
    depth::to_view(name, InputKind::Npy, image, layout, params)
}

/// Decodes a `.npy` depth array into its raw samples and layout.
pub fn decode(name: &str, bytes: &[u8]) -> Result<(DepthImage, Layout), ReadError> {
    let err = |message: String| ReadError::Image {
        path: name.to_string(),
        format: "NPY",
        message,
    };
    // npyz allocates the header length the file gives (a u32 from version 2
    // on) before reading it: check it against the file first.
    if let Some(&major) = bytes.get(6) {
        let (at, width) = if major == 1 { (8, 2) } else { (8, 4) };
        if let Some(field) = bytes.get(at..at + width) {
            let header_len = field
                .iter()
                .rev()
                .fold(0u64, |v, &b| (v << 8) | u64::from(b));
            if header_len > bytes.len() as u64 {
                return Err(err(format!(
                    "bad header: header length of {header_len} exceeds the file ({} bytes)",
                    bytes.len()
                )));
            }
        }
    }
    let mut rest: &[u8] = bytes;
    let header = npyz::NpyHeader::from_reader(&mut rest)
        .map_err(|e| err(format!("bad header: {}", one_line(e))))?;
    let descr = match header.dtype() {
        npyz::DType::Plain(t) => t,
        other => {
            return Err(err(format!(
                "structured dtype {}; a depth array has plain uint16, float32 or float64 samples",
                one_line(other.descr())
            )));
        }
    };
    let text = descr.to_string();
    let little = match descr.endianness() {
        npyz::Endianness::Little | npyz::Endianness::Irrelevant => true,
        npyz::Endianness::Big => false,
    };
    let kind = match (descr.type_char(), descr.size_field()) {
        (npyz::TypeChar::Uint, 2) => 0,
        (npyz::TypeChar::Float, 4) => 1,
        (npyz::TypeChar::Float, 8) => 2,
        _ => {
            return Err(err(format!(
                "dtype {text}; depth arrays are uint16 (<u2), float32 (<f4) or float64 (<f8)"
            )));
        }
    };
    let shape = header.shape().to_vec();
    let (h, w) = match shape.as_slice() {
        [h, w] | [h, w, 1] | [1, h, w] => (*h, *w),
        other => {
            return Err(err(format!(
                "shape {other:?}; a depth array is (H, W), (H, W, 1) or (1, H, W)"
            )));
        }
    };
    let item = [2u64, 4, 8][kind];
    let need = h.saturating_mul(w).saturating_mul(item);
    if need != rest.len() as u64 {
        return Err(err(format!(
            "shape {shape:?} of {text} needs {need} data bytes, the file holds {}",
            rest.len()
        )));
    }
    let (width, height) = match (u32::try_from(w), u32::try_from(h)) {
        (Ok(a), Ok(b)) if a > 0 && b > 0 => (a, b),
        _ => return Err(err(format!("shape {shape:?} is not a usable image size"))),
    };
    let fortran = header.order() == npyz::Order::Fortran;
    // stored index -> row-major index
    let (w, h) = (w as usize, h as usize);
    let place = |i: usize| if fortran { (i % h) * w + i / h } else { i };
    fn fill<T: Copy + Default, const N: usize>(
        rest: &[u8],
        n: usize,
        place: impl Fn(usize) -> usize,
        from: impl Fn([u8; N]) -> T,
    ) -> Vec<T> {
        let mut out = vec![T::default(); n];
        for (i, c) in rest.chunks_exact(N).enumerate() {
            let mut b = [0u8; N];
            b.copy_from_slice(c);
            out[place(i)] = from(b);
        }
        out
    }
    let n = w * h;
    let samples = match (kind, little) {
        (0, true) => Samples::U16(fill(rest, n, place, u16::from_le_bytes)),
        (0, false) => Samples::U16(fill(rest, n, place, u16::from_be_bytes)),
        (1, true) => Samples::F32(fill(rest, n, place, f32::from_le_bytes)),
        (1, false) => Samples::F32(fill(rest, n, place, f32::from_be_bytes)),
        (_, true) => Samples::F64(fill(rest, n, place, f64::from_le_bytes)),
        (_, false) => Samples::F64(fill(rest, n, place, f64::from_be_bytes)),
    };
    Ok((
        DepthImage {
            width,
            height,
            samples,
        },
        Layout::Npy {
            descr: text,
            fortran_order: fortran,
        },
    ))
}

/// Encodes raw samples as a C-order `.npy` with the layout's dtype and shape
/// `(H, W)` (the repaired-depth writer; a Fortran-order input is written back
/// in Fortran order).
pub fn encode(image: &DepthImage, layout: &Layout) -> Result<Vec<u8>, String> {
    let Layout::Npy {
        descr,
        fortran_order,
    } = layout
    else {
        return Err("not an .npy layout".into());
    };
    let little = !descr.starts_with('>');
    let (w, h) = (image.width as usize, image.height as usize);
    let dict = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': ({h}, {w}), }}",
        if *fortran_order { "True" } else { "False" }
    );
    // magic, version 1.0, header length; header padded with spaces to a
    // multiple of 64 bytes including the newline
    let unpadded = MAGIC.len() + 2 + 2 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let header_len = dict.len() + pad + 1;
    let header_len = u16::try_from(header_len).map_err(|_| "header too long".to_string())?;
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&header_len.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    // stored order: row-major, or column-major for Fortran
    let order: Vec<usize> = if *fortran_order {
        (0..w * h).map(|i| (i % h) * w + i / h).collect()
    } else {
        (0..w * h).collect()
    };
    match &image.samples {
        Samples::U16(s) => order.iter().for_each(|&i| {
            out.extend_from_slice(&if little {
                s[i].to_le_bytes()
            } else {
                s[i].to_be_bytes()
            })
        }),
        Samples::F32(s) => order.iter().for_each(|&i| {
            out.extend_from_slice(&if little {
                s[i].to_le_bytes()
            } else {
                s[i].to_be_bytes()
            })
        }),
        Samples::F64(s) => order.iter().for_each(|&i| {
            out.extend_from_slice(&if little {
                s[i].to_le_bytes()
            } else {
                s[i].to_be_bytes()
            })
        }),
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_every_dtype_and_order() {
        let cases = [
            (Samples::U16((0..12).map(|i| i * 100 + 1).collect()), "<u2"),
            (Samples::U16((0..12).map(|i| i * 100 + 1).collect()), ">u2"),
            (
                Samples::F32((0..12).map(|i| i as f32 * 0.5).collect()),
                "<f4",
            ),
            (
                Samples::F64((0..12).map(|i| i as f64 * 0.25).collect()),
                ">f8",
            ),
        ];
        for (samples, descr) in cases {
            for fortran_order in [false, true] {
                let img = DepthImage {
                    width: 4,
                    height: 3,
                    samples: samples.clone(),
                };
                let layout = Layout::Npy {
                    descr: descr.into(),
                    fortran_order,
                };
                let bytes = encode(&img, &layout).unwrap();
                let item = match &samples {
                    Samples::U16(_) => 2,
                    Samples::F32(_) => 4,
                    Samples::F64(_) => 8,
                };
                assert_eq!((bytes.len() - samples.len() * item) % 64, 0);
                let (back, back_layout) = decode("a.npy", &bytes).unwrap();
                assert_eq!(back, img, "{descr} {fortran_order}");
                assert_eq!(back_layout, layout);
            }
        }
    }
}
