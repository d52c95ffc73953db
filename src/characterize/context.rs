//! The context of a hole (paper section 3, SPEC steps 1-5): the kept-surface points
//! near its contour, their PCA curvature and normal (eq. 1-3), the region growing of
//! Algorithm 1, and the size-weighted shape index of the clusters (eq. 5).
//!
//! * Context: the surface points within `context_radius_factor x` (median contour
//!   spacing) of any contour point.
//! * PCA: the `pca_neighbours` nearest surface points (the point itself included),
//!   covariance with `n - 1` (eq. 1), eigenvalues `l0 <= l1 <= l2`,
//!   `c = l0 / (l0 + l1 + l2)` (eq. 3, read with the right indices), normal = the
//!   eigenvector of `l0` turned toward the viewpoint. On organized views (a
//!   surface with its pixel grid, [`Surface::has_pixels`], whichever index
//!   answers its queries) `c` comes from the moments of the pixel
//!   window of half-width `moment_window` around the point instead
//!   ([`window_curvature`]): a different feature (the nearest points of a depth
//!   map often lie on one depth terrace); the spacing and the growth
//!   neighbourhoods below are the same either way.
//! * Growth radius: `growth_radius_factor x` the median distance from a context
//!   point to its nearest other surface point (a spacing measured on the surface,
//!   available from the PCA query); the median contour spacing stands in when that
//!   is 0.
//! * Region growing: the seed is the lowest-index unclustered context point; the
//!   cluster's members are expanded breadth-first in index order through their
//!   growth-radius neighbourhoods (context points only); a candidate joins when the
//!   variance of `c` over the cluster with it stays below `beta`, otherwise it is
//!   left for a later cluster. Clusters under `min_cluster_size` points are dropped.
//! * Shape: per cluster, the local frame at the member nearest the centroid with the
//!   cluster's PCA normal (toward the viewpoint), a quadric height field, `k1 >= k2`,
//!   and the shape index (see [`super::shape_index`]); planar when
//!   `max(|k1|, |k2|) x radius < flatness_tolerance`.
//! * `SI = sum |C_i| s_i / sum |C_i|` over the clusters that have a shape index.

use std::collections::VecDeque;

use nalgebra::{Matrix3, SymmetricEigen};

use super::shape_index::{Frame, PatchShape, patch_shape};
use super::{Neighbour, Params, Surface};
use crate::geom::{dist_sq, dot, norm};
use crate::view::P3;

/// PCA of a neighbourhood (eq. 1-3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pca {
    /// Centroid (eq. 2).
    pub centroid: P3,
    /// Eigenvalues of the covariance, ascending: `l0 <= l1 <= l2`.
    pub eigenvalues: [f64; 3],
    /// Unit eigenvector of `l0`, turned toward the viewpoint.
    pub normal: P3,
    /// Surface variation `c = l0 / (l0 + l1 + l2)` (0 when the sum is 0).
    pub curvature: f64,
}

/// Centroid (eq. 2) and covariance normalized by `n - 1` (eq. 1) of `points`;
/// `None` for an empty set. The one formula of [`pca`] and [`curvature`].
fn covariance(points: &[P3]) -> Option<(P3, Matrix3<f64>)> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let mut c = [0.0; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    let mut cov = Matrix3::<f64>::zeros();
    for p in points {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for r in 0..3 {
            for s in 0..3 {
                cov[(r, s)] += d[r] * d[s];
            }
        }
    }
    if points.len() > 1 {
        cov /= n - 1.0;
    }
    Some((c, cov))
}

/// Eigenvalues ascending, clamped at 0, in the order [`pca`] reports them.
fn ascending(values: [f64; 3]) -> [f64; 3] {
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    order.map(|i| values[i].max(0.0))
}

/// `c = l0 / (l0 + l1 + l2)` (0 when the sum is 0 or not finite).
fn variation(ev: [f64; 3]) -> f64 {
    let sum = ev[0] + ev[1] + ev[2];
    let curvature = if sum > 0.0 { ev[0] / sum } else { 0.0 };
    if curvature.is_finite() {
        curvature
    } else {
        0.0
    }
}

