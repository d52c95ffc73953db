//! Calibration of the class threshold on labeled holes (SPEC "Characterization",
//! `lacuna calibrate`).
//!
//! Given scores with their true class, [`calibrate`] returns:
//!
//! * the threshold: when the classes separate with the artifacts above (every
//!   artifact score greater than every opening score), the midpoint of the gap,
//!   the paper's rule; otherwise the threshold that maximizes the balanced accuracy
//!   among the midpoints between successive distinct scores (and one value below
//!   the lowest and one above the highest score). Ties in balanced accuracy go to
//!   the lowest such threshold, so the result is deterministic;
//! * the ROC AUC by Mann-Whitney (an artifact-opening pair counts 1 when the
//!   artifact scores higher, 0.5 when they tie);
//! * the confusion table at the threshold, artifact = positive, `score > threshold`
//!   predicts artifact; and the balanced accuracy `(TPR + TNR) / 2`.
//!
//! ## Labels file
//!
//! Tab-separated text, UTF-8, one hole per line, with the header line
//! `input\tview\thole\tlabel`. An example, `<TAB>` standing for a tab character:
//!
//! ```text
//! input<TAB>view<TAB>hole<TAB>label
//! scans/mask.exr<TAB><TAB>3<TAB>opening
//! scans/site.laz<TAB>source-2<TAB>0<TAB>artifact
//! ```
//!
//! * `input`: the input exactly as it appears in the report's `input` field;
//! * `view`: the view name as in the report (`views[].name`), empty for a file's
//!   only view (`name: null`);
//! * `hole`: the hole `id` in that view (a non-negative integer);
//! * `label`: `artifact` or `opening`.
//!
//! Blank lines and lines starting with `#` are ignored. Errors name the line
//! (1-based). A hole labeled twice is an error.
//!
//! [`join_labels`] matches labels with report objects (the JSON written by
//! `--report`), skipping holes whose score is null (unclassified) and listing the
//! labels that match no hole.

use std::collections::BTreeMap;

use serde::Serialize;
use thiserror::Error;

/// A score with its true class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LabeledScore {
    /// The hole's score (higher means artifact).
    pub score: f64,
    /// Whether the hole is an artifact (the positive class).
    pub artifact: bool,
}

/// Confusion table at a threshold; artifact is the positive class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Confusion {
    /// Artifacts scored above the threshold.
    pub true_positives: usize,
    /// Openings scored above the threshold.
    pub false_positives: usize,
    /// Openings scored at or below the threshold.
    pub true_negatives: usize,
    /// Artifacts scored at or below the threshold.
    pub false_negatives: usize,
}

impl Confusion {
    /// The table for `samples` at `threshold`.
    pub fn at(samples: &[LabeledScore], threshold: f64) -> Confusion {
        let mut c = Confusion::default();
        for s in samples {
            match (s.artifact, s.score > threshold) {
                (true, true) => c.true_positives += 1,
                (true, false) => c.false_negatives += 1,
                (false, true) => c.false_positives += 1,
                (false, false) => c.true_negatives += 1,
            }
        }
        c
    }

    /// `(TP / (TP + FN) + TN / (TN + FP)) / 2`; a class with no members counts 0.
    pub fn balanced_accuracy(&self) -> f64 {
        let rate = |a: usize, b: usize| {
            if a + b == 0 {
                0.0
            } else {
                a as f64 / (a + b) as f64
            }
        };
        (rate(self.true_positives, self.false_negatives)
            + rate(self.true_negatives, self.false_positives))
            / 2.0
    }
}

/// How the threshold was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ThresholdRule {
    /// The classes separate: midpoint of the gap (the paper's rule).
    GapMidpoint,
    /// They overlap: the lowest threshold of maximal balanced accuracy.
    BalancedAccuracy,
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The threshold (`score > threshold` means artifact).
    pub threshold: f64,
    /// How it was chosen.
    pub rule: ThresholdRule,
    /// ROC area under the curve (Mann-Whitney, ties 0.5).
    pub auc: f64,
    /// Confusion table at the threshold.
    pub confusion: Confusion,
    /// Balanced accuracy at the threshold.
    pub balanced_accuracy: f64,
    /// Number of artifact samples.
    pub artifacts: usize,
    /// Number of opening samples.
    pub openings: usize,
}

