//! Shape of one cluster of surface points: a quadric height field fitted in a local
//! frame, its principal curvatures from the shape operator, and Koenderink's shape
//! index (paper eq. 4).
//!
//! **Sign convention.** Curvatures are reported positive where the surface bends
//! away from the viewer (convex toward the sensor). With
//! `s = (2/pi) atan2(k1 + k2, k1 - k2)`, `k1 >= k2`, a sphere seen from outside (a
//! cap) has `s = +1`, the inside of a bowl (a cup) `-1`, a cylinder seen from outside
//! `+0.5`, a trough `-0.5` and a symmetric saddle `0`: Koenderink and van Doorn's
//! scale. Only `|SI|` enters the irregularity, so the sign is informational.

use nalgebra::{Matrix6, Vector6};

use crate::geom::{cross, dot, norm};
use crate::view::P3;

/// Principal curvatures and shape index of a fitted surface patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curvatures {
    /// Larger principal curvature (1/scene units; positive: convex toward the viewer).
    pub k1: f64,
    /// Smaller principal curvature.
    pub k2: f64,
}

impl Curvatures {
    /// Koenderink's shape index `(2/pi) atan2(k1 + k2, k1 - k2)` in `[-1, 1]`
    /// (`k1 = k2 = 0` gives 0; callers treat flat patches separately).
    ///
    /// ```
    /// use lacuna::characterize::shape_index::Curvatures;
    /// let sphere = Curvatures { k1: 2.0, k2: 2.0 };
    /// assert!((sphere.shape_index() - 1.0).abs() < 1e-12);
    /// let cylinder = Curvatures { k1: 1.0, k2: 0.0 };
    /// assert!((cylinder.shape_index() - 0.5).abs() < 1e-12);
    /// ```
    pub fn shape_index(&self) -> f64 {
        std::f64::consts::FRAC_2_PI * (self.k1 + self.k2).atan2(self.k1 - self.k2)
    }
}

/// A quadric height field `z = a x^2 + b xy + c y^2 + d x + e y + f` over a local
/// frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadric {
    /// Coefficients `[a, b, c, d, e, f]`.
    pub coeffs: [f64; 6],
}

impl Quadric {
    /// Principal curvatures at the frame origin `(0, 0)` from the shape operator
    /// `I^-1 II` of the height field, with the height axis as the normal; `k1 >= k2`.
    /// Positive where the surface bends toward `+z` (`z = x^2` has `k1 = 2`).
    pub fn curvatures_at_origin(&self) -> Curvatures {
        let [a, b, c, d, e, _] = self.coeffs;
        let (hx, hy, hxx, hxy, hyy) = (d, e, 2.0 * a, b, 2.0 * c);
        let w = (1.0 + hx * hx + hy * hy).sqrt();
        let (ef, ff, gf) = (1.0 + hx * hx, hx * hy, 1.0 + hy * hy);
        let (l, m, n) = (hxx / w, hxy / w, hyy / w);
        let det = ef * gf - ff * ff;
        let h = (ef * n - 2.0 * ff * m + gf * l) / (2.0 * det);
        let k = (l * n - m * m) / det;
        let disc = (h * h - k).max(0.0).sqrt();
        let (k1, k2) = (h + disc, h - disc);
        if k1.is_finite() && k2.is_finite() {
            Curvatures { k1, k2 }
        } else {
            Curvatures { k1: 0.0, k2: 0.0 }
        }
    }
}

