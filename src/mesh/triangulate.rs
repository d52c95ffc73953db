//! Triangulation of a range view in its 2D domain.
//!
//! Scattered and organized views are Delaunay-triangulated with spade's
//! `bulk_load` (SPEC "Hole detection" step 1). Range meshes keep their own faces.
//! Either way the result is a [`TriMesh`]: triangles over the view's point indices,
//! counter-clockwise in the 2D domain, with edge adjacency.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};
use thiserror::Error;

use super::projection::{ProjectionError, project};
use super::{NONE, canonical, grid};
use crate::view::{Projection, RangeView};

/// Triangulation parameters. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The 2D domain (`--projection`). Default (`None`): `pixel` for EXR and
    /// `range_grid` PLY, `perspective` for PLY points and meshes, `xy` for LAS.
    pub projection: Option<Projection>,
    /// How the Delaunay triangulation is computed (`--mesher`). Default
    /// (`None`): [`Mesher::Grid`] for organized views in the `pixel`
    /// projection, [`Mesher::Delaunay`] otherwise. Both give the same triangles.
    pub mesher: Option<Mesher>,
}

/// How a view's Delaunay triangulation is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mesher {
    /// spade `bulk_load` of all projected points.
    Delaunay,
    /// The exact grid fast path ([`super::grid`]): full pixel cells are split
    /// directly, spade triangulates only the pixels around missing ones. Organized
    /// views in the `pixel` projection only.
    Grid,
}

/// A triangle mesh over a view's points in the view's 2D domain.
///
/// Invariants (checked by [`TriMesh::sanity_check`]): every triangle has three
/// distinct valid point indices; `neighbors[t][e]` is the triangle across edge
/// `e` of `t`, the edge from `triangles[t][e]` to `triangles[t][(e + 1) % 3]`, or
/// [`NONE`]; adjacency is symmetric.
#[derive(Debug, Clone)]
pub struct TriMesh {
    /// The domain the mesh lives in.
    pub projection: Projection,
    /// 2D position of every point of the view (NaN where it could not be projected).
    pub positions: Vec<[f64; 2]>,
    /// Triangles as point indices.
    pub triangles: Vec<[u32; 3]>,
    /// Triangle across each edge, or [`NONE`].
    pub neighbors: Vec<[u32; 3]>,
    /// Points merged into another with the same 2D position (Delaunay only).
    pub duplicates: usize,
    /// Points that could not be projected (behind the viewpoint).
    pub unprojectable: usize,
    /// Whether the triangles came from a range mesh (no removal, boundary edges
    /// define the holes) rather than from Delaunay.
    pub from_mesh: bool,
    /// Mesh edges used by more than two faces or with inconsistent orientation;
    /// treated as boundary.
    pub nonmanifold_edges: usize,
}

/// Why a view cannot be triangulated.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TriangulateError {
    /// `--projection pixel` on a view without a pixel grid.
    #[error("projection 'pixel' needs an organized view (EXR or range_grid PLY)")]
    NotOrganized,
    /// `--mesher grid` on a view that is not triangulated in the pixel grid.
    #[error(
        "mesher 'grid' needs an organized view in the 'pixel' projection (this one is '{projection:?}')"
    )]
    GridNeedsPixel {
        /// The projection in use.
        projection: Projection,
    },
    /// Fewer than 3 points could be projected.
    #[error("only {projected} points can be projected ({unprojectable} behind the viewpoint)")]
    TooFewProjected {
        /// Points projected.
        projected: usize,
        /// Points behind the viewpoint.
        unprojectable: usize,
    },
    /// All points lie on one line in the 2D domain.
    #[error("all {points} valid points are collinear in the '{projection:?}' projection")]
    Collinear {
        /// Distinct points.
        points: usize,
        /// The projection used.
        projection: Projection,
    },
    /// spade refused a coordinate (too large, too small, NaN).
    #[error("triangulation failed: {0}")]
    Spade(String),
    /// A range mesh has no face left.
    #[error("the mesh has no valid face")]
    NoFaces,
}

