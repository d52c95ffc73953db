//! EXR depth-map reader (crate `exr`, block level, so that only the chosen part
//! and channel are decoded).
//!
//! * Channel: `params.channel`, else the first of `Z`, `depth`, `Y`, `R` that
//!   exists (exact names, looked for in every part before the next name is tried).
//!   An explicit channel may be layer-qualified, `left.Z`: a channel of that exact
//!   name, or else channel `Z` of the part named `left`.
//! * Part: `params.part` (name or index), else the first part holding the channel.
//! * Pixel `(u, v)` = column and row in the data window (row 0 = its first
//!   scanline), whatever the window's origin. Half, float and uint samples.
//! * Depth: planar (default) or radial through the view's intrinsics; metres =
//!   value / `depth_scale` (default 1); invalid (counted, not kept): non-finite,
//!   `<= 0`, a value listed in `invalid`, or above `params.max_depth`
//!   ([`super::depth::DepthDecoding`]).
//! * Hostile data windows: the uncompressed size of every part must stay within
//!   [`MAX_EXPANSION`] x file size + 1 MiB before anything is decoded.

use std::io::Cursor;

use ::exr::block::reader::ChunksReader;
use ::exr::math::Vec2;
use ::exr::meta::attribute::SampleType;
use ::exr::meta::header::Header;
use ::exr::prelude::f16;

use super::depth::{self, DepthImage, Layout, Samples};
use super::{ReadError, ReadParams, one_line};
use crate::view::{InputKind, RangeView};

/// The default depth channels, in order of preference.
pub const DEFAULT_CHANNELS: [&str; 4] = ["Z", "depth", "Y", "R"];

/// Largest ratio of uncompressed pixel bytes (all parts, all channels) to file
/// bytes that is believed (plus a 1 MiB allowance). Real compressors stay far
/// below it; a forged data window does not.
pub const MAX_EXPANSION: u64 = 2000;

/// The chosen part and channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Choice {
    part: usize,
    channel: usize,
}

/// Reads one EXR file (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let err = |message: String| ReadError::Exr {
        path: name.to_string(),
        message,
    };
    let reader = ::exr::block::read(Cursor::new(bytes), false).map_err(|e| match e {
        // the crate refuses deep headers while reading them
        ::exr::error::Error::NotSupported(m) if m.contains("deep") => {
            err("deep EXR is not supported".to_string())
        }
        e => err(format!("bad header: {}", one_line(e))),
    })?;
    let headers = reader.headers();
    check_sizes(headers, bytes.len() as u64).map_err(err)?;
    let choice = choose(headers, params).map_err(err)?;
    let header = &headers[choice.part];
    let desc = &header.channels.list[choice.channel];
    if desc.sampling != Vec2(1, 1) {
        return Err(err(format!(
            "channel {} is subsampled ({}x{}); only full-resolution channels are supported",
            desc.name, desc.sampling.0, desc.sampling.1
        )));
    }
    let (w, h) = (header.layer_size.0, header.layer_size.1);
    let (width, height) = match (u32::try_from(w), u32::try_from(h)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return Err(err(format!("data window {w}x{h} is too large"))),
    };
    let channel = desc.name.to_string();
    let stored = match desc.sample_type {
        SampleType::F16 => "half",
        SampleType::F32 => "float",
        SampleType::U32 => "uint",
    };
    let emitter = emitter(header);
    let depth = decode(reader, choice, w, h)
        .map_err(|e| err(format!("bad pixel data: {}", one_line(e))))?;
    let image = DepthImage {
        width,
        height,
        samples: Samples::F64(depth),
    };
    let layout = Layout::Exr {
        part: choice.part,
        channel,
        stored,
        file: std::sync::Arc::from(bytes),
        emitter,
    };
    depth::to_view(name, InputKind::Exr, image, layout, params)
}

/// Bounds the uncompressed size of all parts by the file size.
fn check_sizes(headers: &[Header], file_len: u64) -> Result<(), String> {
    let limit = MAX_EXPANSION
        .saturating_mul(file_len)
        .saturating_add(1 << 20);
    let mut total: u64 = 0;
    for h in headers {
        let px = (h.layer_size.0 as u64).saturating_mul(h.layer_size.1 as u64);
        let per_px: u64 = h
            .channels
            .list
            .iter()
            .map(|c| match c.sample_type {
                SampleType::F16 => 2,
                SampleType::F32 | SampleType::U32 => 4,
            })
            .sum();
        total = total.saturating_add(px.saturating_mul(per_px.max(1)));
        if total > limit {
            return Err(format!(
                "data window {}x{} needs {total} bytes uncompressed, implausible for a file of {file_len} bytes (limit {limit})",
                h.layer_size.0, h.layer_size.1
            ));
        }
    }
    Ok(())
}

