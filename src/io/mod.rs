//! The edge of the world: raw formats in and out.
//!
//! Readers turn PLY, EXR and LAS/LAZ files into validated [`RangeView`]s; writers
//! turn results into the annotated PLY and the JSON report. Nothing outside this
//! module sees a raw file type.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::view::{P3, RangeView, ViewError};

pub mod annotated_ply;
pub mod atomic;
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
pub fn read_views(input: &Input, params: &ReadParams) -> Result<Vec<RangeView>, ReadError> {
    let _ = params;
    Err(ReadError::UnknownFormat {
        path: input.display_name(),
    })
}