/// A spade vertex that remembers its point index.
#[derive(Debug, Clone, Copy)]
struct Vertex {
    position: Point2<f64>,
    index: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Triangulates `view` (or adopts its faces, for a range mesh).
///
/// ```
/// use lacuna::view::{InputKind, ViewBuilder};
/// let mut b = ViewBuilder::new(InputKind::PlyPoints, [0.0, 0.0, 0.0]);
/// for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
///     b.push([x, y, 5.0]);
/// }
/// let view = b.finish().unwrap();
/// let mesh = lacuna::mesh::triangulate(&view, &Default::default()).unwrap();
/// assert_eq!(mesh.triangles.len(), 2);
/// mesh.sanity_check().unwrap();
/// ```
pub fn triangulate(view: &RangeView, params: &Params) -> Result<TriMesh, TriangulateError> {
    let projection = params
        .projection
        .unwrap_or_else(|| view.kind.default_projection());
    let projected = project(view, projection).map_err(|e| match e {
        ProjectionError::NotOrganized => TriangulateError::NotOrganized,
    })?;
    let mut positions: Vec<[f64; 2]> = projected
        .positions
        .iter()
        .map(|p| p.unwrap_or([f64::NAN, f64::NAN]))
        .collect();
    if let Some(faces) = &view.faces {
        return from_faces(faces, positions, projection, projected.unprojectable);
    }
    // The same refusals whichever mesher runs, on the projected points.
    let projected_count = projected.positions.iter().flatten().count();
    if projected_count < 3 {
        return Err(TriangulateError::TooFewProjected {
            projected: projected_count,
            unprojectable: projected.unprojectable,
        });
    }
    if nearly_collinear(projected.positions.iter().flatten().copied()) {
        return Err(TriangulateError::Collinear {
            points: projected_count,
            projection,
        });
    }
    let on_grid = projection == Projection::Pixel;
    let mesher = params.mesher.unwrap_or(if on_grid {
        Mesher::Grid
    } else {
        Mesher::Delaunay
    });
    if mesher == Mesher::Grid {
        if !on_grid {
            return Err(TriangulateError::GridNeedsPixel { projection });
        }
        match grid_mesh(view, positions)? {
            GridOutcome::Mesh(mesh) => return Ok(mesh),
            GridOutcome::Unsuitable(back) => positions = back,
        }
    }
    let vertices: Vec<Vertex> = projected
        .positions
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            // spade refuses non-zero magnitudes under ~1.8e-43: they are zero
            let snap = |c: f64| {
                if c.abs() < spade::MIN_ALLOWED_VALUE {
                    0.0
                } else {
                    c
                }
            };
            p.map(|[x, y]| Vertex {
                position: Point2::new(snap(x), snap(y)),
                index: i as u32,
            })
        })
        .collect();
    let dt = DelaunayTriangulation::<Vertex>::bulk_load(vertices).map_err(|e| {
        TriangulateError::Spade(match e {
            spade::InsertionError::TooLarge => format!(
                "a point projects beyond {:.0e} in the '{projection:?}' domain (almost in the viewpoint's plane?)",
                spade::MAX_ALLOWED_VALUE
            ),
            spade::InsertionError::TooSmall => {
                "a projected coordinate is too close to zero to be triangulated".into()
            }
            spade::InsertionError::NAN => "a projected coordinate is not a number".into(),
        })
    })?;
    let duplicates = projected_count - dt.num_vertices();
    if dt.num_inner_faces() == 0 {
        return Err(TriangulateError::Collinear {
            points: dt.num_vertices(),
            projection,
        });
    }
    let n = dt.num_inner_faces();
    let mut triangles = vec![[0u32; 3]; n];
    let mut neighbors = vec![[NONE; 3]; n];
    for face in dt.inner_faces() {
        // Inner faces are numbered 1..=n after a bulk load (0 is the outer face).
        let t = face.fix().index() - 1;
        let edges = face.adjacent_edges();
        for e in 0..3 {
            triangles[t][e] = edges[e].from().data().index;
            neighbors[t][e] = edges[e]
                .rev()
                .face()
                .as_inner()
                .map_or(NONE, |g| (g.fix().index() - 1) as u32);
        }
    }
    let mut mesh = TriMesh {
        projection,
        positions,
        triangles,
        neighbors,
        duplicates,
        unprojectable: projected.unprojectable,
        from_mesh: false,
        nonmanifold_edges: 0,
    };
    if on_grid {
        let all = 0..mesh.triangles.len() as u32;
        if canonical::break_ties(&mut mesh, all) {
            canonical::sort_canonical(&mut mesh);
        }
    }
    Ok(mesh)
}

