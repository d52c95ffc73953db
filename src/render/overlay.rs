//! The overlay of one view (`detect --png`): the range data in grey, every hole
//! contour in its class colour, borders, islands, hole ids and a legend.
//!
//! # What is drawn
//!
//! * **Organized views** (a pixel grid): each valid pixel, shaded by its normal
//!   (from its grid neighbours, lit from the viewpoint) and its distance (nearer
//!   is lighter). The data area is the grid, one image pixel per grid pixel; grids
//!   whose longer side is under [`Params::min_side`] are enlarged by an integer
//!   factor, grids over [`Params::max_grid_side`] reduced to it.
//! * **Other views**: the kept triangles ([`crate::holes::Detection::faces`]) are
//!   filled in the view's 2D domain with a depth buffer (nearest wins), shaded the
//!   same way, and the points are splatted where no triangle covers them. The 2D
//!   domain is [`crate::mesh::projection::project`] with the view's projection,
//!   oriented for reading: `xy` with north up, `spherical` with elevation up,
//!   `perspective` as a camera looking along `+z` with `y` down sees it. The
//!   longer side of the data area is about one pixel per median point spacing,
//!   clamped to [`Params::min_side`]..=[`Params::max_side`]. For `xy` views the
//!   shade is a hill shade lit from the north-west and the height (higher is
//!   lighter).
//! * Over the data: the regions left out as small (contours under
//!   `min_contour` points: noise, not holes) faintly, their no-data pixels pale
//!   purple inside a thin outline; border loops (black, white halo), hole contours
//!   (class colour, black halo), islands (dashed, in their hole's colour), and each
//!   hole's id in a white box beside its contour (with cross-view evidence,
//!   followed by its verdict: `:A` artifact, `:O` opening, `:?` none; a legend
//!   item counts them). A hole smaller than
//!   [`MARK_SIDE`] units across also gets a ring in its class colour around it,
//!   so that a hole of a few pixels can be found at the image's size.
//! * Under the data area, a legend strip: the title, then each class with its
//!   count, border, island and small region.
//!
//! Line widths and text scale with the data area: one unit is 1/400 of its longer
//! side (at least 1 pixel); contours are 1.5 units wide with a 0.75-unit halo, and
//! text is 8 x 8 pixels times `round(1 unit)`, at least 2 (16-pixel glyphs).

use crate::geom::{cross, dot, normalize as unit, sub};
use crate::mesh::projection::{project, range_of};
use crate::outcome::Class;
use crate::outcome::ViewOutcome;
use crate::view::{InputKind, P3, Projection};

use super::canvas::{Canvas, Dash, RenderError};
use super::font::{GLYPH, draw_text, text_width};
use super::{BLACK, BORDER, Rgb, SMALL, SMALL_FILL, WHITE, class_colour};

/// Sizes of the overlay. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Text of the legend's first line (e.g. the input and view), none: no title.
    pub title: Option<String>,
    /// Smallest longer side of the data area, pixels (default 400).
    pub min_side: u32,
    /// Largest longer side of the data area of scattered points and meshes,
    /// pixels (default 2048).
    pub max_side: u32,
    /// Largest longer side of the data area of an organized view, pixels (default
    /// 4096); up to it a grid is drawn one image pixel per grid pixel.
    pub max_grid_side: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            title: None,
            min_side: 400,
            max_side: 2048,
            max_grid_side: 4096,
        }
    }
}

const BACKGROUND: Rgb = WHITE;

/// Holes whose contour's box is under this many units on its longer side are
/// ringed (the dragon sample's are 3 x 9 and 7 x 12 pixels, under 11 units).
pub const MARK_SIDE: f64 = 12.0;

/// Radius of the ring around a small hole, units (at least; larger when the
/// hole's box needs it).
const MARK_RADIUS: f64 = 6.0;
const LEGEND_RULE: Rgb = [160, 160, 160];

/// How view positions map to image pixels.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Display position of each point (`None`: could not be projected), in
    /// image pixels of the data area.
    pub points: Vec<Option<[f64; 2]>>,
    /// Width of the data area (and of the image), pixels.
    pub width: u32,
    /// Height of the data area, pixels (the legend strip is below it).
    pub height: u32,
    /// Image pixels per domain unit (per grid pixel for organized views).
    pub scale: f64,
    /// One unit of line width, pixels.
    pub unit: f64,
}

