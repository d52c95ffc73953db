//! The kept surface of a view, indexed for the neighbourhood queries of
//! characterization: radius queries (the context), k-nearest queries (the PCA
//! and the region growing), in 3D ([`Surface`]); and the nearest kept point in
//! the view's 2D domain (the depth-relation march, [`Domain`]).
//!
//! Two indexes answer the same questions with the same answers:
//!
//! * **k-d trees** (kiddo) over the points, for every view (the reference);
//! * **pixel windows** for organized views ([`Surface::organized`],
//!   [`Domain::organized`]): a query looks at the pixels around the query
//!   point's own pixel and grows the window until it can prove that no point
//!   outside is nearer. In 3D the proof is geometric: a depth-map point lies on
//!   its pixel's ray, and every ray outside the window passes farther from the
//!   query point than a bound that grows with the window (see `Pinhole`). In
//!   the pixel domain positions are the pixels themselves.
//!
//! Both order neighbours by (squared distance, index), computed here with one
//! formula, so that exact ties (everywhere on synthetic grids) are settled the
//! same way whatever index answers: the k nearest are the first k in that order,
//! the nearest within a radius is the first. A k-d tree's own order among tied
//! points is not used.

use std::num::NonZeroUsize;
use std::sync::OnceLock;

use kiddo::{ImmutableKdTree, SquaredEuclidean};

use crate::geom::Boxes;
use crate::view::{Intrinsics, P3};

/// A neighbour found by a [`Surface`] query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Index into [`Surface::points`].
    pub index: usize,
    /// Squared distance to the query point.
    pub distance_sq: f64,
}

/// Squared distance, the one formula every index uses.
fn dist_sq<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = 0.0;
    for d in 0..D {
        let x = a[d] - b[d];
        s += x * x;
    }
    s
}

/// The order of neighbours: distance, then index.
fn by_distance(a: &Neighbour, b: &Neighbour) -> std::cmp::Ordering {
    a.distance_sq
        .total_cmp(&b.distance_sq)
        .then(a.index.cmp(&b.index))
}

/// Keeps the first `k` of `found` in [`by_distance`] order, sorted.
fn first_k(found: &mut Vec<Neighbour>, k: usize) {
    if found.len() > k {
        found.select_nth_unstable_by(k - 1, by_distance);
        found.truncate(k);
    }
    found.sort_unstable_by(by_distance);
}

/// Relative slack on the radii asked of a k-d tree, so that its own rounding
/// never drops a point that this module's formula puts inside.
const SLACK: f64 = 1e-9;

/// A k-d tree over `points` (`None` for none), and the queries made of it.
struct Tree<const D: usize> {
    tree: Option<ImmutableKdTree<f64, D>>,
}

impl<const D: usize> Tree<D> {
    fn new(points: &[[f64; D]]) -> Tree<D> {
        let tree = if points.is_empty() {
            None
        } else {
            ImmutableKdTree::new_from_slice(points).ok()
        };
        Tree { tree }
    }

    /// Items within `radius` of `p` (a superset by [`SLACK`]), unordered.
    fn within(&self, p: &[f64; D], radius: f64) -> Vec<u32> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        let r = radius * (1.0 + SLACK);
        tree.query(p)
            .within::<SquaredEuclidean<f64>>(r * r)
            .unsorted()
            .execute()
            .into_iter()
            .map(|n| n.item)
            .collect()
    }

    /// The `k` nearest items to `p` in [`by_distance`] order, item `i` being
    /// point `points[map(i)]` (the tree may hold a subset of `points`). Exact
    /// ties at the k-th place are settled by index: the tree's own answer is
    /// widened to every point as near as its (k+1)-th.
    fn nearest(
        &self,
        points: &[[f64; D]],
        p: &[f64; D],
        k: usize,
        map: impl Fn(u32) -> usize,
    ) -> Vec<Neighbour> {
        let (Some(tree), Some(n)) = (&self.tree, NonZeroUsize::new(k + 1)) else {
            return Vec::new();
        };
        let with_distance = |item: u32| {
            let index = map(item);
            Neighbour {
                index,
                distance_sq: dist_sq(&points[index], p),
            }
        };
        let mut found: Vec<Neighbour> = tree
            .query(p)
            .nearest_n::<SquaredEuclidean<f64>>(n)
            .execute()
            .into_iter()
            .map(|r| with_distance(r.item))
            .collect();
        found.sort_unstable_by(by_distance);
        if found.len() > k {
            let (kth, next) = (found[k - 1].distance_sq, found[k].distance_sq);
            // A tie (or a near one, in case the tree rounds otherwise): take all
            // points as near as the (k+1)-th and settle by index.
            if next <= kth * (1.0 + 4.0 * SLACK) {
                found = self
                    .within(p, next.sqrt())
                    .into_iter()
                    .map(with_distance)
                    .collect();
            }
        }
        first_k(&mut found, k);
        found
    }
}

