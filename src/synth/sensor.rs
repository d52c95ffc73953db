//! The virtual structured-light range sensor: casts one ray per pixel (through the
//! pixel centre for the depth map, through a jittered position inside the pixel for
//! the scattered points) and decides, from the simulation alone, whether the pixel
//! gets a depth and why not.
//!
//! Order of the tests at the first surface hit: out of range, grazing incidence,
//! material patch (dark, specular, dim, glossy black), projector shadow (the projector cannot see
//! the point: occluded, or the surface faces away from it). A valid return gets
//! Gaussian depth noise of standard deviation `noise z^2` and is quantized to steps
//! of `quantization z^2` (disparity quantization).

use super::fixtures::Rng;
use super::raycast::{Frame, Hit, V3, add, dot, normalize, scale, sub};
use super::scene::{PatchKind, Scene};
use crate::view::Intrinsics;

/// Why a pixel has no depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Cause {
    /// The projector cannot see the surface the camera sees.
    Shadow,
    /// Dark material.
    Dark,
    /// Specular material near the mirror direction.
    Specular,
    /// Glossy black material away from normal incidence.
    Glossy,
    /// Incidence too grazing for a return.
    Grazing,
    /// Nothing within range (no surface, a surface too far, or a dim one).
    OutOfRange,
}

impl Cause {
    /// The label-file name of the cause.
    pub fn name(self) -> &'static str {
        match self {
            Cause::Shadow => "shadow",
            Cause::Dark => "dark",
            Cause::Specular => "specular",
            Cause::Glossy => "glossy",
            Cause::Grazing => "grazing",
            Cause::OutOfRange => "out_of_range",
        }
    }
}

/// What one ray saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Object and hit of the first surface, if any.
    pub hit: Option<(usize, Hit)>,
    /// The first cutout `(object, cutout)` crossed before that surface.
    pub portal: Option<(usize, usize)>,
    /// The measured point (noisy, quantized), camera frame; `None` when invalid.
    pub point: Option<V3>,
    /// Why there is no point.
    pub cause: Option<Cause>,
}

/// What a ray meets first: the surface hit `(object, hit)` and the first cutout
/// `(object, cutout)` crossed before it.
pub type Traced = (Option<(usize, Hit)>, Option<(usize, usize)>);

/// The first surface hit and the first portal before it, along `o + t d`.
pub fn trace(scene: &Scene, o: V3, d: V3) -> Traced {
    let mut solid: Option<(usize, Hit)> = None;
    let mut portals: Vec<(f64, usize, usize)> = Vec::new();
    for (i, obj) in scene.objects.iter().enumerate() {
        for h in obj.placed.hits(o, d) {
            match h.cutout {
                Some(k) => portals.push((h.t, i, k)),
                None => {
                    if solid.is_none_or(|(_, s)| h.t < s.t) {
                        solid = Some((i, h));
                    }
                    break;
                }
            }
        }
    }
    let limit = solid.map_or(f64::INFINITY, |(_, h)| h.t);
    let portal = portals
        .iter()
        .filter(|p| p.0 < limit)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|p| (p.1, p.2));
    (solid, portal)
}

