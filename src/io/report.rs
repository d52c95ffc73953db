//! The JSON report (SPEC "Outputs"): one object per input with `input`,
//! `params` and `views`. The form follows the report file's extension, never the
//! number of inputs ([`pretty_for`]): a `.json` file gets each object
//! pretty-printed; anything else (`.jsonl`, `.ndjson`, standard output) gets JSON
//! Lines, one object per line.
//! The field list is a contract held by `tests/report_schema.rs`.

use serde::Serialize;

use crate::config::Config;
use crate::outcome::{
    Class, ClassSource, Contribution, Evidence, FeatureValues, ViewOutcome, ViewTimings,
};
use crate::view::{InputKind, P3, Projection};

/// Border loops of a view.
#[derive(Debug, Clone, Serialize)]
pub struct BordersReport {
    /// Number of border loops.
    pub count: usize,
    /// 3D length of each loop, scene units.
    pub lengths: Vec<f64>,
}

/// One hole in the report.
#[derive(Debug, Clone, Serialize)]
pub struct HoleReport {
    /// Id within the view (matches the PLY's `hole` values).
    pub id: u32,
    /// `artifact`, `opening` or `unclassified`.
    pub class: Class,
    /// Where `class` comes from: `evidence` (a decisive cross-view verdict) or
    /// `model` (the single-view classifier).
    pub class_source: ClassSource,
    /// Cross-view evidence (null without `--poses`).
    pub evidence: Option<Evidence>,
    /// Why the hole is unclassified (null otherwise).
    pub reason: Option<String>,
    /// The number the class threshold is applied to (higher means artifact).
    pub score: Option<f64>,
    /// The paper's irregularity.
    pub irregularity: Option<f64>,
    /// `S_tau`.
    pub torsion_entropy: Option<f64>,
    /// `S_T`.
    pub tangent_entropy: Option<f64>,
    /// Context shape index (null if undefined).
    pub shape_index: Option<f64>,
    /// Points on the contour.
    pub contour_points: usize,
    /// 3D length of the contour, scene units.
    pub perimeter: f64,
    /// Vector area of the contour, scene units squared.
    pub area: f64,
    /// Number of islands.
    pub islands: usize,
    /// Removed triangles in the hole's region.
    pub removed_triangles: usize,
    /// The contour in the input's frame.
    pub contour: Vec<P3>,
    /// Every feature of the hole by name (null: not measurable), see
    /// `docs/ALGORITHM.md` "Physical cues".
    pub features: FeatureValues,
    /// The model's top contributing features (empty in the paper profile).
    pub explanation: Vec<Contribution>,
    /// The contour's pixels `[u, v]`, for organized inputs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contour_pixels: Option<Vec<[u32; 2]>>,
}

/// How a depth image was stored and decoded.
#[derive(Debug, Clone, Serialize)]
pub struct DepthImageReport {
    /// `format` (png, pgm, tiff, npy, exr) and its layout fields (PGM byte order
    /// and whether it was detected, `.npy` dtype...).
    #[serde(flatten)]
    pub layout: crate::io::depth::Layout,
    /// `uint16`, `float32` or `float64`.
    pub sample: &'static str,
    /// metres = value / scale (null for `nyu-raw` disparities).
    pub scale: Option<f64>,
    /// The sensor preset, if any.
    pub sensor: Option<crate::io::depth::Sensor>,
    /// Raw values taken as "no reading" besides 0 and non-finite ones.
    pub invalid: Vec<f64>,
}

/// One view in the report.
#[derive(Debug, Clone, Serialize)]
pub struct ViewReport {
    /// The view's label within its file (null for a file's only view).
    pub name: Option<String>,
    /// Which reader produced it.
    pub kind: InputKind,
    /// The triangulation domain.
    pub projection: Projection,
    /// Valid points.
    pub points: usize,
    /// Invalid returns dropped (non-finite, at the viewpoint, invalid depth).
    pub invalid: usize,
    /// Exact 2D duplicates merged by the triangulation.
    pub duplicates: usize,
    /// Points behind the viewpoint, not triangulated.
    pub unprojectable: usize,
    /// Triangles of the triangulation (or mesh faces).
    pub triangles: usize,
    /// Triangles kept as surface.
    pub kept_triangles: usize,
    /// Triangles removed by the long-edge rule.
    pub removed_triangles: usize,
    /// Mesh faces dropped (invalid vertex, degenerate).
    pub dropped_faces: usize,
    /// Non-manifold mesh edges treated as boundary.
    pub nonmanifold_edges: usize,
    /// Median local spacing `h(v)` in the 2D domain.
    pub spacing: Option<f64>,
    /// The viewpoint used.
    pub viewpoint: P3,
    /// Whether the viewpoint is known (false: assumed).
    pub viewpoint_known: bool,
    /// The pinhole intrinsics used, for depth images (null otherwise): explicit
    /// flags, else the `--intrinsics` file, else `hfov`.
    pub intrinsics: Option<crate::view::Intrinsics>,
    /// For depth images, how the samples were stored and decoded (null otherwise).
    pub depth_image: Option<DepthImageReport>,
    /// Seconds per stage (null with `--no-timings`).
    pub timings: Option<ViewTimings>,
    /// Regions too small to be holes (`min_contour`).
    pub small_regions: usize,
    /// Border loops.
    pub borders: BordersReport,
    /// The holes.
    pub holes: Vec<HoleReport>,
    /// What `--fill` did: the repaired file, the pixels filled, each region
    /// filled with its mode (null without `--fill`).
    pub fill: Option<crate::outcome::FillOutcome>,
    /// What `--fill-mesh` added to the annotated PLY: the holes closed
    /// `{hole, points, faces}` and those left open (`skipped`); absent without
    /// `--fill-mesh`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_fill: Option<crate::outcome::MeshFill>,
}

