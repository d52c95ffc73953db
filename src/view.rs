//! Validated input types: what every reader in [`crate::io`] produces.
//!
//! A [`RangeView`] is the set of points seen from one sensor position, in the
//! input's own frame, with the structure the input carried:
//!
//! * an organized [`Grid`] (depth images: EXR, PNG, PGM, TIFF, `.npy`; Stanford
//!   `range_grid` PLY): each point
//!   knows its pixel `(u, v)`;
//! * scattered points (PLY without faces, LAS/LAZ): no structure;
//! * a range mesh (PLY with faces): triangles over the points.
//!
//! Invalid returns (non-finite coordinates, points exactly at the viewpoint) never
//! reach a `RangeView`: readers push points through a [`ViewBuilder`], which drops
//! and counts them, and remaps mesh faces accordingly.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A point or vector in the input's frame (scene units, usually metres).
pub type P3 = [f64; 3];

/// Which reader produced a view; decides the default [`Projection`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputKind {
    /// EXR depth map (organized, pinhole intrinsics).
    Exr,
    /// 16-bit PNG depth image (organized, pinhole intrinsics).
    Png,
    /// 16-bit PGM depth image (organized, pinhole intrinsics).
    Pgm,
    /// 16-bit integer or 32-bit float TIFF depth image (organized, pinhole intrinsics).
    Tiff,
    /// NumPy `.npy` depth array (organized, pinhole intrinsics).
    Npy,
    /// PLY with a Stanford `range_grid` element (organized).
    PlyGrid,
    /// PLY vertices only (scattered range points).
    PlyPoints,
    /// PLY with faces (a range mesh or a complete model).
    PlyMesh,
    /// LAS or LAZ point cloud.
    Las,
}

impl InputKind {
    /// The triangulation domain used when `--projection` is not given.
    pub fn default_projection(self) -> Projection {
        match self {
            InputKind::Exr
            | InputKind::Png
            | InputKind::Pgm
            | InputKind::Tiff
            | InputKind::Npy
            | InputKind::PlyGrid => Projection::Pixel,
            InputKind::PlyPoints | InputKind::PlyMesh => Projection::Perspective,
            InputKind::Las => Projection::Xy,
        }
    }
}

/// The 2D domain in which a view is triangulated (SPEC "Inputs and range views").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// The pixel grid `(u, v)`; organized views only.
    Pixel,
    /// Central projection from the viewpoint onto the plane normal to the mean
    /// viewing direction.
    Perspective,
    /// Azimuth and elevation around the viewpoint (panoramic scans).
    Spherical,
    /// Plan view: `(x, y)`; "range" is the height `z` (airborne LiDAR).
    Xy,
}

/// Pinhole intrinsics, OpenCV convention (x right, y down, z forward; `u` = column,
/// `v` = row). Point = `((u - cx) z / fx, (v - cy) z / fy, z)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Focal length along `u`, pixels.
    pub fx: f64,
    /// Focal length along `v`, pixels.
    pub fy: f64,
    /// Principal point column, pixels.
    pub cx: f64,
    /// Principal point row, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// The SPEC's defaults for a `width` x `height` image and a horizontal field of
    /// view `hfov_deg`: `cx = (W-1)/2`, `cy = (H-1)/2`, `fx = fy = (W/2)/tan(hfov/2)`.
    ///
    /// ```
    /// let k = lacuna::view::Intrinsics::from_hfov(640, 480, 60.0);
    /// assert!((k.cx - 319.5).abs() < 1e-12);
    /// assert!((k.fx - 320.0 / (30f64).to_radians().tan()).abs() < 1e-9);
    /// ```
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f64) -> Intrinsics {
        let f = (width as f64 / 2.0) / (hfov_deg.to_radians() / 2.0).tan();
        Intrinsics {
            fx: f,
            fy: f,
            cx: (width as f64 - 1.0) / 2.0,
            cy: (height as f64 - 1.0) / 2.0,
        }
    }

    /// Back-projects pixel `(u, v)` with planar depth `z` (along the optical axis).
    pub fn unproject_planar(&self, u: f64, v: f64, z: f64) -> P3 {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }

    /// Back-projects pixel `(u, v)` with radial depth `d` (distance along the ray).
    pub fn unproject_radial(&self, u: f64, v: f64, d: f64) -> P3 {
        let x = (u - self.cx) / self.fx;
        let y = (v - self.cy) / self.fy;
        let z = d / (x * x + y * y + 1.0).sqrt();
        [x * z, y * z, z]
    }
}

