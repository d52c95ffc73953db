//! One canonical Delaunay triangulation of points on the integer lattice.
//!
//! A pixel grid is the most degenerate input Delaunay has: the four corners of
//! every pixel cell are cocircular, so a Delaunay triangulation of a depth map is
//! far from unique, and which diagonal spade picks in each cell depends on its
//! insertion order. The choice matters where the long-edge rule cuts through a
//! cell (a depth jump along a cell diagonal).
//!
//! This module removes the freedom, so that the spade path and the grid fast path
//! ([`super::grid`]) give the same triangles:
//!
//! * [`break_ties`] flips every edge whose two triangles form a cocircular
//!   quadrilateral until each quadrilateral is split as the *perturbed* lifting
//!   `x^2 + y^2 + e*x*y + e^2*x^2` (infinitesimal `e`) asks. The perturbed
//!   in-circle test (exact, in integers) is decided by `x^2 + y^2` first, then
//!   `x*y`, then `x^2`; no four points of which no three are collinear tie on all
//!   three, so the result is the unique regular triangulation of the perturbed
//!   lifting, whatever the starting Delaunay triangulation. Flips stay inside
//!   cocircular sets, so the triangulation stays Delaunay. On a full grid the
//!   result splits every cell along its `(u+1, v)`-`(u, v+1)` diagonal.
//! * [`sort_canonical`] numbers the triangles in one canonical order (rotated so
//!   that the smallest point index comes first, sorted by their first two
//!   points), so that everything downstream, down to the order of the holes in the
//!   report, is the same. The grid path gets the same numbering from
//!   [`sort_canonical_grid`], which sorts only the irregular region's triangles
//!   and merges them with the full cells', already in order.

use super::{NONE, TriMesh};

/// A lattice position (the pixel projection's positions are integers).
type Lattice = [i64; 2];

/// Whether every projected position is an integer of moderate size (NaN marks
/// a point that was not projected and is in no triangle), so that
/// [`lattice_point`] is exact.
fn on_lattice(mesh: &TriMesh) -> bool {
    const LIMIT: f64 = (1u64 << 40) as f64;
    mesh.positions.iter().all(|&[x, y]| {
        (x.is_nan() && y.is_nan())
            || (x.fract() == 0.0 && y.fract() == 0.0 && x.abs() <= LIMIT && y.abs() <= LIMIT)
    })
}

/// The lattice position of point `i` (after [`on_lattice`]).
fn lattice_point(mesh: &TriMesh, i: u32) -> Lattice {
    let [x, y] = mesh.positions[i as usize];
    [x as i64, y as i64]
}

/// The in-circle determinant of `d` against the counter-clockwise triangle
/// `(a, b, c)` for the lifting `lift` of the coordinates relative to `d`:
/// positive when `d` is inside.
fn lifted_det(
    a: Lattice,
    b: Lattice,
    c: Lattice,
    d: Lattice,
    lift: fn(i128, i128) -> i128,
) -> i128 {
    let row = |p: Lattice| {
        let (x, y) = ((p[0] - d[0]) as i128, (p[1] - d[1]) as i128);
        [x, y, lift(x, y)]
    };
    let [r, s, t] = [row(a), row(b), row(c)];
    r[0] * (s[1] * t[2] - s[2] * t[1]) - r[1] * (s[0] * t[2] - s[2] * t[0])
        + r[2] * (s[0] * t[1] - s[1] * t[0])
}

/// Whether the edge between `(a, b, c)` (counter-clockwise) and the triangle on
/// its other side, with apex `d`, must be flipped: `d` lies inside the circle of
/// `(a, b, c)` under the perturbed lifting.
fn must_flip(a: Lattice, b: Lattice, c: Lattice, d: Lattice) -> bool {
    let circle = lifted_det(a, b, c, d, |x, y| x * x + y * y);
    if circle != 0 {
        return circle > 0;
    }
    let first = lifted_det(a, b, c, d, |x, y| x * y);
    if first != 0 {
        return first > 0;
    }
    lifted_det(a, b, c, d, |x, _| x * x) > 0
}

/// Makes the triangulation canonical (see the module docs) by flipping, starting
/// from the edges of the triangles `seeds` (every edge a flip could concern must
/// be reachable: pass all triangles, or every triangle not known to be canonical).
///
/// Returns `false`, leaving `mesh` untouched, when its positions are not on the
/// integer lattice (the test would not be exact); range meshes are never touched.
pub fn break_ties(mesh: &mut TriMesh, seeds: impl IntoIterator<Item = u32>) -> bool {
    if mesh.from_mesh {
        return false;
    }
    if !on_lattice(mesh) {
        return false;
    }
    flip_to_canonical(mesh, seeds);
    true
}

