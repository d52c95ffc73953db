//! Selective repair of depth images (`--fill`): the artifact holes of an
//! organized view get depths, the openings, the border regions and everything
//! else keep what the sensor measured (or did not).
//!
//! Which pixels. A hole's pixels are the invalid pixels strictly inside its
//! contour (its polygon in pixel coordinates, islands cut out, even-odd rule). Only holes
//! classified `artifact` are filled; with [`Params::fill_small`] also the
//! regions whose contour had fewer than `min_contour` points. Openings,
//! unclassified holes, border regions and invalid pixels inside kept triangles
//! are left as they are, so every pixel outside a filled hole keeps its raw value.
//!
//! How, by cause ([`Mode`]). Depths are interpolated in inverse depth `q = 1/z`
//! (a plane is linear in the pixel coordinates there). The *ring* of a hole is
//! the measured pixels within [`RING`] pixels of it (Chebyshev), its *rim* the
//! ring's pixels next to the hole. When the rim lies on two depth layers (an
//! Otsu split of its `q` separated by more than [`LAYER_GAP`]) and the
//! acquisition cue `continuity` says the surface does not continue across the
//! hole (below [`CONTINUITY`], or not measured), the hole is a shadow beside a
//! depth step: the surface seen there is the far one, so only the far layer
//! counts ([`Mode::FarSide`]). Otherwise the hole is a dropout in a continuous
//! surface and its whole rim counts ([`Mode::Membrane`]). A surface is fitted
//! (least squares, in `q`) to the ring pixels that count: a quadric for a
//! dropout, which the rim surrounds (the context surface's curvature), a plane
//! for a shadow, which it extends beyond the far rim. The depth inside is that
//! surface plus a harmonic (membrane) correction taking the residuals of the
//! rim pixels that count as boundary values (Dirichlet), with no condition
//! toward the other pixels (Neumann): a dropout's fill meets its whole rim, a
//! shadow's fill is the far surface extended under the occluder. The harmonic
//! correction is solved by successive over-relaxation.
//!
//! Plain functions over plain data: [`fill_view`] over a [`ViewOutcome`],
//! [`fill`] over a depth raster and pixel polygons.

pub mod mesh;

use serde::{Deserialize, Serialize};

use crate::outcome::{Class, ViewOutcome};

/// Measured pixels within this many pixels of a hole (Chebyshev) form its ring,
/// which the plane is fitted to.
pub const RING: usize = 3;

/// The rim lies on two depth layers when the mean inverse depths of its two
/// Otsu classes differ by more than this share of the far one's.
pub const LAYER_GAP: f64 = 0.05;

/// A hole on two layers is a shadow (filled from its far side) when its
/// `continuity` cue is below this (or not measured).
pub const CONTINUITY: f64 = 0.5;

/// The relaxation stops when no inverse depth moves by more than this in a
/// sweep (1/m; 1e-7 is 0.4 micrometre at 2 m).
pub const TOLERANCE: f64 = 1e-7;

/// Fill parameters. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Also fill the regions whose contour had fewer than `min_contour` points
    /// (default false: they are left invalid).
    pub fill_small: bool,
    /// Close the artifact holes of the annotated PLY with new faired
    /// triangles ([`mesh::fill_mesh`]; default false: the PLY holds the kept
    /// triangles only).
    pub mesh: bool,
}

pub use crate::outcome::{FillMode as Mode, FilledRegion as RegionFill};

/// One region to fill: its loops in pixel coordinates (the contour first, then
/// its islands) and the cue that decides the mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The hole id (`None`: a region under `min_contour`).
    pub hole: Option<u32>,
    /// Closed loops `[u, v]`; a pixel is inside when it is inside an odd number.
    pub loops: Vec<Vec<[f64; 2]>>,
    /// Share of the gaps across which the surface continues, if measured.
    pub continuity: Option<f64>,
    /// Whether to fill it (false: its pixels are only kept from the others).
    pub repair: bool,
    /// Whether a see-through gap is withheld (`see_through`) rather than
    /// filled: [`fill_view`] always; false only to measure what the guard
    /// withholds.
    pub guard: bool,
}

/// The fill of one view.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DepthFill {
    /// `(pixel index v * width + u, depth)` of every filled pixel, in pixel
    /// order; the depth in the raster's units.
    pub values: Vec<(u32, f64)>,
    /// The regions, in the order given.
    pub regions: Vec<RegionFill>,
}

