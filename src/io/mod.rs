//! The edge of the world: raw formats in and out.
//!
//! Readers turn PLY, LAS/LAZ and depth images (EXR, 16-bit PNG, PGM, TIFF,
//! `.npy`) into
//! validated [`RangeView`]s; writers
//! turn results into the annotated PLY and the JSON report. Nothing outside this
//! module sees a raw file type.
//!
//! The format of an input is told by its first bytes, never by its name:
//! `ply\n` (or `ply\r\n`) is PLY, `76 2f 31 01` is OpenEXR,
//! `89 50 4e 47 0d 0a 1a 0a` is PNG, `P5`/`P2` is PGM, `II*\0`/`MM\0*` is
//! TIFF, `\x93NUMPY` is `.npy`, `LASF` is LAS or LAZ. Every reader works on the whole input held in
//! memory, so a file and standard input are parsed the same way. See
//! `docs/INPUTS.md` for the formats, parameters and bad-input rules.

use std::borrow::Cow;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::view::{P3, RangeView, ViewError};

pub mod annotated_ply;
pub mod atomic;
pub mod depth;
mod exr;
pub mod intrinsics;
mod las;
pub use las::{
    Layout as LasLayout, batch_points as las_batch_points, check_layout as check_las_layout,
};
pub mod npy;
pub mod pgm;
mod ply;
pub mod png;
pub mod poses;
pub mod report;
pub mod tiff;

/// Where a reader takes its bytes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    /// A file.
    Path(PathBuf),
    /// Standard input (`-`); PLY only.
    Stdin,
}

impl Input {
    /// The name used in messages and reports (`-` for standard input).
    pub fn display_name(&self) -> String {
        match self {
            Input::Path(p) => p.display().to_string(),
            Input::Stdin => "-".to_string(),
        }
    }
}

/// Depth convention of a depth map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthKind {
    /// Distance along the optical axis (default).
    Planar,
    /// Distance along the pixel's ray.
    Radial,
}

impl DepthKind {
    /// The point of pixel `(u, v)` at `metres` of this convention.
    pub fn unproject(self, k: &crate::view::Intrinsics, u: f64, v: f64, metres: f64) -> P3 {
        match self {
            DepthKind::Planar => k.unproject_planar(u, v, metres),
            DepthKind::Radial => k.unproject_radial(u, v, metres),
        }
    }
}

/// Which LAS/LAZ returns are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Returns {
    /// Every return (default).
    #[default]
    All,
    /// Only each pulse's first return (return number 1; 0, which some writers
    /// use for a pulse's only return, counts as first): the surface the pulses
    /// met first, without the returns from inside vegetation below it.
    First,
}

impl Returns {
    fn is_all(&self) -> bool {
        *self == Returns::All
    }
}

/// How LAS/LAZ points are split into views.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplitBy {
    /// One view per file (default).
    None,
    /// One view per point source id.
    Source,
}

/// Reader parameters. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReadParams {
    /// EXR depth channel; default: the first of `Z`, `depth`, `Y`, `R` that exists.
    pub channel: Option<String>,
    /// EXR part (name or index); default: the first part holding the channel.
    pub part: Option<String>,
    /// EXR depth convention (default planar).
    pub depth: DepthKind,
    /// Depths above this are invalid (default: none).
    pub max_depth: Option<f64>,
    /// Horizontal field of view in degrees, for default intrinsics (default 60).
    pub hfov: f64,
    /// Focal length along u in pixels (default from `hfov`).
    pub fx: Option<f64>,
    /// Focal length along v in pixels (default from `hfov`).
    pub fy: Option<f64>,
    /// Principal point column (default (W-1)/2).
    pub cx: Option<f64>,
    /// Principal point row (default (H-1)/2).
    pub cy: Option<f64>,
    /// LAS/LAZ view split (default one view per file).
    pub split_by: SplitBy,
    /// LAS/LAZ returns read (default all). Left out of reports when `all`.
    #[serde(skip_serializing_if = "Returns::is_all")]
    pub returns: Returns,
    /// Sensor position for point inputs (default: the origin).
    pub viewpoint: Option<P3>,
    /// Depth images: metres = value / `depth_scale` (default: the sensor
    /// preset's, else 1000 for integer images and 1 for float images).
    pub depth_scale: Option<f64>,
    /// Depth images: a sensor convention preset (default: none).
    pub sensor: Option<depth::Sensor>,
    /// Depth images: raw values meaning "no reading", besides 0 and non-finite
    /// values (default: none; e.g. 65535).
    pub invalid: Vec<f64>,
    /// 16-bit PGM byte order (default: detected from the data; the netpbm spec
    /// says big-endian, NYU Depth V2 frames are little-endian).
    pub byte_order: Option<depth::ByteOrder>,
    /// Intrinsics file (Open3D JSON, ROS camera_info YAML, COLMAP cameras.txt,
    /// 3x3 text matrix); `fx fy cx cy` given explicitly override it (default: none).
    pub intrinsics: Option<String>,
    /// The parsed `intrinsics` file ([`ReadParams::load_intrinsics`]); not part
    /// of the serialized parameters.
    #[serde(skip)]
    pub loaded_intrinsics: Option<intrinsics::CameraFile>,
}