/// The surface variation `c` of [`pca`] alone, bit for bit the same, without
/// the eigenvectors (nalgebra's eigenvalue-only decomposition runs the same
/// iteration on the same tridiagonal matrix); 0 for an empty set.
///
/// ```
/// use lacuna::characterize::context::{curvature, pca};
/// let pts = [[0.0, 0.0, 1.0], [1.0, 0.2, 1.1], [0.0, 1.0, 0.9], [1.0, 1.0, 1.3], [0.5, 0.4, 1.0]];
/// assert_eq!(curvature(&pts), pca(&pts, [0.0; 3]).unwrap().curvature);
/// ```
pub fn curvature(points: &[P3]) -> f64 {
    let Some((_, cov)) = covariance(points) else {
        return 0.0;
    };
    let e = cov.symmetric_eigenvalues();
    variation(ascending([e[0], e[1], e[2]]))
}

/// The eigenvalues of the symmetric matrix `a` in closed form (the
/// trigonometric solution of the characteristic cubic), in no particular
/// order; the smallest to rounding (about `1e-16` times the largest) when it
/// is a simple root, which is what [`variation`] needs.
fn symmetric_eigenvalues_3(a: [[f64; 3]; 3]) -> [f64; 3] {
    let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let dev = [a[0][0] - q, a[1][1] - q, a[2][2] - q];
    let p2 = dev[0] * dev[0] + dev[1] * dev[1] + dev[2] * dev[2] + 2.0 * off;
    if off == 0.0 || !p2.is_finite() || p2 <= 0.0 {
        // Diagonal (or not finite).
        return [a[0][0], a[1][1], a[2][2]];
    }
    let p = (p2 / 6.0).sqrt();
    // B = (A - qI) / p; r = det(B) / 2, in [-1, 1] up to rounding.
    let b = |r: usize, c: usize| if r == c { dev[r] / p } else { a[r][c] / p };
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(1, 2))
        - b(0, 1) * (b(0, 1) * b(2, 2) - b(1, 2) * b(0, 2))
        + b(0, 2) * (b(0, 1) * b(1, 2) - b(1, 1) * b(0, 2));
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let mut smallest = q + 2.0 * p * (phi + std::f64::consts::TAU / 3.0).cos();
    // The trigonometric form keeps only about half the digits of the smallest
    // when the two larger nearly coincide (a flat, round window): polish it by
    // Newton steps on det(A - l I), accurate to rounding at a simple root.
    for _ in 0..2 {
        let m = [a[0][0] - smallest, a[1][1] - smallest, a[2][2] - smallest];
        let minors = [
            m[1] * m[2] - a[1][2] * a[1][2],
            m[0] * m[2] - a[0][2] * a[0][2],
            m[0] * m[1] - a[0][1] * a[0][1],
        ];
        let f = m[0] * minors[0] - a[0][1] * (a[0][1] * m[2] - a[1][2] * a[0][2])
            + a[0][2] * (a[0][1] * a[1][2] - m[1] * a[0][2]);
        let df = -(minors[0] + minors[1] + minors[2]);
        let next = smallest - f / df;
        if df != 0.0 && next.is_finite() {
            smallest = next;
        }
    }
    [smallest, 3.0 * q - largest - smallest, largest]
}

