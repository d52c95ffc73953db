//! The hole's region in its view's pixels and the surface its rim spans.
//!
//! * The region: every pixel whose centre lies inside the hole's contour (even-odd
//!   rule over the contour's pixels), the contour pixels themselves excluded. It
//!   holds the hole and what the hole encloses (islands, and the background a
//!   slot lets the view see): measured on real frames, the shares computed over
//!   the hole alone miss the slots (`/work/shared/notes`, coverage 0.95 vs 0.64).
//! * The spanning surface: a membrane (the discrete Laplace equation, solved by
//!   over-relaxed Gauss-Seidel from an inverse-distance start) over the
//!   camera's span value ([`Camera::span_value`]: inverse depth for a pinhole,
//!   in which planes are linear), pinned to the measured pixels around the
//!   region. Across a depth step the near side of the rim is left free: the
//!   rim's depths are split at their largest gap when the gap exceeds the free-
//!   space margin and the far side holds at least [`FAR_SIDE_MIN_SHARE`] of the
//!   rim, and the near pixels then pin nothing. An occlusion shadow is so spanned
//!   on the background it hides, a slot at the object's depth.

use super::camera::{Camera, DepthMap};

/// The far side of a rim split must hold at least this share of its pixels.
pub const FAR_SIDE_MIN_SHARE: f64 = 0.2;

/// Behind a stepped rim, free space must reach this share of the step's depth
/// (the rim's 10th to 90th percentile of depth) behind the spanning surface.
pub const STEP_MARGIN_SHARE: f64 = 0.25;

/// The rim's band: the region pixels within this many rings (8-neighbourhood
/// steps) of the region's edge. There a registration error of a pixel, or the
/// nearest-pixel look-up alone, lands a neighbour's reading on the rim's own
/// surface just outside the hole; on the band, a neighbour's surface reading
/// beside an edge needs support ([`crate::evidence::vote`]). Measured on synth
/// furniture scenes, where ICP moves the exact poses by up to a pixel: the
/// surface votes that made thin plates' cut-outs (background without a
/// return) artifacts lay in the first ring (`docs/ALGORITHM.md`).
pub const RIM_BAND_RINGS: usize = 1;

/// A hole's region with the spanning surface's depth at each pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Span {
    /// Region pixels (row-major indices into the view's map).
    pub pixels: Vec<usize>,
    /// Depth of the spanning surface at each pixel.
    pub depth: Vec<f64>,
    /// Whether the rim was split across a depth step (its near side free).
    pub stepped: bool,
    /// The rim's own layers at each pixel: the depth interpolated (in span
    /// values, linear on planes) between the two rim pixels that end the
    /// pixel's row run and its column run of region pixels; NaN where a run
    /// does not end on measured rim pixels at both ends.
    pub layers: Vec<[f64; 2]>,
    /// The least free-space margin of the hole, added to the sensor's: a share
    /// ([`STEP_MARGIN_SHARE`]) of the rim's depth step when the rim is stepped
    /// (0 otherwise).
    pub step_margin: f64,
    /// A stepped rim's far depth (its 90th percentile): free space must reach
    /// behind it too (NaN when the rim is not stepped).
    pub far_floor: f64,
    /// Whether the pixel lies within [`RIM_BAND_RINGS`] of the region's edge,
    /// where a neighbour's surface vote is no evidence.
    pub band: Vec<bool>,
}

impl Span {
    /// The candidate depths of the spanning surface at pixel `k`: the
    /// membrane's and the finite [`Span::layers`].
    pub fn candidates(&self, k: usize) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.depth[k])
            .chain(self.layers[k])
            .filter(|d| d.is_finite())
    }

    /// The depth behind which free space counts at pixel `k`: the farthest
    /// candidate, and at least [`Span::far_floor`] (NaN when no candidate is finite).
    pub fn farthest(&self, k: usize) -> f64 {
        let far = self.candidates(k).fold(f64::NAN, f64::max);
        if far.is_finite() {
            far.max(self.far_floor)
        } else {
            far
        }
    }
}