/// [`break_ties`] without its checks, for a Delaunay triangulation whose
/// positions are known to be on the integer lattice (the grid path's pixels).
pub(super) fn flip_to_canonical(mesh: &mut TriMesh, seeds: impl IntoIterator<Item = u32>) {
    let mut stack: Vec<(u32, u8)> = Vec::new();
    for t in seeds {
        stack.extend((0..3).map(|e| (t, e)));
    }
    while let Some((t, e)) = stack.pop() {
        let (t, e) = (t as usize, e as usize);
        let u = mesh.neighbors[t][e];
        if u == NONE {
            continue;
        }
        let tri = mesh.triangles[t];
        let (a, b, c) = (tri[e], tri[(e + 1) % 3], tri[(e + 2) % 3]);
        let u = u as usize;
        let Some(j) = mesh.edge_index(u as u32, b, a) else {
            continue;
        };
        let d = mesh.triangles[u][(j + 2) % 3];
        let p = |i: u32| lattice_point(mesh, i);
        if !must_flip(p(a), p(b), p(c), p(d)) {
            continue;
        }
        // Quadrilateral a, d, b, c (counter-clockwise); new diagonal d-c:
        // t = (a, d, c), u = (d, b, c).
        let n_bc = mesh.neighbors[t][(e + 1) % 3];
        let n_ca = mesh.neighbors[t][(e + 2) % 3];
        let n_ad = mesh.neighbors[u][(j + 1) % 3];
        let n_db = mesh.neighbors[u][(j + 2) % 3];
        mesh.triangles[t] = [a, d, c];
        mesh.neighbors[t] = [n_ad, u as u32, n_ca];
        mesh.triangles[u] = [d, b, c];
        mesh.neighbors[u] = [n_db, n_bc, t as u32];
        relink(mesh, n_ad, u as u32, t as u32);
        relink(mesh, n_bc, t as u32, u as u32);
        stack.extend([(t as u32, 0), (t as u32, 2), (u as u32, 0), (u as u32, 1)]);
    }
}

/// In triangle `n`, makes the link that pointed to `old` point to `new`.
fn relink(mesh: &mut TriMesh, n: u32, old: u32, new: u32) {
    if n == NONE {
        return;
    }
    for slot in &mut mesh.neighbors[n as usize] {
        if *slot == old {
            *slot = new;
            return;
        }
    }
}

/// Rotates triangle `t` so that its smallest point index comes first
/// (orientation and adjacency kept).
pub(super) fn rotate_min_first(mesh: &mut TriMesh, t: usize) {
    let tri = mesh.triangles[t];
    let r = (0..3).min_by_key(|&i| tri[i]).unwrap_or(0);
    if r != 0 {
        mesh.triangles[t] = [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]];
        let nb = mesh.neighbors[t];
        mesh.neighbors[t] = [nb[r], nb[(r + 1) % 3], nb[(r + 2) % 3]];
    }
}

/// The canonical sort key of a rotated triangle: first point, then second.
pub(super) fn key(tri: &[u32; 3]) -> u64 {
    (u64::from(tri[0]) << 32) | u64::from(tri[1])
}

/// Renumbers the triangles canonically: each rotated so that its smallest point
/// index comes first (orientation kept), then sorted by first and second point.
/// A directed edge belongs to at most one triangle, so the order is total.
pub fn sort_canonical(mesh: &mut TriMesh) {
    let n = mesh.triangles.len();
    for t in 0..n {
        rotate_min_first(mesh, t);
    }
    // Counting sort by the first point, then the few triangles of each point by
    // their second.
    let points = mesh.positions.len();
    let mut start = vec![0u32; points + 1];
    for tri in &mesh.triangles {
        start[tri[0] as usize + 1] += 1;
    }
    for i in 0..points {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let slot = &mut fill[tri[0] as usize];
        order[*slot as usize] = t as u32;
        *slot += 1;
    }
    for i in 0..points {
        let bucket = &mut order[start[i] as usize..start[i + 1] as usize];
        if bucket.len() > 1 {
            bucket.sort_unstable_by_key(|&t| mesh.triangles[t as usize][1]);
        }
    }
    renumber(mesh, &order);
}

