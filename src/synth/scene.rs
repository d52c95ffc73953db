//! Scenes of the virtual range scanner: objects (placed shapes with material
//! patches), the sensor's settings, and the seeded random generator of benchmark
//! scenes.
//!
//! The camera sits at the origin, OpenCV frame (x right, y down, z forward); the
//! structured-light projector sits at `sensor.projector` (a baseline along x).
//! Every random choice comes from one SplitMix64 stream seeded by the scene's seed,
//! so a seed always gives the same scene.

use std::f64::consts::PI;

use super::fixtures::Rng;
use super::obj::parse_obj;
use super::raycast::{Cutout, Frame, Placed, Shape, TriMeshShape, V3, add, normalize, scale, sub};

/// Why a material patch returns no data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchKind {
    /// Dark (absorbing) material: no return anywhere on the patch.
    Dark,
    /// Specular material: no return where the view is within
    /// `sensor.specular_deg` of the mirror direction (saturation).
    Specular,
    /// Dim material: its maximum range is shorter than its distance, so it is
    /// out of range.
    Dim,
    /// Glossy black material (a monitor, a lacquered chair): absorbs the diffuse
    /// light and mirrors the rest away, so it returns only within half of
    /// `sensor.specular_deg` of normal incidence.
    Glossy,
}

/// A patch of material with a ragged edge: points within
/// `radius (1 + sum_k a_k sin(k theta + phase_k))` of `center`, `theta` the angle
/// around the camera ray through the center.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    /// What the material does.
    pub kind: PatchKind,
    /// Center, world frame.
    pub center: V3,
    /// Mean radius, metres.
    pub radius: f64,
    /// `(amplitude, phase)` of harmonics `k = 2, 3, ...`.
    pub harmonics: Vec<(f64, f64)>,
    /// The second edge generator ([`Dropouts::Lobes`]): when not empty, the patch
    /// is the union of these balls `(center offset, radius)` around `center`
    /// instead of the harmonic outline.
    pub lobes: Vec<(V3, f64)>,
}

impl Patch {
    /// Whether world point `p` is on the patch.
    pub fn contains(&self, p: V3) -> bool {
        let off = sub(p, self.center);
        if !self.lobes.is_empty() {
            return self.lobes.iter().any(|&(c, r)| {
                let q = sub(off, c);
                q[0] * q[0] + q[1] * q[1] + q[2] * q[2] < r * r
            });
        }
        let d2 = off[0] * off[0] + off[1] * off[1] + off[2] * off[2];
        let rmax = self.radius * (1.0 + self.harmonics.iter().map(|h| h.0).sum::<f64>());
        if d2 > rmax * rmax {
            return false;
        }
        let ray = normalize(self.center);
        let e1 = normalize(super::raycast::cross(ray, [0.0, 1.0, 0.0]));
        let e2 = super::raycast::cross(e1, ray);
        let theta = super::raycast::dot(off, e2).atan2(super::raycast::dot(off, e1));
        let r = self.radius
            * (1.0
                + self
                    .harmonics
                    .iter()
                    .enumerate()
                    .map(|(i, (a, ph))| a * ((i as f64 + 2.0) * theta + ph).sin())
                    .sum::<f64>());
        d2 < r * r
    }
}

/// One object of a scene.
#[derive(Debug, Clone)]
pub struct Object {
    /// A name for the labels (`wall`, `plate`, `suzanne`, ...).
    pub name: String,
    /// The placed shape.
    pub placed: Placed,
    /// Material patches (dropouts).
    pub patches: Vec<Patch>,
}

impl Object {
    /// `shape` placed at `frame`, named `name`, without material patches.
    pub fn new(name: &str, shape: Shape, frame: Frame) -> Object {
        Object {
            name: name.into(),
            placed: Placed { shape, frame },
            patches: Vec::new(),
        }
    }
}

