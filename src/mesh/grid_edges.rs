//! The long-edge rule's local spacing `h(v)` on organized views in the pixel
//! projection, from the pixel grid instead of a pass over every triangle edge.
//!
//! `h(v)` is the `k`-th shortest Delaunay edge incident to `v`
//! ([`super::spacing::local_spacing`]). On the pixel lattice the shortest
//! possible edge has length 1, and the unit edge between two valid 4-neighbour
//! pixels is in *every* Delaunay triangulation of the valid pixels: its
//! diametral circle (radius 1/2) holds no other lattice point, so it is a
//! Gabriel edge. A pixel with at least `k` valid 4-neighbours therefore has
//! `h = 1` exactly, whatever the rest of the mesh. Only the other pixels (the
//! rims of holes and of the view, a few percent) need their incident edges,
//! gathered in one pass over the triangles that looks at nothing else. The
//! result is the same vector, value for value, as `local_spacing`'s
//! (`tests::the_grid_spacing_is_local_spacing`).

use super::spacing::{MAX_K, length_2d};
use super::{NONE, TriMesh};
use crate::view::{Projection, RangeView};

/// `h(v)` of every point of an organized view triangulated in the pixel
/// projection, equal to [`super::spacing::local_spacing`]`(mesh, k)`; `None`
/// when the view or mesh is not that (no grid, another projection, a range
/// mesh, positions that are not the pixels).
///
/// ```
/// use lacuna::mesh::{grid_edges::grid_spacing, spacing::local_spacing, triangulate};
/// use lacuna::view::{InputKind, ViewBuilder};
/// let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], 6, 5);
/// for v in 0..5 {
///     for u in 0..6 {
///         if (u, v) != (2, 2) {
///             b.push_pixel([u as f64, v as f64, 1.0], u, v);
///         }
///     }
/// }
/// let view = b.finish().unwrap();
/// let mesh = triangulate(&view, &Default::default()).unwrap();
/// assert_eq!(grid_spacing(&view, &mesh, 2).unwrap(), local_spacing(&mesh, 2));
/// ```
pub fn grid_spacing(view: &RangeView, mesh: &TriMesh, k: usize) -> Option<Vec<f64>> {
    let grid = view.grid.as_ref()?;
    if mesh.from_mesh
        || mesh.projection != Projection::Pixel
        || grid.pixels.len() != mesh.positions.len()
    {
        return None;
    }
    let k = k.clamp(1, MAX_K);
    let (w, h) = (grid.width as usize, grid.height as usize);
    let mut at = vec![NONE; w.checked_mul(h)?];
    for (i, (&[u, v], &[x, y])) in grid.pixels.iter().zip(&mesh.positions).enumerate() {
        let (u, v) = (u as usize, v as usize);
        if u >= w || v >= h || at[v * w + u] != NONE || [x, y] != [u as f64, v as f64] {
            return None;
        }
        at[v * w + u] = i as u32;
    }
    // Pixels with fewer than k valid 4-neighbours: their h needs the mesh.
    // Counted row by row: each valid pixel adds one to its valid neighbours.
    let mut around = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            if at[y * w + x] == NONE {
                continue;
            }
            if x > 0 {
                around[y * w + x - 1] += 1;
            }
            if x + 1 < w {
                around[y * w + x + 1] += 1;
            }
            if y > 0 {
                around[(y - 1) * w + x] += 1;
            }
            if y + 1 < h {
                around[(y + 1) * w + x] += 1;
            }
        }
    }
    let rim: Vec<bool> = grid
        .pixels
        .iter()
        .map(|&[u, v]| usize::from(around[v as usize * w + u as usize]) < k)
        .collect();
    let any_rim = rim.contains(&true);
    drop((at, around));
    let mut spacing = vec![1.0; grid.pixels.len()];
    if !any_rim {
        return Some(spacing);
    }
    // The k shortest incident edges of the rim pixels and how many there are,
    // over the edges `local_spacing` visits (each once).
    let mut best: Vec<[f64; MAX_K]> = Vec::new();
    let mut seen: Vec<u8> = Vec::new();
    let mut slot = vec![u32::MAX; grid.pixels.len()];
    for (i, _) in rim.iter().enumerate().filter(|(_, r)| **r) {
        slot[i] = best.len() as u32;
        best.push([f64::INFINITY; MAX_K]);
        seen.push(0);
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if !(rim[tri[0] as usize] | rim[tri[1] as usize] | rim[tri[2] as usize]) {
            continue;
        }
        for e in 0..3 {
            let (a, b) = (tri[e] as usize, tri[(e + 1) % 3] as usize);
            if !(rim[a] || rim[b]) {
                continue;
            }
            let u = mesh.neighbors[t][e];
            if u != NONE && (u as usize) < t {
                continue;
            }
            let len = length_2d(mesh.positions[a], mesh.positions[b]);
            for v in [a, b] {
                if rim[v] {
                    let s = slot[v] as usize;
                    super::spacing::insert_sorted(&mut best[s][..k], len);
                    seen[s] = seen[s].saturating_add(1);
                }
            }
        }
    }
    for (i, _) in rim.iter().enumerate().filter(|(_, r)| **r) {
        let s = slot[i] as usize;
        spacing[i] = match seen[s] as usize {
            0 => f64::INFINITY,
            n if n < k => best[s][n - 1],
            _ => best[s][k - 1],
        };
    }
    Some(spacing)
}