/// Pinhole geometry of an organized view: every point lies on the ray of its
/// pixel, `(x, y, z) = z ((u - cx) / fx, (v - cy) / fy, 1)` with `z > 0`.
///
/// **The window bound.** Let `p` be a query point with `z > 0`, `r = p / z` and
/// `(pu, pv)` its projection. A point `q` on the ray of pixel `(u, v)` lies at
/// least the distance from `p` to that ray: `z |r x s| / |s|` with
/// `s = r + d`, `d = ((u - pu) / fx, (v - pv) / fy, 0)`. Since `d` has no `z`
/// component and `r` has `z = 1`, `|r x s| = |r x d| >= |d|`, and
/// `|s| <= |r| + |d|`; so `|p - q| >= z |d| / (|r| + |d|)`, which grows with
/// `|d|`. Every pixel outside the window of half-width `w` around
/// `(round(pu), round(pv))` has `|d| >= (w + 1/2) / max(fx, fy)`, which bounds
/// the distance of every point outside the window from below.
#[derive(Debug, Clone, Copy)]
struct Pinhole {
    k: Intrinsics,
    f_max: f64,
}

/// How far (in pixels) a point may lie from its pixel's ray and still be
/// indexed by pixel windows; the window bound allows for it.
const RAY_TOLERANCE: f64 = 1e-6;

/// Largest window half-width of a k-nearest query before it goes to a k-d tree.
const MAX_HALF_WIDTH: i64 = 48;

/// Half-width of the windows a k-nearest query visits through [`OFFSETS`].
const TABLE_HALF_WIDTH: i64 = 4;

/// The pixel offsets of the window of half-width [`TABLE_HALF_WIDTH`], ring by
/// ring (Chebyshev distance), each ring nearest first: every window of
/// half-width `w` up to it is the first `(2w + 1)^2` entries.
static OFFSETS: std::sync::LazyLock<Vec<[i64; 2]>> = std::sync::LazyLock::new(|| {
    let t = TABLE_HALF_WIDTH;
    let mut v: Vec<[i64; 2]> = (-t..=t)
        .flat_map(|dv| (-t..=t).map(move |du| [du, dv]))
        .collect();
    v.sort_by_key(|&[du, dv]| (du.abs().max(dv.abs()), du * du + dv * dv, dv, du));
    v
});

/// Largest window half-width of a radius query before it goes to a k-d tree
/// (the context of a hole reaches 8 contour spacings, and on noisy depth the 3D
/// spacing of a contour is several pixels').
const MAX_RADIUS_HALF_WIDTH: i64 = 400;

impl Pinhole {
    /// Continuous pixel position of `p` and its `z`, or `None` behind the camera.
    fn project(&self, p: &P3) -> Option<[f64; 2]> {
        (p[2] > 0.0).then(|| {
            [
                self.k.fx * p[0] / p[2] + self.k.cx,
                self.k.fy * p[1] / p[2] + self.k.cy,
            ]
        })
    }

    /// A lower bound on the distance from `p` to every point outside the window
    /// of half-width `w` around its pixel (see the type's docs).
    fn bound(&self, p: &P3, w: i64) -> f64 {
        let z = p[2];
        let r = ((p[0] / z).powi(2) + (p[1] / z).powi(2) + 1.0).sqrt();
        let d = (w as f64 + 0.5 - RAY_TOLERANCE) / self.f_max;
        // A hair below the exact bound, for rounding.
        z * d / (r + d) * (1.0 - 1e-9)
    }

    /// The smallest half-width whose bound exceeds `radius` (`None`: larger than
    /// [`MAX_RADIUS_HALF_WIDTH`], or unbounded).
    fn half_width_for(&self, p: &P3, radius: f64) -> Option<i64> {
        let z = p[2];
        let r = ((p[0] / z).powi(2) + (p[1] / z).powi(2) + 1.0).sqrt();
        let t = radius / z;
        // Also refuses NaN.
        if t.is_nan() || t >= 0.5 {
            return None;
        }
        // z d / (r + d) > radius  <=>  d > r t / (1 - t).
        let d = r * t / (1.0 - t);
        let mut w = ((d * self.f_max - 0.5).ceil().min(1e9) as i64).max(0);
        while self.bound(p, w) <= radius {
            w += 1;
            if w > MAX_RADIUS_HALF_WIDTH {
                return None;
            }
        }
        (w <= MAX_RADIUS_HALF_WIDTH).then_some(w)
    }
}

/// Which point (index) sits on each pixel.
#[derive(Debug, Clone)]
struct PixelMap {
    width: i64,
    height: i64,
    /// `slot[v * width + u]`: the point's index, or `u32::MAX`.
    slot: Vec<u32>,
}

const EMPTY: u32 = u32::MAX;

