//! Small helpers on 3-vectors ([`P3`]), shared by every module that does geometry,
//! the [`median`] of a sample, and [`Boxes`], the regions a restricted spatial index is exact in.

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

/// The median of `v`, which it sorts (`f64::total_cmp`): the middle value, or
/// the mean of the two middle ones; `None` when `v` is empty.
///
/// ```
/// use lacuna::geom::median;
/// assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
/// assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
/// assert_eq!(median(&mut []), None);
/// ```
pub fn median(v: &mut [f64]) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    median_sorted(v)
}

/// [`median`] of a slice already in ascending order.
pub fn median_sorted(v: &[f64]) -> Option<f64> {
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some((v[n / 2 - 1] + v[n / 2]) / 2.0),
    }
}

/// Axis-aligned boxes that bound where an index restricted to the points inside
/// them answers exactly (see [`Boxes::margin`]).
#[derive(Debug, Clone, Default)]
pub struct Boxes<const D: usize> {
    /// `(low, high)` corners, inclusive.
    pub boxes: Vec<([f64; D], [f64; D])>,
}

impl<const D: usize> Boxes<D> {
    /// The bounding box of `points` grown by `grow` on every side (nothing for
    /// no point or a non-finite `grow`).
    pub fn push_around(&mut self, points: impl IntoIterator<Item = [f64; D]>, grow: f64) {
        let (mut lo, mut hi) = ([f64::INFINITY; D], [f64::NEG_INFINITY; D]);
        for p in points {
            for d in 0..D {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        if grow.is_finite() && (0..D).all(|d| lo[d] <= hi[d]) {
            self.boxes
                .push((lo.map(|v| v - grow.max(0.0)), hi.map(|v| v + grow.max(0.0))));
        }
    }

    /// Whether `p` lies in some box.
    pub fn contains(&self, p: &[f64; D]) -> bool {
        self.boxes
            .iter()
            .any(|(lo, hi)| (0..D).all(|d| p[d] >= lo[d] && p[d] <= hi[d]))
    }

    /// The largest distance from `p` to the outside of a box that contains it
    /// (`-1` when none does). Every point outside all boxes is *farther* than this
    /// from `p`: it lies outside that closed box.
    pub fn margin(&self, p: &[f64; D]) -> f64 {
        let mut best = -1.0f64;
        for (lo, hi) in &self.boxes {
            let m = (0..D)
                .map(|d| (p[d] - lo[d]).min(hi[d] - p[d]))
                .fold(f64::INFINITY, f64::min);
            if m >= 0.0 {
                best = best.max(m);
            }
        }
        best
    }
}
