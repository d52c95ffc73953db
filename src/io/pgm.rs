//! 16-bit PGM depth images (netpbm `P5` raw and `P2` plain), read by hand: the
//! format is a text header and the samples.
//!
//! * Header: magic, width, height, maxval, separated by whitespace, `#`
//!   comments to the end of a line allowed; one whitespace byte before the raw
//!   samples. `maxval` must be 256-65535 (16-bit samples): an 8-bit PGM cannot
//!   hold depth and is refused.
//! * Byte order of `P5`: the netpbm spec says big-endian, but some datasets
//!   store little-endian (the NYU Depth V2 raw frames as distributed with
//!   Open3D). With `byte_order` unset both readings are tried: little-endian is
//!   taken when more than twice as many horizontal neighbours (both non-zero)
//!   differ by 1-255 read that way (a depth image is smooth; the wrong
//!   order moves the noisy low byte into the high byte and makes it jagged),
//!   else big-endian, as the spec says. The choice is recorded in the view's
//!   [`Layout::Pgm`]. Samples above `maxval` in the chosen order are an error.
//! * Hostile headers: a `P5` file must hold exactly `width x height x 2` bytes
//!   after the header (checked before anything is allocated), a `P2` file at
//!   least two bytes per sample.

use super::depth::{self, ByteOrder, DepthImage, Layout, Samples};
use super::{ReadError, ReadParams};
use crate::view::{InputKind, RangeView};

/// Reads one PGM depth image (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let (image, layout) = decode(name, bytes, params.byte_order)?;
    depth::to_view(name, InputKind::Pgm, image, layout, params)
}

/// Whether `bytes` start like a 16-bit-capable PGM (`P5` or `P2` then whitespace).
pub fn is_pgm(bytes: &[u8]) -> bool {
    bytes.len() > 2
        && (bytes.starts_with(b"P5") || bytes.starts_with(b"P2"))
        && bytes[2].is_ascii_whitespace()
}

/// The header's numbers and where the samples start.
struct Header {
    ascii: bool,
    width: u32,
    height: u32,
    maxval: u32,
    data: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let ascii = bytes.starts_with(b"P2");
    let mut pos = 2;
    let mut fields = [0u64; 3];
    for (slot, what) in fields.iter_mut().zip(["width", "height", "maxval"]) {
        // whitespace and comments
        loop {
            match bytes.get(pos) {
                Some(b) if b.is_ascii_whitespace() => pos += 1,
                Some(b'#') => {
                    while bytes.get(pos).is_some_and(|&b| b != b'\n' && b != b'\r') {
                        pos += 1;
                    }
                }
                _ => break,
            }
        }
        let start = pos;
        while bytes.get(pos).is_some_and(u8::is_ascii_digit) && pos - start < 12 {
            pos += 1;
        }
        if pos == start || bytes.get(pos).is_some_and(u8::is_ascii_digit) {
            return Err(format!(
                "bad header: {what} is not a number of at most 11 digits"
            ));
        }
        *slot = std::str::from_utf8(&bytes[start..pos])
            .ok()
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| format!("bad header: {what} is not a number"))?;
    }
    // exactly one whitespace byte before the samples
    match bytes.get(pos) {
        Some(b) if b.is_ascii_whitespace() => pos += 1,
        _ => return Err("bad header: no whitespace after maxval".into()),
    }
    let [w, h, maxval] = fields;
    if w == 0 || h == 0 || w > u64::from(u32::MAX) || h > u64::from(u32::MAX) {
        return Err(format!("bad header: image size {w}x{h}"));
    }
    if maxval == 0 || maxval > 65535 {
        return Err(format!(
            "bad header: maxval {maxval} (netpbm allows 1-65535)"
        ));
    }
    if maxval < 256 {
        return Err(format!(
            "8-bit PGM (maxval {maxval}) cannot hold depth; depth PGMs have 16-bit samples (maxval 256-65535)"
        ));
    }
    Ok(Header {
        ascii,
        width: w as u32,
        height: h as u32,
        maxval: maxval as u32,
        data: pos,
    })
}

