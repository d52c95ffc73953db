//! Sampling patterns for scattered views: where in a 2D domain the samples of a
//! range view fall. The benchmark's scattered PLY files are jittered grids (one
//! sample per pixel, uniform inside it); real scattered data is not: airborne and
//! mobile LiDAR has scan lines and overlapping strips, merged scans are denser
//! where views overlap, photogrammetric and SLAM clouds are close to random. The
//! patterns here reproduce these, with a mean density of `density` samples per
//! unit area, deterministically from a seed:
//!
//! * [`Pattern::Jittered`]: one sample per cell of the unit grid, uniform inside it;
//! * [`Pattern::Poisson`]: uniform random;
//! * [`Pattern::BlueNoise`]: Poisson-disk sampling (Bridson's dart throwing);
//! * [`Pattern::Lines`]: scan lines at an angle, samples `ratio` times closer along
//!   a line than between lines;
//! * [`Pattern::Strips`]: two overlapping random strips, the second `ratio` times
//!   denser;
//! * [`Pattern::Range`]: random samples whose density falls with range, as in a
//!   terrestrial scanner looking along a surface (spacing `falloff` times larger at
//!   the far side).
//!
//! [`positions`] draws the 2D positions; [`plane`] puts them on a frontal plane
//! with round holes (the analytic test scenes); [`render_points`] casts the rays
//! of a [`Scene`] through them (`lacuna synth --sampling`).

use serde::{Deserialize, Serialize};

use super::fixtures::Rng;
use super::raycast::{Cutout, Frame, Placed, Shape, add, dot, normalize, scale};
use super::scene::{Object, Patch, PatchKind, Scene, Sensor};
use crate::view::Intrinsics;

/// A sampling pattern (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "pattern")]
pub enum Pattern {
    /// One sample per unit cell (of side `1/sqrt(density)`), uniform inside it.
    Jittered,
    /// Uniform random positions.
    Poisson,
    /// Poisson-disk sampling: no two samples closer than `0.84 / sqrt(density)`.
    BlueNoise,
    /// Parallel scan lines at `angle_deg` from the x axis; along a line samples are
    /// `ratio` times closer than the lines are apart.
    Lines {
        /// Line spacing over sample spacing along a line (> 1).
        ratio: f64,
        /// Direction of the lines, degrees from the x axis.
        angle_deg: f64,
    },
    /// Two random strips across x, `[0, 0.6 W]` at the base density and
    /// `[0.4 W, W]` at `ratio` times it (their overlap has both).
    Strips {
        /// Density of the second strip over the first's.
        ratio: f64,
    },
    /// Random samples whose spacing grows linearly along y, `falloff` times larger
    /// at `y = H` than at `y = 0` (density falling with the square of the range).
    Range {
        /// Spacing at the far side over the near side.
        falloff: f64,
    },
}

impl Pattern {
    /// The benchmark's patterns, by name: `jittered`, `poisson`, `blue_noise`,
    /// `lines5-A` / `lines10-A` (ratio 5 or 10 at A degrees), `strips`,
    /// `range`.
    pub fn parse(name: &str) -> Result<Pattern, String> {
        let lines = |rest: &str, ratio: f64| -> Result<Pattern, String> {
            let angle_deg: f64 = rest
                .parse()
                .map_err(|_| format!("sampling '{name}': the angle after '-' must be a number"))?;
            Ok(Pattern::Lines { ratio, angle_deg })
        };
        match name {
            "jittered" => Ok(Pattern::Jittered),
            "poisson" => Ok(Pattern::Poisson),
            "blue_noise" => Ok(Pattern::BlueNoise),
            "strips" => Ok(Pattern::Strips { ratio: 4.0 }),
            "range" => Ok(Pattern::Range { falloff: 3.0 }),
            _ => {
                if let Some(rest) = name.strip_prefix("lines10-") {
                    lines(rest, 10.0)
                } else if let Some(rest) = name.strip_prefix("lines5-") {
                    lines(rest, 5.0)
                } else {
                    Err(format!(
                        "unknown sampling '{name}' (jittered, poisson, blue_noise, \
                         lines5-ANGLE, lines10-ANGLE, strips, range)"
                    ))
                }
            }
        }
    }

    /// The name [`Pattern::parse`] reads.
    pub fn name(&self) -> String {
        match *self {
            Pattern::Jittered => "jittered".into(),
            Pattern::Poisson => "poisson".into(),
            Pattern::BlueNoise => "blue_noise".into(),
            Pattern::Lines { ratio, angle_deg } => format!("lines{ratio}-{angle_deg}"),
            Pattern::Strips { .. } => "strips".into(),
            Pattern::Range { .. } => "range".into(),
        }
    }
}

