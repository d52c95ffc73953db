//! The camera of an organized view and its per-pixel depth map: what lets one
//! view's point be looked up in another view's pixels.
//!
//! * Depth images have pinhole intrinsics: `u = fx x / z + cx`, depth `z`.
//! * Stanford range grids (`range_grid` PLY) have no single centre of
//!   projection (the Cyberware head moves along the rows). Their camera is
//!   fitted to the grid: `(u, v)` as a function of the point (least
//!   squares over every measured cell, a quadratic polynomial of the point: an
//!   affine map leaves 0.9 cells, a projective one 0.7, the quadratic 0.25 on
//!   the bunny scans), depth along the fitted viewing axis (the direction along
//!   which `(u, v)` does not change at the scan's centre, oriented away from the
//!   assumed viewpoint); a pixel's point at a depth is found by Newton's method.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::geom::{cross, dot, normalize, sub};
use crate::view::{InputKind, Intrinsics, P3, RangeView};

/// How a view's frame maps to its pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A pinhole depth image.
    Pinhole(Intrinsics),
    /// A fitted affine grid camera (range grids).
    Grid(GridCamera),
}

/// `u` and `v` as quadratic polynomials of the point (centred on `centre` and
/// scaled by `scale`), depth `axis . p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridCamera {
    /// Coefficients of `u` over [`quadratic_terms`].
    pub u: [f64; TERMS],
    /// Coefficients of `v`.
    pub v: [f64; TERMS],
    /// Centre of the fitted points.
    pub centre: P3,
    /// Scale applied after centring.
    pub scale: f64,
    /// Unit viewing direction (along which `(u, v)` does not change at the centre).
    pub axis: P3,
    /// Median distance between measured grid neighbours, scene units.
    pub spacing: f64,
    /// Median residual of the fit, pixels.
    pub residual: f64,
}

/// Terms of a quadratic polynomial in three variables.
pub const TERMS: usize = 10;

/// `1, x, y, z, xx, xy, xz, yy, yz, zz`.
pub fn quadratic_terms(x: P3) -> [f64; TERMS] {
    [
        1.0,
        x[0],
        x[1],
        x[2],
        x[0] * x[0],
        x[0] * x[1],
        x[0] * x[2],
        x[1] * x[1],
        x[1] * x[2],
        x[2] * x[2],
    ]
}

/// The gradient of `c . quadratic_terms(x)` with respect to `x`.
fn quadratic_gradient(c: &[f64; TERMS], x: P3) -> P3 {
    [
        c[1] + 2.0 * c[4] * x[0] + c[5] * x[1] + c[6] * x[2],
        c[2] + c[5] * x[0] + 2.0 * c[7] * x[1] + c[8] * x[2],
        c[3] + c[6] * x[0] + c[8] * x[1] + 2.0 * c[9] * x[2],
    ]
}

impl GridCamera {
    fn local(&self, p: P3) -> P3 {
        sub(p, self.centre).map(|c| c * self.scale)
    }

    fn eval(&self, p: P3) -> [f64; 2] {
        let t = quadratic_terms(self.local(p));
        let dot_t = |c: &[f64; TERMS]| c.iter().zip(&t).map(|(a, b)| a * b).sum::<f64>();
        [dot_t(&self.u), dot_t(&self.v)]
    }

    /// The point of pixel `(u, v)` at depth `d`, by Newton's method.
    fn solve(&self, u: f64, v: f64, d: f64) -> P3 {
        let mut p = self.centre;
        let shift = d - dot(self.axis, p);
        p = [0, 1, 2].map(|k| p[k] + shift * self.axis[k]);
        for _ in 0..12 {
            let [fu, fv] = self.eval(p);
            let x = self.local(p);
            let gu = quadratic_gradient(&self.u, x).map(|c| c * self.scale);
            let gv = quadratic_gradient(&self.v, x).map(|c| c * self.scale);
            let m = Matrix3::new(
                gu[0],
                gu[1],
                gu[2],
                gv[0],
                gv[1],
                gv[2],
                self.axis[0],
                self.axis[1],
                self.axis[2],
            );
            let f = Vector3::new(fu - u, fv - v, dot(self.axis, p) - d);
            let Some(step) = m.lu().solve(&f) else {
                return [f64::NAN; 3];
            };
            p = [p[0] - step[0], p[1] - step[1], p[2] - step[2]];
            if step.norm() < 1e-12 * (1.0 + crate::geom::norm(p)) {
                break;
            }
        }
        p
    }
}

impl Camera {
    /// Pixel `(u, v)` (continuous; pixel centres are integers) and depth of a
    /// point of the view's frame; `None` behind a pinhole camera.
    pub fn project(&self, p: P3) -> Option<([f64; 2], f64)> {
        match self {
            Camera::Pinhole(k) => (p[2] > 1e-9)
                .then(|| ([k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy], p[2])),
            Camera::Grid(g) => Some((g.eval(p), dot(g.axis, p))),
        }
    }