impl Frame {
    /// The frame of view `o` with sizes `p`.
    pub fn of(o: &ViewOutcome, p: &Params) -> Frame {
        let min_side = f64::from(p.min_side.max(16));
        if let Some(g) = &o.view.grid {
            let longest = f64::from(g.width.max(g.height).max(1));
            let max_side = f64::from(p.max_grid_side.max(16));
            let scale = if longest < min_side {
                (min_side / longest).ceil()
            } else if longest > max_side {
                max_side / longest
            } else {
                1.0
            };
            let points = g
                .pixels
                .iter()
                .map(|&[u, v]| {
                    let row = display_row(o, v);
                    Some([(f64::from(u) + 0.5) * scale, (f64::from(row) + 0.5) * scale])
                })
                .collect();
            let width = (f64::from(g.width) * scale).round().max(1.0) as u32;
            let height = (f64::from(g.height) * scale).round().max(1.0) as u32;
            return Frame::new(points, width, height, scale);
        }
        let domain = display_domain(o);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in domain.iter().flatten() {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return Frame::new(vec![None; domain.len()], p.min_side, p.min_side, 1.0);
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let extent = if extent > 0.0 { extent } else { 1.0 };
        let max_side = f64::from(p.max_side.max(p.min_side).max(16));
        let natural = extent / o.mesh.median_spacing;
        let side = if natural.is_finite() && natural > 0.0 {
            natural.clamp(min_side, max_side)
        } else {
            max_side
        };
        // A margin keeps contours on the outermost points whole.
        let margin = (side / 50.0).ceil();
        let scale = (side - 2.0 * margin) / extent;
        let points = domain
            .iter()
            .map(|q| {
                q.map(|q| {
                    [
                        (q[0] - lo[0]) * scale + margin,
                        (q[1] - lo[1]) * scale + margin,
                    ]
                })
            })
            .collect();
        let width = ((hi[0] - lo[0]) * scale + 2.0 * margin).ceil().max(1.0) as u32;
        let height = ((hi[1] - lo[1]) * scale + 2.0 * margin).ceil().max(1.0) as u32;
        Frame::new(points, width, height, scale)
    }

    fn new(points: Vec<Option<[f64; 2]>>, width: u32, height: u32, scale: f64) -> Frame {
        let unit = (f64::from(width.max(height)) / 400.0).max(1.0);
        Frame {
            points,
            width,
            height,
            scale,
            unit,
        }
    }

    /// Image position of point `i`.
    pub fn point(&self, i: u32) -> Option<[f64; 2]> {
        self.points.get(i as usize).copied().flatten()
    }

    /// Text scale (integer multiple of the 8-pixel font): `round(unit)`, at
    /// least 2.
    pub fn text_scale(&self) -> u32 {
        self.unit.round().max(2.0) as u32
    }
}

/// 2D positions of an unorganized view, oriented for reading (see the module
/// docs).
fn display_domain(o: &ViewOutcome) -> Vec<Option<[f64; 2]>> {
    if o.mesh.projection == Projection::Perspective {
        return camera_domain(o);
    }
    let projected = match project(&o.view, o.mesh.projection) {
        Ok(p) => p.positions,
        Err(_) => return vec![None; o.view.points.len()],
    };
    projected
        .into_iter()
        .map(|q| {
            q.map(|[a, b]| match o.mesh.projection {
                Projection::Pixel => [a, b],
                Projection::Xy => [a, -b],
                Projection::Spherical => [-a, -b],
                Projection::Perspective => [a, b],
            })
        })
        .collect()
}

/// The perspective domain (central projection onto the plane normal to the mean
/// viewing direction `d`, as [`project`] does) in camera axes: rows follow the
/// world `+y` (OpenCV's "down"), or `+z` when `d` is along `y`; columns are
/// `row x d`. Differs from [`project`]'s axes by a rotation only.
fn camera_domain(o: &ViewOutcome) -> Vec<Option<[f64; 2]>> {
    let vp = o.view.viewpoint;
    let mut sum = [0.0; 3];
    for p in &o.view.points {
        if let Some(u) = unit(sub(*p, vp)) {
            sum = [sum[0] + u[0], sum[1] + u[1], sum[2] + u[2]];
        }
    }
    let d = unit(sum).unwrap_or([0.0, 0.0, 1.0]);
    let reject = |a: P3| unit(sub(a, d.map(|v| v * dot(a, d))));
    let row = reject([0.0, 1.0, 0.0])
        .filter(|_| d[1].abs() < 0.99)
        .or_else(|| reject([0.0, 0.0, 1.0]))
        .unwrap_or([1.0, 0.0, 0.0]);
    let col = cross(row, d);
    o.view
        .points
        .iter()
        .map(|p| {
            let q = sub(*p, vp);
            let depth = dot(q, d);
            (depth > 0.0).then(|| [dot(q, col) / depth, dot(q, row) / depth])
        })
        .collect()
}

/// Grey shade of the surface: lighting by the normal, brightness by distance.
struct Shader {
    viewpoint: P3,
    projection: Projection,
    lo: f64,
    hi: f64,
}

impl Shader {
    fn new(o: &ViewOutcome) -> Shader {
        let projection = o.mesh.projection;
        let mut keys: Vec<f64> = o
            .view
            .points
            .iter()
            .map(|p| range_of(*p, o.view.viewpoint, projection))
            .filter(|k| k.is_finite())
            .collect();
        keys.sort_by(f64::total_cmp);
        let at = |f: f64| {
            keys.get(((keys.len().saturating_sub(1)) as f64 * f) as usize)
                .copied()
                .unwrap_or(0.0)
        };
        Shader {
            viewpoint: o.view.viewpoint,
            projection,
            lo: at(0.02),
            hi: at(0.98),
        }
    }