/// The numbers of artifacts and openings among the labels (`true`: artifact),
/// an error unless both classes are there: calibrating a threshold and fitting
/// a model both need them.
///
/// ```
/// use lacuna::calibrate::both_classes;
/// assert_eq!(both_classes([true, false, true]), Ok((2, 1)));
/// assert_eq!(both_classes([true, true]), Err((2, 0)));
/// ```
pub fn both_classes(
    artifact: impl IntoIterator<Item = bool>,
) -> Result<(usize, usize), (usize, usize)> {
    let (mut artifacts, mut openings) = (0, 0);
    for a in artifact {
        if a {
            artifacts += 1;
        } else {
            openings += 1;
        }
    }
    if artifacts == 0 || openings == 0 {
        Err((artifacts, openings))
    } else {
        Ok((artifacts, openings))
    }
}

/// Why calibration or label handling failed.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CalibrateError {
    /// Both classes are needed.
    #[error("calibration needs both classes; got {artifacts} artifacts and {openings} openings")]
    SingleClass {
        /// Artifact samples.
        artifacts: usize,
        /// Opening samples.
        openings: usize,
    },
    /// A score is NaN or infinite.
    #[error("sample {index} has a non-finite score")]
    NonFinite {
        /// Index of the sample.
        index: usize,
    },
    /// A labels file line is malformed.
    #[error("labels line {line}: {message}")]
    Labels {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A report object does not have the expected shape.
    #[error("report {index}: {message}")]
    Report {
        /// Index of the report object.
        index: usize,
        /// What is wrong.
        message: String,
    },
}

/// ROC AUC by Mann-Whitney with average ranks (ties count 0.5); `None` when a
/// class is empty.
///
/// ```
/// use lacuna::calibrate::{auc, LabeledScore};
/// let s = [(1.0, false), (2.0, true), (2.0, false), (3.0, true)]
///     .map(|(score, artifact)| LabeledScore { score, artifact });
/// // pairs (a, o): (2,1) 1, (2,2) 0.5, (3,1) 1, (3,2) 1 -> 3.5 / 4
/// assert_eq!(auc(&s), Some(0.875));
/// ```
pub fn auc(samples: &[LabeledScore]) -> Option<f64> {
    let mut idx: Vec<usize> = (0..samples.len()).collect();
    idx.sort_by(|&a, &b| samples[a].score.total_cmp(&samples[b].score));
    let mut rank_sum = 0.0;
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && samples[idx[j + 1]].score == samples[idx[i]].score {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        rank_sum += avg * idx[i..=j].iter().filter(|&&k| samples[k].artifact).count() as f64;
        i = j + 1;
    }
    let na = samples.iter().filter(|s| s.artifact).count() as f64;
    let no = samples.len() as f64 - na;
    if na == 0.0 || no == 0.0 {
        return None;
    }
    Some((rank_sum - na * (na + 1.0) / 2.0) / (na * no))
}