/// Pixel positions of an organized view.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Columns of the grid.
    pub width: u32,
    /// Rows of the grid.
    pub height: u32,
    /// `pixels[i] = [u, v]` of point `i` (column, row; row 0 is the first scanline).
    pub pixels: Vec<[u32; 2]>,
}

/// One range view: valid points in the input's frame, with their structure.
#[derive(Debug, Clone)]
pub struct RangeView {
    /// Label of the view inside its file (`None` for a file's only view; e.g.
    /// `source-3` for `--split-by source`).
    pub name: Option<String>,
    /// Which reader produced it.
    pub kind: InputKind,
    /// Valid points.
    pub points: Vec<P3>,
    /// Pixel of each point, for organized views.
    pub grid: Option<Grid>,
    /// Triangles over `points`, for range meshes (polygons are fanned by the reader).
    pub faces: Option<Vec<[u32; 3]>>,
    /// The sensor position (origin unless the input or `--viewpoint` says otherwise).
    pub viewpoint: P3,
    /// Whether `viewpoint` is known (false: assumed, e.g. Stanford range grids).
    pub viewpoint_known: bool,
    /// Pinhole intrinsics, when the input has them (depth images).
    pub intrinsics: Option<Intrinsics>,
    /// Invalid returns dropped by the reader (non-finite, at the viewpoint,
    /// invalid depth).
    pub invalid: usize,
    /// Mesh faces dropped because they used an invalid vertex or were degenerate.
    pub dropped_faces: usize,
    /// For depth images: the raw samples as read and how they were laid out and
    /// decoded, so that a repaired image can be written in the input's own form.
    pub depth: Option<std::sync::Arc<crate::io::depth::DepthSource>>,
}

/// Why a set of points cannot form a [`RangeView`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ViewError {
    /// Fewer than 3 valid points.
    #[error("only {valid} valid points ({invalid} invalid dropped); a view needs at least 3")]
    TooFewPoints {
        /// Valid points found.
        valid: usize,
        /// Invalid points dropped.
        invalid: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but there are only {count} vertices")]
    FaceIndexOutOfRange {
        /// Index of the face in the input.
        face: usize,
        /// The offending vertex index.
        vertex: i64,
        /// Number of vertices in the input.
        count: usize,
    },
    /// A grid pixel lies outside the grid.
    #[error("point {index} has pixel ({u}, {v}) outside the {width}x{height} grid")]
    PixelOutOfRange {
        /// Point index.
        index: usize,
        /// Column.
        u: u32,
        /// Row.
        v: u32,
        /// Grid width.
        width: u32,
        /// Grid height.
        height: u32,
    },
}

/// Coordinates beyond this magnitude (metres, or the input's unit) are invalid
/// returns, dropped and counted like non-finite ones: no scanner measures a
/// million kilometres, and such values (forged, or `1e38` fill values) would
/// only make the triangulation slow or overflow its predicates.
pub const MAX_COORDINATE: f64 = 1e12;

/// Collects points for a [`RangeView`], dropping invalid returns.
///
/// ```
/// use lacuna::view::{InputKind, ViewBuilder};
/// let mut b = ViewBuilder::new(InputKind::PlyPoints, [0.0; 3]);
/// b.push([1.0, 0.0, 1.0]);
/// b.push([0.0, 0.0, 0.0]); // at the viewpoint: an invalid return
/// b.push([f64::NAN, 0.0, 1.0]);
/// b.push([0.0, 1.0, 1.0]);
/// b.push([1.0, 1.0, 1.0]);
/// let view = b.finish().unwrap();
/// assert_eq!(view.points.len(), 3);
/// assert_eq!(view.invalid, 2);
/// ```
#[derive(Debug)]
pub struct ViewBuilder {
    kind: InputKind,
    viewpoint: P3,
    points: Vec<P3>,
    pixels: Option<Vec<[u32; 2]>>,
    grid_size: Option<[u32; 2]>,
    /// input index -> kept index (u32::MAX when dropped); only tracked for meshes.
    remap: Option<Vec<u32>>,
    faces: Option<Vec<[u32; 3]>>,
    invalid: usize,
    dropped_faces: usize,
    name: Option<String>,
    intrinsics: Option<Intrinsics>,
    depth: Option<std::sync::Arc<crate::io::depth::DepthSource>>,
    viewpoint_known: bool,
}

/// Marker for a dropped input vertex in the mesh remap table.
const DROPPED: u32 = u32::MAX;

