//! Characterization of one hole contour (paper sections 3 and 4, SPEC
//! "Characterization"): curve derivatives, torsion and tangent-angle entropies, and
//! the context shape index of the surface around the hole.
//!
//! Every function here is a plain function over plain data; the pipeline calls
//! [`characterize`] once per contour, from a pool of workers.

use serde::{Deserialize, Serialize};

use crate::view::P3;

/// Parameters of the characterization stage. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Half-width of the derivative window: 2q+1 contour points (default 4).
    pub q: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { q: 4 }
    }
}

/// The kept surface of one view, indexed for radius and k-nearest queries.
/// Built once per view and shared (read-only) by every contour of that view.
#[derive(Debug)]
pub struct Surface {
    /// Kept-surface points, in the input's frame.
    pub points: Vec<P3>,
}

impl Surface {
    /// Indexes `points`.
    pub fn new(points: Vec<P3>) -> Surface {
        Surface { points }
    }
}

/// What characterization measured for one contour.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Features {
    /// Conditional entropy of the torsion sequence, `S_tau`.
    pub torsion_entropy: Option<f64>,
    /// Conditional entropy of the tangent-angle sequence, `S_T`.
    pub tangent_entropy: Option<f64>,
    /// Size-weighted context shape index `SI` (eq. 5); `None` when undefined.
    pub shape_index: Option<f64>,
    /// Why the contour could not be characterized (too short, ...).
    pub reason: Option<String>,
}

/// Characterizes one closed contour (`contour[i]` to `contour[i+1]`, cyclic).
pub fn characterize(contour: &[P3], surface: &Surface, viewpoint: P3, params: &Params) -> Features {
    let _ = (contour, surface, viewpoint, params);
    Features {
        reason: Some("characterization not implemented yet".into()),
        ..Features::default()
    }
}
