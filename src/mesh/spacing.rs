//! Local sampling spacing (SPEC "Hole detection" step 2), from the triangulation
//! itself in O(edges):
//!
//! * [`local_spacing`]: `h(v)`, the k-th shortest length, in the 2D domain, among
//!   the Delaunay edges incident to `v` (organized views: pixel grids);
//! * [`local_metrics`]: for scattered points (PLY points, LAS/LAZ), a robust,
//!   anisotropic spacing: per vertex a 2D metric tensor fitted to the Delaunay
//!   edges around it (its own and its neighbours'), the edges that do not fit the
//!   local sampling (hole-spanning ones) trimmed, and scaled so that the median
//!   edge there has length 1 (a weak anisotropy, below a spacing ratio of 3, is
//!   shrunk towards isotropy). An edge is then measured against the spacing in its
//!   own direction ([`Metric::length`]): along a scan line against the along-line
//!   spacing, across lines against the line spacing. Close pairs and the few long
//!   edges around a vertex do not move a median, so random (Poisson) sampling keeps
//!   a stable spacing where the k-th shortest edge scatters by a factor of two.

use super::{NONE, TriMesh};

/// Largest supported `k`.
pub const MAX_K: usize = 8;

/// `h(v)` for every point of the mesh, for `k` in `1..=MAX_K` (clamped).
/// Points on fewer than `k` edges get their longest edge; points on no edge get
/// `f64::INFINITY`.
///
/// ```
/// use lacuna::view::{InputKind, ViewBuilder};
/// // LAS views are triangulated in plan view (x, y), so 2D lengths are plain.
/// let mut b = ViewBuilder::new(InputKind::Las, [0.0, 0.0, 0.0]);
/// for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 2.0)] { b.push([x, y, 1.0]); }
/// let m = lacuna::mesh::triangulate(&b.finish().unwrap(), &Default::default()).unwrap();
/// let h = lacuna::mesh::spacing::local_spacing(&m, 2);
/// assert!((h[0] - 2.0).abs() < 1e-12); // edges 1 and 2: the 2nd shortest is 2
/// ```
pub fn local_spacing(mesh: &TriMesh, k: usize) -> Vec<f64> {
    let k = k.clamp(1, MAX_K);
    let n = mesh.positions.len();
    // The k shortest lengths seen so far per point, ascending; INFINITY = empty.
    let mut best = vec![[f64::INFINITY; MAX_K]; n];
    let mut seen = vec![0u8; n];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let u = mesh.neighbors[t][e];
            // Each undirected edge once: from the lower-numbered side.
            if u != NONE && (u as usize) < t {
                continue;
            }
            let (a, b) = (tri[e] as usize, tri[(e + 1) % 3] as usize);
            let len = length_2d(mesh.positions[a], mesh.positions[b]);
            for v in [a, b] {
                insert_sorted(&mut best[v][..k], len);
                seen[v] = seen[v].saturating_add(1);
            }
        }
    }
    best.iter()
        .zip(&seen)
        .map(|(b, &s)| match s as usize {
            0 => f64::INFINITY,
            s if s < k => b[s - 1],
            _ => b[k - 1],
        })
        .collect()
}

/// A local sampling metric: the symmetric 2x2 matrix `M = [[xx, xy], [xy, yy]]`
/// whose length `sqrt(e^T M e)` of an edge vector `e` is the edge's length in
/// local spacings, measured in the edge's own direction. The zero metric (a point
/// on no edge) measures every edge as 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// `M[0][0]`.
    pub xx: f64,
    /// `M[0][1] = M[1][0]`.
    pub xy: f64,
    /// `M[1][1]`.
    pub yy: f64,
}

impl Metric {
    /// The metric of isotropic sampling with spacing `h`.
    pub fn isotropic(h: f64) -> Metric {
        let w = 1.0 / (h * h);
        Metric {
            xx: w,
            xy: 0.0,
            yy: w,
        }
    }

    /// `sqrt(e^T M e)`: the length of `e` in local spacings in its direction.
    pub fn length(&self, e: [f64; 2]) -> f64 {
        self.length_sq(e).max(0.0).sqrt()
    }

    fn length_sq(&self, e: [f64; 2]) -> f64 {
        self.xx * e[0] * e[0] + 2.0 * self.xy * e[0] * e[1] + self.yy * e[1] * e[1]
    }

    /// The spacing in the direction of `e` (domain units): `|e| / length(e)`.
    pub fn spacing_along(&self, e: [f64; 2]) -> f64 {
        let n = (e[0] * e[0] + e[1] * e[1]).sqrt();
        n / self.length(e)
    }

