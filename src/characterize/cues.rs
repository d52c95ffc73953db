//! Physical cues of a hole beyond the paper's irregularity (issue #5): the
//! paper's entropies on a length-normalized contour, the depth relation across
//! the hole, its metric and angular size, its shape in the view's 2D domain, and
//! the 3D bending, planarity and depth spread of its rim.
//!
//! Plain functions over plain data: [`compute`] takes a [`HoleGeometry`] (the
//! contour in 3D and in the 2D domain, the island points, the viewpoint) and the
//! kept surface in the 2D domain ([`Domain`]) and returns [`Cues`]. Every cue is
//! `None` where it cannot be measured (too few points, no hit, degenerate
//! geometry); nothing here panics or returns a non-finite number.
//! `docs/ALGORITHM.md` ("Physical cues") gives the physical reason of each.

use serde::Serialize;

pub use super::surface::Domain;
use super::{Params, context, curve, entropy};
use crate::view::P3;

/// Points of the arc-length resampled contour used by the length-normalized
/// entropies and the 2D shape cues.
pub const RESAMPLED_POINTS: usize = 64;

/// Scales (in resampled points) of the turning-angle roughness.
pub const ROUGHNESS_SCALES: [usize; 3] = [1, 4, 16];

/// Relative range difference beyond which the far side of the hole counts as
/// nearer or farther than the rim (2%: above the depth noise of range sensors,
/// below the steps the depth-jump rule cuts at).
pub const DEPTH_TOLERANCE: f64 = 0.02;

/// With an assumed viewpoint (a range grid with no recorded scanner position),
/// the far side counts as nearer or farther than the rim when reaching it takes
/// a slope of more than this many sampling footprints per contour spacing
/// crossed: the far side's range is off by more than `FOOTPRINT_TOLERANCE x
/// footprint x max(1, d / h)`, `d` the 2D distance crossed, `h` the contour's
/// 2D spacing and the footprint its 3D spacing. 3 is the long-edge rule's
/// `alpha`: a surface that steep is one the detector itself cuts. A range
/// tolerance would depend on the assumed distance (2 % of 2.5 m is 50 mm, 50
/// footprints of a Cyberware grid), and a flat footprint tolerance on the tilt
/// of the surface across the hole.
pub const FOOTPRINT_TOLERANCE: f64 = 3.0;

/// At most this many contour points (evenly spaced) cast a ray across the hole.
pub const MAX_RAYS: usize = 256;

/// At most this many steps per ray.
pub const MAX_STEPS: usize = 4096;

type P2 = [f64; 2];

/// What the cues need to know about one hole.
#[derive(Debug, Clone, Copy)]
pub struct HoleGeometry<'a> {
    /// The contour in 3D, cyclic.
    pub contour: &'a [P3],
    /// The same points in the 2D domain, the hole on the left.
    pub contour_2d: &'a [P2],
    /// Range (distance from the viewpoint) of each contour point.
    pub ranges: &'a [f64],
    /// Ranges of the points of the hole's islands.
    pub island_ranges: &'a [f64],
    /// 3D length of the contour, scene units.
    pub perimeter: f64,
    /// Vector area the contour spans, scene units squared.
    pub area: f64,
    /// The viewpoint, for the orientation of PCA normals.
    pub viewpoint: P3,
    /// Whether the viewpoint is known (false: assumed, as for a range grid with
    /// no scanner position): the depth relation then uses
    /// [`DepthTolerance::Footprint`].
    pub viewpoint_known: bool,
}

/// How far the far side's range must be from the rim's to count as nearer or
/// farther ([`depth_relation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthTolerance {
    /// A share of the rim's range ([`DEPTH_TOLERANCE`]): the viewpoint is known.
    Relative(f64),
    /// `factor x footprint x max(1, d / h)` in scene units, `footprint` the
    /// sampling spacing in 3D ([`FOOTPRINT_TOLERANCE`]): the viewpoint is
    /// assumed, so ranges are comparable but their scale is not.
    Footprint {
        /// Footprints per contour spacing crossed.
        factor: f64,
        /// The sampling spacing, scene units.
        footprint: f64,
    },
}