/// The finite `v3f` attribute [`depth::EMITTER_ATTRIBUTE`] of `h` (its own,
/// else the file's), if any.
fn emitter(h: &Header) -> Option<[f64; 3]> {
    use ::exr::meta::attribute::{AttributeValue, Text};
    let name = Text::from(depth::EMITTER_ATTRIBUTE);
    let value = h
        .own_attributes
        .other
        .get(&name)
        .or_else(|| h.shared_attributes.other.get(&name))?;
    match value {
        AttributeValue::FloatVec3((x, y, z)) => {
            let e = [f64::from(*x), f64::from(*y), f64::from(*z)];
            e.iter().all(|c| c.is_finite()).then_some(e)
        }
        _ => None,
    }
}

fn part_name(h: &Header) -> Option<String> {
    h.own_attributes.layer_name.as_ref().map(|t| t.to_string())
}

fn channel_index(h: &Header, channel: &str) -> Option<usize> {
    h.channels.list.iter().position(|c| c.name == *channel)
}

/// The channels found in the candidate parts, for messages.
fn channels_found(headers: &[Header], parts: &[usize]) -> String {
    let mut names = Vec::new();
    for &i in parts {
        let prefix = part_name(&headers[i])
            .map_or_else(|| format!("part {i}"), |n| format!("part {i} ({n})"));
        let list: Vec<String> = headers[i]
            .channels
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        names.push(format!("{prefix}: {}", list.join(", ")));
    }
    names.join("; ")
}

/// Picks the part and the channel (module docs).
fn choose(headers: &[Header], params: &ReadParams) -> Result<Choice, String> {
    let parts: Vec<usize> = match &params.part {
        Some(p) => {
            let by_index = p.parse::<usize>().ok().filter(|&i| i < headers.len());
            let by_name = || {
                headers
                    .iter()
                    .position(|h| part_name(h).as_deref() == Some(p.as_str()))
            };
            match by_index.or_else(by_name) {
                Some(i) => vec![i],
                None => {
                    let names: Vec<String> = (0..headers.len())
                        .map(|i| {
                            part_name(&headers[i])
                                .map_or_else(|| i.to_string(), |n| format!("{i} ({n})"))
                        })
                        .collect();
                    return Err(format!("no part {p} (parts: {})", names.join(", ")));
                }
            }
        }
        None => (0..headers.len()).collect(),
    };
    let deep = |i: &usize| headers[*i].deep;
    if parts.iter().all(deep) {
        return Err("deep EXR is not supported".to_string());
    }
    let flat: Vec<usize> = parts.iter().copied().filter(|i| !deep(i)).collect();
    let wanted: Vec<&str> = match &params.channel {
        Some(c) => vec![c.as_str()],
        None => DEFAULT_CHANNELS.to_vec(),
    };
    for name in &wanted {
        for &part in &flat {
            if let Some(channel) = channel_index(&headers[part], name) {
                return Ok(Choice { part, channel });
            }
        }
        // layer-qualified, explicit only: `left.Z` = channel Z of part `left`
        if let (Some(_), Some((layer, channel))) = (&params.channel, name.rsplit_once('.')) {
            for &part in &flat {
                let h = &headers[part];
                if part_name(h).as_deref() == Some(layer)
                    && let Some(channel) = channel_index(h, channel)
                {
                    return Ok(Choice { part, channel });
                }
            }
        }
    }
    if parts.iter().any(deep) && params.part.is_none() && params.channel.is_none() {
        return Err(
            "deep EXR is not supported (and no flat part holds a depth channel)".to_string(),
        );
    }
    Err(format!(
        "no depth channel {} (channels found: {})",
        wanted.join(" or "),
        channels_found(headers, &flat)
    ))
}

/// Decodes the chosen channel of the chosen part (full resolution level only)
/// into `w x h` depths, row-major; pixels of missing blocks stay NaN.
fn decode(
    reader: ::exr::block::reader::Reader<Cursor<&[u8]>>,
    choice: Choice,
    w: usize,
    h: usize,
) -> ::exr::error::Result<Vec<f64>> {
    let mut depth = vec![f64::NAN; w * h];
    let sample_type = reader.headers()[choice.part].channels.list[choice.channel].sample_type;
    let chunks = reader.filter_chunks(false, |_, _, block| {
        block.layer == choice.part && block.level == Vec2(0, 0)
    })?;
    chunks.decompress_sequential(false, |meta, block| {
        let header = &meta.headers[choice.part];
        for line in block.lines(&header.channels) {
            let loc = line.location;
            if loc.channel != choice.channel {
                continue;
            }
            let (x0, y) = (loc.position.0, loc.position.1);
            if y >= h || x0 + loc.sample_count > w {
                return Err(::exr::error::Error::Invalid(
                    "line outside the data window".into(),
                ));
            }
            let row = &mut depth[y * w + x0..y * w + x0 + loc.sample_count];
            match sample_type {
                SampleType::F16 => {
                    for (slot, s) in row.iter_mut().zip(line.read_samples::<f16>()) {
                        *slot = f64::from(s?.to_f32());
                    }
                }
                SampleType::F32 => {
                    for (slot, s) in row.iter_mut().zip(line.read_samples::<f32>()) {
                        *slot = f64::from(s?);
                    }
                }
                SampleType::U32 => {
                    for (slot, s) in row.iter_mut().zip(line.read_samples::<u32>()) {
                        *slot = f64::from(s?);
                    }
                }
            }
        }
        Ok(())
    })?;
    Ok(depth)
}

