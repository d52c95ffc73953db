//! Fitting a [`Model`] on labeled holes (`lacuna train`), and measuring one.
//!
//! Data: folders, each holding JSON reports (`*.json`, `*.jsonl`, as written by
//! `detect --report`; other JSON without `views` is ignored) and labels files
//! (`*.tsv`, the format of [`crate::calibrate`]). Labels are joined with the
//! holes of the reports of their own folder; a hole's `features` object gives
//! the inputs.
//!
//! Fit: every input is transformed, filled where missing ([`super::ZERO_FILLED`]
//! with 0, the others with the training mean) and standardized with the training
//! mean and standard deviation. The class-balanced, L2-penalized log-likelihood
//! (no penalty on the intercept) is maximized by Newton's method (IRLS) with
//! step halving; everything is deterministic.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

use super::{
    FEATURE_NAMES, FORMAT, FeatureValues, Model, ModelFeature, Provenance, Transform, ZERO_FILLED,
};
use crate::calibrate::{self, CalibrateError, Confusion, HoleLabel, LabeledScore};

/// A labeled hole.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Its features.
    pub values: FeatureValues,
    /// Whether it is an artifact.
    pub artifact: bool,
    /// The hole's `contour_points` (for the size-only rule), when reported.
    pub points: Option<f64>,
}

/// The labeled holes of some folders.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabeledSet {
    /// Labeled, classified holes.
    pub samples: Vec<Sample>,
    /// Labels matching no hole.
    pub unmatched: Vec<HoleLabel>,
    /// Labeled holes that are unclassified (no features to learn from).
    pub unscored: Vec<HoleLabel>,
}

/// Why training or loading data failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A file could not be read or parsed.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Labels or reports malformed.
    #[error(transparent)]
    Labels(#[from] CalibrateError),
    /// Not enough data.
    #[error("training needs both classes; got {artifacts} artifacts and {openings} openings")]
    SingleClass {
        /// Artifact samples.
        artifacts: usize,
        /// Opening samples.
        openings: usize,
    },
    /// The Newton system could not be solved.
    #[error("the fit did not converge: {0}")]
    Fit(String),
}

/// Training settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainParams {
    /// Inputs of the model (default [`default_features`]).
    pub features: Vec<&'static str>,
    /// L2 penalty on the standardized coefficients (default 1).
    pub l2: f64,
    /// Newton iterations at most (default 100).
    pub max_iterations: usize,
    /// Probability threshold (default 0.5: the fit is class-balanced).
    pub threshold: f64,
    /// Provenance note.
    pub note: String,
}

/// Every feature except the scene-unit `perimeter` and `area` (which do not
/// carry over between scenes of different scale; their angular versions do).
pub fn default_features() -> Vec<&'static str> {
    FEATURE_NAMES
        .iter()
        .copied()
        .filter(|n| !matches!(*n, "perimeter" | "area"))
        .collect()
}

impl Default for TrainParams {
    fn default() -> Self {
        TrainParams {
            features: default_features(),
            l2: 1.0,
            max_iterations: 100,
            threshold: 0.5,
            note: String::new(),
        }
    }
}

fn transform_of(name: &str) -> Transform {
    match name {
        "angular_perimeter" | "angular_area" | "perimeter" | "area" => Transform::Log,
        _ => Transform::Identity,
    }
}

