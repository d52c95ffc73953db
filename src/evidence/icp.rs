//! Refines the pose of one view relative to another: point-to-plane ICP with
//! projective association (each point of the source view is looked up in the
//! target view's pixels, never searched for), a few hundred milliseconds' worth
//! of work saved against the all-pairs alternative.
//!
//! Dataset poses are not exact: on 7-Scenes frames 10-40 apart they are off by up
//! to about 6 cm and 3 degrees (`/work/shared/notes/multiview-evidence.md`), and
//! without refinement a neighbour's surface slides into dropout holes. Each
//! iteration pairs the source points (every `stride`-th pixel) with the target's
//! pixel they project to, keeps pairs whose point-to-plane distance is under a
//! gate that shrinks from `3 tol` to `tol` (and point-to-point under 5 gates), and solves the linearized point-to-plane problem (6x6). The
//! refined pose is kept only when it lowers the median residual and moves the
//! pose by less than [`MAX_ROTATION`] and `20 tol`.

use nalgebra::{Matrix6, Vector6};

use super::camera::DepthMap;
use crate::geom::{cross, dot, sub};
use crate::pose::Pose;
use crate::view::P3;

/// The largest rotation, radians, a refinement may apply.
pub const MAX_ROTATION: f64 = 0.15;

/// What a refinement did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    /// The pose (refined, or the initial one when refinement did not help).
    pub pose: Pose,
    /// Pairs used in the last iteration.
    pub pairs: usize,
    /// Median point-to-plane residual with the initial pose.
    pub before: f64,
    /// Median residual with the returned pose.
    pub after: f64,
    /// Whether the refined pose was kept.
    pub kept: bool,
}