impl ViewBuilder {
    /// A builder for scattered points (or a mesh, see [`ViewBuilder::track_for_mesh`]).
    pub fn new(kind: InputKind, viewpoint: P3) -> ViewBuilder {
        ViewBuilder {
            kind,
            viewpoint,
            points: Vec::new(),
            pixels: None,
            grid_size: None,
            remap: None,
            faces: None,
            invalid: 0,
            dropped_faces: 0,
            name: None,
            intrinsics: None,
            viewpoint_known: true,
            depth: None,
        }
    }

    /// A builder for an organized view of `width` x `height` pixels.
    pub fn new_grid(kind: InputKind, viewpoint: P3, width: u32, height: u32) -> ViewBuilder {
        let mut b = ViewBuilder::new(kind, viewpoint);
        b.pixels = Some(Vec::new());
        b.grid_size = Some([width, height]);
        b
    }

    /// A builder for scattered points that takes `points` as they are, dropping
    /// and counting the invalid returns in place (no copy of a large view).
    ///
    /// ```
    /// use lacuna::view::{InputKind, ViewBuilder};
    /// let pts = vec![[1.0, 0.0, 1.0], [0.0; 3], [0.0, 1.0, 1.0], [1.0, 1.0, f64::NAN], [1.0, 1.0, 1.0]];
    /// let v = ViewBuilder::from_points(InputKind::PlyPoints, [0.0; 3], pts).finish().unwrap();
    /// assert_eq!((v.points.len(), v.invalid), (3, 2));
    /// ```
    pub fn from_points(kind: InputKind, viewpoint: P3, mut points: Vec<P3>) -> ViewBuilder {
        let mut b = ViewBuilder::new(kind, viewpoint);
        let before = points.len();
        points.retain(|p| b.is_valid(p));
        b.invalid = before - points.len();
        b.points = points;
        b
    }

    /// Keep the input-index -> kept-index table so that faces can be added with
    /// input vertex indices ([`ViewBuilder::push_face`]).
    pub fn track_for_mesh(&mut self) {
        self.remap = Some(Vec::new());
        self.faces = Some(Vec::new());
    }

    /// Sets the view's label.
    pub fn name(&mut self, name: impl Into<String>) -> &mut Self {
        self.name = Some(name.into());
        self
    }

    /// Sets the pinhole intrinsics.
    pub fn intrinsics(&mut self, k: Intrinsics) -> &mut Self {
        self.intrinsics = Some(k);
        self
    }

    /// Attaches the raw depth image a depth-image view was made from.
    pub fn depth_source(
        &mut self,
        source: std::sync::Arc<crate::io::depth::DepthSource>,
    ) -> &mut Self {
        self.depth = Some(source);
        self
    }

    /// Marks the viewpoint as assumed rather than known.
    pub fn viewpoint_assumed(&mut self) -> &mut Self {
        self.viewpoint_known = false;
        self
    }

    /// Reserves room for `n` more points. Callers must bound `n` by what the file
    /// can actually hold (hostile headers).
    pub fn reserve(&mut self, n: usize) {
        self.points.reserve(n);
        if let Some(px) = &mut self.pixels {
            px.reserve(n);
        }
    }

    /// Counts an invalid return that never had coordinates (e.g. an invalid depth
    /// pixel, an empty grid cell is *not* one).
    pub fn count_invalid(&mut self) {
        self.invalid += 1;
        if let Some(r) = &mut self.remap {
            r.push(DROPPED);
        }
    }

    fn is_valid(&self, p: &P3) -> bool {
        p.iter().all(|c| c.abs() <= MAX_COORDINATE) && *p != self.viewpoint
    }

    /// Adds a scattered point; returns whether it was kept.
    pub fn push(&mut self, p: P3) -> bool {
        let ok = self.is_valid(&p);
        if let Some(r) = &mut self.remap {
            r.push(if ok {
                self.points.len() as u32
            } else {
                DROPPED
            });
        }
        if ok {
            self.points.push(p);
        } else {
            self.invalid += 1;
        }
        ok
    }

    /// Adds a point of an organized view at pixel `(u, v)`; returns whether it was
    /// kept.
    pub fn push_pixel(&mut self, p: P3, u: u32, v: u32) -> bool {
        let ok = self.push(p);
        if ok && let Some(px) = &mut self.pixels {
            px.push([u, v]);
        }
        ok
    }

