//! The detection stage as one plain function: triangulate a view, apply the
//! long-edge rule and find its holes ([`detect_view`]).

use serde::{Deserialize, Serialize};

use crate::cpu_time::ThreadTime;
use crate::holes::{self, Detection};
use crate::mesh::long_edges::{self, Removal};
use crate::mesh::{self, TriMesh, TriangulateError};
use crate::view::RangeView;

/// Parameters of the whole detection stage. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Triangulation domain.
    pub triangulate: mesh::Params,
    /// The long-edge rule.
    pub long_edges: long_edges::Params,
    /// Regions, contours, border rule.
    pub holes: holes::Params,
}

/// CPU seconds of the calling thread in each step of [`detect_view`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DetectTimings {
    /// Projection and Delaunay triangulation.
    pub triangulate: f64,
    /// Spacing, long-edge rule, regions and contours.
    pub detect: f64,
}

/// The result of [`detect_view`].
#[derive(Debug, Clone)]
pub struct ViewDetection {
    /// The triangulation.
    pub mesh: TriMesh,
    /// Which triangles were removed.
    pub removal: Removal,
    /// Holes, borders, kept faces.
    pub detection: Detection,
    /// Time per step.
    pub timings: DetectTimings,
}

/// Triangulates `view` and finds its holes.
///
/// ```
/// use lacuna::synth::fixtures::{plane_grid, Gap, PlaneGrid};
/// let grid = PlaneGrid {
///     gaps: vec![Gap::Disk { center: [0.4, 0.4], radius: 0.15 }],
///     ..PlaneGrid::default()
/// };
/// let found = lacuna::detect::detect_view(&plane_grid(&grid), &Default::default()).unwrap();
/// assert_eq!(found.detection.holes.len(), 1);
/// ```
pub fn detect_view(view: &RangeView, params: &Params) -> Result<ViewDetection, TriangulateError> {
    let t0 = ThreadTime::now();
    let mesh = mesh::triangulate(view, &params.triangulate)?;
    let triangulate = t0.elapsed();
    let t1 = ThreadTime::now();
    let removal = long_edges::remove_long_edges(view, &mesh, &params.long_edges);
    let detection = holes::detect(
        view,
        &mesh,
        &removal.removed,
        &removal.metrics,
        &params.holes,
    );
    let detect = t1.elapsed();
    Ok(ViewDetection {
        mesh,
        removal,
        detection,
        timings: DetectTimings {
            triangulate,
            detect,
        },
    })
}