/// Refines `init` (source view frame -> target view frame). `tol(depth)` is
/// the depth tolerance of the target's sensor.
pub fn refine(
    source: &DepthMap,
    target: &DepthMap,
    init: Pose,
    iterations: usize,
    stride: usize,
    tol: &dyn Fn(f64) -> f64,
) -> Refined {
    let pts: Vec<P3> = sample(source, stride.max(1));
    let residuals = |pose: &Pose, max_factor: f64| -> (Vec<f64>, Matrix6<f64>, Vector6<f64>) {
        let mut res = Vec::new();
        let mut a = Matrix6::<f64>::zeros();
        let mut b = Vector6::<f64>::zeros();
        for &p in &pts {
            let y = pose.apply(p);
            let Some((j, d)) = target.look_up(y) else {
                continue;
            };
            let q = target.points[j];
            if q[0].is_nan() {
                continue;
            }
            let t = tol(d);
            // Point-to-plane within the gate; point-to-point loosely (surfaces
            // seen at a grazing angle pair far apart along themselves).
            if crate::geom::dist(y, q) > 5.0 * max_factor * t {
                continue;
            }
            let Some(n) = target.normal(j, 3.0 * t) else {
                continue;
            };
            let r = dot(sub(y, q), n);
            if r.abs() > max_factor * t {
                continue;
            }
            res.push(r.abs());
            let c = cross(y, n);
            let row = Vector6::new(c[0], c[1], c[2], n[0], n[1], n[2]);
            // Huber weight at one tolerance.
            let wt = if r.abs() <= t { 1.0 } else { t / r.abs() };
            a += wt * row * row.transpose();
            b += wt * row * r;
        }
        (res, a, b)
    };
    let med = |mut v: Vec<f64>| super::camera::median(&mut v).unwrap_or(f64::INFINITY);
    let (r0, _, _) = residuals(&init, 3.0);
    let before = med(r0);
    let mut pose = init;
    let mut pairs = 0;
    for it in 0..iterations {
        let f = 3.0 - 2.0 * (it as f64 / (iterations.max(2) - 1) as f64);
        let (res, a, b) = residuals(&pose, f);
        pairs = res.len();
        if pairs < 100 {
            break;
        }
        let reg = 1e-9 * a.trace().max(1e-12);
        let Some(x) = (a + Matrix6::identity() * reg).lu().solve(&(-b)) else {
            break;
        };
        let inc = Pose::from_rotation_vector([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        pose = inc.compose(&pose);
        if x.norm() < 1e-7 {
            break;
        }
    }
    let (r1, _, _) = residuals(&pose, 1.0);
    let after_pairs = r1.len();
    let after = med(r1);
    let (r0_tight, _, _) = residuals(&init, 1.0);
    let before_tight = med(r0_tight);
    let delta = pose.compose(&init.inverse());
    let mean_depth = {
        let mut d: Vec<f64> = source
            .depth
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        super::camera::median(&mut d).unwrap_or(1.0)
    };
    let moved = crate::geom::norm(delta.t);
    let kept = after_pairs >= 100
        && after < before_tight
        && delta.angle() < MAX_ROTATION
        && moved < 20.0 * tol(mean_depth);
    Refined {
        pose: if kept { pose } else { init },
        pairs,
        before,
        after: if kept { after } else { before_tight },
        kept,
    }
}

/// Every `stride`-th measured pixel in both directions.
fn sample(map: &DepthMap, stride: usize) -> Vec<P3> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut out = Vec::new();
    for v in (0..h).step_by(stride) {
        for u in (0..w).step_by(stride) {
            let p = map.points[v * w + u];
            if !p[0].is_nan() {
                out.push(p);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evidence::camera::Camera;
    use crate::view::Intrinsics;

    /// A box corner seen by a pinhole camera: three planes, so every degree of
    /// freedom is constrained.
    fn corner_map(pose: &Pose) -> DepthMap {
        let k = Intrinsics {
            fx: 200.0,
            fy: 200.0,
            cx: 80.0,
            cy: 60.0,
        };
        let (w, h) = (160u32, 120u32);
        let inv = pose.inverse();
        let mut points = Vec::new();
        let mut depth = Vec::new();
        for v in 0..h {
            for u in 0..w {
                // Ray in the camera frame, to world.
                let dir_c = [
                    (f64::from(u) - k.cx) / k.fx,
                    (f64::from(v) - k.cy) / k.fy,
                    1.0,
                ];
                let o = pose.apply([0.0; 3]);
                let d = pose.rotate(dir_c);
                // Planes x = 0.4, y = 0.3, z = 2.0 (world); nearest positive hit.
                let mut best = f64::INFINITY;
                for (axis, c) in [(0usize, 0.4), (1, 0.3), (2, 2.0)] {
                    if d[axis].abs() > 1e-9 {
                        let t = (c - o[axis]) / d[axis];
                        if t > 0.0 && t < best {
                            best = t;
                        }
                    }
                }
                let pw = [o[0] + best * d[0], o[1] + best * d[1], o[2] + best * d[2]];
                let pc = inv.apply(pw);
                points.push(pc);
                depth.push(pc[2]);
            }
        }
        DepthMap {
            width: w,
            height: h,
            points,
            depth,
            camera: Camera::Pinhole(k),
        }
    }

    #[test]
    fn recovers_a_perturbed_pose() {
        let a = Pose::IDENTITY;
        let b = Pose::from_rotation_vector([0.0, 0.05, 0.0], [0.1, 0.0, 0.0]);
        let (ma, mb) = (corner_map(&a), corner_map(&b));
        let truth = b.inverse().compose(&a); // a's frame -> b's frame
        let off =
            Pose::from_rotation_vector([0.01, -0.02, 0.015], [0.03, -0.02, 0.02]).compose(&truth);
        let tol = |z: f64| 0.01 * z;
        let r = refine(&ma, &mb, off, 20, 2, &tol);
        assert!(r.kept, "{r:?}");
        let err = r.pose.compose(&truth.inverse());
        assert!(crate::geom::norm(err.t) < 2e-3, "{:?}", err.t);
        assert!(err.angle() < 2e-3, "{}", err.angle());
    }
}