    /// The isotropic equivalent spacing (domain units): the geometric mean of the
    /// spacings along the two principal directions, `det(M)^(-1/4)`; infinite for
    /// the zero metric.
    pub fn mean_spacing(&self) -> f64 {
        let det = self.xx * self.yy - self.xy * self.xy;
        if det > 0.0 {
            det.powf(-0.25)
        } else {
            f64::INFINITY
        }
    }

    /// The ratio of the largest to the smallest principal spacing (>= 1).
    pub fn anisotropy(&self) -> f64 {
        let (lo, hi) = eigen_sym(self.xx, self.xy, self.yy);
        if lo > 0.0 {
            (hi / lo).sqrt()
        } else {
            f64::INFINITY
        }
    }
}

/// Edges longer than `TRIM` times the median of their neighbourhood (in the
/// current metric) are left out of the fit: they span gaps, or belong to a
/// differently sampled patch next door.
const TRIM: f64 = 2.0;

/// The isotropic start keeps the edges up to `START_TRIM` times the upper
/// quartile of the lengths: on scan lines the short along-line edges can be
/// the majority around a point, and the start must keep the across-line ones.
const START_TRIM: f64 = 2.5;

/// Trimmed passes of the fit after the first one from the isotropic start.
const PASSES: usize = 2;

/// Largest principal spacing ratio the fit may report: beyond it the smaller
/// spacing is raised (a guard against a neighbourhood that is one line of points).
const MAX_ANISOTROPY: f64 = 100.0;

/// The robust anisotropic metric of every point of the mesh (see the module
/// docs). Each point's neighbourhood is its incident Delaunay edges and those of
/// its Delaunay neighbours. The fit sets the metric to the inverse of the second
/// moment of the edges it keeps: first those within 2.5 upper
/// quartiles of length, then twice those within 2 medians in the current
/// metric; a weak anisotropy is shrunk towards isotropy; finally the metric is
/// scaled so that the median of the edges within 2 medians has length 1.
/// Points on no edge get the zero metric.
///
/// ```
/// use lacuna::view::{InputKind, ViewBuilder};
/// // Scan lines 5 apart along y, points 1 apart along x.
/// let mut b = ViewBuilder::new(InputKind::Las, [0.0, 0.0, 0.0]);
/// for j in 0..8 {
///     for i in 0..40 {
///         b.push([i as f64 + 0.5 * (j % 2) as f64, 5.0 * j as f64, 1.0]);
///     }
/// }
/// let m = lacuna::mesh::triangulate(&b.finish().unwrap(), &Default::default()).unwrap();
/// let metric = lacuna::mesh::spacing::local_metrics(&m)[4 * 40 + 20];
/// // Along the line, 3 points apart is 3 spacings; across, one line is about 1.
/// assert!((metric.length([3.0, 0.0]) / metric.length([0.0, 5.0]) - 3.0).abs() < 0.8);
/// assert!(metric.anisotropy() > 3.0);
/// ```
pub fn local_metrics(mesh: &TriMesh) -> Vec<Metric> {
    let n = mesh.positions.len();
    let adj = adjacency(mesh);
    let zero = Metric {
        xx: 0.0,
        xy: 0.0,
        yy: 0.0,
    };
    let mut edges: Vec<[f64; 2]> = Vec::new();
    let mut scratch = FitScratch::default();
    (0..n)
        .map(|v| {
            edges.clear();
            let p = mesh.positions[v];
            for &u in adj.of(v) {
                let q = mesh.positions[u as usize];
                edges.push([q[0] - p[0], q[1] - p[1]]);
                for &w in adj.of(u as usize) {
                    if w as usize != v {
                        let r = mesh.positions[w as usize];
                        edges.push([r[0] - q[0], r[1] - q[1]]);
                    }
                }
            }
            if edges.is_empty() {
                zero
            } else {
                fit_metric(&edges, &mut scratch)
            }
        })
        .collect()
}

/// Reused buffers of [`fit_metric`]: the edges' lengths in edge order, and
/// their [`total_key`]s for selection.
#[derive(Default)]
struct FitScratch {
    lengths: Vec<f64>,
    keys: Vec<i64>,
}

/// The integer that `f64::total_cmp` compares for `x`: the integer order of
/// the keys is the total order of the values, so selecting on keys picks the
/// same value as selecting on the values with `total_cmp`, with cheaper
/// comparisons. [`from_total_key`] inverts it.
fn total_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ ((((bits >> 63) as u64) >> 1) as i64)
}

