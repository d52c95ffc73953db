//! Rigid poses: where a range view's sensor stood, as the camera-to-world map
//! `p_world = R p_view + t` (a rotation `R` and a translation `t`, scene units).
//!
//! Poses come from the pose files of [`crate::io::poses`] (Stanford `.conf`,
//! 7-Scenes 4x4 matrices, TUM trajectories); [`crate::evidence`] uses them to
//! bring one view's points into another view's frame.

use serde::Serialize;

use crate::view::P3;

/// How far from orthonormal a rotation read from a file may be (each entry of
/// `R^T R - I`): the 7-Scenes pose files deviate by up to 1.5e-4 (frame 150);
/// a scaled or sheared matrix by far more. Accepted matrices are replaced by
/// the nearest rotation.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-3;

/// A rigid transform `p -> R p + t`.
///
/// ```
/// use lacuna::pose::Pose;
/// let p = Pose::from_quaternion([0.0, 0.0, 0.5f64.sqrt(), 0.5f64.sqrt()], [1.0, 0.0, 0.0]);
/// let q = p.apply([1.0, 0.0, 0.0]); // a quarter turn about z, then 1 along x
/// assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 1.0).abs() < 1e-12);
/// let back = p.inverse().apply(q);
/// assert!((back[0] - 1.0).abs() < 1e-12 && back[1].abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// Rotation, row by row.
    pub r: [[f64; 3]; 3],
    /// Translation.
    pub t: P3,
}

