//! The pipeline's stages as plain functions over plain data. [`crate::pipeline`]
//! runs them on threads connected by channels; [`process_view`] runs them one
//! after the other. Both give the same result.

use std::sync::Arc;

use crate::characterize::acquisition::{self, AcquisitionCues, Raster};
use crate::characterize::cues::{self, Domain, HoleGeometry};
use crate::characterize::{self, Features, Surface};
use crate::classify::{self, Classification};
use crate::config::Config;
use crate::cpu_time::ThreadTime;
use crate::detect::{ViewDetection, detect_view};
use crate::evidence::Plan;
use crate::geom::Boxes;
use crate::holes::{Detection, Hole};
use crate::mesh::projection::range_of;
use crate::mesh::{Mesher, TriangulateError};
use crate::outcome::{ClassSource, Evidence, HoleOutcome, MeshStats, ViewOutcome, ViewTimings};
use crate::view::{P3, Projection, RangeView};

/// A view after detection, shared read-only by the characterization of its
/// contours.
#[derive(Debug)]
pub struct DetectedView {
    /// The input view.
    pub view: RangeView,
    /// Kept faces, holes, borders.
    pub detection: Detection,
    /// The kept surface, indexed; `None` when the view has no hole.
    pub surface: Option<Surface>,
    /// 2D domain position of every point of the view (`TriMesh::positions`).
    pub positions: Vec<[f64; 2]>,
    /// The kept surface in the 2D domain, with ranges, for the depth-relation
    /// cue; `None` when the view has no hole.
    pub domain: Option<Domain>,
    /// The view's pixel grid, for the acquisition cues of organized views; `None`
    /// for scattered points, meshes, and views without holes.
    pub raster: Option<Raster>,
    /// What the triangulation was.
    pub mesh: MeshStats,
    /// CPU seconds spent so far (read, triangulate, detect).
    pub timings: ViewTimings,
    /// Cross-view evidence per hole (empty: none computed), [`evidence_stage`].
    pub evidence: Vec<Option<Evidence>>,
    /// The emitter's position relative to the camera, for the acquisition cues
    /// and the fill ([`crate::io::depth::emitter`]: `--baseline`, else the
    /// file's attribute, else the `--sensor` preset's).
    pub emitter: Option<[f64; 3]>,
}