/// Positions of `pattern` in `[0, width] x [0, height]` at a mean density of
/// `density` samples per unit area, from `seed`.
///
/// ```
/// use lacuna::synth::sampling::{Pattern, positions};
/// let p = positions(&Pattern::Poisson, 10.0, 10.0, 4.0, 1);
/// assert_eq!(p.len(), 400);
/// assert!(p.iter().all(|q| (0.0..=10.0).contains(&q[0]) && (0.0..=10.0).contains(&q[1])));
/// ```
pub fn positions(
    pattern: &Pattern,
    width: f64,
    height: f64,
    density: f64,
    seed: u64,
) -> Vec<[f64; 2]> {
    let mut rng = Rng::new(seed ^ 0x5A3D_1E55);
    let area = width * height;
    match *pattern {
        Pattern::Jittered => {
            let s = 1.0 / density.sqrt();
            let (nx, ny) = ((width / s).floor() as usize, (height / s).floor() as usize);
            let mut out = Vec::with_capacity(nx * ny);
            for j in 0..ny {
                for i in 0..nx {
                    let x = (i as f64 + rng.next_f64()) * s;
                    let y = (j as f64 + rng.next_f64()) * s;
                    out.push([x, y]);
                }
            }
            out
        }
        Pattern::Poisson => uniform(&mut rng, [0.0, width], [0.0, height], area * density),
        Pattern::BlueNoise => blue_noise(&mut rng, width, height, 0.84 / density.sqrt()),
        Pattern::Lines { ratio, angle_deg } => {
            lines(&mut rng, width, height, density, ratio, angle_deg)
        }
        Pattern::Strips { ratio } => {
            let base = density / (0.6 * (1.0 + ratio));
            let mut out = uniform(
                &mut rng,
                [0.0, 0.6 * width],
                [0.0, height],
                0.6 * area * base,
            );
            out.extend(uniform(
                &mut rng,
                [0.4 * width, width],
                [0.0, height],
                0.6 * area * base * ratio,
            ));
            out
        }
        Pattern::Range { falloff } => {
            // Rejection from the near density, keeping (h0 / h(y))^2; the mean of
            // that over y is 1 / falloff.
            let all = uniform(
                &mut rng,
                [0.0, width],
                [0.0, height],
                area * density * falloff,
            );
            all.into_iter()
                .filter(|p| {
                    let grow = 1.0 + (falloff - 1.0) * p[1] / height;
                    rng.next_f64() < 1.0 / (grow * grow)
                })
                .collect()
        }
    }
}

fn uniform(rng: &mut Rng, x: [f64; 2], y: [f64; 2], count: f64) -> Vec<[f64; 2]> {
    let n = count.round().max(0.0) as usize;
    (0..n)
        .map(|_| {
            [
                x[0] + (x[1] - x[0]) * rng.next_f64(),
                y[0] + (y[1] - y[0]) * rng.next_f64(),
            ]
        })
        .collect()
}

