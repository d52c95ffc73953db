//! Evaluation of detect reports against the labels of `lacuna synth` scenes
//! (`lacuna eval`).
//!
//! **Matching.** Each detected hole's contour is taken in pixels: `contour_pixels`
//! for pixel inputs, else the `contour` points projected with the scene's
//! intrinsics (`u = fx x/z + cx`, `v = fy y/z + cy`, rounded). Every contour pixel
//! votes once for each labeled region present in its 3x3 neighbourhood (the region
//! the contour borders); the hole is matched to the region with the most votes
//! (ties: lowest id). A contour that borders no region falls back to the region
//! with the most pixels enclosed by the contour polygon (even-odd rule on pixel
//! centres). A hole matched to no region is **spurious**; one matched to a region
//! that touches the image border is counted apart (`on_border`); when several holes
//! match one region, the one with most votes is the detection and the others are
//! `fragments` (they keep the region's label for the classification metrics, since
//! a user gets a decision for each of them).
//!
//! **Metrics**, per input format (`exr`, `ply`): detection recall per label over
//! labeled non-border regions of at least `min_pixels` pixels; spurious holes;
//! for the holes with a label and a score: the score's ROC AUC and the confusion,
//! accuracy and balanced accuracy at the threshold in force (the reports':
//! `params.classify.model_threshold`, else the model's, in the `model` profile, `params.classify.threshold` in the
//! `paper` profile; or the training run's calibrated threshold with `--train`); the same for the size-only rules on `contour_points` ("artifact if
//! larger than N", "artifact if smaller than N"), whose threshold is calibrated on
//! this set (in-sample) or taken from `--train`; a row per cause (that cause
//! against every hole of the other class); and the Spearman rank correlation of
//! each entropy and of the score with the contour length.
//!
//! AUC, thresholds and confusion tables come from [`crate::calibrate`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::calibrate::{Calibration, Confusion, LabeledScore, auc, calibrate};
use crate::synth::labels::{Labels, decode_pgm};

/// Why an evaluation failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A file could not be read or parsed.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Nothing to evaluate.
    #[error("{0}")]
    Empty(String),
}

fn file_err(path: &Path, message: impl std::fmt::Display) -> EvalError {
    EvalError::File {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// Options of [`eval_dirs`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EvalOptions {
    /// Labeled regions with fewer pixels are left out of the recall.
    pub min_pixels: usize,
    /// An earlier [`EvalResult`] JSON whose calibrated thresholds are applied.
    pub train: Option<PathBuf>,
}

/// A labeled scene: its labels and label image.
#[derive(Debug, Clone, PartialEq)]
pub struct LabeledScene {
    /// The labels.
    pub labels: Labels,
    /// Region id per pixel, row-major.
    pub image: Vec<u32>,
    /// The artifact regions seen through a gap ([`see_through_regions`]; empty
    /// without the scene's `true_depth/` file).
    pub see_through: std::collections::BTreeSet<u32>,
}

/// An artifact region is **seen through a gap** when at least this share of its
/// pixels' true surface lies behind its rim's far side ([`SEE_THROUGH_MARGIN`]).
pub const SEE_THROUGH_SHARE: f64 = 0.3;

/// "Behind the rim's far side": farther than the 90th percentile of the true
/// depths of the surface pixels around the region by this share of that depth
/// (the evidence's free-space margin, 5 %).
pub const SEE_THROUGH_MARGIN: f64 = 0.05;

/// The artifact regions (not on the border) whose lost surface lies behind
/// their whole rim: at least [`SEE_THROUGH_SHARE`] of their pixels have a true
/// depth (`true_depth`, row-major, the surface behind every shadow and
/// dropout) beyond the 90th percentile of the true depths of the surface
/// pixels (region id 0) 4-adjacent to the region, by [`SEE_THROUGH_MARGIN`].
/// Such a region is a dropout on a far surface seen through a gap between
/// nearer objects (the floor between two legs and under a seat): lost data by
/// its cause, free space by the cross-view evidence's definition (rays pass
/// through the surface the rim spans and end clearly behind it), so the
/// evidence's agreement scores it apart ([`EvidenceAgreement::see_through`]).
pub fn see_through_regions(
    labels: &Labels,
    image: &[u32],
    true_depth: &[f64],
) -> std::collections::BTreeSet<u32> {
    let (w, h) = (labels.width as usize, labels.height as usize);
    let mut pixels: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, &id) in image.iter().enumerate() {
        if id > 0 {
            pixels.entry(id).or_default().push(i);
        }
    }
    let mut out = std::collections::BTreeSet::new();
    for r in &labels.regions {
        if r.label != "artifact" || r.border {
            continue;
        }
        let Some(px) = pixels.get(&r.id) else {
            continue;
        };
        let mut rim = Vec::new();
        for &i in px {
            let (u, v) = (i % w, i / w);
            let around = [
                (u > 0).then(|| i - 1),
                (u + 1 < w).then(|| i + 1),
                (v > 0).then(|| i - w),
                (v + 1 < h).then(|| i + w),
            ];
            for j in around.into_iter().flatten() {
                if image[j] == 0 && true_depth[j].is_finite() {
                    rim.push(j);
                }
            }
        }
        rim.sort_unstable();
        rim.dedup();
        let mut depths: Vec<f64> = rim.iter().map(|&j| true_depth[j]).collect();
        if depths.is_empty() {
            continue;
        }
        depths.sort_by(f64::total_cmp);
        let far = depths[((depths.len() - 1) as f64 * 0.9).round() as usize];
        let behind = px
            .iter()
            .filter(|&&i| true_depth[i] > far * (1.0 + SEE_THROUGH_MARGIN))
            .count();
        if behind as f64 >= SEE_THROUGH_SHARE * px.len() as f64 {
            out.insert(r.id);
        }
    }
    out
}

