//! The exact grid fast path for organized views (`--mesher grid`, the default
//! for EXR and range_grid PLY in the pixel projection).
//!
//! Delaunay of a pixel grid with missing pixels has a structure that makes most
//! of spade's work unnecessary:
//!
//! * a **full cell** (all four corner pixels valid) is a face of the Delaunay
//!   subdivision: its corners are cocircular and no other lattice point lies in
//!   or on that circle. Every Delaunay triangulation splits it into two
//!   triangles, which this path writes down directly;
//! * the rest of the domain, the **irregular region** (cells with a missing
//!   corner), is triangulated by Delaunay edges between the *irregular pixels*:
//!   valid pixels that are a corner of at least one cell that is not full (a
//!   triangle of the region touches each of its vertices inside such a cell).
//!   A triangle of the region has a circle empty of all pixels, so it is also a
//!   Delaunay triangle of the irregular pixels alone, and the Delaunay
//!   subdivision of the irregular pixels, restricted to the region, is the whole
//!   view's. So spade triangulates only the irregular pixels (the rims of holes
//!   and of the view, typically a few percent of the points), and keeps the
//!   triangles whose centroid lies in a cell that is not full.
//!
//! The two parts are stitched along unit cell sides. Ties (cocircular points,
//! everywhere on a grid) are then broken by [`super::canonical`] in both this
//! path and the spade path, and the triangles numbered canonically, so the two
//! give the same [`super::TriMesh`] triangle for triangle; `tests/mesher.rs`
//! compares them on benchmark scenes. When the points are numbered row by row
//! (every reader numbers them so), the triangulation path writes the canonical
//! order directly in one pass over the pixels, with the ties of the irregular
//! region broken before it is stitched to the full cells, instead of
//! [`grid_triangles`] followed by the tie-breaking and numbering passes over
//! the whole mesh (the same mesh, `tests::the_direct_canonical_order_equals_the_general_route`).

use spade::{DelaunayTriangulation, Point2, Triangulation};

use super::NONE;
use crate::view::Grid;

/// Triangles and adjacency of a grid view, before tie-breaking.
#[derive(Debug, Clone)]
pub struct GridTriangles {
    /// Triangles as point indices, counter-clockwise in `(u, v)`.
    pub triangles: Vec<[u32; 3]>,
    /// Triangle across each edge, or [`NONE`].
    pub neighbors: Vec<[u32; 3]>,
    /// First triangle of the irregular region (all before it are full cells').
    pub irregular_start: u32,
}

impl GridTriangles {
    /// The triangles as a pixel-projection mesh over `positions` (the view's
    /// projected points), before tie-breaking.
    pub(crate) fn into_mesh(self, positions: Vec<[f64; 2]>) -> super::TriMesh {
        super::TriMesh {
            projection: crate::view::Projection::Pixel,
            positions,
            triangles: self.triangles,
            neighbors: self.neighbors,
            duplicates: 0,
            unprojectable: 0,
            from_mesh: false,
            nonmanifold_edges: 0,
        }
    }
}

/// A spade vertex: pixel position and point index.
#[derive(Debug, Clone, Copy)]
struct Pixel {
    position: Point2<f64>,
    index: u32,
    u: u32,
    v: u32,
}

