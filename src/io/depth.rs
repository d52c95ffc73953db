//! Depth images: the raw raster every depth-image reader decodes to, the sensor
//! conventions that turn its values into metres, and the conversion into an
//! organized [`RangeView`].
//!
//! * A [`DepthImage`] is `width x height` raw samples, row-major (row 0 = the
//!   first row of the file), as stored: `u16` for integer images, `f32`/`f64`
//!   for float images. Writers of repaired depth images start from it too.
//! * Metres come from the raw value through [`DepthDecoding`]: a [`Sensor`]
//!   preset or `depth_scale` (metres = value / scale; default 1000 for integer
//!   images, 1 for float images).
//! * Invalid: raw 0, non-finite, any raw value listed in `invalid`, a decoded
//!   depth `<= 0` or above `max_depth`. Invalid pixels are counted, not kept.
//! * Pixel `(u, v)` = (column, row), unprojected with the view's pinhole
//!   intrinsics ([`view_intrinsics`]: explicit `fx fy cx cy`, else the
//!   `--intrinsics` file, else `hfov`).

use serde::{Deserialize, Serialize};

use super::{DepthKind, ReadError, ReadParams};
use crate::view::{InputKind, Intrinsics, RangeView, ViewBuilder};

/// The usual depth conventions of RGB-D sensors and datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sensor {
    /// TUM RGB-D: metres = value / 5000.
    Tum,
    /// Redwood: millimetres (value / 1000).
    Redwood,
    /// Intel RealSense at its default depth unit: millimetres.
    Realsense,
    /// Kinect (v1/v2, Azure) frames as most datasets store them: millimetres.
    Kinect,
    /// SUN RGB-D / SUN3D: the 16 bits rotated right by 3, `(d >> 3) | (d << 13)`,
    /// then millimetres.
    Sun,
    /// NYU Depth V2 raw Kinect disparity: metres = 351.3 / (1092.5 - d); 2047 is
    /// invalid.
    NyuRaw,
    /// KITTI depth completion: metres = value / 256.
    Kitti,
    /// Microsoft 7-Scenes: millimetres, 65535 is invalid (as well as 0).
    SevenScenes,
}

impl Sensor {
    /// Every preset, with its command-line name.
    pub const ALL: [(Sensor, &'static str); 8] = [
        (Sensor::Tum, "tum"),
        (Sensor::Redwood, "redwood"),
        (Sensor::Realsense, "realsense"),
        (Sensor::Kinect, "kinect"),
        (Sensor::Sun, "sun"),
        (Sensor::NyuRaw, "nyu-raw"),
        (Sensor::Kitti, "kitti"),
        (Sensor::SevenScenes, "7scenes"),
    ];

    /// The preset's scale (metres = value / scale), `None` for `nyu-raw`, whose
    /// values are disparities.
    pub fn scale(self) -> Option<f64> {
        match self {
            Sensor::Tum => Some(5000.0),
            Sensor::Redwood
            | Sensor::Realsense
            | Sensor::Kinect
            | Sensor::Sun
            | Sensor::SevenScenes => Some(1000.0),
            Sensor::NyuRaw => None,
            Sensor::Kitti => Some(256.0),
        }
    }

    /// The emitter's position relative to the depth camera, camera coordinates
    /// (metres), for the shadow cues of [`crate::characterize::acquisition`];
    /// `None` where the convention covers several sensors or it was not measured.
    /// Measured on real frames (docs/ALGORITHM.md, "Acquisition cues"): in
    /// 7-Scenes and TUM frames (Kinect v1) the gaps beside depth steps whose
    /// nearer side is on the right (+x) have 0.6-0.85 of the width a 7.5 cm
    /// projector at +x predicts (near edges fatten by a few pixels); those with
    /// the nearer side on the left are 4-8 times wider than any 7.5 cm shadow.
    ///
    /// ```
    /// use lacuna::io::depth::Sensor;
    /// assert_eq!(Sensor::SevenScenes.baseline(), Some([0.075, 0.0, 0.0]));
    /// assert_eq!(Sensor::Kitti.baseline(), None);
    /// ```
    pub fn baseline(self) -> Option<[f64; 3]> {
        match self {
            Sensor::SevenScenes | Sensor::Tum => Some([0.075, 0.0, 0.0]),
            Sensor::Redwood
            | Sensor::Realsense
            | Sensor::Kinect
            | Sensor::Sun
            | Sensor::NyuRaw
            | Sensor::Kitti => None,
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        Sensor::ALL
            .iter()
            .find(|(s, _)| *s == self)
            .map_or("?", |(_, n)| n)
    }
}

impl std::str::FromStr for Sensor {
    type Err = String;
    /// ```
    /// use lacuna::io::depth::Sensor;
    /// assert_eq!("tum".parse::<Sensor>(), Ok(Sensor::Tum));
    /// assert_eq!("nyu-raw".parse::<Sensor>(), Ok(Sensor::NyuRaw));
    /// assert!("asus".parse::<Sensor>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Sensor, String> {
        Sensor::ALL
            .iter()
            .find(|(_, n)| n.eq_ignore_ascii_case(s))
            .map(|(p, _)| *p)
            .ok_or_else(|| {
                let names: Vec<&str> = Sensor::ALL.iter().map(|(_, n)| *n).collect();
                format!(
                    "unknown sensor '{s}' (expected one of {})",
                    names.join(", ")
                )
            })
    }
}

/// Byte order of 16-bit samples where a format leaves it open in practice (PGM).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ByteOrder {
    /// Most significant byte first (the netpbm spec).
    Big,
    /// Least significant byte first.
    Little,
}