    /// Adds a polygon given by input vertex indices (fanned into triangles).
    /// Faces that use a dropped vertex, or repeat a vertex, are dropped and counted.
    /// Requires [`ViewBuilder::track_for_mesh`] and all vertices pushed first.
    pub fn push_face(&mut self, face_index: usize, polygon: &[i64]) -> Result<(), ViewError> {
        let (Some(remap), Some(faces)) = (&self.remap, &mut self.faces) else {
            return Ok(());
        };
        let count = remap.len();
        let mut kept = [0u32; 3];
        if polygon.len() < 3 {
            self.dropped_faces += 1;
            return Ok(());
        }
        // Validate every index first: out-of-range is an error, not a drop.
        for &vi in polygon {
            if vi < 0 || vi as u64 >= count as u64 {
                return Err(ViewError::FaceIndexOutOfRange {
                    face: face_index,
                    vertex: vi,
                    count,
                });
            }
        }
        let map = |vi: i64| remap[vi as usize];
        let first = map(polygon[0]);
        for w in polygon[1..].windows(2) {
            kept[0] = first;
            kept[1] = map(w[0]);
            kept[2] = map(w[1]);
            if kept.contains(&DROPPED)
                || kept[0] == kept[1]
                || kept[1] == kept[2]
                || kept[0] == kept[2]
            {
                self.dropped_faces += 1;
            } else {
                faces.push(kept);
            }
        }
        Ok(())
    }

    /// Number of points kept so far.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether no point was kept so far.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Validates and returns the view.
    pub fn finish(self) -> Result<RangeView, ViewError> {
        if self.points.len() < 3 {
            return Err(ViewError::TooFewPoints {
                valid: self.points.len(),
                invalid: self.invalid,
            });
        }
        let grid = match (self.pixels, self.grid_size) {
            (Some(pixels), Some([width, height])) => {
                for (index, &[u, v]) in pixels.iter().enumerate() {
                    if u >= width || v >= height {
                        return Err(ViewError::PixelOutOfRange {
                            index,
                            u,
                            v,
                            width,
                            height,
                        });
                    }
                }
                Some(Grid {
                    width,
                    height,
                    pixels,
                })
            }
            _ => None,
        };
        Ok(RangeView {
            name: self.name,
            kind: self.kind,
            points: self.points,
            grid,
            faces: self.faces,
            viewpoint: self.viewpoint,
            viewpoint_known: self.viewpoint_known,
            intrinsics: self.intrinsics,
            invalid: self.invalid,
            dropped_faces: self.dropped_faces,
            depth: self.depth,
        })
    }
}

/// Scattered points seen from the origin, as a view (for unit tests).
#[cfg(test)]
pub(crate) fn scattered(points: &[P3]) -> RangeView {
    ViewBuilder::from_points(InputKind::PlyPoints, [0.0; 3], points.to_vec())
        .finish()
        .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_faces_follow_dropped_vertices() {
        let mut b = ViewBuilder::new(InputKind::PlyMesh, [0.0; 3]);
        b.track_for_mesh();
        b.push([1.0, 0.0, 1.0]);
        b.push([f64::INFINITY, 0.0, 1.0]);
        b.push([0.0, 1.0, 1.0]);
        b.push([1.0, 1.0, 1.0]);
        b.push_face(0, &[0, 2, 3]).unwrap();
        b.push_face(1, &[0, 1, 2]).unwrap();
        b.push_face(2, &[0, 2, 2, 3]).unwrap(); // quad with a repeated vertex
        let err = b.push_face(3, &[0, 2, 9]).unwrap_err();
        assert!(matches!(
            err,
            ViewError::FaceIndexOutOfRange { vertex: 9, .. }
        ));
        let v = b.finish().unwrap();
        assert_eq!(v.faces.as_ref().unwrap(), &vec![[0, 1, 2], [0, 1, 2]]);
        assert_eq!(v.dropped_faces, 2);
        assert_eq!(v.invalid, 1);
    }

    #[test]
    fn too_few_points_is_an_error() {
        let mut b = ViewBuilder::new(InputKind::PlyPoints, [0.0; 3]);
        b.push([1.0, 0.0, 1.0]);
        b.push([0.0, 0.0, 0.0]);
        assert_eq!(
            b.finish().unwrap_err(),
            ViewError::TooFewPoints {
                valid: 1,
                invalid: 1
            }
        );
    }

    #[test]
    fn radial_and_planar_agree_on_axis() {
        let k = Intrinsics::from_hfov(101, 101, 60.0);
        let a = k.unproject_planar(50.0, 50.0, 2.0);
        let b = k.unproject_radial(50.0, 50.0, 2.0);
        assert!((a[2] - b[2]).abs() < 1e-12);
        let c = k.unproject_radial(0.0, 0.0, 2.0);
        let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        assert!((n - 2.0).abs() < 1e-12);
    }
}
