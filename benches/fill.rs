//! The fill benchmark (issue 12, item 5): `lacuna synth` scenes at 640 x 480,
//! their true depth (`synth::sensor::true_depth`: the surface behind every
//! shadow and dropout) as the reference, and six ways of filling the measured
//! depth map's holes:
//!
//! * `lacuna selective`: `--fill` (artifact holes only, by cause);
//! * `same fill, every hole`: the same interpolation on every hole, openings too;
//! * `nearest` / `farthest`: every invalid pixel takes the nearest (farthest)
//!   depth among its measured 4-neighbours, growing layer by layer (the
//!   RealSense hole-filling filter's `nearest_from_around` / `farest_from_around`);
//! * `IP-Basic-style`: morphological completion after Ku et al. on inverted
//!   depth (5x5 diamond dilation, then 7x7 and 31x31 dilations for what is left,
//!   a 5x5 median over the filled pixels), measured pixels kept;
//! * OpenCV Telea: not in Rust; with `FILL_DUMP=DIR` the measured depth, truth and
//!   labels of every scene are written as `.npy` for `benches/fill_telea.py`.
//!
//! Measures, over the non-border regions of the labels: MAE and RMSE (mm) of the
//! filled pixels inside artifact regions, the share of artifact pixels filled,
//! the share of opening pixels (without a measurement) wrongly filled, and the
//! CPU milliseconds per frame of the fill alone (and of `detect`, for scale).
//!
//! `cargo bench --bench fill` (`FILL_SCENES=N`, default 12; seeds 9000...).

use lacuna::config::Config;
use lacuna::cpu_time::ThreadTime;
use lacuna::fill::{self, Region};
use lacuna::io::read_views_from_bytes;
use lacuna::outcome::{Class, ViewOutcome};
use lacuna::stages::process_view;
use lacuna::synth::scene::random_scene;
use lacuna::synth::{scene_files, scene_name};

const W: u32 = 640;
const H: u32 = 480;

/// Per-pixel depth of a raster from an EXR's bytes (NaN where 0).
fn exr_depth(name: &str, bytes: &[u8]) -> Vec<f64> {
    let view = read_views_from_bytes(name, bytes.to_vec(), &Default::default())
        .expect("reads")
        .remove(0);
    let src = view.depth.expect("a depth image");
    (0..src.image.samples.len())
        .map(|i| {
            let d = src.image.samples.get(i);
            if d > 0.0 { d } else { f64::NAN }
        })
        .collect()
}

/// The filled raster: the measured depth with `values` written in.
fn with_values(measured: &[f64], values: &[(u32, f64)]) -> Vec<f64> {
    let mut out = measured.to_vec();
    for &(i, z) in values {
        out[i as usize] = z;
    }
    out
}

/// The same interpolation on every hole (openings and unclassified too).
fn every_hole(o: &ViewOutcome, measured: &[f64]) -> Vec<(u32, f64)> {
    let grid = o.view.grid.as_ref().expect("organized");
    let px = |i: &u32| {
        let p = grid.pixels[*i as usize];
        [f64::from(p[0]), f64::from(p[1])]
    };
    let regions: Vec<Region> = o
        .holes
        .iter()
        .map(|h| Region {
            hole: Some(h.hole.id),
            loops: std::iter::once(&h.hole.contour)
                .chain(&h.hole.islands)
                .map(|l| l.iter().map(px).collect())
                .collect(),
            continuity: h.features.get("continuity"),
            repair: true,
        })
        .collect();
    fill::fill(measured, W, H, &regions).values
}

/// Nearest (`far = false`) or farthest neighbour fill, layer by layer.
fn neighbour_fill(measured: &[f64], far: bool) -> Vec<f64> {
    let (w, h) = (W as usize, H as usize);
    let mut d = measured.to_vec();
    loop {
        let mut next = Vec::new();
        for i in 0..w * h {
            if d[i].is_finite() {
                continue;
            }
            let (u, v) = (i % w, i / w);
            let mut best: Option<f64> = None;
            for (ok, j) in [
                (u > 0, i.wrapping_sub(1)),
                (u + 1 < w, i + 1),
                (v > 0, i.wrapping_sub(w)),
                (v + 1 < h, i + w),
            ] {
                if ok && d[j].is_finite() {
                    best = Some(match best {
                        None => d[j],
                        Some(b) if far => b.max(d[j]),
                        Some(b) => b.min(d[j]),
                    });
                }
            }
            if let Some(b) = best {
                next.push((i, b));
            }
        }
        if next.is_empty() {
            return d;
        }
        for (i, b) in next {
            d[i] = b;
        }
    }
}

