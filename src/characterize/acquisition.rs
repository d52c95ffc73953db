//! How the sensor acquired the surface around a hole (issue #13): cues of
//! organized views that hold on real sensors, measured on lines across the hole
//! in the view's pixel grid.
//!
//! Along each line across the hole, every place where the line passes from one
//! measured sample to the next through the hole is a *crossing*: a **gap** when
//! pixels between them measured nothing, a **step** when two neighbouring
//! samples lie at different depths (the long-edge rule cut the triangles between
//! them). Each end is on the hole's *rim* (its contour) or not (an island seen
//! inside it).
//!
//! * **Continuity across the hole** (`continuity`, over the gaps). The surface on
//!   each side is extended across the gap (a straight line through the last few
//!   measured samples, in inverse depth for pinhole views, where a plane is
//!   linear in the pixel coordinates, in range otherwise) and compared with what
//!   the other side measured. A dropout on dark, shiny or grazing material inside
//!   a continuous surface continues; an occlusion shadow lies between two
//!   surfaces at different depths. The tolerance is three times the larger of the
//!   pixel footprint and the noise of the side fits, so it holds whatever the
//!   range, and without a viewpoint: a 19 mm step on a Cyberware grid of 0.5 mm
//!   cells is 38 footprints, whereas a 2 % range tolerance from a viewpoint
//!   assumed 2 m away never sees it.
//! * **Depth steps** (`step_share`, over all crossings) and where the far side
//!   is (`far_rim`, over the crossings with a step: the share whose farther end
//!   is on the rim). An occluder in front of the surface the hole lies on (a
//!   shadow, a band beside a silhouette) has the far end on the rim; an opening
//!   with a surface seen through it has the far end inside, on the island.
//! * **Emitter geometry.** A structured-light projector, a time-of-flight emitter
//!   or the second camera of a stereo pair sits at a baseline `b` from the camera
//!   (camera coordinates). A surface point it cannot see returns nothing: the
//!   shadow lies on the far surface beside a nearer occluder, and in the image the
//!   occluder is on the emitter's side of the shadow, along `(b_x, b_y)`, with a
//!   width of `|(f_x b_x, f_y b_y)| (1/z_near - 1/z_far)` pixels. With a baseline,
//!   the lines run along that direction; over the gaps with a step,
//!   `shadow_side` is the share whose nearer side is the emitter's, `shadow_fit`
//!   the share that also has the far end on the rim and the predicted width
//!   (within `[0.4 w - 1, 1.4 w + 2]` pixels: real sensors fatten near edges by a
//!   few pixels, which narrows their shadows), and `shadow_width` the median log
//!   ratio of observed to predicted width (plus one pixel each) over the gaps on
//!   the emitter's side. Without a baseline the lines run along rows and
//!   columns and the emitter cues are `None`.
//! * **Incidence.** `|cos|` of the angle between the rim's plane (PCA of the
//!   contour points) and the line of sight to its centroid: grazing surfaces
//!   (small values) return nothing at the far end of a sensor's range of angles.
//!
//! Plain functions over plain data: [`Raster::from_view`] once per organized
//! view, [`compute`] once per hole. Nothing here panics or returns a non-finite
//! number; a cue that cannot be measured is `None`.

use serde::Serialize;

use super::context;
use crate::geom::{dot, normalize, sub};
use crate::view::{P3, RangeView};

/// Samples on each side of a gap that its side lines are fitted to.
pub const SIDE_SAMPLES: usize = 4;

/// A side sample farther than this many pixels from the gap is not used.
pub const SIDE_REACH: f64 = 6.0;

/// Tolerance of the continuity test, in pixel footprints or side-fit noise
/// standard deviations (the larger).
pub const TOLERANCE_FACTOR: f64 = 3.0;

/// At most this many lines cross one hole (evenly spaced over its extent).
pub const MAX_LINES: usize = 256;

