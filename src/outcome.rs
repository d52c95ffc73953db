//! What a processed view is: the plain data the writers (`io::annotated_ply`,
//! `io::report`, `render`) turn into files. Nothing here depends on an algorithm
//! module: the classes, decisions and named feature values are defined here (the
//! algorithms re-export them: `classify::Class`, `model::Contribution`, ...), and
//! `stages::assemble` turns the stages' results into these types.

use serde::{Deserialize, Serialize};

use crate::holes::hole::{Detection, Hole};
use crate::view::{Projection, RangeView};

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

impl Class {
    /// Its name, as in the report: `artifact`, `opening`, `unclassified`.
    pub fn name(self) -> &'static str {
        match self {
            Class::Artifact => "artifact",
            Class::Opening => "opening",
            Class::Unclassified => "unclassified",
        }
    }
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
    /// Top contributing features of the model's decision (empty in the paper
    /// profile), largest magnitude first.
    pub explanation: Vec<Contribution>,
}

/// One feature's share in a decision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contribution {
    /// Feature name.
    pub feature: String,
    /// Its value (null: missing, filled).
    pub value: Option<f64>,
    /// Coefficient times standardized value, in log-odds (positive: toward artifact).
    pub contribution: f64,
}

/// Named feature values of one hole (`None`: not measurable), in
/// [`crate::model::FEATURE_NAMES`] order; serialized as a JSON object.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeatureValues(pub Vec<(&'static str, Option<f64>)>);

impl FeatureValues {
    /// The value of `name`, if present and finite.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| *v)
            .filter(|v| v.is_finite())
    }
}

impl Serialize for FeatureValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, &v.filter(|x| x.is_finite()))?;
        }
        m.end()
    }
}

/// What aligned views say is inside a hole (`docs/ALGORITHM.md`, "Cross-view
/// evidence").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Other views measured surface on the spanning surface: lost data.
    Artifact,
    /// Other views saw through the spanning surface: free space.
    Opening,
    /// Not decisive (unobserved, or mixed).
    None,
}

impl Verdict {
    /// The class a decisive verdict gives, `None` for [`Verdict::None`].
    pub fn class(self) -> Option<Class> {
        match self {
            Verdict::Artifact => Some(Class::Artifact),
            Verdict::Opening => Some(Class::Opening),
            Verdict::None => None,
        }
    }
}

/// The cross-view evidence of one hole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evidence {
    /// The views that gave evidence (file names; the hole's own view when it
    /// measured some of the region).
    pub views: Vec<String>,
    /// Pixels of the hole's region (the hole and what it encloses).
    pub pixels: usize,
    /// Share of the region's area where a view measured surface close to the
    /// spanning surface (and none saw through).
    pub surface_seen: f64,
    /// Share where a view's ray crossed the spanning surface and ended clearly
    /// behind it.
    pub seen_through: f64,
    /// The rest.
    pub unobserved: f64,
    /// What the shares say.
    pub verdict: Verdict,
}

/// Where a hole's class comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClassSource {
    /// The decisive verdict of cross-view evidence.
    Evidence,
    /// The single-view classifier.
    Model,
}

/// One hole with its measures and class.
#[derive(Debug, Clone)]
pub struct HoleOutcome {
    /// The hole and its contour.
    pub hole: Hole,
    /// Conditional entropy of the torsion sequence, `S_tau`.
    pub torsion_entropy: Option<f64>,
    /// Conditional entropy of the tangent-angle sequence, `S_T`.
    pub tangent_entropy: Option<f64>,
    /// Context shape index `SI` (signed; `None` when undefined).
    pub shape_index: Option<f64>,
    /// Every named feature (the model's inputs), `docs/ALGORITHM.md` "Physical cues".
    pub features: FeatureValues,
    /// The decision (its class is the evidence's when that is decisive).
    pub classification: Classification,
    /// Cross-view evidence (`None`: no poses, or no region).
    pub evidence: Option<Evidence>,
    /// Where `classification.class` comes from.
    pub class_source: ClassSource,
}

impl HoleOutcome {
    /// The label code used in the annotated PLY: 2 opening, 3 artifact,
    /// 4 unclassified.
    pub fn label_code(&self) -> u8 {
        match self.classification.class {
            Class::Opening => 2,
            Class::Artifact => 3,
            Class::Unclassified => 4,
        }
    }

    /// Its line of `detect --explain`: class, score and top contributions.
    pub fn explanation_line(&self) -> String {
        let c = &self.classification;
        let score = c.score.map_or_else(|| "-".into(), |s| format!("{s:.3}"));
        let parts: Vec<String> = c
            .explanation
            .iter()
            .map(|e| {
                let v = e.value.map_or_else(|| "null".into(), |v| format!("{v:.4}"));
                format!("{}={v} ({:+.2})", e.feature, e.contribution)
            })
            .collect();
        format!(
            "  hole {}: {} score {score}: {}",
            self.hole.id,
            c.class.name(),
            parts.join(", ")
        )
    }
}