impl std::str::FromStr for ByteOrder {
    type Err = String;
    fn from_str(s: &str) -> Result<ByteOrder, String> {
        match s {
            "big" => Ok(ByteOrder::Big),
            "little" => Ok(ByteOrder::Little),
            other => Err(format!(
                "unknown byte order '{other}' (expected big or little)"
            )),
        }
    }
}

/// The raw samples of a depth image, as stored in the file.
#[derive(Clone, PartialEq)]
pub enum Samples {
    /// 16-bit unsigned integers (PNG, PGM, TIFF, `.npy` `<u2`).
    U16(Vec<u16>),
    /// 32-bit floats (TIFF, `.npy` `<f4`).
    F32(Vec<f32>),
    /// 64-bit floats (`.npy` `<f8`).
    F64(Vec<f64>),
}

impl std::fmt::Debug for Samples {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]", self.type_name(), self.len())
    }
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Samples::U16(s) => s.len(),
            Samples::F32(s) => s.len(),
            Samples::F64(s) => s.len(),
        }
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the samples are integers (default scale 1000) rather than floats
    /// (default scale 1).
    pub fn is_integer(&self) -> bool {
        matches!(self, Samples::U16(_))
    }

    /// Sample `i` as a number.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Samples::U16(s) => f64::from(s[i]),
            Samples::F32(s) => f64::from(s[i]),
            Samples::F64(s) => s[i],
        }
    }

    /// The sample type's name (`uint16`, `float32`, `float64`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Samples::U16(_) => "uint16",
            Samples::F32(_) => "float32",
            Samples::F64(_) => "float64",
        }
    }
}

/// A decoded depth image: raw samples, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width x height` samples; sample of pixel `(u, v)` at `v * width + u`.
    pub samples: Samples,
}

/// How a depth image was stored: what a writer needs to write a repaired image
/// in the input's own form.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "format", rename_all = "snake_case")]
pub enum Layout {
    /// 16-bit grayscale PNG.
    Png,
    /// 16-bit PGM.
    Pgm {
        /// The header's maximum value.
        maxval: u16,
        /// Samples stored little-endian (against the netpbm spec; NYU Depth V2).
        little_endian: bool,
        /// Whether the byte order was detected from the data (not given).
        detected: bool,
        /// Plain (ascii, `P2`) rather than raw (`P5`).
        ascii: bool,
    },
    /// TIFF, first image of the file.
    Tiff,
    /// NumPy `.npy`.
    Npy {
        /// The dtype as in the header (`<u2`, `<f4`, `>f8`...).
        descr: String,
        /// Column-major storage.
        fortran_order: bool,
    },
    /// OpenEXR: the part and channel the depth came from.
    Exr {
        /// Part index.
        part: usize,
        /// Channel name.
        channel: String,
        /// The channel's sample type as stored (`half`, `float`, `uint`); the
        /// samples are read as `float64`.
        stored: &'static str,
        /// The file as read: a repaired image is this file with the depth
        /// channel's filled pixels replaced (every other part, channel and
        /// attribute kept).
        #[serde(skip)]
        file: std::sync::Arc<[u8]>,
        /// The emitter's position relative to the camera (camera coordinates,
        /// metres) as the file records it in the `emitter` attribute (a `v3f`
        /// of the depth's part or of the file; `lacuna synth` writes its
        /// projector there), if it does.
        #[serde(skip_serializing_if = "Option::is_none")]
        emitter: Option<[f64; 3]>,
    },
}