/// The fill of an organized view's artifact holes (and, with `fill_small`, its
/// small regions): `None` when the view has no pixel grid. Depths are in the
/// raster of the raw image's decoded values (metres as stored: planar or radial).
pub fn fill_view(o: &ViewOutcome, params: &Params) -> Option<DepthFill> {
    let grid = o.view.grid.as_ref()?;
    let (w, h) = (grid.width as usize, grid.height as usize);
    let n = w.checked_mul(h)?;
    let pixel = |i: &u32| {
        let p = grid.pixels[*i as usize];
        [f64::from(p[0]), f64::from(p[1])]
    };
    let to_loop = |l: &Vec<u32>| l.iter().map(pixel).collect::<Vec<_>>();
    let loops_of = |h: &crate::holes::Hole| {
        std::iter::once(&h.contour)
            .chain(&h.islands)
            .map(to_loop)
            .collect()
    };
    let mut regions: Vec<Region> = o
        .holes
        .iter()
        .map(|h| Region {
            hole: Some(h.hole.id),
            loops: loops_of(&h.hole),
            continuity: h.features.get("continuity"),
            repair: h.classification.class == Class::Artifact,
            guard: true,
        })
        .collect();
    regions.extend(o.detection.small_regions.iter().map(|l| Region {
        hole: None,
        loops: vec![to_loop(l)],
        continuity: None,
        repair: params.fill_small,
        guard: true,
    }));
    let scale = shadow_scale(o);
    match &o.view.depth {
        // A depth image is decoded only where the fill looks: the regions'
        // pixels, their rings and the invalid pixels reached from the border.
        Some(src) if src.image.samples.len() == n => {
            let at = |i: usize| {
                src.decoding
                    .metres(src.image.samples.get(i))
                    .unwrap_or(f64::NAN)
            };
            Some(fill_raster(&at, grid.width, grid.height, &regions, scale))
        }
        _ => {
            let mut depth = vec![f64::NAN; n];
            for (p, px) in o.view.points.iter().zip(&grid.pixels) {
                let d = crate::geom::dist(*p, o.view.viewpoint);
                if let Some(slot) = depth.get_mut(px[1] as usize * w + px[0] as usize) {
                    *slot = d;
                }
            }
            Some(fill_shadowed(
                &depth,
                grid.width,
                grid.height,
                &regions,
                scale,
            ))
        }
    }
}

/// The view's shadow geometry for [`fill_shadowed`]: focal length x emitter
/// baseline (pixels x metres, `|(fx bx, fy by)|`), when the view is a depth
/// image whose emitter is known ([`ViewOutcome::emitter`], the one the
/// acquisition cues used: `--baseline`, else the file's `emitter` attribute, as
/// `lacuna synth` writes it, else the `--sensor` preset's baseline); `None`
/// otherwise.
pub fn shadow_scale(o: &ViewOutcome) -> Option<f64> {
    match (&o.view.depth, o.view.intrinsics, o.emitter) {
        (Some(_), Some(k), Some(b)) => Some((k.fx * b[0]).hypot(k.fy * b[1])).filter(|s| *s > 0.0),
        _ => None,
    }
}

/// Fills the regions to `repair` of the `width x height` raster `depth`
/// (row-major, NaN or non-positive: not measured). Every region owns the
/// invalid pixels inside it (a pixel inside several belongs to the first):
/// strictly inside for a region to repair, on its contour too for one to keep
/// (a pixel under a kept edge of an opening stays as it is); a region to repair also takes the unowned invalid pixels up to
/// [`GROW`] pixels from its own, unless they connect to the image border.
///
/// ```
/// use lacuna::fill::{fill, Mode, Region};
/// // A tilted plane, 1/z = 0.4 + 0.002 u, with a square dropout.
/// let (w, h) = (40u32, 30u32);
/// let plane = |u: usize| 1.0 / (0.4 + 0.002 * u as f64);
/// let mut depth: Vec<f64> = (0..(w * h) as usize).map(|i| plane(i % 40)).collect();
/// for v in 10..20 {
///     for u in 15..25 {
///         depth[v * 40 + u] = f64::NAN;
///     }
/// }
/// let square = vec![[14.0, 9.0], [25.0, 9.0], [25.0, 20.0], [14.0, 20.0]];
/// let r = Region { hole: Some(0), loops: vec![square], continuity: Some(1.0), repair: true, guard: true };
/// let f = fill(&depth, w, h, &[r]);
/// assert_eq!(f.regions[0].mode, Mode::Membrane);
/// assert_eq!(f.values.len(), 100);
/// for (i, z) in f.values {
///     assert!((z - plane(i as usize % 40)).abs() < 1e-6);
/// }
/// ```
pub fn fill(depth: &[f64], width: u32, height: u32, regions: &[Region]) -> DepthFill {
    fill_shadowed(depth, width, height, regions, None)
}

/// [`fill`], and with `shadow_scale` (focal length x horizontal emitter
/// baseline, pixels x metres: the sensor's shadow geometry) the pixels of a `far_side` region
/// beyond the width of a cast shadow take the near layer's surface (they are the
/// occluder's own, unlit or at grazing incidence).
pub fn fill_shadowed(
    depth: &[f64],
    width: u32,
    height: u32,
    regions: &[Region],
    shadow_scale: Option<f64>,
) -> DepthFill {
    fill_raster(&|i| depth[i], width, height, regions, shadow_scale)
}

/// The depth of pixel `i` (row-major; NaN or non-positive: not measured).
type Raster<'a> = &'a dyn Fn(usize) -> f64;