/// Max over a square `(2r+1)^2` window (separable), of `x` (0 = empty).
fn square_max(x: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
    let mut rows = vec![0.0; w * h];
    for v in 0..h {
        for u in 0..w {
            let (a, b) = (u.saturating_sub(r), (u + r).min(w - 1));
            rows[v * w + u] = x[v * w + a..=v * w + b].iter().copied().fold(0.0, f64::max);
        }
    }
    let mut out = vec![0.0; w * h];
    for v in 0..h {
        let (a, b) = (v.saturating_sub(r), (v + r).min(h - 1));
        for u in 0..w {
            out[v * w + u] = (a..=b).map(|y| rows[y * w + u]).fold(0.0, f64::max);
        }
    }
    out
}

/// IP-Basic-style morphological completion (module docs), on inverted depth
/// `100 - z` so that dilation takes the nearest depth.
fn ip_basic(measured: &[f64]) -> Vec<f64> {
    let (w, h) = (W as usize, H as usize);
    let inv: Vec<f64> = measured
        .iter()
        .map(|&z| if z.is_finite() { 100.0 - z } else { 0.0 })
        .collect();
    let mut x = inv.clone();
    // 5x5 diamond
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if inv[i] > 0.0 {
                continue;
            }
            let mut m: f64 = 0.0;
            for dv in -2i64..=2 {
                for du in -2i64..=2 {
                    if du.abs() + dv.abs() > 2 {
                        continue;
                    }
                    let (a, b) = (u as i64 + du, v as i64 + dv);
                    if a >= 0 && b >= 0 && a < w as i64 && b < h as i64 {
                        m = m.max(inv[b as usize * w + a as usize]);
                    }
                }
            }
            x[i] = m;
        }
    }
    for r in [3, 15] {
        let d = square_max(&x, w, h, r);
        for i in 0..w * h {
            if x[i] <= 0.0 {
                x[i] = d[i];
            }
        }
    }
    // 5x5 median over the filled pixels
    let mut out = x.clone();
    let mut window = Vec::with_capacity(25);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if inv[i] > 0.0 || x[i] <= 0.0 {
                continue;
            }
            window.clear();
            for b in v.saturating_sub(2)..=(v + 2).min(h - 1) {
                for a in u.saturating_sub(2)..=(u + 2).min(w - 1) {
                    if x[b * w + a] > 0.0 {
                        window.push(x[b * w + a]);
                    }
                }
            }
            window.sort_by(f64::total_cmp);
            out[i] = window[window.len() / 2];
        }
    }
    out.iter()
        .map(|&q| if q > 0.0 { 100.0 - q } else { f64::NAN })
        .collect()
}

#[derive(Default, Clone)]
struct Score {
    abs_mm: f64,
    sq_mm: f64,
    filled: usize,
    artifact_pixels: usize,
    opening_filled: usize,
    opening_pixels: usize,
    ms: Vec<f64>,
}