/// The surface variation `c = l0 / (l0 + l1 + l2)` of the points on the pixel
/// window of half-width `half_width` around surface point `i` (organized views;
/// eq. 1-3 over the window's summed moments instead of the `k` nearest), only
/// the pixels whose depth differs from point `i`'s by at most `depth_gate`
/// times it when a gate is given. `None` when the surface has no pixel grid
/// ([`Surface::has_pixels`]).
///
/// On a depth map the `k` nearest points of a point often lie on one depth
/// terrace (the sensor quantizes depth), where their `c` is 0; the window
/// spans the terraces around the point, as the surface does.
///
/// ```
/// use lacuna::characterize::{context::window_curvature, Surface};
/// use lacuna::view::Intrinsics;
/// let k = Intrinsics::from_hfov(20, 20, 60.0);
/// let (mut pts, mut px) = (Vec::new(), Vec::new());
/// for v in 0..20 {
///     for u in 0..20 {
///         let z = 2.0 + 0.1 * ((u as f64 - 10.0).powi(2) + (v as f64 - 10.0).powi(2)) / 100.0;
///         pts.push(k.unproject_planar(u as f64, v as f64, if u < 10 { 2.0 } else { z }));
///         px.push([u, v]);
///     }
/// }
/// let s = Surface::organized(pts, &px, 20, 20, k);
/// let flat = window_curvature(&s, 5 * 20 + 3, 2, None).unwrap();
/// let bent = window_curvature(&s, 5 * 20 + 16, 2, None).unwrap();
/// assert!(flat < 1e-12 && bent > 1e-6);
/// assert_eq!(window_curvature(&Surface::new(Vec::new()), 0, 2, None), None);
/// ```
pub fn window_curvature(
    surface: &Surface,
    i: usize,
    half_width: usize,
    depth_gate: Option<f64>,
) -> Option<f64> {
    let o = *surface.points.get(i)?;
    let limit = depth_gate.map_or(f64::INFINITY, |g| g * o[2].abs());
    // Moments about point i (small coordinates: no cancellation).
    let (mut n, mut s, mut ss) = (0.0, [0.0; 3], [0.0; 6]);
    let organized = surface.for_each_in_window(i, half_width, |j| {
        let q = surface.points[j];
        let d = [q[0] - o[0], q[1] - o[1], q[2] - o[2]];
        if d[2].abs() > limit {
            return;
        }
        n += 1.0;
        for k in 0..3 {
            s[k] += d[k];
        }
        ss[0] += d[0] * d[0];
        ss[1] += d[0] * d[1];
        ss[2] += d[0] * d[2];
        ss[3] += d[1] * d[1];
        ss[4] += d[1] * d[2];
        ss[5] += d[2] * d[2];
    });
    if !organized {
        return None;
    }
    if n < 2.0 {
        return Some(0.0);
    }
    // n times the covariance: the scale cancels in c.
    let m = |k: usize, a: usize, b: usize| ss[k] - s[a] * s[b] / n;
    let (xy, xz, yz) = (m(1, 0, 1), m(2, 0, 2), m(4, 1, 2));
    let cov = [
        [m(0, 0, 0), xy, xz],
        [xy, m(3, 1, 1), yz],
        [xz, yz, m(5, 2, 2)],
    ];
    Some(variation(ascending(symmetric_eigenvalues_3(cov))))
}

/// PCA of `points` with covariance normalized by `n - 1` (eq. 1); the normal is
/// oriented so that it points from the centroid toward `viewpoint`. `None` for an
/// empty set.
///
/// ```
/// use lacuna::characterize::context::pca;
/// let pts = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0]];
/// let p = pca(&pts, [0.0, 0.0, 0.0]).unwrap();
/// assert!(p.curvature.abs() < 1e-12);
/// assert!((p.normal[2] + 1.0).abs() < 1e-12); // toward the viewpoint at the origin
/// ```
pub fn pca(points: &[P3], viewpoint: P3) -> Option<Pca> {
    let (c, cov) = covariance(points)?;
    let eig = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let ev = ascending([eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]]);
    let v = eig.eigenvectors.column(order[0]);
    let mut normal = [v[0], v[1], v[2]];
    let to_view = [
        viewpoint[0] - c[0],
        viewpoint[1] - c[1],
        viewpoint[2] - c[2],
    ];
    if dot(normal, to_view) < 0.0 {
        normal = [-normal[0], -normal[1], -normal[2]];
    }
    let ok = normal.iter().chain(ev.iter()).all(|x| x.is_finite()) && norm(normal) > 0.5;
    let normal = if ok { normal } else { [0.0, 0.0, 1.0] };
    Some(Pca {
        centroid: c,
        eigenvalues: ev,
        normal,
        curvature: variation(ev),
    })
}

/// One cluster of context points and its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Surface indices of the members, in the order they joined.
    pub members: Vec<usize>,
    /// Mean PCA curvature `c` of the members.
    pub mean_curvature: f64,
    /// Variance of `c` over the members.
    pub curvature_variance: f64,
    /// Frame origin: the member nearest the centroid.
    pub origin: P3,
    /// Cluster PCA normal, toward the viewpoint.
    pub normal: P3,
    /// Fitted shape; `None` when the quadric is undetermined.
    pub shape: Option<PatchShape>,
    /// Whether the cluster counts as planar (bending below the flatness tolerance).
    pub planar: bool,
    /// Shape index; `None` when planar or undetermined.
    pub shape_index: Option<f64>,
}

