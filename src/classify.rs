//! Irregularity and class of a characterized hole (paper eq. 13 and section 5).

use serde::{Deserialize, Serialize};

use crate::characterize::Features;

/// Parameters of the classification stage. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// `artifact` when the score exceeds this.
    pub threshold: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params { threshold: 3.1 }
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

/// Classifies one hole from its features.
pub fn classify(features: &Features, params: &Params) -> Classification {
    let _ = params;
    Classification {
        class: Class::Unclassified,
        score: None,
        irregularity: None,
        reason: features.reason.clone(),
    }
}
