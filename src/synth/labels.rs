//! Ground truth of a rendered scene, from the simulation alone: every hole region
//! with its label (`artifact` or `opening`), its cause, its pixels (a label image of
//! region ids), centroid and size.
//!
//! Per pixel, in order of precedence:
//! 1. the ray crossed a designed cutout of a plate or shell before its first
//!    surface: **opening** of that cutout (whatever is seen through it, or nothing);
//! 2. the pixel is inside a mesh opening: it does not see the mesh's outside, it is
//!    not hidden by a nearer object, and it lies in a 4-connected region of such
//!    pixels that does not reach the image border and whose outline is mostly the
//!    mesh (at least 80% of the neighbouring pixels): **opening** (Suzanne's eye
//!    sockets, the teapot's spout, the mug's handle);
//! 3. the pixel has no depth: **artifact**, with the sensor's [`Cause`];
//! 4. otherwise surface (region id 0).
//!
//! Openings are 4-connected components of pixels of the same cutout (or mesh
//! opening); artifacts are 4-connected components of artifact pixels, whose cause is
//! the most frequent one (ties to the first in [`Cause`] order; the counts are kept).
//! A region that touches the image border is marked `border`: the detector reports
//! such regions as borders, never as holes, so the evaluation leaves them out.
//!
//! The label image is a 16-bit binary PGM (`P5`, maxval 65535, big-endian samples,
//! row 0 first): region id per pixel, 0 for surface. Region ids start at 1, in
//! raster order of each region's first pixel.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::raycast::{Shape, dot};
use super::scene::Scene;
use super::sensor::{Cause, Render};
use crate::view::Intrinsics;

/// One labeled hole region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Region id (value in the label image, from 1).
    pub id: u32,
    /// `artifact` or `opening`.
    pub label: String,
    /// Artifacts: `shadow`, `dark`, `specular`, `grazing`, `out_of_range`.
    /// Openings: `plate_opening`, `shell_opening`, `mesh_opening`.
    pub cause: String,
    /// Touches the image border (a border, not a hole).
    pub border: bool,
    /// Number of pixels.
    pub pixels: usize,
    /// Mean pixel position `[u, v]`.
    pub centroid: [f64; 2],
    /// Pixel bounding box `[u0, v0, u1, v1]` (inclusive).
    pub bbox: [u32; 4],
    /// The object the opening belongs to, or the surface the artifact lies on
    /// (the object most of its pixels hit; `none` when they hit nothing).
    pub object: String,
    /// Openings: the designed shape (`circle`, `ellipse`, `slot`, `round_rect`,
    /// `mesh`); artifacts: null.
    pub shape: Option<String>,
    /// Openings: `surface` when most pixels see a surface through it, `nothing`
    /// when most have no return (pixels on the opening's own inner wall, in a
    /// plate with a thickness, count for neither).
    pub behind: Option<String>,
    /// Pixels per cause (artifacts; openings: their pixels without data).
    pub causes: BTreeMap<String, usize>,
}

/// The labels of one scene (the `.labels.json` file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Labels {
    /// Scene name (file stem).
    pub scene: String,
    /// Seed.
    pub seed: u64,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Horizontal field of view, degrees.
    pub hfov: f64,
    /// Intrinsics (SPEC defaults for `hfov`).
    pub intrinsics: Intrinsics,
    /// Projector position, camera frame.
    pub projector: Option<[f64; 3]>,
    /// Maximum range, metres.
    pub max_range: f64,
    /// Files of the scene, relative to the labels file.
    pub files: SceneFileNames,
    /// Objects of the scene, by name.
    pub objects: Vec<String>,
    /// The regions, by id.
    pub regions: Vec<Region>,
}

/// File names of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneFileNames {
    /// Depth map.
    pub exr: String,
    /// Scattered points.
    pub ply: String,
    /// Label image (16-bit PGM).
    pub label_image: String,
}

/// Labels and the label image.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The regions.
    pub labels: Labels,
    /// Region id per pixel, row-major.
    pub image: Vec<u32>,
}