impl DepthTolerance {
    /// The tolerance of one hole: relative with a known viewpoint, else in
    /// footprints of the contour's median 3D spacing (relative when that is
    /// not measurable).
    pub fn for_hole(contour: &[P3], viewpoint_known: bool) -> DepthTolerance {
        if viewpoint_known {
            return DepthTolerance::Relative(DEPTH_TOLERANCE);
        }
        let n = contour.len();
        let mut spacing: Vec<f64> = (0..n)
            .map(|i| dist(&contour[i], &contour[(i + 1) % n]))
            .filter(|d| d.is_finite() && *d > 0.0)
            .collect();
        match median(&mut spacing) {
            Some(footprint) => DepthTolerance::Footprint {
                factor: FOOTPRINT_TOLERANCE,
                footprint,
            },
            None => DepthTolerance::Relative(DEPTH_TOLERANCE),
        }
    }

    /// The signed difference of `range` from `rim`, in tolerances: below -1
    /// nearer, above 1 farther. `crossed` is the 2D distance from the rim point,
    /// `h` the contour's 2D spacing.
    fn excess(self, range: f64, rim: f64, crossed: f64, h: f64) -> f64 {
        match self {
            DepthTolerance::Relative(t) => (range - rim) / (rim.abs() * t),
            DepthTolerance::Footprint { factor, footprint } => {
                (range - rim) / (factor * footprint * (crossed / h).max(1.0))
            }
        }
    }
}

/// The cues of one hole (`None`: not measurable).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Cues {
    /// `S_tau` over the contour resampled to [`RESAMPLED_POINTS`] by arc length.
    pub torsion_entropy_64: Option<f64>,
    /// `S_T` over the resampled contour.
    pub tangent_entropy_64: Option<f64>,
    /// Share of rays whose far side is nearer than the rim (occluder across).
    pub nearer_share: Option<f64>,
    /// Share of rays whose far side is farther than the rim (background seen through).
    pub farther_share: Option<f64>,
    /// Median over rays of `(range across - range at rim) / range at rim`.
    pub median_range_diff: Option<f64>,
    /// `(median island range - median rim range) / median rim range`; `None`
    /// without islands.
    pub island_range_diff: Option<f64>,
    /// 3D perimeter, scene units.
    pub perimeter: Option<f64>,
    /// Vector area, scene units squared.
    pub area: Option<f64>,
    /// Perimeter / mean rim range: the rim's length as an angle (radians).
    pub angular_perimeter: Option<f64>,
    /// Area / mean rim range squared: the solid angle the hole covers (steradians).
    pub angular_area: Option<f64>,
    /// `4 pi A / P^2` of the resampled 2D contour (1 for a disk).
    pub compactness: Option<f64>,
    /// Area of the resampled 2D contour over its convex hull's area (1 when convex).
    pub convexity: Option<f64>,
    /// Turning-angle roughness at [`ROUGHNESS_SCALES`]: `sum |turn_k| / (2 pi k)`
    /// (1 for a convex curve).
    pub roughness_1: Option<f64>,
    /// Roughness at scale 4.
    pub roughness_4: Option<f64>,
    /// Roughness at scale 16.
    pub roughness_16: Option<f64>,
    /// Total turning of the 3D tangents of the resampled contour over `2 pi`
    /// (1 for a planar convex rim).
    pub turning_3d: Option<f64>,
    /// Smallest-eigenvalue share of the PCA of the contour points (0: planar rim).
    pub planarity: Option<f64>,
    /// Standard deviation of the rim's range over its mean.
    pub depth_spread: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn dist<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Resamples a closed polyline to `n` points equally spaced in arc length,