/// Sensor settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, degrees (SPEC intrinsics).
    pub hfov: f64,
    /// Projector position (structured light); `None`: no shadows.
    pub projector: Option<V3>,
    /// Returns beyond this range (metres, along the ray) are lost.
    pub max_range: f64,
    /// Incidence angles above this (degrees from the normal) return nothing.
    pub grazing_deg: f64,
    /// Specular patches saturate within this angle of normal incidence, degrees.
    pub specular_deg: f64,
    /// Depth noise standard deviation is `noise * z^2` (metres).
    pub noise: f64,
    /// Depth is quantized to steps of `quantization * z^2` (0: off).
    pub quantization: f64,
}

impl Default for Sensor {
    fn default() -> Self {
        Sensor {
            width: 64,
            height: 48,
            hfov: 60.0,
            projector: None,
            max_range: 10.0,
            grazing_deg: 80.0,
            specular_deg: 30.0,
            noise: 0.0,
            quantization: 0.0,
        }
    }
}

/// A scene: the sensor and its objects.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The seed that generated it (0 for hand-made scenes).
    pub seed: u64,
    /// The sensor.
    pub sensor: Sensor,
    /// The objects.
    pub objects: Vec<Object>,
}

/// A mesh shipped in `data/meshes/` (see `data/CREDITS.md`).
struct MeshAsset {
    name: &'static str,
    text: &'static str,
    /// Rotation `(yaw, pitch, roll)` bringing the model upright and facing the camera.
    base: (f64, f64, f64),
    /// Keep only the largest connected component (Suzanne without her eyes).
    largest_only: bool,
}

const MESHES: [MeshAsset; 3] = [
    MeshAsset {
        name: "suzanne",
        text: include_str!("../../data/meshes/suzanne.obj"),
        base: (0.0, PI, 0.0),
        largest_only: true,
    },
    MeshAsset {
        name: "mug",
        text: include_str!("../../data/meshes/mug.obj"),
        base: (0.0, PI / 2.0, 0.0),
        largest_only: false,
    },
    MeshAsset {
        name: "teapot",
        text: include_str!("../../data/meshes/teapot.obj"),
        base: (0.0, PI, 0.0),
        largest_only: false,
    },
];

/// The names of the shipped meshes.
pub fn mesh_names() -> Vec<&'static str> {
    MESHES.iter().map(|m| m.name).collect()
}

/// The shipped mesh `name`, scaled to `size` (largest extent, metres), placed by
/// `frame` after its base rotation; `None` for an unknown name.
pub fn mesh_object(name: &str, size: f64, frame: Frame) -> Option<Object> {
    let asset = MESHES.iter().find(|m| m.name == name)?;
    let mut m = parse_obj(asset.text).ok()?;
    if asset.largest_only {
        m = m.largest_component();
    }
    let m = m.normalized(size);
    let base = Frame::new([0.0; 3], asset.base.0, asset.base.1, asset.base.2);
    let vertices = m
        .vertices
        .iter()
        .map(|&p| frame.dir_to_world(base.dir_to_world(p)))
        .collect();
    Some(Object {
        name: name.to_string(),
        placed: Placed {
            shape: Shape::Mesh(Box::new(TriMeshShape::new(vertices, m.triangles))),
            frame: Frame {
                origin: frame.origin,
                rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            },
        },
        patches: Vec::new(),
    })
}

/// A wall facing the camera at depth `z` (a large plate).
pub fn wall(z: f64, yaw: f64) -> Object {
    Object {
        name: "wall".into(),
        placed: Placed {
            shape: Shape::Plate {
                half: [50.0, 50.0],
                cutouts: Vec::new(),
            },
            frame: Frame::new([0.0, 0.0, z], yaw, 0.0, 0.0),
        },
        patches: Vec::new(),
    }
}

pub(crate) fn range(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next_f64()
}

pub(crate) fn pick(rng: &mut Rng, n: usize) -> usize {
    ((rng.next_f64() * n as f64) as usize).min(n.saturating_sub(1))
}

/// A random cutout of overall radius about `size`, centred at `c`.
fn random_cutout(rng: &mut Rng, c: [f64; 2], size: f64) -> Cutout {
    let angle = range(rng, 0.0, PI);
    match pick(rng, 4) {
        0 => Cutout::Circle { c, r: size },
        1 => Cutout::Ellipse {
            c,
            a: size,
            b: size * range(rng, 0.4, 0.8),
            angle,
        },
        2 => {
            let r = size * range(rng, 0.25, 0.45);
            Cutout::Slot {
                c,
                half_len: size - r,
                r,
                angle,
            }
        }
        _ => {
            let half = [size, size * range(rng, 0.45, 0.9)];
            Cutout::RoundRect {
                c,
                half,
                r: half[1] * range(rng, 0.2, 0.6),
                angle,
            }
        }
    }
}