/// The value of a [`total_key`] (the same flip undoes itself: it keeps the sign bit).
fn from_total_key(key: i64) -> f64 {
    f64::from_bits((key ^ ((((key >> 63) as u64) >> 1) as i64)) as u64)
}

/// The `nth` smallest (0-based, `total_cmp` order) of `values` (not empty),
/// through the key buffer `keys`.
fn nth_total(keys: &mut Vec<i64>, values: impl Iterator<Item = f64>, nth: usize) -> f64 {
    keys.clear();
    keys.extend(values.map(total_key));
    from_total_key(*keys.select_nth_unstable(nth).1)
}

/// The robust metric of one neighbourhood's edge vectors (not empty).
fn fit_metric(edges: &[[f64; 2]], scratch: &mut FitScratch) -> Metric {
    let FitScratch { lengths, keys } = scratch;
    let q = (3 * edges.len()) / 4;
    let upper_sq = nth_total(keys, edges.iter().map(|e| e[0] * e[0] + e[1] * e[1]), q);
    if upper_sq.is_nan() || upper_sq <= 0.0 {
        return Metric {
            xx: 0.0,
            xy: 0.0,
            yy: 0.0,
        };
    }
    let mut metric = Metric::isotropic(upper_sq.sqrt());
    let mut limit = START_TRIM * START_TRIM;
    for pass in 0..PASSES + 1 {
        lengths.clear();
        lengths.extend(edges.iter().map(|&e| metric.length_sq(e)));
        if pass > 0 {
            limit = TRIM * TRIM * nth_total(keys, lengths.iter().copied(), lengths.len() / 2);
        }
        let (mut sxx, mut sxy, mut syy, mut count) = (0.0, 0.0, 0.0, 0usize);
        for (&e, &l) in edges.iter().zip(lengths.iter()) {
            if l <= limit {
                sxx += e[0] * e[0];
                sxy += e[0] * e[1];
                syy += e[1] * e[1];
                count += 1;
            }
        }
        if count == 0 {
            break;
        }
        let c = count as f64;
        let Some(next) = inverse_bounded(sxx / c, sxy / c, syy / c) else {
            break;
        };
        metric = next;
    }
    let metric = damp_anisotropy(metric);
    // The scale: the median of the edges that fit (hole-spanning ones left out).
    lengths.clear();
    lengths.extend(edges.iter().map(|&e| metric.length_sq(e)));
    let limit = TRIM * TRIM * nth_total(keys, lengths.iter().copied(), lengths.len() / 2);
    let fit = lengths.iter().filter(|&&l| l <= limit).count();
    let scale = nth_total(
        keys,
        lengths.iter().copied().filter(|&l| l <= limit),
        fit / 2,
    );
    if scale > 0.0 && scale.is_finite() {
        Metric {
            xx: metric.xx / scale,
            xy: metric.xy / scale,
            yy: metric.yy / scale,
        }
    } else {
        metric
    }
}

/// Principal spacing ratios below this are taken as isotropic sampling.
pub const ISOTROPIC_BELOW: f64 = 1.5;

/// Principal spacing ratios above this are kept as fitted; in between, the ratio
/// is shrunk towards 1 (in log scale, linearly in log ratio).
pub const ANISOTROPIC_ABOVE: f64 = 3.0;

/// Shrinks a weak fitted anisotropy towards isotropy, keeping the principal
/// directions and `det(M)`. Random sampling fits ratios of 1.1-1.4 by chance,
/// and on an exact lattice the Delaunay diagonals (an arbitrary choice among
/// cocircular points, often the same in every cell) fit a ratio of sqrt(3): both
/// are sampling that is isotropic in truth. Scan lines (ratios of 3 and more)
/// keep theirs.
fn damp_anisotropy(m: Metric) -> Metric {
    let (lo, hi) = eigen_sym(m.xx, m.xy, m.yy);
    if lo.is_nan() || lo <= 0.0 {
        return m;
    }
    let log_ratio = 0.5 * (hi / lo).ln();
    let (a, b) = (ISOTROPIC_BELOW.ln(), ANISOTROPIC_ABOVE.ln());
    let kept = log_ratio * ((log_ratio - a) / (b - a)).clamp(0.0, 1.0);
    let g = (lo * hi).sqrt();
    let mean = 0.5 * (m.xx + m.yy);
    let r = 0.5 * (hi - lo);
    // M = mean I + D (D traceless, eigenvalues +-r) becomes
    // g cosh(kept) I + g sinh(kept) / r D: eigenvalues g e^(+-kept).
    let (c, s) = (
        g * kept.cosh(),
        if r > 0.0 { g * kept.sinh() / r } else { 0.0 },
    );
    Metric {
        xx: c + s * (m.xx - mean),
        xy: s * m.xy,
        yy: c + s * (m.yy - mean),
    }
}