impl PixelMap {
    /// `None` when a pixel lies outside the grid or holds two points.
    fn new(width: u32, height: u32, pixels: &[[u32; 2]]) -> Option<PixelMap> {
        let (w, h) = (width as usize, height as usize);
        let mut slot = vec![EMPTY; w.checked_mul(h)?];
        for (i, &[u, v]) in pixels.iter().enumerate() {
            let (u, v) = (u as usize, v as usize);
            if u >= w || v >= h || slot[v * w + u] != EMPTY {
                return None;
            }
            slot[v * w + u] = u32::try_from(i).ok()?;
        }
        Some(PixelMap {
            width: w as i64,
            height: h as i64,
            slot,
        })
    }

    /// Calls `f` with every point index in the pixel rectangle `[u0, u1] x
    /// [v0, v1]` (clipped to the grid), row by row.
    fn each_in(&self, u0: i64, u1: i64, v0: i64, v1: i64, mut f: impl FnMut(usize)) {
        let (u0, u1) = (u0.max(0), u1.min(self.width - 1));
        let (v0, v1) = (v0.max(0), v1.min(self.height - 1));
        if u0 > u1 {
            return;
        }
        for v in v0..=v1 {
            let row = (v * self.width) as usize;
            for &s in &self.slot[row + u0 as usize..=row + u1 as usize] {
                if s != EMPTY {
                    f(s as usize);
                }
            }
        }
    }

    /// Calls `f` with every point index on the ring at Chebyshev distance `w`
    /// from pixel `(cu, cv)` (clipped to the grid).
    fn each_on_ring(&self, cu: i64, cv: i64, w: i64, mut f: impl FnMut(usize)) {
        if w == 0 {
            return self.each_in(cu, cu, cv, cv, f);
        }
        self.each_in(cu - w, cu + w, cv - w, cv - w, &mut f);
        self.each_in(cu - w, cu + w, cv + w, cv + w, &mut f);
        self.each_in(cu - w, cu - w, cv - w + 1, cv + w - 1, &mut f);
        self.each_in(cu + w, cu + w, cv - w + 1, cv + w - 1, &mut f);
    }
}

/// The 3D index of a [`Surface`].
enum Index {
    /// A k-d tree of all points.
    Tree(Tree<3>),
    /// A k-d tree of the points inside `boxes` (`map`: tree item -> point
    /// index); queries the boxes cannot answer exactly go to `full`, built on
    /// first use.
    Near {
        tree: Tree<3>,
        map: Vec<u32>,
        boxes: Boxes<3>,
        full: OnceLock<Tree<3>>,
    },
    /// Pixel windows; queries too wide for a window go to `full`.
    Pixels {
        map: PixelMap,
        camera: Pinhole,
        full: OnceLock<Tree<3>>,
    },
}

/// The kept surface of one view, indexed for radius and k-nearest queries.
/// Built once per view and shared (read-only) by every contour of that view.
pub struct Surface {
    /// Kept-surface points, in the input's frame (non-finite points are dropped).
    pub points: Vec<P3>,
    index: Index,
    /// The pixel grid of an organized view indexed by a k-d tree
    /// ([`Surface::with_pixels`]: the reference path), for the pixel windows of
    /// [`Surface::for_each_in_window`]; `None` otherwise (a pixel-window index
    /// holds its own).
    grid: Option<Box<(PixelMap, Pinhole)>>,
}

/// The pixel map and camera of `points` on their `pixels`, or `None` when they
/// do not fit the pinhole model (a point off its pixel's ray, behind the
/// camera or non-finite, two points on one pixel).
fn pixel_grid(
    points: &[P3],
    pixels: &[[u32; 2]],
    width: u32,
    height: u32,
    k: Intrinsics,
) -> Option<(PixelMap, Pinhole)> {
    let camera = Pinhole {
        k,
        f_max: k.fx.abs().max(k.fy.abs()),
    };
    let on_ray = |p: &P3, &[u, v]: &[u32; 2]| {
        p.iter().all(|c| c.is_finite())
            && camera.project(p).is_some_and(|[pu, pv]| {
                (pu - u as f64).abs() <= RAY_TOLERANCE && (pv - v as f64).abs() <= RAY_TOLERANCE
            })
    };
    let fits = points.len() == pixels.len()
        && k.fx > 0.0
        && k.fy > 0.0
        && points.iter().zip(pixels).all(|(p, px)| on_ray(p, px));
    PixelMap::new(width, height, pixels)
        .filter(|_| fits)
        .map(|map| (map, camera))
}

impl std::fmt::Debug for Surface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let index = match self.index {
            Index::Tree(_) => "k-d tree",
            Index::Near { .. } => "k-d tree near the contours",
            Index::Pixels { .. } => "pixel windows",
        };
        f.debug_struct("Surface")
            .field("points", &self.points.len())
            .field("index", &index)
            .finish()
    }
}

