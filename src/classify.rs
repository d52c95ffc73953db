//! Irregularity and class of a characterized hole (paper eq. 13 and section 5).
//!
//! `I = |SI| (S_tau + S_T)`; where the context shape index is undefined (planar
//! context, or no cluster large enough) `I = S_T`. Two profiles:
//!
//! * `model` (default): the score is the artifact probability of a logistic
//!   model over the paper's features and the physical cues ([`crate::model`]),
//!   after the class prior of the setting ([`Params::opening_prior`]), and
//!   `artifact` when it exceeds the threshold in force ([`Params::model_threshold`],
//!   else the model's own); the decision lists its top contributing features;
//! * `paper`: the score is `I`, `artifact` when it exceeds [`Params::threshold`].
//!
//! A hole whose features carry a reason (too short for the windows, empty
//! context) is `unclassified` with that reason, in both profiles.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::characterize::Features;
pub use crate::characterize::irregularity;
use crate::model::{self, Model, ModelError};
use crate::outcome::Contribution;
pub use crate::outcome::{Class, Classification};

/// Which classifier decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// The logistic model over paper features and physical cues (default).
    #[default]
    Model,
    /// The paper's irregularity against [`Params::threshold`].
    Paper,
}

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
    /// Which classifier decides (default `model`).
    pub profile: Profile,
    /// Model file of the `model` profile (default none: the built-in model,
    /// `src/model/default.json`).
    pub model: Option<String>,
    /// Model profile: `artifact` when the score exceeds this (default none: the
    /// model file's own threshold, 0.5 for the shipped model, whose fit is
    /// class-balanced). `lacuna calibrate --write-config` on reports of the model
    /// profile writes it.
    pub model_threshold: Option<f64>,
    /// Model profile: the share of openings among the holes of the setting, a
    /// class prior in (0, 1) (default none: the training data's balance, 0.5).
    /// The model's log-odds move by `logit(0.5) - logit(prior)`, so a prior
    /// of 0.1 (room-scale RGB-D frames, where nearly every hole is an artifact)
    /// adds ln 9 = 2.2 toward artifact; the score reported is the probability
    /// after the prior.
    pub opening_prior: Option<f64>,
    /// The model read from `model` ([`Params::load_model`]); not serialized.
    #[serde(skip)]
    pub loaded: Option<Arc<Model>>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            threshold: 0.0168,
            profile: Profile::Model,
            model: None,
            model_threshold: None,
            opening_prior: None,
            loaded: None,
        }
    }
}

impl Params {
    /// Reads the model file named by `model`, if any and not read yet.
    pub fn load_model(&mut self) -> Result<(), ModelError> {
        if let (Some(path), None) = (&self.model, &self.loaded) {
            self.loaded = Some(Arc::new(Model::from_file(std::path::Path::new(path))?));
        }
        Ok(())
    }

    /// The log-odds shift of [`Params::opening_prior`]: `ln((1 - prior) / prior)`
    /// (0 without a prior).
    ///
    /// ```
    /// let p = lacuna::classify::Params { opening_prior: Some(0.1), ..Default::default() };
    /// assert!((p.prior_shift() - 9f64.ln()).abs() < 1e-12);
    /// assert_eq!(lacuna::classify::Params::default().prior_shift(), 0.0);
    /// ```
    pub fn prior_shift(&self) -> f64 {
        self.opening_prior.map_or(0.0, |p| ((1.0 - p) / p).ln())
    }

    /// The class threshold in force in the model profile:
    /// [`Params::model_threshold`], else the model's own.
    pub fn model_threshold_for(&self, model: &Model) -> f64 {
        self.model_threshold.unwrap_or(model.threshold)
    }

    /// The model of the `model` profile: the loaded file, else the built-in one.
    pub fn active_model(&self) -> Result<&Model, ModelError> {
        match (&self.loaded, &self.model) {
            (Some(m), _) => Ok(m),
            (None, None) => Model::builtin(),
            (None, Some(p)) => Err(ModelError::Invalid(format!("model file {p} not loaded"))),
        }
    }
}

/// Classifies one hole from its features.
///
/// ```
/// use lacuna::characterize::Features;
/// use lacuna::classify::{classify, Class, Params, Profile};
/// let f = Features { torsion_entropy: Some(3.0), tangent_entropy: Some(2.0),
///                    shape_index: Some(1.0), ..Features::default() };
/// let paper = Params { profile: Profile::Paper, ..Params::default() };
/// let c = classify(&f, &paper);
/// assert_eq!(c.class, Class::Artifact);
/// assert_eq!(c.score, Some(5.0));
/// let p = classify(&f, &Params::default()).score.unwrap(); // the model's probability
/// assert!((0.0..=1.0).contains(&p));
/// let short = Features { reason: Some("too short".into()), ..Features::default() };
/// assert_eq!(classify(&short, &Params::default()).class, Class::Unclassified);
/// ```
pub fn classify(features: &Features, params: &Params) -> Classification {
    let unclassified = |reason: String| Classification {
        class: Class::Unclassified,
        score: None,
        irregularity: None,
        reason: Some(reason),
        explanation: Vec::new(),
    };
    if let Some(reason) = &features.reason {
        return unclassified(reason.clone());
    }
    let Some(i) = irregularity(features) else {
        return unclassified("entropies missing or not finite".into());
    };
    let (score, threshold, explanation) = match params.profile {
        Profile::Paper => (i, params.threshold, Vec::new()),
        Profile::Model => {
            let m = match params.active_model() {
                Ok(m) => m,
                Err(e) => return unclassified(e.to_string()),
            };
            let shift = params.prior_shift();
            let p = m.predict_shifted(&model::feature_vector(features), shift);
            let mut explanation = p.explanation;
            if shift != 0.0 {
                explanation.push(Contribution {
                    feature: "opening_prior".into(),
                    value: params.opening_prior,
                    contribution: shift,
                });
                model::sort_contributions(&mut explanation);
                explanation.truncate(model::TOP_CONTRIBUTIONS);
            }
            (p.probability, params.model_threshold_for(m), explanation)
        }
    };
    let class = if score > threshold {
        Class::Artifact
    } else {
        Class::Opening
    };
    Classification {
        class,
        score: Some(score),
        irregularity: Some(i),
        reason: None,
        explanation,
    }
}