/// The report of one input.
#[derive(Debug, Clone, Serialize)]
pub struct InputReport<'a> {
    /// The input as named on the command line.
    pub input: String,
    /// Every parameter in force.
    pub params: &'a Config,
    /// The views.
    pub views: Vec<ViewReport>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Builds the report of one view.
pub fn view_report(o: &ViewOutcome, timings: bool) -> ViewReport {
    let v = &o.view;
    let pixels_of = |l: &[u32]| -> Option<Vec<[u32; 2]>> {
        v.grid
            .as_ref()
            .map(|g| l.iter().map(|&i| g.pixels[i as usize]).collect())
    };
    let holes = o
        .holes
        .iter()
        .map(|h| HoleReport {
            id: h.hole.id,
            class: h.classification.class,
            class_source: h.class_source,
            evidence: h.evidence.clone(),
            reason: h.classification.reason.clone(),
            score: h.classification.score,
            irregularity: h.classification.irregularity,
            torsion_entropy: h.torsion_entropy,
            tangent_entropy: h.tangent_entropy,
            shape_index: h.shape_index,
            contour_points: h.hole.contour.len(),
            perimeter: h.hole.perimeter,
            area: h.hole.area,
            islands: h.hole.islands.len(),
            removed_triangles: h.hole.removed_triangles,
            contour: h
                .hole
                .contour
                .iter()
                .map(|&i| v.points[i as usize])
                .collect(),
            features: h.features.clone(),
            explanation: h.classification.explanation.clone(),
            contour_pixels: pixels_of(&h.hole.contour),
        })
        .collect();
    ViewReport {
        name: v.name.clone(),
        kind: v.kind,
        projection: o.mesh.projection,
        points: v.points.len(),
        invalid: v.invalid,
        duplicates: o.mesh.duplicates,
        unprojectable: o.mesh.unprojectable,
        triangles: o.mesh.triangles,
        kept_triangles: o.detection.faces.len(),
        removed_triangles: o.detection.removed_triangles,
        dropped_faces: v.dropped_faces,
        nonmanifold_edges: o.mesh.nonmanifold_edges,
        spacing: finite(o.mesh.median_spacing),
        viewpoint: v.viewpoint,
        viewpoint_known: v.viewpoint_known,
        intrinsics: v.intrinsics,
        depth_image: v.depth.as_ref().map(|d| DepthImageReport {
            layout: d.layout.clone(),
            sample: d.image.samples.type_name(),
            scale: (d.decoding.sensor != Some(crate::io::depth::Sensor::NyuRaw))
                .then_some(d.decoding.scale),
            sensor: d.decoding.sensor,
            invalid: d.decoding.invalid.clone(),
        }),
        timings: timings.then_some(o.timings),
        small_regions: o.detection.small_regions.len(),
        borders: BordersReport {
            count: o.detection.borders.len(),
            lengths: o.detection.borders.iter().map(|b| b.length).collect(),
        },
        holes,
        fill: o.fill.clone(),
        mesh_fill: o.mesh_fill.clone(),
    }
}

/// Whether a report written to `target` is pretty-printed: only for a file
/// ending in `.json` (any case); `.jsonl`, `.ndjson`, other names and standard
/// output get JSON Lines, whatever the number of inputs.
///
/// ```
/// use lacuna::io::atomic::Target;
/// use lacuna::io::report::pretty_for;
/// assert!(pretty_for(&Target::parse("run.json")));
/// assert!(!pretty_for(&Target::parse("run.jsonl")));
/// assert!(!pretty_for(&Target::parse("-")));
/// ```
pub fn pretty_for(target: &crate::io::atomic::Target) -> bool {
    match target {
        crate::io::atomic::Target::Stdout => false,
        crate::io::atomic::Target::Path(p) => p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json")),
    }
}

/// Encodes the report of one input: pretty JSON when `pretty`, else one line.
/// Always ends with a newline.
pub fn encode(
    input: &str,
    params: &Config,
    views: &[ViewOutcome],
    timings: bool,
    pretty: bool,
) -> Vec<u8> {
    let report = InputReport {
        input: input.to_string(),
        params,
        views: views.iter().map(|o| view_report(o, timings)).collect(),
    };
    let mut out = if pretty {
        serde_json::to_vec_pretty(&report)
    } else {
        serde_json::to_vec(&report)
    }
    .unwrap_or_default();
    out.push(b'\n');
    out
}

/// The report line of an input that failed (batch runs).
pub fn encode_failure(input: &str, error: &str) -> Vec<u8> {
    let mut out = serde_json::to_vec(&serde_json::json!({ "input": input, "error": error }))
        .unwrap_or_default();
    out.push(b'\n');
    out
}

/// Parses report text: one JSON object (pretty or not) or JSON Lines. Lines with
/// an `error` field (failed inputs) are kept; callers skip what they cannot use.
pub fn parse_reports(text: &str) -> Result<Vec<serde_json::Value>, serde_json::Error> {
    let mut out = Vec::new();
    for v in serde_json::Deserializer::from_str(text).into_iter::<serde_json::Value>() {
        out.push(v?);
    }
    Ok(out)
}