/// The EXR attribute holding the emitter's position relative to the camera
/// (`v3f`, camera coordinates, metres): the depth's part's own, else the file's.
pub const EMITTER_ATTRIBUTE: &str = "emitter";

/// The emitter's position relative to the depth camera (camera coordinates,
/// metres): the one lookup that the acquisition cues and the fill's shadow
/// geometry share. By precedence: `explicit` (`--baseline`), else the one the
/// file records (`source`'s EXR `emitter` attribute), else the `sensor`
/// preset's ([`Sensor::baseline`]); `None` when none knows.
///
/// ```
/// use lacuna::io::depth::{emitter, Sensor};
/// let preset = Some(Sensor::SevenScenes);
/// assert_eq!(emitter(None, None, preset), Some([0.075, 0.0, 0.0]));
/// assert_eq!(emitter(Some([-0.05, 0.0, 0.0]), None, preset), Some([-0.05, 0.0, 0.0]));
/// assert_eq!(emitter(None, None, None), None);
/// ```
pub fn emitter(
    explicit: Option<[f64; 3]>,
    source: Option<&DepthSource>,
    sensor: Option<Sensor>,
) -> Option<[f64; 3]> {
    let recorded = source.and_then(|s| match &s.layout {
        Layout::Exr { emitter, .. } => *emitter,
        _ => None,
    });
    explicit
        .or(recorded)
        .or_else(|| sensor.and_then(Sensor::baseline))
}

impl DepthSource {
    /// The emitter's position relative to the camera (camera coordinates,
    /// metres) with no `--baseline` given: the one the file records (an EXR
    /// `emitter` attribute), else its decoding's `--sensor` preset's
    /// ([`emitter`]); `None` when neither knows.
    pub fn emitter(&self) -> Option<[f64; 3]> {
        emitter(None, Some(self), self.decoding.sensor)
    }
}

/// A depth image as read: raw samples, layout, and the decoding in force.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthSource {
    /// The raw samples.
    pub image: DepthImage,
    /// How they were stored.
    pub layout: Layout,
    /// How they were turned into metres.
    pub decoding: DepthDecoding,
    /// What the metres measure (planar depth or distance along the ray).
    pub kind: DepthKind,
}

/// How raw values become metres ([`DepthDecoding::new`] resolves the presets).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DepthDecoding {
    /// metres = (rotated) value / scale; unused for `nyu-raw`.
    pub scale: f64,
    /// The preset in force, if any.
    pub sensor: Option<Sensor>,
    /// Raw values that mean "no reading", besides 0 and non-finite ones.
    pub invalid: Vec<f64>,
    /// Decoded depths above this are invalid.
    pub max_depth: f64,
}

impl DepthDecoding {
    /// The decoding of an image with integer (`true`) or float samples, from the
    /// parameters: explicit `depth_scale`, else the sensor's, else 1000 for
    /// integer images and 1 for float images.
    pub fn new(params: &ReadParams, integer: bool) -> DepthDecoding {
        let preset = params.sensor.and_then(Sensor::scale);
        let scale = params
            .depth_scale
            .or(preset)
            .unwrap_or(if integer { 1000.0 } else { 1.0 });
        let mut invalid = params.invalid.clone();
        let preset_invalid = match params.sensor {
            Some(Sensor::NyuRaw) => Some(2047.0),
            Some(Sensor::SevenScenes) => Some(65535.0),
            _ => None,
        };
        if let Some(v) = preset_invalid.filter(|v| !invalid.contains(v)) {
            invalid.push(v);
        }
        DepthDecoding {
            scale,
            sensor: params.sensor,
            invalid,
            max_depth: params.max_depth.unwrap_or(f64::INFINITY),
        }
    }

