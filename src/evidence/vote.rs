//! The votes of aligned views on a hole's spanning surface, pixel by pixel.
//!
//! Each point `X` of the spanning surface is moved into a neighbour's frame and
//! looked up in that neighbour's depth map (its own pixels: a per-pixel depth
//! buffer, no point search). With `d` the depth of `X` in the neighbour and `D`
//! what the neighbour measured at that pixel:
//!
//! * `D > d + margin`: the neighbour's ray passed through `X` and ended clearly
//!   behind it: free space at `X` (**seen through**); `X` is the farthest of
//!   the spanning surface's candidates at the pixel (the membrane and the rim's
//!   own layers, [`Span::layers`]), so a shadow whose rim is a near layer (legs)
//!   beside a far one (the floor) is seen through only behind the far layer,
//!   and behind a stepped rim only past its far side ([`Span::far_floor`]);
//! * `|D - d| <= tol`: the neighbour measured surface at `X`, on any candidate
//!   (**surface seen**);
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

    /// Pixel `k`'s vote from a view: `far` is what it measured where the
    /// farthest candidate of the spanning surface would be, `(measured,
    /// depth)`; `near` the same for every candidate. Free space when the view
    /// saw farther than the farthest candidate by `margin(d)`, surface when it
    /// measured within `tol(d)` of any candidate ([`Gates`]); returns whether
    /// it voted (never on a missing measurement).
    fn cast(
        &mut self,
        k: usize,
        far: Option<(f64, f64)>,
        all: impl Iterator<Item = Option<(f64, f64)>>,
        gates: &Gates,
    ) -> bool {
        if let Some((measured, d)) = far
            && measured.is_finite()
            && measured > d + (gates.margin)(d)
        {
            self.free[k] = true;
            return true;
        }
        for (measured, d) in all.flatten() {
            if measured.is_finite() && (measured - d).abs() <= (gates.tol)(d) {
                self.surface[k] = true;
                return true;
            }
        }
        false
    }

    /// The votes of one view on every span pixel `k`: `look(i, d)` says what
    /// the view measured for span pixel `i` and where it would see the
    /// surface at depth `d` of the hole's view (`(measured, depth)`, `None`:
    /// outside its image); returns whether it gave any. Free space must reach
    /// behind the farthest candidate surface ([`Span::farthest`]: the rim's
    /// far layer, not a membrane between the layers); surface may be on any.
    fn cast_all(
        &mut self,
        span: &Span,
        gates: &Gates,
        mut look: impl FnMut(usize, f64) -> Option<(f64, f64)>,
    ) -> bool {
        let mut any = false;
        let margin = |d: f64| (gates.margin)(d).max(span.step_margin);
        let gates = &Gates {
            tol: gates.tol,
            margin: &margin,
        };
        for (k, &i) in span.pixels.iter().enumerate() {
            let far = span.farthest(k);
            if !far.is_finite() {
                continue;
            }
            let seen_far = look(i, far);
            let mut all = [None; 3];
            for (slot, d) in all.iter_mut().zip(span.candidates(k)) {
                *slot = if d == far { seen_far } else { look(i, d) };
            }
            any |= self.cast(k, seen_far, all.into_iter(), gates);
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