/// Up to `n` non-overlapping cutouts inside `|x| < half[0]`, `|y| < half[1]`.
pub(crate) fn random_cutouts(rng: &mut Rng, half: [f64; 2], n: usize) -> Vec<Cutout> {
    let mut placed: Vec<([f64; 2], f64)> = Vec::new();
    let mut out = Vec::new();
    for _ in 0..n * 20 {
        if out.len() >= n {
            break;
        }
        // small openings are common, large ones rare (log-uniform)
        let size = (range(rng, 0.018f64.ln(), 0.22f64.ln())).exp();
        let m = [half[0] - size * 1.3, half[1] - size * 1.3];
        if m[0] <= 0.0 || m[1] <= 0.0 {
            continue;
        }
        let c = [range(rng, -m[0], m[0]), range(rng, -m[1], m[1])];
        if placed
            .iter()
            .any(|(p, s)| (p[0] - c[0]).hypot(p[1] - c[1]) < (s + size) * 1.3)
        {
            continue;
        }
        placed.push((c, size));
        out.push(random_cutout(rng, c, size));
    }
    out
}

pub(crate) fn random_patch(rng: &mut Rng, center: V3) -> Patch {
    let kind = patch_kind(rng);
    let nh = 2 + pick(rng, 8);
    let harmonics = (0..nh)
        .map(|k| {
            (
                range(rng, 0.0, 0.25) / (1.0 + k as f64 * 0.5),
                range(rng, 0.0, 2.0 * PI),
            )
        })
        .collect();
    Patch {
        kind,
        center,
        radius: (range(rng, 0.02f64.ln(), 0.3f64.ln())).exp(),
        harmonics,
        lobes: Vec::new(),
    }
}

fn patch_kind(rng: &mut Rng) -> PatchKind {
    match pick(rng, 3) {
        0 => PatchKind::Dark,
        1 => PatchKind::Specular,
        _ => PatchKind::Dim,
    }
}

/// The second ragged-edge generator: 3-10 balls, each placed by a random step
/// from an earlier one, radii 0.3-1 of an overall size log-uniform in 2-30 cm.
pub(crate) fn lobed_patch(rng: &mut Rng, center: V3) -> Patch {
    let kind = patch_kind(rng);
    let size = (range(rng, 0.02f64.ln(), 0.3f64.ln())).exp();
    let n = 3 + pick(rng, 8);
    let mut lobes: Vec<(V3, f64)> = Vec::with_capacity(n);
    for i in 0..n {
        let r = size * range(rng, 0.3, 1.0);
        let c = if i == 0 {
            [0.0; 3]
        } else {
            let (from, fr) = lobes[pick(rng, i)];
            let dir = normalize([
                range(rng, -1.0, 1.0),
                range(rng, -1.0, 1.0),
                range(rng, -1.0, 1.0),
            ]);
            add(from, scale(dir, fr.max(r) * range(rng, 0.5, 1.0)))
        };
        lobes.push((c, r));
    }
    Patch {
        kind,
        center,
        radius: size,
        harmonics: Vec::new(),
        lobes,
    }
}

/// A random position in front of the camera at depth `z`, inside the central
/// `spread` of the view.
pub(crate) fn in_view(rng: &mut Rng, z: f64, s: &Sensor, spread: f64) -> V3 {
    let tx = (s.hfov.to_radians() / 2.0).tan();
    let ty = tx * s.height as f64 / s.width as f64;
    [
        z * tx * range(rng, -spread, spread),
        z * ty * range(rng, -spread, spread),
        z,
    ]
}

/// Where the projector sits (`lacuna synth --projector`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProjectorSide {
    /// Along x, left or right at random (the benchmark's scenes).
    #[default]
    Random,
    /// Along -x.
    Left,
    /// Along +x.
    Right,
    /// Along -y (above the camera: a vertical baseline).
    Above,
    /// Along +y.
    Below,
}