    /// Metres for raw value `raw`, `None` when the pixel is invalid.
    ///
    /// ```
    /// use lacuna::io::ReadParams;
    /// use lacuna::io::depth::{DepthDecoding, Sensor};
    /// let tum = DepthDecoding::new(&ReadParams { sensor: Some(Sensor::Tum), ..ReadParams::default() }, true);
    /// assert_eq!(tum.metres(5000.0), Some(1.0));
    /// assert_eq!(tum.metres(0.0), None);
    /// let sun = DepthDecoding::new(&ReadParams { sensor: Some(Sensor::Sun), ..ReadParams::default() }, true);
    /// assert_eq!(sun.metres(f64::from(1500u16.rotate_left(3))), Some(1.5));
    /// ```
    pub fn metres(&self, raw: f64) -> Option<f64> {
        if raw == 0.0 || !raw.is_finite() || self.invalid.contains(&raw) {
            return None;
        }
        let d = match self.sensor {
            Some(Sensor::NyuRaw) => 351.3 / (1092.5 - raw),
            Some(Sensor::Sun) if (0.0..=65535.0).contains(&raw) && raw.fract() == 0.0 => {
                f64::from((raw as u16).rotate_right(3)) / self.scale
            }
            _ => raw / self.scale,
        };
        (d.is_finite() && d > 0.0 && d <= self.max_depth).then_some(d)
    }
}

impl DepthDecoding {
    /// The raw value that decodes to `metres` (the inverse of
    /// [`DepthDecoding::metres`]), for integer (`true`, rounded to the nearest
    /// 16-bit value) or float samples; `None` when no valid raw value decodes to
    /// it (an integer out of range, or one of the invalid values).
    ///
    /// ```
    /// use lacuna::io::ReadParams;
    /// use lacuna::io::depth::{DepthDecoding, Sensor};
    /// let tum = DepthDecoding::new(&ReadParams { sensor: Some(Sensor::Tum), ..ReadParams::default() }, true);
    /// assert_eq!(tum.raw(1.464, true), Some(7320.0));
    /// let sun = DepthDecoding::new(&ReadParams { sensor: Some(Sensor::Sun), ..ReadParams::default() }, true);
    /// assert_eq!(sun.raw(1.5, true), Some(f64::from(1500u16.rotate_left(3))));
    /// assert_eq!(DepthDecoding::new(&ReadParams::default(), true).raw(70.0, true), None);
    /// ```
    pub fn raw(&self, metres: f64, integer: bool) -> Option<f64> {
        if !(metres.is_finite() && metres > 0.0) {
            return None;
        }
        let value = match self.sensor {
            Some(Sensor::NyuRaw) => 1092.5 - 351.3 / metres,
            _ => metres * self.scale,
        };
        let raw = if integer {
            let r = value.round();
            if !(1.0..=65535.0).contains(&r) {
                return None;
            }
            match self.sensor {
                Some(Sensor::Sun) => f64::from((r as u16).rotate_left(3)),
                _ => r,
            }
        } else {
            value
        };
        self.metres(raw).is_some().then_some(raw)
    }
}

impl DepthSource {
    /// The point of pixel `(u, v)` at `metres` (of this image's [`DepthKind`]),
    /// as the reader unprojects it.
    pub fn unproject(&self, k: &Intrinsics, u: f64, v: f64, metres: f64) -> crate::view::P3 {
        self.kind.unproject(k, u, v, metres)
    }

    /// The raw samples with `values` (`(pixel index, metres)`) written in, and
    /// how many were written; every
    /// other sample is the one read, bit for bit. A value no raw sample can hold
    /// (out of range, above a PGM's maxval, an invalid value) is left out: the
    /// pixel stays as read.
    pub fn repaired(&self, values: &[(u32, f64)]) -> (Samples, usize) {
        let integer = self.image.samples.is_integer();
        let top = match self.layout {
            Layout::Pgm { maxval, .. } => f64::from(maxval),
            _ => f64::INFINITY,
        };
        let mut out = self.image.samples.clone();
        let mut written = 0;
        for &(i, m) in values {
            let i = i as usize;
            let raw = self.decoding.raw(m, integer);
            let Some(raw) = raw.filter(|r| i < out.len() && *r <= top) else {
                continue;
            };
            match &mut out {
                Samples::U16(s) => s[i] = raw as u16,
                Samples::F32(s) => s[i] = raw as f32,
                Samples::F64(s) => s[i] = raw,
            }
            written += 1;
        }
        (out, written)
    }

