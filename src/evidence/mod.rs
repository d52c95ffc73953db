//! Cross-view evidence: what aligned views of the same acquisition say is
//! inside each hole (`detect --poses`).
//!
//! Where another view measured surface on the hole's spanning surface, the hole
//! is lost data, an **artifact**; where another view's rays cross the spanning
//! surface and end clearly behind it, the hole is free space, an **opening**.
//! For each hole of an organized view:
//!
//! 1. the region and spanning surface ([`span`]): the pixels inside the contour,
//!    and a membrane pinned to the rim (near side free across a depth step);
//! 2. for every neighbour view ([`Plan::neighbours`]) whose frustum overlaps the
//!    view (at least [`Params::min_overlap`] of a sparse sample of the view's
//!    points project inside it, with its dataset pose): the neighbour's
//!    depth map, its pose refined by point-to-plane ICP ([`icp`]), and its votes
//!    ([`vote`]), pixel by pixel through its own depth buffer;
//! 3. the shares of the region's area ([`Evidence`]): `surface_seen`,
//!    `seen_through` (free space wins a pixel), `unobserved`; and the verdict
//!    ([`Params::verdict`]; `none` when fewer than [`Params::min_voted_pixels`]
//!    pixels got a vote).
//!
//! Neighbour views are read from their files when needed and dropped after: the
//! memory of a run does not grow with the number of views.
//!
//! Tolerances (depth images, Kinect-like): `tol(z) = 3 sigma(z) + 0.015 z` with
//! `sigma(z) = 1.5e-3 z^2` metres (the Kinect's disparity noise), the free-space
//! margin `max(tol(z), 0.05 z)`; measured on real 7-Scenes frames, results were
//! stable from `2 sigma + 1 %` to `3 sigma + 3 %`. Range grids (no metric depth
//! axis): `tol = 3 grid_noise + 2 spacing` and margin `10 spacing`, with the
//! view's measured cell spacing.

pub mod camera;
pub mod icp;
pub mod span;
pub mod vote;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::holes::Hole;
use crate::io::poses::{PoseError, PoseSource};
use crate::io::{Input, ReadParams};
use crate::outcome::{Evidence, Verdict};
use crate::pose::Pose;
use crate::view::RangeView;
use camera::{Camera, DepthMap};

/// Which views are each view's neighbours.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Neighbours {
    /// Every other posed view when there are at most [`AUTO_ALL_MAX`] of them
    /// (turntable scans), else the input-order offsets ±10, ±20, ±40 (a
    /// 30 Hz sequence: a third of a second to 1.3 s apart, where the parallax
    /// shows what a shadow hides; measured on 7-Scenes).
    Auto,
    /// Every other posed view.
    All,
    /// The views this many inputs before and after.
    Offsets(Vec<usize>),
}

/// Up to this many views, `auto` takes all of them as neighbours.
pub const AUTO_ALL_MAX: usize = 12;

/// The offsets of `auto` for longer sequences.
pub const AUTO_OFFSETS: [usize; 3] = [10, 20, 40];

/// Evidence parameters. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Neighbour views (default `auto`).
    pub neighbours: Neighbours,
    /// Depth images: noise `sigma(z) = a z^2`, `a` per metre (default 1.5e-3, Kinect).
    pub noise_quadratic: f64,
    /// Depth tolerance in noise sigmas (default 3).
    pub noise_sigmas: f64,
    /// Depth images: tolerance added per metre of depth (default 0.015: pose and
    /// edge errors).
    pub relative_tolerance: f64,
    /// Depth images: free-space margin, at least this share of the depth
    /// (default 0.05).
    pub free_margin: f64,
    /// Range grids: sensor noise sigma, scene units (default 2e-4: 0.2 mm,
    /// Cyberware 3030).
    pub grid_noise: f64,
    /// Range grids: cell spacings added to the tolerance (default 2).
    pub grid_tolerance_spacings: f64,
    /// Range grids: the free-space margin in cell spacings (default 10).
    pub grid_free_spacings: f64,
    /// ICP iterations refining each neighbour's pose (default 15; 0: dataset
    /// poses as they are).
    pub icp_iterations: usize,
    /// ICP uses every n-th pixel in both directions (default 4).
    pub icp_stride: usize,
    /// A neighbour is used when at least this share of the view's sampled points
    /// project inside its image (default 0.1).
    pub min_overlap: f64,
    /// Artifact when `surface_seen` reaches this share (default 0.5)...
    pub artifact_surface: f64,
    /// ...and `seen_through` stays below this one (default 0.1).
    pub artifact_max_through: f64,
    /// Opening when `seen_through` reaches this share (default 0.3).
    pub opening_through: f64,
    /// No verdict from fewer pixels with a vote (default 3).
    pub min_voted_pixels: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            neighbours: Neighbours::Auto,
            noise_quadratic: 1.5e-3,
            noise_sigmas: 3.0,
            relative_tolerance: 0.015,
            free_margin: 0.05,
            grid_noise: 2e-4,
            grid_tolerance_spacings: 2.0,
            grid_free_spacings: 10.0,
            icp_iterations: 15,
            icp_stride: 4,
            min_overlap: 0.1,
            artifact_surface: 0.5,
            artifact_max_through: 0.1,
            opening_through: 0.3,
            min_voted_pixels: 3,
        }
    }
}