/// Calibrates the threshold on `samples` (see the module docs for the rules).
///
/// ```
/// use lacuna::calibrate::{calibrate, LabeledScore, ThresholdRule};
/// let s = [(1.0, false), (2.0, false), (4.0, true), (5.0, true)]
///     .map(|(score, artifact)| LabeledScore { score, artifact });
/// let c = calibrate(&s).unwrap();
/// assert_eq!(c.threshold, 3.0);
/// assert_eq!(c.rule, ThresholdRule::GapMidpoint);
/// assert_eq!(c.auc, 1.0);
/// ```
pub fn calibrate(samples: &[LabeledScore]) -> Result<Calibration, CalibrateError> {
    if let Some(index) = samples.iter().position(|s| !s.score.is_finite()) {
        return Err(CalibrateError::NonFinite { index });
    }
    let (artifacts, openings) =
        both_classes(samples.iter().map(|s| s.artifact)).map_err(|(artifacts, openings)| {
            CalibrateError::SingleClass {
                artifacts,
                openings,
            }
        })?;
    let min_art = samples
        .iter()
        .filter(|s| s.artifact)
        .map(|s| s.score)
        .fold(f64::INFINITY, f64::min);
    let max_open = samples
        .iter()
        .filter(|s| !s.artifact)
        .map(|s| s.score)
        .fold(f64::NEG_INFINITY, f64::max);
    let (threshold, rule) = if min_art > max_open {
        (
            max_open + (min_art - max_open) / 2.0,
            ThresholdRule::GapMidpoint,
        )
    } else {
        (best_balanced(samples), ThresholdRule::BalancedAccuracy)
    };
    let confusion = Confusion::at(samples, threshold);
    Ok(Calibration {
        threshold,
        rule,
        auc: auc(samples).unwrap_or(0.5),
        confusion,
        balanced_accuracy: confusion.balanced_accuracy(),
        artifacts,
        openings,
    })
}

/// The lowest candidate threshold of maximal balanced accuracy.
fn best_balanced(samples: &[LabeledScore]) -> f64 {
    let mut scores: Vec<f64> = samples.iter().map(|s| s.score).collect();
    scores.sort_by(f64::total_cmp);
    scores.dedup();
    let mut candidates = Vec::with_capacity(scores.len() + 1);
    candidates.push(scores[0] - 1.0_f64.max(scores[0].abs()));
    candidates.extend(scores.windows(2).map(|w| w[0] + (w[1] - w[0]) / 2.0));
    candidates.push(scores[scores.len() - 1]);
    let mut best = candidates[0];
    let mut best_ba = f64::NEG_INFINITY;
    for t in candidates {
        let ba = Confusion::at(samples, t).balanced_accuracy();
        if ba > best_ba {
            best_ba = ba;
            best = t;
        }
    }
    best
}

/// One line of a labels file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct HoleLabel {
    /// The input, as in the report's `input`.
    pub input: String,
    /// The view name; `None` for a file's only view.
    pub view: Option<String>,
    /// Hole id within the view.
    pub hole: u64,
    /// Whether the hole is an artifact (else an opening).
    pub artifact: bool,
    /// 1-based line number in the labels file.
    pub line: usize,
}

/// Parses a labels file (format in the module docs).
///
/// ```
/// use lacuna::calibrate::parse_labels;
/// let l = parse_labels("input\tview\thole\tlabel\na.exr\t\t2\tartifact\n").unwrap();
/// assert_eq!(l[0].hole, 2);
/// assert!(l[0].artifact && l[0].view.is_none());
/// assert!(parse_labels("input\tview\thole\tlabel\na.exr\t\tx\topening\n").is_err());
/// ```
pub fn parse_labels(text: &str) -> Result<Vec<HoleLabel>, CalibrateError> {
    let err = |line: usize, message: String| CalibrateError::Labels { line, message };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    match lines.next() {
        Some((_, h))
            if h.split('\t')
                .map(str::trim)
                .eq(["input", "view", "hole", "label"]) => {}
        Some((n, h)) => {
            return Err(err(
                n,
                format!("expected the header 'input<TAB>view<TAB>hole<TAB>label', found '{h}'"),
            ));
        }
        None => return Err(err(1, "empty labels file (no header)".into())),
    }
    let mut out: Vec<HoleLabel> = Vec::new();
    let mut seen = BTreeMap::new();
    for (n, l) in lines {
        let f: Vec<&str> = l.split('\t').collect();
        if f.len() != 4 {
            return Err(err(
                n,
                format!("expected 4 tab-separated fields, found {}", f.len()),
            ));
        }
        let input = f[0].to_string();
        if input.is_empty() {
            return Err(err(n, "empty input".into()));
        }
        let view = (!f[1].is_empty()).then(|| f[1].to_string());
        let hole: u64 = f[2]
            .trim()
            .parse()
            .map_err(|_| err(n, format!("hole '{}' is not a non-negative integer", f[2])))?;
        let artifact = match f[3].trim() {
            "artifact" => true,
            "opening" => false,
            other => {
                return Err(err(
                    n,
                    format!("label '{other}' is neither 'artifact' nor 'opening'"),
                ));
            }
        };
        let key = (input.clone(), view.clone(), hole);
        if let Some(first) = seen.insert(key, n) {
            return Err(err(
                n,
                format!("hole labeled twice (first on line {first})"),
            ));
        }
        out.push(HoleLabel {
            input,
            view,
            hole,
            artifact,
            line: n,
        });
    }
    Ok(out)
}