impl Default for ReadParams {
    fn default() -> Self {
        ReadParams {
            channel: None,
            part: None,
            depth: DepthKind::Planar,
            max_depth: None,
            hfov: 60.0,
            fx: None,
            fy: None,
            cx: None,
            cy: None,
            split_by: SplitBy::None,
            returns: Returns::All,
            viewpoint: None,
            depth_scale: None,
            sensor: None,
            invalid: Vec::new(),
            byte_order: None,
            intrinsics: None,
            loaded_intrinsics: None,
        }
    }
}

impl ReadParams {
    /// Reads and parses the `intrinsics` file, once (a later call with the file
    /// already loaded does nothing).
    pub fn load_intrinsics(&mut self) -> Result<(), intrinsics::IntrinsicsError> {
        if let (Some(path), None) = (&self.intrinsics, &self.loaded_intrinsics) {
            self.loaded_intrinsics = Some(intrinsics::read_file(std::path::Path::new(path))?);
        }
        Ok(())
    }

    /// These parameters with the intrinsics file loaded (a copy only when it
    /// still had to be read); errors name the input `name`.
    pub(crate) fn with_intrinsics_loaded(
        &self,
        name: &str,
    ) -> Result<Cow<'_, ReadParams>, ReadError> {
        if self.intrinsics.is_none() || self.loaded_intrinsics.is_some() {
            return Ok(Cow::Borrowed(self));
        }
        let mut p = self.clone();
        p.load_intrinsics().map_err(|e| ReadError::Intrinsics {
            path: name.to_string(),
            message: e.to_string(),
        })?;
        Ok(Cow::Owned(p))
    }
}

/// Why an input could not be read. Its `Display` is one line naming the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The input.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Not a format lacuna reads or knows.
    #[error(
        "{path}: unknown format (expected PLY, LAS/LAZ, or a depth image: EXR, 16-bit PNG, PGM, TIFF, .npy)"
    )]
    UnknownFormat {
        /// The input.
        path: String,
    },
    /// A format lacuna recognises but does not read; the message says what to do.
    #[error("{path}: {format} is not read by lacuna: {advice}")]
    Unsupported {
        /// The input.
        path: String,
        /// The format recognised.
        format: &'static str,
        /// What to do instead (one line).
        advice: &'static str,
    },
    /// A malformed, hostile or unsuitable depth image (PNG, PGM, TIFF, NPY).
    #[error("{path}: {format}: {message}")]
    Image {
        /// The input.
        path: String,
        /// The image format.
        format: &'static str,
        /// What is wrong (one line).
        message: String,
    },
    /// The intrinsics file cannot be used for this input.
    #[error("{path}: {message}")]
    Intrinsics {
        /// The input.
        path: String,
        /// What is wrong (one line, naming the intrinsics file).
        message: String,
    },
    /// A malformed or hostile PLY file.
    #[error("{path}: PLY: {}{message}", ply_location(.element, .index, .message))]
    Ply {
        /// The input.
        path: String,
        /// The element concerned (`vertex`, `face`, `range_grid`, ...), if any.
        element: Option<String>,
        /// The record of that element, if known (0-based).
        index: Option<u64>,
        /// What is wrong (one line).
        message: String,
    },
    /// A malformed, hostile or unsupported EXR file.
    #[error("{path}: EXR: {message}")]
    Exr {
        /// The input.
        path: String,
        /// What is wrong (one line).
        message: String,
    },
    /// A malformed or hostile LAS/LAZ file.
    #[error("{path}: LAS: {message}")]
    Las {
        /// The input.
        path: String,
        /// What is wrong (one line).
        message: String,
    },
    /// The points do not form a valid view.
    #[error("{path}: {source}")]
    View {
        /// The input.
        path: String,
        /// What is wrong.
        source: ViewError,
    },
}