fn file_err(path: &Path, message: impl ToString) -> TrainError {
    TrainError::File {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// The features of a report's hole object (its `features` field).
pub fn hole_values(hole: &serde_json::Value) -> FeatureValues {
    let f = hole.get("features");
    FeatureValues(
        FEATURE_NAMES
            .iter()
            .map(|n| {
                let v = f.and_then(|f| f.get(*n)).and_then(|v| v.as_f64());
                (*n, v.filter(|x| x.is_finite()))
            })
            .collect(),
    )
}

/// Joins labels with report objects into samples (see [`calibrate::join_labels`]
/// for the shapes); unclassified holes are `unscored`.
pub fn join(labels: &[HoleLabel], reports: &[serde_json::Value]) -> Result<LabeledSet, TrainError> {
    let holes = calibrate::report_holes(reports)?;
    let mut out = LabeledSet::default();
    for l in labels {
        match holes.get(&(l.input.clone(), l.view.clone(), l.hole)) {
            None => out.unmatched.push(l.clone()),
            Some(h) if h.get("class").and_then(|c| c.as_str()) == Some("unclassified") => {
                out.unscored.push(l.clone())
            }
            Some(h) => out.samples.push(Sample {
                values: hole_values(h),
                artifact: l.artifact,
                points: h.get("contour_points").and_then(|v| v.as_f64()),
            }),
        }
    }
    Ok(out)
}

/// Loads one data folder: its reports and labels files, joined.
pub fn load_dir(dir: &Path) -> Result<LabeledSet, TrainError> {
    let mut names: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| file_err(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    names.sort();
    let (mut reports, mut labels) = (Vec::new(), Vec::new());
    let ext = |p: &Path| p.extension().and_then(|e| e.to_str()).map(str::to_owned);
    for p in &names {
        match ext(p).as_deref() {
            Some("json" | "jsonl") => {
                let text = std::fs::read_to_string(p).map_err(|e| file_err(p, e))?;
                // Other JSON files (e.g. a simulator's truth) are not reports.
                if let Ok(objs) = crate::io::report::parse_reports(&text) {
                    reports.extend(objs.into_iter().filter(|o| o.get("views").is_some()));
                }
            }
            Some("tsv") => {
                let text = std::fs::read_to_string(p).map_err(|e| file_err(p, e))?;
                labels.extend(calibrate::parse_labels(&text).map_err(|e| file_err(p, e))?);
            }
            _ => {}
        }
    }
    join(&labels, &reports)
}

/// Loads and concatenates several folders.
pub fn load_dirs<P: AsRef<Path>>(dirs: &[P]) -> Result<LabeledSet, TrainError> {
    let mut all = LabeledSet::default();
    for d in dirs {
        let s = load_dir(d.as_ref())?;
        all.samples.extend(s.samples);
        all.unmatched.extend(s.unmatched);
        all.unscored.extend(s.unscored);
    }
    Ok(all)
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (0.0, 1.0);
    }
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
    let s = v.sqrt();
    (m, if s.is_finite() && s > 1e-12 { s } else { 1.0 })
}

/// Penalized, weighted negative log-likelihood.
fn objective(x: &DMatrix<f64>, y: &[f64], w: &[f64], theta: &DVector<f64>, l2: f64) -> f64 {
    let eta = x * theta;
    let nll: f64 = (0..y.len())
        .map(|i| {
            // log(1 + e^eta) - y eta, stably.
            let e = eta[i];
            let softplus = if e > 0.0 {
                e + (-e).exp().ln_1p()
            } else {
                e.exp().ln_1p()
            };
            w[i] * (softplus - y[i] * e)
        })
        .sum();
    let penalty: f64 = theta.iter().skip(1).map(|b| b * b).sum::<f64>() * l2 / 2.0;
    nll + penalty
}

/// Fits a model on `samples`; `data` names the training folders for the
/// provenance.
pub fn train(
    samples: &[Sample],
    params: &TrainParams,
    data: Vec<String>,
) -> Result<Model, TrainError> {
    let (artifacts, openings) = calibrate::both_classes(samples.iter().map(|s| s.artifact))
        .map_err(|(artifacts, openings)| TrainError::SingleClass {
            artifacts,
            openings,
        })?;
    // Inputs: transform, fill, standardize.
    let mut features = Vec::with_capacity(params.features.len());
    for &name in &params.features {
        let transform = transform_of(name);
        let present: Vec<f64> = samples
            .iter()
            .filter_map(|s| s.values.get(name).map(|v| transform.apply(v)))
            .collect();
        let fill = if ZERO_FILLED.contains(&name) {
            0.0
        } else {
            mean_std(&present).0
        };
        let filled: Vec<f64> = samples
            .iter()
            .map(|s| s.values.get(name).map_or(fill, |v| transform.apply(v)))
            .collect();
        let (mean, scale) = mean_std(&filled);
        features.push(ModelFeature {
            name: name.to_string(),
            transform,
            fill,
            mean,
            scale,
            coefficient: 0.0,
        });
    }
    let (n, d) = (samples.len(), features.len() + 1);
    let mut x = DMatrix::<f64>::zeros(n, d);
    for (i, s) in samples.iter().enumerate() {
        x[(i, 0)] = 1.0;
        for (j, f) in features.iter().enumerate() {
            x[(i, j + 1)] = Model::standardize(f, s.values.get(&f.name));
        }
    }
    let y: Vec<f64> = samples
        .iter()
        .map(|s| f64::from(u8::from(s.artifact)))
        .collect();
    let w: Vec<f64> = samples
        .iter()
        .map(|s| n as f64 / (2.0 * if s.artifact { artifacts } else { openings } as f64))
        .collect();
    let l2 = params.l2.max(0.0);
    let mut theta = DVector::<f64>::zeros(d);
    let mut iterations = 0;
    let mut f_old = objective(&x, &y, &w, &theta, l2);
    for _ in 0..params.max_iterations {
        iterations += 1;
        let eta = &x * &theta;
        let mut grad = DVector::<f64>::zeros(d);
        let mut hess = DMatrix::<f64>::zeros(d, d);
        for i in 0..n {
            let p = super::sigmoid(eta[i]);
            let row = x.row(i).transpose();
            grad += &row * (w[i] * (p - y[i]));
            hess += &row * row.transpose() * (w[i] * p * (1.0 - p));
        }
        for j in 1..d {
            grad[j] += l2 * theta[j];
            hess[(j, j)] += l2;
        }
        hess[(0, 0)] += 1e-9;
        let step = hess
            .clone()
            .cholesky()
            .map(|c| c.solve(&grad))
            .or_else(|| hess.lu().solve(&grad))
            .ok_or_else(|| TrainError::Fit("singular Hessian".into()))?;
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let cand = &theta - &step * t;
            let f_new = objective(&x, &y, &w, &cand, l2);
            if f_new.is_finite() && f_new <= f_old {
                theta = cand;
                f_old = f_new;
                accepted = true;
                break;
            }
            t /= 2.0;
        }
        if !accepted || step.amax() * t < 1e-10 {
            break;
        }
    }
    if theta.iter().any(|v| !v.is_finite()) {
        return Err(TrainError::Fit("non-finite coefficients".into()));
    }
    for (j, f) in features.iter_mut().enumerate() {
        f.coefficient = theta[j + 1];
    }
    let mut model = Model {
        format: FORMAT.into(),
        features,
        intercept: theta[0],
        threshold: params.threshold,
        training: Provenance {
            note: params.note.clone(),
            data,
            holes: n,
            artifacts,
            openings,
            l2,
            iterations,
            ..Provenance::default()
        },
    };
    let e = evaluate(&model, samples);
    model.training.training_auc = e.auc.unwrap_or(0.5);
    model.training.training_balanced_accuracy = e.balanced_accuracy;
    model
        .validate()
        .map_err(|e| TrainError::Fit(e.to_string()))?;
    Ok(model)
}

/// A model's figures on labeled holes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// ROC AUC of the probability (`None` with a single class).
    pub auc: Option<f64>,
    /// Confusion at the model's threshold (artifact = positive).
    pub confusion: Confusion,
    /// Balanced accuracy at the threshold.
    pub balanced_accuracy: f64,
    /// The highest share of artifacts called artifact at a threshold that calls
    /// at least [`OPENING_RECALL`] of the openings opening (chosen on these
    /// samples: a property of the ranking, not of the model's threshold).
    pub artifact_recall_at_opening_recall: Option<f64>,
    /// The best size-only rule on these samples (in-sample, an optimistic bound).
    pub size_rule: Option<SizeRule>,
}