/// [`fill_shadowed`] over a raster read pixel by pixel, only where needed.
fn fill_raster(
    depth: Raster,
    width: u32,
    height: u32,
    regions: &[Region],
    shadow_scale: Option<f64>,
) -> DepthFill {
    let (w, h) = (width as usize, height as usize);
    let valid = |i: usize| {
        let z = depth(i);
        z.is_finite() && z > 0.0
    };
    // Owner (region index + 1) of every invalid pixel strictly inside a region.
    let mut owner = vec![0u32; w * h];
    let mut own: Vec<Vec<usize>> = Vec::with_capacity(regions.len());
    for (k, region) in regions.iter().enumerate() {
        let mut pixels = Vec::new();
        for i in inside_pixels(&region.loops, w, h, !region.repair) {
            if !valid(i) && owner[i] == 0 {
                owner[i] = k as u32 + 1;
                pixels.push(i);
            }
        }
        own.push(pixels);
    }
    // Invalid pixels outside every region reached from the image border: the
    // border regions, never filled.
    let free = |i: usize, owner: &[u32]| !valid(i) && owner[i] == 0;
    let mut border = vec![false; w * h];
    // The image's edge pixels (rows 0 and h-1, columns 0 and w-1).
    let mut stack: Vec<usize> = (0..w)
        .chain((w * h.saturating_sub(1)..w * h).filter(|_| h > 1))
        .chain((1..h.saturating_sub(1)).flat_map(|v| [v * w, v * w + w - 1]))
        .collect();
    while let Some(i) = stack.pop() {
        if border[i] || !free(i, &owner) {
            continue;
        }
        border[i] = true;
        stack.extend(neighbours4(i, w, h).into_iter().flatten());
    }
    let mut out = DepthFill::default();
    for (k, region) in regions.iter().enumerate() {
        if !region.repair {
            continue;
        }
        // The region grows by up to GROW pixels into invalid pixels no region
        // owns (under the kept triangles along its contour), never into a
        // border region.
        let mut pixels = std::mem::take(&mut own[k]);
        let mut front = pixels.clone();
        for _ in 0..GROW {
            let mut next = Vec::new();
            for &i in &front {
                for j in neighbours4(i, w, h).into_iter().flatten() {
                    if free(j, &owner) && !border[j] {
                        owner[j] = k as u32 + 1;
                        next.push(j);
                    }
                }
            }
            pixels.extend_from_slice(&next);
            front = next;
        }
        pixels.sort_unstable();
        let (mode, values) = fill_region(depth, w, h, &pixels, region, shadow_scale);
        out.regions.push(RegionFill {
            hole: region.hole,
            mode,
            pixels: pixels.len(),
            filled: values.len(),
        });
        out.values.extend(values);
    }
    out.values.sort_by_key(|v| v.0);
    out
}

/// A region grows by at most this many pixels into the invalid pixels next to
/// it that no region owns: those under a kept triangle along its contour (the
/// long-edge rule keeps edges up to `alpha = 3` spacings).
pub const GROW: usize = 3;

/// The 4-neighbours of pixel `i` inside the image.
fn neighbours4(i: usize, w: usize, h: usize) -> [Option<usize>; 4] {
    let (u, v) = (i % w, i / w);
    [
        (u > 0).then(|| i - 1),
        (u + 1 < w).then(|| i + 1),
        (v > 0).then(|| i - w),
        (v + 1 < h).then(|| i + w),
    ]
}

/// Pixels closer than this to a loop's edge along a scanline are on it.
const EDGE: f64 = 1e-9;