    /// The depth-buffer key of a point: smaller is in front.
    fn key(&self, p: P3) -> f64 {
        match self.projection {
            Projection::Xy => -p[2],
            _ => range_of(p, self.viewpoint, self.projection),
        }
    }

    fn grey(&self, p: P3, normal: Option<P3>) -> Rgb {
        let r = range_of(p, self.viewpoint, self.projection);
        let span = self.hi - self.lo;
        let mut t = if span > 0.0 {
            ((r - self.lo) / span).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let lambert = match (self.projection, normal.and_then(unit)) {
            (_, None) => 1.0,
            (Projection::Xy, Some(n)) => {
                let n = if n[2] < 0.0 { n.map(|v| -v) } else { n };
                let l = [-1.0 / 6f64.sqrt(), 1.0 / 6f64.sqrt(), 2.0 / 6f64.sqrt()];
                dot(n, l).max(0.0)
            }
            (_, Some(n)) => unit(sub(self.viewpoint, p)).map_or(1.0, |d| dot(n, d).abs()),
        };
        if self.projection != Projection::Xy {
            t = 1.0 - t;
        }
        let g = 30.0 + 175.0 * (0.25 + 0.75 * lambert) * (0.55 + 0.45 * t);
        let g = g.clamp(0.0, 255.0) as u8;
        [g, g, g]
    }
}

/// The image row of grid row `v`. Image-like grids (EXR, OpenCV convention) run
/// top to bottom; Stanford `range_grid` rows run bottom to top (y grows with the
/// row, docs/INPUTS.md), so they are flipped to show the object upright.
fn display_row(o: &ViewOutcome, v: u32) -> u32 {
    match (&o.view.grid, o.view.kind) {
        (Some(g), InputKind::PlyGrid) => g.height.saturating_sub(1).saturating_sub(v),
        _ => v,
    }
}

/// Largest grid whose pixel index is built for normals (cells).
const MAX_GRID_CELLS: u64 = 1 << 26;

fn draw_grid(o: &ViewOutcome, frame: &Frame, shader: &Shader, canvas: &mut Canvas) {
    let Some(g) = &o.view.grid else { return };
    let (w, h) = (g.width as usize, g.height as usize);
    let index = (u64::from(g.width) * u64::from(g.height) <= MAX_GRID_CELLS).then(|| {
        let mut index = vec![u32::MAX; w * h];
        for (i, &[u, v]) in g.pixels.iter().enumerate() {
            if let Some(slot) = index.get_mut(v as usize * w + u as usize) {
                *slot = i as u32;
            }
        }
        index
    });
    let pts = &o.view.points;
    let at = |u: i64, v: i64| -> Option<P3> {
        let index = index.as_ref()?;
        if u < 0 || v < 0 || u as usize >= w || v as usize >= h {
            return None;
        }
        let i = *index.get(v as usize * w + u as usize)?;
        pts.get(i as usize).copied()
    };
    let s = frame.scale;
    for (i, &[u, v]) in g.pixels.iter().enumerate() {
        let p = pts[i];
        let (u, v) = (i64::from(u), i64::from(v));
        let du = match (at(u + 1, v), at(u - 1, v)) {
            (Some(a), Some(b)) => Some(sub(a, b)),
            (Some(a), None) => Some(sub(a, p)),
            (None, Some(b)) => Some(sub(p, b)),
            (None, None) => None,
        };
        let dv = match (at(u, v + 1), at(u, v - 1)) {
            (Some(a), Some(b)) => Some(sub(a, b)),
            (Some(a), None) => Some(sub(a, p)),
            (None, Some(b)) => Some(sub(p, b)),
            (None, None) => None,
        };
        let normal = du.zip(dv).map(|(a, b)| cross(a, b));
        let c = shader.grey(p, normal);
        let row = i64::from(display_row(o, v as u32));
        let (x0, y0) = (
            (u as f64 * s).floor() as i64,
            (row as f64 * s).floor() as i64,
        );
        let (x1, y1) = (
            (((u + 1) as f64) * s).floor().max(x0 as f64 + 1.0) as i64,
            (((row + 1) as f64) * s).floor().max(y0 as f64 + 1.0) as i64,
        );
        canvas.fill_rect(x0, y0, x1, y1, c);
    }
}

fn draw_surface(o: &ViewOutcome, frame: &Frame, shader: &Shader, canvas: &mut Canvas) {
    let pts = &o.view.points;
    let mut depth = vec![f32::INFINITY; frame.width as usize * frame.height as usize];
    for f in &o.detection.faces {
        let (Some(a), Some(b), Some(c)) = (frame.point(f[0]), frame.point(f[1]), frame.point(f[2]))
        else {
            continue;
        };
        let Some(p) = f
            .map(|i| pts.get(i as usize).copied())
            .into_iter()
            .collect::<Option<Vec<P3>>>()
        else {
            continue;
        };
        let centroid = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
        let colour = shader.grey(centroid, Some(cross(sub(p[1], p[0]), sub(p[2], p[0]))));
        let key = [shader.key(p[0]), shader.key(p[1]), shader.key(p[2])];
        canvas.triangle([a, b, c], key, colour, &mut depth);
    }
    // Points no triangle covers (isolated points, or no faces at all).
    let r = (0.5 * o.mesh.median_spacing * frame.scale).clamp(0.5, 4.0 * frame.unit);
    for (i, q) in frame.points.iter().enumerate() {
        let Some([x, y]) = *q else { continue };
        let (px, py) = (x.floor() as i64, y.floor() as i64);
        let free = px >= 0
            && py >= 0
            && (px as u32) < frame.width
            && (py as u32) < frame.height
            && depth[py as usize * frame.width as usize + px as usize].is_infinite();
        if free {
            canvas.disc(x, y, r, shader.grey(pts[i], None));
        }
    }
}

/// Draws the closed loop `lp` (point indices), solid or dashed with dashes of
/// `dash` pixels (gaps 3/4 of that).
fn draw_loop(
    canvas: &mut Canvas,
    frame: &Frame,
    lp: &[u32],
    width: f64,
    colour: Rgb,
    dash: Option<f64>,
) {
    let n = lp.len();
    let dashed = dash.is_some();
    let mut dash = Dash {
        on: dash.unwrap_or(1.0),
        off: 0.75 * dash.unwrap_or(1.0),
        pos: 0.0,
    };
    for k in 0..n {
        let (Some(a), Some(b)) = (frame.point(lp[k]), frame.point(lp[(k + 1) % n])) else {
            continue;
        };
        canvas.line(a, b, width, colour, dashed.then_some(&mut dash));
    }
}

/// The contour's bounding box in the image: `[x0, y0, x1, y1]`.
fn bbox(frame: &Frame, lp: &[u32]) -> Option<[f64; 4]> {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for q in lp.iter().filter_map(|&i| frame.point(i)) {
        b = [
            b[0].min(q[0]),
            b[1].min(q[1]),
            b[2].max(q[0]),
            b[3].max(q[1]),
        ];
    }
    b[0].is_finite().then_some(b)
}

/// The ring around a hole whose contour box `b` is under [`MARK_SIDE`] units on
/// its longer side: centre and radius, pixels.
fn small_hole_ring(frame: &Frame, b: [f64; 4]) -> Option<([f64; 2], f64)> {
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    if w.max(h) >= MARK_SIDE * frame.unit {
        return None;
    }
    let r = (MARK_RADIUS * frame.unit).max(0.5 * w.hypot(h) + 2.0 * frame.unit);
    Some(([0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3])], r))
}