/// Scan lines: spacing `b = sqrt(ratio / density)` between lines and
/// `a = b / ratio` along them; each line gets a random phase and an offset of
/// +-0.05 b across, each sample a jitter of +-0.1 a along and +-0.02 a across the
/// line (points of a scan line are nearly collinear; lines are not quite evenly
/// spaced).
fn lines(
    rng: &mut Rng,
    width: f64,
    height: f64,
    density: f64,
    ratio: f64,
    angle_deg: f64,
) -> Vec<[f64; 2]> {
    let b = (ratio / density).sqrt();
    let a = b / ratio;
    let (s, c) = angle_deg.to_radians().sin_cos();
    // Line coordinates: t along (c, s), w across (-s, c), over the rectangle's
    // bounding box in those coordinates.
    let corners = [[0.0, 0.0], [width, 0.0], [0.0, height], [width, height]];
    let (mut t_lo, mut t_hi, mut w_lo, mut w_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for [x, y] in corners {
        let t = c * x + s * y;
        let w = -s * x + c * y;
        t_lo = t_lo.min(t);
        t_hi = t_hi.max(t);
        w_lo = w_lo.min(w);
        w_hi = w_hi.max(w);
    }
    let mut out = Vec::new();
    let lines = ((w_hi - w_lo) / b).ceil() as i64;
    let steps = ((t_hi - t_lo) / a).ceil() as i64 + 1;
    for j in 0..=lines {
        let phase = rng.next_f64() * a;
        let offset = (j as f64 + 0.1 * (rng.next_f64() - 0.5)) * b;
        for i in 0..steps {
            let t = t_lo + phase + (i as f64 + 0.2 * (rng.next_f64() - 0.5)) * a;
            let w = w_lo + offset + 0.04 * (rng.next_f64() - 0.5) * a;
            let (x, y) = (c * t - s * w, s * t + c * w);
            if (0.0..=width).contains(&x) && (0.0..=height).contains(&y) {
                out.push([x, y]);
            }
        }
    }
    out
}

/// Bridson's Poisson-disk sampling with minimum distance `r` (30 tries per
/// active sample), seeded at the rectangle's centre.
fn blue_noise(rng: &mut Rng, width: f64, height: f64, r: f64) -> Vec<[f64; 2]> {
    let cell = r / std::f64::consts::SQRT_2;
    let (gw, gh) = (
        (width / cell).ceil() as usize + 1,
        (height / cell).ceil() as usize + 1,
    );
    let mut grid = vec![u32::MAX; gw * gh];
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut active: Vec<u32> = Vec::new();
    let at = |p: [f64; 2]| ((p[0] / cell) as usize, (p[1] / cell) as usize);
    let first = [0.5 * width, 0.5 * height];
    let (ci, cj) = at(first);
    grid[cj * gw + ci] = 0;
    out.push(first);
    active.push(0);
    while !active.is_empty() {
        let k = ((rng.next_f64() * active.len() as f64) as usize).min(active.len() - 1);
        let base = out[active[k] as usize];
        let mut placed = false;
        for _ in 0..30 {
            let rad = r * (1.0 + rng.next_f64());
            let ang = std::f64::consts::TAU * rng.next_f64();
            let p = [base[0] + rad * ang.cos(), base[1] + rad * ang.sin()];
            if !(0.0..width).contains(&p[0]) || !(0.0..height).contains(&p[1]) {
                continue;
            }
            let (i, j) = at(p);
            let mut free = true;
            'scan: for jj in j.saturating_sub(2)..(j + 3).min(gh) {
                for ii in i.saturating_sub(2)..(i + 3).min(gw) {
                    let q = grid[jj * gw + ii];
                    if q != u32::MAX {
                        let o = out[q as usize];
                        let (dx, dy) = (o[0] - p[0], o[1] - p[1]);
                        if dx * dx + dy * dy < r * r {
                            free = false;
                            break 'scan;
                        }
                    }
                }
            }
            if free {
                grid[j * gw + i] = out.len() as u32;
                active.push(out.len() as u32);
                out.push(p);
                placed = true;
                break;
            }
        }
        if !placed {
            active.swap_remove(k);
        }
    }
    out
}

/// A round hole in a [`plane`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre `(x, y)` on the plane.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// The analytic scene of the sampling tests: `pattern` drawn over the square
/// `[-side/2, side/2]^2` of the plane `z = distance` (`count` samples at the
/// base density), without the samples inside `holes`.
///
/// ```
/// use lacuna::synth::sampling::{Disk, Pattern, plane};
/// let hole = Disk { center: [0.0, 0.0], radius: 0.2 };
/// let p = plane(&Pattern::Poisson, 2.0, 3.0, 10_000, &[hole], 7);
/// assert!(p.len() < 10_000 && p.len() > 9_500);
/// assert!(p.iter().all(|q| q[2] == 3.0 && q[0].hypot(q[1]) >= 0.2));
/// ```
pub fn plane(
    pattern: &Pattern,
    side: f64,
    distance: f64,
    count: usize,
    holes: &[Disk],
    seed: u64,
) -> Vec<[f64; 3]> {
    let density = count as f64 / (side * side);
    positions(pattern, side, side, density, seed)
        .into_iter()
        .map(|[x, y]| [x - 0.5 * side, y - 0.5 * side])
        .filter(|&[x, y]| {
            holes
                .iter()
                .all(|h| (x - h.center[0]).hypot(y - h.center[1]) >= h.radius)
        })
        .map(|[x, y]| [x, y, distance])
        .collect()
}