/// Why a matrix is not a rigid pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RigidError {
    /// A value is not finite.
    #[error("the matrix has a non-finite entry")]
    NonFinite,
    /// `R^T R` differs from the identity.
    #[error("the rotation is not orthonormal (|R^T R - I| up to {deviation:.2e})")]
    NotOrthonormal {
        /// Largest entry of `|R^T R - I|`.
        deviation: f64,
    },
    /// `det R` is not +1 (a reflection).
    #[error("the rotation has determinant {det:.4}, not +1 (a reflection)")]
    Reflection {
        /// The determinant.
        det: f64,
    },
    /// The last row of a 4x4 matrix is not `0 0 0 1`.
    #[error("the last row is not 0 0 0 1")]
    NotAffine,
    /// A quaternion far from unit length.
    #[error("the quaternion has length {norm:.4}, not 1")]
    NotUnit {
        /// Its length.
        norm: f64,
    },
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        t: [0.0; 3],
    };

    /// `R p + t`.
    pub fn apply(&self, p: P3) -> P3 {
        let r = &self.r;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + self.t[0],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + self.t[1],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + self.t[2],
        ]
    }

    /// `R v` (a direction: no translation).
    pub fn rotate(&self, v: P3) -> P3 {
        let r = &self.r;
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ]
    }

    /// The inverse map `p -> R^T (p - t)`.
    pub fn inverse(&self) -> Pose {
        let r = &self.r;
        let rt = [
            [r[0][0], r[1][0], r[2][0]],
            [r[0][1], r[1][1], r[2][1]],
            [r[0][2], r[1][2], r[2][2]],
        ];
        let inv = Pose { r: rt, t: [0.0; 3] };
        let t = inv.rotate(self.t);
        Pose {
            r: rt,
            t: [-t[0], -t[1], -t[2]],
        }
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn compose(&self, other: &Pose) -> Pose {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..3).map(|k| self.r[i][k] * other.r[k][j]).sum();
            }
        }
        Pose {
            r,
            t: self.apply(other.t),
        }
    }

    /// The rotation of the unit quaternion `[qx, qy, qz, qw]` (normalized here),
    /// then the translation `t`.
    pub fn from_quaternion(q: [f64; 4], t: P3) -> Pose {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let [x, y, z, w] = q.map(|c| c / n);
        Pose {
            r: [
                [
                    1.0 - 2.0 * (y * y + z * z),
                    2.0 * (x * y - z * w),
                    2.0 * (x * z + y * w),
                ],
                [
                    2.0 * (x * y + z * w),
                    1.0 - 2.0 * (x * x + z * z),
                    2.0 * (y * z - x * w),
                ],
                [
                    2.0 * (x * z - y * w),
                    2.0 * (y * z + x * w),
                    1.0 - 2.0 * (x * x + y * y),
                ],
            ],
            t,
        }
    }

    /// Checks that a quaternion has unit length (within 1e-3) before
    /// [`Pose::from_quaternion`].
    pub fn from_unit_quaternion(q: [f64; 4], t: P3) -> Result<Pose, RigidError> {
        if q.iter().chain(&t).any(|c| !c.is_finite()) {
            return Err(RigidError::NonFinite);
        }
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(RigidError::NotUnit { norm });
        }
        Ok(Pose::from_quaternion(q, t))
    }

    /// A pose from a 4x4 homogeneous matrix (row by row), checked to be rigid:
    /// finite, last row `0 0 0 1`, `R` orthonormal within
    /// [`ORTHONORMAL_TOLERANCE`], `det R = +1`.
    ///
    /// ```
    /// use lacuna::pose::Pose;
    /// let m = [[1.0, 0.0, 0.0, 2.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    /// assert_eq!(Pose::from_matrix(&m).unwrap().t, [2.0, 0.0, 0.0]);
    /// let mut scaled = m;
    /// scaled[0][0] = 2.0;
    /// assert!(Pose::from_matrix(&scaled).is_err());
    /// ```
    pub fn from_matrix(m: &[[f64; 4]; 4]) -> Result<Pose, RigidError> {
        if m.iter().flatten().any(|c| !c.is_finite()) {
            return Err(RigidError::NonFinite);
        }
        let last = m[3];
        if last[0].abs() > 1e-9 || last[1].abs() > 1e-9 || last[2].abs() > 1e-9 {
            return Err(RigidError::NotAffine);
        }
        if (last[3] - 1.0).abs() > 1e-9 {
            return Err(RigidError::NotAffine);
        }
        let r = [
            [m[0][0], m[0][1], m[0][2]],
            [m[1][0], m[1][1], m[1][2]],
            [m[2][0], m[2][1], m[2][2]],
        ];
        let pose = Pose {
            r,
            t: [m[0][3], m[1][3], m[2][3]],
        };
        pose.check_rigid()?;
        Ok(pose.orthonormalized())
    }

    /// The nearest rotation to `R` (polar decomposition `U V^T`).
    pub fn orthonormalized(&self) -> Pose {
        let m = nalgebra::Matrix3::from_fn(|i, j| self.r[i][j]);
        let svd = m.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            return *self;
        };
        let q = u * vt;
        Pose {
            r: [0, 1, 2].map(|i| [0, 1, 2].map(|j| q[(i, j)])),
            t: self.t,
        }
    }

    /// Checks that `R` is a rotation (orthonormal, determinant +1).
    pub fn check_rigid(&self) -> Result<(), RigidError> {
        let r = &self.r;
        let mut deviation: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                deviation = deviation.max((d - want).abs());
            }
        }
        if deviation > ORTHONORMAL_TOLERANCE {
            return Err(RigidError::NotOrthonormal { deviation });
        }
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        if det < 0.0 {
            return Err(RigidError::Reflection { det });
        }
        Ok(())
    }

    /// The rotation angle of `R`, radians.
    pub fn angle(&self) -> f64 {
        let tr = self.r[0][0] + self.r[1][1] + self.r[2][2];
        ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    }

    /// The small rotation `exp([w]x)` (Rodrigues) followed by the translation
    /// `t`: an increment of an iterative fit.
    pub fn from_rotation_vector(w: P3, t: P3) -> Pose {
        let theta = crate::geom::norm(w);
        if theta < 1e-15 {
            return Pose {
                r: Pose::IDENTITY.r,
                t,
            };
        }
        let k = w.map(|c| c / theta);
        let half = theta / 2.0;
        let s = half.sin();
        Pose::from_quaternion([k[0] * s, k[1] * s, k[2] * s, half.cos()], t)
    }

    /// The centre of the sensor in the world frame (`t`).
    pub fn centre(&self) -> P3 {
        self.t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_with_inverse_is_identity() {
        let p = Pose::from_quaternion([0.1, -0.3, 0.2, 0.9], [0.5, -1.0, 2.0]);
        let id = p.compose(&p.inverse());
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((id.r[i][j] - want).abs() < 1e-12);
            }
            assert!(id.t[i].abs() < 1e-12);
        }
        p.check_rigid().unwrap();
    }

    #[test]
    fn reflection_and_non_unit_quaternion_are_refused() {
        let m = [
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert!(matches!(
            Pose::from_matrix(&m),
            Err(RigidError::Reflection { .. })
        ));
        assert!(matches!(
            Pose::from_unit_quaternion([0.0, 0.0, 0.0, 2.0], [0.0; 3]),
            Err(RigidError::NotUnit { .. })
        ));
    }

    #[test]
    fn rotation_vector_matches_its_angle() {
        let p = Pose::from_rotation_vector([0.0, 0.0, 0.3], [0.0; 3]);
        assert!((p.angle() - 0.3).abs() < 1e-12);
        let q = p.apply([1.0, 0.0, 0.0]);
        assert!((q[1] - 0.3f64.sin()).abs() < 1e-12);
    }
}
