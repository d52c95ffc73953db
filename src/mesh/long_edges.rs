//! The too-long-edge rule (SPEC "Hole detection" step 3).
//!
//! An edge `(a, b)` is too long when
//! * it spans a gap in the sampling: for organized views (and any view with an
//!   explicit `k`), its 2D length exceeds `alpha * min(h(a), h(b))`; for
//!   scattered points (PLY points, LAS/LAZ), its length in the robust anisotropic
//!   metric ([`super::spacing::local_metrics`]) exceeds `alpha` at both ends (in
//!   spacings measured in the edge's own direction), or
//! * the ranges of its ends differ by more than `depth_jump` of the nearer one (a
//!   depth discontinuity; for `xy`, an absolute height step `max_step`), or
//! * its 3D length exceeds `max_edge`, when given.
//!
//! A triangle with a too-long edge is removed. Range meshes remove nothing.

use serde::{Deserialize, Serialize};

use super::spacing::{Metric, length_2d, local_metrics, local_spacing, median};
use super::{NONE, TriMesh};
use crate::geom::dist;
use crate::view::{InputKind, Projection, RangeView};

/// Parameters of the long-edge rule. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The local spacing `h(v)` as the k-th shortest incident edge, for every
    /// view. Default (`None`): k = 2 for organized views (pixel grids) and meshes;
    /// for scattered points (PLY points, LAS/LAZ) the robust anisotropic metric
    /// of [`super::spacing::local_metrics`], the same for every scattered format
    /// (docs/ALGORITHM.md, "Local spacing", has the measurements).
    pub k: Option<usize>,
    /// An edge longer than `alpha * min(h(a), h(b))` in 2D (scattered points:
    /// longer than `alpha` local spacings in its own direction at both ends)
    /// spans a gap (default 3).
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
    /// The per-vertex sampling metrics of scattered views (empty for organized
    /// views, meshes and `--k`): [`crate::holes`] measures contour lengths in them.
    pub metrics: Vec<Metric>,
}

/// The k of the k-th shortest edge rule for organized views and meshes.
pub const GRID_K: usize = 2;

/// Whether the default spacing of `kind` is the anisotropic metric (scattered
/// points) rather than the k-th shortest edge (see [`Params::k`]).
pub fn uses_metric(kind: InputKind) -> bool {
    matches!(kind, InputKind::PlyPoints | InputKind::Las)
}

/// How the gap test measures an edge.
enum Gap {
    /// `len > alpha * min(h(a), h(b))`.
    Shortest(Vec<f64>),
    /// `min(|e|_a, |e|_b) > alpha` in the two ends' metrics.
    Metric(Vec<Metric>),
}

/// Which triangles have an edge `too_long(a, b)`: each undirected edge is
/// judged once, and marks both of its triangles.
fn mark_long(mesh: &TriMesh, too_long: impl Fn(usize, usize) -> bool) -> Vec<bool> {
    let mut removed = vec![false; mesh.triangles.len()];
    for (t, (tri, nb)) in mesh.triangles.iter().zip(&mesh.neighbors).enumerate() {
        for e in 0..3 {
            let u = nb[e];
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
    removed
}

/// Applies the rule to every edge of `mesh` (whose points are `view.points`).
pub fn remove_long_edges(view: &RangeView, mesh: &TriMesh, params: &Params) -> Removal {
    // Organized views: h and its median from the pixel grid (grid_edges).
    let mut grid_median = None;
    let gap = match params.k {
        None if uses_metric(view.kind) && !mesh.from_mesh => Gap::Metric(local_metrics(mesh)),
        k => {
            let k = k.unwrap_or(GRID_K);
            match super::grid_edges::grid_spacing(view, mesh, k) {
                Some(h) => {
                    grid_median = Some(super::grid_edges::grid_median(&h));
                    Gap::Shortest(h)
                }
                None => Gap::Shortest(local_spacing(mesh, k)),
            }
        }
    };
    let median_spacing = match &gap {
        Gap::Shortest(h) => grid_median.unwrap_or_else(|| median(h)),
        Gap::Metric(m) => median(&m.iter().map(Metric::mean_spacing).collect::<Vec<_>>()),
    };
    if mesh.from_mesh {
        return Removal {
            removed: vec![false; mesh.triangles.len()],
            count: 0,
            median_spacing,
            metrics: Vec::new(),
        };
    }
    let vp = view.viewpoint;
    let xy = mesh.projection == Projection::Xy;
    let range: Vec<f64> = view
        .points
        .iter()
        .map(|&p| super::projection::range_of(p, vp, mesh.projection))
        .collect();
    let removed = match &gap {
        // The organized views' case, with each point's position, h and range
        // side by side: the same tests in the same arithmetic.
        Gap::Shortest(h) if !xy && params.max_edge.is_none() => {
            let point: Vec<[f64; 4]> = (mesh.positions.iter().zip(h).zip(&range))
                .map(|((&[x, y], &h), &r)| [x, y, h, r])
                .collect();
            let (alpha, depth_jump) = (params.alpha, params.depth_jump);
            mark_long(mesh, |a, b| {
                let (a, b) = (&point[a], &point[b]);
                length_2d([a[0], a[1]], [b[0], b[1]]) > alpha * a[2].min(b[2])
                    || depth_jump.is_some_and(|j| (a[3] - b[3]).abs() > j * a[3].min(b[3]))
            })
        }
        _ => mark_long(mesh, |a: usize, b: usize| -> bool {
            let (pa, pb) = (mesh.positions[a], mesh.positions[b]);
            let spans_gap = match &gap {
                Gap::Shortest(h) => length_2d(pa, pb) > params.alpha * h[a].min(h[b]),
                Gap::Metric(m) => {
                    let e = [pb[0] - pa[0], pb[1] - pa[1]];
                    m[a].length(e).min(m[b].length(e)) > params.alpha
                }
            };
            if spans_gap {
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
        }),
    };
    let count = removed.iter().filter(|&&r| r).count();
    let metrics = match gap {
        Gap::Metric(m) => m,
        Gap::Shortest(_) => Vec::new(),
    };
    Removal {
        removed,
        count,
        median_spacing,
        metrics,
    }
}