/// Horizontal neighbours, both non-zero, that differ, by less than 256 (less
/// than one unit of the high byte): most differing neighbours of a depth image
/// read in its own byte order, few when read the wrong way round (then they
/// need equal low bytes and different high bytes). Equal neighbours say
/// nothing either way; counting rather than summing keeps invalid markers
/// (65535, 2047) from deciding.
fn smooth_pairs(samples: &[u16], width: usize) -> usize {
    samples
        .chunks_exact(width)
        .flat_map(|row| row.windows(2))
        .filter(|p| p[0] != 0 && p[1] != 0 && (1..256).contains(&p[0].abs_diff(p[1])))
        .count()
}

/// Decodes a 16-bit PGM into its raw samples and layout.
pub fn decode(
    name: &str,
    bytes: &[u8],
    byte_order: Option<ByteOrder>,
) -> Result<(DepthImage, Layout), ReadError> {
    let err = |message: String| ReadError::Image {
        path: name.to_string(),
        format: "PGM",
        message,
    };
    let h = parse_header(bytes).map_err(err)?;
    let n = u64::from(h.width) * u64::from(h.height);
    let rest = &bytes[h.data.min(bytes.len())..];
    let (samples, little_endian, detected) = if h.ascii {
        if n.saturating_mul(2).saturating_sub(1) > rest.len() as u64 {
            return Err(err(format!(
                "{}x{} samples cannot fit in the {} bytes after the header",
                h.width,
                h.height,
                rest.len()
            )));
        }
        let mut out = Vec::with_capacity(n as usize);
        for t in rest
            .split(u8::is_ascii_whitespace)
            .filter(|t| !t.is_empty())
        {
            if out.len() as u64 == n {
                break;
            }
            let v = std::str::from_utf8(t)
                .ok()
                .and_then(|t| t.parse::<u32>().ok())
                .filter(|&v| v <= h.maxval)
                .ok_or_else(|| {
                    err(format!(
                        "sample {} is not a number of at most maxval {}",
                        out.len(),
                        h.maxval
                    ))
                })?;
            out.push(v as u16);
        }
        if (out.len() as u64) < n {
            return Err(err(format!(
                "{} samples announced, the file holds {}",
                n,
                out.len()
            )));
        }
        (out, false, false)
    } else {
        let need = n.saturating_mul(2);
        if (rest.len() as u64) < need {
            return Err(err(format!(
                "{}x{} 16-bit samples need {need} bytes, the file holds {} after the header",
                h.width,
                h.height,
                rest.len()
            )));
        }
        let raw = &rest[..need as usize];
        let read = |little: bool| -> Vec<u16> {
            raw.chunks_exact(2)
                .map(|b| {
                    if little {
                        u16::from_le_bytes([b[0], b[1]])
                    } else {
                        u16::from_be_bytes([b[0], b[1]])
                    }
                })
                .collect()
        };
        let (little, detected) = match byte_order {
            Some(o) => (o == ByteOrder::Little, false),
            None => {
                let be = read(false);
                let le = read(true);
                let w = h.width as usize;
                // clearly smoother read little-endian: the NYU case
                (
                    smooth_pairs(&le, w) > smooth_pairs(&be, w).saturating_mul(2),
                    true,
                )
            }
        };
        (read(little), little, detected)
    };
    if let Some(i) = samples.iter().position(|&v| u32::from(v) > h.maxval) {
        return Err(err(format!(
            "sample {i} is {} read {}-endian, above maxval {}",
            samples[i],
            if little_endian { "little" } else { "big" },
            h.maxval
        )));
    }
    Ok((
        DepthImage {
            width: h.width,
            height: h.height,
            samples: Samples::U16(samples),
        },
        Layout::Pgm {
            maxval: h.maxval as u16,
            little_endian,
            detected,
            ascii: h.ascii,
        },
    ))
}

