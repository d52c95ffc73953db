//! Labeled scenes for training and testing the classifier before a full
//! simulator is available: small pinhole depth images (organized views, like an
//! EXR) of a structured-light sensor (camera at the origin, projector offset by
//! a baseline), each with holes of one known cause.
//!
//! * `shadow` (artifact): a plate in front of a wall; the wall points the plate
//!   hides from the projector have no data, and the depth jumps around the plate
//!   are cut: the hole's rim lies on the wall, the plate inside is nearer.
//! * `dropout` (artifact): a patch of a wall returns nothing (dark or specular
//!   material): mostly ragged blobs, a third smooth ellipses (a dark sticker).
//! * `opening` (opening): a hole (disk, ellipse, rounded rectangle) through a
//!   plate that fills the view; behind it a wall seen through the hole (itself
//!   partly shadowed by the plate), or, for a third, nothing within range.
//!
//! Every scene is deterministic in its seed. The scenes are toy geometry, kept for
//! tests; the shipped model is trained on `lacuna synth` scenes (`docs/BENCHMARK.md`,
//! "Classifier").

use crate::synth::fixtures::Rng;
use crate::view::{InputKind, Intrinsics, P3, RangeView, ViewBuilder};

/// The cause of a scene's holes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Projector shadow and depth-jump veil of an occluder.
    Shadow,
    /// Missing returns on a surface.
    Dropout,
    /// A hole through the object.
    Opening,
}

impl Kind {
    /// The label of its holes.
    pub fn is_artifact(self) -> bool {
        !matches!(self, Kind::Opening)
    }

    /// Its name (`shadow`, `dropout`, `opening`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Shadow => "shadow",
            Kind::Dropout => "dropout",
            Kind::Opening => "opening",
        }
    }
}

impl std::str::FromStr for Kind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "shadow" => Ok(Kind::Shadow),
            "dropout" => Ok(Kind::Dropout),
            "opening" => Ok(Kind::Opening),
            o => Err(format!(
                "scene kind '{o}' is not shadow, dropout or opening"
            )),
        }
    }
}

/// Sensor settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Image columns.
    pub width: u32,
    /// Image rows.
    pub height: u32,
    /// Horizontal field of view, degrees.
    pub hfov: f64,
    /// Relative depth noise (standard deviation over depth).
    pub noise: f64,
    /// Projector baseline range `[min, max]`, scene units.
    pub baseline: [f64; 2],
}

impl Default for Sensor {
    fn default() -> Self {
        Sensor {
            width: 120,
            height: 90,
            hfov: 60.0,
            noise: 0.001,
            baseline: [0.05, 0.25],
        }
    }
}

/// A region of the image plane (pixel coordinates).
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    Ellipse {
        c: [f64; 2],
        a: f64,
        b: f64,
        angle: f64,
    },
    RoundedRect {
        c: [f64; 2],
        half: [f64; 2],
        r: f64,
    },
    Blob {
        c: [f64; 2],
        r: f64,
        harmonics: Vec<(f64, f64)>,
        seed: u64,
    },
}

fn hash01(u: i64, v: i64, seed: u64) -> f64 {
    let mut r = Rng::new(seed ^ (u as u64).wrapping_mul(0x9E37_79B9) ^ (v as u64) << 32);
    r.next_f64()
}

impl Shape {
    fn contains(&self, p: [f64; 2]) -> bool {
        match self {
            Shape::Ellipse { c, a, b, angle } => {
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                let (s, co) = angle.sin_cos();
                let (x, y) = (co * dx + s * dy, -s * dx + co * dy);
                (x / a).powi(2) + (y / b).powi(2) < 1.0
            }
            Shape::RoundedRect { c, half, r } => {
                let qx = ((p[0] - c[0]).abs() - half[0] + r).max(0.0);
                let qy = ((p[1] - c[1]).abs() - half[1] + r).max(0.0);
                qx.hypot(qy) < *r && (p[0] - c[0]).abs() < half[0] && (p[1] - c[1]).abs() < half[1]
            }
            Shape::Blob {
                c,
                r,
                harmonics,
                seed,
            } => {
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                let t = dy.atan2(dx);
                let k0 = 2.0;
                let radius = r
                    * (1.0
                        + harmonics
                            .iter()
                            .enumerate()
                            .map(|(k, (a, ph))| a * ((k as f64 + k0) * t + ph).cos())
                            .sum::<f64>());
                let d = dx.hypot(dy);
                // Ragged edge: pixels near the boundary drop out at random.
                if (d - radius).abs() < 2.0 {
                    hash01(p[0].round() as i64, p[1].round() as i64, *seed) < 0.5
                } else {
                    d < radius
                }
            }
        }
    }

