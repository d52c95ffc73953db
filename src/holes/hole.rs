//! The types detection produces: holes, border loops, and their measures.

use serde::Serialize;

use crate::view::P3;

/// One hole: a bounded region without data, and its contour.
#[derive(Debug, Clone, PartialEq)]
pub struct Hole {
    /// Id, unique within the view, in detection order.
    pub id: u32,
    /// The enclosing loop as point indices, cyclic, with the hole on the left in
    /// the 2D domain.
    pub contour: Vec<u32>,
    /// Loops of kept surface inside the hole (point indices, cyclic).
    pub islands: Vec<Vec<u32>>,
    /// Triangles removed in this hole's region (0 for range meshes).
    pub removed_triangles: usize,
    /// 3D length of the closed contour, scene units.
    pub perimeter: f64,
    /// Magnitude of the contour's vector area (`|1/2 sum p_i x p_i+1|`), scene
    /// units squared: the area the rim spans, independent of any triangulation.
    pub area: f64,
    /// Absolute area enclosed by the contour in the 2D domain.
    pub area_2d: f64,
}

/// One loop of the view's outer boundary (or of a missing region reaching it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Border {
    /// The loop's point indices, cyclic.
    #[serde(skip)]
    pub vertices: Vec<u32>,
    /// Points on the loop.
    pub points: usize,
    /// 3D length of the closed loop, scene units.
    pub length: f64,
}

/// Everything hole detection found in one view.
#[derive(Debug, Clone)]
pub struct Detection {
    /// Kept triangles (the surface), as point indices.
    pub faces: Vec<[u32; 3]>,
    /// The holes, ordered by id.
    pub holes: Vec<Hole>,
    /// The border loops.
    pub borders: Vec<Border>,
    /// The contours (point indices, cyclic) of the regions left out because
    /// their contour had fewer than `min_contour` points: noise, not holes. The
    /// report counts them; the overlay draws them faintly.
    pub small_regions: Vec<Vec<u32>>,
    /// Triangles removed by the long-edge rule.
    pub removed_triangles: usize,
}

/// Length of the closed polyline through `loop_` (point indices into `points`).
pub fn closed_length(points: &[P3], loop_: &[u32]) -> f64 {
    let n = loop_.len();
    (0..n)
        .map(|i| {
            let a = points[loop_[i] as usize];
            let b = points[loop_[(i + 1) % n] as usize];
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .sum()
}

/// Magnitude of the vector area of the closed 3D polyline (origin-independent).
pub fn vector_area(points: &[P3], loop_: &[u32]) -> f64 {
    let n = loop_.len();
    if n < 3 {
        return 0.0;
    }
    let o = points[loop_[0] as usize];
    let mut s = [0.0; 3];
    for i in 0..n {
        let a = points[loop_[i] as usize];
        let b = points[loop_[(i + 1) % n] as usize];
        let (a, b) = (
            [a[0] - o[0], a[1] - o[1], a[2] - o[2]],
            [b[0] - o[0], b[1] - o[1], b[2] - o[2]],
        );
        s[0] += a[1] * b[2] - a[2] * b[1];
        s[1] += a[2] * b[0] - a[0] * b[2];
        s[2] += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
}

/// Signed area of the closed loop in the 2D domain (positive: counter-clockwise).
pub fn signed_area_2d(positions: &[[f64; 2]], loop_: &[u32]) -> f64 {
    let n = loop_.len();
    let o = positions[loop_[0] as usize];
    let mut s = 0.0;
    for i in 0..n {
        let a = positions[loop_[i] as usize];
        let b = positions[loop_[(i + 1) % n] as usize];
        s += (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    }
    0.5 * s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_measures() {
        let pts = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        let lp = [0, 1, 2, 3];
        assert!((closed_length(&pts, &lp) - 4.0).abs() < 1e-12);
        assert!((vector_area(&pts, &lp) - 1.0).abs() < 1e-12);
        let pos: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], p[1]]).collect();
        assert!((signed_area_2d(&pos, &lp) - 1.0).abs() < 1e-12);
        assert!((signed_area_2d(&pos, &[3, 2, 1, 0]) + 1.0).abs() < 1e-12);
    }
}