impl Params {
    /// The verdict of shares: `opening` when `seen_through >= opening_through`;
    /// `artifact` when `surface_seen >= artifact_surface` and `seen_through <
    /// artifact_max_through`; else `none`.
    ///
    /// ```
    /// use lacuna::evidence::Params;
    /// use lacuna::outcome::Verdict;
    /// let p = Params::default();
    /// assert_eq!(p.verdict(0.9, 0.0), Verdict::Artifact);
    /// assert_eq!(p.verdict(0.2, 0.6), Verdict::Opening);
    /// assert_eq!(p.verdict(0.1, 0.05), Verdict::None);
    /// ```
    pub fn verdict(&self, surface_seen: f64, seen_through: f64) -> Verdict {
        if seen_through >= self.opening_through {
            Verdict::Opening
        } else if surface_seen >= self.artifact_surface && seen_through < self.artifact_max_through
        {
            Verdict::Artifact
        } else {
            Verdict::None
        }
    }

    /// The depth tolerance of a camera at `depth` (`spacing`: a grid's cells).
    fn tolerance(&self, camera: &Camera) -> impl Fn(f64) -> f64 + '_ {
        let grid = match camera {
            Camera::Grid(g) => Some(g.spacing),
            Camera::Pinhole(_) => None,
        };
        move |z: f64| match grid {
            Some(s) => self.noise_sigmas * self.grid_noise + self.grid_tolerance_spacings * s,
            None => self.noise_sigmas * self.noise_quadratic * z * z + self.relative_tolerance * z,
        }
    }

    /// The free-space margin of a camera at `depth`.
    fn margin(&self, camera: &Camera) -> impl Fn(f64) -> f64 + '_ {
        let tol = self.tolerance(camera);
        let grid = match camera {
            Camera::Grid(g) => Some(g.spacing),
            Camera::Pinhole(_) => None,
        };
        move |z: f64| match grid {
            Some(s) => tol(z).max(self.grid_free_spacings * s),
            None => tol(z).max(self.free_margin * z),
        }
    }

    /// Checks the ranges (`name = value: why` on failure).
    pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
        type Rule = (fn(f64) -> bool, &'static str);
        const POSITIVE: Rule = (|v| v.is_finite() && v > 0.0, "must be positive");
        const NON_NEGATIVE: Rule = (
            |v| v.is_finite() && v >= 0.0,
            "must be a non-negative number",
        );
        const SHARE: Rule = (|v| (0.0..=1.0).contains(&v), "must be a share in [0, 1]");
        for (n, v, (ok, why)) in [
            ("evidence.noise_sigmas", self.noise_sigmas, POSITIVE),
            (
                "evidence.grid_free_spacings",
                self.grid_free_spacings,
                POSITIVE,
            ),
            (
                "evidence.noise_quadratic",
                self.noise_quadratic,
                NON_NEGATIVE,
            ),
            (
                "evidence.relative_tolerance",
                self.relative_tolerance,
                NON_NEGATIVE,
            ),
            ("evidence.free_margin", self.free_margin, NON_NEGATIVE),
            ("evidence.grid_noise", self.grid_noise, NON_NEGATIVE),
            (
                "evidence.grid_tolerance_spacings",
                self.grid_tolerance_spacings,
                NON_NEGATIVE,
            ),
            ("evidence.min_overlap", self.min_overlap, SHARE),
            ("evidence.artifact_surface", self.artifact_surface, SHARE),
            (
                "evidence.artifact_max_through",
                self.artifact_max_through,
                SHARE,
            ),
            ("evidence.opening_through", self.opening_through, SHARE),
        ] {
            if !ok(v) {
                return Err((n, v, why));
            }
        }
        if self.icp_stride == 0 {
            return Err(("evidence.icp_stride", 0.0, "must be at least 1"));
        }
        if let Neighbours::Offsets(o) = &self.neighbours
            && (o.is_empty() || o.contains(&0))
        {
            return Err(("evidence.neighbours", 0.0, "offsets must be positive"));
        }
        Ok(())
    }
}