/// Stage 2: triangulate and detect; index the kept surface for stage 3. With
/// `parallel`, the two indexes (3D surface, 2D domain) are built on two threads.
pub fn detect_stage(
    view: RangeView,
    config: &Config,
    read_seconds: f64,
    parallel: bool,
) -> Result<DetectedView, TriangulateError> {
    let ViewDetection {
        mesh,
        removal,
        detection,
        timings,
    } = detect_view(&view, &config.detect)?;
    let t0 = ThreadTime::now();
    let mut used = vec![false; view.points.len()];
    if !detection.holes.is_empty() {
        for f in &detection.faces {
            for &v in f {
                used[v as usize] = true;
            }
        }
    }
    let kept = || (0..view.points.len()).filter(|&i| used[i]);
    // Organized views in the pixel domain are indexed by pixel windows, unless
    // the reference path (`--mesher delaunay`) is asked for: k-d trees. Both
    // give the same answers (`characterize::surface`).
    let grid = view.grid.as_ref().filter(|_| {
        mesh.projection == Projection::Pixel
            && config.detect.triangulate.mesher != Some(Mesher::Delaunay)
    });
    let boxes = match grid {
        Some(_) => None,
        None => index_boxes(&detection.holes, &view.points, config),
    };
    // The reference path of an organized view keeps its pixel grid for what is
    // measured over pixel windows (the window curvature), so that both paths
    // measure the same.
    let pixel_grid = view
        .grid
        .as_ref()
        .filter(|_| mesh.projection == Projection::Pixel);
    let build_surface = || {
        let points = kept().map(|i| view.points[i]).collect();
        let surface = match (grid, view.intrinsics, &boxes) {
            (Some(g), Some(k), _) => {
                let pixels: Vec<[u32; 2]> = kept().map(|i| g.pixels[i]).collect();
                return Surface::organized(points, &pixels, g.width, g.height, k);
            }
            (_, _, Some(b)) => Surface::near(points, b.clone()),
            _ => Surface::new(points),
        };
        match (pixel_grid, view.intrinsics) {
            (Some(g), Some(k)) => {
                let pixels: Vec<[u32; 2]> = kept().map(|i| g.pixels[i]).collect();
                surface.with_pixels(&pixels, g.width, g.height, k)
            }
            _ => surface,
        }
    };
    let build_domain = || {
        let points = kept().filter_map(|i| {
            let p = *mesh.positions.get(i)?;
            Some((p, range_of(view.points[i], view.viewpoint, mesh.projection)))
        });
        match grid {
            Some(g) => Domain::organized(points, g.width, g.height),
            None => Domain::new(points),
        }
    };
    // CPU seconds of the helper thread, when one indexes the 2D domain.
    let mut helper_seconds = 0.0;
    let (surface, domain) = if detection.holes.is_empty() {
        (None, None)
    } else if parallel {
        let context = crate::isolate::Context::current();
        std::thread::scope(|s| {
            let domain = s.spawn(|| {
                let _working = context.enter();
                crate::isolate::inject("index");
                let t = ThreadTime::now();
                let d = build_domain();
                (d, t.elapsed())
            });
            let surface = build_surface();
            // A panic while indexing is a bug; pass it on.
            let (domain, seconds) = domain
                .join()
                .unwrap_or_else(|e| std::panic::resume_unwind(e));
            helper_seconds = seconds;
            (Some(surface), Some(domain))
        })
    } else {
        (Some(build_surface()), Some(build_domain()))
    };
    let raster = if detection.holes.is_empty() {
        None
    } else {
        Raster::from_view(&view)
    };
    let index_seconds = t0.elapsed() + helper_seconds;
    let emitter = crate::io::depth::emitter(
        config.characterize.baseline,
        view.depth.as_deref(),
        config.read.sensor,
    );
    Ok(DetectedView {
        raster,
        emitter,
        mesh: MeshStats {
            projection: mesh.projection,
            triangles: mesh.triangles.len(),
            duplicates: mesh.duplicates,
            unprojectable: mesh.unprojectable,
            nonmanifold_edges: mesh.nonmanifold_edges,
            median_spacing: removal.median_spacing,
        },
        timings: ViewTimings {
            read: read_seconds,
            triangulate: timings.triangulate,
            detect: timings.detect + index_seconds,
            characterize: 0.0,
        },
        positions: mesh.positions,
        view,
        detection,
        surface,
        domain,
        evidence: Vec::new(),
    })
}

/// Above this many holes the per-point box test would cost more than it saves.
const MAX_INDEX_BOXES: usize = 32;

/// Boxes around the hole contours inside which the 3D surface index is built
/// ([`Surface::near`]): the context (within `context_radius_factor` median
/// spacings of a contour) and its points' nearest neighbours are all that the
/// characterization asks of it, so the points far from every hole need no index.
/// Answers stay exact: a query the boxes cannot guarantee goes to a full index.
/// `None`: index every point.
fn index_boxes(holes: &[Hole], points: &[P3], config: &Config) -> Option<Boxes<3>> {
    if holes.is_empty() || holes.len() > MAX_INDEX_BOXES {
        return None;
    }
    let mut b = Boxes::default();
    for h in holes {
        let contour: Vec<P3> = h.contour.iter().map(|&i| points[i as usize]).collect();
        // Three context radii: the context itself, then room for its points'
        // neighbours.
        let radius = config.characterize.context_radius_factor
            * crate::characterize::context::median_spacing(&contour);
        b.push_around(contour.iter().copied(), 3.0 * radius);
    }
    Some(b)
}