/// Encodes raw samples as a PGM with the given layout (the repaired-depth writer).
pub fn encode(image: &DepthImage, layout: &Layout) -> Result<Vec<u8>, String> {
    let (
        Layout::Pgm {
            maxval,
            little_endian,
            ascii,
            ..
        },
        Samples::U16(samples),
    ) = (layout, &image.samples)
    else {
        return Err("not a 16-bit PGM layout".into());
    };
    let magic = if *ascii { "P2" } else { "P5" };
    let mut out = format!("{magic}\n{} {}\n{maxval}\n", image.width, image.height).into_bytes();
    if *ascii {
        for row in samples.chunks(image.width.max(1) as usize) {
            let line: Vec<String> = row.iter().map(u16::to_string).collect();
            out.extend_from_slice(line.join(" ").as_bytes());
            out.push(b'\n');
        }
    } else {
        for s in samples {
            out.extend_from_slice(&if *little_endian {
                s.to_le_bytes()
            } else {
                s.to_be_bytes()
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn smooth(w: usize, h: usize) -> Vec<u16> {
        (0..w * h)
            .map(|i| 800 + (i % w) as u16 * 3 + (i / w) as u16 * 2 + (i * 7 % 5) as u16)
            .collect()
    }

    fn p5(w: usize, h: usize, samples: &[u16], little: bool) -> Vec<u8> {
        let mut b = format!("P5\n# comment\n{w} {h}\n65535\n").into_bytes();
        for s in samples {
            b.extend_from_slice(&if little {
                s.to_le_bytes()
            } else {
                s.to_be_bytes()
            });
        }
        b
    }

    #[test]
    fn byte_order_is_detected_both_ways() {
        let s = smooth(40, 30);
        for little in [false, true] {
            let (img, layout) = decode("x.pgm", &p5(40, 30, &s, little), None).unwrap();
            assert_eq!(img.samples, Samples::U16(s.clone()), "little {little}");
            assert_eq!(
                layout,
                Layout::Pgm {
                    maxval: 65535,
                    little_endian: little,
                    detected: true,
                    ascii: false
                }
            );
            // given explicitly, no detection
            let order = if little {
                ByteOrder::Little
            } else {
                ByteOrder::Big
            };
            let (img, layout) = decode("x.pgm", &p5(40, 30, &s, little), Some(order)).unwrap();
            assert_eq!(img.samples, Samples::U16(s.clone()));
            assert!(matches!(
                layout,
                Layout::Pgm {
                    detected: false,
                    ..
                }
            ));
        }
    }

    #[test]
    fn round_trip_and_ascii() {
        let s = smooth(5, 4);
        for (little, ascii) in [(false, false), (true, false), (false, true)] {
            let layout = Layout::Pgm {
                maxval: 65535,
                little_endian: little,
                detected: false,
                ascii,
            };
            let img = DepthImage {
                width: 5,
                height: 4,
                samples: Samples::U16(s.clone()),
            };
            let bytes = encode(&img, &layout).unwrap();
            let order = if little {
                ByteOrder::Little
            } else {
                ByteOrder::Big
            };
            let (back, back_layout) = decode("x.pgm", &bytes, Some(order)).unwrap();
            assert_eq!(back, img);
            assert_eq!(back_layout, layout);
        }
    }

    #[test]
    fn bad_headers_are_clear() {
        let e = |b: &[u8]| decode("x.pgm", b, None).unwrap_err().to_string();
        assert_eq!(
            e(b"P5\n4 4\n255\n0123456789abcdef"),
            "x.pgm: PGM: 8-bit PGM (maxval 255) cannot hold depth; depth PGMs have 16-bit samples (maxval 256-65535)"
        );
        assert!(
            e(b"P5\n100000 100000\n65535\n\0\0")
                .contains("need 20000000000 bytes, the file holds 2")
        );
        assert!(e(b"P5\n4 x\n65535\n").contains("height is not a number"));
        assert!(e(b"P5\n2 1\n1000\n\xff\xff\xff\xff").contains("above maxval 1000"));
        assert!(
            e(b"P2\n3 2\n65535\n1 2 3 4 5   \n").contains("6 samples announced, the file holds 5")
        );
        assert!(
            e(b"P2\n3 2\n65535\n1 2 3\n")
                .contains("3x2 samples cannot fit in the 6 bytes after the header")
        );
    }
}