/// Everything the context analysis measured for one contour.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContextAnalysis {
    /// Surface indices of the context points, ascending.
    pub points: Vec<usize>,
    /// PCA curvature `c` of each context point (same order as `points`).
    pub curvature: Vec<f64>,
    /// Context radius used (scene units).
    pub radius: f64,
    /// Growth radius used by the region growing (scene units).
    pub growth_radius: f64,
    /// Kept clusters (at least `min_cluster_size` points).
    pub clusters: Vec<Cluster>,
    /// Size-weighted shape index over the clusters that have one (eq. 5).
    pub shape_index: Option<f64>,
}

/// Median of the distances between successive contour points (cyclic); 0 for
/// fewer than two points.
pub fn median_spacing(contour: &[P3]) -> f64 {
    let n = contour.len();
    if n < 2 {
        return 0.0;
    }
    let mut d: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (contour[i], contour[(i + 1) % n]);
            norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
        })
        .filter(|v| v.is_finite())
        .collect();
    median(&mut d)
}

/// The median of `v` (reordered), 0 when empty.
fn median(v: &mut [f64]) -> f64 {
    crate::geom::median(v).unwrap_or(0.0)
}

/// Contour points per radius query in [`context_points`].
const CONTEXT_STRIDE: usize = 4;

/// A set of surface indices as a bit set, with the rank (position among the
/// members, ascending) of each member in constant time.
struct Members {
    bits: Vec<u64>,
    /// Members before each word.
    before: Vec<u32>,
}

impl Members {
    fn new(len: usize) -> Members {
        Members {
            bits: vec![0; len.div_ceil(64)],
            before: Vec::new(),
        }
    }

    fn contains(&self, i: usize) -> bool {
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }

    fn insert(&mut self, i: usize) {
        self.bits[i / 64] |= 1 << (i % 64);
    }

    /// The members, ascending; prepares [`Members::rank`].
    fn finish(&mut self) -> Vec<usize> {
        let mut out = Vec::new();
        self.before = Vec::with_capacity(self.bits.len());
        for (w, &word) in self.bits.iter().enumerate() {
            self.before.push(out.len() as u32);
            let mut rest = word;
            while rest != 0 {
                out.push(w * 64 + rest.trailing_zeros() as usize);
                rest &= rest - 1;
            }
        }
        out
    }

    /// Position of member `i` in [`Members::finish`]'s list, `None` for a
    /// non-member.
    fn rank(&self, i: usize) -> Option<usize> {
        let (w, b) = (i / 64, i % 64);
        let word = *self.bits.get(w)?;
        (word >> b & 1 == 1)
            .then(|| self.before[w] as usize + (word & ((1u64 << b) - 1)).count_ones() as usize)
    }
}

/// Surface indices within `radius` of any contour point, ascending, no repeats.
///
/// Exact, with a quarter of the queries: the contour is cut into windows of
/// `CONTEXT_STRIDE` points; each window's first point is queried with `radius`
/// plus the window's extent from it, and a candidate is kept when it lies within
/// `radius` of some point of the window. Every point within `radius` of a window
/// point is within the enlarged radius of its first point, so nothing is missed.
pub fn context_points(contour: &[P3], surface: &Surface, radius: f64) -> Vec<usize> {
    context_members(contour, surface, radius).finish()
}

/// [`context_points`] as a set (successive windows overlap: a point already in
/// is not tested again).
fn context_members(contour: &[P3], surface: &Surface, radius: f64) -> Members {
    let mut members = Members::new(surface.len());
    let radius_sq = radius * radius;
    for window in contour.chunks(CONTEXT_STRIDE) {
        let first = window[0];
        let extent = window
            .iter()
            .map(|&p| dist_sq(p, first))
            .fold(0.0, f64::max)
            .sqrt();
        surface.for_each_within(first, radius + extent, |i| {
            if !members.contains(i)
                && window
                    .iter()
                    .any(|&p| dist_sq(surface.points[i], p) <= radius_sq)
            {
                members.insert(i);
            }
        });
    }
    members
}

/// Running mean and variance (Welford), population variance.
#[derive(Debug, Clone, Copy, Default)]
struct Running {
    count: f64,
    mean: f64,
    m2: f64,
}

impl Running {
    fn push(&self, x: f64) -> Running {
        let count = self.count + 1.0;
        let delta = x - self.mean;
        let mean = self.mean + delta / count;
        let m2 = self.m2 + delta * (x - mean);
        Running { count, mean, m2 }
    }
    fn variance(&self) -> f64 {
        if self.count > 0.0 {
            (self.m2 / self.count).max(0.0)
        } else {
            0.0
        }
    }
}