/// The ragged-edge generator of the material patches (`lacuna synth --dropouts`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dropouts {
    /// A radius modulated by 2-9 random harmonics (the benchmark's scenes).
    #[default]
    Harmonic,
    /// A union of 3-10 overlapping balls of random size around the centre: a
    /// scalloped outline with concave notches.
    Lobes,
    /// Either, at random.
    Mixed,
}

/// The objects in front of the wall (`lacuna synth --objects`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObjectSet {
    /// Plates, shells, spheres, boxes, cylinders and meshes (the benchmark's scenes).
    #[default]
    All,
    /// The analytic shapes only (no meshes).
    Basic,
    /// The shipped meshes only.
    Meshes,
}

/// Which kind of scene the generator builds (`lacuna synth --scenes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SceneFamily {
    /// Plates and shells with designed openings, solids and meshes in front of a
    /// wall (the benchmark's scenes, [`random_scene`]).
    #[default]
    Benchmark,
    /// Rooms dominated by furniture ([`super::furniture::furniture_scene`]):
    /// tables and chairs on thin legs, slatted chair backs, cables, people,
    /// glossy black monitors, cabinets, mugs and teapots.
    Furniture,
    /// Either, at random per seed (half and half).
    Mixed,
    /// The sampling benchmark's walls with openings and dark patches
    /// ([`super::sampling::planes_scene`]).
    Planes,
}

/// Settings of the scene generator beyond the seed and image size; the default
/// is the benchmark's generator ([`random_scene`]), the others are the variants
/// of the classifier's generalization test (docs/BENCHMARK.md, "Classifier").
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Scales the depth noise and quantization (1).
    pub noise_scale: f64,
    /// Scales the projector baseline (1: 4-15 cm).
    pub baseline_scale: f64,
    /// Where the projector sits.
    pub projector: ProjectorSide,
    /// The dropout patches' edge generator.
    pub dropouts: Dropouts,
    /// The object set (benchmark scenes).
    pub objects: ObjectSet,
    /// The kind of scene.
    pub scenes: SceneFamily,
    /// The largest thickness of the plates with designed openings (plates,
    /// cabinets, chair backs), metres; each gets a thickness uniform in 25-100 %
    /// of it, drawn from its own stream (the scene is otherwise unchanged), the
    /// solid lying behind the face the camera sees ([`thicken`]). 0: plates of
    /// zero thickness (the benchmark's scenes).
    pub thickness: f64,
}

impl Default for Variant {
    fn default() -> Self {
        Variant {
            noise_scale: 1.0,
            baseline_scale: 1.0,
            projector: ProjectorSide::Random,
            dropouts: Dropouts::Harmonic,
            objects: ObjectSet::All,
            scenes: SceneFamily::Benchmark,
            thickness: 0.0,
        }
    }
}

/// The benchmark scene of `seed`, rendered at `width` x `height`.
///
/// Walls (sometimes beyond range), floors, plates and cylindrical shells with
/// designed openings, spheres, boxes, cylinders and shipped meshes, at several
/// depths and tilts; dark, specular and dim patches with ragged edges; a
/// projector baseline of 4-15 cm on either side; depth noise and quantization
/// growing with `z^2`.
pub fn random_scene(seed: u64, width: u32, height: u32) -> Scene {
    random_scene_with(seed, width, height, &Variant::default())
}

/// The scene of `seed` with generator settings `v`; the default settings give
/// [`random_scene`]. Noise and projector settings change the sensor only (same
/// objects and patches); the dropout and object settings change the random stream
/// from their first use on.
pub fn random_scene_with(seed: u64, width: u32, height: u32, v: &Variant) -> Scene {
    let furniture = match v.scenes {
        SceneFamily::Benchmark => false,
        SceneFamily::Furniture => true,
        SceneFamily::Mixed => Rng::new(seed ^ 0xFA41_1717).next_f64() < 0.5,
        SceneFamily::Planes => return super::sampling::planes_scene(seed, width, height),
    };
    let mut scene = if furniture {
        super::furniture::furniture_scene(seed, width, height, v)
    } else {
        let mut rng = Rng::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
        let sensor = random_sensor(&mut rng, width, height, v);
        benchmark_objects(&mut rng, seed, sensor, v)
    };
    if v.thickness > 0.0 {
        thicken(&mut scene, v.thickness);
    }
    scene
}