fn gauss(rng: &mut Rng) -> f64 {
    let u1 = rng.next_f64().max(1e-300);
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Casts the ray of image position `(u, v)` (pixels, fractional allowed).
pub fn sample(scene: &Scene, k: &Intrinsics, u: f64, v: f64, rng: &mut Rng) -> Sample {
    sample_from(scene, k, &Frame::new([0.0; 3], 0.0, 0.0, 0.0), u, v, rng)
}

/// [`sample`] from a sensor rig placed at `eye` (camera to world; the projector
/// moves with the camera): the scene and its material patches stay where they
/// are, the point is in the camera's frame.
pub fn sample_from(
    scene: &Scene,
    k: &Intrinsics,
    eye: &Frame,
    u: f64,
    v: f64,
    rng: &mut Rng,
) -> Sample {
    let s = &scene.sensor;
    let dc = normalize([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0]);
    let d = eye.dir_to_world(dc);
    let (hit, portal) = trace(scene, eye.origin, d);
    let invalid = |cause| Sample {
        hit,
        portal,
        point: None,
        cause: Some(cause),
    };
    let Some((obj, h)) = hit else {
        return invalid(Cause::OutOfRange);
    };
    if h.t > s.max_range {
        return invalid(Cause::OutOfRange);
    }
    let x = add(eye.origin, scale(d, h.t));
    let cos_in = -dot(h.normal, d);
    if cos_in < s.grazing_deg.to_radians().cos() {
        return invalid(Cause::Grazing);
    }
    for p in &scene.objects[obj].patches {
        if p.contains(x) {
            match p.kind {
                PatchKind::Dark => return invalid(Cause::Dark),
                PatchKind::Dim => return invalid(Cause::OutOfRange),
                PatchKind::Specular if cos_in > s.specular_deg.to_radians().cos() => {
                    return invalid(Cause::Specular);
                }
                PatchKind::Specular => {}
                PatchKind::Glossy if cos_in < (s.specular_deg / 2.0).to_radians().cos() => {
                    return invalid(Cause::Glossy);
                }
                PatchKind::Glossy => {}
            }
        }
    }
    if let Some(proj) = s.projector.map(|p| eye.to_world(p)) {
        let to = sub(x, proj);
        let dist = dot(to, to).sqrt();
        let pd = scale(to, 1.0 / dist);
        // the surface must face the projector, and nothing may stand in between
        if dot(h.normal, pd) >= -1e-9 {
            return invalid(Cause::Shadow);
        }
        if let (Some((_, ph)), _) = trace(scene, proj, pd)
            && ph.t < dist * (1.0 - 1e-6) - 1e-6
        {
            return invalid(Cause::Shadow);
        }
    }
    let z_true = h.t * dc[2];
    let mut z = z_true + gauss(rng) * s.noise * z_true * z_true;
    if s.quantization > 0.0 {
        let step = s.quantization * z_true * z_true;
        z = (z / step).round() * step;
    }
    Sample {
        hit,
        portal,
        point: (z > 0.0).then(|| scale(dc, z / dc[2])),
        cause: (z <= 0.0).then_some(Cause::OutOfRange),
    }
}

/// The rendered view: depth map (planar z, 0 = invalid), per-pixel samples, and
/// the jittered scattered points.
#[derive(Debug, Clone)]
pub struct Render {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// The SPEC intrinsics of the image.
    pub intrinsics: Intrinsics,
    /// Pixel-centre samples, row-major.
    pub pixels: Vec<Sample>,
    /// Planar depth per pixel, 0 where invalid.
    pub depth: Vec<f32>,
    /// Valid points of the jittered rays (one ray per pixel), camera frame.
    pub points: Vec<[f32; 3]>,
}

/// The true depth of every pixel: the planar depth of the first surface its
/// centre ray meets within the sensor's range, without noise or quantization,
/// whether or not the sensor measured it (the surface behind a shadow, a dark or
/// shiny patch, a grazing surface); 0 where the ray meets nothing in range.
pub fn true_depth(render: &Render, max_range: f64) -> Vec<f32> {
    let k = &render.intrinsics;
    let w = render.width as usize;
    render
        .pixels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            let d = normalize([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0]);
            match p.hit {
                Some((_, h)) if h.t <= max_range => (h.t * d[2]) as f32,
                _ => 0.0,
            }
        })
        .collect()
}

/// Renders `scene`: pixel centres for the depth map, jittered rays for the points.
pub fn render(scene: &Scene) -> Render {
    render_from(scene, &Frame::new([0.0; 3], 0.0, 0.0, 0.0), 0)
}

/// [`render`] from a sensor rig placed at `eye` (camera to world), the noise and
/// jitter drawn from stream `stream` of the scene's seed (0: those of [`render`]).
/// The samples' hits are in world terms, the depth map and points in the
/// camera's frame.
pub fn render_from(scene: &Scene, eye: &Frame, stream: u64) -> Render {
    let s = &scene.sensor;
    let k = Intrinsics::from_hfov(s.width, s.height, s.hfov);
    let mix = stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut noise = Rng::new(scene.seed ^ 0xD1CE ^ mix);
    let mut jitter = Rng::new(scene.seed ^ 0x7177 ^ mix);
    let n = s.width as usize * s.height as usize;
    let mut pixels = Vec::with_capacity(n);
    let mut depth = Vec::with_capacity(n);
    let mut points = Vec::with_capacity(n);
    for v in 0..s.height {
        for u in 0..s.width {
            let c = sample_from(scene, &k, eye, u as f64, v as f64, &mut noise);
            depth.push(c.point.map_or(0.0, |p| p[2] as f32));
            pixels.push(c);
            let ju = u as f64 + jitter.next_f64() - 0.5;
            let jv = v as f64 + jitter.next_f64() - 0.5;
            if let Some(p) = sample_from(scene, &k, eye, ju, jv, &mut noise).point {
                points.push(p.map(|x| x as f32));
            }
        }
    }
    Render {
        width: s.width,
        height: s.height,
        intrinsics: k,
        pixels,
        depth,
        points,
    }
}