/// A circle of radius `r` around `c`, `width` pixels wide.
fn ring(canvas: &mut Canvas, c: [f64; 2], r: f64, width: f64, colour: Rgb) {
    const SEGMENTS: usize = 48;
    let at = |k: usize| {
        let t = std::f64::consts::TAU * k as f64 / SEGMENTS as f64;
        [c[0] + r * t.cos(), c[1] + r * t.sin()]
    };
    for k in 0..SEGMENTS {
        canvas.line(at(k), at(k + 1), width, colour, None);
    }
}

/// Where a label of `size` goes beside the contour box `b`: the first corner
/// (right, left; top, bottom) that overlaps nothing `placed` (labels, contour
/// boxes), else the right side shifted down until free.
fn place_label(
    frame: &Frame,
    b: [f64; 4],
    size: [f64; 2],
    gap: f64,
    placed: &[[f64; 4]],
) -> [f64; 2] {
    let [tw, th] = size;
    let (w, h) = (f64::from(frame.width), f64::from(frame.height));
    let fit = |x: f64, y: f64| {
        [
            x.clamp(0.0, (w - tw).max(0.0)),
            y.clamp(0.0, (h - th).max(0.0)),
        ]
    };
    let free = |[x, y]: [f64; 2]| {
        placed
            .iter()
            .all(|r| x + tw <= r[0] || x >= r[2] || y + th <= r[1] || y >= r[3])
    };
    let (right, left) = (b[2] + gap, b[0] - gap - tw);
    let (top, bottom) = (b[1], b[3] - th);
    let corners = [[right, top], [left, top], [right, bottom], [left, bottom]];
    if let Some(c) = corners.iter().map(|&[x, y]| fit(x, y)).find(|&c| free(c)) {
        return c;
    }
    (1..64)
        .map(|k| fit(right, top + k as f64 * th))
        .find(|&c| free(c))
        .unwrap_or_else(|| fit(right, top))
}