/// Reads every range view of one input.
///
/// The format is detected from the first bytes ([`detect_format`]); standard input
/// is read to its end first and then parsed like a file.
pub fn read_views(input: &Input, params: &ReadParams) -> Result<Vec<RangeView>, ReadError> {
    let name = input.display_name();
    let bytes = match input {
        Input::Path(p) => std::fs::read(p),
        Input::Stdin => {
            let mut buf = Vec::new();
            std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut buf).map(|_| buf)
        }
    }
    .map_err(|source| ReadError::Io {
        path: name.clone(),
        source,
    })?;
    read_views_from_bytes(&name, bytes, params)
}

/// Reads every range view of an input already held in memory; `name` is used in
/// messages. This is what [`read_views`] does after reading the bytes.
pub fn read_views_from_bytes(
    name: &str,
    bytes: Vec<u8>,
    params: &ReadParams,
) -> Result<Vec<RangeView>, ReadError> {
    match detect_format(&bytes) {
        Some(Format::Ply) => ply::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Exr) => exr::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Png) => png::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Pgm) => pgm::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Tiff) => tiff::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Npy) => npy::read(name, &bytes, params).map(|v| vec![v]),
        Some(Format::Las) => las::read(name, bytes, params),
        None => Err(match unsupported(&bytes) {
            Some((format, advice)) => ReadError::Unsupported {
                path: name.to_string(),
                format,
                advice,
            },
            None => ReadError::UnknownFormat {
                path: name.to_string(),
            },
        }),
    }
}

/// An input format, as told by the first bytes of the input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Starts with `ply\n` or `ply\r\n`.
    Ply,
    /// Starts with the OpenEXR magic number `76 2f 31 01`.
    Exr,
    /// Starts with the PNG signature `89 50 4e 47 0d 0a 1a 0a`.
    Png,
    /// Starts with `P5` or `P2` and whitespace (netpbm graymap).
    Pgm,
    /// Starts with `II*\0` or `MM\0*` (TIFF; `+` for BigTIFF).
    Tiff,
    /// Starts with `\x93NUMPY`.
    Npy,
    /// Starts with `LASF` (LAS or LAZ).
    Las,
}

/// Tells the format from the magic bytes at the start of `bytes` (never from a
/// file name). `None` when no reader recognises them.
///
/// ```
/// use lacuna::io::{detect_format, Format};
/// assert_eq!(detect_format(b"ply\nformat ascii 1.0\n"), Some(Format::Ply));
/// assert_eq!(detect_format(b"LASF...."), Some(Format::Las));
/// assert_eq!(detect_format(b"\x76\x2f\x31\x01...."), Some(Format::Exr));
/// assert_eq!(detect_format(b"\x89PNG\r\n\x1a\n...."), Some(Format::Png));
/// assert_eq!(detect_format(b"P5\n640 480\n65535\n"), Some(Format::Pgm));
/// assert_eq!(detect_format(b"II*\0...."), Some(Format::Tiff));
/// assert_eq!(detect_format(b"\x93NUMPY\x01\x00"), Some(Format::Npy));
/// assert_eq!(detect_format(b"plyx"), None);
/// ```
pub fn detect_format(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        Some(Format::Ply)
    } else if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Some(Format::Exr)
    } else if bytes.starts_with(&png::MAGIC) {
        Some(Format::Png)
    } else if pgm::is_pgm(bytes) {
        Some(Format::Pgm)
    } else if tiff::is_tiff(bytes) {
        Some(Format::Tiff)
    } else if bytes.starts_with(npy::MAGIC) {
        Some(Format::Npy)
    } else if bytes.starts_with(b"LASF") {
        Some(Format::Las)
    } else {
        None
    }
}