/// The result of stage 3 for one contour.
#[derive(Debug, Clone)]
pub struct CharacterizedHole {
    /// What characterization measured.
    pub features: Features,
    /// The decision.
    pub classification: Classification,
    /// CPU seconds of the worker that characterized it.
    pub seconds: f64,
}

/// Stage 3: characterize and classify hole `index` of a detected view.
pub fn characterize_stage(d: &DetectedView, index: usize, config: &Config) -> CharacterizedHole {
    let t0 = ThreadTime::now();
    let hole: &Hole = &d.detection.holes[index];
    let contour: Vec<P3> = hole
        .contour
        .iter()
        .map(|&i| d.view.points[i as usize])
        .collect();
    let mut empty = None;
    let surface = stored_or(&d.surface, &mut empty, || Surface::new(Vec::new()));
    // A hole with fewer than `min_contour` points was kept for its rim length in
    // spacings (scattered views, `holes::Params::min_contour`): its descriptors are
    // computed on the contour resampled to the fewest points they need.
    let need = config.characterize.min_points();
    let resampled = (contour.len() < need && contour.len() < config.detect.holes.min_contour)
        .then(|| characterize::cues::resample_closed(&contour, need))
        .filter(|r| !r.is_empty());
    let mut features = characterize::characterize(
        resampled.as_deref().unwrap_or(&contour),
        surface,
        d.view.viewpoint,
        &config.characterize,
    );
    features.contour_points = contour.len();
    let mut c = hole_cues(d, hole, &contour, config);
    if !d.view.viewpoint_known {
        // Sizes as angles need the sensor's distance; an assumed viewpoint (a
        // Stanford range grid's, 10 bounding-box diagonals away) would make them
        // up, and they would decide alone (issue #13). The rim's depth spread is
        // over the same invented range (2.5 times too small at 2.5 m for a
        // scanner 1 m away), so it goes too.
        (c.angular_perimeter, c.angular_area, c.depth_spread) = (None, None, None);
    }
    features.cues = Box::new(c);
    features.acquisition = acquisition_cues(d, hole, &contour);
    let classification = classify::classify(&features, &config.classify);
    CharacterizedHole {
        features,
        classification,
        seconds: t0.elapsed(),
    }
}

/// The acquisition cues of `hole` of an organized view (its 3D contour given),
/// with the view's emitter ([`DetectedView::emitter`]).
fn acquisition_cues(d: &DetectedView, hole: &Hole, contour: &[P3]) -> AcquisitionCues {
    let (Some(raster), Some(grid)) = (&d.raster, &d.view.grid) else {
        return AcquisitionCues::default();
    };
    let pixel = |&i: &u32| {
        grid.pixels
            .get(i as usize)
            .map_or([f64::NAN; 2], |p| [f64::from(p[0]), f64::from(p[1])])
    };
    let contour_px: Vec<[f64; 2]> = hole.contour.iter().map(pixel).collect();
    // The emitter's geometry is a pinhole camera's; range grids get the
    // direction-free cues.
    let baseline = d.emitter.filter(|_| raster.focal.is_some());
    acquisition::compute(raster, &contour_px, contour, d.view.viewpoint, baseline)
}

/// The physical cues of `hole` (its 3D contour given), from the view's 2D domain.
fn hole_cues(d: &DetectedView, hole: &Hole, contour: &[P3], config: &Config) -> cues::Cues {
    let vp = d.view.viewpoint;
    let range = |&i: &u32| range_of(d.view.points[i as usize], vp, d.mesh.projection);
    let at = |&i: &u32| {
        d.positions
            .get(i as usize)
            .copied()
            .unwrap_or([f64::NAN; 2])
    };
    let contour_2d: Vec<[f64; 2]> = hole.contour.iter().map(at).collect();
    let ranges: Vec<f64> = hole.contour.iter().map(range).collect();
    let island_ranges: Vec<f64> = hole.islands.iter().flatten().map(range).collect();
    let geometry = HoleGeometry {
        contour,
        contour_2d: &contour_2d,
        ranges: &ranges,
        island_ranges: &island_ranges,
        perimeter: hole.perimeter,
        area: hole.area,
        viewpoint: vp,
        viewpoint_known: d.view.viewpoint_known,
    };
    let mut empty = None;
    let domain = stored_or(&d.domain, &mut empty, || Domain::new(Vec::new()));
    cues::compute(&geometry, domain, &config.characterize)
}

