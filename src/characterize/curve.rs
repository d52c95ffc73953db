//! Curve derivatives by weighted least squares on local arc length (paper eq. 7-10,
//! after Lewiner et al.), torsion (eq. 6, without the minus sign: SPEC), curvature
//! and the angle between successive tangents.
//!
//! For a point `p_0` and its window `p_{-q} .. p_q`, the signed accumulated arc
//! length `s_j` (negative behind `p_0`) parametrizes the offsets `p_j - p_0`, which
//! are fitted against `(s, s^2/2, s^3/6)`. The 3x3 normal matrix depends only on the
//! `s_j` and the weights, so it is built and solved once for x, y and z together.
//!
//! The fit runs on `u = s / S` with `S = max |s_j|` (the window's half arc length)
//! so that the normal matrix is well conditioned whatever the scene units; the
//! derivatives are scaled back afterwards. A window whose arc lengths cannot carry a
//! cubic (repeated points) falls back to a quadratic, then a linear fit, then to
//! zero derivatives: every output is finite.

use nalgebra::{Matrix1, Matrix2, Matrix3, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::geom::{cross, dot, norm, sub};
use crate::view::P3;

/// Weights `w_j` of the least-squares fit (eq. 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Weights {
    /// `w_j = 1`, as in the paper (default).
    #[default]
    Uniform,
    /// `w_j = exp(-s_j^2 / (2 sigma^2))` with `sigma` a fraction of the window's
    /// half arc length (see `Params::weight_sigma`).
    Gaussian,
}

/// How the window points are weighted: the kind and, for Gaussian weights, `sigma`
/// relative to the window's half arc length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighting {
    /// Uniform or Gaussian.
    pub weights: Weights,
    /// Gaussian sigma as a fraction of the window's half arc length (ignored for
    /// uniform weights).
    pub sigma: f64,
}

impl Default for Weighting {
    fn default() -> Self {
        Weighting {
            weights: Weights::Uniform,
            sigma: 0.5,
        }
    }
}

/// First, second and third derivatives of the curve with respect to arc length at
/// one point, and the window's half arc length they were fitted over.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derivatives {
    /// `r'`.
    pub d1: P3,
    /// `r''`.
    pub d2: P3,
    /// `r'''`.
    pub d3: P3,
    /// `S = max |s_j|` over the window (scene units); 0 for a degenerate window.
    pub scale: f64,
    /// Largest coordinate magnitude in the window (sets the rounding floor).
    pub magnitude: f64,
}

/// Below this, `|r' x r''| * S / |r'|^2` (the bending angle over half a window)
/// counts as zero: the curve is straight there and its torsion is 0.
pub const STRAIGHT_TOLERANCE: f64 = 1e-6;

/// Torsion below `ROUNDOFF_FACTOR * EPSILON * M / (S^3 |r' x r''|)` (`M` the
/// largest coordinate magnitude in the window) is what rounding of the
/// coordinates alone produces in `r'''`, and is set to 0: a planar contour in a
/// tilted plane has torsion exactly 0 however finely it is sampled.
pub const ROUNDOFF_FACTOR: f64 = 100.0;

/// Reciprocal condition number below which a normal matrix counts as singular.
const SINGULAR_RCOND: f64 = 1e-10;

fn scaled(a: P3, k: f64) -> P3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// Derivatives at `window[center]` of the open polyline `window`, fitted over all
/// of its points (an open window: use it for curves that are not closed, e.g. the
/// interior points of a helix).
///
/// ```
/// use lacuna::characterize::curve::{derivatives_open, Weighting};
/// // Points on a circle of radius 2: |r''| = 1/2.
/// let w: Vec<[f64; 3]> = (-4..=4)
///     .map(|j| { let t = j as f64 * 0.05; [2.0 * t.cos(), 2.0 * t.sin(), 0.0] })
///     .collect();
/// let d = derivatives_open(&w, 4, Weighting::default());
/// let k = lacuna::characterize::curve::curvature(&d);
/// assert!((k - 0.5).abs() < 0.005); // within 1%
/// ```
pub fn derivatives_open(window: &[P3], center: usize, weighting: Weighting) -> Derivatives {
    if center >= window.len() {
        return Derivatives::default();
    }
    let p0 = window[center];
    // Signed accumulated arc length from the centre.
    let mut s = vec![0.0; window.len()];
    for j in (center + 1)..window.len() {
        s[j] = s[j - 1] + norm(sub(window[j], window[j - 1]));
    }
    for j in (0..center).rev() {
        s[j] = s[j + 1] - norm(sub(window[j + 1], window[j]));
    }
    let scale = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return Derivatives::default();
    }
    let sigma_u = weighting.sigma.abs().max(1e-6);
    // Normal matrix A (in u = s/S) and right-hand sides for x, y, z.
    let mut a = Matrix3::<f64>::zeros();
    let mut b = Matrix3::<f64>::zeros(); // row k: basis k; column c: coordinate c
    for (j, p) in window.iter().enumerate() {
        if j == center {
            continue;
        }
        let u = s[j] / scale;
        let w = match weighting.weights {
            Weights::Uniform => 1.0,
            Weights::Gaussian => (-(u * u) / (2.0 * sigma_u * sigma_u)).exp(),
        };
        let phi = [u, u * u / 2.0, u * u * u / 6.0];
        let off = sub(*p, p0);
        for r in 0..3 {
            for c in 0..3 {
                a[(r, c)] += w * phi[r] * phi[c];
                b[(r, c)] += w * phi[r] * off[c];
            }
        }
    }
    let coeffs = solve_nested(&a, &b);
    // coeffs row k = k-th derivative wrt u; d^k/ds^k = (d^k/du^k) / S^k.
    let row = |k: usize| [coeffs[(k, 0)], coeffs[(k, 1)], coeffs[(k, 2)]];
    let magnitude = window.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = Derivatives {
        d1: scaled(row(0), 1.0 / scale),
        d2: scaled(row(1), 1.0 / (scale * scale)),
        d3: scaled(row(2), 1.0 / (scale * scale * scale)),
        scale,
        magnitude,
    };
    let finite = |v: P3| v.iter().all(|x| x.is_finite());
    if finite(d.d1) && finite(d.d2) && finite(d.d3) {
        d
    } else {
        Derivatives::default()
    }
}

