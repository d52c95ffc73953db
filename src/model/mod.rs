//! The hole classifier: logistic regression over standardized features (the
//! paper's and the physical cues of [`crate::characterize::cues`]), with a
//! per-hole explanation.
//!
//! * [`feature_vector`]: the named features of a characterized hole, as reported
//!   in the JSON hole object's `features`.
//! * [`Model`]: a small human-readable JSON file (feature names, transforms,
//!   means and scales, coefficients, intercept, threshold, training provenance);
//!   [`Model::builtin`] is `src/model/default.json`, compiled into the binary.
//! * [`Model::predict`]: artifact probability and the top contributions.
//! * [`train`]: fitting a model on labeled reports (`lacuna train`).

pub mod train;

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::characterize::{Features, irregularity};
pub use crate::outcome::{Contribution, FeatureValues};

/// The model file format this build reads and writes.
pub const FORMAT: &str = "lacuna-logistic-1";

/// The shipped model, compiled in.
pub const DEFAULT_JSON: &str = include_str!("default.json");

/// Standardized values are clipped to `[-Z_CLIP, Z_CLIP]`: a hole far outside
/// the training data moves the decision by at most `Z_CLIP` times a coefficient
/// per feature instead of extrapolating without bound.
pub const Z_CLIP: f64 = 4.0;

/// Contributions listed per hole in the report's `explanation`.
pub const TOP_CONTRIBUTIONS: usize = 5;

/// Every feature a hole reports, in report order.
pub const FEATURE_NAMES: [&str; 29] = [
    "torsion_entropy",
    "tangent_entropy",
    "abs_shape_index",
    "irregularity",
    "torsion_entropy_64",
    "tangent_entropy_64",
    "nearer_share",
    "farther_share",
    "median_range_diff",
    "island_range_diff",
    "perimeter",
    "area",
    "angular_perimeter",
    "angular_area",
    "compactness",
    "convexity",
    "roughness_1",
    "roughness_4",
    "roughness_16",
    "turning_3d",
    "planarity",
    "depth_spread",
    "continuity",
    "step_share",
    "far_rim",
    "shadow_side",
    "shadow_fit",
    "shadow_width",
    "incidence",
];

/// Features whose missing value means "no relation observed" and is filled with
/// 0 rather than the training mean (no ray hit, no island).
pub const ZERO_FILLED: [&str; 2] = ["median_range_diff", "island_range_diff"];

/// The named features of a characterized hole.
///
/// ```
/// use lacuna::characterize::Features;
/// let f = Features { tangent_entropy: Some(2.0), ..Features::default() };
/// let v = lacuna::model::feature_vector(&f);
/// assert_eq!(v.get("tangent_entropy"), Some(2.0));
/// assert_eq!(v.get("irregularity"), Some(2.0)); // planar: I = S_T
/// assert_eq!(v.0.len(), lacuna::model::FEATURE_NAMES.len());
/// ```
pub fn feature_vector(f: &Features) -> FeatureValues {
    let c = &f.cues;
    let a = &f.acquisition;
    let values = [
        f.torsion_entropy,
        f.tangent_entropy,
        f.shape_index.map(f64::abs),
        irregularity(f),
        c.torsion_entropy_64,
        c.tangent_entropy_64,
        c.nearer_share,
        c.farther_share,
        c.median_range_diff,
        c.island_range_diff,
        c.perimeter,
        c.area,
        c.angular_perimeter,
        c.angular_area,
        c.compactness,
        c.convexity,
        c.roughness_1,
        c.roughness_4,
        c.roughness_16,
        c.turning_3d,
        c.planarity,
        c.depth_spread,
        a.continuity,
        a.step_share,
        a.far_rim,
        a.shadow_side,
        a.shadow_fit,
        a.shadow_width,
        a.incidence,
    ];
    FeatureValues(
        FEATURE_NAMES
            .iter()
            .zip(values)
            .map(|(n, v)| (*n, v.filter(|x| x.is_finite())))
            .collect(),
    )
}

/// How a feature is transformed before standardization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Transform {
    /// The value as is.
    Identity,
    /// `ln(max(x, 1e-12))`, for sizes spanning orders of magnitude.
    Log,
}

impl Transform {
    /// Applies the transform.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Transform::Identity => x,
            Transform::Log => x.max(1e-12).ln(),
        }
    }
}