/// Stage 2b (with poses): the cross-view evidence for every hole of input
/// `input` of `plan`, into `d.evidence`; its CPU time counts as detection.
pub fn evidence_stage(d: &mut DetectedView, plan: &Plan, input: usize, config: &Config) {
    let t0 = ThreadTime::now();
    d.evidence = plan.evidence(
        input,
        &d.view,
        &d.detection.holes,
        &config.read,
        &config.evidence,
    );
    d.timings.detect += t0.elapsed();
}

/// Stage 4: puts a detected view and its characterized holes together.
/// `results[i]` belongs to hole `i`.
pub fn assemble(d: Arc<DetectedView>, results: Vec<CharacterizedHole>) -> ViewOutcome {
    // The pipeline hands over the last reference; a shared one is copied.
    let d = Arc::try_unwrap(d).unwrap_or_else(|s| DetectedView {
        view: s.view.clone(),
        detection: s.detection.clone(),
        surface: None,
        positions: s.positions.clone(),
        domain: None,
        raster: None,
        mesh: s.mesh,
        timings: s.timings,
        evidence: s.evidence.clone(),
        emitter: s.emitter,
    });
    let mut detection = d.detection;
    let holes_in = std::mem::take(&mut detection.holes);
    let mut timings = d.timings;
    timings.characterize = results.iter().map(|r| r.seconds).sum();
    let mut evidence = d.evidence;
    evidence.resize(holes_in.len(), None);
    let holes = holes_in
        .into_iter()
        .zip(results)
        .zip(evidence)
        .map(|((hole, r), evidence)| {
            let mut classification = r.classification;
            // A decisive verdict decides; the model's score stays as it was.
            let decided = evidence.as_ref().and_then(|e| e.verdict.class());
            let class_source = match decided {
                Some(c) => {
                    classification.class = c;
                    classification.reason = None;
                    ClassSource::Evidence
                }
                None => ClassSource::Model,
            };
            HoleOutcome {
                hole,
                torsion_entropy: r.features.torsion_entropy,
                tangent_entropy: r.features.tangent_entropy,
                shape_index: r.features.shape_index,
                features: crate::model::feature_vector(&r.features),
                classification,
                evidence,
                class_source,
            }
        })
        .collect();
    ViewOutcome {
        view: d.view,
        mesh: d.mesh,
        detection,
        holes,
        timings,
        fill: None,
        mesh_fill: None,
        emitter: d.emitter,
    }
}

/// The index `stored` with the view, or (a view without holes has none) an
/// empty one made by `make` and kept in `slot`.
fn stored_or<'a, T>(
    stored: &'a Option<T>,
    slot: &'a mut Option<T>,
    make: impl FnOnce() -> T,
) -> &'a T {
    match stored {
        Some(s) => s,
        None => slot.insert(make()),
    }
}

/// Runs every stage on one view, without threads.
///
/// ```
/// use lacuna::synth::fixtures::{plane_grid, Gap, PlaneGrid};
/// let grid = PlaneGrid {
///     gaps: vec![Gap::Disk { center: [0.4, 0.4], radius: 0.15 }],
///     ..PlaneGrid::default()
/// };
/// let out = lacuna::stages::process_view(plane_grid(&grid), &Default::default()).unwrap();
/// assert_eq!(out.holes.len(), 1);
/// ```
pub fn process_view(view: RangeView, config: &Config) -> Result<ViewOutcome, TriangulateError> {
    let d = detect_stage(view, config, 0.0, false)?;
    let results = (0..d.detection.holes.len())
        .map(|i| characterize_stage(&d, i, config))
        .collect();
    Ok(assemble(Arc::new(d), results))
}