/// The inverse of the second moment `[[a, b], [b, c]]`, its smaller eigenvalue
/// raised to `1 / MAX_ANISOTROPY^2` of the larger; `None` when it is zero.
fn inverse_bounded(a: f64, b: f64, c: f64) -> Option<Metric> {
    let (lo, hi) = eigen_sym(a, b, c);
    if hi.is_nan() || hi <= 0.0 || !hi.is_finite() {
        return None;
    }
    let floor = hi / (MAX_ANISOTROPY * MAX_ANISOTROPY);
    let (a, c) = if lo < floor {
        // Add (floor - lo) * I: same eigenvectors, smaller eigenvalue raised.
        (a + floor - lo, c + floor - lo)
    } else {
        (a, c)
    };
    let det = a * c - b * b;
    (det > 0.0).then(|| Metric {
        xx: c / det,
        xy: -b / det,
        yy: a / det,
    })
}

/// Eigenvalues `(smaller, larger)` of the symmetric `[[a, b], [b, c]]`.
fn eigen_sym(a: f64, b: f64, c: f64) -> (f64, f64) {
    let mean = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    (mean - r, mean + r)
}

/// Each point's Delaunay neighbours (compressed rows).
struct Adjacency {
    start: Vec<u32>,
    list: Vec<u32>,
}