/// The valid points of the rays of `scene` through `pattern`'s positions in the
/// image (one sample per pixel on average; pixel `(u, v)` covers
/// `[u - 0.5, u + 0.5) x [v - 0.5, v + 0.5)`), camera frame, with the sensor's
/// noise and dropouts.
pub fn render_points(scene: &Scene, pattern: &Pattern, seed: u64) -> Vec<[f32; 3]> {
    let s = &scene.sensor;
    let k = Intrinsics::from_hfov(s.width, s.height, s.hfov);
    let mut noise = Rng::new(scene.seed ^ 0x5EED_0F5A);
    positions(pattern, s.width as f64, s.height as f64, 1.0, seed)
        .into_iter()
        .filter_map(|[x, y]| {
            super::sensor::sample(scene, &k, x - 0.5, y - 0.5, &mut noise)
                .point
                .map(|p| p.map(|c| c as f32))
        })
        .collect()
}

/// The sampling benchmark's scene of `seed` (`lacuna synth --scenes planes`): a
/// wall at 2.5-4 m, turned up to 23 degrees about both image axes, with 2-4
/// designed openings (circle, ellipse, slot) and 1-3 dark patches (ragged
/// outlines), each 9-26 pixels in radius, apart from each other and from the
/// image border; behind the openings a second wall 1-2 m further (half of the
/// scenes) or nothing within range. No projector, so no shadows: every labelled
/// region is a hole any sampling of at least one sample per few pixels resolves,
/// and every other hole is false.
pub fn planes_scene(seed: u64, width: u32, height: u32) -> Scene {
    let mut rng = Rng::new(seed.wrapping_mul(0xA24B_AED4_963E_E407) ^ 0x0091_A4E5);
    let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    let z = r(2.5, 4.0);
    let back = r(1.0, 2.0);
    let see_through = r(0.0, 1.0) < 0.5;
    let sensor = Sensor {
        width,
        height,
        hfov: 60.0,
        projector: None,
        max_range: if see_through {
            z * 1.5 + back + 1.0
        } else {
            z * 1.5
        },
        grazing_deg: 80.0,
        specular_deg: 30.0,
        noise: r(0.0003, 0.001),
        quantization: 0.0,
    };
    let frame = Frame::new([0.0, 0.0, z], r(-0.4, 0.4), r(-0.4, 0.4), 0.0);
    let k = Intrinsics::from_hfov(width, height, sensor.hfov);
    let normal = frame.dir_to_world([0.0, 0.0, 1.0]);
    // The wall point seen at pixel (u, v).
    let on_wall = |u: f64, v: f64| {
        let d = normalize([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0]);
        let t = dot(normal, frame.origin) / dot(normal, d);
        scale(d, t)
    };
    let openings = 2 + (r(0.0, 3.0) as usize).min(2);
    let patches = 1 + (r(0.0, 3.0) as usize).min(2);
    // Circles in the image, `(u, v, radius)`, placed apart by rejection.
    let mut placed: Vec<[f64; 3]> = Vec::new();
    let mut tries = 0;
    while placed.len() < openings + patches && tries < 500 {
        tries += 1;
        let rad = r(9.0, 26.0);
        let margin = rad + 8.0;
        if 2.0 * margin >= width.min(height) as f64 {
            continue;
        }
        let u = r(margin, width as f64 - 1.0 - margin);
        let v = r(margin, height as f64 - 1.0 - margin);
        if placed
            .iter()
            .all(|c| (c[0] - u).hypot(c[1] - v) > c[2] + rad + 8.0)
        {
            placed.push([u, v, rad]);
        }
    }
    let split = placed.len().min(openings);
    let mut cutouts = Vec::new();
    for &[u, v, rad] in &placed[..split] {
        let centre = on_wall(u, v);
        let c = frame.to_local(centre);
        // Metres per pixel at that point, along the surface (foreshortening
        // makes the hole a little larger in the image along the tilt: fine).
        let size = rad * centre[2] / k.fx;
        let c = [c[0], c[1]];
        let angle = r(0.0, std::f64::consts::PI);
        cutouts.push(match (r(0.0, 3.0) as usize).min(2) {
            0 => Cutout::Circle { c, r: size },
            1 => Cutout::Ellipse {
                c,
                a: size,
                b: size * r(0.6, 0.9),
                angle,
            },
            _ => {
                let rr = size * r(0.55, 0.8);
                Cutout::Slot {
                    c,
                    half_len: size - rr,
                    r: rr,
                    angle,
                }
            }
        });
    }
    let mut wall = Object::new(
        "wall",
        Shape::Plate {
            half: [50.0, 50.0],
            cutouts,
        },
        frame,
    );
    for &[u, v, rad] in &placed[split..] {
        let centre = on_wall(u, v);
        let harmonics = (0..3).map(|_| (r(0.02, 0.08), r(0.0, 6.3))).collect();
        wall.patches.push(Patch {
            kind: PatchKind::Dark,
            center: centre,
            radius: rad * centre[2] / k.fx,
            harmonics,
            lobes: Vec::new(),
        });
    }
    let mut objects = vec![wall];
    if see_through {
        let away = scale(normal, if normal[2] > 0.0 { back } else { -back });
        objects.push(Object {
            name: "back".into(),
            placed: Placed {
                shape: Shape::Plate {
                    half: [50.0, 50.0],
                    cutouts: Vec::new(),
                },
                frame: Frame {
                    origin: add(frame.origin, away),
                    rot: frame.rot,
                },
            },
            patches: Vec::new(),
        });
    }
    Scene {
        seed,
        sensor,
        objects,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn density_of(p: &[[f64; 2]], area: f64) -> f64 {
        p.len() as f64 / area
    }

    #[test]
    fn patterns_have_their_density() {
        for pattern in [
            Pattern::Jittered,
            Pattern::Poisson,
            Pattern::Lines {
                ratio: 10.0,
                angle_deg: 30.0,
            },
            Pattern::Lines {
                ratio: 5.0,
                angle_deg: 0.0,
            },
        ] {
            let p = positions(&pattern, 100.0, 80.0, 2.0, 3);
            let d = density_of(&p, 8000.0);
            assert!((d - 2.0).abs() < 0.1, "{pattern:?}: density {d}");
        }
        let blue = positions(&Pattern::BlueNoise, 100.0, 80.0, 2.0, 3);
        let d = density_of(&blue, 8000.0);
        assert!((1.4..2.4).contains(&d), "blue noise: {d}");
        let strips = positions(&Pattern::Strips { ratio: 4.0 }, 100.0, 80.0, 1.0, 3);
        assert!((density_of(&strips, 8000.0) - 1.0).abs() < 0.05);
        let sparse = strips.iter().filter(|q| q[0] < 40.0).count() as f64 / 3200.0;
        let dense = strips.iter().filter(|q| q[0] > 60.0).count() as f64 / 3200.0;
        assert!((dense / sparse - 4.0).abs() < 0.5, "{sparse} {dense}");
        let range = positions(&Pattern::Range { falloff: 3.0 }, 100.0, 80.0, 1.0, 3);
        assert!((density_of(&range, 8000.0) - 1.0).abs() < 0.05);
    }

    #[test]
    fn blue_noise_keeps_its_distance() {
        let p = positions(&Pattern::BlueNoise, 30.0, 30.0, 1.0, 5);
        let r = 0.84;
        for (i, a) in p.iter().enumerate() {
            for b in &p[i + 1..] {
                assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= r - 1e-12);
            }
        }
    }

    #[test]
    fn lines_are_anisotropic() {
        // Horizontal lines 1:10: the nearest neighbour is along x.
        let p = positions(
            &Pattern::Lines {
                ratio: 10.0,
                angle_deg: 0.0,
            },
            50.0,
            50.0,
            1.0,
            2,
        );
        let q = p[p.len() / 2];
        let nearest = p
            .iter()
            .filter(|r| **r != q)
            .min_by(|a, b| {
                let da = (a[0] - q[0]).hypot(a[1] - q[1]);
                let db = (b[0] - q[0]).hypot(b[1] - q[1]);
                da.total_cmp(&db)
            })
            .unwrap();
        assert!((nearest[1] - q[1]).abs() < 0.5 && (nearest[0] - q[0]).abs() < 0.5);
    }

    #[test]
    fn range_density_falls() {
        let p = positions(&Pattern::Range { falloff: 3.0 }, 100.0, 90.0, 1.0, 4);
        let near = p.iter().filter(|q| q[1] < 30.0).count();
        let far = p.iter().filter(|q| q[1] > 60.0).count();
        assert!(near as f64 > 3.0 * far as f64, "{near} near, {far} far");
    }

    #[test]
    fn names_round_trip() {
        for name in [
            "jittered",
            "poisson",
            "blue_noise",
            "lines5-30",
            "lines10-0",
            "strips",
            "range",
        ] {
            assert_eq!(Pattern::parse(name).unwrap().name(), name);
        }
        assert!(Pattern::parse("lines10-x").is_err());
        assert!(Pattern::parse("grid").is_err());
    }
}