/// starting at its first point. Empty when the polyline has no length or `n` is 0.
///
/// ```
/// use lacuna::characterize::cues::resample_closed;
/// let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
/// let r = resample_closed(&square, 8);
/// assert_eq!(r.len(), 8);
/// assert!((r[1][0] - 0.5).abs() < 1e-12 && r[1][1].abs() < 1e-12);
/// ```
pub fn resample_closed<const N: usize>(points: &[[f64; N]], n: usize) -> Vec<[f64; N]> {
    let m = points.len();
    if m < 2 || n == 0 {
        return Vec::new();
    }
    let seg: Vec<f64> = (0..m)
        .map(|i| dist(&points[i], &points[(i + 1) % m]))
        .collect();
    let total: f64 = seg.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(n);
    let (mut i, mut start) = (0usize, 0.0f64);
    for k in 0..n {
        let target = total * k as f64 / n as f64;
        while i + 1 < m && start + seg[i] < target {
            start += seg[i];
            i += 1;
        }
        let t = if seg[i] > 0.0 {
            ((target - start) / seg[i]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (points[i], points[(i + 1) % m]);
        let mut p = [0.0; N];
        for d in 0..N {
            p[d] = a[d] + t * (b[d] - a[d]);
        }
        out.push(p);
    }
    out
}

/// Absolute signed area of a closed 2D polygon (shoelace).
pub fn polygon_area(p: &[P2]) -> f64 {
    let n = p.len();
    let s: f64 = (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum();
    (s / 2.0).abs()
}

/// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise.
pub fn convex_hull(points: &[P2]) -> Vec<P2> {
    let mut p: Vec<P2> = points
        .iter()
        .copied()
        .filter(|q| q.iter().all(|v| v.is_finite()))
        .collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: P2, a: P2, b: P2| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<P2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let floor = hull.len();
        let iter: Box<dyn Iterator<Item = &P2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= floor + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// `4 pi A / P^2` of a closed 2D polygon; `None` when it has no length.
///
/// ```
/// use lacuna::characterize::cues::compactness;
/// let circle: Vec<[f64; 2]> = (0..256)
///     .map(|i| { let t = i as f64 * std::f64::consts::TAU / 256.0; [t.cos(), t.sin()] })
///     .collect();
/// assert!((compactness(&circle).unwrap() - 1.0).abs() < 1e-3);
/// ```
pub fn compactness(p: &[P2]) -> Option<f64> {
    let n = p.len();
    let per: f64 = (0..n).map(|i| dist(&p[i], &p[(i + 1) % n])).sum();
    (per > 0.0)
        .then(|| 4.0 * std::f64::consts::PI * polygon_area(p) / (per * per))
        .and_then(finite)
}

/// Polygon area over convex-hull area; `None` when the hull has no area.
pub fn convexity(p: &[P2]) -> Option<f64> {
    let hull = polygon_area(&convex_hull(p));
    (hull > 0.0)
        .then(|| polygon_area(p) / hull)
        .and_then(finite)
}

/// Turning-angle roughness of a closed 2D polygon at scale `k`: the sum over
/// points of the angle between the chords `p[i-k] -> p[i]` and `p[i] -> p[i+k]`,
/// divided by `2 pi k`. 1 for a convex curve sampled evenly, more for a ragged one.
pub fn roughness(p: &[P2], k: usize) -> Option<f64> {
    let n = p.len();
    if k == 0 || n < 2 * k + 1 {
        return None;
    }
    let mut sum = 0.0;
    for i in 0..n {
        let (a, b, c) = (p[(i + n - k) % n], p[i], p[(i + k) % n]);
        let u = [b[0] - a[0], b[1] - a[1]];
        let v = [c[0] - b[0], c[1] - b[1]];
        let cr = u[0] * v[1] - u[1] * v[0];
        let dt = u[0] * v[0] + u[1] * v[1];
        if cr != 0.0 || dt != 0.0 {
            sum += cr.atan2(dt).abs();
        }
    }
    finite(sum / (std::f64::consts::TAU * k as f64))
}

/// The depth relation across the hole.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DepthRelation {
    /// Share of rays whose far side is nearer than the rim by more than the
    /// [`DepthTolerance`].
    pub nearer_share: Option<f64>,
    /// Share of rays whose far side is farther than the rim by more than the
    /// [`DepthTolerance`].
    pub farther_share: Option<f64>,
    /// Median relative range difference over the rays that hit.
    pub median_range_diff: Option<f64>,
}

fn median(v: &mut [f64]) -> Option<f64> {
    crate::geom::median(v).and_then(finite)
}

/// Marches from each (of at most [`MAX_RAYS`]) contour point into the hole,
/// along the 2D normal on the hole's side (left of the contour), to the first
/// kept point of `domain` beyond the rim, and compares its range with the rim's.
///
/// The step is half the contour's median 2D spacing `h`; a kept point "is hit"
/// when it lies within `0.75 h` of the ray and more than `2 h` from the ray's
/// start (so the rim's own neighbours do not count); a ray that leaves the
/// contour's bounding box (grown by `h`) hits nothing. Shares are over all rays;
/// `tolerance` says when a hit is nearer or farther (the median range
/// difference is relative either way).
pub fn depth_relation(
    contour_2d: &[P2],
    ranges: &[f64],
    domain: &Domain,
    tolerance: DepthTolerance,
) -> DepthRelation {
    let n = contour_2d.len();
    if n < 5 || ranges.len() != n {
        return DepthRelation::default();
    }
    let mut spacing: Vec<f64> = (0..n)
        .map(|i| dist(&contour_2d[i], &contour_2d[(i + 1) % n]))
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    let Some(h) = median(&mut spacing) else {
        return DepthRelation::default();
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in contour_2d {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d] - h);
            hi[d] = hi[d].max(p[d] + h);
        }
    }
    let inside = |p: P2| (0..2).all(|d| p[d] >= lo[d] && p[d] <= hi[d]);
    let rays = n.min(MAX_RAYS);
    let (mut nearer, mut farther) = (0usize, 0usize);
    let mut diffs = Vec::with_capacity(rays);
    for r in 0..rays {
        let i = r * n / rays;
        let start = contour_2d[i];
        // Tangent over two points each side smooths pixel staircases.
        let t = {
            let (a, b) = (contour_2d[(i + n - 2) % n], contour_2d[(i + 2) % n]);
            [b[0] - a[0], b[1] - a[1]]
        };
        let len = (t[0] * t[0] + t[1] * t[1]).sqrt();
        let rim = ranges[i];
        if !(len > 0.0 && rim.is_finite() && rim.abs() > 0.0) {
            continue;
        }
        let normal = [-t[1] / len, t[0] / len];
        for s in 1..=MAX_STEPS {
            let d = s as f64 * h / 2.0;
            let q = [start[0] + d * normal[0], start[1] + d * normal[1]];
            if !inside(q) {
                break;
            }
            let Some((pos, range, _)) = domain.nearest_within(q, 0.75 * h) else {
                continue;
            };
            if dist(&pos, &start) > 2.0 * h {
                let diff = (range - rim) / rim.abs();
                let excess = tolerance.excess(range, rim, dist(&pos, &start), h);
                if diff.is_finite() && excess.is_finite() {
                    if excess < -1.0 {
                        nearer += 1;
                    } else if excess > 1.0 {
                        farther += 1;
                    }
                    diffs.push(diff);
                }
                break;
            }
        }
    }
    DepthRelation {
        nearer_share: Some(nearer as f64 / rays as f64),
        farther_share: Some(farther as f64 / rays as f64),
        median_range_diff: median(&mut diffs),
    }
}

/// Computes every cue of one hole.
pub fn compute(g: &HoleGeometry<'_>, domain: &Domain, params: &Params) -> Cues {
    let mut c = Cues {
        perimeter: finite(g.perimeter),
        area: finite(g.area),
        ..Cues::default()
    };
    let n = g.contour.len();
    let valid = n >= 3
        && g.contour.iter().flatten().all(|v| v.is_finite())
        && g.contour_2d.len() == n
        && g.ranges.len() == n;
    if !valid {
        return c;
    }
    let mut rim: Vec<f64> = g.ranges.to_vec();
    let mean_range = rim.iter().sum::<f64>() / n as f64;
    if mean_range.is_finite() && mean_range > 0.0 {
        c.angular_perimeter = finite(g.perimeter / mean_range);
        c.angular_area = finite(g.area / (mean_range * mean_range));
        let var = rim.iter().map(|r| (r - mean_range).powi(2)).sum::<f64>() / n as f64;
        c.depth_spread = finite(var.sqrt() / mean_range);
    }
    let rim_median = median(&mut rim);
    let mut island = g.island_ranges.to_vec();
    if let (Some(rm), Some(im)) = (rim_median, median(&mut island))
        && rm.abs() > 0.0
    {
        c.island_range_diff = finite((im - rm) / rm.abs());
    }
    c.planarity = context::pca(g.contour, g.viewpoint).and_then(|p| finite(p.curvature));

    let r3 = resample_closed(g.contour, RESAMPLED_POINTS);
    if r3.len() == RESAMPLED_POINTS {
        let derivs = curve::derivatives_cyclic(&r3, params.q, params.weighting());
        let tau: Vec<f64> = derivs.iter().map(curve::torsion).collect();
        let theta = curve::tangent_angles(&derivs);
        let cfg = params.entropy();
        c.torsion_entropy_64 = finite(entropy::conditional_entropy(&tau, &cfg));
        c.tangent_entropy_64 = finite(entropy::conditional_entropy(&theta, &cfg));
        c.turning_3d = finite(theta.iter().sum::<f64>() / std::f64::consts::TAU);
    }
    let r2 = resample_closed(g.contour_2d, RESAMPLED_POINTS);
    if r2.len() == RESAMPLED_POINTS {
        c.compactness = compactness(&r2);
        c.convexity = convexity(&r2);
        let [k1, k4, k16] = ROUGHNESS_SCALES.map(|k| roughness(&r2, k));
        (c.roughness_1, c.roughness_4, c.roughness_16) = (k1, k4, k16);
    }
    let tolerance = DepthTolerance::for_hole(g.contour, g.viewpoint_known);
    let rel = depth_relation(g.contour_2d, g.ranges, domain, tolerance);
    c.nearer_share = rel.nearer_share;
    c.farther_share = rel.farther_share;
    c.median_range_diff = rel.median_range_diff;
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    const REL: DepthTolerance = DepthTolerance::Relative(DEPTH_TOLERANCE);

    fn circle(n: usize, r: f64) -> Vec<P2> {
        (0..n)
            .map(|i| {
                let t = i as f64 * TAU / n as f64;
                [r * t.cos(), r * t.sin()]
            })
            .collect()
    }

    /// A ragged blob: radius jumping between 0.5 and 1.5.
    fn ragged(n: usize) -> Vec<P2> {
        (0..n)
            .map(|i| {
                let t = i as f64 * TAU / n as f64;
                let r = if i % 4 < 2 { 0.5 } else { 1.5 };
                [r * t.cos(), r * t.sin()]
            })
            .collect()
    }

    #[test]
    fn circle_is_compact_convex_and_smooth_a_ragged_blob_is_not() {
        let c = resample_closed(&circle(200, 3.0), RESAMPLED_POINTS);
        assert!((compactness(&c).unwrap() - 1.0).abs() < 0.01);
        assert!((convexity(&c).unwrap() - 1.0).abs() < 1e-9);
        for k in ROUGHNESS_SCALES {
            assert!((roughness(&c, k).unwrap() - 1.0).abs() < 0.02, "k {k}");
        }
        let b = resample_closed(&ragged(64), RESAMPLED_POINTS);
        assert!(compactness(&b).unwrap() < 0.5);
        assert!(convexity(&b).unwrap() < 0.8);
        assert!(roughness(&b, 1).unwrap() > 2.0);
    }

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let p = [
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 1.0],
            [2.0, 2.0],
            [0.0, 2.0],
            [1.0, 0.5],
        ];
        let h = convex_hull(&p);
        assert_eq!(h.len(), 4);
        assert!((polygon_area(&h) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_give_none_not_panics() {
        assert!(resample_closed::<2>(&[], 8).is_empty());
        assert!(resample_closed(&[[1.0, 1.0], [1.0, 1.0]], 8).is_empty());
        assert_eq!(compactness(&[[0.0, 0.0]; 3]), None);
        assert_eq!(convexity(&[[0.0, 0.0], [1.0, 1.0]]), None);
        assert_eq!(roughness(&[[0.0, 0.0]; 2], 1), None);
        let d = Domain::new(Vec::new());
        assert_eq!(
            depth_relation(&circle(32, 1.0), &[1.0; 32], &d, REL).median_range_diff,
            None
        );
        let g = HoleGeometry {
            contour: &[[f64::NAN; 3]; 4],
            contour_2d: &[[0.0; 2]; 4],
            ranges: &[1.0; 4],
            island_ranges: &[],
            perimeter: f64::NAN,
            area: 1.0,
            viewpoint: [0.0; 3],
            viewpoint_known: true,
        };
        let c = compute(&g, &d, &Params::default());
        assert_eq!(c.perimeter, None);
        assert_eq!(c.compactness, None);
    }

    /// A grid of kept points at unit spacing outside a disk of radius `r_hole`,
    /// at range `rim`, and inside a disk of radius `r_island` at range `island`.
    fn disk_scene(r_hole: f64, r_island: f64, rim: f64, island: f64) -> (Vec<P2>, Domain) {
        let mut pts = Vec::new();
        for y in -30..=30 {
            for x in -30..=30 {
                let p = [x as f64, y as f64];
                let d = p[0].hypot(p[1]);
                if d >= r_hole {
                    pts.push((p, rim));
                } else if d < r_island {
                    pts.push((p, island));
                }
            }
        }
        (circle(80, r_hole), Domain::new(pts))
    }

    #[test]
    fn depth_relation_sees_the_background_through_an_opening_and_the_occluder_across_a_shadow() {
        // Opening: the rim is the near surface, the island seen through is farther.
        let (c, d) = disk_scene(12.0, 6.0, 2.0, 4.0);
        let rel = depth_relation(&c, &[2.0; 80], &d, REL);
        assert!(rel.farther_share.unwrap() > 0.9, "{rel:?}");
        assert!(rel.median_range_diff.unwrap() > 0.5);
        // Shadow: the rim is on the far wall, the occluder inside is nearer.
        let (c, d) = disk_scene(12.0, 6.0, 4.0, 2.0);
        let rel = depth_relation(&c, &[4.0; 80], &d, REL);
        assert!(rel.nearer_share.unwrap() > 0.9, "{rel:?}");
        assert!(rel.median_range_diff.unwrap() < -0.3);
        // Dropout: nothing inside, the far side is the same surface.
        let (c, d) = disk_scene(12.0, 0.0, 3.0, 3.0);
        let rel = depth_relation(&c, &[3.0; 80], &d, REL);
        assert_eq!(rel.nearer_share, Some(0.0));
        assert_eq!(rel.farther_share, Some(0.0));
        assert!(rel.median_range_diff.unwrap().abs() < 1e-12);
        // Clockwise contour: the rays go outward, onto the surface itself... but
        // the 2h exclusion keeps them off the rim's own neighbours.
        let mut cw = c.clone();
        cw.reverse();
        let rel = depth_relation(&cw, &[3.0; 80], &d, REL);
        assert_eq!(rel.nearer_share, Some(0.0));
    }

    /// A Cyberware-like range grid seen from an assumed viewpoint 100 units
    /// away, footprint 0.01 per unit of the 2D domain: kept points outside a
    /// disk of radius 6 at range `range(x, y)`; the contour and its ranges.
    fn grid_hole(range: impl Fn(f64, f64) -> f64) -> (Vec<P2>, Vec<f64>, Domain) {
        let mut pts = Vec::new();
        for y in -20..=20 {
            for x in -20..=20 {
                let p = [x as f64, y as f64];
                if p[0].hypot(p[1]) >= 6.0 {
                    pts.push((p, range(p[0], p[1])));
                }
            }
        }
        // 38 points: a 2D spacing of 0.99, one footprint in 3D.
        let c = circle(38, 6.0);
        let r = c.iter().map(|p| range(p[0], p[1])).collect();
        (c, r, Domain::new(pts))
    }

    #[test]
    fn footprint_tolerance_sees_a_step_the_range_tolerance_misses_and_ignores_a_tilt() {
        let fp = DepthTolerance::Footprint {
            factor: FOOTPRINT_TOLERANCE,
            footprint: 0.01,
        };
        // A shadow at a 0.8-unit step (80 footprints, 0.8 % of the range): the
        // left half is the occluder, the right half the surface behind it.
        let (c, r, d) = grid_hole(|x, _| if x < 0.0 { 100.0 } else { 100.8 });
        let rel = depth_relation(&c, &r, &d, REL);
        assert_eq!(
            (rel.nearer_share, rel.farther_share),
            (Some(0.0), Some(0.0))
        );
        let rel = depth_relation(&c, &r, &d, fp);
        let (near, far) = (rel.nearer_share.unwrap(), rel.farther_share.unwrap());
        assert!(near > 0.2 && far > 0.2, "{rel:?}");
        // A dropout on a surface tilted at one footprint of range per unit
        // crossed (45 degrees): the same surface across, whatever the width.
        let (c, r, d) = grid_hole(|x, y| 100.0 + 0.01 * (x + y) / 2f64.sqrt());
        let rel = depth_relation(&c, &r, &d, fp);
        assert_eq!(
            (rel.nearer_share, rel.farther_share),
            (Some(0.0), Some(0.0))
        );
        // Steeper than three footprints per unit: a surface the long-edge rule
        // cuts, so a step.
        let (c, r, d) = grid_hole(|x, y| 100.0 + 0.06 * (x + y) / 2f64.sqrt());
        let rel = depth_relation(&c, &r, &d, fp);
        assert!(rel.farther_share.unwrap() > 0.2, "{rel:?}");
    }

    #[test]
    fn footprint_tolerance_comes_from_the_contour_spacing_when_the_viewpoint_is_assumed() {
        let c3: Vec<P3> = circle(40, 1.0).iter().map(|p| [p[0], p[1], 5.0]).collect();
        assert_eq!(
            DepthTolerance::for_hole(&c3, true),
            DepthTolerance::Relative(DEPTH_TOLERANCE)
        );
        let DepthTolerance::Footprint { factor, footprint } = DepthTolerance::for_hole(&c3, false)
        else {
            panic!("assumed viewpoint: footprint tolerance");
        };
        assert_eq!(factor, FOOTPRINT_TOLERANCE);
        assert!((footprint - 2.0 * (std::f64::consts::PI / 40.0).sin()).abs() < 1e-12);
        // No measurable spacing: back to the relative tolerance.
        assert_eq!(
            DepthTolerance::for_hole(&[[1.0; 3]; 4], false),
            DepthTolerance::Relative(DEPTH_TOLERANCE)
        );
    }

    #[test]
    fn planar_frontal_rim_has_no_depth_spread_and_one_turn() {
        let c2 = circle(100, 0.2);
        let c3: Vec<P3> = c2.iter().map(|p| [p[0], p[1], 2.0]).collect();
        let ranges: Vec<f64> = c3
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1] + 4.0).sqrt())
            .collect();
        let g = HoleGeometry {
            contour: &c3,
            contour_2d: &c2,
            ranges: &ranges,
            island_ranges: &[4.0],
            perimeter: 0.4 * std::f64::consts::PI,
            area: 0.04 * std::f64::consts::PI,
            viewpoint: [0.0; 3],
            viewpoint_known: true,
        };
        let c = compute(&g, &Domain::new(Vec::new()), &Params::default());
        assert!(c.planarity.unwrap() < 1e-12);
        assert!(c.depth_spread.unwrap() < 1e-9);
        assert!((c.turning_3d.unwrap() - 1.0).abs() < 0.02);
        assert!(c.island_range_diff.unwrap() > 0.9);
        assert!(
            (c.angular_perimeter.unwrap() - 0.4 * std::f64::consts::PI / ranges[0]).abs() < 1e-9
        );
        assert!(c.tangent_entropy_64.is_some() && c.torsion_entropy_64.is_some());
    }
}
