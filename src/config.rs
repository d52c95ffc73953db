//! Every parameter of a run in one place: the [`Config`] composes the `Params`
//! struct of each stage (each with its documented `Default`). It is read from
//! `--config FILE` (JSON), overridden by command-line flags, and written into the
//! report's `params` so that a run can be reproduced.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::{characterize, classify, detect, evidence, fill, io};

/// All parameters of a run. `Default` gives the shipped values.
///
/// ```
/// let c = lacuna::config::Config::default();
/// assert_eq!(c.detect.long_edges.alpha, 3.0);
/// c.validate().unwrap();
/// let json = serde_json::to_string(&c).unwrap();
/// let back: lacuna::config::Config = serde_json::from_str(&json).unwrap();
/// assert_eq!(back, c);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Readers.
    pub read: io::ReadParams,
    /// Triangulation and hole detection.
    pub detect: detect::Params,
    /// Contour characterization.
    pub characterize: characterize::Params,
    /// Irregularity and class.
    pub classify: classify::Params,
    /// Depth-image repair (`--fill`).
    pub fill: fill::Params,
    /// Cross-view evidence (used with `--poses`).
    pub evidence: evidence::Params,
}

/// Largest derivative window half-width `characterize.q`.
pub const MAX_Q: usize = 64;
/// Longest entropy history `characterize.history` (the estimators' cost grows
/// with it; the paper uses 2).
pub const MAX_HISTORY: usize = 16;
/// Most neighbours for `characterize.pca_neighbours` and `min_cluster_size`.
pub const MAX_NEIGHBOURS: usize = 1024;

/// A parameter out of its range, or an unreadable config file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value out of range.
    #[error("invalid parameter {name} = {value}: {why}")]
    Invalid {
        /// Parameter name (as in the report's `params`).
        name: &'static str,
        /// The value given.
        value: String,
        /// The accepted range.
        why: &'static str,
    },
    /// The config file could not be read or parsed.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn check(
    ok: bool,
    name: &'static str,
    value: impl ToString,
    why: &'static str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            name,
            value: value.to_string(),
            why,
        })
    }
}

/// [`check`] that `v`, when given, is a positive finite number.
fn positive(name: &'static str, v: Option<f64>, why: &'static str) -> Result<(), ConfigError> {
    v.map_or(Ok(()), |v| check(v.is_finite() && v > 0.0, name, v, why))
}

const POSITIVE: &str = "must be a positive number";

impl Config {
    /// Reads a JSON config file (as written by `lacuna calibrate --write-config`);
    /// missing fields take their defaults, unknown fields are an error.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        let file_err = |message: String| ConfigError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| file_err(e.to_string()))?;
        let config: Config = serde_json::from_str(&text).map_err(|e| file_err(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let r = &self.read;
        check(
            r.hfov > 0.0 && r.hfov < 180.0,
            "read.hfov",
            r.hfov,
            "must be in (0, 180) degrees",
        )?;
        for (name, v) in [("read.fx", r.fx), ("read.fy", r.fy)] {
            positive(name, v, "must be a positive number of pixels")?;
        }
        for (name, v) in [("read.cx", r.cx), ("read.cy", r.cy)] {
            if let Some(v) = v {
                check(v.is_finite(), name, v, "must be finite")?;
            }
        }
        positive("read.max_depth", r.max_depth, POSITIVE)?;
        positive(
            "read.depth_scale",
            r.depth_scale,
            "must be a positive number (metres = value / scale)",
        )?;
        if let Some(s) = r.depth_scale {
            check(
                r.sensor != Some(io::depth::Sensor::NyuRaw),
                "read.depth_scale",
                s,
                "cannot be combined with sensor nyu-raw (its values are disparities)",
            )?;
        }
        for &v in &r.invalid {
            check(v.is_finite(), "read.invalid", v, "must be finite")?;
        }
        if let Some(vp) = r.viewpoint {
            check(
                vp.iter().all(|c| c.is_finite()),
                "read.viewpoint",
                format!("{vp:?}"),
                "must be finite",
            )?;
        }
        let le = &self.detect.long_edges;
        if let Some(k) = le.k {
            check(
                (1..=crate::mesh::spacing::MAX_K).contains(&k),
                "detect.long_edges.k",
                k,
                "must be between 1 and 8",
            )?;
        }
        check(
            le.alpha.is_finite() && le.alpha > 1.0,
            "detect.long_edges.alpha",
            le.alpha,
            "must be a finite number > 1",
        )?;
        let ch = &self.characterize;
        check(
            (1..=MAX_Q).contains(&ch.q),
            "characterize.q",
            ch.q,
            "must be between 1 and 64",
        )?;
        check(
            (1..=MAX_HISTORY).contains(&ch.history),
            "characterize.history",
            ch.history,
            "must be between 1 and 16",
        )?;
        check(
            (3..=MAX_NEIGHBOURS).contains(&ch.pca_neighbours),
            "characterize.pca_neighbours",
            ch.pca_neighbours,
            "must be between 3 and 1024",
        )?;
        check(
            (1..=MAX_NEIGHBOURS).contains(&ch.min_cluster_size),
            "characterize.min_cluster_size",
            ch.min_cluster_size,
            "must be between 1 and 1024",
        )?;
        check(
            ch.moment_window <= 16,
            "characterize.moment_window",
            ch.moment_window,
            "must be between 0 and 16",
        )?;
        check(
            ch.min_contour_points >= 1,
            "characterize.min_contour_points",
            ch.min_contour_points,
            "must be at least 1",
        )?;
        for (name, v) in [
            ("detect.long_edges.depth_jump", le.depth_jump),
            ("detect.long_edges.max_step", le.max_step),
            ("detect.long_edges.max_edge", le.max_edge),
            ("characterize.weight_sigma", Some(ch.weight_sigma)),
            ("characterize.bin_width", Some(ch.bin_width)),
            (
                "characterize.context_radius_factor",
                Some(ch.context_radius_factor),
            ),
            ("characterize.beta", Some(ch.beta)),
            ("characterize.moment_depth_gate", ch.moment_depth_gate),
            (
                "characterize.growth_radius_factor",
                Some(ch.growth_radius_factor),
            ),
        ] {
            positive(name, v, POSITIVE)?;
        }
        check(
            ch.flatness_tolerance.is_finite() && ch.flatness_tolerance >= 0.0,
            "characterize.flatness_tolerance",
            ch.flatness_tolerance,
            "must be a number >= 0",
        )?;
        check(
            self.classify.threshold.is_finite(),
            "classify.threshold",
            self.classify.threshold,
            "must be finite",
        )?;
        if let Some(b) = self.characterize.baseline {
            check(
                b.iter().all(|c| c.is_finite()),
                "characterize.baseline",
                format!("{b:?}"),
                "must be finite",
            )?;
        }
        let c = &self.classify;
        if let Some(p) = c.opening_prior {
            check(
                p > 0.0 && p < 1.0,
                "classify.opening_prior",
                p,
                "must be a share of openings strictly between 0 and 1",
            )?;
        }
        if let Some(t) = c.model_threshold {
            check(
                t.is_finite(),
                "classify.model_threshold",
                t,
                "must be finite",
            )?;
        }
        check(
            self.detect.holes.min_contour >= 3,
            "detect.holes.min_contour",
            self.detect.holes.min_contour,
            "must be at least 3",
        )?;
        if let Err((name, value, why)) = self.evidence.check() {
            check(false, name, value, why)?;
        }
        Ok(())
    }
}