    fn random(rng: &mut Rng, c: [f64; 2], size: f64, ragged: bool, seed: u64) -> Shape {
        let pick = rng.next_f64();
        if ragged {
            let harmonics = (0..6)
                .map(|_| {
                    (
                        0.25 * rng.next_f64() / 2.0,
                        rng.next_f64() * std::f64::consts::TAU,
                    )
                })
                .collect();
            Shape::Blob {
                c,
                r: size,
                harmonics,
                seed,
            }
        } else if pick < 0.6 {
            Shape::Ellipse {
                c,
                a: size,
                b: size * (0.5 + 0.5 * rng.next_f64()),
                angle: rng.next_f64() * std::f64::consts::PI,
            }
        } else {
            let half = [size, size * (0.5 + 0.5 * rng.next_f64())];
            Shape::RoundedRect {
                c,
                half,
                r: half[1] * (0.2 + 0.6 * rng.next_f64()),
            }
        }
    }
}

/// A plane `z = z0 + sx x + sy y`.
#[derive(Debug, Clone, Copy)]
struct Plane {
    z0: f64,
    sx: f64,
    sy: f64,
}

impl Plane {
    /// Where the segment `from + s (to - from)` meets the plane (`s` any real).
    fn meet(&self, from: P3, to: P3) -> Option<P3> {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let f = |p: P3| p[2] - self.z0 - self.sx * p[0] - self.sy * p[1];
        let denom = d[2] - self.sx * d[0] - self.sy * d[1];
        if denom.abs() < 1e-12 {
            return None;
        }
        let s = -f(from) / denom;
        Some([from[0] + s * d[0], from[1] + s * d[1], from[2] + s * d[2]])
    }
}

/// One generated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The view (organized, like an EXR depth map).
    pub view: RangeView,
    /// The cause of its holes.
    pub kind: Kind,
}

fn gauss(rng: &mut Rng) -> f64 {
    (0..4).map(|_| rng.next_f64()).sum::<f64>() - 2.0
}