/// A text label in a white box with a coloured frame.
fn label(canvas: &mut Canvas, x: i64, y: i64, text: &str, scale: u32, frame_colour: Rgb) {
    let pad = i64::from(scale);
    let (w, h) = (
        i64::from(text_width(text, scale)) + 2 * pad,
        i64::from(GLYPH * scale) + 2 * pad,
    );
    let f = i64::from(scale.div_ceil(2));
    canvas.fill_rect(x - f, y - f, x + w + f, y + h + f, frame_colour);
    canvas.fill_rect(x, y, x + w, y + h, WHITE);
    draw_text(canvas, x + pad, y + pad, text, scale, BLACK);
}

/// A hole's label: its id, and with cross-view evidence (`detect --poses`) its
/// verdict: `:A` artifact, `:O` opening (both set the class: `class_source`
/// `evidence`), `:?` no decisive verdict (the model's class stands).
fn hole_label(h: &crate::outcome::HoleOutcome) -> String {
    use crate::outcome::Verdict;
    match &h.evidence {
        None => h.hole.id.to_string(),
        Some(e) => {
            let v = match e.verdict {
                Verdict::Artifact => 'A',
                Verdict::Opening => 'O',
                Verdict::None => '?',
            };
            format!("{}:{v}", h.hole.id)
        }
    }
}

