//! Small helpers on 3-vectors ([`P3`]), shared by every module that does geometry.

use crate::view::P3;

/// `a - b`.
pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Dot product.
pub fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub fn cross(a: P3, b: P3) -> P3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean length.
pub fn norm(a: P3) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to unit length; `None` for a zero or non-finite vector.
///
/// ```
/// assert_eq!(lacuna::geom::normalize([0.0, 3.0, 4.0]), Some([0.0, 0.6, 0.8]));
/// assert_eq!(lacuna::geom::normalize([0.0; 3]), None);
/// ```
pub fn normalize(a: P3) -> Option<P3> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Squared distance between two points.
pub fn dist_sq(a: P3, b: P3) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}

/// Distance between two points.
pub fn dist(a: P3, b: P3) -> f64 {
    dist_sq(a, b).sqrt()
}