/// The opening recall at which [`Evaluation::artifact_recall_at_opening_recall`]
/// is read (the RGB-D target of issue #13).
pub const OPENING_RECALL: f64 = 0.9;

/// A size-only rule: "artifact if `contour_points` is larger (or smaller) than
/// `threshold`", the better direction with its threshold chosen on the samples
/// it is scored on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SizeRule {
    /// `true`: larger holes are artifacts.
    pub larger_is_artifact: bool,
    /// The contour-point threshold.
    pub threshold: f64,
    /// Balanced accuracy of the rule on the samples.
    pub balanced_accuracy: f64,
}

/// The best size-only rule on `samples` (those with `points`); `None` without
/// both classes.
///
/// ```
/// use lacuna::model::FeatureValues;
/// use lacuna::model::train::{size_rule, Sample};
/// let s = |points: f64, artifact| Sample { values: FeatureValues::default(), artifact, points: Some(points) };
/// let r = size_rule(&[s(10.0, false), s(20.0, false), s(40.0, true), s(50.0, true)]).unwrap();
/// assert!(r.larger_is_artifact && r.threshold == 30.0 && r.balanced_accuracy == 1.0);
/// ```
pub fn size_rule(samples: &[Sample]) -> Option<SizeRule> {
    let scored = |sign: f64| -> Vec<LabeledScore> {
        samples
            .iter()
            .filter_map(|s| {
                s.points.map(|p| LabeledScore {
                    score: sign * p,
                    artifact: s.artifact,
                })
            })
            .collect()
    };
    let larger = calibrate::calibrate(&scored(1.0)).ok()?;
    let smaller = calibrate::calibrate(&scored(-1.0)).ok()?;
    Some(if smaller.balanced_accuracy > larger.balanced_accuracy {
        SizeRule {
            larger_is_artifact: false,
            threshold: -smaller.threshold,
            balanced_accuracy: smaller.balanced_accuracy,
        }
    } else {
        SizeRule {
            larger_is_artifact: true,
            threshold: larger.threshold,
            balanced_accuracy: larger.balanced_accuracy,
        }
    })
}