/// The view drawn as an image (data area plus legend strip).
pub fn render(o: &ViewOutcome, p: &Params) -> Canvas {
    let frame = Frame::of(o, p);
    let scale = frame.text_scale();
    let legend = legend_items(o, p, frame.width, scale);
    let glyph = i64::from(GLYPH * scale);
    let rows = layout_legend(&legend, frame.width, scale);
    let legend_h = (2 * glyph + (rows.len() as i64 - 1).max(0) * pitch(glyph) + glyph / 2) as u32;
    let mut canvas = Canvas::new(frame.width, frame.height + legend_h, BACKGROUND);
    let shader = Shader::new(o);
    if o.view.grid.is_some() {
        draw_grid(o, &frame, &shader, &mut canvas);
    } else {
        draw_surface(o, &frame, &shader, &mut canvas);
    }
    let core = 1.5 * frame.unit;
    let halo = core + 1.5 * frame.unit;
    let dash = Some(4.0 * core);
    for lp in &o.detection.small_regions {
        let poly: Vec<[f64; 2]> = lp.iter().filter_map(|&i| frame.point(i)).collect();
        if poly.len() == lp.len() {
            canvas.fill_polygon(
                &poly,
                |_, _, old| {
                    if old == BACKGROUND { SMALL_FILL } else { old }
                },
            );
        }
        draw_loop(&mut canvas, &frame, lp, frame.unit, SMALL, None);
    }
    for b in &o.detection.borders {
        draw_loop(&mut canvas, &frame, &b.vertices, halo, WHITE, None);
        draw_loop(&mut canvas, &frame, &b.vertices, core, BORDER, None);
    }
    for h in &o.holes {
        draw_loop(&mut canvas, &frame, &h.hole.contour, halo, BLACK, None);
        for island in &h.hole.islands {
            draw_loop(&mut canvas, &frame, island, halo, BLACK, dash);
        }
    }
    for h in &o.holes {
        let c = class_colour(h.classification.class);
        draw_loop(&mut canvas, &frame, &h.hole.contour, core, c, None);
        for island in &h.hole.islands {
            draw_loop(&mut canvas, &frame, island, core, c, dash);
        }
    }
    // Holes of a few pixels get a ring; their label goes beside the ring.
    let boxes: Vec<Option<[f64; 4]>> = o
        .holes
        .iter()
        .map(|h| {
            let b = bbox(&frame, &h.hole.contour)?;
            let Some((c, r)) = small_hole_ring(&frame, b) else {
                return Some(b);
            };
            let colour = class_colour(h.classification.class);
            ring(&mut canvas, c, r, halo, BLACK);
            ring(&mut canvas, c, r, core, colour);
            Some([c[0] - r, c[1] - r, c[0] + r, c[1] + r])
        })
        .collect();
    // Labels avoid each other and every contour.
    let mut placed: Vec<[f64; 4]> = boxes
        .iter()
        .flatten()
        .map(|b| [b[0] - halo, b[1] - halo, b[2] + halo, b[3] + halo])
        .collect();
    for (h, b) in o.holes.iter().zip(&boxes) {
        let Some(b) = *b else {
            continue;
        };
        let text = hole_label(h);
        let tw = f64::from(text_width(&text, scale) + 3 * scale);
        let th = f64::from((GLYPH + 3) * scale);
        let [x, y] = place_label(&frame, b, [tw, th], halo + f64::from(scale), &placed);
        placed.push([x, y, x + tw, y + th]);
        label(
            &mut canvas,
            x as i64,
            y as i64,
            &text,
            scale,
            class_colour(h.classification.class),
        );
    }
    draw_legend(&mut canvas, &frame, &legend, &rows);
    canvas
}

/// The overlay of view `o` as PNG bytes.
pub fn png(o: &ViewOutcome, p: &Params) -> Result<Vec<u8>, RenderError> {
    render(o, p).encode_png()
}

/// One legend entry: a line sample (or none, for the title) and its text.
struct Item {
    swatch: Option<(Rgb, Rgb, bool)>,
    text: String,
}