impl spade::HasPosition for Pixel {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Triangulates an organized view from its pixel grid. `None` when the grid
/// does not suit the fast path (fewer than 2 rows or columns, two points on one
/// pixel, a pixel outside the grid, or spade refusing the irregular pixels): the
/// caller then uses spade on all points.
///
/// ```
/// use lacuna::view::Grid;
/// // A 3 x 3 grid without its centre pixel: 8 rim points.
/// let pixels: Vec<[u32; 2]> = (0..9).filter(|&i| i != 4).map(|i| [i % 3, i / 3]).collect();
/// let t = lacuna::mesh::grid::grid_triangles(&Grid { width: 3, height: 3, pixels }).unwrap();
/// assert_eq!(t.irregular_start, 0); // no cell is full
/// assert_eq!(t.triangles.len(), 6); // 8 points on a convex hull of 4 corners
/// ```
pub fn grid_triangles(grid: &Grid) -> Option<GridTriangles> {
    let (w, h) = (grid.width as usize, grid.height as usize);
    if w < 2 || h < 2 {
        return None;
    }
    let mut at = vec![NONE; w.checked_mul(h)?];
    for (i, &[u, v]) in grid.pixels.iter().enumerate() {
        let (u, v) = (u as usize, v as usize);
        if u >= w || v >= h {
            return None;
        }
        let slot = &mut at[v * w + u];
        if *slot != NONE {
            return None;
        }
        *slot = i as u32;
    }
    let (cw, ch) = (w - 1, h - 1);
    // Full cells: triangle A = (p00, p10, p01), B = A + 1 = (p10, p11, p01).
    let mut cell_tri = vec![NONE; cw * ch];
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(2 * grid.pixels.len());
    for y in 0..ch {
        let (row, next) = (&at[y * w..(y + 1) * w], &at[(y + 1) * w..(y + 2) * w]);
        for x in 0..cw {
            let (p00, p10, p01, p11) = (row[x], row[x + 1], next[x], next[x + 1]);
            if p00 != NONE && p10 != NONE && p01 != NONE && p11 != NONE {
                cell_tri[y * cw + x] = triangles.len() as u32;
                triangles.push([p00, p10, p01]);
                triangles.push([p10, p11, p01]);
            }
        }
    }
    let cell = |x: usize, y: usize| cell_tri[y * cw + x];
    let mut neighbors: Vec<[u32; 3]> = Vec::with_capacity(triangles.capacity());
    for y in 0..ch {
        for x in 0..cw {
            let a = cell(x, y);
            if a == NONE {
                continue;
            }
            let b_of = |t: u32| if t == NONE { NONE } else { t + 1 };
            let below = if y > 0 { b_of(cell(x, y - 1)) } else { NONE };
            let left = if x > 0 { b_of(cell(x - 1, y)) } else { NONE };
            let right = if x + 1 < cw { cell(x + 1, y) } else { NONE };
            let above = if y + 1 < ch { cell(x, y + 1) } else { NONE };
            neighbors.push([below, a + 1, left]);
            neighbors.push([right, above, a]);
        }
    }
    let irregular_start = triangles.len() as u32;

    // Irregular pixels: valid corners of a cell that is not full.
    let not_full = |x: usize, y: usize| cell(x, y) == NONE;
    let mut irregular: Vec<Pixel> = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = at[y * w + x];
            if i == NONE {
                continue;
            }
            let (x0, x1, y0, y1) = (
                x.saturating_sub(1),
                x.min(cw - 1),
                y.saturating_sub(1),
                y.min(ch - 1),
            );
            let touches = (y0..=y1).any(|cy| (x0..=x1).any(|cx| not_full(cx, cy)));
            if touches {
                irregular.push(Pixel {
                    position: Point2::new(x as f64, y as f64),
                    index: i,
                    u: x as u32,
                    v: y as u32,
                });
            }
        }
    }
    if irregular.len() >= 3 {
        let dt = DelaunayTriangulation::<Pixel>::bulk_load(irregular).ok()?;
        // spade face index (1..=n) -> our triangle, NONE when it lies in full cells.
        let mut ours = vec![NONE; dt.num_inner_faces() + 1];
        for face in dt.inner_faces() {
            let vs = face.adjacent_edges().map(|e| *e.from().data());
            let cu = (vs[0].u + vs[1].u + vs[2].u) as usize / 3;
            let cv = (vs[0].v + vs[1].v + vs[2].v) as usize / 3;
            if cu < cw && cv < ch && not_full(cu, cv) {
                ours[face.fix().index()] = triangles.len() as u32;
                triangles.push(vs.map(|p| p.index));
                neighbors.push([NONE; 3]);
            }
        }
        for face in dt.inner_faces() {
            let t = ours[face.fix().index()];
            if t == NONE {
                continue;
            }
            for (e, edge) in face.adjacent_edges().iter().enumerate() {
                let (a, b) = (*edge.from().data(), *edge.to().data());
                let across = match edge.rev().face().as_inner() {
                    Some(g) if ours[g.fix().index()] != NONE => ours[g.fix().index()],
                    // Across lies a full cell, so this edge is one of its sides.
                    Some(_) => link(&a, &b, t, &mut neighbors, cw, ch, &cell_tri)?,
                    // The irregular pixels' hull: a full cell or the view's hull.
                    None => link(&a, &b, t, &mut neighbors, cw, ch, &cell_tri).unwrap_or(NONE),
                };
                neighbors[t as usize][e] = across;
            }
        }
    }
    Some(GridTriangles {
        triangles,
        neighbors,
        irregular_start,
    })
}

