//! Loop tracing on the triangulation's half-edges (SPEC "Hole detection" step 5).
//!
//! A boundary half-edge of a triangle set `S` is an edge `(t, e)` with `t` in `S`
//! and the triangle across it not in `S` (or none). Walking such edges with `S` on
//! the left, the next edge after `a -> b` is found by rotating around `b` through
//! the triangles of `S` until the edge leaving `b` has no `S` triangle across it.
//! Rotating through `S`'s own triangles keeps loops from crossing at pinch
//! vertices (two loops touching at one vertex): each loop stays on its own side.

use crate::mesh::{NONE, TriMesh};

/// Index of half-edge `(t, e)` in a per-half-edge table.
pub fn half_edge(t: u32, e: usize) -> usize {
    3 * t as usize + e
}

/// Why a loop could not be traced (only on a corrupt mesh).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TraceError {
    /// The half-edge where tracing started.
    pub start: (u32, usize),
}

/// Traces the loop through boundary half-edge `start` of the set `inside`.
/// Returns the loop's vertices (start vertex of each half-edge, in order) and
/// marks its half-edges in `visited`.
pub fn trace_loop(
    mesh: &TriMesh,
    inside: &dyn Fn(u32) -> bool,
    start: (u32, usize),
    visited: &mut [bool],
) -> Result<Vec<u32>, TraceError> {
    let err = TraceError { start };
    let mut out = Vec::new();
    let (mut t, mut e) = start;
    // Each boundary half-edge is visited once; rotations are bounded by the
    // number of half-edges, so a corrupt mesh cannot make this loop forever.
    let budget = 3 * mesh.triangles.len() + 3;
    let mut steps = 0usize;
    loop {
        visited[half_edge(t, e)] = true;
        out.push(mesh.triangles[t as usize][e]);
        // Rotate around b = end of (t, e) through `inside` triangles.
        let b = mesh.triangles[t as usize][(e + 1) % 3];
        let (mut tt, mut ee) = (t, (e + 1) % 3);
        loop {
            steps += 1;
            if steps > budget {
                return Err(err);
            }
            let n = mesh.neighbors[tt as usize][ee];
            if n == NONE || !inside(n) {
                break;
            }
            let c = mesh.triangles[tt as usize][(ee + 1) % 3];
            let j = mesh.edge_index(n, c, b).ok_or(err.clone())?;
            tt = n;
            ee = (j + 1) % 3;
        }
        if (tt, ee) == start {
            return Ok(out);
        }
        if visited[half_edge(tt, ee)] {
            return Err(err);
        }
        t = tt;
        e = ee;
    }
}

/// Whether `(t, e)` is a boundary half-edge of the set `inside`.
pub fn is_boundary(mesh: &TriMesh, inside: &dyn Fn(u32) -> bool, t: u32, e: usize) -> bool {
    let n = mesh.neighbors[t as usize][e];
    inside(t) && (n == NONE || !inside(n))
}