/// The true depth of a scene (`DIR/true_depth/NAME.exr` beside its labels),
/// per pixel (NaN where no surface), if the file is there.
fn true_depth(labels_path: &Path, labels: &Labels) -> Option<Vec<f64>> {
    let path = labels_path
        .with_file_name(crate::synth::TRUE_DEPTH_DIR)
        .join(&labels.files.exr);
    if !path.is_file() {
        return None;
    }
    let views = crate::io::read_views(
        &crate::io::Input::Path(path),
        &crate::io::ReadParams::default(),
    )
    .ok()?;
    let map = crate::evidence::camera::DepthMap::from_view(views.first()?)?;
    ((map.width, map.height) == (labels.width, labels.height)).then_some(map.depth)
}

impl LabeledScene {
    fn id_at(&self, u: i64, v: i64) -> u32 {
        let (w, h) = (self.labels.width as i64, self.labels.height as i64);
        if u < 0 || v < 0 || u >= w || v >= h {
            0
        } else {
            self.image[(v * w + u) as usize]
        }
    }
}

/// One detected hole and its match.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatchedHole {
    /// The report's `input`.
    pub input: String,
    /// The view name (null for a file's only view).
    pub view: Option<String>,
    /// Hole id.
    pub hole: u64,
    /// Scene name.
    pub scene: String,
    /// Input format (`exr` or `ply`, from the input's extension).
    pub format: String,
    /// The detector's class.
    pub class: String,
    /// The score (null when unclassified).
    pub score: Option<f64>,
    /// Contour points.
    pub contour_points: usize,
    /// Torsion entropy.
    pub torsion_entropy: Option<f64>,
    /// Tangent entropy.
    pub tangent_entropy: Option<f64>,
    /// Context shape index.
    pub shape_index: Option<f64>,
    /// Matched region id.
    pub region: Option<u32>,
    /// Votes of the matched region.
    pub votes: usize,
    /// The region's label.
    pub label: Option<String>,
    /// The region's cause.
    pub cause: Option<String>,
    /// The region touches the image border.
    pub border: bool,
    /// Another hole matched the same region with more votes.
    pub fragment: bool,
    /// Every region this contour gives at least [`MIN_VOTES`] votes (it detects
    /// them all, for the recall).
    pub bordered: Vec<u32>,
    /// The cross-view evidence's verdict (`detect --poses`): `artifact`,
    /// `opening` or `none`; null without evidence.
    #[serde(default)]
    pub verdict: Option<String>,
    /// The matched region is an artifact seen through a gap
    /// ([`see_through_regions`]).
    #[serde(default)]
    pub see_through: bool,
}

/// The cross-view evidence's verdicts against the labels (reports of `detect
/// --poses`): over the labelled, non-border holes with an `evidence` object.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EvidenceAgreement {
    /// Holes with evidence.
    pub holes: usize,
    /// Of those, with a decisive verdict (`artifact` or `opening`).
    pub decisive: usize,
    /// `decisive / holes`.
    pub decisive_share: f64,
    /// Decisive verdicts equal to the label.
    pub agree: usize,
    /// `agree / decisive` (null without a decisive verdict).
    pub agreement: Option<f64>,
    /// Artifacts whose verdict is `artifact`, `opening`, `none`.
    pub artifacts: [usize; 3],
    /// Openings whose verdict is `artifact`, `opening`, `none`.
    pub openings: [usize; 3],
    /// Artifacts seen through a gap ([`see_through_regions`]) whose verdict is
    /// `artifact`, `opening`, `none`: the truth is ill-defined for the
    /// evidence, so they are scored apart, in none of the counts above.
    #[serde(default)]
    pub see_through: [usize; 3],
}

impl EvidenceAgreement {
    /// Counts the verdicts of `holes` (holes without a label or a verdict are
    /// left out); `None` when no hole has both.
    pub fn of(holes: &[&MatchedHole]) -> Option<EvidenceAgreement> {
        let mut e = EvidenceAgreement::default();
        for h in holes {
            let (Some(label), Some(verdict)) = (&h.label, &h.verdict) else {
                continue;
            };
            if h.border {
                continue;
            }
            let slot = match verdict.as_str() {
                "artifact" => 0,
                "opening" => 1,
                _ => 2,
            };
            if h.see_through {
                e.see_through[slot] += 1;
                continue;
            }
            let row = if label == "artifact" {
                &mut e.artifacts
            } else {
                &mut e.openings
            };
            row[slot] += 1;
            e.holes += 1;
            if slot < 2 {
                e.decisive += 1;
                e.agree += (verdict == label) as usize;
            }
        }
        (e.holes + e.see_through.iter().sum::<usize>() > 0).then(|| {
            e.decisive_share = e.decisive as f64 / e.holes.max(1) as f64;
            e.agreement = (e.decisive > 0).then(|| e.agree as f64 / e.decisive as f64);
            e
        })
    }
}

/// A decision rule measured on labeled holes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleResult {
    /// ROC AUC (artifact positive); null with a single class.
    pub auc: Option<f64>,
    /// Threshold applied (`value > threshold` means artifact).
    pub threshold: f64,
    /// Where it came from: `report`, `in_sample` or `train`.
    pub threshold_source: String,
    /// Confusion at the threshold.
    pub confusion: ConfusionOut,
    /// Accuracy at the threshold.
    pub accuracy: f64,
    /// Balanced accuracy at the threshold.
    pub balanced_accuracy: f64,
    /// Calibration on this set (threshold of maximal balanced accuracy, in-sample).
    pub calibrated: Option<CalibrationOut>,
}

/// A serializable confusion table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ConfusionOut {
    /// Artifacts called artifact.
    pub true_positives: usize,
    /// Openings called artifact.
    pub false_positives: usize,
    /// Openings called opening.
    pub true_negatives: usize,
    /// Artifacts called opening.
    pub false_negatives: usize,
}

impl From<Confusion> for ConfusionOut {
    fn from(c: Confusion) -> Self {
        ConfusionOut {
            true_positives: c.true_positives,
            false_positives: c.false_positives,
            true_negatives: c.true_negatives,
            false_negatives: c.false_negatives,
        }
    }
}