/// Region growing (Algorithm 1) over the context points `points` (surface
/// indices, ascending) with per-point curvature `curvature`: returns the clusters
/// as lists of surface indices, all sizes (the caller drops the small ones).
///
/// `neighbours[j]` lists the growth neighbourhood of context point `j` as positions
/// into `points`, ascending: its PCA neighbours within the growth radius
/// ([`analyze_context`] reuses the k-nearest query it made for the PCA instead of a
/// second radius query; with the default growth radius, 2 surface spacings, about
/// 12 points, the 16 PCA neighbours hold the whole radius neighbourhood).
pub fn grow_regions(
    points: &[usize],
    neighbours: &[&[u32]],
    curvature: &[f64],
    beta: f64,
) -> Vec<Vec<usize>> {
    let mut assigned = vec![false; points.len()];
    let mut clusters = Vec::new();
    let mut queue = VecDeque::new();
    for seed in 0..points.len() {
        if assigned[seed] {
            continue;
        }
        assigned[seed] = true;
        let mut stats = Running::default().push(curvature[seed]);
        let mut members = vec![points[seed]];
        queue.clear();
        queue.push_back(seed);
        while let Some(cur) = queue.pop_front() {
            for &j in neighbours[cur] {
                let j = j as usize;
                if assigned[j] {
                    continue;
                }
                let next = stats.push(curvature[j]);
                if next.variance() < beta {
                    stats = next;
                    assigned[j] = true;
                    members.push(points[j]);
                    queue.push_back(j);
                }
            }
        }
        clusters.push(members);
    }
    clusters
}

/// Shape of one cluster (surface indices `members`).
fn cluster_shape(
    surface: &Surface,
    members: Vec<usize>,
    curvature_of: impl Fn(usize) -> f64,
    viewpoint: P3,
    params: &Params,
) -> Cluster {
    let pts: Vec<P3> = members.iter().map(|&i| surface.points[i]).collect();
    let stats = members
        .iter()
        .fold(Running::default(), |s, &i| s.push(curvature_of(i)));
    let p = pca(&pts, viewpoint).unwrap_or(Pca {
        centroid: [0.0; 3],
        eigenvalues: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        curvature: 0.0,
    });
    let dist_sq = |a: P3| {
        let d = [
            a[0] - p.centroid[0],
            a[1] - p.centroid[1],
            a[2] - p.centroid[2],
        ];
        dot(d, d)
    };
    let origin = pts
        .iter()
        .copied()
        .min_by(|a, b| dist_sq(*a).total_cmp(&dist_sq(*b)))
        .unwrap_or(p.centroid);
    let frame = Frame::new(origin, p.normal);
    let shape = patch_shape(&pts, &frame);
    let planar = shape.is_some_and(|s| s.bending < params.flatness_tolerance);
    let shape_index = match shape {
        Some(s) if !planar => Some(s.curvatures.shape_index()),
        _ => None,
    };
    Cluster {
        members,
        mean_curvature: stats.mean,
        curvature_variance: stats.variance(),
        origin,
        normal: p.normal,
        shape,
        planar,
        shape_index,
    }
}

/// The per-point measures of the context points that the region growing needs.
struct Neighbourhoods {
    /// Curvature `c` of each context point.
    curvature: Vec<f64>,
    /// Growth radius (scene units).
    growth_radius: f64,
    /// Growth neighbourhoods, as positions into the context points (ascending),
    /// all in one list: those of point j are `flat[bounds[j]..bounds[j + 1]]`.
    flat: Vec<u32>,
    bounds: Vec<usize>,
}

/// The growth radius: `growth_radius_factor x` the median of `nn_dist` (the
/// surface spacing), the contour spacing `spacing` standing in for 0.
fn growth_radius(nn_dist: &mut [f64], spacing: f64, params: &Params) -> f64 {
    let surface_spacing = median(nn_dist);
    let base = if surface_spacing > 0.0 {
        surface_spacing
    } else {
        spacing
    };
    params.growth_radius_factor * base
}

/// Appends one growth neighbourhood to `flat` and its end to `bounds`: those of
/// `found` that are context points, as positions into them, ascending.
fn push_neighbourhood<'a>(
    flat: &mut Vec<u32>,
    bounds: &mut Vec<usize>,
    members: &Members,
    found: impl Iterator<Item = &'a Neighbour>,
) {
    let first = flat.len();
    flat.extend(found.filter_map(|n| members.rank(n.index).map(|j| j as u32)));
    flat[first..].sort_unstable();
    bounds.push(flat.len());
}

