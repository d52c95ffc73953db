//! The too-long-edge rule (SPEC "Hole detection" step 3).
//!
//! An edge `(a, b)` is too long when
//! * its 2D length exceeds `alpha * min(h(a), h(b))` (a gap in the sampling), or
//! * the ranges of its ends differ by more than `depth_jump` of the nearer one (a
//!   depth discontinuity; for `xy`, an absolute height step `max_step`), or
//! * its 3D length exceeds `max_edge`, when given.
//!
//! A triangle with a too-long edge is removed. Range meshes remove nothing.

use serde::{Deserialize, Serialize};

use super::spacing::{length_2d, local_spacing, median};
use super::{NONE, TriMesh};
use crate::geom::dist;
use crate::view::{InputKind, Projection, RangeView};

/// Parameters of the long-edge rule. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Which shortest incident edge defines the local spacing `h(v)`. Default
    /// (`None`): 2 for pixel grids and meshes; 3 for scattered PLY points, whose
    /// jittered samples often have one very close neighbour (on the 928k-point
    /// scattered view of `benches/e2e.rs`, 48 dropouts and one occlusion, alpha 3:
    /// k = 2 finds 829 holes, k = 3 finds 50); 6 for LAS/LAZ, whose airborne scan
    /// lines sample far more densely along than across the track (on
    /// `data/autzen_trim.laz` k = 2 tears the tile into 156 holes, k = 6 leaves 2).
    pub k: Option<usize>,
    /// An edge longer than `alpha * min(h(a), h(b))` in 2D spans a gap (default 3).
    pub alpha: f64,
    /// Relative range difference that marks a depth discontinuity (default 0.05,
    /// chosen on the labeled benchmark, docs/BENCHMARK.md: 0.03 tore noisy far
    /// surfaces into 213 spurious holes on 120 training depth maps, 0.05 leaves 5
    /// at the same recall; `None` turns the rule off). Not used for `xy`.
    pub depth_jump: Option<f64>,
    /// Absolute height step for the `xy` projection (default: off).
    pub max_step: Option<f64>,
    /// Absolute 3D edge length limit (default: off).
    pub max_edge: Option<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            k: None,
            alpha: 3.0,
            depth_jump: Some(0.05),
            max_step: None,
            max_edge: None,
        }
    }
}

/// Which triangles the rule removed.
#[derive(Debug, Clone)]
pub struct Removal {
    /// `removed[t]` for every triangle.
    pub removed: Vec<bool>,
    /// Number of removed triangles.
    pub count: usize,
    /// Median of `h(v)` over the points of the mesh (2D domain units).
    pub median_spacing: f64,
}

/// The default `k` for an input kind (see [`Params::k`]).
pub fn default_k(kind: InputKind) -> usize {
    match kind {
        InputKind::Las => 6,
        InputKind::PlyPoints => 3,
        _ => 2,
    }
}

/// Applies the rule to every edge of `mesh` (whose points are `view.points`).
pub fn remove_long_edges(view: &RangeView, mesh: &TriMesh, params: &Params) -> Removal {
    let k = params.k.unwrap_or_else(|| default_k(view.kind));
    // Organized views: the same h and median from the pixel grid (grid_edges).
    let (h, median_spacing) = match super::grid_edges::grid_spacing(view, mesh, k) {
        Some(h) => {
            let m = super::grid_edges::grid_median(&h);
            (h, m)
        }
        None => {
            let h = local_spacing(mesh, k);
            let m = median(&h);
            (h, m)
        }
    };
    if mesh.from_mesh {
        return Removal {
            removed: vec![false; mesh.triangles.len()],
            count: 0,
            median_spacing,
        };
    }
    let vp = view.viewpoint;
    let xy = mesh.projection == Projection::Xy;
    let range: Vec<f64> = view
        .points
        .iter()
        .map(|&p| super::projection::range_of(p, vp, mesh.projection))
        .collect();
    let too_long = |a: usize, b: usize| -> bool {
        let len = length_2d(mesh.positions[a], mesh.positions[b]);
        if len > params.alpha * h[a].min(h[b]) {
            return true;
        }
        let jump = (range[a] - range[b]).abs();
        if xy {
            if params.max_step.is_some_and(|s| jump > s) {
                return true;
            }
        } else if params
            .depth_jump
            .is_some_and(|j| jump > j * range[a].min(range[b]))
        {
            return true;
        }
        params
            .max_edge
            .is_some_and(|m| dist(view.points[a], view.points[b]) > m)
    };
    let mut removed = vec![false; mesh.triangles.len()];
    // Judge each undirected edge once and mark both of its triangles.
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let u = mesh.neighbors[t][e];
            if u != NONE && (u as usize) < t {
                continue;
            }
            if too_long(tri[e] as usize, tri[(e + 1) % 3] as usize) {
                removed[t] = true;
                if u != NONE {
                    removed[u as usize] = true;
                }
            }
        }
    }
    let count = removed.iter().filter(|&&r| r).count();
    Removal {
        removed,
        count,
        median_spacing,
    }
}