/// A serializable calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationOut {
    /// Threshold.
    pub threshold: f64,
    /// Balanced accuracy at it.
    pub balanced_accuracy: f64,
}

impl From<&Calibration> for CalibrationOut {
    fn from(c: &Calibration) -> Self {
        CalibrationOut {
            threshold: c.threshold,
            balanced_accuracy: c.balanced_accuracy,
        }
    }
}

/// Per-label counts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PerLabel {
    /// Artifacts.
    pub artifact: f64,
    /// Openings.
    pub opening: f64,
}

/// One row of the per-cause table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CauseRow {
    /// `artifact` or `opening`.
    pub label: String,
    /// The cause.
    pub cause: String,
    /// Labeled non-border regions (at least `min_pixels`).
    pub regions: usize,
    /// Of those, detected.
    pub detected: usize,
    /// Scored holes of this cause.
    pub holes: usize,
    /// Median contour points of those holes.
    pub median_contour_points: Option<f64>,
    /// Fraction of those holes the score rule classifies right.
    pub score_accuracy: Option<f64>,
    /// AUC of the score: this cause against every hole of the other class.
    pub score_auc: Option<f64>,
    /// Balanced accuracy of the score rule, same samples.
    pub score_balanced_accuracy: Option<f64>,
    /// AUC of "artifact if larger" (contour points), same samples.
    pub size_auc: Option<f64>,
    /// Fraction the in-force size rule (the better direction) classifies right.
    pub size_accuracy: Option<f64>,
    /// AUC of each cue alone, same samples: `torsion_entropy`, `tangent_entropy`,
    /// `abs_shape_index` (0 where undefined).
    #[serde(default)]
    pub cue_auc: BTreeMap<String, Option<f64>>,
}

/// Spearman rank correlations with the contour length.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LengthCorrelation {
    /// Torsion entropy vs contour points.
    pub torsion_entropy: Option<f64>,
    /// Tangent entropy vs contour points.
    pub tangent_entropy: Option<f64>,
    /// Score vs contour points.
    pub score: Option<f64>,
}

/// The evaluation of one input format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FormatResult {
    /// `exr` or `ply`.
    pub format: String,
    /// Scenes with a report.
    pub scenes: usize,
    /// Labeled non-border regions of at least `min_pixels` pixels.
    pub regions: PerLabel,
    /// Smaller non-border regions, left out of the recall.
    pub small_regions: usize,
    /// Detection recall per label.
    pub recall: PerLabel,
    /// Detected holes.
    pub holes: usize,
    /// Holes matched to no labeled region.
    pub spurious: usize,
    /// Valid points of the evaluated views.
    #[serde(default)]
    pub points: u64,
    /// Spurious holes per million points.
    #[serde(default)]
    pub spurious_per_million: f64,
    /// Holes matched to a region touching the image border.
    pub on_border: usize,
    /// Further holes matched to an already matched region.
    pub fragments: usize,
    /// Matched holes without a score (unclassified).
    pub unclassified: usize,
    /// Labeled, scored holes (artifact, opening).
    pub scored: PerLabel,
    /// The score rule.
    pub score: Option<RuleResult>,
    /// Size rule: artifact if `contour_points` is larger than N.
    pub size_larger: Option<RuleResult>,
    /// Size rule: artifact if `contour_points` is smaller than N.
    pub size_smaller: Option<RuleResult>,
    /// Per cause.
    pub causes: Vec<CauseRow>,
    /// Rank correlations with the contour length.
    pub length_correlation: LengthCorrelation,
    /// AUC of each cue alone over all scored holes (see [`CauseRow::cue_auc`]).
    #[serde(default)]
    pub cue_auc: BTreeMap<String, Option<f64>>,
    /// The cross-view evidence against the labels (reports of `detect --poses`).
    #[serde(default)]
    pub evidence: Option<EvidenceAgreement>,
}

/// The cues of the paper's irregularity, each alone (higher = artifact).
type Cue = (&'static str, fn(&MatchedHole) -> f64);
const CUES: [Cue; 3] = [
    ("torsion_entropy", |h| h.torsion_entropy.unwrap_or(0.0)),
    ("tangent_entropy", |h| h.tangent_entropy.unwrap_or(0.0)),
    ("abs_shape_index", |h| h.shape_index.map_or(0.0, f64::abs)),
];

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Per format.
    pub formats: Vec<FormatResult>,
    /// Every detected hole with its match.
    pub holes: Vec<MatchedHole>,
    /// `eval --labels`: how the labels met the reports (null with `--data`).
    #[serde(default)]
    pub labels: Option<LabelsMatch>,
}

/// Reads every `*.labels.json` of `dir` with its label image, by scene name.
pub fn load_scenes(dir: &Path) -> Result<BTreeMap<String, LabeledScene>, EvalError> {
    let mut out = BTreeMap::new();
    let entries = std::fs::read_dir(dir).map_err(|e| file_err(dir, e))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".labels.json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p).map_err(|e| file_err(&p, e))?;
        let labels: Labels = serde_json::from_str(&text).map_err(|e| file_err(&p, e))?;
        let img_path = p.with_file_name(&labels.files.label_image);
        let bytes = std::fs::read(&img_path).map_err(|e| file_err(&img_path, e))?;
        let (w, h, image) = decode_pgm(&bytes).map_err(|e| file_err(&img_path, e))?;
        if (w, h) != (labels.width, labels.height) {
            return Err(file_err(&img_path, "size differs from the labels file"));
        }
        let see_through = true_depth(&p, &labels)
            .map(|d| see_through_regions(&labels, &image, &d))
            .unwrap_or_default();
        out.insert(
            labels.scene.clone(),
            LabeledScene {
                labels,
                image,
                see_through,
            },
        );
    }
    if out.is_empty() {
        return Err(EvalError::Empty(format!(
            "{}: no *.labels.json files",
            dir.display()
        )));
    }
    Ok(out)
}

