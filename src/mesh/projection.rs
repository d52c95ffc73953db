//! The 2D domains in which views are triangulated (SPEC "Inputs and range views").
//!
//! | projection | 2D position | "range" used by the depth-jump rule |
//! | --- | --- | --- |
//! | `pixel` | the pixel `(u, v)` | distance from the viewpoint |
//! | `perspective` | central projection from the viewpoint onto the plane normal to the mean viewing direction | distance from the viewpoint |
//! | `spherical` | (azimuth, elevation) around the viewpoint, radians | distance from the viewpoint |
//! | `xy` | `(x, y)` | height `z` (absolute step rule) |

use crate::geom::{cross, dot, normalize, sub};
use crate::view::{P3, Projection, RangeView};

/// Projected positions of a view's points.
#[derive(Debug, Clone)]
pub struct Projected {
    /// 2D position of each point; `None` where the point cannot be projected
    /// (behind the viewpoint in `perspective`).
    pub positions: Vec<Option<[f64; 2]>>,
    /// How many points could not be projected.
    pub unprojectable: usize,
}

/// Why a view cannot be projected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProjectionError {
    /// `pixel` asked of a view that has no pixel grid.
    NotOrganized,
}

/// An orthonormal frame `(e1, e2, d)` around the view's mean viewing direction.
fn viewing_frame(view: &RangeView) -> [P3; 3] {
    let mut sum = [0.0; 3];
    for p in &view.points {
        if let Some(u) = normalize(sub(*p, view.viewpoint)) {
            sum = [sum[0] + u[0], sum[1] + u[1], sum[2] + u[2]];
        }
    }
    let d = normalize(sum).unwrap_or([0.0, 0.0, 1.0]);
    // A helper axis least aligned with d keeps the frame well conditioned.
    let helper = if d[0].abs() <= d[1].abs() && d[0].abs() <= d[2].abs() {
        [1.0, 0.0, 0.0]
    } else if d[1].abs() <= d[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let e1 = normalize(cross(helper, d)).unwrap_or([1.0, 0.0, 0.0]);
    let e2 = cross(d, e1);
    [e1, e2, d]
}

/// Projects every point of `view` into the 2D domain of `projection`.
pub fn project(view: &RangeView, projection: Projection) -> Result<Projected, ProjectionError> {
    let vp = view.viewpoint;
    let mut unprojectable = 0;
    let positions: Vec<Option<[f64; 2]>> = match projection {
        Projection::Pixel => {
            let grid = view.grid.as_ref().ok_or(ProjectionError::NotOrganized)?;
            grid.pixels
                .iter()
                .map(|&[u, v]| Some([u as f64, v as f64]))
                .collect()
        }
        Projection::Xy => view.points.iter().map(|p| Some([p[0], p[1]])).collect(),
        Projection::Spherical => view
            .points
            .iter()
            .map(|p| {
                let q = sub(*p, vp);
                Some([q[1].atan2(q[0]), q[2].atan2(q[0].hypot(q[1]))])
            })
            .collect(),
        Projection::Perspective => {
            let [e1, e2, d] = viewing_frame(view);
            view.points
                .iter()
                .map(|p| {
                    let q = sub(*p, vp);
                    let depth = dot(q, d);
                    if depth > 0.0 {
                        Some([dot(q, e1) / depth, dot(q, e2) / depth])
                    } else {
                        unprojectable += 1;
                        None
                    }
                })
                .collect()
        }
    };
    Ok(Projected {
        positions,
        unprojectable,
    })
}

/// The "range" of a point for the depth-jump rule: its distance from the
/// viewpoint, or its height for `xy`.
pub fn range_of(p: P3, viewpoint: P3, projection: Projection) -> f64 {
    match projection {
        Projection::Xy => p[2],
        _ => dot(sub(p, viewpoint), sub(p, viewpoint)).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::scattered;

    #[test]
    fn perspective_keeps_straight_lines_straight() {
        // Three collinear points on a plane at z = 2, one behind the viewpoint.
        let v = scattered(&[[0., 0., 2.], [1., 1., 2.], [2., 2., 2.], [0., 0., -1.]]);
        let pr = project(&v, Projection::Perspective).unwrap();
        assert_eq!(pr.unprojectable, 1);
        let [a, b, c] = [0, 1, 2].map(|i| pr.positions[i].unwrap());
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        assert!(area.abs() < 1e-12);
    }

    #[test]
    fn pixel_needs_a_grid() {
        let v = scattered(&[[0.0, 0.0, 2.0], [1.0, 1.0, 2.0], [2.0, 0.0, 2.0]]);
        assert_eq!(
            project(&v, Projection::Pixel).unwrap_err(),
            ProjectionError::NotOrganized
        );
    }
}
