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
    /// depth, whole)`; `all` the same for every candidate. Free space when the
    /// view saw farther than the farthest candidate by `margin(d)` (recorded
    /// at once), surface when it measured within `tol(d)` of any candidate
    /// ([`Gates`]), [`Cast::EdgeSurface`] when no such reading was whole
    /// (left to the caller); never a vote on a missing measurement.
    fn cast(
        &mut self,
        k: usize,
        far: Option<Look>,
        all: impl Iterator<Item = Option<Look>>,
        gates: &Gates,
    ) -> Cast {
        if let Some((measured, d, _)) = far
            && measured.is_finite()
            && measured > d + (gates.margin)(d)
        {
            self.free[k] = true;
            return Cast::Free;
        }
        let mut cast = Cast::Nothing;
        for (measured, d, whole) in all.flatten() {
            if measured.is_finite() && (measured - d).abs() <= (gates.tol)(d) {
                if whole {
                    return Cast::Surface;
                }
                cast = Cast::EdgeSurface;
            }
        }
        cast
    }

    /// The votes of one view on every span pixel `k`: `look(i, d)` says what
    /// the view measured for span pixel `i` and where it would see the
    /// surface at depth `d` of the hole's view ([`Look`], `None`: outside its
    /// image); returns whether it gave any. Free space must reach behind the
    /// farthest candidate surface ([`Span::farthest`]: the rim's far layer,
    /// not a membrane between the layers); surface may be on any, on the rim's
    /// band ([`Span::band`]) only where the view measured a whole surface.
    fn cast_all(
        &mut self,
        span: &Span,
        gates: &Gates,
        mut look: impl FnMut(usize, f64) -> Option<Look>,
    ) -> bool {
        let mut any = false;
        let margin = |d: f64| (gates.margin)(d).max(span.step_margin);
        let gates = &Gates {
            tol: gates.tol,
            margin: &margin,
        };
        // Surface readings beside an edge on the rim's band count only when
        // this view also gave a surface vote elsewhere in the hole (a whole
        // reading, or one off the band): the rim's own surface, re-read a
        // pixel off, gives only the former.
        let mut edge_band = Vec::new();
        let mut inner = false;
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
            let cast = self.cast(k, seen_far, all.into_iter(), gates);
            let surface = match cast {
                Cast::Surface => true,
                Cast::EdgeSurface if span.band[k] => {
                    edge_band.push(k);
                    false
                }
                Cast::EdgeSurface => true,
                Cast::Free | Cast::Nothing => false,
            };
            if surface {
                self.surface[k] = true;
                inner = true;
            }
            any |= surface || cast == Cast::Free;
        }
        if inner {
            for k in edge_band {
                self.surface[k] = true;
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

/// What a view measured for a point of the spanning surface: `(measured,
/// depth, whole)`: its reading at the point's pixel, the point's depth in it,
/// and whether the reading is on a whole surface ([`whole`]).
type Look = (f64, f64, bool);

/// Whether pixel `j` of `map` is inside a whole surface: its eight neighbours
/// all measured, none farther than `margin` behind it (a nearer neighbour is
/// an occluder in front of the surface, not its end). Beside a missing or a
/// farther reading, a registration error of a pixel, or the nearest-pixel
/// look-up alone, can put what the view measured of the hole's rim onto the
/// hole's spanning surface: a thin plate's cut-out, whose rim continues the
/// spanning plane and ends where the view sees through the cut-out.
fn whole(map: &DepthMap, j: usize, margin: &dyn Fn(f64) -> f64) -> bool {
    let (w, h) = (map.width as usize, map.height as usize);
    let (u, v) = (j % w, j / w);
    if u == 0 || v == 0 || u + 1 >= w || v + 1 >= h {
        return false;
    }
    let d = map.depth[j];
    let m = margin(d);
    [
        j - w - 1,
        j - w,
        j - w + 1,
        j - 1,
        j + 1,
        j + w - 1,
        j + w,
        j + w + 1,
    ]
    .iter()
    .all(|&q| map.depth[q] - d <= m)
}

/// What one reading says of a pixel of the spanning surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cast {
    /// Free space behind the surface.
    Free,
    /// Surface, read on a whole surface.
    Surface,
    /// Surface, read beside a depth edge or a missing reading.
    EdgeSurface,
    /// No vote.
    Nothing,
}

/// The hole's own view's votes on its measured region pixels; returns whether
/// it gave any.
pub fn vote_self(map: &DepthMap, span: &Span, votes: &mut Votes, gates: &Gates) -> bool {
    votes.cast_all(span, gates, |i, d| Some((map.depth[i], d, true)))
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
    let margin = gates.margin;
    votes.cast_all(span, gates, |i, d| {
        let x = map.camera.unproject((i % w) as f64, (i / w) as f64, d);
        let (j, dn) = neighbour.look_up(to_neighbour.apply(x))?;
        Some((neighbour.depth[j], dn, whole(neighbour, j, margin)))
    })
}