impl Truth {
    /// The non-border regions: `(artifacts, openings)`.
    pub fn region_counts(&self) -> (usize, usize) {
        let holes = self.labels.regions.iter().filter(|r| !r.border);
        holes.fold((0, 0), |(a, o), r| {
            if r.label == "artifact" {
                (a + 1, o)
            } else {
                (a, o + 1)
            }
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Surface,
    Opening(usize, usize),
    Artifact,
}

/// Pixels inside mesh openings: `(mesh object, opening index)` per pixel.
fn mesh_openings(scene: &Scene, render: &Render) -> Vec<Option<(usize, usize)>> {
    let (w, h) = (render.width as usize, render.height as usize);
    let k = &render.intrinsics;
    let mut out = vec![None; w * h];
    let mut next = 0;
    for (j, obj) in scene.objects.iter().enumerate() {
        let Shape::Mesh(m) = &obj.placed.shape else {
            continue;
        };
        let c = obj.placed.frame.origin;
        let radius = m
            .vertices
            .iter()
            .map(|&p| dot(p, p).sqrt())
            .fold(0.0, f64::max);
        let near = dot(c, c).sqrt() - radius;
        let mut covered = vec![false; w * h];
        let mut candidate = vec![false; w * h];
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let d = super::raycast::normalize([
                    (u as f64 - k.cx) / k.fx,
                    (v as f64 - k.cy) / k.fy,
                    1.0,
                ]);
                let own = obj.placed.hits([0.0; 3], d);
                covered[i] = own.first().is_some_and(|h| h.front);
                let occluded = render.pixels[i]
                    .hit
                    .is_some_and(|(o, hh)| o != j && hh.t < near);
                candidate[i] = !covered[i] && !occluded;
            }
        }
        let mut inside = vec![false; w * h];
        for (comp, touches) in components(w, h, |a, b| candidate[a] && candidate[b]) {
            if touches || !candidate[comp[0]] {
                continue;
            }
            for &p in &comp {
                inside[p] = true;
            }
            let (mut by_mesh, mut total) = (0usize, 0usize);
            for &p in &comp {
                for q in neighbours(p, w, h) {
                    if !inside[q] {
                        total += 1;
                        by_mesh += covered[q] as usize;
                    }
                }
            }
            let accept = total > 0 && by_mesh * 5 >= total * 4;
            for &p in &comp {
                inside[p] = false;
                if accept {
                    out[p] = Some((j, next));
                }
            }
            next += accept as usize;
        }
    }
    out
}

fn neighbours(p: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (u, v) = (p % w, p / w);
    [
        (u > 0).then(|| p - 1),
        (u + 1 < w).then(|| p + 1),
        (v > 0).then(|| p - w),
        (v + 1 < h).then(|| p + w),
    ]
    .into_iter()
    .flatten()
}

/// 4-connected components of the pixel graph whose edges satisfy `same`; each
/// with whether it touches the image border. Every pixel is in one component.
fn components(w: usize, h: usize, same: impl Fn(usize, usize) -> bool) -> Vec<(Vec<usize>, bool)> {
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for start in 0..w * h {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut comp = vec![start];
        let mut i = 0;
        while i < comp.len() {
            let p = comp[i];
            i += 1;
            for q in neighbours(p, w, h) {
                if !seen[q] && same(p, q) {
                    seen[q] = true;
                    comp.push(q);
                }
            }
        }
        let touches = comp
            .iter()
            .any(|&p| p % w == 0 || p / w == 0 || p % w == w - 1 || p / w == h - 1);
        out.push((comp, touches));
    }
    out
}

/// The ground truth of a rendered scene named `name`.
pub fn label(scene: &Scene, render: &Render, name: &str) -> Truth {
    let (w, h) = (render.width as usize, render.height as usize);
    let mesh = mesh_openings(scene, render);
    let class: Vec<Class> = (0..w * h)
        .map(|i| {
            let s = &render.pixels[i];
            if let Some((o, c)) = s.portal {
                Class::Opening(o, c)
            } else if let Some((o, c)) = mesh[i] {
                Class::Opening(o, 1_000_000 + c)
            } else if s.cause.is_some() {
                Class::Artifact
            } else {
                Class::Surface
            }
        })
        .collect();
    let mut image = vec![0u32; w * h];
    let mut regions = Vec::new();
    for (comp, border) in components(w, h, |a, b| class[a] == class[b]) {
        let first = comp[0];
        let (label, obj_of) = match class[first] {
            Class::Surface => continue,
            Class::Opening(o, _) => ("opening", Some(o)),
            Class::Artifact => ("artifact", None),
        };
        let id = regions.len() as u32 + 1;
        let mut causes: BTreeMap<String, usize> = BTreeMap::new();
        let mut cause_count: BTreeMap<Cause, usize> = BTreeMap::new();
        let mut hit_objects: BTreeMap<usize, usize> = BTreeMap::new();
        let (mut su, mut sv) = (0.0, 0.0);
        let mut bbox = [u32::MAX, u32::MAX, 0, 0];
        // measured pixels: seen through an opening, or its own inner wall (thick plates)
        let (mut valid, mut wall) = (0usize, 0usize);
        for &p in &comp {
            image[p] = id;
            let (u, v) = ((p % w) as u32, (p / w) as u32);
            su += u as f64;
            sv += v as f64;
            bbox = [
                bbox[0].min(u),
                bbox[1].min(v),
                bbox[2].max(u),
                bbox[3].max(v),
            ];
            let s = &render.pixels[p];
            match s.cause {
                Some(c) => {
                    *cause_count.entry(c).or_default() += 1;
                    *causes.entry(c.name().to_string()).or_default() += 1;
                }
                None if obj_of.is_some() && s.hit.map(|(o, _)| o) == obj_of => wall += 1,
                None => valid += 1,
            }
            if let Some((o, _)) = s.hit {
                *hit_objects.entry(o).or_default() += 1;
            }
        }
        let n = comp.len();
        let name_of = |o: usize| scene.objects[o].name.clone();
        let (cause, object, shape, behind) = match obj_of {
            Some(o) => {
                let (cause, shape) = match (&scene.objects[o].placed.shape, class[first]) {
                    (
                        Shape::Plate { cutouts, .. } | Shape::Slab { cutouts, .. },
                        Class::Opening(_, c),
                    ) => ("plate_opening", cutouts.get(c).map(|x| x.kind())),
                    (Shape::Shell { cutouts, .. }, Class::Opening(_, c)) => {
                        ("shell_opening", cutouts.get(c).map(|x| x.kind()))
                    }
                    _ => ("mesh_opening", Some("mesh")),
                };
                let behind = if valid * 2 >= (n - wall).max(1) {
                    "surface"
                } else {
                    "nothing"
                };
                (
                    cause.to_string(),
                    name_of(o),
                    shape.map(str::to_string),
                    Some(behind.to_string()),
                )
            }
            None => {
                let cause = cause_count
                    .iter()
                    .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                    .map_or("out_of_range", |(c, _)| c.name());
                let object = hit_objects
                    .iter()
                    .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                    .map_or("none".to_string(), |(&o, _)| name_of(o));
                (cause.to_string(), object, None, None)
            }
        };
        regions.push(Region {
            id,
            label: label.to_string(),
            cause,
            border,
            pixels: n,
            centroid: [su / n as f64, sv / n as f64],
            bbox,
            object,
            shape,
            behind,
            causes,
        });
    }
    let s = &scene.sensor;
    Truth {
        labels: Labels {
            scene: name.to_string(),
            seed: scene.seed,
            width: s.width,
            height: s.height,
            hfov: s.hfov,
            intrinsics: render.intrinsics,
            projector: s.projector,
            max_range: s.max_range,
            files: SceneFileNames {
                exr: format!("{name}.exr"),
                ply: format!("{name}.ply"),
                label_image: format!("{name}.labels.pgm"),
            },
            objects: scene.objects.iter().map(|o| o.name.clone()).collect(),
            regions,
        },
        image,
    }
}

/// Encodes a label image as a 16-bit binary PGM (ids above 65535 saturate).
pub fn encode_pgm(width: u32, height: u32, image: &[u32]) -> Vec<u8> {
    let mut out = format!("P5\n{width} {height}\n65535\n").into_bytes();
    for &id in image {
        out.extend_from_slice(&(id.min(65535) as u16).to_be_bytes());
    }
    out
}

/// Decodes a 16-bit binary PGM written by [`encode_pgm`]: `(width, height, ids)`.
///
/// ```
/// use lacuna::synth::labels::{decode_pgm, encode_pgm};
/// let bytes = encode_pgm(3, 2, &[0, 1, 2, 3, 4, 70000]);
/// assert_eq!(decode_pgm(&bytes).unwrap(), (3, 2, vec![0, 1, 2, 3, 4, 65535]));
/// assert!(decode_pgm(b"P2\n1 1\n255\n0").is_err());
/// ```
pub fn decode_pgm(bytes: &[u8]) -> Result<(u32, u32, Vec<u32>), String> {
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated PGM header".into());
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).to_string());
    }
    pos += 1;
    if fields[0] != "P5" || fields[3] != "65535" {
        return Err("not a 16-bit binary PGM (P5, maxval 65535)".into());
    }
    let parse = |s: &str| s.parse::<u32>().map_err(|_| format!("bad PGM size '{s}'"));
    let (w, h) = (parse(&fields[1])?, parse(&fields[2])?);
    let n = w as usize * h as usize;
    let data = bytes.get(pos..).unwrap_or(&[]);
    if data.len() < 2 * n {
        return Err(format!(
            "PGM holds {} bytes of pixels, expected {}",
            data.len(),
            2 * n
        ));
    }
    let ids = data[..2 * n]
        .chunks_exact(2)
        .map(|c| u16::from_be_bytes([c[0], c[1]]) as u32)
        .collect();
    Ok((w, h, ids))
}