/// The grid fast path's triangulation already tie-broken ([`super::canonical`])
/// and numbered canonically, written in that order directly, for a grid whose
/// points are numbered row by row (`pixels` strictly increasing in `(v, u)`:
/// what every reader gives) with `positions` its pixels. `Err` hands the
/// positions back when that does not hold, or the grid does not suit the fast
/// path: the caller then takes the general route ([`grid_triangles`], then
/// tie-breaking and sorting), which gives the same mesh or falls back to spade.
///
/// With that numbering a full cell's triangles `(p00, p10, p01)` and
/// `(p10, p11, p01)` are already rotated (smallest index first), and the
/// triangles whose first point is pixel `i` are the lower triangle of the cell
/// right of `i` (second point `i + 1`, the smallest possible), the upper one of
/// the cell left of it and irregular ones; so one pass over the pixels emits
/// every triangle at its canonical place. Tie-breaking flips only edges between
/// two irregular triangles (a full cell's circle holds no pixel but its four
/// corners, so no quadrilateral across a cell side is cocircular), so it runs on
/// the irregular triangles alone, before they are linked to the full cells.
pub(crate) fn canonical_grid_mesh(
    grid: &Grid,
    positions: Vec<[f64; 2]>,
) -> Result<super::TriMesh, Vec<[f64; 2]>> {
    let (w, h) = (grid.width as usize, grid.height as usize);
    let Some(size) = w.checked_mul(h) else {
        return Err(positions);
    };
    if w < 2 || h < 2 || positions.len() != grid.pixels.len() {
        return Err(positions);
    }
    // Row-major numbering (no pixel twice, none outside).
    let mut at = vec![NONE; size];
    let mut next_slot = 0usize;
    for (i, &[u, v]) in grid.pixels.iter().enumerate() {
        let (u, v) = (u as usize, v as usize);
        let slot = v * w + u;
        if u >= w || v >= h || slot < next_slot {
            return Err(positions);
        }
        at[slot] = i as u32;
        next_slot = slot + 1;
    }
    let (cw, ch) = (w - 1, h - 1);
    // Full cells, and the irregular pixels: valid corners of a cell that is not.
    let mut full = vec![false; cw * ch];
    let mut irregular_pixel = vec![false; size];
    for (y, full_row) in full.chunks_exact_mut(cw).enumerate() {
        let (row, next) = (&at[y * w..(y + 1) * w], &at[(y + 1) * w..(y + 2) * w]);
        let cells = row.windows(2).zip(next.windows(2));
        for (x, (f, (r, n))) in full_row.iter_mut().zip(cells).enumerate() {
            *f = r[0] != NONE && r[1] != NONE && n[0] != NONE && n[1] != NONE;
            if !*f {
                for c in [
                    y * w + x,
                    y * w + x + 1,
                    (y + 1) * w + x,
                    (y + 1) * w + x + 1,
                ] {
                    irregular_pixel[c] = true;
                }
            }
        }
    }
    let mut irregular: Vec<Pixel> = Vec::new();
    for (slot, (&i, &irr)) in at.iter().zip(&irregular_pixel).enumerate() {
        if irr && i != NONE {
            irregular.push(Pixel {
                position: Point2::new((slot % w) as f64, (slot / w) as f64),
                index: i,
                u: (slot % w) as u32,
                v: (slot / w) as u32,
            });
        }
    }
    drop(irregular_pixel);
    // The irregular region's triangles (point indices) and their adjacency
    // among themselves; NONE across the region's boundary.
    let mut mesh = super::TriMesh {
        projection: crate::view::Projection::Pixel,
        positions,
        triangles: Vec::new(),
        neighbors: Vec::new(),
        duplicates: 0,
        unprojectable: 0,
        from_mesh: false,
        nonmanifold_edges: 0,
    };
    if irregular.len() >= 3 {
        let Ok(dt) = DelaunayTriangulation::<Pixel>::bulk_load(irregular) else {
            return Err(mesh.positions);
        };
        let mut ours = vec![NONE; dt.num_inner_faces() + 1];
        for face in dt.inner_faces() {
            let vs = face.adjacent_edges().map(|e| *e.from().data());
            let cu = (vs[0].u + vs[1].u + vs[2].u) as usize / 3;
            let cv = (vs[0].v + vs[1].v + vs[2].v) as usize / 3;
            if cu < cw && cv < ch && !full[cv * cw + cu] {
                ours[face.fix().index()] = mesh.triangles.len() as u32;
                mesh.triangles.push(vs.map(|p| p.index));
            }
        }
        mesh.neighbors = vec![[NONE; 3]; mesh.triangles.len()];
        let full_tri = |c: usize, _: bool| if full[c] { 0 } else { NONE };
        for face in dt.inner_faces() {
            let t = ours[face.fix().index()];
            if t == NONE {
                continue;
            }
            for (e, edge) in face.adjacent_edges().iter().enumerate() {
                if let Some(g) = edge.rev().face().as_inner() {
                    let across = ours[g.fix().index()];
                    let (a, b) = (*edge.from().data(), *edge.to().data());
                    if across != NONE {
                        mesh.neighbors[t as usize][e] = across;
                    } else if cell_side([a.u, a.v], [b.u, b.v], cw, ch, full_tri).is_none() {
                        // Across lies a full cell, so this must be one of its sides.
                        return Err(mesh.positions);
                    }
                }
            }
        }
    }
    let m = mesh.triangles.len();
    super::canonical::flip_to_canonical(&mut mesh, 0..m as u32);
    for t in 0..m {
        super::canonical::rotate_min_first(&mut mesh, t);
    }
    let mut sorted: Vec<u32> = (0..m as u32).collect();
    sorted.sort_unstable_by_key(|&t| super::canonical::key(&mesh.triangles[t as usize]));
    // One pass over the pixels in index order: each triangle at its place.
    let n = 2 * full.iter().filter(|&&f| f).count() + m;
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(n);
    let (mut lower, mut upper) = (vec![NONE; cw * ch], vec![NONE; cw * ch]);
    let mut placed = vec![NONE; m];
    let mut r = 0usize;
    let mut last = 0u64;
    let mut increasing = true;
    let mut emit = |tri: [u32; 3], triangles: &mut Vec<[u32; 3]>| {
        let k = super::canonical::key(&tri);
        increasing &= triangles.is_empty() || k > last;
        last = k;
        triangles.push(tri);
        triangles.len() as u32 - 1
    };
    for y in 0..h {
        let row = &at[y * w..(y + 1) * w];
        // The next row and this row's cells (none on the last row).
        let (next, full_row): (&[u32], &[bool]) = if y < ch {
            (&at[(y + 1) * w..(y + 2) * w], &full[y * cw..(y + 1) * cw])
        } else {
            (&[], &[])
        };
        for (x, &i) in row.iter().enumerate() {
            if i == NONE {
                continue;
            }
            if full_row.get(x) == Some(&true) {
                lower[y * cw + x] = emit([i, row[x + 1], next[x]], &mut triangles);
            }
            // The upper triangle of the cell on the left, merged by second
            // point with the irregular triangles that start here.
            let mut left = (x > 0 && full_row.get(x - 1) == Some(&true)).then(|| x - 1);
            while let Some(&t) = sorted.get(r) {
                let tri = mesh.triangles[t as usize];
                if tri[0] != i {
                    break;
                }
                if let Some(l) = left.filter(|_| next[x] < tri[1]) {
                    upper[y * cw + l] = emit([i, next[x], next[l]], &mut triangles);
                    left = None;
                }
                placed[t as usize] = emit(tri, &mut triangles);
                r += 1;
            }
            if let Some(l) = left {
                upper[y * cw + l] = emit([i, next[x], next[l]], &mut triangles);
            }
        }
    }
    if n == 0 || r != m || !increasing || triangles.len() != n {
        return Err(mesh.positions);
    }
    // Adjacency: full cells among themselves, the irregular triangles among
    // themselves, then the two linked along the full cells' sides.
    let mut neighbors = vec![[NONE; 3]; n];
    for (c, (x, y)) in (0..ch)
        .flat_map(|y| (0..cw).map(move |x| (x, y)))
        .enumerate()
    {
        if !full[c] {
            continue;
        }
        let below = if y > 0 { upper[c - cw] } else { NONE };
        let left = if x > 0 { upper[c - 1] } else { NONE };
        let right = if x + 1 < cw { lower[c + 1] } else { NONE };
        let above = if y + 1 < ch { lower[c + cw] } else { NONE };
        neighbors[lower[c] as usize] = [below, upper[c], left];
        neighbors[upper[c] as usize] = [right, above, lower[c]];
    }
    let of_cell = |c: usize, up: bool| if up { upper[c] } else { lower[c] };
    for t in 0..m {
        let ours = placed[t] as usize;
        let tri = mesh.triangles[t];
        for e in 0..3 {
            let across = mesh.neighbors[t][e];
            if across != NONE {
                neighbors[ours][e] = placed[across as usize];
                continue;
            }
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let (pa, pb) = (grid.pixels[a as usize], grid.pixels[b as usize]);
            if let Some((side, slot)) = cell_side(pa, pb, cw, ch, of_cell) {
                neighbors[ours][e] = side;
                neighbors[side as usize][slot] = ours as u32;
            }
        }
    }
    mesh.triangles = triangles;
    mesh.neighbors = neighbors;
    Ok(mesh)
}

