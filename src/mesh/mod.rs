//! From a range view to a triangle mesh in the view's 2D domain.
//!
//! * [`projection`]: the SPEC's projections (pixel, perspective, spherical, xy);
//! * [`triangulate()`]: spade Delaunay `bulk_load` of the projected points, or the
//!   faces of a range mesh, converted into one plain [`TriMesh`];
//! * [`grid`]: the exact fast path for pixel grids (full cells split directly,
//!   spade only around missing pixels);
//! * [`canonical`]: tie-breaking and numbering that make the two paths agree
//!   triangle for triangle;
//! * [`spacing`]: the local sampling spacing `h(v)`;
//! * [`grid_edges`]: the same `h(v)` on organized views from the pixel grid;
//! * [`long_edges`]: the too-long-edge rule that removes triangles.
//!
//! Everything downstream (hole regions, contours) works on [`TriMesh`] only, so
//! Delaunay views and range meshes share one code path.

pub mod canonical;
pub mod grid;
pub mod grid_edges;
pub mod long_edges;
pub mod projection;
pub mod spacing;
pub mod triangulate;

pub use triangulate::{Mesher, Params, TriMesh, TriangulateError, triangulate};

/// Marks "no triangle" in [`TriMesh::neighbors`]: the outer face of a Delaunay
/// triangulation, or a boundary edge of a range mesh.
pub const NONE: u32 = u32::MAX;