/// The pixels (row-major indices) inside an odd number of `loops`: scanlines
/// through pixel centres, crossings half-open in `v`; strictly inside, or with
/// `closed` also the pixels on an edge.
fn inside_pixels(loops: &[Vec<[f64; 2]>], w: usize, h: usize, closed: bool) -> Vec<usize> {
    let pts = loops.iter().flatten();
    let (mut v0, mut v1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        v0 = v0.min(p[1]);
        v1 = v1.max(p[1]);
    }
    if !(v0.is_finite() && v1.is_finite()) || h == 0 || w == 0 {
        return Vec::new();
    }
    let rows = (v0.ceil().max(0.0) as usize)..=(v1.floor().min((h - 1) as f64) as usize);
    let last = (w - 1) as f64;
    let mut out = Vec::new();
    let mut xs = Vec::new();
    let span = |v: usize, a: f64, b: f64, out: &mut Vec<usize>| {
        let (a, b) = (a.max(0.0), b.min(last));
        if a <= b {
            out.extend((a as usize..=b as usize).map(|u| v * w + u));
        }
    };
    for v in rows {
        let y = v as f64;
        xs.clear();
        for l in loops {
            let n = l.len();
            for k in 0..n {
                let (a, b) = (l[k], l[(k + 1) % n]);
                if (a[1] > y) != (b[1] > y) {
                    xs.push(a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
                } else if closed && a[1] == y && b[1] == y {
                    span(v, a[0].min(b[0]).ceil(), a[0].max(b[0]).floor(), &mut out);
                }
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            if closed {
                span(
                    v,
                    (pair[0] - EDGE).ceil(),
                    (pair[1] + EDGE).floor(),
                    &mut out,
                );
            } else {
                // strictly inside: a pixel on the contour is not the hole's
                span(
                    v,
                    (pair[0] + EDGE).floor() + 1.0,
                    (pair[1] - EDGE).ceil() - 1.0,
                    &mut out,
                );
            }
        }
    }
    if closed {
        out.sort_unstable();
        out.dedup();
    }
    out
}

/// A ring pixel: index, inverse depth, whether it touches the hole.
#[derive(Debug, Clone, Copy)]
struct RingPixel {
    index: usize,
    q: f64,
    rim: bool,
}

/// The bounding box `[u0, v0, u1, v1]` (inclusive) of `pixels` grown by `r`,
/// clipped to the image.
fn bbox(pixels: &[usize], w: usize, h: usize, r: usize) -> [usize; 4] {
    let (mut u0, mut v0, mut u1, mut v1) = (usize::MAX, usize::MAX, 0, 0);
    for &i in pixels {
        let (u, v) = (i % w, i / w);
        (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
    }
    [
        u0.saturating_sub(r),
        v0.saturating_sub(r),
        (u1 + r).min(w - 1),
        (v1 + r).min(h - 1),
    ]
}

/// The measured pixels within [`RING`] of `pixels`.
fn ring(depth: Raster, w: usize, h: usize, pixels: &[usize]) -> Vec<RingPixel> {
    if pixels.is_empty() {
        return Vec::new();
    }
    // Chebyshev distance to the nearest pixel of the region, over its box
    // grown by RING (u8::MAX: farther).
    let [u0, v0, u1, v1] = bbox(pixels, w, h, RING);
    let bw = u1 - u0 + 1;
    let mut dist = vec![u8::MAX; bw * (v1 - v0 + 1)];
    let r = RING as i64;
    for &i in pixels {
        let (u, v) = ((i % w) as i64, (i / w) as i64);
        for y in (v - r).max(v0 as i64)..=(v + r).min(v1 as i64) {
            for x in (u - r).max(u0 as i64)..=(u + r).min(u1 as i64) {
                let d = (x - u).abs().max((y - v).abs()) as u8;
                let slot = &mut dist[(y as usize - v0) * bw + (x as usize - u0)];
                *slot = (*slot).min(d);
            }
        }
    }
    let mut out = Vec::new();
    for (k, &d) in dist.iter().enumerate() {
        if d == u8::MAX || d == 0 {
            continue;
        }
        let index = (v0 + k / bw) * w + u0 + k % bw;
        let z = depth(index);
        if z.is_finite() && z > 0.0 {
            out.push(RingPixel {
                index,
                q: 1.0 / z,
                rim: d == 1,
            });
        }
    }
    out
}

/// The inverse depth separating the rim's far layer from its near one, when
/// the rim lies on two layers.
fn layer_split(ring: &[RingPixel]) -> Option<f64> {
    let mut q: Vec<f64> = ring.iter().filter(|p| p.rim).map(|p| p.q).collect();
    if q.len() < 4 {
        return None;
    }
    q.sort_by(f64::total_cmp);
    let n = q.len();
    let total: f64 = q.iter().sum();
    let (mut best, mut at) = (f64::NEG_INFINITY, 0);
    let mut left = 0.0;
    for k in 1..n {
        left += q[k - 1];
        let (a, b) = (k as f64, (n - k) as f64);
        let (ma, mb) = (left / a, (total - left) / b);
        let between = a * b * (ma - mb).powi(2);
        if between > best {
            best = between;
            at = k;
        }
    }
    let far = q[..at].iter().sum::<f64>() / at as f64;
    let near = q[at..].iter().sum::<f64>() / (n - at) as f64;
    (near - far > LAYER_GAP * far).then(|| (q[at - 1] + q[at]) / 2.0)
}

/// Whether the rim's near layer (inverse depth at or above `split`) stands in
/// front of the far layer's surface: the plane fitted to the far layer's ring,
/// extended under the near rim, lies behind it there by more than
/// [`LAYER_GAP`] on average. A rim that only spans a depth gradient (a long crack
/// across a slanted floor: its near end and far end split apart) fails: the far
/// end's plane runs on to the near end.
fn steps_in_front(ring: &[RingPixel], w: usize, split: f64) -> bool {
    let far: Vec<(f64, f64, f64)> = ring
        .iter()
        .filter(|p| p.q < split)
        .map(|p| ((p.index % w) as f64, (p.index / w) as f64, p.q))
        .collect();
    let Some(plane) = surface(&far, false) else {
        return false;
    };
    let (mut gap, mut n) = (0.0, 0usize);
    for p in ring.iter().filter(|p| p.rim && p.q >= split) {
        let behind = plane((p.index % w) as f64, (p.index / w) as f64);
        gap += (p.q - behind) / behind.abs().max(f64::MIN_POSITIVE);
        n += 1;
    }
    n > 0 && gap / n as f64 > LAYER_GAP
}

/// Whether a region with islands is a see-through gap: the rim along its
/// outer contour lies on one depth layer (no Otsu split of it separated by
/// [`LAYER_GAP`]) and the rim around its islands, the surface measured inside
/// it, lies farther behind that by more than [`LAYER_GAP`]: background seen
/// through an opening of the near surface. Its invalid pixels are the
/// background the sensor missed through the gap (out of range, or in the
/// rim's own shadow), not a surface to close, whatever the region's class. A
/// shadow's outer rim is on two layers, a dropout's islands are on its own
/// surface: neither is caught.
fn sees_through(ring: &[RingPixel], outer: &[Vec<[f64; 2]>], w: usize, h: usize) -> bool {
    let within = inside_pixels(outer, w, h, false);
    let (island, around): (Vec<RingPixel>, Vec<RingPixel>) = ring
        .iter()
        .filter(|p| p.rim)
        .partition(|p| within.binary_search(&p.index).is_ok());
    if island.len() < 4 || around.len() < 4 || layer_split(&around).is_some() {
        return false;
    }
    let mean = |v: &[RingPixel]| v.iter().map(|p| p.q).sum::<f64>() / v.len() as f64;
    let (near, far) = (mean(&around), mean(&island));
    near - far > LAYER_GAP * far
}

/// Least-squares surface in inverse depth through the samples `(u, v, q)`: a
/// plane `q = c0 + c1 du + c2 dv`, or with `quadric` also `c3 du^2 + c4 du dv +
/// c5 dv^2` (`du`, `dv` centred and scaled by the samples' extent), with a
/// small ridge on every term but the constant, so that a line of samples gives
/// no slope across it.
fn surface(samples: &[(f64, f64, f64)], quadric: bool) -> Option<impl Fn(f64, f64) -> f64 + use<>> {
    let n = samples.len() as f64;
    if samples.is_empty() {
        return None;
    }
    let (mut su, mut sv) = (0.0, 0.0);
    for &(u, v, _) in samples {
        su += u;
        sv += v;
    }
    let (u0, v0) = (su / n, sv / n);
    let extent = samples
        .iter()
        .map(|&(u, v, _)| (u - u0).abs().max((v - v0).abs()))
        .fold(1.0f64, f64::max);
    let terms = if quadric { 6 } else { 3 };
    let basis = move |u: f64, v: f64| {
        let (x, y) = ((u - u0) / extent, (v - v0) / extent);
        [1.0, x, y, x * x, x * y, y * y]
    };
    let mut a = nalgebra::DMatrix::<f64>::zeros(terms, terms);
    let mut b = nalgebra::DVector::<f64>::zeros(terms);
    for &(u, v, q) in samples {
        let f = basis(u, v);
        for i in 0..terms {
            b[i] += f[i] * q;
            for j in 0..terms {
                a[(i, j)] += f[i] * f[j];
            }
        }
    }
    for i in 1..terms {
        a[(i, i)] += 1e-4 * n;
    }
    let c = a.lu().solve(&b)?;
    let c: Vec<f64> = c.iter().copied().collect();
    c.iter()
        .all(|x| x.is_finite())
        .then_some(move |u: f64, v: f64| {
            let f = basis(u, v);
            c.iter().zip(f).map(|(c, f)| c * f).sum::<f64>()
        })
}

/// Fills one region's `pixels`: the mode and the `(index, depth)` values.
fn fill_region(
    depth: Raster,
    w: usize,
    h: usize,
    pixels: &[usize],
    region: &Region,
    shadow_scale: Option<f64>,
) -> (Mode, Vec<(u32, f64)>) {
    let continuity = region.continuity;
    let ring = ring(depth, w, h, pixels);
    if region.guard && region.loops.len() > 1 && sees_through(&ring, &region.loops[..1], w, h) {
        return (Mode::SeeThrough, Vec::new());
    }
    let split = layer_split(&ring)
        .filter(|_| continuity.is_none_or(|c| c < CONTINUITY))
        .filter(|&t| steps_in_front(&ring, w, t));
    let mode = if split.is_some() {
        Mode::FarSide
    } else {
        Mode::Membrane
    };
    let counts = |p: &RingPixel| split.is_none_or(|t| p.q < t);
    let used: Vec<&RingPixel> = ring.iter().filter(|p| counts(p)).collect();
    let uv = |i: usize| ((i % w) as f64, (i / w) as f64);
    let samples: Vec<(f64, f64, f64)> = used
        .iter()
        .map(|p| {
            let (u, v) = uv(p.index);
            (u, v, p.q)
        })
        .collect();
    let Some(fit) = surface(&samples, mode == Mode::Membrane) else {
        return (mode, Vec::new());
    };
    let (qmin, qmax) = used.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.q), hi.max(p.q))
    });
    // Boundary residuals of the rim pixels that count.
    let mut fixed = std::collections::HashMap::new();
    for p in used.iter().filter(|p| p.rim) {
        let (u, v) = uv(p.index);
        fixed.insert(p.index, p.q - fit(u, v));
    }
    let residual = membrane(pixels, w, h, &fixed);
    let near = match (split, shadow_scale) {
        (Some(t), Some(scale)) => occluder_side(&ring, pixels, w, h, t, scale),
        _ => None,
    };
    let values = pixels
        .iter()
        .zip(residual)
        .enumerate()
        .filter_map(|(k, (&i, r))| {
            let (u, v) = uv(i);
            let q = match &near {
                Some((side, near_fit, lo, hi)) if side[k] => near_fit(u, v).clamp(*lo, *hi),
                _ => (fit(u, v) + r).clamp(0.5 * qmin, 2.0 * qmax),
            };
            let z = 1.0 / q;
            (z.is_finite() && z > 0.0).then_some((i as u32, z))
        })
        .collect();
    (mode, values)
}