/// Links irregular triangle `t`, on the left of `a -> b`, with the full-cell
/// triangle on its right; returns that triangle, or `None` if `a -> b` is not
/// the side of a full cell.
fn link(
    a: &Pixel,
    b: &Pixel,
    t: u32,
    neighbors: &mut [[u32; 3]],
    cw: usize,
    ch: usize,
    cell_tri: &[u32],
) -> Option<u32> {
    let of_cell = |c: usize, upper: bool| match cell_tri[c] {
        NONE => NONE,
        first => first + u32::from(upper),
    };
    let (side, slot) = cell_side([a.u, a.v], [b.u, b.v], cw, ch, of_cell)?;
    neighbors[side as usize][slot] = t;
    Some(side)
}

/// The full-cell triangle on the right of the unit edge `a -> b` (pixels; an
/// irregular triangle lies on its left) and the index of that edge in it;
/// `of_cell(cell, upper)` is a cell's lower (`(p00, p10, p01)`) or upper
/// (`(p10, p11, p01)`) triangle, [`NONE`] when the cell is not full.
fn cell_side(
    a: [u32; 2],
    b: [u32; 2],
    cw: usize,
    ch: usize,
    of_cell: impl Fn(usize, bool) -> u32,
) -> Option<(u32, usize)> {
    let ([au, av], [bu, bv]) = (a.map(i64::from), b.map(i64::from));
    let (du, dv) = (bu - au, bv - av);
    let (x, y, upper, slot) = match (du, dv) {
        (1, 0) => (au, av - 1, true, 1),  // top side of the cell below
        (-1, 0) => (bu, av, false, 0),    // bottom side of the cell above
        (0, 1) => (au, av, false, 2),     // left side of the cell on the right
        (0, -1) => (au - 1, bv, true, 0), // right side of the cell on the left
        _ => return None,
    };
    if x < 0 || y < 0 || x as usize >= cw || y as usize >= ch {
        return None;
    }
    let t = of_cell(y as usize * cw + x as usize, upper);
    (t != NONE).then_some((t, slot))
}