/// The curvature, growth radius and growth neighbourhoods of the context
/// points `points` (`members` as a set).
///
/// * Scattered points (and any surface when `moment_window` is 0): curvature
///   from the PCA of the `pca_neighbours` nearest, surface spacing from the
///   second of them, growth neighbourhoods = those of them within the growth
///   radius that are context points.
/// * Surfaces with a pixel grid: curvature from the moments of the pixel
///   window ([`window_curvature`]); the surface spacing and the growth
///   neighbourhoods exactly as above (the nearest other point; the first
///   `pca_neighbours` of the points within the growth radius, which are the
///   `pca_neighbours` nearest within it), from two small queries instead of
///   one of `pca_neighbours`.
fn neighbourhoods(
    surface: &Surface,
    points: &[usize],
    members: &Members,
    spacing: f64,
    params: &Params,
) -> Neighbourhoods {
    let k = params.pca_neighbours.max(1);
    let windows = surface.has_pixels() && params.moment_window > 0;
    let mut nn_dist = Vec::with_capacity(points.len());
    let mut nbr_pts = Vec::with_capacity(k);
    let mut nbrs = Vec::with_capacity(k);
    // Without windows, the k nearest of every context point, flat: those of
    // point j are `knn[start[j]..start[j + 1]]`.
    let mut knn = Vec::with_capacity(if windows { 0 } else { points.len() * k });
    let mut start = vec![0];
    let curvature: Vec<f64> = points
        .iter()
        .map(|&i| {
            let p = surface.points[i];
            surface.nearest_into(p, if windows { 2.min(k) } else { k }, &mut nbrs);
            if let Some(second) = nbrs.get(1) {
                nn_dist.push(second.distance_sq.sqrt());
            }
            if windows {
                let (w, gate) = (params.moment_window, params.moment_depth_gate);
                return window_curvature(surface, i, w, gate).unwrap_or(0.0);
            }
            nbr_pts.clear();
            nbr_pts.extend(nbrs.iter().map(|n| surface.points[n.index]));
            knn.extend_from_slice(&nbrs);
            start.push(knn.len());
            curvature(&nbr_pts)
        })
        .collect();
    let growth_radius = growth_radius(&mut nn_dist, spacing, params);
    let growth_radius_sq = growth_radius * growth_radius;
    let mut flat: Vec<u32> = Vec::with_capacity(points.len() * 13);
    let mut bounds = Vec::with_capacity(points.len() + 1);
    bounds.push(0);
    if windows {
        for &i in points {
            surface.nearest_within_into(surface.points[i], k, growth_radius, &mut nbrs);
            push_neighbourhood(&mut flat, &mut bounds, members, nbrs.iter());
        }
    } else {
        for r in start.windows(2) {
            let within = knn[r[0]..r[1]]
                .iter()
                .filter(|n| n.distance_sq <= growth_radius_sq);
            push_neighbourhood(&mut flat, &mut bounds, members, within);
        }
    }
    Neighbourhoods {
        curvature,
        growth_radius,
        flat,
        bounds,
    }
}