/// Gives every plate with designed openings a thickness uniform in 25-100 % of
/// `max` (metres), drawn from a stream of its own seeded by the scene's seed: the
/// plate becomes a [`Shape::Slab`] whose face towards the camera (at the origin)
/// is the old plate, the solid behind it, so its openings get inner walls. Walls,
/// floors and shells keep zero thickness; the material patches stay where they are.
pub fn thicken(scene: &mut Scene, max: f64) {
    let mut rng = Rng::new(scene.seed.wrapping_mul(0xA24B_AED4_963E_E407) ^ 0x7111C);
    for o in &mut scene.objects {
        let Shape::Plate { half, cutouts } = &o.placed.shape else {
            continue;
        };
        if cutouts.is_empty() {
            continue;
        }
        let t = max * range(&mut rng, 0.25, 1.0);
        let camera_side = o.placed.frame.to_local([0.0; 3])[2];
        let z = if camera_side >= 0.0 {
            [-t, 0.0]
        } else {
            [0.0, t]
        };
        o.placed.shape = Shape::Slab {
            half: *half,
            cutouts: cutouts.clone(),
            z,
        };
    }
}

/// The sensor of a generated scene (projector side and baseline, range,
/// grazing and specular limits, noise, quantization), drawn from `rng`.
pub(crate) fn random_sensor(rng: &mut Rng, width: u32, height: u32, v: &Variant) -> Sensor {
    let side = if rng.next_f64() < 0.5 { 1.0 } else { -1.0 };
    let baseline = range(rng, 0.04, 0.15) * v.baseline_scale;
    let projector = match v.projector {
        ProjectorSide::Random => [side * baseline, 0.0, 0.0],
        ProjectorSide::Left => [-baseline, 0.0, 0.0],
        ProjectorSide::Right => [baseline, 0.0, 0.0],
        ProjectorSide::Above => [0.0, -baseline, 0.0],
        ProjectorSide::Below => [0.0, baseline, 0.0],
    };
    Sensor {
        width,
        height,
        hfov: 60.0,
        projector: Some(projector),
        max_range: range(rng, 5.5, 9.0),
        grazing_deg: range(rng, 72.0, 82.0),
        specular_deg: range(rng, 15.0, 35.0),
        noise: range(rng, 0.0005, 0.002) * v.noise_scale,
        quantization: range(rng, 0.0, 0.0015) * v.noise_scale,
    }
}