/// Formats recognised by their first bytes (or, for text formats, their first
/// meaningful line) that lacuna does not read, with what to do instead.
fn unsupported(bytes: &[u8]) -> Option<(&'static str, &'static str)> {
    let magic: [(&[u8], &'static str, &'static str); 9] = [
        (
            b"\xff\xd8\xff",
            "JPEG",
            "JPEG is 8-bit and lossy, so it cannot hold depth; give the 16-bit PNG (or TIFF, PGM, .npy, EXR) depth frames, not the colour images",
        ),
        (
            b"GIF8",
            "GIF",
            "GIF is 8-bit, so it cannot hold depth; give 16-bit PNG, TIFF, PGM, .npy or EXR depth images",
        ),
        (
            b"BM",
            "BMP",
            "BMP is 8-bit colour, so it cannot hold depth; give 16-bit PNG, TIFF, PGM, .npy or EXR depth images",
        ),
        (
            b"\x89HDF\r\n\x1a\n",
            "HDF5",
            "export the depth frames from the HDF5 file as 16-bit PNG or .npy (e.g. with h5py) and give those",
        ),
        (
            b"ASTM-E57",
            "E57",
            "convert the scans to PLY (e.g. CloudCompare: File > Save as PLY, one file per scan) and give those",
        ),
        (
            b"OFF\n",
            "OFF mesh",
            "convert it to PLY (e.g. MeshLab or Open3D) and give the PLY",
        ),
        (
            b"OFF\r\n",
            "OFF mesh",
            "convert it to PLY (e.g. MeshLab or Open3D) and give the PLY",
        ),
        (
            b"solid ",
            "STL mesh",
            "convert it to PLY (e.g. MeshLab or Open3D) and give the PLY",
        ),
        (
            b"RIFF",
            "RIFF (WebP?)",
            "WebP and other RIFF images cannot hold 16-bit depth; give 16-bit PNG, TIFF, PGM, .npy or EXR depth images",
        ),
    ];
    if let Some((_, f, a)) = magic.iter().find(|(m, _, _)| bytes.starts_with(m)) {
        return Some((f, a));
    }
    let head = &bytes[..bytes.len().min(4096)];
    let text = std::str::from_utf8(head).ok().or_else(|| {
        // a multi-byte character cut at 4096
        std::str::from_utf8(&head[..head.len().saturating_sub(3)]).ok()
    })?;
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))?;
    let word = first.split_whitespace().next().unwrap_or("");
    if text.trim_start().starts_with("# .PCD") || matches!(word, "VERSION" | "FIELDS") {
        return Some((
            "PCD (PCL point cloud)",
            "convert it to PLY (pcl_pcd2ply in.pcd out.ply, or Open3D) and give the PLY",
        ));
    }
    if matches!(
        word,
        "v" | "vn" | "vt" | "f" | "o" | "g" | "mtllib" | "usemtl" | "s"
    ) {
        return Some((
            "OBJ mesh",
            "convert it to PLY (e.g. MeshLab, Blender or Open3D: o3d.io.write_triangle_mesh('out.ply', o3d.io.read_triangle_mesh('in.obj'))) and give the PLY; a range mesh keeps its holes, a complete model needs --outer none",
        ));
    }
    None
}

/// Makes a message from a dependency fit on one line.
pub(crate) fn one_line(message: impl std::fmt::Display) -> String {
    message
        .to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// `element <name>[ record <index>]: ` for [`ReadError::Ply`], unless the
/// message already starts by naming the element.
fn ply_location(element: &Option<String>, index: &Option<u64>, message: &str) -> String {
    match (element, index) {
        (Some(e), Some(i)) => format!("element {e} record {i}: "),
        (Some(e), None) if !message.starts_with(&format!("element {e} ")) => {
            format!("element {e}: ")
        }
        _ => String::new(),
    }
}