/// The points with finite coordinates.
fn finite(points: Vec<P3>) -> Vec<P3> {
    points
        .into_iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect()
}

impl Surface {
    /// Indexes `points` in a k-d tree (non-finite points are dropped first).
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// let s = Surface::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]]);
    /// assert_eq!(s.points.len(), 2);
    /// assert_eq!(s.within([0.1, 0.0, 0.0], 0.5), vec![0]);
    /// assert_eq!(s.nearest([0.9, 0.0, 0.0], 1)[0].index, 1);
    /// ```
    pub fn new(points: Vec<P3>) -> Surface {
        let points = finite(points);
        Surface {
            index: Index::Tree(Tree::new(&points)),
            points,
            grid: None,
        }
    }

    /// Like [`Surface::new`], but indexes only the points inside `boxes` (built
    /// around the hole contours by the detection stage): every query is still
    /// answered as over all points, from the small index when the boxes guarantee
    /// it (the query ball, or the k-th neighbour's distance, fits inside a box
    /// around the query point: every point left out is farther), otherwise from an
    /// index of all points built on first use.
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// use lacuna::geom::Boxes;
    /// let pts: Vec<[f64; 3]> = (0..100).map(|i| [i as f64, 0.0, 0.0]).collect();
    /// let mut boxes = Boxes::default();
    /// boxes.push_around([[10.0, 0.0, 0.0]], 5.0);
    /// let s = Surface::near(pts.clone(), boxes);
    /// let mut w = s.within([10.0, 0.0, 0.0], 2.0);
    /// w.sort();
    /// assert_eq!(w, vec![8, 9, 10, 11, 12]); // from the small index
    /// assert_eq!(s.nearest([10.0, 0.0, 0.0], 9).len(), 9); // 9th at 4: still inside
    /// assert_eq!(s.within([50.0, 0.0, 0.0], 0.5), vec![50]); // outside: the full index
    /// ```
    pub fn near(points: Vec<P3>, boxes: Boxes<3>) -> Surface {
        let points = finite(points);
        let map: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| boxes.contains(&points[i as usize]))
            .collect();
        let inside: Vec<P3> = map.iter().map(|&i| points[i as usize]).collect();
        Surface {
            index: Index::Near {
                tree: Tree::new(&inside),
                map,
                boxes,
                full: OnceLock::new(),
            },
            points,
            grid: None,
        }
    }

    /// Indexes the points of an organized view by their pixels (`pixels[i]` of
    /// `points[i]`, on a `width` x `height` grid seen through the pinhole `k`
    /// from the origin): queries look at pixel windows instead of a k-d tree,
    /// with the same answers (see the module docs). Falls back to
    /// [`Surface::new`] when the points do not fit that model (a point off its
    /// pixel's ray, behind the camera or non-finite, two points on one pixel).
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// use lacuna::view::Intrinsics;
    /// let k = Intrinsics::from_hfov(40, 30, 60.0);
    /// let (mut pts, mut px) = (Vec::new(), Vec::new());
    /// for v in 0..30 {
    ///     for u in 0..40 {
    ///         pts.push(k.unproject_planar(u as f64, v as f64, 2.0 + 0.01 * u as f64));
    ///         px.push([u, v]);
    ///     }
    /// }
    /// let grid = Surface::organized(pts.clone(), &px, 40, 30, k);
    /// let tree = Surface::new(pts.clone());
    /// assert!(format!("{grid:?}").contains("pixel windows"));
    /// let q = pts[15 * 40 + 20];
    /// assert_eq!(grid.nearest(q, 16), tree.nearest(q, 16));
    /// let (mut a, mut b) = (grid.within(q, 0.2), tree.within(q, 0.2));
    /// a.sort();
    /// b.sort();
    /// assert_eq!(a, b);
    /// ```
    pub fn organized(
        points: Vec<P3>,
        pixels: &[[u32; 2]],
        width: u32,
        height: u32,
        k: Intrinsics,
    ) -> Surface {
        match pixel_grid(&points, pixels, width, height, k) {
            Some((map, camera)) => Surface {
                points,
                index: Index::Pixels {
                    map,
                    camera,
                    full: OnceLock::new(),
                },
                grid: None,
            },
            None => Surface::new(points),
        }
    }

    /// This surface with the pixel grid of its points (`pixels[i]` of
    /// `points[i]`, as for [`Surface::organized`]) for
    /// [`Surface::for_each_in_window`], its index unchanged: the reference path
    /// of organized views (k-d trees), so that what is measured over pixel
    /// windows ([`super::context::window_curvature`]) is the same whichever
    /// index answers the neighbourhood queries. Unchanged when the points do
    /// not fit the pinhole model (see [`Surface::organized`]).
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// use lacuna::view::Intrinsics;
    /// let k = Intrinsics::from_hfov(4, 3, 60.0);
    /// let px: Vec<[u32; 2]> = (0..12).map(|i| [i % 4, i / 4]).collect();
    /// let pts = px.iter().map(|&[u, v]| k.unproject_planar(u as f64, v as f64, 2.0)).collect();
    /// let s = Surface::new(pts).with_pixels(&px, 4, 3, k);
    /// assert!(format!("{s:?}").contains("k-d tree") && s.has_pixels());
    /// ```
    pub fn with_pixels(
        mut self,
        pixels: &[[u32; 2]],
        width: u32,
        height: u32,
        k: Intrinsics,
    ) -> Surface {
        if !matches!(self.index, Index::Pixels { .. }) {
            self.grid = pixel_grid(&self.points, pixels, width, height, k).map(Box::new);
        }
        self
    }

    fn full<'a>(&'a self, full: &'a OnceLock<Tree<3>>) -> &'a Tree<3> {
        full.get_or_init(|| Tree::new(&self.points))
    }

    /// Whether the surface knows the pixel grid of its points
    /// ([`Surface::organized`], [`Surface::with_pixels`]): then
    /// [`Surface::for_each_in_window`] answers.
    pub fn has_pixels(&self) -> bool {
        self.windows().is_some()
    }

    /// The pixel map and camera, from the index or [`Surface::with_pixels`].
    fn windows(&self) -> Option<(&PixelMap, &Pinhole)> {
        match (&self.index, &self.grid) {
            (Index::Pixels { map, camera, .. }, _) => Some((map, camera)),
            (_, Some(g)) => Some((&g.0, &g.1)),
            _ => None,
        }
    }

    /// Calls `f` with every point on the pixels of the window of half-width
    /// `half_width` around point `i`'s own pixel (point `i` included), row by
    /// row, clipped to the grid; `false`, and no call, when the surface has no
    /// pixel grid ([`Surface::has_pixels`]) or `i` is out of range. The pixel of a point is its projection
    /// rounded ([`Surface::organized`] keeps only points on their pixels' rays).
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// use lacuna::view::Intrinsics;
    /// let k = Intrinsics::from_hfov(8, 6, 60.0);
    /// let (mut pts, mut px) = (Vec::new(), Vec::new());
    /// for v in 0..6 {
    ///     for u in 0..8 {
    ///         pts.push(k.unproject_planar(u as f64, v as f64, 2.0));
    ///         px.push([u, v]);
    ///     }
    /// }
    /// let s = Surface::organized(pts, &px, 8, 6, k);
    /// let mut seen = Vec::new();
    /// assert!(s.for_each_in_window(0, 1, |i| seen.push(i)));
    /// assert_eq!(seen, vec![0, 1, 8, 9]); // clipped at the corner
    /// ```
    pub fn for_each_in_window(&self, i: usize, half_width: usize, f: impl FnMut(usize)) -> bool {
        let (Some((map, camera)), Some(p)) = (self.windows(), self.points.get(i)) else {
            return false;
        };
        let Some([pu, pv]) = camera.project(p) else {
            return false;
        };
        let (cu, cv, w) = (pu.round() as i64, pv.round() as i64, half_width as i64);
        map.each_in(cu - w, cu + w, cv - w, cv + w, f);
        true
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Indices of the points within `radius` of `p` (inclusive), unordered.
    pub fn within(&self, p: P3, radius: f64) -> Vec<usize> {
        let mut out = Vec::new();
        self.for_each_within(p, radius, |i| out.push(i));
        out
    }

    /// Calls `f` with the index of every point within `radius` of `p`
    /// (inclusive), in no particular order: [`Surface::within`] without the
    /// list.
    pub fn for_each_within(&self, p: P3, radius: f64, mut f: impl FnMut(usize)) {
        let valid = radius >= 0.0 && radius.is_finite() && p.iter().all(|v| v.is_finite());
        if !valid {
            return;
        }
        let radius_sq = radius * radius;
        let keep = |i: usize| dist_sq(&self.points[i], &p) <= radius_sq;
        let mut from_tree = |tree: &Tree<3>, map: Option<&[u32]>| {
            for i in tree.within(&p, radius) {
                let i = map.map_or(i as usize, |m| m[i as usize] as usize);
                if keep(i) {
                    f(i);
                }
            }
        };
        match &self.index {
            Index::Tree(tree) => from_tree(tree, None),
            Index::Near {
                tree, map, boxes, ..
            } if radius <= boxes.margin(&p) => from_tree(tree, Some(map)),
            Index::Near { full, .. } => from_tree(self.full(full), None),
            Index::Pixels { map, camera, full } => {
                let window = camera
                    .project(&p)
                    .zip(camera.half_width_for(&p, radius))
                    .filter(|([pu, pv], _)| pu.abs() < 1e9 && pv.abs() < 1e9);
                let Some(([pu, pv], w)) = window else {
                    return from_tree(self.full(full), None);
                };
                let (cu, cv) = (pu.round() as i64, pv.round() as i64);
                map.each_in(cu - w, cu + w, cv - w, cv + w, |i| {
                    if keep(i) {
                        f(i);
                    }
                });
            }
        }
    }

    /// The first `k` of the points within `radius` of `p` (inclusive), nearest
    /// first, the lower index first among equally near ones, into `out`
    /// (cleared first): the same as [`Surface::nearest`] with `k` and then the
    /// ones within `radius`, from one radius query.
    ///
    /// ```
    /// use lacuna::characterize::Surface;
    /// let pts: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
    /// let s = Surface::new(pts);
    /// let mut out = Vec::new();
    /// s.nearest_within_into([4.0, 0.0, 0.0], 2, 1.5, &mut out);
    /// assert_eq!(out.iter().map(|n| n.index).collect::<Vec<_>>(), vec![4, 3]);
    /// ```
    pub fn nearest_within_into(&self, p: P3, k: usize, radius: f64, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 {
            return;
        }
        self.for_each_within(p, radius, |index| {
            out.push(Neighbour {
                index,
                distance_sq: dist_sq(&self.points[index], &p),
            })
        });
        first_k(out, k);
    }

    /// The `k` nearest points to `p`, nearest first; among points at the same
    /// distance, the lower index first.
    pub fn nearest(&self, p: P3, k: usize) -> Vec<Neighbour> {
        let mut out = Vec::new();
        self.nearest_into(p, k, &mut out);
        out
    }

    /// [`Surface::nearest`] into `out` (cleared first), so that a caller making
    /// many queries reuses one buffer.
    pub fn nearest_into(&self, p: P3, k: usize, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 || !p.iter().all(|v| v.is_finite()) {
            return;
        }
        let all = |tree: &Tree<3>| tree.nearest(&self.points, &p, k, |i| i as usize);
        let found = match &self.index {
            Index::Tree(tree) => all(tree),
            Index::Near {
                tree,
                map,
                boxes,
                full,
            } => {
                let margin = boxes.margin(&p);
                let near = (margin >= 0.0)
                    .then(|| tree.nearest(&self.points, &p, k, |i| map[i as usize] as usize))
                    // Exact when the k-th lies within the margin: all left out are farther.
                    .filter(|found| {
                        found.len() == k
                            && found
                                .last()
                                .is_some_and(|f| f.distance_sq <= margin * margin)
                    });
                near.unwrap_or_else(|| all(self.full(full)))
            }
            Index::Pixels { map, camera, full } => {
                if self.window_nearest(map, camera, &p, k, out) {
                    return;
                }
                all(self.full(full))
            }
        };
        *out = found;
    }

    /// The k nearest from growing pixel windows, into `best` (sorted in
    /// [`by_distance`] order); `false` when no window up to [`MAX_HALF_WIDTH`]
    /// can prove its answer.
    ///
    /// `best` holds the k nearest candidates seen so far, sorted: a candidate
    /// enters by insertion when it beats the k-th, so a window costs one
    /// distance and one comparison per pixel beyond the first k.
    fn window_nearest(
        &self,
        map: &PixelMap,
        camera: &Pinhole,
        p: &P3,
        k: usize,
        best: &mut Vec<Neighbour>,
    ) -> bool {
        let Some([pu, pv]) = camera.project(p) else {
            return false;
        };
        if !(pu.abs() < 1e9 && pv.abs() < 1e9) {
            return false;
        }
        let (cu, cv) = (pu.round() as i64, pv.round() as i64);
        best.clear();
        best.reserve(k + 1);
        // `by_distance(a, b).is_lt()` for the finite, non-negative distances of
        // this module (no NaN, no -0), in two float comparisons.
        let before = |a: &Neighbour, b: &Neighbour| {
            a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.index < b.index)
        };
        let offer = |best: &mut Vec<Neighbour>, i: usize| {
            let n = Neighbour {
                index: i,
                distance_sq: dist_sq(&self.points[i], p),
            };
            let mut at = best.len();
            if at == k {
                if !before(&n, &best[k - 1]) {
                    return;
                }
                at -= 1;
            } else {
                best.push(n);
            }
            while at > 0 && before(&n, &best[at - 1]) {
                best[at] = best[at - 1];
                at -= 1;
            }
            best[at] = n;
        };
        // Start with a window that holds k pixels on a full grid, visited ring by
        // ring from the query's pixel out (near candidates first, so that most
        // insertions are short and most far ones are refused at once), then add
        // rings until the k-th nearest found is nearer than the bound of the
        // window: the k nearest found are then the k nearest of all (every point
        // outside is farther).
        let mut w = 1i64;
        while (2 * w + 1) * (2 * w + 1) < k as i64 + 1 {
            w += 1;
        }
        // Away from the grid's edges the windows up to TABLE_HALF_WIDTH are
        // read through the offset table, without clipping.
        let t = TABLE_HALF_WIDTH;
        let interior = cu >= t && cv >= t && cu + t < map.width && cv + t < map.height;
        let centre = cv * map.width + cu;
        let mut visited = 0usize;
        let mut visit = |best: &mut Vec<Neighbour>, w: i64| {
            if interior && w <= t {
                let end = ((2 * w + 1) * (2 * w + 1)) as usize;
                for &[du, dv] in &OFFSETS[visited..end] {
                    let s = map.slot[(centre + dv * map.width + du) as usize];
                    if s != EMPTY {
                        offer(best, s as usize);
                    }
                }
                visited = end;
            } else {
                let first = if visited == 0 { 0 } else { w };
                for ring in first..=w {
                    map.each_on_ring(cu, cv, ring, |i| offer(best, i));
                }
                visited = usize::MAX;
            }
        };
        visit(best, w);
        loop {
            let b = camera.bound(p, w);
            if best.len() == k && best[k - 1].distance_sq < b * b {
                return true;
            }
            w += 1;
            if w > MAX_HALF_WIDTH {
                best.clear();
                return false;
            }
            visit(best, w);
        }
    }
}