impl Score {
    fn add(&mut self, filled: &[f64], measured: &[f64], truth: &[f64], labels: &Labels, ms: f64) {
        self.ms.push(ms);
        for i in 0..filled.len() {
            if measured[i].is_finite() {
                continue;
            }
            match labels.kind[i] {
                Kind::Artifact if truth[i].is_finite() => {
                    self.artifact_pixels += 1;
                    if filled[i].is_finite() {
                        let e = (filled[i] - truth[i]) * 1000.0;
                        self.abs_mm += e.abs();
                        self.sq_mm += e * e;
                        self.filled += 1;
                    }
                }
                Kind::Opening => {
                    self.opening_pixels += 1;
                    if filled[i].is_finite() {
                        self.opening_filled += 1;
                    }
                }
                _ => {}
            }
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    None,
    Artifact,
    Opening,
}

struct Labels {
    kind: Vec<Kind>,
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() {
    let n: u64 = std::env::var("FILL_SCENES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12);
    let dump = std::env::var("FILL_DUMP")
        .ok()
        .map(std::path::PathBuf::from);
    let names = [
        "lacuna selective",
        "same fill, every hole",
        "nearest neighbour",
        "farthest neighbour",
        "IP-Basic-style",
    ];
    let mut scores = vec![Score::default(); names.len()];
    let mut detect_ms = Vec::new();
    let config = Config::default();
    for seed in 9000..9000 + n {
        let name = scene_name(seed);
        let scene = random_scene(seed, W, H);
        let files = scene_files(&scene, &name).expect("renders");
        let measured = exr_depth(&name, &files.exr);
        let truth = exr_depth(&name, &files.true_exr);
        let regions = &files.truth.labels.regions;
        let kind: Vec<Kind> = files
            .truth
            .image
            .iter()
            .map(|&id| match regions.get((id as usize).wrapping_sub(1)) {
                Some(r) if !r.border && r.label == "artifact" => Kind::Artifact,
                Some(r) if !r.border => Kind::Opening,
                _ => Kind::None,
            })
            .collect();
        let labels = Labels { kind };
        let view = read_views_from_bytes(&name, files.exr.clone(), &config.read)
            .expect("reads")
            .remove(0);
        let t = ThreadTime::now();
        let o = process_view(view, &config).expect("detects");
        detect_ms.push(t.elapsed() * 1000.0);
        let artifacts = o
            .holes
            .iter()
            .filter(|h| h.classification.class == Class::Artifact)
            .count();
        eprintln!("{name}: {} holes, {artifacts} artifacts", o.holes.len());
        let timed = |f: &dyn Fn() -> Vec<f64>| {
            let t = ThreadTime::now();
            let out = f();
            (out, t.elapsed() * 1000.0)
        };
        let runs: [(Vec<f64>, f64); 5] = [
            timed(&|| {
                let f = fill::fill_view(&o, &config.fill).expect("organized");
                with_values(&measured, &f.values)
            }),
            timed(&|| with_values(&measured, &every_hole(&o, &measured))),
            timed(&|| neighbour_fill(&measured, false)),
            timed(&|| neighbour_fill(&measured, true)),
            timed(&|| ip_basic(&measured)),
        ];
        for (s, (filled, ms)) in scores.iter_mut().zip(&runs) {
            s.add(filled, &measured, &truth, &labels, *ms);
        }
        if let Some(dir) = &dump {
            std::fs::create_dir_all(dir).expect("dump folder");
            let raw = |v: &[f64]| {
                v.iter()
                    .map(|&z| if z.is_finite() { z as f32 } else { 0.0 })
                    .collect::<Vec<f32>>()
            };
            let code: Vec<f32> = labels
                .kind
                .iter()
                .map(|k| match k {
                    Kind::None => 0.0,
                    Kind::Artifact => 1.0,
                    Kind::Opening => 2.0,
                })
                .collect();
            let selective: Vec<f32> = raw(&runs[0].0);
            for (what, data) in [
                ("measured", raw(&measured)),
                ("truth", raw(&truth)),
                ("labels", code),
                ("selective", selective),
            ] {
                let image = lacuna::io::depth::DepthImage {
                    width: W,
                    height: H,
                    samples: lacuna::io::depth::Samples::F32(data),
                };
                let layout = lacuna::io::depth::Layout::Npy {
                    descr: "<f4".into(),
                    fortran_order: false,
                };
                let bytes = lacuna::io::npy::encode(&image, &layout).expect("encodes");
                std::fs::write(dir.join(format!("{name}.{what}.npy")), bytes).expect("dump");
            }
        }
    }
    println!(
        "{n} scenes {W}x{H} (lacuna synth seeds 9000-{}), detect median {:.1} ms CPU per frame",
        9000 + n - 1,
        median(&detect_ms)
    );
    println!();
    println!(
        "| method | MAE mm | RMSE mm | artifact pixels filled | opening pixels filled | fill ms/frame (median CPU) |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: |");
    for (name, s) in names.iter().zip(&scores) {
        let f = s.filled.max(1) as f64;
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} % | {:.1} % | {:.1} |",
            s.abs_mm / f,
            (s.sq_mm / f).sqrt(),
            100.0 * s.filled as f64 / s.artifact_pixels.max(1) as f64,
            100.0 * s.opening_filled as f64 / s.opening_pixels.max(1) as f64,
            median(&s.ms)
        );
    }
}