#[cfg(test)]
mod tests {
    use super::grid_triangles;
    use crate::mesh::{Mesher, Params, triangulate};
    use crate::synth::fixtures::Rng;
    use crate::view::{InputKind, ViewBuilder};

    /// A grid with `holes` round gaps and random missing pixels (density from 0
    /// to 40 % with the seed: sparse grids are the most tie-ridden).
    fn random_grid(seed: u64, w: u32, h: u32, holes: usize) -> crate::view::RangeView {
        let density = (seed % 5) as f64 * 0.1;
        let mut rng = Rng::new(seed);
        let discs: Vec<(f64, f64, f64)> = (0..holes)
            .map(|_| {
                (
                    rng.next_f64() * w as f64,
                    rng.next_f64() * h as f64,
                    0.5 + rng.next_f64() * 4.0,
                )
            })
            .collect();
        let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], w, h);
        for v in 0..h {
            for u in 0..w {
                let missing = discs
                    .iter()
                    .any(|&(x, y, r)| (u as f64 - x).hypot(v as f64 - y) < r)
                    || rng.next_f64() < density;
                if !missing {
                    b.push_pixel([u as f64, v as f64, 1.0], u, v);
                }
            }
        }
        b.finish().unwrap()
    }

    /// The grid's triangles after tie-breaking, as a mesh.
    fn tied_mesh(grid: &crate::view::Grid) -> (crate::mesh::TriMesh, usize) {
        let found = grid_triangles(grid).unwrap();
        let mut mesh = crate::mesh::TriMesh {
            projection: crate::view::Projection::Pixel,
            positions: grid
                .pixels
                .iter()
                .map(|&[u, v]| [u as f64, v as f64])
                .collect(),
            triangles: found.triangles,
            neighbors: found.neighbors,
            duplicates: 0,
            unprojectable: 0,
            from_mesh: false,
            nonmanifold_edges: 0,
        };
        let n = mesh.triangles.len() as u32;
        assert!(crate::mesh::canonical::break_ties(
            &mut mesh,
            found.irregular_start..n
        ));
        (mesh, found.irregular_start as usize)
    }

    /// Swaps triangles 0, 1 with 2, 3 (adjacency renumbered).
    fn swap_first_pairs(mesh: &mut crate::mesh::TriMesh) {
        let to = |t: u32| match t {
            0 | 1 => t + 2,
            2 | 3 => t - 2,
            _ => t,
        };
        mesh.triangles.swap(0, 2);
        mesh.triangles.swap(1, 3);
        mesh.neighbors.swap(0, 2);
        mesh.neighbors.swap(1, 3);
        for nb in &mut mesh.neighbors {
            *nb = nb.map(|t| if t == crate::mesh::NONE { t } else { to(t) });
        }
    }

    #[test]
    fn the_grid_numbering_equals_the_global_sort() {
        use crate::mesh::canonical::{sort_canonical, sort_canonical_grid};
        for seed in 1..40 {
            let view = random_grid(seed, 37, 23, 5);
            let mut grid = view.grid.clone().unwrap();
            // Row by row (the readers' order); with the first two full cells'
            // pairs swapped (rotated, but out of order: the merge notices and
            // falls back to the sort); numbered backwards (not rotated: the
            // same).
            for variant in 0..3 {
                if variant == 2 {
                    grid.pixels.reverse();
                }
                let (mut merged, full_end) = tied_mesh(&grid);
                if variant == 1 && full_end >= 4 {
                    swap_first_pairs(&mut merged);
                }
                let mut sorted = merged.clone();
                sort_canonical(&mut sorted);
                sort_canonical_grid(&mut merged, full_end);
                merged.sanity_check().unwrap();
                assert_eq!(merged.triangles, sorted.triangles, "seed {seed} {variant}");
                assert_eq!(merged.neighbors, sorted.neighbors, "seed {seed} {variant}");
            }
        }
    }

    #[test]
    fn the_direct_canonical_order_equals_the_general_route() {
        use crate::mesh::canonical::sort_canonical_grid;
        use crate::mesh::grid::canonical_grid_mesh;
        for seed in 0..80 {
            let (w, h) = (20 + (seed % 7) as u32 * 5, 12 + (seed % 5) as u32 * 4);
            let view = random_grid(seed, w, h, 2 + (seed % 6) as usize);
            let grid = view.grid.clone().unwrap();
            let positions: Vec<[f64; 2]> = grid
                .pixels
                .iter()
                .map(|&[u, v]| [u as f64, v as f64])
                .collect();
            let (mut general, full_end) = tied_mesh(&grid);
            sort_canonical_grid(&mut general, full_end);
            let direct = canonical_grid_mesh(&grid, positions.clone()).unwrap();
            direct.sanity_check().unwrap();
            assert_eq!(direct.triangles, general.triangles, "seed {seed}");
            assert_eq!(direct.neighbors, general.neighbors, "seed {seed}");
            assert_eq!(direct.positions, positions);
            // Another numbering: handed back for the general route.
            let mut reversed = grid.clone();
            reversed.pixels.reverse();
            assert_eq!(
                canonical_grid_mesh(&reversed, positions.clone()).unwrap_err(),
                positions
            );
        }
    }

    #[test]
    fn grid_and_spade_give_the_same_triangles() {
        for seed in 1..60 {
            let view = random_grid(seed, 40, 30, 6);
            let with = |m| {
                let p = Params {
                    mesher: Some(m),
                    ..Params::default()
                };
                triangulate(&view, &p).unwrap()
            };
            let (g, d) = (with(Mesher::Grid), with(Mesher::Delaunay));
            // The fast path did run (not the fallback): some cells are full.
            let grid = grid_triangles(view.grid.as_ref().unwrap()).unwrap();
            assert!(seed % 5 == 4 || grid.irregular_start > 0, "seed {seed}");
            g.sanity_check().unwrap();
            d.sanity_check().unwrap();
            assert_eq!(g.triangles.len(), d.triangles.len(), "seed {seed}");
            assert!(g.triangles == d.triangles, "seed {seed}");
            for t in 0..g.triangles.len() {
                assert_eq!(
                    g.neighbors[t],
                    d.neighbors[t],
                    "seed {seed} triangle {t} {:?} of {}",
                    g.triangles[t].map(|i| g.positions[i as usize]),
                    g.triangles.len()
                );
            }
        }
    }
}