/// The 2D index of a [`Domain`].
enum DomainIndex {
    Tree(Tree<2>),
    /// Positions are the pixels themselves.
    Pixels(PixelMap),
}

/// The kept surface of a view in its 2D domain: positions and ranges, indexed.
pub struct Domain {
    points: Vec<[f64; 2]>,
    ranges: Vec<f64>,
    index: DomainIndex,
}

impl std::fmt::Debug for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let index = match self.index {
            DomainIndex::Tree(_) => "k-d tree",
            DomainIndex::Pixels(_) => "pixel windows",
        };
        f.debug_struct("Domain")
            .field("points", &self.points.len())
            .field("index", &index)
            .finish()
    }
}

/// The pairs with a finite position and range.
fn finite_pairs(points: impl IntoIterator<Item = ([f64; 2], f64)>) -> (Vec<[f64; 2]>, Vec<f64>) {
    points
        .into_iter()
        .filter(|(p, r)| p.iter().all(|v| v.is_finite()) && r.is_finite())
        .unzip()
}

impl Domain {
    /// Indexes kept points by 2D position in a k-d tree, each with its range
    /// (distance from the viewpoint). Pairs with a non-finite position or range
    /// are dropped.
    pub fn new(points: impl IntoIterator<Item = ([f64; 2], f64)>) -> Domain {
        let (points, ranges) = finite_pairs(points);
        Domain {
            index: DomainIndex::Tree(Tree::new(&points)),
            points,
            ranges,
        }
    }