/// Labels joined with report scores.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Joined {
    /// One sample per label whose hole has a score.
    pub samples: Vec<LabeledScore>,
    /// Labels whose hole exists but has a null score (unclassified).
    pub unscored: Vec<HoleLabel>,
    /// Labels that match no hole in the reports.
    pub unmatched: Vec<HoleLabel>,
}

/// A hole's key: (input, view name, hole id).
pub type HoleKey = (String, Option<String>, u64);

/// Every hole object of `reports`, by key (the report shape in [`join_labels`]).
pub fn report_holes(
    reports: &[serde_json::Value],
) -> Result<BTreeMap<HoleKey, &serde_json::Value>, CalibrateError> {
    let mut map = BTreeMap::new();
    for (index, r) in reports.iter().enumerate() {
        let bad = |message: &str| CalibrateError::Report {
            index,
            message: message.to_string(),
        };
        let input = r
            .get("input")
            .and_then(|v| v.as_str())
            .ok_or_else(|| bad("missing string field 'input'"))?;
        let views = r
            .get("views")
            .and_then(|v| v.as_array())
            .ok_or_else(|| bad("missing array field 'views'"))?;
        for v in views {
            let name = match v.get("name") {
                None | Some(serde_json::Value::Null) => None,
                Some(serde_json::Value::String(s)) => Some(s.clone()),
                Some(_) => return Err(bad("view 'name' is neither null nor a string")),
            };
            let holes = v
                .get("holes")
                .and_then(|h| h.as_array())
                .ok_or_else(|| bad("view without an array field 'holes'"))?;
            for h in holes {
                let id = h
                    .get("id")
                    .and_then(|i| i.as_u64())
                    .ok_or_else(|| bad("hole without a non-negative integer 'id'"))?;
                map.insert((input.to_string(), name.clone(), id), h);
            }
        }
    }
    Ok(map)
}

/// Joins `labels` with report objects (`{"input", "views": [{"name", "holes":
/// [{"id", "score", ..}]}]}`), in label order.
///
/// ```
/// use lacuna::calibrate::{join_labels, parse_labels};
/// let labels = parse_labels("input\tview\thole\tlabel\na\t\t0\tartifact\na\t\t1\topening\na\t\t7\topening\n").unwrap();
/// let report = serde_json::json!({"input": "a", "views": [{"name": null, "holes": [
///     {"id": 0, "score": 4.0}, {"id": 1, "score": null}]}]});
/// let j = join_labels(&labels, &[report]).unwrap();
/// assert_eq!(j.samples.len(), 1);
/// assert_eq!(j.unscored[0].hole, 1);
/// assert_eq!(j.unmatched[0].hole, 7);
/// ```
pub fn join_labels(
    labels: &[HoleLabel],
    reports: &[serde_json::Value],
) -> Result<Joined, CalibrateError> {
    let holes = report_holes(reports)?;
    let mut out = Joined::default();
    for l in labels {
        let hole = holes.get(&(l.input.clone(), l.view.clone(), l.hole));
        match hole.map(|h| h.get("score").and_then(|s| s.as_f64())) {
            None => out.unmatched.push(l.clone()),
            Some(None) => out.unscored.push(l.clone()),
            Some(Some(score)) => out.samples.push(LabeledScore {
                score,
                artifact: l.artifact,
            }),
        }
    }
    Ok(out)
}