/// The highest artifact recall among thresholds whose opening recall is at
/// least `min_opening_recall`; `None` without both classes.
///
/// ```
/// use lacuna::calibrate::LabeledScore;
/// use lacuna::model::train::artifact_recall_at;
/// let s = [(0.1, false), (0.2, false), (0.3, true), (0.4, false), (0.9, true)]
///     .map(|(score, artifact)| LabeledScore { score, artifact });
/// // calling all three openings opening needs a threshold >= 0.4: one artifact of two
/// assert_eq!(artifact_recall_at(&s, 1.0), Some(0.5));
/// assert_eq!(artifact_recall_at(&s, 0.6), Some(1.0));
/// ```
pub fn artifact_recall_at(scored: &[LabeledScore], min_opening_recall: f64) -> Option<f64> {
    let artifacts = scored.iter().filter(|s| s.artifact).count();
    let openings = scored.len() - artifacts;
    if artifacts == 0 || openings == 0 {
        return None;
    }
    let mut thresholds: Vec<f64> = scored.iter().map(|s| s.score).collect();
    thresholds.push(f64::NEG_INFINITY);
    let mut best: Option<f64> = None;
    for t in thresholds {
        let c = Confusion::at(scored, t);
        if c.true_negatives as f64 >= min_opening_recall * openings as f64 - 1e-9 {
            let r = c.true_positives as f64 / artifacts as f64;
            best = Some(best.map_or(r, |b: f64| b.max(r)));
        }
    }
    best
}

/// Scores `samples` with `model`.
pub fn evaluate(model: &Model, samples: &[Sample]) -> Evaluation {
    let scored: Vec<LabeledScore> = samples
        .iter()
        .map(|s| LabeledScore {
            score: model.predict(&s.values).probability,
            artifact: s.artifact,
        })
        .collect();
    let confusion = Confusion::at(&scored, model.threshold);
    Evaluation {
        auc: calibrate::auc(&scored),
        confusion,
        balanced_accuracy: confusion.balanced_accuracy(),
        artifact_recall_at_opening_recall: artifact_recall_at(&scored, OPENING_RECALL),
        size_rule: size_rule(samples),
    }
}

/// Separation of one feature alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureAuc {
    /// Feature name.
    pub feature: &'static str,
    /// ROC AUC of the raw value as an artifact score over the holes where it is
    /// present (below 0.5: higher values mean opening).
    pub auc: Option<f64>,
    /// Holes where it is present.
    pub present: usize,
}

/// The AUC of every feature alone.
pub fn feature_aucs(samples: &[Sample]) -> Vec<FeatureAuc> {
    FEATURE_NAMES
        .iter()
        .map(|&feature| {
            let s: Vec<LabeledScore> = samples
                .iter()
                .filter_map(|s| {
                    s.values.get(feature).map(|score| LabeledScore {
                        score,
                        artifact: s.artifact,
                    })
                })
                .collect();
            FeatureAuc {
                feature,
                auc: calibrate::auc(&s),
                present: s.len(),
            }
        })
        .collect()
}