/// Pixels of a shadow region wider than its cast shadow can be: the sensor's
/// emitter casts a shadow `shadow_scale (q_near - q_far)` pixels wide beside a
/// depth step (`shadow_scale` = focal length x baseline, pixels x metres), so a
/// pixel farther than that (plus [`SHADOW_SLACK`]) from the far rim in
/// 4-neighbour steps through the region (a cast shadow's pixel has one within
/// that width along its row) lies on the occluder's own surface
/// (unlit, or seen at grazing incidence). Returns which pixels, and the plane
/// fitted to the near layer's ring that fills them (with its clamp range);
/// `None` when no pixel is beyond the width or the near ring is too small.
#[allow(clippy::type_complexity)]
fn occluder_side(
    ring: &[RingPixel],
    pixels: &[usize],
    w: usize,
    h: usize,
    split: f64,
    shadow_scale: f64,
) -> Option<(Vec<bool>, Box<dyn Fn(f64, f64) -> f64>, f64, f64)> {
    let mean = |near: bool| {
        let q: Vec<f64> = ring
            .iter()
            .filter(|p| p.rim && (p.q >= split) == near)
            .map(|p| p.q)
            .collect();
        (!q.is_empty()).then(|| q.iter().sum::<f64>() / q.len() as f64)
    };
    let width = shadow_scale * (mean(true)? - mean(false)?) + SHADOW_SLACK;
    // Breadth-first 4-neighbour steps from the far rim into the region: a cast
    // shadow pixel has a far-rim pixel within `width` along its row, so a pixel
    // farther than that in steps cannot be one.
    let [u0, v0, u1, v1] = bbox(pixels, w, h, 1);
    let bw = u1 - u0 + 1;
    let inside_box = |j: usize| {
        let (u, v) = (j % w, j / w);
        (u0..=u1).contains(&u) && (v0..=v1).contains(&v)
    };
    let at = |j: usize| (j / w - v0) * bw + (j % w - u0);
    let mut slot = vec![u32::MAX; bw * (v1 - v0 + 1)];
    for (k, &i) in pixels.iter().enumerate() {
        slot[at(i)] = k as u32;
    }
    let mut dist = vec![u32::MAX; pixels.len()];
    // Far-rim pixels first (step 0), then the region pixels as they are reached.
    let mut queue: std::collections::VecDeque<(usize, u32)> = ring
        .iter()
        .filter(|p| p.rim && p.q < split)
        .map(|p| (p.index, 0))
        .collect();
    while let Some((i, d)) = queue.pop_front() {
        for j in neighbours4(i, w, h).into_iter().flatten() {
            if !inside_box(j) {
                continue;
            }
            let s = slot[at(j)];
            if s != u32::MAX && dist[s as usize] == u32::MAX {
                dist[s as usize] = d + 1;
                queue.push_back((j, d + 1));
            }
        }
    }
    let side: Vec<bool> = dist.iter().map(|&d| f64::from(d) > width).collect();
    if !side.iter().any(|&b| b) {
        return None;
    }
    let near: Vec<(f64, f64, f64)> = ring
        .iter()
        .filter(|p| p.q >= split)
        .map(|p| ((p.index % w) as f64, (p.index / w) as f64, p.q))
        .collect();
    if near.len() < 3 {
        return None;
    }
    let (lo, hi) = near.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.2), b.max(p.2))
    });
    let fit = surface(&near, false)?;
    Some((side, Box::new(fit), 0.5 * lo, 2.0 * hi))
}