/// Gaps longer than this many pixels along a line are not crossings (the line
/// left the hole's neighbourhood).
pub const MAX_GAP: f64 = 2048.0;

/// An organized view's samples on its pixel grid.
#[derive(Debug, Clone)]
pub struct Raster {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Per pixel, row-major: the depth (planar `z` with intrinsics, else the range
    /// from the viewpoint), NaN where nothing was measured.
    pub depth: Vec<f32>,
    /// `(fx, fy)` of pinhole views: lines are fitted in inverse depth and the
    /// emitter's shadow width can be predicted; `None` for range grids.
    pub focal: Option<[f64; 2]>,
}

impl Raster {
    /// The raster of an organized view (`None` without a grid). Depth is `z`
    /// for views with intrinsics (their frame is the camera's), the range from
    /// the viewpoint otherwise.
    ///
    /// ```
    /// use lacuna::characterize::acquisition::Raster;
    /// use lacuna::view::{InputKind, Intrinsics, ViewBuilder};
    /// let k = Intrinsics::from_hfov(4, 3, 60.0);
    /// let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], 4, 3);
    /// b.intrinsics(k);
    /// for (u, v) in [(0, 0), (1, 0), (2, 0), (3, 2)] {
    ///     b.push_pixel(k.unproject_planar(u as f64, v as f64, 2.0), u, v);
    /// }
    /// let r = Raster::from_view(&b.finish().unwrap()).unwrap();
    /// assert_eq!(r.depth.len(), 12);
    /// assert_eq!(r.depth[11], 2.0); // (3, 2): planar depth
    /// assert!(r.depth[4].is_nan()); // (0, 1): nothing measured
    /// ```
    pub fn from_view(view: &RangeView) -> Option<Raster> {
        let grid = view.grid.as_ref()?;
        let (w, h) = (grid.width as usize, grid.height as usize);
        let mut depth = vec![f32::NAN; w.checked_mul(h)?];
        let pinhole = view.intrinsics.is_some();
        for (p, px) in view.points.iter().zip(&grid.pixels) {
            let (u, v) = (px[0] as usize, px[1] as usize);
            if u >= w || v >= h {
                continue;
            }
            let d = if pinhole {
                p[2]
            } else {
                crate::geom::dist(*p, view.viewpoint)
            };
            if d.is_finite() && d > 0.0 {
                depth[v * w + u] = d as f32;
            }
        }
        Some(Raster {
            width: grid.width,
            height: grid.height,
            depth,
            focal: view.intrinsics.map(|k| [k.fx, k.fy]),
        })
    }

    /// Depth at the nearest pixel of `p`, if measured.
    fn at(&self, p: [f64; 2]) -> Option<f64> {
        let (u, v) = (p[0].round(), p[1].round());
        if u < 0.0 || v < 0.0 || u >= f64::from(self.width) || v >= f64::from(self.height) {
            return None;
        }
        let d = self.depth[v as usize * self.width as usize + u as usize];
        d.is_finite().then_some(f64::from(d))
    }
}

/// The cues of one hole (`None`: not measurable).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct AcquisitionCues {
    /// Share of the gaps across which the surface continues.
    pub continuity: Option<f64>,
    /// Share of the crossings with a depth step (one side nearer).
    pub step_share: Option<f64>,
    /// Share of the steps whose farther end is on the rim.
    pub far_rim: Option<f64>,
    /// Share of the gaps with a step whose nearer side is the emitter's (needs a
    /// baseline).
    pub shadow_side: Option<f64>,
    /// Share of the gaps with a step that are the emitter's shadow on the rim's
    /// surface: nearer side the emitter's, far end on the rim, the predicted
    /// width (needs a baseline and intrinsics).
    pub shadow_fit: Option<f64>,
    /// Median `ln((w + 1) / (w_pred + 1))` over the gaps with a step on the
    /// emitter's side.
    pub shadow_width: Option<f64>,
    /// `|cos|` between the rim plane's normal and the line of sight.
    pub incidence: Option<f64>,
    /// Crossings measured.
    pub crossings: usize,
}