/// One input of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFeature {
    /// A name of [`FEATURE_NAMES`].
    pub name: String,
    /// Transform before standardization.
    pub transform: Transform,
    /// Transformed value used when the feature is missing.
    pub fill: f64,
    /// Training mean of the transformed value.
    pub mean: f64,
    /// Training standard deviation of the transformed value (> 0).
    pub scale: f64,
    /// Coefficient of the standardized value.
    pub coefficient: f64,
}

/// Where a model comes from: enough to retrain it (no date, so that the file is
/// reproducible byte for byte).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Provenance {
    /// What the data is (free text).
    pub note: String,
    /// The training folders, as given to `lacuna train --data`.
    pub data: Vec<String>,
    /// Labeled holes used.
    pub holes: usize,
    /// Of which artifacts.
    pub artifacts: usize,
    /// Of which openings.
    pub openings: usize,
    /// Labels matching no hole.
    pub unmatched: usize,
    /// Labeled holes left out because unclassified (too short, no context).
    pub unscored: usize,
    /// L2 penalty on the standardized coefficients.
    pub l2: f64,
    /// Newton iterations run.
    pub iterations: usize,
    /// ROC AUC of the model on its training data.
    pub training_auc: f64,
    /// Balanced accuracy on the training data at the threshold.
    pub training_balanced_accuracy: f64,
    /// The `lacuna` arguments that fit this model (`train --data ... --features
    /// ... --l2 ... --note ...`, without the output): run from the repository
    /// root with `-o FILE`, they write this file again, byte for byte
    /// (`tests/classifier.rs` checks it for the shipped model).
    pub command: Vec<String>,
}

/// A logistic-regression hole classifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Always [`FORMAT`].
    pub format: String,
    /// The inputs.
    pub features: Vec<ModelFeature>,
    /// Intercept of the linear predictor.
    pub intercept: f64,
    /// `artifact` when the probability exceeds this.
    pub threshold: f64,
    /// Where the model comes from.
    pub training: Provenance,
}

/// Why a model file cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// Not JSON of the model's shape.
    #[error("not a lacuna model: {0}")]
    Parse(String),
    /// Parsed but unusable.
    #[error("invalid model: {0}")]
    Invalid(String),
    /// The file could not be read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// A model's output for one hole.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Artifact probability in [0, 1].
    pub probability: f64,
    /// The [`TOP_CONTRIBUTIONS`] largest contributions by magnitude.
    pub explanation: Vec<Contribution>,
}

fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

impl Model {
    /// Parses and validates a model file's text.
    pub fn from_json(text: &str) -> Result<Model, ModelError> {
        let m: Model = serde_json::from_str(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        m.validate()?;
        Ok(m)
    }

    /// Reads a model file.
    pub fn from_file(path: &std::path::Path) -> Result<Model, ModelError> {
        let file = |message: String| ModelError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| file(e.to_string()))?;
        Model::from_json(&text).map_err(|e| file(e.to_string()))
    }