/// The whole context analysis of one contour (steps 1-5).
///
/// ```
/// use lacuna::characterize::{context::analyze_context, Params, Surface};
/// // A plane z = 1 seen from the origin, a hole of radius 0.2 in it.
/// let mut pts = Vec::new();
/// for i in -40..=40 {
///     for j in -40..=40 {
///         let (x, y) = (i as f64 * 0.01, j as f64 * 0.01);
///         if x * x + y * y >= 0.04 { pts.push([x, y, 1.0]); }
///     }
/// }
/// let contour: Vec<[f64; 3]> = (0..120)
///     .map(|i| { let t = i as f64 * std::f64::consts::TAU / 120.0; [0.2 * t.cos(), 0.2 * t.sin(), 1.0] })
///     .collect();
/// let a = analyze_context(&contour, &Surface::new(pts), [0.0; 3], &Params::default());
/// assert!(!a.points.is_empty() && !a.clusters.is_empty());
/// assert_eq!(a.shape_index, None); // planar
/// ```
pub fn analyze_context(
    contour: &[P3],
    surface: &Surface,
    viewpoint: P3,
    params: &Params,
) -> ContextAnalysis {
    let spacing = median_spacing(contour);
    let radius = params.context_radius_factor * spacing;
    let mut members = context_members(contour, surface, radius);
    let points = members.finish();
    if points.is_empty() {
        return ContextAnalysis {
            radius,
            ..ContextAnalysis::default()
        };
    }
    let Neighbourhoods {
        curvature,
        growth_radius,
        flat,
        bounds,
    } = neighbourhoods(surface, &points, &members, spacing, params);
    let neighbours: Vec<&[u32]> = bounds.windows(2).map(|r| &flat[r[0]..r[1]]).collect();
    let groups = grow_regions(&points, &neighbours, &curvature, params.beta);
    let curvature_of = |i: usize| members.rank(i).map_or(0.0, |j| curvature[j]);
    let clusters: Vec<Cluster> = groups
        .into_iter()
        .filter(|g| g.len() >= params.min_cluster_size.max(1))
        .map(|g| cluster_shape(surface, g, curvature_of, viewpoint, params))
        .collect();
    let (num, den) = clusters
        .iter()
        .filter_map(|c| c.shape_index.map(|s| (c.members.len() as f64, s)))
        .fold((0.0, 0.0), |(n, d), (w, s)| (n + w * s, d + w));
    let shape_index = (den > 0.0).then(|| num / den);
    ContextAnalysis {
        points,
        curvature,
        radius,
        growth_radius,
        clusters,
        shape_index,
    }
}

#[cfg(test)]
mod context_points_tests {
    use super::*;

    #[test]
    fn strided_queries_find_exactly_the_points_within_the_radius() {
        let mut rng = crate::synth::fixtures::Rng::new(5);
        let surface: Vec<P3> = (0..4000)
            .map(|_| [rng.next_f64(), rng.next_f64(), 0.1 * rng.next_f64()])
            .collect();
        let s = Surface::new(surface.clone());
        let contour: Vec<P3> = (0..37)
            .map(|i| {
                let t = i as f64 / 37.0 * std::f64::consts::TAU;
                [0.5 + 0.3 * t.cos(), 0.5 + 0.2 * t.sin(), 0.05]
            })
            .collect();
        let r = 0.07;
        let brute: Vec<usize> = (0..surface.len())
            .filter(|&i| contour.iter().any(|&p| dist_sq(surface[i], p) <= r * r))
            .collect();
        assert!(brute.len() > 100);
        assert_eq!(context_points(&contour, &s, r), brute);
    }
}

#[cfg(test)]
mod window_tests {
    use super::*;
    use crate::synth::fixtures::Rng;
    use crate::view::Intrinsics;

    /// An organized view of a bumpy surface with depth terraces and missing
    /// pixels (`w` x `h`, every fifth pixel missing on average).
    fn organized(seed: u64, w: u32, h: u32) -> (Surface, Vec<usize>) {
        let k = Intrinsics::from_hfov(w, h, 60.0);
        let mut rng = Rng::new(seed);
        let quantize = seed.is_multiple_of(2);
        let (px, pts): (Vec<[u32; 2]>, Vec<P3>) = (0..w * h)
            .map(|i| [i % w, i / w])
            .filter(|_| rng.next_f64() >= 0.2)
            .map(|[u, v]| {
                let z = 2.0 + 0.3 * (u as f64 / 7.0).sin() * (v as f64 / 5.0).cos();
                // Quantized like a depth sensor, on some seeds.
                let z = if quantize {
                    (z * 200.0).round() / 200.0
                } else {
                    z
                };
                ([u, v], k.unproject_planar(u as f64, v as f64, z))
            })
            .unzip();
        let n = pts.len();
        let s = Surface::organized(pts, &px, w, h, k);
        assert!(s.has_pixels());
        // Context points: a band of pixels.
        let points: Vec<usize> = (0..n).filter(|i| i % 3 != 0).collect();
        (s, points)
    }