/// One gap along a line: the last sample before it (`a`) and the first after
/// it (`b`), at line positions `ta < tb`.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// Depth extrapolated from side a to b, minus the depth at b, relative, and
    /// the same from b to a: both positive when b is farther than a's surface.
    delta: f64,
    /// Absolute tolerance over the depth at the nearer end, relative.
    tol: f64,
    /// Depths at a and b.
    za: f64,
    zb: f64,
    /// Missing pixels between a and b along the line (0: a step between
    /// neighbours).
    width: f64,
    /// Whether the farther end lies on the hole's rim (its contour).
    far_on_rim: bool,
}

/// A straight line fit `q = alpha + beta t` (least squares), and its residual
/// variance; a single sample gives a constant.
fn line_fit(samples: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = samples.len() as f64;
    if samples.is_empty() {
        return None;
    }
    let mt = samples.iter().map(|s| s.0).sum::<f64>() / n;
    let mq = samples.iter().map(|s| s.1).sum::<f64>() / n;
    let stt: f64 = samples.iter().map(|s| (s.0 - mt).powi(2)).sum();
    let stq: f64 = samples.iter().map(|s| (s.0 - mt) * (s.1 - mq)).sum();
    let beta = if samples.len() >= 3 && stt > 0.0 {
        stq / stt
    } else {
        0.0
    };
    let alpha = mq - beta * mt;
    let var = if samples.len() >= 3 {
        samples
            .iter()
            .map(|s| (s.1 - alpha - beta * s.0).powi(2))
            .sum::<f64>()
            / (n - 2.0)
    } else {
        0.0
    };
    (alpha.is_finite() && beta.is_finite() && var.is_finite()).then_some((alpha, beta, var))
}

