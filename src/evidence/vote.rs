//! The votes of aligned views on a hole's spanning surface, pixel by pixel.
//!
//! Each point `X` of the spanning surface is moved into a neighbour's frame and
//! looked up in that neighbour's depth map (its own pixels: a per-pixel depth
//! buffer, no point search). With `d` the depth of `X` in the neighbour and `D`
//! what the neighbour measured at that pixel:
//!
//! * `D > d + margin`: the neighbour's ray passed through `X` and ended clearly
//!   behind it: free space at `X` (**seen through**);
//! * `|D - d| <= tol`: the neighbour measured surface at `X` (**surface seen**);
//! * otherwise (no reading, something in front of `X`, outside the image): no
//!   vote.
//!
//! The hole's own view votes the same way on the pixels of the region it
//! measured (the background a slot shows). A pixel with a free-space vote from
//! any view counts as seen through: Kinect fattens foreground edges, so a
//! neighbour's foreground can "fill" a slot it cannot hide (the notes'
//! measurement), while free space cannot be faked by a surface that is there.

use super::camera::DepthMap;
use super::span::Span;
use crate::pose::Pose;

/// The votes on one region.
#[derive(Debug, Clone, PartialEq)]
pub struct Votes {
    /// Some view measured surface at the pixel.
    pub surface: Vec<bool>,
    /// Some view saw through the pixel.
    pub free: Vec<bool>,
}

impl Votes {
    /// No votes yet for `n` pixels.
    pub fn new(n: usize) -> Votes {
        Votes {
            surface: vec![false; n],
            free: vec![false; n],
        }
    }

    /// Area-weighted shares `(surface_seen, seen_through, unobserved)`, pixels
    /// weighted by `weight[k]`; a free-space vote wins over a surface vote.
    pub fn shares(&self, weight: &[f64]) -> (f64, f64, f64) {
        let total: f64 = weight.iter().sum();
        if total <= 0.0 {
            return (0.0, 0.0, 1.0);
        }
        let (mut s, mut f) = (0.0, 0.0);
        for (k, w) in weight.iter().enumerate() {
            if self.free[k] {
                f += w;
            } else if self.surface[k] {
                s += w;
            }
        }
        let (s, f) = (s / total, f / total);
        (s, f, (1.0 - s - f).max(0.0))
    }
}

/// The hole's own view's votes on its measured region pixels; returns whether
/// it gave any.
pub fn vote_self(
    map: &DepthMap,
    span: &Span,
    votes: &mut Votes,
    tol: &dyn Fn(f64) -> f64,
    margin: &dyn Fn(f64) -> f64,
) -> bool {
    let mut any = false;
    for (k, (&i, &d)) in span.pixels.iter().zip(&span.depth).enumerate() {
        let measured = map.depth[i];
        if !measured.is_finite() || !d.is_finite() {
            continue;
        }
        if measured > d + margin(d) {
            votes.free[k] = true;
            any = true;
        } else if (measured - d).abs() <= tol(d) {
            votes.surface[k] = true;
            any = true;
        }
    }
    any
}

/// A neighbour's votes: `to_neighbour` maps the hole's view frame to the
/// neighbour's; returns whether it gave any.
pub fn vote_neighbour(
    map: &DepthMap,
    span: &Span,
    neighbour: &DepthMap,
    to_neighbour: &Pose,
    votes: &mut Votes,
    tol: &dyn Fn(f64) -> f64,
    margin: &dyn Fn(f64) -> f64,
) -> bool {
    let w = map.width as usize;
    let mut any = false;
    for (k, (&i, &d)) in span.pixels.iter().zip(&span.depth).enumerate() {
        if !d.is_finite() {
            continue;
        }
        let x = map.camera.unproject((i % w) as f64, (i / w) as f64, d);
        let y = to_neighbour.apply(x);
        let Some((px, dn)) = neighbour.camera.project(y) else {
            continue;
        };
        let Some(j) = neighbour.pixel_at(px) else {
            continue;
        };
        let measured = neighbour.depth[j];
        if !measured.is_finite() {
            continue;
        }
        if measured > dn + margin(dn) {
            votes.free[k] = true;
            any = true;
        } else if (measured - dn).abs() <= tol(dn) {
            votes.surface[k] = true;
            any = true;
        }
    }
    any
}