fn fmt_auc(a: Option<f64>) -> String {
    a.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

fn ratio(a: usize, b: usize) -> String {
    format!("{a}/{b}")
}

/// One row of the per-source table: `| set | role | holes | AUC | ... |`.
fn table_row(name: &str, role: &str, model: &Model, samples: &[Sample]) -> String {
    let artifacts = samples.iter().filter(|s| s.artifact).count();
    let e = evaluate(model, samples);
    let c = e.confusion;
    let f3 = |v: Option<f64>| v.map_or_else(|| "-".into(), |v| format!("{v:.3}"));
    let size = e.size_rule.map(|r| r.balanced_accuracy);
    let margin = size.map(|s| e.balanced_accuracy - s);
    format!(
        "| {name} | {role} | {} ({artifacts} / {}) | {} | {:.3} | {} | {} | {} | {} | {} |\n",
        samples.len(),
        samples.len() - artifacts,
        f3(e.auc),
        e.balanced_accuracy,
        ratio(c.true_positives, c.true_positives + c.false_negatives),
        ratio(c.true_negatives, c.true_negatives + c.false_positives),
        f3(e.artifact_recall_at_opening_recall),
        f3(size),
        margin.map_or_else(|| "-".into(), |m| format!("{m:+.3}")),
    )
}

/// The text `lacuna train` prints: a Markdown table with one row per training
/// and held-out folder (the model's AUC, balanced accuracy and calls at its
/// threshold, the artifact recall at [`OPENING_RECALL`], the best size-only rule
/// in-sample and the margin over it), the pooled training row, the AUC of every
/// feature alone on each set, and the coefficients.
pub fn report(
    model: &Model,
    training: &[(String, Vec<Sample>)],
    tests: &[(String, Vec<Sample>)],
) -> String {
    let mut out = format!(
        "| set | role | holes (artifact / opening) | AUC | balanced accuracy (threshold {}) \
         | artifacts called artifact | openings called opening \
         | artifact recall at opening recall >= {OPENING_RECALL:.2} \
         | size rule balanced accuracy (in-sample) | margin |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        model.threshold
    );
    let pooled: Vec<Sample> = training.iter().flat_map(|(_, s)| s.clone()).collect();
    if training.len() > 1 {
        for (name, s) in training {
            out += &table_row(name, "training", model, s);
        }
    }
    out += &table_row("all training", "training", model, &pooled);
    for (name, s) in tests {
        out += &table_row(name, "held out", model, s);
    }
    let training = pooled.as_slice();
    out += "\nfeature AUC alone (artifact = positive; below 0.5: higher means opening)\n";
    out += &format!("{:<20} {:>8}", "feature", "training");
    for (i, _) in tests.iter().enumerate() {
        out += &format!(" {:>8}", format!("test{}", i + 1));
    }
    out += &format!(" {:>12}\n", "coefficient");
    let per: Vec<Vec<FeatureAuc>> = std::iter::once(training)
        .chain(tests.iter().map(|(_, s)| s.as_slice()))
        .map(feature_aucs)
        .collect();
    for (k, name) in FEATURE_NAMES.iter().enumerate() {
        out += &format!("{name:<20}");
        for p in &per {
            out += &format!(" {:>8}", fmt_auc(p[k].auc));
        }
        let coef = model.features.iter().find(|f| f.name == *name);
        out += &coef.map_or_else(
            || format!(" {:>12}\n", "-"),
            |f| format!(" {:>12.4}\n", f.coefficient),
        );
    }
    out += &format!(
        "intercept {:.4}, threshold {}\n",
        model.intercept, model.threshold
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(a: f64, b: f64, artifact: bool) -> Sample {
        Sample {
            values: FeatureValues(vec![("nearer_share", Some(a)), ("compactness", Some(b))]),
            artifact,
            points: None,
        }
    }

    #[test]
    fn fit_separates_and_is_deterministic() {
        let mut s = Vec::new();
        for i in 0..40 {
            let t = i as f64 / 40.0;
            s.push(sample(0.6 + 0.3 * t, 0.5 + 0.4 * t, true));
            s.push(sample(0.1 * t, 0.6 + 0.3 * t, false));
        }
        let p = TrainParams {
            features: vec!["nearer_share", "compactness"],
            ..TrainParams::default()
        };
        let m = train(&s, &p, vec!["x".into()]).unwrap();
        assert!(m.features[0].coefficient > 0.5);
        let e = evaluate(&m, &s);
        assert_eq!(e.auc, Some(1.0));
        assert_eq!(e.balanced_accuracy, 1.0);
        assert_eq!(train(&s, &p, vec!["x".into()]).unwrap(), m);
        let aucs = feature_aucs(&s);
        let near = aucs.iter().find(|a| a.feature == "nearer_share").unwrap();
        assert_eq!(near.auc, Some(1.0));
        assert!(train(&s[..1], &p, vec![]).is_err());
    }

    #[test]
    fn join_skips_unclassified_and_lists_unmatched() {
        let labels = calibrate::parse_labels(
            "input\tview\thole\tlabel\na\t\t0\tartifact\na\t\t1\topening\na\t\t9\topening\n",
        )
        .unwrap();
        let r = serde_json::json!({"input": "a", "views": [{"name": null, "holes": [
            {"id": 0, "class": "artifact", "features": {"compactness": 0.5}},
            {"id": 1, "class": "unclassified", "features": {}}]}]});
        let j = join(&labels, &[r]).unwrap();
        assert_eq!(j.samples.len(), 1);
        assert_eq!(j.samples[0].values.get("compactness"), Some(0.5));
        assert_eq!(j.unscored.len(), 1);
        assert_eq!(j.unmatched.len(), 1);
    }
}