/// Reciprocal condition number of a symmetric positive semi-definite matrix.
fn rcond3(a: &Matrix3<f64>) -> f64 {
    let e = SymmetricEigen::new(*a).eigenvalues;
    let max = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let min = e.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
    if max > 0.0 { min / max } else { 0.0 }
}

/// Solves the cubic fit, falling back to quadratic, linear, then zero.
fn solve_nested(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    if rcond3(a) > SINGULAR_RCOND
        && let Some(ch) = a.cholesky()
    {
        return ch.solve(b);
    }
    let a2: Matrix2<f64> = a.fixed_view::<2, 2>(0, 0).into_owned();
    let b2 = b.fixed_view::<2, 3>(0, 0).into_owned();
    let e = SymmetricEigen::new(a2).eigenvalues;
    let (lo, hi) = (e.min().abs(), e.max().abs());
    if hi > 0.0
        && lo / hi > SINGULAR_RCOND
        && let Some(ch) = a2.cholesky()
    {
        out.fixed_view_mut::<2, 3>(0, 0).copy_from(&ch.solve(&b2));
        return out;
    }
    let a1 = Matrix1::new(a[(0, 0)]);
    if a1[(0, 0)] > 0.0 {
        for c in 0..3 {
            out[(0, c)] = b[(0, c)] / a1[(0, 0)];
        }
    }
    out
}

/// Derivatives at every point of the closed contour `contour` (cyclic indices),
/// each from the `2q+1` points around it. When the contour has fewer than `2q+1`
/// points, `q` is reduced to `(n-1)/2` so that a window never wraps onto itself.
///
/// ```
/// use lacuna::characterize::curve::{derivatives_cyclic, torsion, Weighting};
/// let circle: Vec<[f64; 3]> = (0..100)
///     .map(|i| { let t = i as f64 * std::f64::consts::TAU / 100.0; [t.cos(), t.sin(), 0.0] })
///     .collect();
/// let d = derivatives_cyclic(&circle, 4, Weighting::default());
/// assert!(d.iter().all(|d| torsion(d).abs() < 1e-6));
/// ```
pub fn derivatives_cyclic(contour: &[P3], q: usize, weighting: Weighting) -> Vec<Derivatives> {
    let n = contour.len();
    if n == 0 {
        return Vec::new();
    }
    let q = q.min((n - 1) / 2);
    let mut window = Vec::with_capacity(2 * q + 1);
    (0..n)
        .map(|i| {
            window.clear();
            window.extend((0..=2 * q).map(|k| contour[(i + n + k - q) % n]));
            derivatives_open(&window, q, weighting)
        })
        .collect()
}

/// Torsion `tau = ((r' x r'') . r''') / |r' x r''|^2` (SPEC: no minus sign); 0 where
/// the curve is straight (`|r' x r''| S / |r'|^2 < STRAIGHT_TOLERANCE`) or the
/// torsion is at the rounding floor (see [`ROUNDOFF_FACTOR`]); never NaN or
/// infinite.
pub fn torsion(d: &Derivatives) -> f64 {
    let c = cross(d.d1, d.d2);
    let c_norm_sq = dot(c, c);
    let d1_sq = dot(d.d1, d.d1);
    if d1_sq.is_nan() || d1_sq <= 0.0 || c_norm_sq.sqrt() * d.scale < STRAIGHT_TOLERANCE * d1_sq {
        return 0.0;
    }
    let t = dot(c, d.d3) / c_norm_sq;
    let floor = ROUNDOFF_FACTOR * f64::EPSILON * d.magnitude
        / (d.scale * d.scale * d.scale * c_norm_sq.sqrt());
    if t.is_finite() && t.abs() >= floor {
        t
    } else {
        0.0
    }
}

/// Curvature `|r' x r''| / |r'|^3` (0 where `r'` vanishes).
pub fn curvature(d: &Derivatives) -> f64 {
    let d1 = norm(d.d1);
    if d1.is_nan() || d1 <= 0.0 {
        return 0.0;
    }
    let k = norm(cross(d.d1, d.d2)) / (d1 * d1 * d1);
    if k.is_finite() { k } else { 0.0 }
}

/// Angle in `[0, pi]` between the unit tangents `T_i = r'_i / |r'_i|` and
/// `T_{i+1}` (cyclic), by `atan2(|T_i x T_{i+1}|, T_i . T_{i+1})`. A point whose
/// `r'` vanishes contributes angle 0.
pub fn tangent_angles(derivs: &[Derivatives]) -> Vec<f64> {
    let n = derivs.len();
    (0..n)
        .map(|i| {
            let a = derivs[i].d1;
            let b = derivs[(i + 1) % n].d1;
            let (na, nb) = (norm(a), norm(b));
            if !(na > 0.0 && nb > 0.0) {
                return 0.0;
            }
            let ang = norm(cross(a, b)).atan2(dot(a, b));
            if ang.is_finite() { ang } else { 0.0 }
        })
        .collect()
}
