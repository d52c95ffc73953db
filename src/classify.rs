//! Irregularity and class of a characterized hole (paper eq. 13 and section 5).
//!
//! `I = |SI| (S_tau + S_T)`; where the context shape index is undefined (planar
//! context, or no cluster large enough) `I = S_T`. In the paper profile the score is
//! `I`, and a hole is an `artifact` when the score exceeds the threshold, an
//! `opening` otherwise. A hole whose features carry a reason (too short for the
//! windows, empty context) is `unclassified` with that reason.

use serde::{Deserialize, Serialize};

use crate::characterize::Features;

/// Parameters of the classification stage. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// `artifact` when the score exceeds this (default 0.0168: `lacuna calibrate`
    /// on the labeled benchmark's training scenes, EXR and PLY pooled, with the
    /// shipped characterization defaults; docs/BENCHMARK.md has the command. The
    /// paper's 3.1 belongs to its data and estimator: every score of the benchmark
    /// is below it).
    pub threshold: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params { threshold: 0.0168 }
    }
}

/// The class of a hole.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Caused by acquisition: to be repaired.
    Artifact,
    /// Part of the object: to be kept.
    Opening,
    /// Could not be characterized (see the reason).
    Unclassified,
}

/// The decision for one hole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classification {
    /// The class.
    pub class: Class,
    /// The number the threshold is applied to (higher means artifact).
    pub score: Option<f64>,
    /// `I = |SI| (S_tau + S_T)`, or `S_T` when SI is undefined.
    pub irregularity: Option<f64>,
    /// Why the hole is unclassified.
    pub reason: Option<String>,
}

/// The irregularity `I = |SI| (S_tau + S_T)`, or `S_T` when `SI` is undefined;
/// `None` when an entropy is missing.
///
/// ```
/// use lacuna::characterize::Features;
/// use lacuna::classify::irregularity;
/// let f = Features { torsion_entropy: Some(1.0), tangent_entropy: Some(2.0),
///                    shape_index: Some(-0.5), ..Features::default() };
/// assert_eq!(irregularity(&f), Some(1.5));
/// let planar = Features { shape_index: None, ..f };
/// assert_eq!(irregularity(&planar), Some(2.0));
/// ```
pub fn irregularity(features: &Features) -> Option<f64> {
    let s_t = features.tangent_entropy?;
    let i = match features.shape_index {
        Some(si) => si.abs() * (features.torsion_entropy? + s_t),
        None => s_t,
    };
    i.is_finite().then_some(i)
}

/// Classifies one hole from its features.
///
/// ```
/// use lacuna::characterize::Features;
/// use lacuna::classify::{classify, Class, Params};
/// let f = Features { torsion_entropy: Some(3.0), tangent_entropy: Some(2.0),
///                    shape_index: Some(1.0), ..Features::default() };
/// let c = classify(&f, &Params::default());
/// assert_eq!(c.class, Class::Artifact);
/// assert_eq!(c.score, Some(5.0));
/// let short = Features { reason: Some("too short".into()), ..Features::default() };
/// assert_eq!(classify(&short, &Params::default()).class, Class::Unclassified);
/// ```
pub fn classify(features: &Features, params: &Params) -> Classification {
    let unclassified = |reason: String| Classification {
        class: Class::Unclassified,
        score: None,
        irregularity: None,
        reason: Some(reason),
    };
    if let Some(reason) = &features.reason {
        return unclassified(reason.clone());
    }
    let Some(i) = irregularity(features) else {
        return unclassified("entropies missing or not finite".into());
    };
    let class = if i > params.threshold {
        Class::Artifact
    } else {
        Class::Opening
    };
    Classification {
        class,
        score: Some(i),
        irregularity: Some(i),
        reason: None,
    }
}