    /// Encodes `samples` (of this image's size and sample type) in the input's
    /// own format and layout: 16-bit PNG, PGM (byte order and plain/raw as read,
    /// the same maxval), TIFF (same sample type), `.npy` (same dtype and order),
    /// EXR (the file read, with the depth channel's changed samples replaced in
    /// its own sample type: `io::exr::encode_repaired`).
    pub fn encode(&self, samples: Samples) -> Result<Vec<u8>, String> {
        let image = DepthImage {
            width: self.image.width,
            height: self.image.height,
            samples,
        };
        if image.samples.len() != self.image.samples.len()
            || image.samples.type_name() != self.image.samples.type_name()
        {
            return Err("the repaired samples do not match the image read".into());
        }
        match (&self.layout, &image.samples) {
            (Layout::Png, Samples::U16(s)) => super::png::encode_u16(image.width, image.height, s),
            (Layout::Pgm { .. }, _) => super::pgm::encode(&image, &self.layout),
            (Layout::Tiff, _) => super::tiff::encode(&image),
            (Layout::Npy { .. }, _) => super::npy::encode(&image, &self.layout),
            (
                Layout::Exr {
                    part,
                    channel,
                    file,
                    ..
                },
                Samples::F64(s),
            ) => match &self.image.samples {
                Samples::F64(read) => super::exr::encode_repaired(file, *part, channel, read, s),
                _ => Err("the EXR samples were not read as float64".into()),
            },
            (Layout::Exr { .. }, _) => Err("EXR depth samples are float64 once read".into()),
            (Layout::Png, _) => Err("a PNG depth image holds 16-bit samples".into()),
        }
    }
}

/// The intrinsics of a `width x height` view: each of `fx fy cx cy` from the
/// parameters when given, else from the intrinsics file, else from `hfov`
/// ([`Intrinsics::from_hfov`]).
pub fn view_intrinsics(width: u32, height: u32, params: &ReadParams) -> Intrinsics {
    let d = Intrinsics::from_hfov(width, height, params.hfov);
    let f = params.loaded_intrinsics.as_ref().map(|c| c.intrinsics);
    let pick = |given: Option<f64>, file: Option<f64>, dflt: f64| given.or(file).unwrap_or(dflt);
    Intrinsics {
        fx: pick(params.fx, f.map(|k| k.fx), d.fx),
        fy: pick(params.fy, f.map(|k| k.fy), d.fy),
        cx: pick(params.cx, f.map(|k| k.cx), d.cx),
        cy: pick(params.cy, f.map(|k| k.cy), d.cy),
    }
}

/// Checks that the intrinsics file (if any) was made for this image size.
pub(super) fn check_camera_size(
    name: &str,
    width: u32,
    height: u32,
    params: &ReadParams,
) -> Result<(), ReadError> {
    if let Some(c) = &params.loaded_intrinsics
        && let Some([w, h]) = c.size
        && [w, h] != [width, height]
    {
        return Err(ReadError::Intrinsics {
            path: name.to_string(),
            message: format!(
                "the intrinsics file {} is for {w}x{h} images, this one is {width}x{height}",
                c.path
            ),
        });
    }
    Ok(())
}

/// Turns a decoded depth image into its organized view (module docs); the view
/// keeps the raw image ([`RangeView::depth`]).
pub fn to_view(
    name: &str,
    kind: InputKind,
    image: DepthImage,
    layout: Layout,
    params: &ReadParams,
) -> Result<RangeView, ReadError> {
    let params = &params.with_intrinsics_loaded(name)?;
    check_camera_size(name, image.width, image.height, params)?;
    let decoding = DepthDecoding::new(params, image.samples.is_integer());
    let k = view_intrinsics(image.width, image.height, params);
    let (w, h) = (image.width as usize, image.height as usize);
    let mut b = ViewBuilder::new_grid(kind, [0.0; 3], image.width, image.height);
    b.intrinsics(k);
    let depth = metres_of(&decoding, &image.samples);
    b.reserve(depth.iter().filter(|d| !d.is_nan()).count());
    for v in 0..h {
        for u in 0..w {
            let d = depth[v * w + u];
            if d.is_nan() {
                b.count_invalid();
                continue;
            }
            let (uf, vf) = (u as f64, v as f64);
            let p = params.depth.unproject(&k, uf, vf, d);
            b.push_pixel(p, u as u32, v as u32);
        }
    }
    b.depth_source(std::sync::Arc::new(DepthSource {
        image,
        layout,
        decoding,
        kind: params.depth,
    }));
    b.finish().map_err(|source| ReadError::View {
        path: name.to_string(),
        source,
    })
}