fn benchmark_objects(rng: &mut Rng, seed: u64, sensor: Sensor, v: &Variant) -> Scene {
    let mut objects = Vec::new();
    if rng.next_f64() < 0.8 {
        let z = range(rng, 3.0, 6.0);
        objects.push(wall(z, range(rng, -0.35, 0.35)));
    }
    if rng.next_f64() < 0.4 {
        objects.push(Object {
            name: "floor".into(),
            placed: Placed {
                shape: Shape::Plate {
                    half: [50.0, 50.0],
                    cutouts: Vec::new(),
                },
                frame: Frame::new(
                    [0.0, range(rng, 0.9, 1.5), 5.0],
                    0.0,
                    PI / 2.0 + range(rng, -0.1, 0.1),
                    0.0,
                ),
            },
            patches: Vec::new(),
        });
    }
    let n = 2 + pick(rng, 4);
    for _ in 0..n {
        let z = range(rng, 1.2, 3.2);
        let pos = in_view(rng, z, &sensor, 0.55);
        let frame = Frame::new(
            pos,
            range(rng, -0.9, 0.9),
            range(rng, -0.6, 0.6),
            range(rng, -PI, PI),
        );
        let choice = match v.objects {
            ObjectSet::All => pick(rng, 10),
            ObjectSet::Basic => pick(rng, 8),
            ObjectSet::Meshes => 8,
        };
        let obj = match choice {
            0..=2 => {
                let half = [range(rng, 0.25, 0.7), range(rng, 0.2, 0.6)];
                let k = 1 + pick(rng, 3);
                let cutouts = random_cutouts(rng, half, k);
                ("plate", Shape::Plate { half, cutouts })
            }
            3..=4 => {
                let radius = range(rng, 0.3, 1.2);
                let half_angle = range(rng, 0.4, 1.1);
                let half_height = range(rng, 0.2, 0.55);
                let k = 1 + pick(rng, 2);
                let cutouts = random_cutouts(rng, [radius * half_angle, half_height], k);
                // concave (seen from inside) half of the time
                let frame = if rng.next_f64() < 0.5 {
                    Frame::new(pos, PI + range(rng, -0.5, 0.5), 0.0, 0.0)
                } else {
                    Frame::new(pos, range(rng, -0.5, 0.5), 0.0, 0.0)
                };
                objects.push(Object {
                    name: "shell".into(),
                    placed: Placed {
                        shape: Shape::Shell {
                            radius,
                            half_angle,
                            half_height,
                            cutouts,
                        },
                        frame,
                    },
                    patches: Vec::new(),
                });
                continue;
            }
            5 => (
                "sphere",
                Shape::Sphere {
                    radius: range(rng, 0.1, 0.4),
                },
            ),
            6 => (
                "box",
                Shape::Cuboid {
                    half: [
                        range(rng, 0.08, 0.35),
                        range(rng, 0.08, 0.35),
                        range(rng, 0.08, 0.35),
                    ],
                },
            ),
            7 => (
                "cylinder",
                Shape::Cylinder {
                    radius: range(rng, 0.08, 0.3),
                    half_height: range(rng, 0.1, 0.4),
                },
            ),
            _ => {
                let names = mesh_names();
                let name = names[pick(rng, names.len())];
                let f = Frame::new(
                    pos,
                    range(rng, -0.7, 0.7),
                    range(rng, -0.4, 0.4),
                    range(rng, -0.2, 0.2),
                );
                if let Some(o) = mesh_object(name, range(rng, 0.5, 1.1), f) {
                    objects.push(o);
                }
                continue;
            }
        };
        objects.push(Object {
            name: obj.0.into(),
            placed: Placed {
                shape: obj.1,
                frame,
            },
            patches: Vec::new(),
        });
    }
    // material patches on visible surfaces: aim at a random pixel, patch where it hits
    with_patches(rng, seed, sensor, objects, v.dropouts, 5)
}

/// The scene of `objects` after `pick(rng, max)` material patches
/// ([`add_patches`]).
pub(crate) fn with_patches(
    rng: &mut Rng,
    seed: u64,
    sensor: Sensor,
    mut objects: Vec<Object>,
    dropouts: Dropouts,
    max: usize,
) -> Scene {
    let count = pick(rng, max);
    add_patches(rng, &mut objects, &sensor, dropouts, count);
    Scene {
        seed,
        sensor,
        objects,
    }
}

/// `count` material patches on visible surfaces: each aims at a random pixel of
/// the central 80% of the view and lies where that ray first hits a surface.
pub(crate) fn add_patches(
    rng: &mut Rng,
    objects: &mut [Object],
    sensor: &Sensor,
    dropouts: Dropouts,
    count: usize,
) {
    for _ in 0..count {
        let target = in_view(rng, 1.0, sensor, 0.8);
        let d = normalize(target);
        let mut best: Option<(usize, f64)> = None;
        for (i, o) in objects.iter().enumerate() {
            if let Some(h) = o
                .placed
                .hits([0.0; 3], d)
                .iter()
                .find(|h| h.cutout.is_none())
                && best.is_none_or(|b| h.t < b.1)
            {
                best = Some((i, h.t));
            }
        }
        if let Some((i, t)) = best {
            let lobes = match dropouts {
                Dropouts::Harmonic => false,
                Dropouts::Lobes => true,
                Dropouts::Mixed => rng.next_f64() < 0.5,
            };
            let c = add([0.0; 3], scale(d, t));
            let p = if lobes {
                lobed_patch(rng, c)
            } else {
                random_patch(rng, c)
            };
            objects[i].patches.push(p);
        }
    }
}