/// Least-squares fit of a quadric height field to `(x, y, z)` samples (local-frame
/// coordinates). `None` when fewer than 6 samples or when they do not determine
/// the quadric (e.g. collinear in `x, y`). Coordinates are divided by their largest
/// in-plane extent before fitting, for conditioning.
///
/// ```
/// use lacuna::characterize::shape_index::fit_quadric;
/// let pts: Vec<[f64; 3]> = (0..49)
///     .map(|i| { let (x, y) = ((i % 7) as f64 - 3.0, (i / 7) as f64 - 3.0); [x, y, 0.5 * x * x - y] })
///     .collect();
/// let q = fit_quadric(&pts).unwrap();
/// assert!((q.coeffs[0] - 0.5).abs() < 1e-9 && (q.coeffs[4] + 1.0).abs() < 1e-9);
/// ```
pub fn fit_quadric(local: &[P3]) -> Option<Quadric> {
    if local.len() < 6 {
        return None;
    }
    let ext = local
        .iter()
        .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
    if !(ext > 0.0 && ext.is_finite()) {
        return None;
    }
    let mut mtm = Matrix6::<f64>::zeros();
    let mut mtz = Vector6::<f64>::zeros();
    for p in local {
        let (x, y, z) = (p[0] / ext, p[1] / ext, p[2] / ext);
        let phi = Vector6::new(x * x, x * y, y * y, x, y, 1.0);
        mtm += phi * phi.transpose();
        mtz += phi * z;
    }
    let e = mtm.symmetric_eigen().eigenvalues;
    let (lo, hi) = (e.min(), e.max());
    if !(hi > 0.0 && lo / hi > 1e-12) {
        return None;
    }
    let sol = mtm.cholesky()?.solve(&mtz);
    // Undo the scaling: z/ext = A (x/ext)^2 + ... => a = A/ext, d = D, f = F ext.
    let coeffs = [
        sol[0] / ext,
        sol[1] / ext,
        sol[2] / ext,
        sol[3],
        sol[4],
        sol[5] * ext,
    ];
    coeffs
        .iter()
        .all(|v| v.is_finite())
        .then_some(Quadric { coeffs })
}

/// An orthonormal frame: origin, two tangent axes and the normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Origin.
    pub origin: P3,
    /// First tangent axis.
    pub e1: P3,
    /// Second tangent axis.
    pub e2: P3,
    /// Normal (unit).
    pub normal: P3,
}

impl Frame {
    /// The frame at `origin` with the given unit `normal`; tangent axes chosen
    /// deterministically.
    pub fn new(origin: P3, normal: P3) -> Frame {
        let helper = if normal[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let t = cross(normal, helper);
        let tn = norm(t);
        let e1 = [t[0] / tn, t[1] / tn, t[2] / tn];
        let e2 = cross(normal, e1);
        Frame {
            origin,
            e1,
            e2,
            normal,
        }
    }

    /// Coordinates of `p` in this frame.
    pub fn local(&self, p: P3) -> P3 {
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        [dot(d, self.e1), dot(d, self.e2), dot(d, self.normal)]
    }
}

/// The shape of one cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchShape {
    /// Principal curvatures (positive: convex toward the viewer).
    pub curvatures: Curvatures,
    /// Largest distance from the frame origin to a member (scene units).
    pub radius: f64,
    /// `max(|k1|, |k2|) * radius`: the bending angle across the patch (radians).
    pub bending: f64,
}

/// Fits the quadric to `points` in `frame` (whose normal points toward the
/// viewer) and returns the curvatures at the frame origin, sign-adjusted so that
/// convex-toward-the-viewer is positive. `None` when the quadric is undetermined.
pub fn patch_shape(points: &[P3], frame: &Frame) -> Option<PatchShape> {
    let local: Vec<P3> = points.iter().map(|p| frame.local(*p)).collect();
    let radius = local.iter().fold(0.0f64, |m, p| m.max(norm(*p)));
    let q = fit_quadric(&local)?;
    let c = q.curvatures_at_origin();
    // The height axis points toward the viewer; a cap seen from outside curves
    // toward -z, which must come out positive: negate and swap.
    let curvatures = Curvatures {
        k1: -c.k2,
        k2: -c.k1,
    };
    let bending = curvatures.k1.abs().max(curvatures.k2.abs()) * radius;
    Some(PatchShape {
        curvatures,
        radius,
        bending,
    })
}