impl Adjacency {
    fn of(&self, v: usize) -> &[u32] {
        &self.list[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

fn adjacency(mesh: &TriMesh) -> Adjacency {
    let n = mesh.positions.len();
    let mut degree = vec![0u32; n + 1];
    let each_edge = |f: &mut dyn FnMut(usize, usize)| {
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for e in 0..3 {
                let u = mesh.neighbors[t][e];
                if u != NONE && (u as usize) < t {
                    continue;
                }
                f(tri[e] as usize, tri[(e + 1) % 3] as usize);
            }
        }
    };
    each_edge(&mut |a, b| {
        degree[a] += 1;
        degree[b] += 1;
    });
    let mut start = vec![0u32; n + 1];
    for v in 0..n {
        start[v + 1] = start[v] + degree[v];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[n] as usize];
    each_edge(&mut |a, b| {
        list[fill[a] as usize] = b as u32;
        fill[a] += 1;
        list[fill[b] as usize] = a as u32;
        fill[b] += 1;
    });
    Adjacency { start, list }
}

/// 2D Euclidean length.
pub fn length_2d(a: [f64; 2], b: [f64; 2]) -> f64 {
    // Not `hypot`: its overflow care costs several times a square root, and
    // domain coordinates are far from overflow.
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

/// Keeps the smallest values of `slots` (ascending) with `value` offered.
pub(super) fn insert_sorted(slots: &mut [f64], value: f64) {
    let last = slots.len() - 1;
    if value >= slots[last] {
        return;
    }
    let mut i = last;
    while i > 0 && slots[i - 1] > value {
        slots[i] = slots[i - 1];
        i -= 1;
    }
    slots[i] = value;
}

/// Median of the finite values (NaN when there are none).
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_selection_picks_the_value_total_cmp_picks() {
        let mut rng = crate::synth::fixtures::Rng::new(7);
        let mut keys = Vec::new();
        let special = [0.0, -0.0, 1.0, f64::INFINITY, f64::NAN, -1e-300, 2.0];
        for case in 0..3000 {
            let n = 1 + case % 60;
            // Repeated values (lattice lengths), zeros of both signs, NaN.
            let values: Vec<f64> = (0..n)
                .map(|i| match (case + i) % 5 {
                    0 => special[(case + i) % special.len()],
                    1 => ((i % 4) as f64).powi(2),
                    _ => rng.next_f64() * 10.0 - 1.0,
                })
                .collect();
            for nth in [0, n / 2, (3 * n) / 4, n - 1] {
                let mut reference = values.clone();
                let want = *reference.select_nth_unstable_by(nth, f64::total_cmp).1;
                let got = nth_total(&mut keys, values.iter().copied(), nth);
                assert_eq!(got.to_bits(), want.to_bits(), "case {case} nth {nth}");
            }
        }
    }

    #[test]
    fn total_keys_order_like_total_cmp_and_invert() {
        let v = [
            f64::NEG_INFINITY,
            -2.5,
            -0.0,
            0.0,
            1e-300,
            1.0,
            3.5,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for &a in &v {
            assert_eq!(from_total_key(total_key(a)).to_bits(), a.to_bits());
            for &b in &v {
                assert_eq!(total_key(a).cmp(&total_key(b)), a.total_cmp(&b), "{a} {b}");
            }
        }
    }

    #[test]
    fn insert_keeps_the_k_smallest() {
        let mut s = [f64::INFINITY; 3];
        for v in [5.0, 1.0, 4.0, 2.0, 3.0] {
            insert_sorted(&mut s, v);
        }
        assert_eq!(s, [1.0, 2.0, 3.0]);
    }

    fn lattice_mesh(points: &[[f64; 2]]) -> TriMesh {
        use crate::view::{InputKind, ViewBuilder};
        let mut b = ViewBuilder::new(InputKind::Las, [0.0, 0.0, 0.0]);
        for p in points {
            b.push([p[0], p[1], 1.0]);
        }
        crate::mesh::triangulate(&b.finish().unwrap(), &Default::default()).unwrap()
    }

    #[test]
    fn metric_of_a_hexagonal_lattice_is_isotropic_at_its_spacing() {
        let mut pts = Vec::new();
        for j in 0..20 {
            for i in 0..20 {
                let x = i as f64 + 0.5 * (j % 2) as f64;
                pts.push([2.0 * x, 2.0 * j as f64 * 3f64.sqrt() / 2.0]);
            }
        }
        let m = lattice_mesh(&pts);
        let metric = local_metrics(&m)[10 * 20 + 10];
        assert!((metric.mean_spacing() - 2.0).abs() < 1e-9, "{metric:?}");
        assert!((metric.anisotropy() - 1.0).abs() < 1e-9);
        assert!((metric.length([0.0, 6.0]) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn metric_ignores_hole_spanning_edges() {
        // A square grid of spacing 1 with a 6 x 6 gap: the rim vertices keep
        // spacing 1 along the rim and across it.
        let mut pts = Vec::new();
        for j in 0..20 {
            for i in 0..20 {
                if !((7..13).contains(&i) && (7..13).contains(&j)) {
                    pts.push([i as f64 + 1e-3 * (j as f64), j as f64]);
                }
            }
        }
        let m = lattice_mesh(&pts);
        let metrics = local_metrics(&m);
        for (v, p) in m.positions.iter().enumerate() {
            let rim = (6.0..=13.0).contains(&p[0].round()) && (6.0..=13.0).contains(&p[1]);
            if rim {
                let s = metrics[v].mean_spacing();
                assert!((0.8..1.3).contains(&s), "point {p:?}: spacing {s}");
                assert!(metrics[v].length([6.0, 0.0]) > 4.5);
            }
        }
    }

    #[test]
    fn weak_anisotropy_is_damped_and_strong_kept() {
        let fitted = |ratio: f64| Metric {
            xx: 1.0,
            xy: 0.0,
            yy: 1.0 / (ratio * ratio),
        };
        let iso = damp_anisotropy(fitted(1.4));
        assert!((iso.anisotropy() - 1.0).abs() < 1e-9);
        assert!((iso.mean_spacing() - fitted(1.4).mean_spacing()).abs() < 1e-9);
        let mid = damp_anisotropy(fitted(2.0)).anisotropy();
        assert!(mid > 1.0 && mid < 2.0, "{mid}");
        let strong = damp_anisotropy(fitted(5.0));
        assert!((strong.anisotropy() - 5.0).abs() < 1e-9);
        assert!((strong.yy - fitted(5.0).yy).abs() < 1e-12);
        // A rotated lattice-diagonal fit (ratio sqrt 3) comes out nearly isotropic.
        let c = [[2.0 / 3.0, 1.0 / 3.0], [1.0 / 3.0, 2.0 / 3.0]];
        let m = inverse_bounded(c[0][0], c[0][1], c[1][1]).unwrap();
        assert!((m.anisotropy() - 3f64.sqrt()).abs() < 1e-9);
        assert!(damp_anisotropy(m).anisotropy() < 1.15);
    }

    #[test]
    fn anisotropy_is_bounded() {
        let m = inverse_bounded(1.0, 0.0, 0.0).unwrap();
        let metric = Metric {
            xx: m.xx,
            xy: m.xy,
            yy: m.yy,
        };
        assert!((metric.anisotropy() - MAX_ANISOTROPY).abs() < 0.01);
        assert!(inverse_bounded(0.0, 0.0, 0.0).is_none());
    }

    #[test]
    fn median_ignores_non_finite() {
        assert_eq!(median(&[3.0, f64::INFINITY, 1.0, 2.0]), 2.0);
        assert!(median(&[]).is_nan());
    }
}
