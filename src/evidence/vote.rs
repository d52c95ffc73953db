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

/// The depth gates of the view that votes: a measurement within `tol(d)` of
/// the surface depth `d` is a surface vote, one farther than `d + margin(d)` a
/// free-space vote.
#[derive(Clone, Copy)]
pub struct Gates<'a> {
    /// Depth tolerance at depth `d`.
    pub tol: &'a dyn Fn(f64) -> f64,
    /// Free-space margin at depth `d`.
    pub margin: &'a dyn Fn(f64) -> f64,
}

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

    /// Pixel `k`'s vote from a view that measured depth `measured` where the
    /// hole's surface would be at depth `d`: free space when the view saw
    /// farther than `d + margin(d)`, surface within `tol(d)` ([`Gates`]); returns whether
    /// it voted (never on a missing measurement).
    fn cast(&mut self, k: usize, measured: f64, d: f64, gates: &Gates) -> bool {
        if !measured.is_finite() {
            false
        } else if measured > d + (gates.margin)(d) {
            self.free[k] = true;
            true
        } else if (measured - d).abs() <= (gates.tol)(d) {
            self.surface[k] = true;
            true
        } else {
            false
        }
    }

    /// The votes of one view on every span pixel `k` whose surface depth `d`
    /// is known: `look(i, d)` says what the view measured for span pixel `i`
    /// and where it would see that surface (`(measured, depth)`, `None`:
    /// outside its image); returns whether it gave any.
    fn cast_all(
        &mut self,
        span: &Span,
        gates: &Gates,
        mut look: impl FnMut(usize, f64) -> Option<(f64, f64)>,
    ) -> bool {
        let mut any = false;
        for (k, (&i, &d)) in span.pixels.iter().zip(&span.depth).enumerate() {
            if d.is_finite()
                && let Some((measured, d)) = look(i, d)
            {
                any |= self.cast(k, measured, d, gates);
            }
        }
        any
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
pub fn vote_self(map: &DepthMap, span: &Span, votes: &mut Votes, gates: &Gates) -> bool {
    votes.cast_all(span, gates, |i, d| Some((map.depth[i], d)))
}

/// A neighbour's votes: `to_neighbour` maps the hole's view frame to the
/// neighbour's; returns whether it gave any.
pub fn vote_neighbour(
    map: &DepthMap,
    span: &Span,
    neighbour: &DepthMap,
    to_neighbour: &Pose,
    votes: &mut Votes,
    gates: &Gates,
) -> bool {
    let w = map.width as usize;
    votes.cast_all(span, gates, |i, d| {
        let x = map.camera.unproject((i % w) as f64, (i / w) as f64, d);
        let (j, dn) = neighbour.look_up(to_neighbour.apply(x))?;
        Some((neighbour.depth[j], dn))
    })
}