/// [`DepthDecoding::metres`] of every sample, NaN where the pixel is invalid
/// (`metres` never gives NaN). A large 16-bit image decodes each of the 65,536
/// raw values once and looks its samples up: the same values, bit for bit.
fn metres_of(decoding: &DepthDecoding, samples: &Samples) -> Vec<f64> {
    let one = |raw: f64| decoding.metres(raw).unwrap_or(f64::NAN);
    match samples {
        Samples::U16(s) if s.len() > 1 << 17 => {
            let table: Vec<f64> = (0..=u16::MAX).map(|r| one(f64::from(r))).collect();
            s.iter().map(|&r| table[usize::from(r)]).collect()
        }
        _ => (0..samples.len()).map(|i| one(samples.get(i))).collect(),
    }
}

/// Largest number of pixel bytes believed for `file_len` compressed bytes:
/// deflate cannot expand more than 1032:1, plus a 1 MiB allowance.
pub(super) fn deflate_limit(file_len: usize) -> u64 {
    1032u64
        .saturating_mul(file_len as u64)
        .saturating_add(1 << 20)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decoding(sensor: Option<Sensor>, scale: Option<f64>, integer: bool) -> DepthDecoding {
        DepthDecoding::new(
            &ReadParams {
                sensor,
                depth_scale: scale,
                ..ReadParams::default()
            },
            integer,
        )
    }

    #[test]
    fn presets_and_defaults() {
        assert_eq!(decoding(None, None, true).metres(1234.0), Some(1.234));
        assert_eq!(decoding(None, None, false).metres(1.25), Some(1.25));
        assert_eq!(
            decoding(Some(Sensor::Tum), None, true).metres(7320.0),
            Some(1.464)
        );
        assert_eq!(
            decoding(Some(Sensor::Kitti), None, true).metres(512.0),
            Some(2.0)
        );
        // explicit scale beats the preset
        assert_eq!(
            decoding(Some(Sensor::Tum), Some(1000.0), true).metres(1500.0),
            Some(1.5)
        );
        for s in [
            Sensor::Redwood,
            Sensor::Realsense,
            Sensor::Kinect,
            Sensor::SevenScenes,
        ] {
            assert_eq!(decoding(Some(s), None, true).metres(2000.0), Some(2.0));
        }
        assert_eq!(
            decoding(Some(Sensor::SevenScenes), None, true).metres(65535.0),
            None
        );
        assert_eq!(
            decoding(Some(Sensor::Kinect), None, true).metres(65535.0),
            Some(65.535)
        );
    }

    #[test]
    fn sun_rotation_and_nyu_disparity() {
        let sun = decoding(Some(Sensor::Sun), None, true);
        // SOURCES.md: min non-zero raw 161, max 64152 decode to 1.06-9.87 m
        for mm in [1060u16, 9870, 1, 8191] {
            let raw = mm.rotate_left(3);
            assert_eq!(sun.metres(f64::from(raw)), Some(f64::from(mm) / 1000.0));
        }
        let nyu = decoding(Some(Sensor::NyuRaw), None, true);
        assert_eq!(nyu.metres(2047.0), None);
        let d = nyu.metres(839.0).unwrap();
        assert!((d - 351.3 / 253.5).abs() < 1e-12);
        // at or past the disparity pole: no depth
        assert_eq!(nyu.metres(1092.5), None);
        assert_eq!(nyu.metres(1200.0), None);
    }

    #[test]
    fn invalid_values_and_max_depth() {
        let d = DepthDecoding::new(
            &ReadParams {
                invalid: vec![65535.0],
                max_depth: Some(3.0),
                ..ReadParams::default()
            },
            true,
        );
        assert_eq!(d.metres(65535.0), None);
        assert_eq!(d.metres(0.0), None);
        assert_eq!(d.metres(3001.0), None);
        assert_eq!(d.metres(3000.0), Some(3.0));
        let f = decoding(None, None, false);
        assert_eq!(f.metres(f64::NAN), None);
        assert_eq!(f.metres(-1.0), None);
    }
}