/// The posed inputs of a run: what [`Plan::evidence`] needs besides the view.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Each input's file and camera-to-world pose, in run order.
    pub views: Vec<(PathBuf, Pose)>,
}

impl Plan {
    /// The pose of every input from `source`; an input without a pose (or read
    /// from standard input) is an error.
    pub fn new(inputs: &[Input], source: &PoseSource) -> Result<Plan, PoseError> {
        let mut views = Vec::with_capacity(inputs.len());
        for i in inputs {
            let Input::Path(p) = i else {
                return Err(PoseError::Missing {
                    path: "-".into(),
                    input: "-".into(),
                    message: "standard input has no file name to match a pose".into(),
                });
            };
            views.push((p.clone(), source.pose_for(p)?));
        }
        Ok(Plan { views })
    }

    /// The neighbours of view `i`, nearest in input order first.
    ///
    /// ```
    /// use lacuna::evidence::{Neighbours, Plan};
    /// use lacuna::pose::Pose;
    /// let plan = Plan { views: (0..50).map(|k| (format!("{k}.png").into(), Pose::IDENTITY)).collect() };
    /// assert_eq!(plan.neighbours(15, &Neighbours::Auto), vec![5, 25, 35]);
    /// assert_eq!(plan.neighbours(0, &Neighbours::Offsets(vec![1])), vec![1]);
    /// ```
    pub fn neighbours(&self, i: usize, rule: &Neighbours) -> Vec<usize> {
        let n = self.views.len();
        let offsets: Vec<usize> = match rule {
            Neighbours::All => (1..n).collect(),
            Neighbours::Auto if n <= AUTO_ALL_MAX => (1..n).collect(),
            Neighbours::Auto => AUTO_OFFSETS.to_vec(),
            Neighbours::Offsets(o) => o.clone(),
        };
        let mut out = Vec::new();
        for o in offsets {
            for j in [i.checked_sub(o), i.checked_add(o).filter(|&j| j < n)]
                .into_iter()
                .flatten()
            {
                if j != i && !out.contains(&j) {
                    out.push(j);
                }
            }
        }
        out
    }