/// CPU seconds spent on one view, per stage: each stage's own thread CPU time
/// ([`crate::cpu_time`]), not wall-clock spans (which overlap the other pipeline
/// threads). The fields add up to the CPU the view cost, whatever `--jobs` is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ViewTimings {
    /// Reading and validating the input (the whole file's, for each of its views).
    pub read: f64,
    /// Projection and triangulation.
    pub triangulate: f64,
    /// Spacing, long-edge rule, regions, contours, and the indexes of the kept
    /// surface that characterization queries.
    pub detect: f64,
    /// Characterization and classification, summed over the view's contours
    /// (workers run them in parallel, so this can exceed the view's wall time).
    pub characterize: f64,
}

/// The triangulation of a view, summed up (the mesh itself is not kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshStats {
    /// The triangulation domain used.
    pub projection: Projection,
    /// Triangles of the triangulation (or mesh faces).
    pub triangles: usize,
    /// Points merged as exact 2D duplicates.
    pub duplicates: usize,
    /// Points behind the viewpoint, left out of the triangulation.
    pub unprojectable: usize,
    /// Mesh edges treated as boundary because they are non-manifold.
    pub nonmanifold_edges: usize,
    /// Median local spacing `h(v)`, 2D domain units.
    pub median_spacing: f64,
}

/// How a region of a depth image was filled (`--fill`, [`crate::fill`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FillMode {
    /// From the whole rim: a dropout inside a continuous surface.
    Membrane,
    /// From the far layer of the rim: a shadow beside a depth step.
    FarSide,
    /// Not filled: the rim along the outer contour is one layer and the
    /// surface measured inside (islands) lies farther behind it, a see-through
    /// gap (an opening, whatever its class).
    SeeThrough,
}

/// What `--fill` did to one region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FilledRegion {
    /// The hole id (`None`: a region under `min_contour`, `--fill-small`).
    pub hole: Option<u32>,
    /// How.
    pub mode: FillMode,
    /// Invalid pixels inside the region.
    pub pixels: usize,
    /// Pixels the fill gave a depth (fewer when the fitted surface gave none).
    pub filled: usize,
}

/// What `--fill` did to a view.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FillOutcome {
    /// The repaired file.
    pub file: String,
    /// Pixels written, in all (a depth no raw sample can hold, e.g. beyond 65.535
    /// m in millimetres, is not written).
    pub filled: usize,
    /// The regions filled: artifact holes in id order, then small regions.
    pub regions: Vec<FilledRegion>,
}

/// One processed view.
#[derive(Debug, Clone)]
pub struct ViewOutcome {
    /// The input view.
    pub view: RangeView,
    /// What the triangulation was.
    pub mesh: MeshStats,
    /// Kept faces, borders, counts (its `holes` are moved into `holes` below).
    pub detection: Detection,
    /// The holes, ordered by id.
    pub holes: Vec<HoleOutcome>,
    /// Time per stage.
    pub timings: ViewTimings,
    /// What `--fill` did (`None`: no repair asked for).
    pub fill: Option<FillOutcome>,
    /// What `--fill-mesh` adds to the annotated PLY (`None`: not asked for).
    pub mesh_fill: Option<MeshFill>,
    /// The emitter's position relative to the camera (camera coordinates,
    /// metres) that the acquisition cues used and the fill uses: `--baseline`,
    /// else the file's `emitter` attribute, else the `--sensor` preset's
    /// (`io::depth::emitter`); `None` when none knows.
    pub emitter: Option<[f64; 3]>,
}

/// What `--fill-mesh` adds to one view.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MeshFill {
    /// New points (numbered after the view's own), view frame.
    #[serde(skip)]
    pub points: Vec<crate::view::P3>,
    /// The hole of each new point.
    #[serde(skip)]
    pub point_hole: Vec<u32>,
    /// New faces over the view's points and the new ones.
    #[serde(skip)]
    pub faces: Vec<[u32; 3]>,
    /// Per closed hole: id, new points, new faces.
    pub holes: Vec<MeshHoleFill>,
    /// Artifact holes left open (loops crossing in the domain, points that do
    /// not project, a constraint edge split).
    pub skipped: Vec<u32>,
    /// Artifact holes left open because the depth fill withholds them: gaps
    /// that show the background ([`FillMode::SeeThrough`]; depth images only).
    pub see_through: Vec<u32>,
}

/// One closed hole.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct MeshHoleFill {
    /// The hole id.
    pub hole: u32,
    /// New points.
    pub points: usize,
    /// New faces.
    pub faces: usize,
    /// The depth fill's mode for the hole, whose depths the new points at
    /// its pixels take (depth images only; absent otherwise: faired).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<FillMode>,
}