    /// Like [`Domain::new`] for points of a `width` x `height` pixel grid whose
    /// positions are their pixels: the nearest-point query looks at the pixels
    /// around the query point, with the same answers. Falls back to
    /// [`Domain::new`] when a position is not a pixel of the grid or two share one.
    ///
    /// ```
    /// use lacuna::characterize::cues::Domain;
    /// let pts: Vec<([f64; 2], f64)> = (0..100).map(|i| ([(i % 10) as f64, (i / 10) as f64], 1.0)).collect();
    /// let d = Domain::organized(pts, 10, 10);
    /// assert!(format!("{d:?}").contains("pixel windows"));
    /// ```
    pub fn organized(
        points: impl IntoIterator<Item = ([f64; 2], f64)>,
        width: u32,
        height: u32,
    ) -> Domain {
        let (points, ranges) = finite_pairs(points);
        let pixel = |&[x, y]: &[f64; 2]| {
            (x.fract() == 0.0 && y.fract() == 0.0 && x >= 0.0 && y >= 0.0)
                .then_some([x as u32, y as u32])
                .filter(|&[u, v]| u < width && v < height)
        };
        let pixels: Option<Vec<[u32; 2]>> = points.iter().map(pixel).collect();
        let index = match pixels.and_then(|px| PixelMap::new(width, height, &px)) {
            Some(map) => DomainIndex::Pixels(map),
            None => DomainIndex::Tree(Tree::new(&points)),
        };
        Domain {
            points,
            ranges,
            index,
        }
    }

