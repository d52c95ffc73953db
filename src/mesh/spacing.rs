//! Local sampling spacing `h(v)` (SPEC "Hole detection" step 2): the k-th shortest
//! length, in the 2D domain, among the Delaunay edges incident to `v`. It comes
//! from the triangulation itself in O(edges).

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

/// 2D Euclidean length.
pub fn length_2d(a: [f64; 2], b: [f64; 2]) -> f64 {
    // Not `hypot`: its overflow care costs several times a square root, and
    // domain coordinates are far from overflow.
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

fn insert_sorted(slots: &mut [f64], value: f64) {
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
    fn insert_keeps_the_k_smallest() {
        let mut s = [f64::INFINITY; 3];
        for v in [5.0, 1.0, 4.0, 2.0, 3.0] {
            insert_sorted(&mut s, v);
        }
        assert_eq!(s, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn median_ignores_non_finite() {
        assert_eq!(median(&[3.0, f64::INFINITY, 1.0, 2.0]), 2.0);
        assert!(median(&[]).is_nan());
    }
}