/// The median of the finite values of `h` as [`super::spacing::median`]
/// computes it (the upper middle of the sorted finite values, NaN for none),
/// in one counting pass when more than half of them are the lattice's unit
/// spacing (nothing on a lattice is shorter than 1).
pub fn grid_median(h: &[f64]) -> f64 {
    let (mut finite, mut ones, mut below) = (0usize, 0usize, 0usize);
    for &x in h {
        finite += usize::from(x.is_finite());
        ones += usize::from(x == 1.0);
        below += usize::from(x < 1.0);
    }
    if below == 0 && ones > finite / 2 {
        1.0
    } else {
        super::spacing::median(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::spacing::{local_spacing, median};
    use crate::mesh::{Params, triangulate};
    use crate::synth::fixtures::Rng;
    use crate::view::{InputKind, ViewBuilder};

    #[test]
    fn the_grid_spacing_is_local_spacing() {
        for seed in 0..40u64 {
            let mut rng = Rng::new(seed);
            let (w, h) = (30u32, 20u32);
            let density = 0.05 + 0.1 * (seed % 6) as f64;
            let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], w, h);
            for v in 0..h {
                for u in 0..w {
                    let gap = (u as f64 - 12.0).hypot(v as f64 - 9.0) < 4.0 && seed % 2 == 0;
                    if !gap && rng.next_f64() > density {
                        b.push_pixel([u as f64, v as f64, 1.0 + 0.01 * u as f64], u, v);
                    }
                }
            }
            let view = b.finish().unwrap();
            let mesh = triangulate(&view, &Params::default()).unwrap();
            for k in 1..=MAX_K + 1 {
                let ours = grid_spacing(&view, &mesh, k).unwrap();
                let reference = local_spacing(&mesh, k);
                assert_eq!(ours, reference, "seed {seed} k {k}");
                let (m, r) = (grid_median(&ours), median(&reference));
                assert!(m == r || (m.is_nan() && r.is_nan()), "seed {seed} k {k}");
            }
        }
    }

    #[test]
    fn the_median_counts_unit_spacings() {
        assert_eq!(grid_median(&[1.0, 1.0, 2.0, f64::INFINITY]), 1.0);
        assert_eq!(grid_median(&[1.0, 2.0, 3.0]), median(&[1.0, 2.0, 3.0]));
        assert_eq!(
            grid_median(&[0.5, 1.0, 1.0, 1.0]),
            median(&[0.5, 1.0, 1.0, 1.0])
        );
        assert!(grid_median(&[f64::INFINITY]).is_nan());
    }
}