    /// The evidence for each of `holes` of `view` (input `i` of the run): `None`
    /// for a hole whose region is empty, and for every hole of a view without a
    /// pixel grid.
    pub fn evidence(
        &self,
        i: usize,
        view: &RangeView,
        holes: &[Hole],
        read: &ReadParams,
        params: &Params,
    ) -> Vec<Option<Evidence>> {
        let none = || vec![None; holes.len()];
        if holes.is_empty() || i >= self.views.len() {
            return none();
        }
        let Some(map) = DepthMap::from_view(view) else {
            return none();
        };
        let tol = params.tolerance(&map.camera);
        let margin = params.margin(&map.camera);
        let grid = view.grid.as_ref();
        let spans: Vec<Option<span::Span>> = holes
            .iter()
            .map(|h| {
                let g = grid?;
                let contour: Vec<[u32; 2]> =
                    h.contour.iter().map(|&k| g.pixels[k as usize]).collect();
                let px = span::region(&contour, map.width, map.height);
                span::span(&map, px, &margin)
            })
            .collect();
        let mut votes: Vec<Option<vote::Votes>> = spans
            .iter()
            .map(|s| s.as_ref().map(|s| vote::Votes::new(s.pixels.len())))
            .collect();
        let mut sources: Vec<Vec<String>> = vec![Vec::new(); holes.len()];
        let own_name = file_name(&self.views[i].0);
        let own_gates = vote::Gates {
            tol: &tol,
            margin: &margin,
        };
        for (k, s) in spans.iter().enumerate() {
            if let (Some(s), Some(v)) = (s, votes[k].as_mut())
                && vote::vote_self(&map, s, v, &own_gates)
            {
                sources[k].push(own_name.clone());
            }
        }
        let pose_i = self.views[i].1;
        let sample = overlap_sample(&map);
        for j in self.neighbours(i, &params.neighbours) {
            let (path, pose_j) = &self.views[j];
            let init = pose_j.inverse().compose(&pose_i);
            // Cheap frustum check with this view's own camera for depth images
            // (the run reads every input with the same parameters).
            if map.camera.is_pinhole()
                && overlap(&sample, &map, &map.camera, &init) < params.min_overlap
            {
                continue;
            }
            let Ok(mut read_views) = crate::io::read_views(&Input::Path(path.clone()), read) else {
                continue;
            };
            if read_views.is_empty() {
                continue;
            }
            let other = read_views.swap_remove(0);
            drop(read_views);
            let Some(nmap) = DepthMap::from_view(&other) else {
                continue;
            };
            drop(other);
            if overlap(&sample, &nmap, &nmap.camera, &init) < params.min_overlap {
                continue;
            }
            let ntol = params.tolerance(&nmap.camera);
            let nmargin = params.margin(&nmap.camera);
            let gates = vote::Gates {
                tol: &ntol,
                margin: &nmargin,
            };
            let pose = if params.icp_iterations > 0 {
                icp::refine(
                    &map,
                    &nmap,
                    init,
                    params.icp_iterations,
                    params.icp_stride,
                    &ntol,
                )
                .pose
            } else {
                init
            };
            let name = file_name(path);
            for (k, s) in spans.iter().enumerate() {
                if let (Some(s), Some(v)) = (s, votes[k].as_mut())
                    && vote::vote_neighbour(&map, s, &nmap, &pose, v, &gates)
                {
                    sources[k].push(name.clone());
                }
            }
        }
        spans
            .iter()
            .zip(votes)
            .zip(sources)
            .map(|((s, v), views)| {
                let (s, v) = (s.as_ref()?, v?);
                let weight: Vec<f64> = match map.camera {
                    // A pixel's area grows with the square of its depth.
                    Camera::Pinhole(_) => s.depth.iter().map(|d| d * d).collect(),
                    Camera::Grid(_) => vec![1.0; s.pixels.len()],
                };
                let (surface_seen, seen_through, unobserved) = v.shares(&weight);
                let voted = (0..s.pixels.len())
                    .filter(|&k| v.free[k] || v.surface[k])
                    .count();
                let verdict = if voted < params.min_voted_pixels {
                    Verdict::None
                } else {
                    params.verdict(surface_seen, seen_through)
                };
                Some(Evidence {
                    views,
                    pixels: s.pixels.len(),
                    surface_seen,
                    seen_through,
                    unobserved,
                    verdict,
                })
            })
            .collect()
    }
}

fn file_name(p: &std::path::Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// About a thousand measured points of the view, spread over its pixels.
fn overlap_sample(map: &DepthMap) -> Vec<crate::view::P3> {
    let measured = map.points.iter().filter(|p| !p[0].is_nan()).count();
    let step = (measured / 1000).max(1);
    map.points
        .iter()
        .filter(|p| !p[0].is_nan())
        .step_by(step)
        .copied()
        .collect()
}

/// The share of `sample` (view frame) that projects inside `target`'s image
/// through `camera`, moved by `to_target`.
fn overlap(
    sample: &[crate::view::P3],
    target: &DepthMap,
    camera: &Camera,
    to_target: &Pose,
) -> f64 {
    if sample.is_empty() {
        return 0.0;
    }
    let inside = sample
        .iter()
        .filter(|&&p| {
            camera
                .project(to_target.apply(p))
                .and_then(|(px, _)| target.pixel_at(px))
                .is_some()
        })
        .count();
    inside as f64 / sample.len() as f64
}