/// Whether `p` lies inside the closed polygon `poly` (even-odd rule).
fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let (Some(&first), Some(&last)) = (poly.first(), poly.last()) else {
        return false;
    };
    let edges = poly.windows(2).map(|e| (e[0], e[1]));
    let mut c = false;
    for (a, b) in edges.chain(std::iter::once((last, first))) {
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

/// Samples of `raster` along the line `origin + t dir`, `t` in `[t0, t1]` at
/// unit steps: `(t, depth)` of the measured ones.
fn samples_along(
    raster: &Raster,
    origin: [f64; 2],
    dir: [f64; 2],
    t0: f64,
    t1: f64,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut t = t0;
    let mut last: Option<(i64, i64)> = None;
    while t <= t1 {
        let p = [origin[0] + t * dir[0], origin[1] + t * dir[1]];
        let key = (p[0].round() as i64, p[1].round() as i64);
        if last != Some(key) {
            last = Some(key);
            if let Some(d) = raster.at(p) {
                out.push((t, d));
            }
        }
        t += 1.0;
    }
    out
}

/// The crossings of one line: gaps between successive measured samples (a gap
/// of missing pixels, or a depth step between neighbours) whose middle lies
/// inside the hole's polygon.
fn line_crossings(
    raster: &Raster,
    poly: &[[f64; 2]],
    rim: &std::collections::HashSet<(i64, i64)>,
    origin: [f64; 2],
    dir: [f64; 2],
    span: (f64, f64),
    footprint: &dyn Fn(f64) -> f64,
) -> Vec<Crossing> {
    let reach = SIDE_REACH + SIDE_SAMPLES as f64;
    let s = samples_along(raster, origin, dir, span.0 - reach, span.1 + reach);
    let inverse = raster.focal.is_some();
    let q = |d: f64| if inverse { 1.0 / d } else { d };
    let mut out = Vec::new();
    for i in 0..s.len().saturating_sub(1) {
        let (ta, za) = s[i];
        let (tb, zb) = s[i + 1];
        let gap = tb - ta - 1.0;
        let mid = (ta + tb) / 2.0;
        let near = za.min(zb);
        let h = footprint(near);
        if gap < 0.5 && (za - zb).abs() <= TOLERANCE_FACTOR * h {
            continue; // neighbours on one surface: no gap here
        }
        if gap > MAX_GAP {
            continue;
        }
        // Last, as the costliest test (the whole polygon): most successive
        // samples are neighbours on one surface.
        if !inside(poly, [origin[0] + mid * dir[0], origin[1] + mid * dir[1]]) {
            continue;
        }
        // Side samples: up to SIDE_SAMPLES contiguous ones before a, after b.
        let before: Vec<(f64, f64)> = s[..=i]
            .iter()
            .rev()
            .take_while(|x| ta - x.0 <= SIDE_REACH)
            .take(SIDE_SAMPLES)
            .map(|&(t, d)| (t, q(d)))
            .collect();
        let after: Vec<(f64, f64)> = s[i + 1..]
            .iter()
            .take_while(|x| x.0 - tb <= SIDE_REACH)
            .take(SIDE_SAMPLES)
            .map(|&(t, d)| (t, q(d)))
            .collect();
        let (Some(fa), Some(fb)) = (line_fit(&before), line_fit(&after)) else {
            continue;
        };
        let depth = |x: f64| if inverse { 1.0 / x } else { x };
        let za_hat = depth(fb.0 + fb.1 * ta); // b's surface extended to a
        let zb_hat = depth(fa.0 + fa.1 * tb); // a's surface extended to b
        // Positive when b lies behind a's surface (and a in front of b's).
        let d1 = (zb - zb_hat) / near;
        let d2 = (za_hat - za) / near;
        let delta = if d1.is_finite() && d2.is_finite() {
            (d1 + d2) / 2.0
        } else {
            (zb - za) / near
        };
        // Side-fit noise in depth units (inverse depth: dz = z^2 dq).
        let sd = |f: (f64, f64, f64), z: f64| {
            let s = f.2.sqrt();
            if inverse { s * z * z } else { s }
        };
        let noise = sd(fa, za).max(sd(fb, zb));
        let tol = TOLERANCE_FACTOR * h.max(noise) / near;
        let pixel = |t: f64| {
            let p = [origin[0] + t * dir[0], origin[1] + t * dir[1]];
            (p[0].round() as i64, p[1].round() as i64)
        };
        let far = if zb > za { tb } else { ta };
        if delta.is_finite() && tol.is_finite() {
            out.push(Crossing {
                delta,
                tol,
                za,
                zb,
                width: gap.max(0.0),
                far_on_rim: rim.contains(&pixel(far)),
            });
        }
    }
    out
}

/// Lines across the polygon along `dir`, spaced one pixel apart (at most
/// [`MAX_LINES`]), with the span of line positions covering the polygon.
fn lines(poly: &[[f64; 2]], dir: [f64; 2]) -> Vec<([f64; 2], (f64, f64))> {
    let normal = [-dir[1], dir[0]];
    let proj = |p: &[f64; 2], d: [f64; 2]| p[0] * d[0] + p[1] * d[1];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut tlo, mut thi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in poly {
        lo = lo.min(proj(p, normal));
        hi = hi.max(proj(p, normal));
        tlo = tlo.min(proj(p, dir));
        thi = thi.max(proj(p, dir));
    }
    if !(lo.is_finite() && hi.is_finite() && tlo.is_finite() && thi.is_finite()) {
        return Vec::new();
    }
    let count = ((hi - lo).floor() as usize + 1).clamp(1, MAX_LINES);
    let step = if count > 1 {
        (hi - lo) / (count - 1) as f64
    } else {
        0.0
    };
    (0..count)
        .map(|k| {
            let c = lo + step * k as f64;
            ([normal[0] * c, normal[1] * c], (tlo, thi))
        })
        .collect()
}

/// The cues of one hole of an organized view: `contour_px` its contour in
/// pixel coordinates, `contour` the same points in 3D, `viewpoint` the sensor,
/// `baseline` the emitter's position relative to the camera (camera
/// coordinates), if known.
///
/// ```
/// use lacuna::characterize::acquisition::{compute, Raster};
/// // A wall at 3 m, a plate at 1.5 m over columns 40 and up; the projector 7.5 cm
/// // to the right (+x) casts the plate's shadow on the wall left of it:
/// // 300 * 0.075 * (1/1.5 - 1/3) = 7.5 pixels wide (columns 33-39 measure nothing).
/// let (w, h) = (64u32, 32u32);
/// let mut depth = vec![3.0f32; (w * h) as usize];
/// for v in 0..h {
///     for u in 0..w {
///         let i = (v * w + u) as usize;
///         if u >= 40 { depth[i] = 1.5 } else if u >= 33 && (9..24).contains(&v) { depth[i] = f32::NAN }
///     }
/// }
/// let r = Raster { width: w, height: h, depth, focal: Some([300.0, 300.0]) };
/// // The hole's contour: the measured pixels around the band, a loop.
/// let mut px: Vec<[f64; 2]> = (8..=24).map(|v| [32.0, v as f64]).collect();
/// px.extend((33..=39).map(|u| [u as f64, 24.0]));
/// px.extend((8..=24).rev().map(|v| [40.0, v as f64]));
/// px.extend((33..=39).rev().map(|u| [u as f64, 8.0]));
/// let c3: Vec<[f64; 3]> = px.iter().map(|p| [p[0] / 100.0, p[1] / 100.0, 2.0]).collect();
/// let c = compute(&r, &px, &c3, [0.0; 3], Some([0.075, 0.0, 0.0]));
/// assert_eq!(c.shadow_side, Some(1.0));
/// assert_eq!(c.shadow_fit, Some(1.0));
/// assert_eq!(c.continuity, Some(0.0));
/// // The emitter on the other side could not have cast it.
/// let c = compute(&r, &px, &c3, [0.0; 3], Some([-0.075, 0.0, 0.0]));
/// assert_eq!(c.shadow_side, Some(0.0));
/// ```
pub fn compute(
    raster: &Raster,
    contour_px: &[[f64; 2]],
    contour: &[P3],
    viewpoint: P3,
    baseline: Option<P3>,
) -> AcquisitionCues {
    let mut c = AcquisitionCues {
        incidence: incidence(contour, viewpoint),
        ..AcquisitionCues::default()
    };
    let valid = contour_px.len() >= 3 && contour_px.iter().flatten().all(|v| v.is_finite());
    if !valid {
        return c;
    }
    // The pixel footprint at depth z: z / f for pinhole views, else the contour's
    // median 3D spacing (range grids: one cell).
    let mut spacing: Vec<f64> = (0..contour.len())
        .map(|i| crate::geom::dist(contour[i], contour[(i + 1) % contour.len()]))
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    spacing.sort_by(f64::total_cmp);
    let median_spacing = spacing.get(spacing.len() / 2).copied().unwrap_or(0.0);
    let focal = raster.focal;
    let footprint = move |z: f64| match focal {
        Some([fx, fy]) => z / fx.max(fy),
        None => median_spacing,
    };
    let emitter = baseline.and_then(|b| {
        let n = b[0].hypot(b[1]);
        (n > 0.0 && n.is_finite()).then(|| ([b[0] / n, b[1] / n], b))
    });
    let dirs: Vec<[f64; 2]> = match emitter {
        Some((e, _)) => vec![e],
        None => vec![[1.0, 0.0], [0.0, 1.0]],
    };
    let rim: std::collections::HashSet<(i64, i64)> = contour_px
        .iter()
        .map(|p| (p[0].round() as i64, p[1].round() as i64))
        .collect();
    let mut all = Vec::new();
    for dir in dirs {
        for (origin, span) in lines(contour_px, dir) {
            all.extend(line_crossings(
                raster, contour_px, &rim, origin, dir, span, &footprint,
            ));
        }
    }
    c.crossings = all.len();
    let step = |x: &Crossing| x.delta.abs() > x.tol;
    let gap = |x: &Crossing| x.width > 0.0;
    // The share of the crossings `of` that satisfy `f` (None when there are none).
    let share = |of: &dyn Fn(&Crossing) -> bool, f: &dyn Fn(&Crossing) -> bool| {
        let n = all.iter().filter(|x| of(x)).count();
        (n > 0).then(|| all.iter().filter(|x| of(x) && f(x)).count() as f64 / n as f64)
    };
    c.step_share = share(&|_| true, &step);
    c.continuity = share(&gap, &|x| !step(x));
    c.far_rim = share(&step, &|x| x.far_on_rim);
    if let Some((_, b)) = emitter {
        // Walking along +e, side b is the emitter's: its shadow has b nearer.
        let on_side = |x: &Crossing| x.delta < -x.tol;
        let gap_step = |x: &Crossing| gap(x) && step(x);
        c.shadow_side = share(&gap_step, &on_side);
        if let Some([fx, fy]) = focal {
            let disparity = (fx * b[0]).hypot(fy * b[1]);
            let predicted = |x: &Crossing| disparity * (1.0 / x.zb - 1.0 / x.za);
            c.shadow_fit = share(&gap_step, &|x| {
                let w = predicted(x);
                on_side(x) && x.far_on_rim && x.width >= 0.4 * w - 1.0 && x.width <= 1.4 * w + 2.0
            });
            let mut ratios: Vec<f64> = all
                .iter()
                .filter(|x| gap_step(x) && on_side(x))
                .map(|x| ((x.width + 1.0) / (predicted(x).max(0.0) + 1.0)).ln())
                .filter(|r| r.is_finite())
                .collect();
            ratios.sort_by(f64::total_cmp);
            c.shadow_width = ratios.get(ratios.len() / 2).copied();
        }
    }
    c
}

/// `|cos|` between the normal of the contour's PCA plane and the line of sight
/// from `viewpoint` to its centroid.
pub fn incidence(contour: &[P3], viewpoint: P3) -> Option<f64> {
    if contour.len() < 3 {
        return None;
    }
    let pca = context::pca(contour, viewpoint)?;
    let n = contour.len() as f64;
    let mut centroid = [0.0; 3];
    for p in contour {
        for k in 0..3 {
            centroid[k] += p[k] / n;
        }
    }
    let sight = normalize(sub(centroid, viewpoint))?;
    let c = dot(pca.normal, sight).abs();
    c.is_finite().then_some(c.min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_follows_the_even_odd_rule_edge_by_edge() {
        // The plain edge loop, with the closing edge by index: the same edges
        // in the same order, so the same parity bit for bit.
        let reference = |poly: &[[f64; 2]], p: [f64; 2]| {
            let n = poly.len();
            let mut c = false;
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                if (a[1] > p[1]) != (b[1] > p[1])
                    && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                {
                    c = !c;
                }
            }
            c
        };
        let mut rng = crate::synth::fixtures::Rng::new(14);
        let (mut ins, mut outs) = (0, 0);
        for n in [0usize, 1, 2, 3, 7, 40] {
            // A ragged star (concave) around (5, 5), on and off the lattice.
            let poly: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let t = i as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 1.0 + 3.0 * rng.next_f64();
                    [(5.0 + r * t.cos()).round(), 5.0 + r * t.sin()]
                })
                .collect();
            for _ in 0..500 {
                let p = [10.0 * rng.next_f64(), (10.0 * rng.next_f64()).round()];
                let got = inside(&poly, p);
                assert_eq!(got, reference(&poly, p), "{n} {p:?}");
                if got { ins += 1 } else { outs += 1 }
            }
        }
        assert!(ins > 100 && outs > 100, "{ins} inside, {outs} outside");
        // A unit square: a point inside, one outside, one left of it.
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(inside(&square, [0.5, 0.5]));
        assert!(!inside(&square, [1.5, 0.5]));
        assert!(!inside(&square, [-0.5, 0.5]));
    }

    /// A raster of `depth(u, v)` (NaN: missing), pinhole with focal `f`.
    fn raster(w: u32, h: u32, f: f64, depth: impl Fn(u32, u32) -> f64) -> Raster {
        let mut d = Vec::with_capacity((w * h) as usize);
        for v in 0..h {
            for u in 0..w {
                d.push(depth(u, v) as f32);
            }
        }
        Raster {
            width: w,
            height: h,
            depth: d,
            focal: Some([f, f]),
        }
    }

    fn circle(c: [f64; 2], r: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / n as f64;
                [c[0] + r * t.cos(), c[1] + r * t.sin()]
            })
            .collect()
    }

    fn lift(px: &[[f64; 2]], z: f64) -> Vec<P3> {
        px.iter()
            .map(|p| [p[0] * z / 300.0, p[1] * z / 300.0, z])
            .collect()
    }

    #[test]
    fn a_dropout_on_a_slanted_plane_continues_across() {
        // A plane whose inverse depth is linear in u: 1/z = 0.25 + 0.004 u,
        // z from 4 m down to 1.8 m, with a disk of missing pixels.
        let r = raster(140, 80, 300.0, |u, v| {
            let d = (f64::from(u) - 70.0).hypot(f64::from(v) - 40.0);
            if d < 15.0 {
                f64::NAN
            } else {
                1.0 / (0.25 + 0.004 * f64::from(u))
            }
        });
        let px = circle([70.0, 40.0], 15.5, 64);
        let c = compute(&r, &px, &lift(&px, 2.5), [0.0; 3], None);
        assert!(c.crossings > 40, "{c:?}");
        assert!(c.continuity.unwrap() > 0.95, "{c:?}");
        assert_eq!(c.shadow_side, None);
        // In range instead of inverse depth the slope still continues closely.
        let mut grid = r.clone();
        grid.focal = None;
        let c = compute(&grid, &px, &lift(&px, 2.5), [0.0; 3], None);
        assert!(c.continuity.unwrap() > 0.8, "{c:?}");
    }

    /// The pixels at distance `[r, r + 1.5)` from `c`, ordered by angle: the
    /// measured ring around a round hole, as a loop.
    fn ring(c: [f64; 2], r: f64) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        let k = (r + 2.0).ceil() as i64;
        for v in -k..=k {
            for u in -k..=k {
                let d = (u as f64).hypot(v as f64);
                if d >= r && d < r + 1.5 {
                    out.push([c[0] + u as f64, c[1] + v as f64]);
                }
            }
        }
        out.sort_by(|a, b| {
            let t = |p: &[f64; 2]| (p[1] - c[1]).atan2(p[0] - c[0]);
            t(a).total_cmp(&t(b))
        });
        out
    }

    #[test]
    fn an_opening_onto_a_far_wall_has_the_far_side_inside() {
        // Plate at 2 m with a disk opening onto a wall at 4 m; the projector at
        // +x 10 cm: the plate's right rim casts a shadow band on the wall inside
        // the opening, 300 * 0.1 * (1/2 - 1/4) = 7.5 px wide, left of the rim.
        let (cx, cy, rad) = (60.0, 40.0, 20.0);
        let r = raster(120, 80, 300.0, |u, v| {
            let (x, y) = (f64::from(u) - cx, f64::from(v) - cy);
            if x.hypot(y) >= rad {
                return 2.0;
            }
            let right = (rad * rad - y * y).sqrt();
            if x > right - 7.5 { f64::NAN } else { 4.0 }
        });
        let px = ring([cx, cy], rad);
        let c = compute(&r, &px, &lift(&px, 2.0), [0.0; 3], Some([0.1, 0.0, 0.0]));
        assert!(c.step_share.unwrap() > 0.9, "{c:?}");
        // The gaps are the band, on the emitter's side of the plate's rim, with
        // the predicted width; but it falls on the wall seen through the
        // opening, not on the rim's surface: not the rim's shadow.
        assert!(c.shadow_side.unwrap() > 0.9, "{c:?}");
        assert!(c.shadow_width.unwrap().abs() < 0.3, "{c:?}");
        assert!(c.shadow_fit.unwrap() < 0.1, "{c:?}");
        assert!(c.far_rim.unwrap() < 0.1, "{c:?}");
    }

    #[test]
    fn an_object_and_its_shadow_on_the_wall_fit_the_baseline() {
        // A disk at 1.5 m in front of a wall at 3 m; the projector at +x 7.5 cm:
        // its shadow on the wall, 7.5 px wide, left of it. The hole (removed
        // triangles and missing pixels) surrounds the disk, an island.
        let (cx, cy, rad) = (60.0, 40.0, 12.0);
        let shift = 300.0 * 0.075 * (1.0 / 1.5 - 1.0 / 3.0);
        let r = raster(120, 80, 300.0, |u, v| {
            let (x, y) = (f64::from(u) - cx, f64::from(v) - cy);
            if x.hypot(y) < rad {
                1.5
            } else if (x + shift).hypot(y) < rad {
                f64::NAN // the projector's rays to these wall points hit the disk
            } else {
                3.0
            }
        });
        // The rim: the wall pixels next to the disk or the band, in angle order
        // around their middle.
        let wall = |u: i64, v: i64| r.at([u as f64, v as f64]).is_some_and(|z| z > 2.0);
        let mut px: Vec<[f64; 2]> = Vec::new();
        for v in 1..79i64 {
            for u in 1..119i64 {
                let next = [(u - 1, v), (u + 1, v), (u, v - 1), (u, v + 1)];
                if wall(u, v) && next.iter().any(|&(a, b)| !wall(a, b)) {
                    px.push([u as f64, v as f64]);
                }
            }
        }
        let mid = [cx - shift / 2.0, cy];
        px.sort_by(|a, b| {
            let t = |p: &[f64; 2]| (p[1] - mid[1]).atan2(p[0] - mid[0]);
            t(a).total_cmp(&t(b))
        });
        let c = compute(&r, &px, &lift(&px, 3.0), [0.0; 3], Some([0.075, 0.0, 0.0]));
        assert!(c.shadow_fit.unwrap() > 0.9, "{c:?}");
        assert!(c.far_rim.unwrap() > 0.9, "{c:?}");
        assert_eq!(c.continuity, Some(0.0));
    }

    #[test]
    fn incidence_is_one_facing_the_sensor_and_small_at_grazing() {
        let px = circle([0.0, 0.0], 1.0, 32);
        let frontal: Vec<P3> = px.iter().map(|p| [p[0], p[1], 5.0]).collect();
        assert!((incidence(&frontal, [0.0; 3]).unwrap() - 1.0).abs() < 1e-9);
        let grazing: Vec<P3> = px.iter().map(|p| [p[0], 0.05 * p[1], 5.0 + p[1]]).collect();
        assert!(incidence(&grazing, [0.0; 3]).unwrap() < 0.2);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let r = raster(8, 8, 300.0, |_, _| f64::NAN);
        let c = compute(&r, &[[1.0, 1.0], [2.0, 2.0]], &[], [0.0; 3], None);
        assert_eq!(c.continuity, None);
        let px = circle([4.0, 4.0], 2.0, 12);
        let c = compute(&r, &px, &lift(&px, 1.0), [0.0; 3], Some([0.0; 3]));
        assert_eq!((c.crossings, c.continuity, c.shadow_side), (0, None, None));
        assert_eq!(line_fit(&[]), None);
    }
}