/// Generates scene `seed` of `kind` seen by `sensor`.
pub fn scene(kind: Kind, seed: u64, sensor: &Sensor) -> Option<Scene> {
    let mut rng = Rng::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0x5EED);
    let (w, h) = (sensor.width, sensor.height);
    let k = Intrinsics::from_hfov(w, h, sensor.hfov);
    let pix = |p: P3| [k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy];
    let ray = |u: f64, v: f64| [(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0];
    let hit = |pl: &Plane, d: P3| pl.meet([0.0; 3], d);
    let scale = f64::from(w.min(h));
    let far = 3.0 + 2.0 * rng.next_f64();
    let tilt = |rng: &mut Rng| 0.3 * (rng.next_f64() - 0.5);
    let wall = Plane {
        z0: far,
        sx: tilt(&mut rng),
        sy: tilt(&mut rng),
    };
    let b = sensor.baseline[0] + (sensor.baseline[1] - sensor.baseline[0]) * rng.next_f64();
    let sign = if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
    let projector = if rng.next_f64() < 0.7 {
        [sign * b, 0.0, 0.0]
    } else {
        [0.0, sign * b, 0.0]
    };
    let center = |rng: &mut Rng, margin: f64| {
        [
            margin + (f64::from(w) - 2.0 * margin) * rng.next_f64(),
            margin + (f64::from(h) - 2.0 * margin) * rng.next_f64(),
        ]
    };
    let size = scale * (0.07 + 0.15 * rng.next_f64());
    let shape_seed = rng.next_f64().to_bits();
    let ragged = kind == Kind::Dropout && rng.next_f64() < 2.0 / 3.0;
    let c = center(&mut rng, size + 0.12 * scale);
    let shape = Shape::random(&mut rng, c, size, ragged, shape_seed);
    let near = Plane {
        z0: far * (0.35 + 0.4 * rng.next_f64()),
        sx: tilt(&mut rng),
        sy: tilt(&mut rng),
    };
    let background = rng.next_f64() < 2.0 / 3.0;
    let mut view = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], w, h);
    view.intrinsics(k);
    for v in 0..h {
        for u in 0..w {
            let (uf, vf) = (f64::from(u), f64::from(v));
            let d = ray(uf, vf);
            let point = match kind {
                Kind::Shadow => {
                    let on_plate = hit(&near, d).filter(|p| shape.contains(pix(*p)));
                    match on_plate {
                        Some(p) => Some(p),
                        None => hit(&wall, d).filter(|wp| {
                            // Lit unless the plate hides it from the projector.
                            near.meet(projector, *wp)
                                .is_none_or(|q| !shape.contains(pix(q)) || q[2] <= 0.0)
                        }),
                    }
                }
                Kind::Dropout => hit(&wall, d).filter(|_| !shape.contains([uf, vf])),
                Kind::Opening => {
                    let plate = hit(&near, d);
                    match plate {
                        Some(p) if !shape.contains(pix(p)) => Some(p),
                        _ if !background => None,
                        _ => hit(&wall, d).filter(|wp| {
                            // Lit only through the hole.
                            near.meet(projector, *wp)
                                .is_some_and(|q| shape.contains(pix(q)))
                        }),
                    }
                }
            };
            if let Some(p) = point.filter(|p| p[2] > 0.0) {
                let z = p[2] * (1.0 + sensor.noise * gauss(&mut rng));
                view.push_pixel(k.unproject_planar(uf, vf, z), u, v);
            }
        }
    }
    Some(Scene {
        view: view.finish().ok()?,
        kind,
    })
}

/// What [`write_set`] wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SetSummary {
    /// Scenes generated.
    pub scenes: usize,
    /// Labeled artifact holes.
    pub artifacts: usize,
    /// Labeled opening holes.
    pub openings: usize,
}

/// Generates `count` scenes (seeds `seed`, `seed + 1`, ..., kinds in turn),
/// runs lacuna on each with `config`, and writes `report.jsonl` (the `detect
/// --report` lines, input `KIND_SEED.exr`) and `labels.tsv` (every hole of a
/// scene labeled with its kind's class) into `dir`.
pub fn write_set(
    dir: &std::path::Path,
    kinds: &[Kind],
    seed: u64,
    count: u64,
    sensor: &Sensor,
    config: &crate::config::Config,
) -> Result<SetSummary, String> {
    use crate::io::atomic::{Target, write_atomic};
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut report = Vec::new();
    let mut labels = String::from("input\tview\thole\tlabel\n");
    let mut summary = SetSummary::default();
    for i in 0..count {
        let Some(&kind) = kinds.get((i % kinds.len().max(1) as u64) as usize) else {
            break;
        };
        let s = seed.wrapping_add(i);
        let Some(sc) = scene(kind, s, sensor) else {
            continue;
        };
        let name = format!("{}_{s:05}.exr", kind.name());
        let out =
            crate::stages::process_view(sc.view, config).map_err(|e| format!("{name}: {e}"))?;
        for h in &out.holes {
            let label = if kind.is_artifact() {
                summary.artifacts += 1;
                "artifact"
            } else {
                summary.openings += 1;
                "opening"
            };
            labels += &format!("{name}\t\t{}\t{label}\n", h.hole.id);
        }
        report.extend(crate::io::report::encode(
            &name,
            config,
            std::slice::from_ref(&out),
            false,
            false,
        ));
        summary.scenes += 1;
    }
    let write = |file: &str, bytes: &[u8]| {
        write_atomic(&Target::Path(dir.join(file)), bytes).map_err(|e| e.to_string())
    };
    write("report.jsonl", &report)?;
    write("labels.tsv", labels.as_bytes())?;
    Ok(summary)
}
