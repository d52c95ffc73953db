//! The edge of the world: raw formats in and out.
//!
//! Readers turn PLY, EXR and LAS/LAZ files into validated [`RangeView`]s; writers
//! turn results into the annotated PLY and the JSON report. Nothing outside this
//! module sees a raw file type.
//!
//! The format of an input is told by its first bytes, never by its name:
//! `ply\n` (or `ply\r\n`) is PLY, `76 2f 31 01` is OpenEXR,
//! `LASF` is LAS or LAZ. Every reader works on the whole input held in
//! memory, so a file and standard input are parsed the same way. See
//! `docs/INPUTS.md` for the formats, parameters and bad-input rules.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::view::{P3, RangeView, ViewError};

pub mod annotated_ply;
pub mod atomic;
mod exr;
mod las;
mod ply;
pub mod report;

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
    /// Sensor position for point inputs (default: the origin).
    pub viewpoint: Option<P3>,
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
            viewpoint: None,
        }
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
    /// Not a PLY, EXR or LAS/LAZ file.
    #[error("{path}: unknown format (expected PLY, EXR or LAS/LAZ)")]
    UnknownFormat {
        /// The input.
        path: String,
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
        Some(Format::Las) => las::read(name, bytes, params),
        None => Err(ReadError::UnknownFormat {
            path: name.to_string(),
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
/// assert_eq!(detect_format(b"plyx"), None);
/// ```
pub fn detect_format(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        Some(Format::Ply)
    } else if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Some(Format::Exr)
    } else if bytes.starts_with(b"LASF") {
        Some(Format::Las)
    } else {
        None
    }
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