/// Pixels inside the closed polygon through `contour` (pixel positions), minus
/// the contour's own pixels; row-major indices into a `width` x `height` map.
pub fn region(contour: &[[u32; 2]], width: u32, height: u32) -> Vec<usize> {
    if contour.len() < 3 {
        return Vec::new();
    }
    let w = width as usize;
    let (mut vmin, mut vmax) = (u32::MAX, 0);
    for p in contour {
        vmin = vmin.min(p[1]);
        vmax = vmax.max(p[1]);
    }
    let on_contour: std::collections::HashSet<usize> = contour
        .iter()
        .map(|p| p[1] as usize * w + p[0] as usize)
        .collect();
    let mut out = Vec::new();
    let n = contour.len();
    let mut xs = Vec::new();
    for v in vmin..=vmax.min(height.saturating_sub(1)) {
        let y = f64::from(v);
        xs.clear();
        for i in 0..n {
            let (a, b) = (contour[i], contour[(i + 1) % n]);
            let (ay, by) = (f64::from(a[1]), f64::from(b[1]));
            // Half-open rule: an edge counts when the scanline lies in [min, max).
            if (ay <= y) != (by <= y) {
                let t = (y - ay) / (by - ay);
                xs.push(f64::from(a[0]) + t * (f64::from(b[0]) - f64::from(a[0])));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            let lo = pair[0].ceil().max(0.0) as u32;
            let hi = pair[1].floor().min(f64::from(width) - 1.0);
            if hi < 0.0 {
                continue;
            }
            for u in lo..=hi as u32 {
                let i = v as usize * w + u as usize;
                if !on_contour.contains(&i) {
                    out.push(i);
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The spanning surface over `pixels` of `map`; `margin(depth)` is the free-
/// space margin that decides a rim step. `None` when no measured pixel borders
/// the region.
pub fn span(map: &DepthMap, pixels: Vec<usize>, margin: &dyn Fn(f64) -> f64) -> Option<Span> {
    if pixels.is_empty() {
        return None;
    }
    let w = map.width as usize;
    let h = map.height as usize;
    let mut slot = std::collections::HashMap::with_capacity(pixels.len());
    for (k, &i) in pixels.iter().enumerate() {
        slot.insert(i, k);
    }
    let neighbours = |i: usize| {
        let (u, v) = (i % w, i / w);
        let mut n = [usize::MAX; 4];
        if u > 0 {
            n[0] = i - 1;
        }
        if u + 1 < w {
            n[1] = i + 1;
        }
        if v > 0 {
            n[2] = i - w;
        }
        if v + 1 < h {
            n[3] = i + w;
        }
        n
    };
    // The rim: measured pixels outside the region next to it.
    let mut rim: Vec<usize> = Vec::new();
    for &i in &pixels {
        for j in neighbours(i) {
            if j != usize::MAX && !slot.contains_key(&j) && map.depth[j].is_finite() {
                rim.push(j);
            }
        }
    }
    rim.sort_unstable();
    rim.dedup();
    if rim.is_empty() {
        return None;
    }
    let mut depths: Vec<f64> = rim.iter().map(|&j| map.depth[j]).collect();
    depths.sort_by(f64::total_cmp);
    // The largest gap between successive rim depths, if it is a step.
    let mut cut = f64::NEG_INFINITY;
    let mut best = 0.0;
    for k in 0..depths.len() - 1 {
        let gap = depths[k + 1] - depths[k];
        let far_share = (depths.len() - k - 1) as f64 / depths.len() as f64;
        if gap > margin(depths[k + 1]) && far_share >= FAR_SIDE_MIN_SHARE && gap > best {
            best = gap;
            cut = depths[k];
        }
    }
    let near = local_steps(map, &pixels, &slot, &rim, margin);
    let free = |j: usize| map.depth[j] <= cut || near.contains(&j);
    let stepped = rim.iter().any(|&j| free(j));
    // Every rim pixel free (steps every way round): pin them all.
    let all = rim.iter().all(|&j| free(j));
    let pinned: std::collections::HashMap<usize, f64> = rim
        .iter()
        .filter(|&&j| all || !free(j))
        .map(|&j| (j, map.camera.span_value(map.depth[j])))
        .collect();
    let values = membrane(&pixels, &slot, &pinned, map.width, &neighbours, &map.camera);
    let layers = run_layers(map, &pixels, &slot);
    let q = |f: f64| depths[((depths.len() - 1) as f64 * f).round() as usize];
    let step_margin = if stepped {
        STEP_MARGIN_SHARE * (q(0.9) - q(0.1)).max(0.0)
    } else {
        0.0
    };
    let far_floor = if stepped { q(0.9) } else { f64::NAN };
    Some(Span {
        band: rim_band(&pixels, &slot, w, h, RIM_BAND_RINGS),
        step_margin,
        far_floor,
        depth: values.iter().map(|&s| map.camera.span_depth(s)).collect(),
        pixels,
        stepped,
        layers,
    })
}

/// Whether each of `pixels` lies within `rings` 8-neighbourhood steps of a
/// pixel outside the region (or of the image's edge).
fn rim_band(
    pixels: &[usize],
    slot: &std::collections::HashMap<usize, usize>,
    w: usize,
    h: usize,
    rings: usize,
) -> Vec<bool> {
    let r = rings as isize;
    pixels
        .iter()
        .map(|&i| {
            let (u, v) = ((i % w) as isize, (i / w) as isize);
            (-r..=r).any(|dv| {
                (-r..=r).any(|du| {
                    let (x, y) = (u + du, v + dv);
                    x < 0
                        || y < 0
                        || x >= w as isize
                        || y >= h as isize
                        || !slot.contains_key(&(y as usize * w + x as usize))
                })
            })
        })
        .collect()
}

/// The rim's layers along each region pixel's row run (`[0]`) and column run
/// (`[1]`): the span value interpolated linearly between the run's two end rim
/// pixels, as a depth; NaN where an end is unmeasured or off the image. Where the
/// rim is two layers (a shadow between thin legs with the floor above and below
/// it), one membrane spans neither; the run across the region from floor to
/// floor follows the floor.
fn run_layers(
    map: &DepthMap,
    pixels: &[usize],
    slot: &std::collections::HashMap<usize, usize>,
) -> Vec<[f64; 2]> {
    let (w, h) = (map.width as usize, map.height as usize);
    let cam = &map.camera;
    let mut out = vec![[f64::NAN; 2]; pixels.len()];
    let measured = |j: usize| !slot.contains_key(&j) && map.depth[j].is_finite();
    for &i in pixels {
        let (u, v) = (i % w, i / w);
        // (start index, step, whether the pixel before the start is inside the image)
        for (axis, step, before_ok) in [(0usize, 1usize, u > 0), (1, w, v > 0)] {
            if !before_ok || slot.contains_key(&(i - step)) {
                continue;
            }
            let mut e = i;
            let inside = |e: usize| {
                if axis == 0 {
                    e % w + 1 < w
                } else {
                    e / w + 1 < h
                }
            };
            while inside(e) && slot.contains_key(&(e + step)) {
                e += step;
            }
            let (a, b) = (i - step, e + step);
            if !inside(e) || !measured(a) || !measured(b) {
                continue;
            }
            let (sa, sb) = (cam.span_value(map.depth[a]), cam.span_value(map.depth[b]));
            let n = (b - a) / step;
            for t in 1..n {
                let s = sa + (sb - sa) * t as f64 / n as f64;
                out[slot[&(a + t * step)]][axis] = cam.span_depth(s);
            }
        }
    }
    out
}

/// The near sides of local depth steps: the rim pixels that end a row or a
/// column run of region pixels whose other end is a rim pixel farther by more
/// than the free-space margin, a difference that neither end's own slope
/// (extrapolated across the run in span values, linear on planes) explains.
/// The global split of the rim's depths misses the
/// steps whose two sides overlap in depth (a shadow beside a leg standing on a
/// receding floor: the leg and the floor have the same range of depths).
fn local_steps(
    map: &DepthMap,
    pixels: &[usize],
    slot: &std::collections::HashMap<usize, usize>,
    rim: &[usize],
    margin: &dyn Fn(f64) -> f64,
) -> std::collections::HashSet<usize> {
    let (w, h) = (map.width as usize, map.height as usize);
    let on_rim: std::collections::HashSet<usize> = rim.iter().copied().collect();
    let mut near = std::collections::HashSet::new();
    let cam = &map.camera;
    let measured = |j: usize| !slot.contains_key(&j) && map.depth[j].is_finite();
    // The span value of a pixel two beyond a run's end, if measured.
    let beyond = |k: Option<usize>| {
        k.filter(|&k| measured(k))
            .map(|k| cam.span_value(map.depth[k]))
    };
    // Ends `a`, `b` of a run `gap` pixels apart; `a2`, `b2` two pixels beyond
    // them. A step is a depth difference above the margin that neither side's
    // own slope (in span values, linear on planes) explains.
    let mut ends = |a: usize, b: usize, gap: f64, a2: Option<usize>, b2: Option<usize>| {
        if !(on_rim.contains(&a) && on_rim.contains(&b)) {
            return;
        }
        let (da, db) = (map.depth[a], map.depth[b]);
        let (sa, sb) = (cam.span_value(da), cam.span_value(db));
        let predict = |s: f64, s2: Option<f64>| s + s2.map_or(0.0, |s2| (s - s2) / 2.0) * gap;
        let explained = |d: f64, pred: f64| (cam.span_depth(pred) - d).abs() <= margin(d);
        if explained(db, predict(sa, beyond(a2))) || explained(da, predict(sb, beyond(b2))) {
            return;
        }
        if db > da + margin(db) {
            near.insert(a);
        } else if da > db + margin(da) {
            near.insert(b);
        }
    };
    for &i in pixels {
        let (u, v) = (i % w, i / w);
        // A run starts where the pixel before it is not in the region.
        if u > 0 && !slot.contains_key(&(i - 1)) {
            let mut e = i;
            while e % w + 1 < w && slot.contains_key(&(e + 1)) {
                e += 1;
            }
            if e % w + 1 < w {
                let a2 = (u >= 3).then(|| i - 3);
                let b2 = (e % w + 3 < w).then(|| e + 3);
                ends(i - 1, e + 1, (e - i + 2) as f64, a2, b2);
            }
        }
        if v > 0 && !slot.contains_key(&(i - w)) {
            let mut e = i;
            while e / w + 1 < h && slot.contains_key(&(e + w)) {
                e += w;
            }
            if e / w + 1 < h {
                let a2 = (v >= 3).then(|| i - 3 * w);
                let b2 = (e / w + 3 < h).then(|| e + 3 * w);
                ends(i - w, e + w, ((e - i) / w + 2) as f64, a2, b2);
            }
        }
    }
    near
}

/// Solves the membrane over `pixels` (indices in `slot`) pinned to `pinned`.
fn membrane(
    pixels: &[usize],
    slot: &std::collections::HashMap<usize, usize>,
    pinned: &std::collections::HashMap<usize, f64>,
    width: u32,
    neighbours: &dyn Fn(usize) -> [usize; 4],
    _camera: &Camera,
) -> Vec<f64> {
    let w = width as usize;
    // Inverse-distance start from up to 64 pinned pixels.
    let mut anchors: Vec<(f64, f64, f64)> = pinned
        .iter()
        .map(|(&j, &s)| ((j % w) as f64, (j / w) as f64, s))
        .collect();
    anchors.sort_by(|a, b| {
        (a.0, a.1)
            .partial_cmp(&(b.0, b.1))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let step = anchors.len().div_ceil(64).max(1);
    let anchors: Vec<_> = anchors.into_iter().step_by(step).collect();
    let mut s: Vec<f64> = pixels
        .iter()
        .map(|&i| {
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            let (mut num, mut den) = (0.0, 0.0);
            for &(au, av, a) in &anchors {
                let d2 = (u - au).powi(2) + (v - av).powi(2);
                let wt = 1.0 / (d2 * d2).max(1e-12);
                num += wt * a;
                den += wt;
            }
            num / den
        })
        .collect();
    // The neighbour lists once: a slot index, or a pinned value.
    enum Nb {
        Free(usize),
        Pin(f64),
    }
    let lists: Vec<Vec<Nb>> = pixels
        .iter()
        .map(|&i| {
            neighbours(i)
                .into_iter()
                .filter(|&j| j != usize::MAX)
                .filter_map(|j| match (slot.get(&j), pinned.get(&j)) {
                    (Some(&k), _) => Some(Nb::Free(k)),
                    (None, Some(&v)) => Some(Nb::Pin(v)),
                    _ => None,
                })
                .collect()
        })
        .collect();
    let scale = s.iter().map(|x| x.abs()).sum::<f64>() / s.len() as f64;
    let max_iter = (4.0e7 / pixels.len() as f64).clamp(50.0, 3000.0) as usize;
    let omega = 1.85;
    for _ in 0..max_iter {
        let mut change: f64 = 0.0;
        for k in 0..pixels.len() {
            let l = &lists[k];
            if l.is_empty() {
                continue;
            }
            let sum: f64 = l
                .iter()
                .map(|n| match n {
                    Nb::Free(m) => s[*m],
                    Nb::Pin(v) => *v,
                })
                .sum();
            let target = sum / l.len() as f64;
            let delta = omega * (target - s[k]);
            s[k] += delta;
            change = change.max(delta.abs());
        }
        if change <= 1e-7 * scale {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::Intrinsics;

    fn map_with(width: u32, height: u32, depth: impl Fn(u32, u32) -> Option<f64>) -> DepthMap {
        let k = Intrinsics {
            fx: 100.0,
            fy: 100.0,
            cx: f64::from(width) / 2.0,
            cy: f64::from(height) / 2.0,
        };
        let mut points = Vec::new();
        let mut d = Vec::new();
        for v in 0..height {
            for u in 0..width {
                match depth(u, v) {
                    Some(z) => {
                        points.push(k.unproject_planar(f64::from(u), f64::from(v), z));
                        d.push(z);
                    }
                    None => {
                        points.push([f64::NAN; 3]);
                        d.push(f64::NAN);
                    }
                }
            }
        }
        DepthMap {
            width,
            height,
            points,
            depth: d,
            camera: Camera::Pinhole(k),
        }
    }

    fn square(lo: u32, hi: u32) -> Vec<[u32; 2]> {
        let mut c = Vec::new();
        for u in lo..hi {
            c.push([u, lo]);
        }
        for v in lo..hi {
            c.push([hi, v]);
        }
        for u in (lo + 1..=hi).rev() {
            c.push([u, hi]);
        }
        for v in (lo + 1..=hi).rev() {
            c.push([lo, v]);
        }
        c
    }

    #[test]
    fn region_of_a_square_contour() {
        let r = region(&square(2, 6), 10, 10);
        assert_eq!(r.len(), 9); // the 3 x 3 inside
        assert!(r.contains(&(3 * 10 + 3)) && r.contains(&(5 * 10 + 5)));
        assert!(!r.contains(&(2 * 10 + 2)));
    }

    #[test]
    fn membrane_spans_a_plane_exactly() {
        // A tilted plane in inverse depth: 1/z = 0.5 + 0.01 u.
        let hole = |u: u32, v: u32| (3..=7).contains(&u) && (3..=7).contains(&v);
        let map = map_with(12, 12, |u, v| {
            (!hole(u, v)).then(|| 1.0 / (0.5 + 0.01 * f64::from(u)))
        });
        let px = region(&square(2, 8), 12, 12);
        let s = span(&map, px, &|z| 0.05 * z).unwrap();
        assert!(!s.stepped);
        for (&i, &d) in s.pixels.iter().zip(&s.depth) {
            let want = 1.0 / (0.5 + 0.01 * (i % 12) as f64);
            assert!((d - want).abs() < 1e-5, "{d} vs {want}");
        }
    }

    #[test]
    fn a_shadow_spans_the_far_side() {
        // Left of the hole a near object (1 m), right the wall (2 m).
        let hole = |u: u32, v: u32| (3..=7).contains(&u) && (3..=7).contains(&v);
        let map = map_with(12, 12, |u, v| {
            (!hole(u, v)).then_some(if u < 5 { 1.0 } else { 2.0 })
        });
        let px = region(&square(2, 8), 12, 12);
        let s = span(&map, px, &|z| 0.05 * z).unwrap();
        assert!(s.stepped);
        for d in &s.depth {
            assert!((d - 2.0).abs() < 1e-4, "{d}");
        }
    }
    #[test]
    fn a_shadow_beside_a_leg_on_a_receding_floor_spans_the_floor() {
        // The floor recedes with the row (1 + 0.03 v m); the leg (u <= 2) stands
        // 10 cm in front of it: the rim's depths overlap, no global split.
        let floor = |v: u32| 1.0 + 0.03 * f64::from(v);
        let hole = |u: u32, v: u32| (3..=7).contains(&u) && (3..=7).contains(&v);
        let map = map_with(12, 12, |u, v| {
            (!hole(u, v)).then(|| if u <= 2 { floor(v) - 0.1 } else { floor(v) })
        });
        let px = region(&square(2, 8), 12, 12);
        let s = span(&map, px, &|z| 0.05 * z).unwrap();
        assert!(s.stepped);
        for (&i, &d) in s.pixels.iter().zip(&s.depth) {
            let want = floor((i / 12) as u32);
            assert!(
                (d - want).abs() < 0.03,
                "pixel {i}: {d} vs the floor's {want}"
            );
        }
    }

    #[test]
    fn the_rims_layers_follow_the_floor_between_two_legs() {
        // Legs left and right of the hole (1/z = 1.0), the floor above and below
        // it receding with the row (1/z = 0.8 - 0.01 v): the column runs span
        // the floor, the row runs the legs.
        let floor = |v: u32| 1.0 / (0.8 - 0.01 * f64::from(v));
        let hole = |u: u32, v: u32| (3..=7).contains(&u) && (3..=7).contains(&v);
        let map = map_with(12, 12, |u, v| {
            (!hole(u, v)).then(|| if (3..=7).contains(&u) { floor(v) } else { 1.0 })
        });
        let px = region(&square(2, 8), 12, 12);
        let s = span(&map, px, &|z| 0.05 * z).unwrap();
        for (k, &i) in s.pixels.iter().enumerate() {
            let want = floor((i / 12) as u32);
            assert!(
                (s.layers[k][1] - want).abs() < 1e-9,
                "{:?} vs {want}",
                s.layers[k]
            );
            assert!((s.layers[k][0] - 1.0).abs() < 1e-9, "{:?}", s.layers[k]);
            assert!(s.farthest(k) >= want - 1e-9);
        }
    }

    /// A span over the 5 x 5 hole of a 12 x 12 map, with the given membrane
    /// depth, layers and step margin.
    fn hand_span(depth: f64, layers: [f64; 2], step_margin: f64) -> Span {
        let pixels = region(&square(2, 8), 12, 12);
        let n = pixels.len();
        Span {
            pixels,
            depth: vec![depth; n],
            stepped: step_margin > 0.0,
            layers: vec![layers; n],
            step_margin,
            far_floor: f64::NAN,
            band: vec![false; n],
        }
    }

    /// The votes of a neighbour at the hole's own pose that measured depth
    /// `seen` at every pixel.
    fn votes_of(span: &Span, seen: f64) -> crate::evidence::vote::Votes {
        use crate::evidence::vote::{Gates, Votes, vote_neighbour};
        let map = map_with(12, 12, |_, _| Some(1.0));
        let other = map_with(12, 12, |_, _| Some(seen));
        let mut v = Votes::new(span.pixels.len());
        let tol = |z: f64| 0.01 * z;
        let margin = |z: f64| 0.05 * z;
        let gates = Gates {
            tol: &tol,
            margin: &margin,
        };
        vote_neighbour(
            &map,
            span,
            &other,
            &crate::pose::Pose::IDENTITY,
            &mut v,
            &gates,
        );
        v
    }

    #[test]
    fn free_space_must_reach_behind_the_far_layer() {
        // The membrane at the legs' depth (1 m), the column layer on the floor
        // (1.5 m). A neighbour that sees the floor saw surface, not free space;
        // one that sees 2 m away saw through.
        let s = hand_span(1.0, [f64::NAN, 1.5], 0.0);
        let floor = votes_of(&s, 1.5);
        assert!(floor.surface.iter().all(|&b| b) && floor.free.iter().all(|&b| !b));
        let behind = votes_of(&s, 2.0);
        assert!(behind.free.iter().all(|&b| b));
        // With the membrane alone, the floor would have been seen through.
        let alone = votes_of(&hand_span(1.0, [f64::NAN; 2], 0.0), 1.5);
        assert!(alone.free.iter().all(|&b| b));
    }

    #[test]
    fn a_stepped_rim_needs_free_space_behind_a_share_of_its_step() {
        // Sensor margin 5 cm at 1 m; a step margin of 20 cm: 10 cm behind is no
        // vote, 30 cm behind is free space.
        let s = hand_span(1.0, [f64::NAN; 2], 0.2);
        let v = votes_of(&s, 1.1);
        assert!(v.free.iter().all(|&b| !b) && v.surface.iter().all(|&b| !b));
        assert!(votes_of(&s, 1.3).free.iter().all(|&b| b));
        // The step margin comes from the rim: a quarter of its depth range.
        let hole = |u: u32, v: u32| (3..=7).contains(&u) && (3..=7).contains(&v);
        let stepped = map_with(12, 12, |u, v| {
            (!hole(u, v)).then_some(if u < 5 { 1.0 } else { 2.0 })
        });
        let sp = span(&stepped, region(&square(2, 8), 12, 12), &|z| 0.05 * z).unwrap();
        assert!(
            (sp.step_margin - STEP_MARGIN_SHARE).abs() < 1e-9,
            "{}",
            sp.step_margin
        );
        assert_eq!(sp.far_floor, 2.0);
    }

    /// The surface votes of a neighbour at the hole's own pose that measured
    /// `seen(u, v)`, on the 5 x 5 hole of [`hand_span`] with its rim's band.
    fn surface_votes(seen: impl Fn(u32, u32) -> Option<f64>) -> usize {
        use crate::evidence::vote::{Gates, Votes, vote_neighbour};
        let mut s = hand_span(1.0, [f64::NAN; 2], 0.0);
        let w = 12;
        let slot: std::collections::HashMap<usize, usize> =
            s.pixels.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        s.band = rim_band(&s.pixels, &slot, w, w, RIM_BAND_RINGS);
        assert_eq!(s.band.iter().filter(|&&b| b).count(), 16);
        let map = map_with(12, 12, |_, _| Some(1.0));
        let other = map_with(12, 12, seen);
        let mut v = Votes::new(s.pixels.len());
        let (tol, margin) = (|z: f64| 0.01 * z, |z: f64| 0.05 * z);
        let gates = Gates {
            tol: &tol,
            margin: &margin,
        };
        vote_neighbour(
            &map,
            &s,
            &other,
            &crate::pose::Pose::IDENTITY,
            &mut v,
            &gates,
        );
        v.surface.iter().filter(|&&b| b).count()
    }

    #[test]
    fn surface_read_beside_an_edge_on_the_rims_band_needs_support() {
        let inner = |u: u32, v: u32| (4..=6).contains(&u) && (4..=6).contains(&v);
        // A thin plate's cut-out (the 3 x 3 inside) with nothing behind it, the
        // neighbour a pixel off: it reads the plate on the band, beside the
        // cut-out it sees through, and nothing inside. No surface vote.
        assert_eq!(surface_votes(|u, v| (!inner(u, v)).then_some(1.0)), 0);
        // A shadow on a wall that the neighbour sees, but for its own shadow
        // left of the hole: the band's readings beside it are supported by the
        // whole readings elsewhere.
        assert_eq!(surface_votes(|u, _| (u > 2).then_some(1.0)), 25);
        // An occluder in front of the wall does not break the wall's readings.
        assert_eq!(
            surface_votes(|u, _| Some(if u <= 2 { 0.5 } else { 1.0 })),
            25
        );
        // One reading on the plate beside the cut-out, inside the band, with
        // the rest of the plate whole: the reading stands (a whole one supports it).
        assert_eq!(
            surface_votes(|u, v| (!(u == 4 && v == 4)).then_some(1.0)),
            24
        );
    }

    #[test]
    fn behind_a_stepped_rim_free_space_must_pass_its_far_side() {
        // The membrane at 1 m here, but the rim's far side reaches 1.5 m
        // elsewhere: a neighbour that sees 1.3 m away saw no free space (what
        // a shadow's contour encloses of the far surface), one at 1.8 m did.
        let mut s = hand_span(1.0, [f64::NAN; 2], 0.0);
        s.stepped = true;
        s.far_floor = 1.5;
        assert!(votes_of(&s, 1.3).free.iter().all(|&b| !b));
        assert!(votes_of(&s, 1.8).free.iter().all(|&b| b));
    }
}
