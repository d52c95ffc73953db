//! What a processed view is: the plain data the writers turn into files.

use serde::Serialize;

use crate::characterize::Features;
use crate::classify::{Class, Classification};
use crate::holes::{Detection, Hole};
use crate::view::{Projection, RangeView};

/// One hole with its characterization and class.
#[derive(Debug, Clone)]
pub struct HoleOutcome {
    /// The hole and its contour.
    pub hole: Hole,
    /// What characterization measured.
    pub features: Features,
    /// The decision.
    pub classification: Classification,
}

impl HoleOutcome {
    /// The label code used in the annotated PLY: 2 opening, 3 artifact,
    /// 4 unclassified.
    pub fn label_code(&self) -> u8 {
        match self.classification.class {
            Class::Opening => 2,
            Class::Artifact => 3,
            Class::Unclassified => 4,
        }
    }
}

/// Seconds spent on one view, per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ViewTimings {
    /// Reading and validating the input (the file's time, for each of its views).
    pub read: f64,
    /// Projection and triangulation.
    pub triangulate: f64,
    /// Spacing, long-edge rule, regions, contours.
    pub detect: f64,
    /// Characterization, summed over the view's contours (workers run in parallel).
    pub characterize: f64,
}

/// The triangulation of a view, summed up (the mesh itself is not kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshStats {
    /// The triangulation domain used.
    pub projection: Projection,
    /// Triangles of the triangulation (or mesh faces).
    pub triangles: usize,
    /// Points merged as exact 2D duplicates.
    pub duplicates: usize,
    /// Points behind the viewpoint, left out of the triangulation.
    pub unprojectable: usize,
    /// Mesh edges treated as boundary because they are non-manifold.
    pub nonmanifold_edges: usize,
    /// Median local spacing `h(v)`, 2D domain units.
    pub median_spacing: f64,
}

/// One processed view.
#[derive(Debug, Clone)]
pub struct ViewOutcome {
    /// The input view.
    pub view: RangeView,
    /// What the triangulation was.
    pub mesh: MeshStats,
    /// Kept faces, borders, counts (its `holes` are moved into `holes` below).
    pub detection: Detection,
    /// The holes, ordered by id.
    pub holes: Vec<HoleOutcome>,
    /// Time per stage.
    pub timings: ViewTimings,
}