/// What the grid fast path made of a view.
enum GridOutcome {
    /// The triangulation.
    Mesh(TriMesh),
    /// The grid does not suit it; the positions are handed back for spade.
    Unsuitable(Vec<[f64; 2]>),
}

/// The grid fast path.
fn grid_mesh(view: &RangeView, positions: Vec<[f64; 2]>) -> Result<GridOutcome, TriangulateError> {
    let Some(grid) = &view.grid else {
        return Err(TriangulateError::NotOrganized);
    };
    // Points numbered row by row (every reader): canonical order directly.
    let positions = match grid::canonical_grid_mesh(grid, positions) {
        Ok(mesh) => return Ok(GridOutcome::Mesh(mesh)),
        Err(back) => back,
    };
    let Some(found) = grid::grid_triangles(grid).filter(|f| !f.triangles.is_empty()) else {
        return Ok(GridOutcome::Unsuitable(positions));
    };
    let full_end = found.irregular_start;
    let mut mesh = found.into_mesh(positions);
    let irregular = full_end..mesh.triangles.len() as u32;
    if !canonical::break_ties(&mut mesh, irregular) {
        return Ok(GridOutcome::Unsuitable(mesh.positions));
    }
    canonical::sort_canonical_grid(&mut mesh, full_end as usize);
    Ok(GridOutcome::Mesh(mesh))
}