/// The EXR file `original` with the depth channel (`channel` of part `part`)
/// rewritten where `repaired` differs from `as_read` (both `float64`, row-major,
/// as [`read`] decoded them): each changed value is stored in the channel's own
/// sample type (rounded for `uint`; a value the type cannot hold as a positive
/// finite sample is left out), every other sample of every channel and part is
/// kept as stored, and so are the attributes, compression, tiling and line
/// order. Deep and multi-resolution files are refused.
pub fn encode_repaired(
    original: &[u8],
    part: usize,
    channel: &str,
    as_read: &[f64],
    repaired: &[f64],
) -> Result<Vec<u8>, String> {
    use ::exr::image::FlatSamples;
    use ::exr::meta::BlockDescription;
    use ::exr::meta::attribute::LevelMode;
    use ::exr::prelude::traits::*;
    let headers = ::exr::block::read(Cursor::new(original), false)
        .map_err(|e| format!("cannot read the EXR input again: {}", one_line(e)))?
        .headers()
        .to_vec();
    if headers.iter().any(|h| h.deep) {
        return Err("cannot rewrite an EXR file with deep parts".into());
    }
    if headers.iter().any(
        |h| matches!(h.blocks, BlockDescription::Tiles(t) if t.level_mode != LevelMode::Singular),
    ) {
        return Err("cannot rewrite a mip-mapped or rip-mapped EXR file".into());
    }
    let mut image = ::exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(original))
        .map_err(|e| format!("cannot read the EXR input again: {}", one_line(e)))?;
    let layer = image
        .layer_data
        .get_mut(part)
        .ok_or_else(|| format!("the EXR input has no part {part}"))?;
    let samples = layer
        .channel_data
        .list
        .iter_mut()
        .find(|c| c.name == *channel)
        .map(|c| &mut c.sample_data)
        .ok_or_else(|| format!("part {part} of the EXR input has no channel {channel}"))?;
    let n = match samples {
        FlatSamples::F16(s) => s.len(),
        FlatSamples::F32(s) => s.len(),
        FlatSamples::U32(s) => s.len(),
    };
    if n != as_read.len() || n != repaired.len() {
        return Err(format!(
            "channel {channel} holds {n} samples, the repaired image {}",
            repaired.len()
        ));
    }
    for (i, (&r, &a)) in repaired.iter().zip(as_read).enumerate() {
        if r.to_bits() == a.to_bits() || !(r.is_finite() && r > 0.0) {
            continue;
        }
        match samples {
            FlatSamples::F16(s) => {
                let h = f16::from_f64(r);
                if h.to_f32().is_finite() && h.to_f32() > 0.0 {
                    s[i] = h;
                }
            }
            FlatSamples::F32(s) => {
                let f = r as f32;
                if f.is_finite() && f > 0.0 {
                    s[i] = f;
                }
            }
            FlatSamples::U32(s) => {
                let u = r.round();
                if (1.0..=f64::from(u32::MAX)).contains(&u) {
                    s[i] = u as u32;
                }
            }
        }
    }
    let mut out = Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut out)
        .map_err(|e| format!("cannot encode the EXR file: {}", one_line(e)))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::depth::view_intrinsics;
    use crate::view::Intrinsics;
    use ::exr::meta::attribute::ChannelDescription;
    use ::exr::prelude::SmallVec;

    fn header(w: usize, h: usize, channels: &[&str]) -> Header {
        let list = channels
            .iter()
            .map(|n| ChannelDescription::named(*n, SampleType::F32))
            .collect::<Vec<_>>();
        Header::new("part".into(), (w, h), SmallVec::from_vec(list))
    }

    #[test]
    fn size_bound_scales_with_the_file() {
        let h = header(1000, 1000, &["Z"]); // 4 MB uncompressed
        assert!(check_sizes(std::slice::from_ref(&h), 2000).is_ok());
        let e = check_sizes(std::slice::from_ref(&h), 1000).unwrap_err();
        assert!(e.contains("implausible"), "{e}");
    }

    #[test]
    fn default_channel_order_and_explicit_choice() {
        let hs = [header(2, 2, &["R", "Y"]), header(2, 2, &["depth"])];
        let p = ReadParams::default();
        // `depth` (any part) beats `Y`
        assert_eq!(
            choose(&hs, &p),
            Ok(Choice {
                part: 1,
                channel: 0
            })
        );
        let p = ReadParams {
            channel: Some("R".into()),
            ..ReadParams::default()
        };
        assert_eq!(
            choose(&hs, &p),
            Ok(Choice {
                part: 0,
                channel: 0
            })
        );
    }

    #[test]
    fn intrinsics_fill_only_what_is_missing() {
        let p = ReadParams {
            fy: Some(7.0),
            cx: Some(1.0),
            ..ReadParams::default()
        };
        let k = view_intrinsics(640, 480, &p);
        let d = Intrinsics::from_hfov(640, 480, 60.0);
        assert_eq!(
            k,
            Intrinsics {
                fx: d.fx,
                fy: 7.0,
                cx: 1.0,
                cy: d.cy
            }
        );
    }
}