/// Pixels of slack on the cast shadow's width (Kinect edges fatten by a few).
pub const SHADOW_SLACK: f64 = 2.0;

/// The harmonic function on `pixels` (4-neighbour Laplacian) taking the values
/// `fixed` at the neighbouring pixels listed there, free (Neumann) toward every
/// other neighbour; by successive over-relaxation (red-black) from a warm start (each
/// pixel the boundary value nearest to it, breadth first) until no value moves
/// by more than [`TOLERANCE`] (at most a few sweeps per pixel of the region's
/// extent). Pixels with no path to a fixed value stay 0.
fn membrane(
    pixels: &[usize],
    w: usize,
    h: usize,
    fixed: &std::collections::HashMap<usize, f64>,
) -> Vec<f64> {
    let n = pixels.len();
    if n == 0 {
        return Vec::new();
    }
    // Slot of every region pixel over the region's box (u32::MAX: none).
    let [b0, c0, b1, c1] = bbox(pixels, w, h, 0);
    let bw = b1 - b0 + 1;
    let mut slots = vec![u32::MAX; bw * (c1 - c0 + 1)];
    for (k, &i) in pixels.iter().enumerate() {
        slots[(i / w - c0) * bw + (i % w - b0)] = k as u32;
    }
    let slot = |j: usize| {
        let (u, v) = (j % w, j / w);
        if u < b0 || u > b1 || v < c0 || v > c1 {
            return None;
        }
        let s = slots[(v - c0) * bw + (u - b0)];
        (s != u32::MAX).then_some(s)
    };
    // Per pixel: the fixed neighbours' sum, the neighbour count, the free
    // neighbours' slots (u32::MAX: none).
    let mut fixed_sum = vec![0.0; n];
    let mut count = vec![0u32; n];
    let mut pinned = vec![0u32; n];
    let mut links = vec![[u32::MAX; 4]; n];
    let (mut u0, mut u1, mut v0, mut v1) = (usize::MAX, 0, usize::MAX, 0);
    for (k, &i) in pixels.iter().enumerate() {
        let (u, v) = (i % w, i / w);
        (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
        let mut free = 0;
        for j in neighbours4(i, w, h).into_iter().flatten() {
            if let Some(s) = slot(j) {
                links[k][free] = s;
                free += 1;
                count[k] += 1;
            } else if let Some(&r) = fixed.get(&j) {
                fixed_sum[k] += r;
                count[k] += 1;
                pinned[k] += 1;
            }
        }
    }
    let mut x = vec![0.0; n];
    if n == 0 || fixed.is_empty() {
        return x;
    }
    // Warm start: every pixel takes the mean boundary value next to the
    // pinned pixel that reaches it first (breadth first through the region), so
    // the sweeps only smooth what is left.
    let mut reached = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    for k in 0..n {
        if pinned[k] > 0 {
            x[k] = fixed_sum[k] / f64::from(pinned[k]);
            reached[k] = true;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        for &l in &links[k] {
            if l != u32::MAX && !reached[l as usize] {
                reached[l as usize] = true;
                x[l as usize] = x[k];
                queue.push_back(l as usize);
            }
        }
    }
    let extent = (u1 - u0).min(v1 - v0) as f64 * 2.0 + 2.0;
    let omega = 2.0 / (1.0 + (std::f64::consts::PI / extent).sin());
    let max_sweeps = (20.0 * extent) as usize + 100;
    // Red-black order (the pixels with u + v even, then the odd ones): a
    // pixel's 4-neighbours all have the other colour, so the updates of one
    // colour do not wait on each other; the same convergence as row order.
    let colour = |k: usize| (pixels[k] % w + pixels[k] / w) % 2;
    let order: Vec<usize> = (0..n)
        .filter(|&k| count[k] > 0 && colour(k) == 0)
        .chain((0..n).filter(|&k| count[k] > 0 && colour(k) == 1))
        .collect();
    for _ in 0..max_sweeps {
        let mut moved = 0.0f64;
        for &k in &order {
            let mut s = fixed_sum[k];
            for &l in &links[k] {
                if l != u32::MAX {
                    s += x[l as usize];
                }
            }
            let target = s / f64::from(count[k]);
            let d = omega * (target - x[k]);
            x[k] += d;
            moved = moved.max(d.abs());
        }
        if moved < TOLERANCE {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(u0: f64, v0: f64, u1: f64, v1: f64) -> Vec<[f64; 2]> {
        vec![[u0, v0], [u1, v0], [u1, v1], [u0, v1]]
    }

    #[test]
    fn inside_pixels_respects_islands() {
        let outer = square(0.0, 0.0, 10.0, 10.0);
        let island = square(3.0, 3.0, 7.0, 7.0);
        let px = inside_pixels(&[outer.clone(), island], 20, 20, false);
        // 11x11 closed square (edges included) minus the island's 5x5... the
        // island's own edge pixels lie on both loops' crossings.
        assert!(px.contains(&21));
        assert!(!px.contains(&(5 * 20 + 5)));
        assert!(!px.contains(&(5 * 20 + 15)));
        let all = inside_pixels(std::slice::from_ref(&outer), 20, 20, false);
        assert!(!all.contains(&0) && !all.contains(&(10 * 20 + 4)));
        let closed = inside_pixels(&[outer], 20, 20, true);
        assert!(
            closed.contains(&0)
                && closed.contains(&(10 * 20 + 4))
                && closed.contains(&(4 * 20 + 10))
        );
        assert_eq!(closed.len(), 121);
        assert!(all.contains(&(5 * 20 + 5)));
    }

    #[test]
    fn a_shadow_takes_the_far_wall() {
        // Wall at 3 m (1/z = 1/3 + 0.001 u: tilted), occluder at 1.5 m on
        // columns 40 and up, a shadow band on the wall at columns 33-39.
        let (w, h) = (64usize, 40usize);
        let wall = |u: usize| 1.0 / (1.0 / 3.0 + 0.001 * u as f64);
        let mut depth = vec![0.0; w * h];
        for v in 0..h {
            for u in 0..w {
                depth[v * w + u] = if u >= 40 {
                    1.5
                } else if (33..40).contains(&u) && (10..30).contains(&v) {
                    f64::NAN
                } else {
                    wall(u)
                };
            }
        }
        let r = Region {
            hole: Some(3),
            loops: vec![square(32.0, 9.0, 40.0, 30.0)],
            continuity: Some(0.0),
            repair: true,
            guard: true,
        };
        let f = fill(&depth, w as u32, h as u32, std::slice::from_ref(&r));
        assert_eq!(f.regions[0].mode, Mode::FarSide);
        assert_eq!(f.regions[0].filled, 7 * 20);
        for &(i, z) in &f.values {
            let u = i as usize % w;
            assert!((z - wall(u)).abs() < 2e-3, "pixel {i}: {z} vs {}", wall(u));
        }
        // A continuous surface says otherwise: the membrane mixes both sides.
        let r = Region {
            continuity: Some(0.9),
            ..r
        };
        let f = fill(&depth, w as u32, h as u32, &[r]);
        assert_eq!(f.regions[0].mode, Mode::Membrane);
        let (i, z) = f.values[f.values.len() / 2];
        assert!(z < wall(i as usize % w) - 0.1, "{z}");
    }

    #[test]
    fn a_region_wider_than_its_cast_shadow_is_partly_the_occluder() {
        // Wall at 3 m, occluder at 1.5 m from column 40 on; columns 25-39
        // invalid: 25-33 its cast shadow on the wall, 34-39 its own unlit side.
        // shadow_scale 21.3 px m: 21.3 (1/1.5 - 1/3) = 7.1 px, + 2 slack: 9.1.
        let (w, h) = (64usize, 40usize);
        let mut depth = vec![0.0; w * h];
        for v in 0..h {
            for u in 0..w {
                depth[v * w + u] = if u >= 40 {
                    1.5
                } else if (25..40).contains(&u) {
                    f64::NAN
                } else {
                    3.0
                };
            }
        }
        // the region spans every row: its only far rim is column 24
        let r = Region {
            hole: Some(1),
            loops: vec![square(24.0, -1.0, 40.0, 40.0)],
            continuity: Some(0.0),
            repair: true,
            guard: true,
        };
        let split = fill_shadowed(
            &depth,
            w as u32,
            h as u32,
            std::slice::from_ref(&r),
            Some(21.3),
        );
        assert_eq!(split.regions[0].mode, Mode::FarSide);
        assert_eq!(split.values.len(), 15 * 40);
        for &(i, z) in &split.values {
            let u = i as usize % w;
            let want = if u <= 33 { 3.0 } else { 1.5 };
            assert!((z - want).abs() < 1e-6, "column {u}: {z}");
        }
        // Without the shadow geometry the whole region is the far wall.
        let all = fill(&depth, w as u32, h as u32, &[r]);
        assert!(all.values.iter().all(|&(_, z)| (z - 3.0).abs() < 1e-6));
    }

    #[test]
    fn a_dropout_on_a_sphere_is_smooth_and_close() {
        // A sphere of radius 1 m centred 3 m ahead, pinhole f = 200, dropout
        // disk of radius 8 px at its centre.
        let (w, h, f) = (64usize, 64usize, 200.0);
        let z_at = |u: usize, v: usize| {
            let (x, y) = ((u as f64 - 32.0) / f, (v as f64 - 32.0) / f);
            // ray (x, y, 1) t meets |p - (0,0,3)| = 1
            let a = x * x + y * y + 1.0;
            let b = -6.0;
            let c = 8.0;
            (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
        };
        let mut depth = vec![0.0; w * h];
        let mut truth = std::collections::HashMap::new();
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let r = (u as f64 - 32.0).hypot(v as f64 - 32.0);
                if r < 8.0 {
                    depth[i] = f64::NAN;
                    truth.insert(i as u32, z_at(u, v));
                } else {
                    depth[i] = z_at(u, v);
                }
            }
        }
        let circle: Vec<[f64; 2]> = (0..64)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU / 64.0;
                [32.0 + 8.6 * t.cos(), 32.0 + 8.6 * t.sin()]
            })
            .collect();
        let r = Region {
            hole: None,
            loops: vec![circle],
            continuity: None,
            repair: true,
            guard: true,
        };
        let out = fill(&depth, w as u32, h as u32, &[r]);
        assert_eq!(out.regions[0].mode, Mode::Membrane);
        assert_eq!(out.values.len(), truth.len());
        for (i, z) in out.values {
            // a membrane alone would miss the 3.2 mm sagitta; the quadric has it
            assert!((z - truth[&i]).abs() < 5e-4, "{i}: {z} vs {}", truth[&i]);
        }
    }

    #[test]
    fn a_gap_that_shows_the_background_is_not_filled() {
        // A plate at 1.5 m with a square gap (columns/rows 10-29); through its
        // centre (14-25) the wall at 3 m is measured, the band between is not.
        let (w, h) = (40usize, 40usize);
        let build = |island_z: f64| {
            let mut depth = vec![1.5; w * h];
            for v in 10..30 {
                for u in 10..30 {
                    let centre = (14..26).contains(&u) && (14..26).contains(&v);
                    depth[v * w + u] = if centre { island_z } else { f64::NAN };
                }
            }
            depth
        };
        let region = Region {
            hole: Some(0),
            loops: vec![square(9.0, 9.0, 30.0, 30.0), square(14.0, 14.0, 25.0, 25.0)],
            continuity: None,
            repair: true,
            guard: true,
        };
        let gap = fill(
            &build(3.0),
            w as u32,
            h as u32,
            std::slice::from_ref(&region),
        );
        assert_eq!(gap.regions[0].mode, Mode::SeeThrough);
        assert!(gap.values.is_empty());
        // The same ring around a patch of the plate itself: a dropout, filled.
        let ring = fill(&build(1.5), w as u32, h as u32, &[region]);
        assert_eq!(ring.regions[0].mode, Mode::Membrane);
        assert_eq!(ring.values.len(), 20 * 20 - 12 * 12);
        assert!(ring.values.iter().all(|&(_, z)| (z - 1.5).abs() < 1e-9));
    }

    #[test]
    fn claimed_and_valid_pixels_are_not_filled_again() {
        let (w, h) = (20usize, 20usize);
        let mut depth = vec![2.0; w * h];
        for v in 5..10 {
            for u in 5..10 {
                depth[v * w + u] = 0.0;
            }
        }
        let r = Region {
            hole: Some(0),
            loops: vec![square(4.0, 4.0, 10.0, 10.0)],
            continuity: None,
            repair: true,
            guard: true,
        };
        let f = fill(&depth, w as u32, h as u32, &[r.clone(), r]);
        assert_eq!(f.regions[0].filled, 25);
        assert_eq!(f.regions[1].pixels, 0);
        assert!(f.values.iter().all(|&(_, z)| (z - 2.0).abs() < 1e-9));
    }
}