    /// The shipped model (`src/model/default.json`), parsed once.
    pub fn builtin() -> Result<&'static Model, ModelError> {
        static BUILTIN: OnceLock<Result<Model, ModelError>> = OnceLock::new();
        BUILTIN
            .get_or_init(|| Model::from_json(DEFAULT_JSON))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// Checks the format, the names and that every number is usable.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |m: String| Err(ModelError::Invalid(m));
        if self.format != FORMAT {
            return bad(format!("format '{}', expected '{FORMAT}'", self.format));
        }
        if !(self.intercept.is_finite() && self.threshold > 0.0 && self.threshold < 1.0) {
            return bad("intercept must be finite and threshold in (0, 1)".into());
        }
        for (i, f) in self.features.iter().enumerate() {
            if !FEATURE_NAMES.contains(&f.name.as_str()) {
                return bad(format!("unknown feature '{}'", f.name));
            }
            if self.features[..i].iter().any(|g| g.name == f.name) {
                return bad(format!("feature '{}' listed twice", f.name));
            }
            let ok = [f.fill, f.mean, f.coefficient]
                .iter()
                .all(|v| v.is_finite())
                && f.scale.is_finite()
                && f.scale > 0.0;
            if !ok {
                return bad(format!(
                    "feature '{}': fill, mean, coefficient must be finite and scale positive",
                    f.name
                ));
            }
        }
        Ok(())
    }

    /// Standardized value of input `f` given the raw value (`None`: missing),
    /// clipped to `[-Z_CLIP, Z_CLIP]`.
    pub fn standardize(f: &ModelFeature, value: Option<f64>) -> f64 {
        let x = value
            .filter(|v| v.is_finite())
            .map_or(f.fill, |v| f.transform.apply(v));
        let z = (x - f.mean) / f.scale;
        if z.is_finite() {
            z.clamp(-Z_CLIP, Z_CLIP)
        } else {
            0.0
        }
    }

    /// Artifact probability of a hole and its top contributions.
    ///
    /// ```
    /// use lacuna::model::{Model, FeatureValues};
    /// let m = Model::builtin().unwrap();
    /// let p = m.predict(&FeatureValues::default());
    /// assert!((0.0..=1.0).contains(&p.probability));
    /// ```
    pub fn predict(&self, values: &FeatureValues) -> Prediction {
        self.predict_shifted(values, 0.0)
    }

    /// [`Model::predict`] with `shift` added to the log-odds (a class prior,
    /// [`crate::classify::Params::prior_shift`]); the contributions are the
    /// features' only.
    ///
    /// ```
    /// use lacuna::model::{Model, FeatureValues};
    /// let m = Model::builtin().unwrap();
    /// let v = FeatureValues::default();
    /// let logit = |p: f64| (p / (1.0 - p)).ln();
    /// let (p0, p1) = (m.predict(&v).probability, m.predict_shifted(&v, 2.0).probability);
    /// assert!((logit(p1) - logit(p0) - 2.0).abs() < 1e-9);
    /// ```
    pub fn predict_shifted(&self, values: &FeatureValues, shift: f64) -> Prediction {
        let mut contributions: Vec<Contribution> = self
            .features
            .iter()
            .map(|f| {
                let value = values.get(&f.name);
                Contribution {
                    feature: f.name.clone(),
                    value,
                    contribution: f.coefficient * Model::standardize(f, value),
                }
            })
            .collect();
        let eta =
            self.intercept + shift + contributions.iter().map(|c| c.contribution).sum::<f64>();
        sort_contributions(&mut contributions);
        contributions.truncate(TOP_CONTRIBUTIONS);
        let p = sigmoid(eta);
        Prediction {
            probability: if p.is_finite() { p } else { 0.5 },
            explanation: contributions,
        }
    }

    /// The model as pretty JSON text (what `lacuna train -o` writes).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// Orders contributions by magnitude, largest first (ties by name).
pub fn sort_contributions(contributions: &mut [Contribution]) {
    contributions.sort_by(|a, b| {
        b.contribution
            .abs()
            .total_cmp(&a.contribution.abs())
            .then_with(|| a.feature.cmp(&b.feature))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_model_parses_and_round_trips() {
        let m = Model::builtin().unwrap();
        let back = Model::from_json(&m.to_json()).unwrap();
        assert_eq!(&back, m);
    }

    #[test]
    fn invalid_models_are_rejected() {
        let m = Model::builtin().unwrap().clone();
        let mut bad = m.clone();
        bad.format = "x".into();
        assert!(bad.validate().is_err());
        let mut bad = m.clone();
        if let Some(f) = bad.features.first_mut() {
            f.scale = 0.0;
            assert!(bad.validate().is_err());
        }
        let mut bad = m.clone();
        bad.threshold = 1.0;
        assert!(bad.validate().is_err());
        assert!(Model::from_json("{}").is_err());
        assert!(Model::from_json("not json").is_err());
    }

    #[test]
    fn contributions_are_sorted_and_sum_to_the_log_odds() {
        let f = |name: &str, coefficient: f64| ModelFeature {
            name: name.into(),
            transform: Transform::Identity,
            fill: 0.0,
            mean: 0.0,
            scale: 1.0,
            coefficient,
        };
        let m = Model {
            format: FORMAT.into(),
            features: vec![f("compactness", -1.0), f("nearer_share", 2.0)],
            intercept: 0.5,
            threshold: 0.5,
            training: Provenance::default(),
        };
        let v = FeatureValues(vec![
            ("compactness", Some(1.0)),
            ("nearer_share", Some(1.0)),
        ]);
        let p = m.predict(&v);
        assert_eq!(p.explanation[0].feature, "nearer_share");
        assert_eq!(p.explanation[1].contribution, -1.0);
        assert!((p.probability - sigmoid(1.5)).abs() < 1e-15);
        let missing = m.predict(&FeatureValues::default());
        assert!((missing.probability - sigmoid(0.5)).abs() < 1e-15);
    }
}