    /// The nearest kept point to `p` if it lies within `radius` (the lowest
    /// index among equally near ones): (2D position, range, squared distance).
    pub(super) fn nearest_within(&self, p: [f64; 2], radius: f64) -> Option<([f64; 2], f64, f64)> {
        if !(radius >= 0.0 && p.iter().all(|v| v.is_finite())) {
            return None;
        }
        let radius_sq = radius * radius;
        let hit = match &self.index {
            DomainIndex::Tree(tree) => tree
                .nearest(&self.points, &p, 1, |i| i as usize)
                .into_iter()
                .next(),
            DomainIndex::Pixels(map) => {
                let r = radius.ceil().min(1e6) as i64 + 1;
                let (cu, cv) = (p[0].round() as i64, p[1].round() as i64);
                let mut best: Option<Neighbour> = None;
                map.each_in(cu - r, cu + r, cv - r, cv + r, |i| {
                    let n = Neighbour {
                        index: i,
                        distance_sq: dist_sq(&self.points[i], &p),
                    };
                    if best.is_none_or(|b| by_distance(&n, &b).is_lt()) {
                        best = Some(n);
                    }
                });
                best
            }
        }?;
        if hit.distance_sq > radius_sq {
            return None;
        }
        let i = hit.index;
        Some((*self.points.get(i)?, *self.ranges.get(i)?, hit.distance_sq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::fixtures::Rng;

    /// An organized view of a bumpy, tilted surface with missing pixels; ties
    /// everywhere when `exact` (a frontal plane at integer-friendly depth).
    fn organized(seed: u64, exact: bool) -> (Vec<P3>, Vec<[u32; 2]>, Intrinsics) {
        let (w, h) = (64u32, 48u32);
        let k = Intrinsics::from_hfov(w, h, 60.0);
        let mut rng = Rng::new(seed);
        let (mut pts, mut px) = (Vec::new(), Vec::new());
        for v in 0..h {
            for u in 0..w {
                if rng.next_f64() < 0.2 {
                    continue;
                }
                let z = if exact {
                    2.0
                } else {
                    2.0 + 0.3 * (u as f64 / 9.0).sin() + 0.01 * u as f64 + 0.004 * rng.next_f64()
                };
                pts.push(k.unproject_planar(u as f64, v as f64, z));
                px.push([u, v]);
            }
        }
        (pts, px, k)
    }

    #[test]
    fn pixel_windows_answer_as_the_k_d_tree() {
        for seed in 0..6 {
            let (pts, px, k) = organized(seed, seed % 2 == 0);
            let grid = Surface::organized(pts.clone(), &px, 64, 48, k);
            assert!(matches!(grid.index, Index::Pixels { .. }));
            let tree = Surface::new(pts.clone());
            for (q, &p) in pts.iter().enumerate().step_by(7) {
                for kk in [1, 2, 16, 40] {
                    assert_eq!(grid.nearest(p, kk), tree.nearest(p, kk), "point {q} k {kk}");
                }
                for r in [0.005, 0.03, 0.2, 5.0] {
                    let (mut a, mut b) = (grid.within(p, r), tree.within(p, r));
                    a.sort_unstable();
                    b.sort_unstable();
                    assert_eq!(a, b, "point {q} radius {r}");
                }
            }
        }
    }

    #[test]
    fn ties_go_to_the_lower_index() {
        // Four points at the same distance from the query.
        let pts = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
        ];
        let s = Surface::new(pts);
        let n: Vec<usize> = s.nearest([0.0; 3], 2).iter().map(|n| n.index).collect();
        assert_eq!(n, vec![0, 1]);
        let d = Domain::new([([1.0, 0.0], 1.0), ([0.0, 0.0], 2.0), ([1.0, 1.0], 3.0)]);
        // (0.5, 0) is as near to point 0 as to point 1.
        assert_eq!(d.nearest_within([0.5, 0.0], 1.0).map(|h| h.1), Some(1.0));
    }

    #[test]
    fn the_pixel_domain_answers_as_the_k_d_tree() {
        let mut rng = Rng::new(9);
        let pts: Vec<([f64; 2], f64)> = (0..40 * 30)
            .filter(|_| rng.next_f64() > 0.3)
            .map(|i| ([(i % 40) as f64, (i / 40) as f64], i as f64))
            .collect();
        let (grid, tree) = (Domain::organized(pts.clone(), 40, 30), Domain::new(pts));
        assert!(matches!(grid.index, DomainIndex::Pixels(_)));
        for i in 0..2000 {
            let q = [(i % 97) as f64 * 0.43 - 1.0, (i / 97) as f64 * 1.5 - 1.0];
            for r in [0.5, 0.75, 2.0] {
                assert_eq!(
                    grid.nearest_within(q, r),
                    tree.nearest_within(q, r),
                    "{q:?} {r}"
                );
            }
            // Half-pixel positions: ties between two or four pixels.
            let h = [
                (i % 40) as f64 + 0.5,
                (i / 40 % 30) as f64 + 0.5 * (i % 2) as f64,
            ];
            assert_eq!(grid.nearest_within(h, 0.75), tree.nearest_within(h, 0.75));
        }
    }

    #[test]
    fn points_off_their_rays_fall_back_to_the_tree() {
        let (mut pts, px, k) = organized(3, false);
        pts[10][0] += 0.01;
        let s = Surface::organized(pts, &px, 64, 48, k);
        assert!(matches!(s.index, Index::Tree(_)));
    }
}