    /// The point of pixel `(u, v)` at `depth`.
    pub fn unproject(&self, u: f64, v: f64, depth: f64) -> P3 {
        match self {
            Camera::Pinhole(k) => k.unproject_planar(u, v, depth),
            Camera::Grid(g) => g.solve(u, v, depth),
        }
    }

    /// The quantity the spanning membrane interpolates: inverse depth for a
    /// pinhole camera (planes are linear in it), depth for a grid camera.
    pub fn span_value(&self, depth: f64) -> f64 {
        match self {
            Camera::Pinhole(_) => 1.0 / depth,
            Camera::Grid(_) => depth,
        }
    }

    /// The inverse of [`Camera::span_value`].
    pub fn span_depth(&self, value: f64) -> f64 {
        match self {
            Camera::Pinhole(_) => 1.0 / value,
            Camera::Grid(_) => value,
        }
    }

    /// Whether the camera is a pinhole.
    pub fn is_pinhole(&self) -> bool {
        matches!(self, Camera::Pinhole(_))
    }
}

/// An organized view as a per-pixel map: the point (view frame) and depth of
/// each measured pixel, NaN elsewhere.
#[derive(Debug, Clone)]
pub struct DepthMap {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Point of each pixel, row-major (NaN: no reading).
    pub points: Vec<P3>,
    /// Depth of each pixel (NaN: no reading).
    pub depth: Vec<f64>,
    /// The camera.
    pub camera: Camera,
}

impl DepthMap {
    /// The map of an organized view; `None` for scattered points and meshes, and
    /// for a range grid whose camera cannot be fitted.
    pub fn from_view(view: &RangeView) -> Option<DepthMap> {
        let grid = view.grid.as_ref()?;
        let (w, h) = (grid.width as usize, grid.height as usize);
        let mut points = vec![[f64::NAN; 3]; w.checked_mul(h)?];
        for (p, px) in view.points.iter().zip(&grid.pixels) {
            let (u, v) = (px[0] as usize, px[1] as usize);
            if u < w && v < h {
                points[v * w + u] = *p;
            }
        }
        let camera = match (view.intrinsics, view.kind) {
            (Some(k), _) => Camera::Pinhole(k),
            (None, InputKind::PlyGrid) => {
                Camera::Grid(fit_grid_camera(&points, grid.width, view.viewpoint)?)
            }
            (None, _) => return None,
        };
        let depth = points
            .iter()
            .map(|&p| {
                if p[0].is_nan() {
                    f64::NAN
                } else {
                    camera.project(p).map_or(f64::NAN, |(_, d)| d)
                }
            })
            .collect();
        Some(DepthMap {
            width: grid.width,
            height: grid.height,
            points,
            depth,
            camera,
        })
    }

    /// Index of pixel `(u, v)`.
    pub fn index(&self, u: u32, v: u32) -> usize {
        v as usize * self.width as usize + u as usize
    }

    /// The nearest pixel of a continuous position, if inside.
    pub fn pixel_at(&self, p: [f64; 2]) -> Option<usize> {
        let (u, v) = (p[0].round(), p[1].round());
        if u < 0.0 || v < 0.0 || u >= f64::from(self.width) || v >= f64::from(self.height) {
            return None;
        }
        Some(v as usize * self.width as usize + u as usize)
    }

    /// Where this map's camera sees point `p` (in its frame): the nearest
    /// pixel and `p`'s depth along the camera, if inside the image.
    pub fn look_up(&self, p: P3) -> Option<(usize, f64)> {
        let (px, depth) = self.camera.project(p)?;
        Some((self.pixel_at(px)?, depth))
    }

    /// The surface normal at pixel `i` from its four grid neighbours (central
    /// differences), `None` at a missing neighbour or a depth step larger than
    /// `max_step`.
    pub fn normal(&self, i: usize, max_step: f64) -> Option<P3> {
        let w = self.width as usize;
        let (u, v) = (i % w, i / w);
        if u == 0 || v == 0 || u + 1 >= w || v + 1 >= self.height as usize {
            return None;
        }
        let at = |j: usize| {
            let p = self.points[j];
            (!p[0].is_nan() && (self.depth[j] - self.depth[i]).abs() <= max_step).then_some(p)
        };
        let (l, r, t, b) = (at(i - 1)?, at(i + 1)?, at(i - w)?, at(i + w)?);
        let n = normalize(cross(sub(r, l), sub(b, t)))?;
        // Oriented toward the sensor side: against the depth axis.
        let towards = self
            .camera
            .unproject(u as f64, v as f64, self.depth[i] - 1.0);
        let dir = sub(towards, self.points[i]);
        Some(if dot(n, dir) < 0.0 { n.map(|c| -c) } else { n })
    }
}