/// Whether the points lie on one line up to rounding: the spread across the
/// principal axis is below 1e-7 of the spread along it, i.e. within the rounding
/// of single-precision coordinates, so a line read from float32 and the same
/// line in double precision are both refused. The spread across is summed from
/// each point's own distance to the axis, not from the scatter matrix's
/// eigenvalues (whose difference would cancel to rounding noise). (spade's exact
/// predicates would otherwise triangulate the rounding noise of a line into
/// slivers.)
fn nearly_collinear(points: impl Iterator<Item = [f64; 2]> + Clone) -> bool {
    let (mut n, mut mx, mut my) = (0.0, 0.0, 0.0);
    for [x, y] in points.clone() {
        n += 1.0;
        mx += x;
        my += y;
    }
    let (mx, my) = (mx / n, my / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for [x, y] in points.clone() {
        let (dx, dy) = (x - mx, y - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let along = sxx + syy;
    if along == 0.0 || !along.is_finite() {
        return along == 0.0;
    }
    // The principal axis' direction, then the squared distances to it.
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (sin, cos) = angle.sin_cos();
    let across: f64 = points
        .map(|[x, y]| {
            let d = -(x - mx) * sin + (y - my) * cos;
            d * d
        })
        .sum();
    across <= 1e-14 * along
}

fn from_faces(
    faces: &[[u32; 3]],
    positions: Vec<[f64; 2]>,
    projection: Projection,
    unprojectable: usize,
) -> Result<TriMesh, TriangulateError> {
    if faces.is_empty() {
        return Err(TriangulateError::NoFaces);
    }
    // Directed edge -> (triangle, edge index), or NONE when used more than once.
    let mut directed: HashMap<(u32, u32), (u32, u8)> = HashMap::with_capacity(faces.len() * 3);
    let mut repeated = 0usize;
    for (t, tri) in faces.iter().enumerate() {
        for e in 0..3 {
            let key = (tri[e], tri[(e + 1) % 3]);
            if let Some(slot) = directed.get_mut(&key) {
                if slot.0 != NONE {
                    repeated += 1;
                }
                *slot = (NONE, 0);
            } else {
                directed.insert(key, (t as u32, e as u8));
            }
        }
    }
    let mut neighbors = vec![[NONE; 3]; faces.len()];
    let mut nonmanifold = repeated;
    for (t, tri) in faces.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let mine = directed.get(&(a, b)).map_or(NONE, |s| s.0);
            if mine == NONE {
                continue;
            }
            match directed.get(&(b, a)) {
                Some(&(u, _)) if u != NONE => neighbors[t][e] = u,
                Some(_) => nonmanifold += 1,
                None => {}
            }
        }
    }
    Ok(TriMesh {
        projection,
        positions,
        triangles: faces.to_vec(),
        neighbors,
        duplicates: 0,
        unprojectable,
        from_mesh: true,
        nonmanifold_edges: nonmanifold,
    })
}

impl TriMesh {
    /// The edge index `j` of triangle `t` that runs from `a` to `b`.
    pub fn edge_index(&self, t: u32, a: u32, b: u32) -> Option<usize> {
        let tri = self.triangles[t as usize];
        (0..3).find(|&j| tri[j] == a && tri[(j + 1) % 3] == b)
    }

    /// Signed area of triangle `t` in the 2D domain (positive: counter-clockwise).
    pub fn signed_area_2d(&self, t: u32) -> f64 {
        let [a, b, c] = self.triangles[t as usize].map(|i| self.positions[i as usize]);
        0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    }

    /// Checks the structural invariants; `Err` describes the first violation.
    pub fn sanity_check(&self) -> Result<(), String> {
        if self.neighbors.len() != self.triangles.len() {
            return Err("neighbors and triangles differ in length".into());
        }
        let n_points = self.positions.len() as u32;
        for (t, tri) in self.triangles.iter().enumerate() {
            if tri.iter().any(|&i| i >= n_points) {
                return Err(format!("triangle {t} uses a point out of range"));
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(format!("triangle {t} repeats a vertex"));
            }
            if !self.from_mesh && self.signed_area_2d(t as u32) <= 0.0 {
                return Err(format!("triangle {t} is not counter-clockwise"));
            }
            for e in 0..3 {
                let u = self.neighbors[t][e];
                if u == NONE {
                    continue;
                }
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                match self.edge_index(u, b, a) {
                    Some(j) if self.neighbors[u as usize][j] == t as u32 => {}
                    _ => {
                        return Err(format!(
                            "adjacency of triangle {t} edge {e} is not symmetric"
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::{InputKind, ViewBuilder, scattered};

    /// 500 points on a slanted line, in double precision and rounded to
    /// single precision: both are one line, refused alike (the double ones
    /// used to give 986 slivers, the eigenvalue difference cancelling).
    #[test]
    fn collinear_points_are_refused_in_both_precisions() {
        for single in [false, true] {
            let mut b = ViewBuilder::new(InputKind::PlyPoints, [0.0; 3]);
            for i in 0..500 {
                let t = f64::from(i) * 0.013 - 2.0;
                let p = [0.1 + 0.7 * t, -0.3 + 0.2 * t, 4.0 + 0.5 * t];
                b.push(if single {
                    p.map(|c| f64::from(c as f32))
                } else {
                    p
                });
            }
            let v = b.finish().unwrap();
            let err = triangulate(&v, &Params::default()).unwrap_err();
            assert!(
                matches!(err, TriangulateError::Collinear { points: 500, .. }),
                "single {single}: {err:?}"
            );
        }
    }

    #[test]
    fn coordinates_beyond_the_limit_are_invalid_returns() {
        let mut b = ViewBuilder::new(InputKind::PlyPoints, [0.0; 3]);
        for i in 0..20 {
            let f = f64::from(i);
            b.push([f.sin(), f.cos(), 3.0 + 0.1 * f]);
            b.push([1e38, f, 1e300]);
        }
        let v = b.finish().unwrap();
        assert_eq!((v.points.len(), v.invalid), (20, 20));
        triangulate(&v, &Params::default()).unwrap();
    }

    #[test]
    fn duplicates_are_counted_and_collinear_is_an_error() {
        let v = scattered(&[[0., 0., 1.], [1., 0., 1.], [2., 0., 1.], [2., 0., 1.]]);
        let err = triangulate(&v, &Params::default()).unwrap_err();
        assert!(
            matches!(err, TriangulateError::Collinear { points: 4, .. }),
            "{err:?}"
        );

        let v = scattered(&[[0., 0., 1.], [1., 0., 1.], [0., 1., 1.], [0., 1., 1.]]);
        let m = triangulate(&v, &Params::default()).unwrap();
        assert_eq!(m.duplicates, 1);
        assert_eq!(m.triangles.len(), 1);
        m.sanity_check().unwrap();
    }

    #[test]
    fn mesh_adjacency_is_built_from_shared_edges() {
        let mut b = ViewBuilder::new(InputKind::PlyMesh, [0.0; 3]);
        b.track_for_mesh();
        for p in [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ] {
            b.push(p);
        }
        b.push_face(0, &[0, 1, 2, 3]).unwrap();
        let m = triangulate(&b.finish().unwrap(), &Params::default()).unwrap();
        assert!(m.from_mesh);
        m.sanity_check().unwrap();
        let shared: usize = m.neighbors.iter().flatten().filter(|&&u| u != NONE).count();
        assert_eq!(shared, 2);
    }
}