/// [`sort_canonical`] for the grid fast path's triangulation, the same
/// numbering without its global sort: triangles `..full_end` are the full
/// cells' pairs `(p00, p10, p01)`, `(p10, p11, p01)` in cell order, which on a
/// grid whose point indices grow row by row are already rotated and, taken
/// every other one, already in canonical order. So only the triangles of the
/// irregular region (`full_end..`, a few percent) are sorted, and the three
/// runs merged. The merged keys must come out strictly increasing (then the
/// order is the canonical one, whatever the runs were); if they do not, or a
/// full cell's triangle is not rotated (points numbered otherwise), this falls
/// back to [`sort_canonical`].
pub fn sort_canonical_grid(mesh: &mut TriMesh, full_end: usize) {
    let n = mesh.triangles.len();
    let full_end = full_end.min(n) & !1;
    let rotated = mesh.triangles[..full_end]
        .iter()
        .all(|t| t[0] < t[1] && t[0] < t[2]);
    if !rotated {
        sort_canonical(mesh);
        return;
    }
    for t in full_end..n {
        rotate_min_first(mesh, t);
    }
    let tris = &mesh.triangles;
    let mut irregular: Vec<u32> = (full_end as u32..n as u32).collect();
    irregular.sort_unstable_by_key(|&t| key(&tris[t as usize]));
    // Three-way merge of the full cells' first triangles (even), their second
    // triangles (odd) and the sorted irregular ones; an exhausted run's key is
    // u64::MAX, which no triangle has (its two first points differ).
    let key_at = |t: usize, end: usize| if t < end { key(&tris[t]) } else { u64::MAX };
    let (mut a, mut b, mut r) = (0usize, 1usize, 0usize);
    let (mut ka, mut kb) = (key_at(a, full_end), key_at(b, full_end));
    let irregular_key = |r: usize| {
        irregular
            .get(r)
            .map_or(u64::MAX, |&t| key(&tris[t as usize]))
    };
    let mut kr = irregular_key(r);
    let mut order = Vec::with_capacity(n);
    let mut last = 0u64;
    let mut increasing = true;
    for _ in 0..n {
        let k = if ka < kb && ka < kr {
            order.push(a as u32);
            a += 2;
            std::mem::replace(&mut ka, key_at(a, full_end))
        } else if kb < kr {
            order.push(b as u32);
            b += 2;
            std::mem::replace(&mut kb, key_at(b, full_end))
        } else {
            order.push(irregular[r]);
            r += 1;
            std::mem::replace(&mut kr, irregular_key(r))
        };
        increasing &= k > last;
        last = k;
    }
    if !increasing {
        sort_canonical(mesh);
        return;
    }
    renumber(mesh, &order);
}

/// Puts the triangles in the order `order` (old indices, new order), with the
/// adjacency renumbered.
fn renumber(mesh: &mut TriMesh, order: &[u32]) {
    let n = order.len();
    let mut new_index = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        new_index[old as usize] = new as u32;
    }
    let map = |u: u32| {
        if u == NONE {
            NONE
        } else {
            new_index[u as usize]
        }
    };
    let triangles = order.iter().map(|&t| mesh.triangles[t as usize]).collect();
    let neighbors = order
        .iter()
        .map(|&t| mesh.neighbors[t as usize].map(map))
        .collect();
    mesh.triangles = triangles;
    mesh.neighbors = neighbors;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::Projection;

    fn square_mesh(diagonal_main: bool) -> TriMesh {
        // Points 0 (0,0), 1 (1,0), 2 (1,1), 3 (0,1).
        let (triangles, neighbors) = if diagonal_main {
            // Diagonal 0-2.
            (
                vec![[0, 1, 2], [0, 2, 3]],
                vec![[NONE, NONE, 1], [0, NONE, NONE]],
            )
        } else {
            (
                vec![[0, 1, 3], [1, 2, 3]],
                vec![[NONE, 1, NONE], [NONE, NONE, 0]],
            )
        };
        TriMesh {
            projection: Projection::Pixel,
            positions: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            triangles,
            neighbors,
            duplicates: 0,
            unprojectable: 0,
            from_mesh: false,
            nonmanifold_edges: 0,
        }
    }

    #[test]
    fn a_cell_is_split_along_the_anti_diagonal_from_either_start() {
        for main in [true, false] {
            let mut m = square_mesh(main);
            assert!(break_ties(&mut m, 0..2));
            sort_canonical(&mut m);
            m.sanity_check().unwrap();
            assert_eq!(m.triangles, vec![[0, 1, 3], [1, 2, 3]], "start {main}");
        }
    }

    #[test]
    fn the_perturbed_test_decides_every_cocircular_quad_one_way() {
        // The diamond around a missing pixel: (1,0) (2,1) (1,2) (0,1).
        let q = [[1, 0], [2, 1], [1, 2], [0, 1]];
        // Diagonal q1-q3 (apexes q0, q2) against diagonal q0-q2 (apexes q1, q3).
        let one = must_flip(q[1], q[3], q[0], q[2]);
        let other = must_flip(q[2], q[0], q[1], q[3]);
        assert_ne!(one, other, "exactly one diagonal must be kept");
        // A unit cell: the (1,0)-(0,1) diagonal stays.
        assert!(!must_flip([1, 0], [0, 1], [0, 0], [1, 1]));
        assert!(must_flip([0, 0], [1, 1], [0, 1], [1, 0]));
    }

    #[test]
    fn off_lattice_positions_are_left_alone() {
        let mut m = square_mesh(true);
        m.positions[2] = [1.5, 1.0];
        let before = m.triangles.clone();
        assert!(!break_ties(&mut m, 0..2));
        assert_eq!(m.triangles, before);
    }
}