    #[test]
    fn closed_form_eigenvalues_match_nalgebra() {
        let mut rng = Rng::new(3);
        for t in 0..2000 {
            let scale = 10f64.powi(t % 7 - 4);
            let pts: Vec<P3> = (0..5 + t % 20)
                .map(|_| {
                    [
                        scale * rng.next_f64(),
                        scale * rng.next_f64(),
                        scale * 0.01 * (t % 3) as f64 * rng.next_f64(),
                    ]
                })
                .collect();
            let (_, cov) = covariance(&pts).unwrap();
            let a = [0, 1, 2].map(|r| [0, 1, 2].map(|c| cov[(r, c)]));
            let mut mine = symmetric_eigenvalues_3(a);
            mine.sort_by(f64::total_cmp);
            let e = cov.symmetric_eigenvalues();
            let mut theirs = [e[0], e[1], e[2]];
            theirs.sort_by(f64::total_cmp);
            for (x, y) in mine.iter().zip(theirs) {
                assert!(
                    (x - y).abs() <= 1e-12 * theirs[2].abs(),
                    "{t}: {mine:?} {theirs:?}"
                );
            }
        }
        // Degenerate: diagonal, identity, zero.
        assert_eq!(
            symmetric_eigenvalues_3([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]),
            [2.0, 1.0, 3.0]
        );
        assert_eq!(symmetric_eigenvalues_3([[0.0; 3]; 3]), [0.0; 3]);
    }

    #[test]
    fn window_curvature_is_the_pca_of_the_window() {
        for seed in 0..4 {
            let (s, points) = organized(seed, 40, 30);
            for &i in points.iter().step_by(5) {
                for (w, gate) in [(1, None), (2, None), (2, Some(0.01)), (3, Some(0.003))] {
                    let o = s.points[i];
                    let mut pts = Vec::new();
                    assert!(s.for_each_in_window(i, w, |j| {
                        let q = s.points[j];
                        if gate.is_none_or(|g: f64| (q[2] - o[2]).abs() <= g * o[2]) {
                            pts.push(q);
                        }
                    }));
                    let want = curvature(&pts);
                    let got = window_curvature(&s, i, w, gate).unwrap();
                    assert!((got - want).abs() < 1e-9, "{seed} {i} {w}: {got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn windows_give_the_spacing_and_growth_neighbourhoods_of_the_nearest() {
        for seed in 0..6 {
            let (s, points) = organized(seed, 48, 36);
            let mut members = Members::new(s.len());
            for &i in &points {
                members.insert(i);
            }
            assert_eq!(members.finish(), points);
            for factor in [1.0, 2.0, 3.5] {
                let params = Params {
                    growth_radius_factor: factor,
                    ..Params::default()
                };
                let a = neighbourhoods(&s, &points, &members, 0.01, &params);
                let pca = Params {
                    moment_window: 0,
                    ..params.clone()
                };
                let b = neighbourhoods(&s, &points, &members, 0.01, &pca);
                assert_eq!(a.growth_radius, b.growth_radius);
                assert_eq!(a.bounds, b.bounds, "seed {seed} factor {factor}");
                assert_eq!(a.flat, b.flat);
                assert!(a.flat.len() > points.len());
                assert_ne!(a.curvature, b.curvature);
            }
        }
    }

    #[test]
    fn a_k_d_tree_with_the_pixel_grid_measures_as_the_pixel_windows() {
        for seed in 0..3 {
            let (s, points) = organized(seed, 40, 30);
            let k = Intrinsics::from_hfov(40, 30, 60.0);
            let px: Vec<[u32; 2]> = s
                .points
                .iter()
                .map(|p| {
                    let u = (k.fx * p[0] / p[2] + k.cx).round() as u32;
                    [u, (k.fy * p[1] / p[2] + k.cy).round() as u32]
                })
                .collect();
            let tree = Surface::new(s.points.clone()).with_pixels(&px, 40, 30, k);
            assert!(tree.has_pixels() && format!("{tree:?}").contains("k-d tree"));
            let contour: Vec<P3> = points[300..380].iter().map(|&i| s.points[i]).collect();
            let a = analyze_context(&contour, &s, [0.0; 3], &Params::default());
            assert!(!a.clusters.is_empty() && a.points.len() > 100, "{seed}");
            assert_eq!(
                a,
                analyze_context(&contour, &tree, [0.0; 3], &Params::default())
            );
        }
    }

    #[test]
    fn a_zero_moment_window_takes_the_nearest() {
        let (s, points) = organized(1, 40, 30);
        let contour: Vec<P3> = points[200..260].iter().map(|&i| s.points[i]).collect();
        let pca = Params {
            moment_window: 0,
            ..Params::default()
        };
        let tree = Surface::new(s.points.clone());
        assert_eq!(
            analyze_context(&contour, &s, [0.0; 3], &pca),
            analyze_context(&contour, &tree, [0.0; 3], &Params::default())
        );
    }
}