fn legend_items(o: &ViewOutcome, p: &Params, width: u32, scale: u32) -> Vec<Item> {
    let mut items = Vec::new();
    if let Some(t) = &p.title {
        // Long titles keep their end (the file name) and lose their start.
        let room = (width / (GLYPH * scale)).saturating_sub(2) as usize;
        let n = t.chars().count();
        let text = if n > room && room > 3 {
            let tail: String = t.chars().skip(n - (room - 3)).collect();
            format!("...{tail}")
        } else {
            t.clone()
        };
        items.push(Item { swatch: None, text });
    }
    for class in [Class::Artifact, Class::Opening, Class::Unclassified] {
        let n = o
            .holes
            .iter()
            .filter(|h| h.classification.class == class)
            .count();
        items.push(Item {
            swatch: Some((class_colour(class), BLACK, false)),
            text: format!("{} {n}", class.name()),
        });
    }
    items.push(Item {
        swatch: Some((BORDER, WHITE, false)),
        text: format!("border {}", o.detection.borders.len()),
    });
    let islands: usize = o.holes.iter().map(|h| h.hole.islands.len()).sum();
    items.push(Item {
        swatch: Some((class_colour(Class::Opening), BLACK, true)),
        text: format!("island {islands}"),
    });
    items.push(Item {
        swatch: Some((SMALL, SMALL_FILL, false)),
        text: format!("small {}", o.detection.small_regions.len()),
    });
    if o.holes.iter().any(|h| h.evidence.is_some()) {
        let count = |v: crate::outcome::Verdict| {
            o.holes
                .iter()
                .filter(|h| h.evidence.as_ref().is_some_and(|e| e.verdict == v))
                .count()
        };
        use crate::outcome::Verdict;
        items.push(Item {
            swatch: None,
            text: format!(
                "evidence :A {} :O {} :? {}",
                count(Verdict::Artifact),
                count(Verdict::Opening),
                count(Verdict::None)
            ),
        });
    }
    items
}

fn item_width(item: &Item, scale: u32) -> i64 {
    let glyph = i64::from(GLYPH * scale);
    let swatch = if item.swatch.is_some() {
        SWATCH * glyph / 2
    } else {
        0
    };
    swatch + i64::from(text_width(&item.text, scale)) + glyph
}

/// Splits the legend into rows that fit `width`; the title has a row of its own.
fn layout_legend(items: &[Item], width: u32, scale: u32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    let glyph = i64::from(GLYPH * scale);
    for (i, item) in items.iter().enumerate() {
        let w = item_width(item, scale);
        let fits = used + w <= i64::from(width) - glyph / 2;
        match rows.last_mut() {
            Some(row)
                if fits && item.swatch.is_some() && i > 0 && items[i - 1].swatch.is_some() =>
            {
                row.push(i);
                used += w;
            }
            _ => {
                rows.push(vec![i]);
                used = w;
            }
        }
    }
    rows
}

/// Width of a legend line sample with its gap, in half glyphs.
const SWATCH: i64 = 5;

/// Distance between legend rows.
fn pitch(glyph: i64) -> i64 {
    3 * glyph / 2
}

fn draw_legend(canvas: &mut Canvas, frame: &Frame, items: &[Item], rows: &[Vec<usize>]) {
    let scale = frame.text_scale();
    let glyph = i64::from(GLYPH * scale);
    let top = i64::from(frame.height);
    let rule = frame.unit.round().max(1.0) as i64;
    canvas.fill_rect(0, top, i64::from(frame.width), top + rule, LEGEND_RULE);
    let core = 1.5 * frame.unit;
    let halo = core + 1.5 * frame.unit;
    for (r, row) in rows.iter().enumerate() {
        let y = top + glyph + r as i64 * pitch(glyph);
        let mut x = glyph / 2;
        for &i in row {
            let item = &items[i];
            if let Some((c, halo_c, dashed)) = item.swatch {
                let mid = (y + glyph / 2) as f64;
                let (a, b) = ([x as f64, mid], [(x + 3 * glyph / 2) as f64, mid]);
                let mut dash = Dash {
                    on: 4.0 * core,
                    off: 3.0 * core,
                    pos: 0.0,
                };
                let mut dash2 = dash;
                canvas.line(a, b, halo, halo_c, dashed.then_some(&mut dash));
                canvas.line(a, b, core, c, dashed.then_some(&mut dash2));
                x += SWATCH * glyph / 2;
            }
            draw_text(canvas, x, y, &item.text, scale, BLACK);
            x += i64::from(text_width(&item.text, scale)) + glyph;
        }
    }
}