/// Fits the grid camera of a range grid (`points` row-major, NaN for empty
/// cells); `None` with fewer than 64 measured cells or a degenerate fit.
pub fn fit_grid_camera(points: &[P3], width: u32, viewpoint: P3) -> Option<GridCamera> {
    let w = width as usize;
    let measured: Vec<(usize, P3)> = points
        .iter()
        .enumerate()
        .filter(|(_, p)| !p[0].is_nan())
        .map(|(i, p)| (i, *p))
        .collect();
    if measured.len() < 64 {
        return None;
    }
    let n = measured.len() as f64;
    let mut centre = [0.0; 3];
    for (_, p) in &measured {
        for k in 0..3 {
            centre[k] += p[k] / n;
        }
    }
    let spread = measured
        .iter()
        .map(|(_, p)| crate::geom::dist_sq(*p, centre))
        .sum::<f64>()
        / n;
    let scale = 1.0 / spread.sqrt().max(1e-12);
    let local = |p: P3| sub(p, centre).map(|c| c * scale);
    let mut ata = DMatrix::<f64>::zeros(TERMS, TERMS);
    let mut bu = DVector::<f64>::zeros(TERMS);
    let mut bv = DVector::<f64>::zeros(TERMS);
    for &(i, p) in &measured {
        let t = quadratic_terms(local(p));
        let (u, v) = ((i % w) as f64, (i / w) as f64);
        for a in 0..TERMS {
            bu[a] += t[a] * u;
            bv[a] += t[a] * v;
            for b in 0..TERMS {
                ata[(a, b)] += t[a] * t[b];
            }
        }
    }
    // A whisker of ridge: a flat patch leaves the depth direction free.
    let ridge = 1e-10 * ata.trace() / TERMS as f64;
    for k in 1..TERMS {
        ata[(k, k)] += ridge;
    }
    let lu = ata.lu();
    let cu = lu.solve(&bu)?;
    let cv = lu.solve(&bv)?;
    let (mut u, mut v) = ([0.0; TERMS], [0.0; TERMS]);
    u.copy_from_slice(cu.as_slice());
    v.copy_from_slice(cv.as_slice());
    let mut axis = normalize(cross(
        quadratic_gradient(&u, [0.0; 3]),
        quadratic_gradient(&v, [0.0; 3]),
    ))?;
    if dot(axis, sub(centre, viewpoint)) < 0.0 {
        axis = axis.map(|x| -x);
    }
    let mut cam = GridCamera {
        u,
        v,
        centre,
        scale,
        axis,
        spacing: 0.0,
        residual: 0.0,
    };
    let step = (measured.len() / 4096).max(1);
    let mut residuals: Vec<f64> = measured
        .iter()
        .step_by(step)
        .map(|&(i, p)| {
            let [pu, pv] = cam.eval(p);
            ((pu - (i % w) as f64).powi(2) + (pv - (i / w) as f64).powi(2)).sqrt()
        })
        .collect();
    cam.residual = median(&mut residuals)?;
    let mut gaps = Vec::new();
    for &(i, p) in measured.iter().step_by(step) {
        if (i + 1) % w != 0 {
            let q = points[i + 1];
            if !q[0].is_nan() {
                gaps.push(crate::geom::dist(p, q));
            }
        }
    }
    cam.spacing = median(&mut gaps)?;
    (cam.spacing > 0.0 && cam.residual.is_finite()).then_some(cam)
}

/// The median of `v` (reordered), `None` when empty.
pub fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinhole_round_trip() {
        let cam = Camera::Pinhole(Intrinsics {
            fx: 585.0,
            fy: 585.0,
            cx: 320.0,
            cy: 240.0,
        });
        let p = cam.unproject(100.0, 50.0, 2.0);
        let (px, d) = cam.project(p).unwrap();
        assert!((px[0] - 100.0).abs() < 1e-9 && (px[1] - 50.0).abs() < 1e-9);
        assert!((d - 2.0).abs() < 1e-12);
        assert!(cam.project([0.0, 0.0, -1.0]).is_none());
    }

    #[test]
    fn grid_camera_of_a_tilted_plane_grid() {
        // An orthographic grid: u along x, v along y, 1 mm cells, depths along z.
        let (w, h) = (40u32, 30u32);
        let mut pts = Vec::new();
        for v in 0..h {
            for u in 0..w {
                let (x, y) = (f64::from(u) * 1e-3, f64::from(v) * 1e-3);
                pts.push([x, y, 1e-3 * f64::from((u * 7 + v * 3) % 5)]);
            }
        }
        let g = fit_grid_camera(&pts, w, [0.02, 0.015, -1.0]).unwrap();
        assert!(g.residual < 1e-6, "{}", g.residual);
        assert!(g.spacing >= 1e-3 && g.spacing < 5e-3, "{}", g.spacing);
        let cam = Camera::Grid(g);
        let (px, d) = cam.project(pts[5 * 40 + 7]).unwrap();
        assert!((px[0] - 7.0).abs() < 1e-6 && (px[1] - 5.0).abs() < 1e-6);
        let back = cam.unproject(7.0, 5.0, d);
        assert!(crate::geom::dist(back, pts[5 * 40 + 7]) < 1e-9);
        assert!(g.axis[2] > 0.0, "axis points away from the viewpoint");
    }
}