/// Reads report objects from a file, or from every `*.json` / `*.jsonl` of a folder.
pub fn load_reports(path: &Path) -> Result<Vec<serde_json::Value>, EvalError> {
    let files = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| file_err(path, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "json" || e == "jsonl"))
            .collect();
        v.sort();
        v
    } else {
        vec![path.to_path_buf()]
    };
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).map_err(|e| file_err(&f, e))?;
        let r = crate::io::report::parse_reports(&text)
            .map_err(|e| file_err(&f, format!("not a lacuna JSON report: {e}")))?;
        out.extend(r);
    }
    Ok(out)
}

fn num(v: &serde_json::Value, key: &str) -> Option<f64> {
    v.get(key).and_then(|x| x.as_f64())
}

/// The pixels of a hole's contour (see the module docs).
fn contour_pixels(hole: &serde_json::Value, scene: &LabeledScene) -> Vec<[i64; 2]> {
    if let Some(px) = hole.get("contour_pixels").and_then(|c| c.as_array()) {
        return px
            .iter()
            .filter_map(|p| {
                let a = p.as_array()?;
                Some([
                    a.first()?.as_f64()?.round() as i64,
                    a.get(1)?.as_f64()?.round() as i64,
                ])
            })
            .collect();
    }
    let k = &scene.labels.intrinsics;
    hole.get("contour")
        .and_then(|c| c.as_array())
        .map(|pts| {
            pts.iter()
                .filter_map(|p| {
                    let a = p.as_array()?;
                    let (x, y, z) = (
                        a.first()?.as_f64()?,
                        a.get(1)?.as_f64()?,
                        a.get(2)?.as_f64()?,
                    );
                    (z > 0.0).then(|| {
                        [
                            (k.fx * x / z + k.cx).round() as i64,
                            (k.fy * y / z + k.cy).round() as i64,
                        ]
                    })
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The votes of every region a contour (in pixels) borders (or, bordering none,
/// encloses), by region id.
pub fn contour_votes(contour: &[[i64; 2]], scene: &LabeledScene) -> BTreeMap<u32, usize> {
    let mut votes: BTreeMap<u32, usize> = BTreeMap::new();
    for &[u, v] in contour {
        let mut ids: Vec<u32> = Vec::with_capacity(9);
        for dv in -1..=1 {
            for du in -1..=1 {
                let id = scene.id_at(u + du, v + dv);
                if id != 0 && !ids.contains(&id) {
                    ids.push(id);
                }
            }
        }
        for id in ids {
            *votes.entry(id).or_default() += 1;
        }
    }
    if votes.is_empty() {
        votes = enclosed(contour, scene);
    }
    votes
}

/// The region a contour matches: most votes, ties to the lowest id.
///
/// ```
/// use std::collections::BTreeMap;
/// let votes = BTreeMap::from([(3, 5), (1, 5), (2, 1)]);
/// assert_eq!(lacuna::eval::best_match(&votes), Some((1, 5)));
/// ```
pub fn best_match(votes: &BTreeMap<u32, usize>) -> Option<(u32, usize)> {
    votes
        .iter()
        .map(|(&a, &b)| (a, b))
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
}

/// A region counts as detected when a contour gives it at least this many votes.
pub const MIN_VOTES: usize = 3;

/// Region pixel counts inside the contour polygon (even-odd, pixel centres).
fn enclosed(contour: &[[i64; 2]], scene: &LabeledScene) -> BTreeMap<u32, usize> {
    let mut out = BTreeMap::new();
    if contour.len() < 3 {
        return out;
    }
    let (w, h) = (scene.labels.width as i64, scene.labels.height as i64);
    let u0 = contour.iter().map(|p| p[0]).min().unwrap_or(0).max(0);
    let u1 = contour.iter().map(|p| p[0]).max().unwrap_or(0).min(w - 1);
    let v0 = contour.iter().map(|p| p[1]).min().unwrap_or(0).max(0);
    let v1 = contour.iter().map(|p| p[1]).max().unwrap_or(0).min(h - 1);
    for v in v0..=v1 {
        for u in u0..=u1 {
            let (x, y) = (u as f64 + 0.25, v as f64 + 0.25);
            let mut inside = false;
            for i in 0..contour.len() {
                let a = contour[i].map(|c| c as f64);
                let b = contour[(i + 1) % contour.len()].map(|c| c as f64);
                if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                {
                    inside = !inside;
                }
            }
            let id = scene.id_at(u, v);
            if inside && id != 0 {
                *out.entry(id).or_default() += 1;
            }
        }
    }
    out
}

fn scene_key(input: &str) -> (String, String) {
    let p = Path::new(input);
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let ext = p
        .extension()
        .map(|s| s.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    (stem, ext)
}

/// The holes of `reports` matched to the labels, and the `(format, scene)` pairs
/// that have a report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Matched {
    /// Every hole.
    pub holes: Vec<MatchedHole>,
    /// `(format, scene)` with a report.
    pub reported: std::collections::BTreeSet<(String, String)>,
    /// Valid points of the reported views, per format (for the false holes per
    /// million points).
    pub points: BTreeMap<String, u64>,
}

/// A report's hole `h` of `input` (view `view`), not matched yet.
fn matched_hole(
    input: &str,
    view: Option<String>,
    h: &serde_json::Value,
    scene: &str,
    format: &str,
) -> MatchedHole {
    MatchedHole {
        input: input.to_string(),
        view,
        hole: h.get("id").and_then(|i| i.as_u64()).unwrap_or(0),
        scene: scene.to_string(),
        format: format.to_string(),
        class: h
            .get("class")
            .and_then(|c| c.as_str())
            .unwrap_or("unclassified")
            .to_string(),
        score: num(h, "score"),
        contour_points: h
            .get("contour_points")
            .and_then(|c| c.as_u64())
            .unwrap_or(0) as usize,
        torsion_entropy: num(h, "torsion_entropy"),
        tangent_entropy: num(h, "tangent_entropy"),
        shape_index: num(h, "shape_index"),
        region: None,
        votes: 0,
        label: None,
        cause: None,
        border: false,
        fragment: false,
        bordered: Vec::new(),
        see_through: false,
        verdict: h
            .pointer("/evidence/verdict")
            .and_then(|v| v.as_str())
            .map(str::to_string),
    }
}

/// How a labels TSV met the reports (`eval --labels`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LabelsMatch {
    /// Lines of the labels file.
    pub labels: usize,
    /// Of those, found in the reports.
    pub matched: usize,
    /// Not found (another detection, or inputs not reported).
    pub missing: usize,
}

/// The holes of `reports` that `labels` (a labels TSV, [`crate::calibrate::parse_labels`])
/// labels, with their label, by `(input, view, hole)`; the "scene" of a hole is
/// its input, the format its extension. Holes without a label are left out.
pub fn match_labels(
    reports: &[serde_json::Value],
    labels: &[crate::calibrate::HoleLabel],
) -> Result<(Matched, LabelsMatch), EvalError> {
    let holes = crate::calibrate::report_holes(reports).map_err(|e| EvalError::File {
        path: "reports".into(),
        message: e.to_string(),
    })?;
    let mut m = Matched::default();
    let mut count = LabelsMatch {
        labels: labels.len(),
        ..LabelsMatch::default()
    };
    for l in labels {
        let Some(h) = holes.get(&(l.input.clone(), l.view.clone(), l.hole)) else {
            count.missing += 1;
            continue;
        };
        count.matched += 1;
        let format = scene_key(&l.input).1;
        m.reported.insert((format.clone(), l.input.clone()));
        m.holes.push(MatchedHole {
            label: Some(if l.artifact { "artifact" } else { "opening" }.into()),
            ..matched_hole(&l.input, l.view.clone(), h, &l.input, &format)
        });
    }
    Ok((m, count))
}

/// Matches every hole of `reports` to the labels of `scenes`.
pub fn match_reports(
    reports: &[serde_json::Value],
    scenes: &BTreeMap<String, LabeledScene>,
) -> Matched {
    let mut reported = std::collections::BTreeSet::new();
    let mut points: BTreeMap<String, u64> = BTreeMap::new();
    let mut out = Vec::new();
    for r in reports {
        let Some(input) = r.get("input").and_then(|i| i.as_str()) else {
            continue;
        };
        let (stem, format) = scene_key(input);
        let Some(scene) = scenes.get(&stem) else {
            continue;
        };
        reported.insert((format.clone(), stem.clone()));
        let views = r.get("views").and_then(|v| v.as_array());
        for view in views.into_iter().flatten() {
            *points.entry(format.clone()).or_default() +=
                view.get("points").and_then(|p| p.as_u64()).unwrap_or(0);
            let name = view
                .get("name")
                .and_then(|n| n.as_str())
                .map(str::to_string);
            let holes = view.get("holes").and_then(|h| h.as_array());
            let first = out.len();
            for h in holes.into_iter().flatten() {
                let px = contour_pixels(h, scene);
                let votes = contour_votes(&px, scene);
                let m = best_match(&votes);
                let region = m.and_then(|(id, _)| scene.labels.regions.get(id as usize - 1));
                out.push(MatchedHole {
                    region: m.map(|x| x.0),
                    votes: m.map_or(0, |x| x.1),
                    label: region.map(|r| r.label.clone()),
                    cause: region.map(|r| r.cause.clone()),
                    border: region.is_some_and(|r| r.border),
                    see_through: m.is_some_and(|(id, _)| scene.see_through.contains(&id)),
                    bordered: votes
                        .iter()
                        .filter(|v| *v.1 >= MIN_VOTES)
                        .map(|v| *v.0)
                        .collect(),
                    ..matched_hole(input, name.clone(), h, &stem, &format)
                });
            }
            // the hole with most votes (then lowest id) is the detection of its region
            let mut best: BTreeMap<u32, usize> = BTreeMap::new();
            for i in first..out.len() {
                if let Some(id) = out[i].region {
                    let e = best.entry(id).or_insert(i);
                    if out[i].votes > out[*e].votes {
                        *e = i;
                    }
                }
            }
            for (i, h) in out.iter_mut().enumerate().skip(first) {
                h.fragment = h.region.is_some_and(|id| best.get(&id) != Some(&i));
            }
        }
    }
    Matched {
        holes: out,
        reported,
        points,
    }
}

/// Spearman rank correlation (average ranks for ties); `None` under 3 pairs or
/// when a variable is constant.
///
/// ```
/// use lacuna::eval::spearman;
/// assert_eq!(spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 25.0]), Some(1.0));
/// assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), Some(-1.0));
/// ```
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() != b.len() || a.len() < 3 {
        return None;
    }
    let (ra, rb) = (
        crate::characterize::entropy::ranks(a),
        crate::characterize::entropy::ranks(b),
    );
    let n = a.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let mut sab = 0.0;
    let mut saa = 0.0;
    let mut sbb = 0.0;
    for i in 0..a.len() {
        sab += (ra[i] - ma) * (rb[i] - mb);
        saa += (ra[i] - ma).powi(2);
        sbb += (rb[i] - mb).powi(2);
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

/// Measures `samples` at a threshold (`None`: calibrate it here).
fn rule(samples: &[LabeledScore], threshold: Option<(f64, &str)>) -> Option<RuleResult> {
    if samples.is_empty() {
        return None;
    }
    let cal = calibrate(samples).ok();
    let (threshold, source) = match (threshold, &cal) {
        (Some((t, s)), _) => (t, s.to_string()),
        (None, Some(c)) => (c.threshold, "in_sample".to_string()),
        (None, None) => return None,
    };
    let c = Confusion::at(samples, threshold);
    let right = c.true_positives + c.true_negatives;
    Some(RuleResult {
        auc: auc(samples),
        threshold,
        threshold_source: source,
        confusion: c.into(),
        accuracy: right as f64 / samples.len() as f64,
        balanced_accuracy: c.balanced_accuracy(),
        calibrated: cal.as_ref().map(CalibrationOut::from),
    })
}

/// Thresholds taken from a training evaluation, per format: score, larger, smaller.
type TrainThresholds = BTreeMap<String, [Option<f64>; 3]>;

fn train_thresholds(train: &EvalResult) -> TrainThresholds {
    let cal = |r: &Option<RuleResult>| {
        r.as_ref()
            .and_then(|r| r.calibrated.as_ref())
            .map(|c| c.threshold)
    };
    train
        .formats
        .iter()
        .map(|f| {
            (
                f.format.clone(),
                [cal(&f.score), cal(&f.size_larger), cal(&f.size_smaller)],
            )
        })
        .collect()
}

fn cue_aucs(set: &[&&MatchedHole], two_classes: bool) -> BTreeMap<String, Option<f64>> {
    CUES.iter()
        .map(|(name, f)| {
            let samples: Vec<LabeledScore> = set
                .iter()
                .map(|h| LabeledScore {
                    score: f(h),
                    artifact: h.label.as_deref() == Some("artifact"),
                })
                .collect();
            (
                name.to_string(),
                two_classes.then(|| auc(&samples)).flatten(),
            )
        })
        .collect()
}

/// Evaluates one format.
fn evaluate_format(
    format: &str,
    seen: &std::collections::BTreeSet<&str>,
    holes: &[&MatchedHole],
    scenes: &BTreeMap<String, LabeledScene>,
    report_threshold: f64,
    train: Option<&[Option<f64>; 3]>,
    min_pixels: usize,
) -> FormatResult {
    let mut detected: std::collections::BTreeSet<(&str, u32)> = Default::default();
    for h in holes {
        for id in h.region.iter().chain(&h.bordered) {
            detected.insert((h.scene.as_str(), *id));
        }
    }
    let mut regions = PerLabel::default();
    let mut found = PerLabel::default();
    let mut small = 0;
    let mut cause_regions: BTreeMap<(String, String), (usize, usize)> = BTreeMap::new();
    for name in seen {
        let Some(s) = scenes.get(*name) else { continue };
        for r in s.labels.regions.iter().filter(|r| !r.border) {
            if r.pixels < min_pixels {
                small += 1;
                continue;
            }
            let hit = detected.contains(&(*name, r.id));
            let (slot, fslot) = if r.label == "artifact" {
                (&mut regions.artifact, &mut found.artifact)
            } else {
                (&mut regions.opening, &mut found.opening)
            };
            *slot += 1.0;
            *fslot += hit as u8 as f64;
            let e = cause_regions
                .entry((r.label.clone(), r.cause.clone()))
                .or_default();
            e.0 += 1;
            e.1 += hit as usize;
        }
    }
    let rate = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    let labeled: Vec<&&MatchedHole> = holes
        .iter()
        .filter(|h| h.label.is_some() && !h.border)
        .collect();
    let scored: Vec<&&MatchedHole> = labeled
        .iter()
        .copied()
        .filter(|h| h.score.is_some_and(f64::is_finite))
        .collect();
    let is_art = |h: &MatchedHole| h.label.as_deref() == Some("artifact");
    let sample = |h: &MatchedHole, value: f64| LabeledScore {
        score: value,
        artifact: is_art(h),
    };
    let by = |f: &dyn Fn(&MatchedHole) -> f64, set: &[&&MatchedHole]| -> Vec<LabeledScore> {
        set.iter().map(|h| sample(h, f(h))).collect()
    };
    let score_of = |h: &MatchedHole| h.score.unwrap_or(0.0);
    let larger = |h: &MatchedHole| h.contour_points as f64;
    let smaller = |h: &MatchedHole| -(h.contour_points as f64);
    let (t_score, t_large, t_small) = match train {
        Some(t) => (
            t[0].map(|x| (x, "train")),
            t[1].map(|x| (x, "train")),
            t[2].map(|x| (x, "train")),
        ),
        None => (Some((report_threshold, "report")), None, None),
    };
    let score = rule(&by(&score_of, &scored), t_score);
    let size_larger = rule(&by(&larger, &scored), t_large);
    let size_smaller = rule(&by(&smaller, &scored), t_small);
    // the better size direction, for the per-cause accuracy
    let size_best = match (&size_larger, &size_smaller) {
        (Some(l), Some(s)) if s.balanced_accuracy > l.balanced_accuracy => {
            Some((s.threshold, true))
        }
        (Some(l), _) => Some((l.threshold, false)),
        _ => None,
    };
    let mut causes = Vec::new();
    for ((label, cause), (n, det)) in &cause_regions {
        let own: Vec<&&MatchedHole> = scored
            .iter()
            .copied()
            .filter(|h| h.label.as_ref() == Some(label) && h.cause.as_ref() == Some(cause))
            .collect();
        let others: Vec<&&MatchedHole> = scored
            .iter()
            .copied()
            .filter(|h| h.label.as_ref() != Some(label))
            .collect();
        let mixed: Vec<&&MatchedHole> = own.iter().chain(others.iter()).copied().collect();
        let s_score = by(&score_of, &mixed);
        let two_classes = !own.is_empty() && !others.is_empty();
        let right = |f: &dyn Fn(&MatchedHole) -> bool| {
            (!own.is_empty())
                .then(|| own.iter().filter(|h| f(h) == is_art(h)).count() as f64 / own.len() as f64)
        };
        let thr = score.as_ref().map(|r| r.threshold);
        causes.push(CauseRow {
            label: label.clone(),
            cause: cause.clone(),
            regions: *n,
            detected: *det,
            holes: own.len(),
            median_contour_points: crate::geom::median(
                &mut own
                    .iter()
                    .map(|h| h.contour_points as f64)
                    .collect::<Vec<_>>(),
            ),
            score_accuracy: thr.and_then(|t| right(&|h| score_of(h) > t)),
            score_auc: two_classes.then(|| auc(&s_score)).flatten(),
            score_balanced_accuracy: match (two_classes, thr) {
                (true, Some(t)) => Some(Confusion::at(&s_score, t).balanced_accuracy()),
                _ => None,
            },
            size_auc: two_classes.then(|| auc(&by(&larger, &mixed))).flatten(),
            cue_auc: cue_aucs(&mixed, two_classes),
            size_accuracy: size_best.and_then(|(t, small_dir)| {
                right(&|h| {
                    if small_dir {
                        smaller(h) > t
                    } else {
                        larger(h) > t
                    }
                })
            }),
        });
    }
    let pairs = |f: &dyn Fn(&MatchedHole) -> Option<f64>| {
        let (a, b): (Vec<f64>, Vec<f64>) = labeled
            .iter()
            .filter_map(|h| {
                f(h).filter(|x| x.is_finite())
                    .map(|x| (x, h.contour_points as f64))
            })
            .unzip();
        spearman(&a, &b)
    };
    FormatResult {
        format: format.to_string(),
        scenes: seen.len(),
        regions,
        small_regions: small,
        recall: PerLabel {
            artifact: rate(found.artifact, regions.artifact),
            opening: rate(found.opening, regions.opening),
        },
        holes: holes.len(),
        spurious: holes
            .iter()
            .filter(|h| h.region.is_none() && h.label.is_none())
            .count(),
        points: 0,
        spurious_per_million: 0.0,
        on_border: holes.iter().filter(|h| h.border).count(),
        fragments: holes.iter().filter(|h| h.fragment && !h.border).count(),
        unclassified: labeled.len() - scored.len(),
        scored: PerLabel {
            artifact: scored.iter().filter(|h| is_art(h)).count() as f64,
            opening: scored.iter().filter(|h| !is_art(h)).count() as f64,
        },
        score,
        size_larger,
        size_smaller,
        causes,
        cue_auc: cue_aucs(&scored, true),
        evidence: EvidenceAgreement::of(holes),
        length_correlation: LengthCorrelation {
            torsion_entropy: pairs(&|h| h.torsion_entropy),
            tangent_entropy: pairs(&|h| h.tangent_entropy),
            score: pairs(&|h| h.score),
        },
    }
}

/// Evaluates matched holes, per format.
pub fn evaluate(
    matched: &Matched,
    scenes: &BTreeMap<String, LabeledScene>,
    report_threshold: f64,
    train: Option<&EvalResult>,
    min_pixels: usize,
) -> EvalResult {
    let thresholds = train.map(train_thresholds).unwrap_or_default();
    let mut formats: Vec<&str> = matched.reported.iter().map(|r| r.0.as_str()).collect();
    formats.dedup();
    let formats = formats
        .iter()
        .map(|&f| {
            let seen = matched
                .reported
                .iter()
                .filter(|r| r.0 == f)
                .map(|r| r.1.as_str())
                .collect();
            let hs: Vec<&MatchedHole> = matched.holes.iter().filter(|h| h.format == f).collect();
            let t = train.map(|_| thresholds.get(f).copied().unwrap_or([None; 3]));
            let mut r = evaluate_format(
                f,
                &seen,
                &hs,
                scenes,
                report_threshold,
                t.as_ref(),
                min_pixels,
            );
            r.points = matched.points.get(f).copied().unwrap_or(0);
            if r.points > 0 {
                r.spurious_per_million = r.spurious as f64 * 1e6 / r.points as f64;
            }
            r
        })
        .collect();
    EvalResult {
        formats,
        holes: matched.holes.clone(),
        labels: None,
    }
}

/// Loads labels and reports, matches and evaluates (`lacuna eval`).
pub fn eval_dirs(data: &Path, reports: &Path, opts: &EvalOptions) -> Result<EvalResult, EvalError> {
    let scenes = load_scenes(data)?;
    let reps = load_reports(reports)?;
    let matched = match_reports(&reps, &scenes);
    if matched.reported.is_empty() {
        return Err(EvalError::Empty(format!(
            "{}: no report is about a scene of {}",
            reports.display(),
            data.display()
        )));
    }
    finish(&matched, &scenes, &reps, opts)
}

/// Loads a labels TSV and reports, joins them by `(input, view, hole)` and
/// evaluates (`lacuna eval --labels`): real labels, such as the cross-view
/// evidence's (`detect --labels-out`), instead of synth scenes. Detection
/// recall and the per-cause rows need scenes and stay empty.
pub fn eval_labels(
    labels: &Path,
    reports: &Path,
    opts: &EvalOptions,
) -> Result<EvalResult, EvalError> {
    let text = std::fs::read_to_string(labels).map_err(|e| file_err(labels, e))?;
    let parsed = crate::calibrate::parse_labels(&text).map_err(|e| file_err(labels, e))?;
    let reps = load_reports(reports)?;
    let (matched, count) = match_labels(&reps, &parsed)?;
    if matched.holes.is_empty() {
        return Err(EvalError::Empty(format!(
            "{}: no labelled hole is in the reports of {}",
            labels.display(),
            reports.display()
        )));
    }
    let mut r = finish(&matched, &BTreeMap::new(), &reps, opts)?;
    r.labels = Some(count);
    Ok(r)
}

/// Evaluates matched holes at the reports' threshold, or the training run's.
fn finish(
    matched: &Matched,
    scenes: &BTreeMap<String, LabeledScene>,
    reps: &[serde_json::Value],
    opts: &EvalOptions,
) -> Result<EvalResult, EvalError> {
    let report_threshold = reps
        .iter()
        .find_map(report_threshold)
        .unwrap_or(crate::classify::Params::default().threshold);
    let train = match &opts.train {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| file_err(p, e))?;
            Some(serde_json::from_str::<EvalResult>(&text).map_err(|e| file_err(p, e))?)
        }
        None => None,
    };
    Ok(evaluate(
        matched,
        scenes,
        report_threshold,
        train.as_ref(),
        opts.min_pixels,
    ))
}

/// The threshold a report's holes were classified with: `model_threshold`, else
/// the model's, in the `model` profile (the built-in model, or the report's `--model` file when it
/// can be read), `params.classify.threshold` in the `paper` profile.
fn report_threshold(r: &serde_json::Value) -> Option<f64> {
    let c = r.pointer("/params/classify")?;
    if c.get("profile").and_then(|p| p.as_str()) == Some("model") {
        if let Some(t) = c.get("model_threshold").and_then(|t| t.as_f64()) {
            return Some(t);
        }
        let model = match c.get("model").and_then(|m| m.as_str()) {
            Some(path) => crate::model::Model::from_file(Path::new(path)).ok(),
            None => crate::model::Model::builtin().ok().cloned(),
        };
        if let Some(m) = model {
            return Some(m.threshold);
        }
    }
    c.get("threshold")?.as_f64()
}

/// The labels TSV of the matched, non-border holes (for `lacuna calibrate --labels`).
pub fn labels_tsv(result: &EvalResult) -> String {
    let mut out = String::from("input\tview\thole\tlabel\n");
    for h in &result.holes {
        if let (Some(label), false) = (&h.label, h.border) {
            out.push_str(&format!(
                "{}\t{}\t{}\t{}\n",
                h.input,
                h.view.as_deref().unwrap_or(""),
                h.hole,
                label
            ));
        }
    }
    out
}

fn f3(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

/// The evaluation as a table for people.
pub fn render_table(r: &EvalResult) -> String {
    let mut s = String::new();
    for f in &r.formats {
        s += &format!(
            "== {}: {} scenes, {} holes ({} spurious, {} on border regions, {} fragments, {} unclassified)\n",
            f.format, f.scenes, f.holes, f.spurious, f.on_border, f.fragments, f.unclassified
        );
        s += &format!(
            "points: {}; spurious holes per million points {:.2}\n",
            f.points, f.spurious_per_million
        );
        if let Some(l) = &r.labels {
            s += &format!(
                "labels: {} lines, {} found in the reports, {} not found\n",
                l.labels, l.matched, l.missing
            );
        } else {
            s += &format!(
                "regions: {} artifact, {} opening ({} smaller ones left out); recall artifact {:.3}, opening {:.3}\n",
                f.regions.artifact,
                f.regions.opening,
                f.small_regions,
                f.recall.artifact,
                f.recall.opening
            );
        }
        if let Some(e) = &f.evidence {
            s += &format!(
                "evidence: {} holes, {} decisive ({:.3}), {} agree with the labels ({}); artifacts -> artifact/opening/none {}/{}/{}, openings {}/{}/{}; artifacts seen through a gap, apart: {}/{}/{}\n",
                e.holes,
                e.decisive,
                e.decisive_share,
                e.agree,
                f3(e.agreement),
                e.artifacts[0],
                e.artifacts[1],
                e.artifacts[2],
                e.openings[0],
                e.openings[1],
                e.openings[2],
                e.see_through[0],
                e.see_through[1],
                e.see_through[2]
            );
        }
        s += &format!(
            "scored holes: {} artifact, {} opening\n",
            f.scored.artifact, f.scored.opening
        );
        s += "rule                      AUC    threshold (source)      acc    bal.acc  best in-sample bal.acc\n";
        for (name, rr) in [
            ("score > t", &f.score),
            ("size: artifact if larger", &f.size_larger),
            ("size: artifact if smaller", &f.size_smaller),
        ] {
            if let Some(x) = rr {
                s += &format!(
                    "{:<25} {:>6} {:>10.4} ({:<9}) {:>7.3} {:>8.3} {:>8}\n",
                    name,
                    f3(x.auc),
                    x.threshold,
                    x.threshold_source,
                    x.accuracy,
                    x.balanced_accuracy,
                    f3(x.calibrated.as_ref().map(|c| c.balanced_accuracy))
                );
            }
        }
        let lc = &f.length_correlation;
        s += &format!(
            "Spearman with contour length: torsion entropy {}, tangent entropy {}, score {}\n",
            f3(lc.torsion_entropy),
            f3(lc.tangent_entropy),
            f3(lc.score)
        );
        let cue = |m: &BTreeMap<String, Option<f64>>| {
            CUES.iter()
                .map(|(n, _)| format!("{:>8}", f3(m.get(*n).copied().flatten())))
                .collect::<Vec<_>>()
                .join(" ")
        };
        s += &format!("cue AUC alone (S_tau, S_T, |SI|): {}\n", cue(&f.cue_auc));
        s += "label     cause           regions detected holes med.len score.acc score.AUC score.bal size.AUC size.acc   S_tau      S_T     |SI|\n";
        for c in &f.causes {
            s += &format!(
                "{:<9} {:<15} {:>7} {:>8} {:>5} {:>7} {:>9} {:>9} {:>9} {:>8} {:>8} {}\n",
                c.label,
                c.cause,
                c.regions,
                c.detected,
                c.holes,
                c.median_contour_points
                    .map_or("-".into(), |v| format!("{v:.0}")),
                f3(c.score_accuracy),
                f3(c.score_auc),
                f3(c.score_balanced_accuracy),
                f3(c.size_auc),
                f3(c.size_accuracy),
                cue(&c.cue_auc)
            );
        }
        s += "\n";
    }
    s
}

/// The matched, labelled and scored holes as points of the irregularity plot
/// ([`crate::render::plot::irregularity_svg`]), each under its true class, with
/// `input hole N (cause)` on hover; and the threshold of the first format's score
/// rule (NaN when there is none).
pub fn plot_points(result: &EvalResult) -> (Vec<crate::render::plot::PlotPoint>, f64) {
    use crate::classify::Class;
    let points = result
        .holes
        .iter()
        .filter_map(|h| {
            let class = match h.label.as_deref()? {
                "artifact" => Class::Artifact,
                "opening" => Class::Opening,
                _ => return None,
            };
            Some(crate::render::plot::PlotPoint {
                value: h.score?,
                class,
                label: Some(format!(
                    "{} hole {} ({})",
                    h.input,
                    h.hole,
                    h.cause.as_deref().unwrap_or("?")
                )),
            })
        })
        .collect();
    let threshold = result
        .formats
        .iter()
        .find_map(|f| f.score.as_ref().map(|s| s.threshold))
        .unwrap_or(f64::NAN);
    (points, threshold)
}
