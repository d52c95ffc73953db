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
//! * `lacuna fill, true classes`: the selective fill with each hole's class
//!   taken from the labels (what the fill does without the classifier's errors).
//! * `lacuna selective, no see-through guard`: the selective fill with
//!   `Region::guard` off.
//!
//! Measures, over the non-border regions of the labels: MAE and RMSE (mm) of the
//! filled pixels inside artifact regions, the MAE on the pixels lacuna's
//! selective fill filled (the same pixels for every method), the share of filled
//! pixels more than 10 cm off, the share of artifact pixels filled,
//! the share of opening pixels (without a measurement) wrongly filled, and the
//! CPU milliseconds per frame of the fill alone (and of `detect`, for scale).
//!
//! `cargo bench --bench fill` (`FILL_SCENES=N`, default 12; seeds 9000...,
//! or from `FILL_SEED0` on: the validation seeds 5000... for choices).

use lacuna::config::Config;
use lacuna::cpu_time::ThreadTime;
use lacuna::evidence::camera::DepthMap;
use lacuna::evidence::icp;
use lacuna::fill::{self, Region};
use lacuna::io::read_views_from_bytes;
use lacuna::outcome::{Class, ViewOutcome};
use lacuna::pose::Pose;
use lacuna::stages::process_view;
use lacuna::synth::scene::random_scene;
use lacuna::synth::{scene_files, scene_name};

/// The methods scored on both the synthetic and the real frames, in table order.
const METHODS: [&str; 5] = [
    "lacuna selective",
    "same fill, every hole",
    "nearest neighbour",
    "farthest neighbour",
    "IP-Basic-style",
];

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

/// Every hole of the view as a region to repair (openings and unclassified too).
fn all_regions(o: &ViewOutcome) -> Vec<Region> {
    let grid = o.view.grid.as_ref().expect("organized");
    let px = |i: &u32| {
        let p = grid.pixels[*i as usize];
        [f64::from(p[0]), f64::from(p[1])]
    };
    o.holes
        .iter()
        .map(|h| Region {
            hole: Some(h.hole.id),
            loops: std::iter::once(&h.hole.contour)
                .chain(&h.hole.islands)
                .map(|l| l.iter().map(px).collect())
                .collect(),
            continuity: h.features.get("continuity"),
            repair: true,
            guard: true,
        })
        .collect()
}

/// The same interpolation on every hole (openings and unclassified too), with
/// the view's shadow geometry like the selective fill.
fn every_hole(o: &ViewOutcome, measured: &[f64]) -> Vec<(u32, f64)> {
    fill::fill_shadowed(measured, W, H, &all_regions(o), fill::shadow_scale(o)).values
}

/// lacuna's fill with the true classes: each hole is filled when most of the
/// pixels it fills alone are labelled artifact (the fill without the
/// classifier's mistakes).
fn true_classes(o: &ViewOutcome, measured: &[f64], labels: &Labels) -> Vec<(u32, f64)> {
    let mut regions = all_regions(o);
    let scale = fill::shadow_scale(o);
    for region in regions.iter_mut() {
        let alone = fill::fill_shadowed(measured, W, H, std::slice::from_ref(region), scale).values;
        let artifact = alone
            .iter()
            .filter(|(i, _)| labels.kind[*i as usize] == Kind::Artifact)
            .count();
        region.repair = 2 * artifact > alone.len();
    }
    fill::fill_shadowed(measured, W, H, &regions, scale).values
}

/// The selective fill (artifact holes) without the see-through guard
/// (`Region::guard` false): what the guard withholds is the difference to the
/// selective row.
fn without_guard(o: &ViewOutcome, measured: &[f64]) -> Vec<(u32, f64)> {
    let mut regions = all_regions(o);
    for (region, hole) in regions.iter_mut().zip(&o.holes) {
        region.repair = hole.classification.class == Class::Artifact;
        region.guard = false;
    }
    fill::fill_shadowed(measured, W, H, &regions, fill::shadow_scale(o)).values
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
    /// Filled artifact pixels more than 10 cm off.
    gross: usize,
    /// Absolute error (mm) and count on the artifact pixels lacuna's selective
    /// fill filled (the same pixels for every method).
    common_abs_mm: f64,
    common: usize,
    ms: Vec<f64>,
}

impl Score {
    fn add(
        &mut self,
        filled: &[f64],
        measured: &[f64],
        truth: &[f64],
        labels: &Labels,
        lacuna: &[f64],
        ms: f64,
    ) {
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
                        if e.abs() > 100.0 {
                            self.gross += 1;
                        }
                        if lacuna[i].is_finite() {
                            self.common_abs_mm += e.abs();
                            self.common += 1;
                        }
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

/// Depths as float32, 0 where none.
fn as_f32(v: &[f64]) -> Vec<f32> {
    v.iter()
        .map(|&z| if z.is_finite() { z as f32 } else { 0.0 })
        .collect()
}

/// 1 where `filled` holds a depth the measurement did not, else 0.
fn filled_mask(filled: &[f64], measured: &[f64]) -> Vec<f32> {
    filled
        .iter()
        .zip(measured)
        .map(|(f, m)| f32::from(u8::from(f.is_finite() && !m.is_finite())))
        .collect()
}

/// Writes `DIR/NAME.{measured,truth,labels,selective,selective-mask}.npy`
/// (float32, W x H) for `benches/fill_telea.py`: the measured depth, the
/// reference, the label codes, lacuna's fill and where it filled.
fn dump_npy(
    dir: &std::path::Path,
    name: &str,
    measured: &[f64],
    truth: &[f64],
    labels: Vec<f32>,
    lacuna: &[f64],
) {
    std::fs::create_dir_all(dir).expect("dump folder");
    for (what, data) in [
        ("measured", as_f32(measured)),
        ("truth", as_f32(truth)),
        ("labels", labels),
        ("selective", as_f32(lacuna)),
        ("selective-mask", filled_mask(lacuna, measured)),
    ] {
        dump_one(dir, &format!("{name}.{what}"), data);
    }
}

/// Writes `DIR/STEM.npy` (float32, W x H).
fn dump_one(dir: &std::path::Path, stem: &str, data: Vec<f32>) {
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
    std::fs::write(dir.join(format!("{stem}.npy")), bytes).expect("dump");
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() {
    let only = std::env::var("FILL_ONLY").unwrap_or_default();
    if only != "real" {
        synth_bench();
    }
    if only != "synth" {
        real_bench();
    }
}

fn synth_bench() {
    let n: u64 = std::env::var("FILL_SCENES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12);
    let dump = std::env::var("FILL_DUMP")
        .ok()
        .map(std::path::PathBuf::from);
    let mut names = METHODS.to_vec();
    names.push("lacuna fill, true classes");
    names.push("lacuna selective, no see-through guard");
    let mut scores = vec![Score::default(); names.len()];
    let seed0: u64 = std::env::var("FILL_SEED0")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(9000);
    let mut detect_ms = Vec::new();
    let config = Config::default();
    for seed in seed0..seed0 + n {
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
        let runs: [(Vec<f64>, f64); 7] = [
            timed(&|| {
                let f = fill::fill_view(&o, &config.fill).expect("organized");
                with_values(&measured, &f.values)
            }),
            timed(&|| with_values(&measured, &every_hole(&o, &measured))),
            timed(&|| neighbour_fill(&measured, false)),
            timed(&|| neighbour_fill(&measured, true)),
            timed(&|| ip_basic(&measured)),
            timed(&|| with_values(&measured, &true_classes(&o, &measured, &labels))),
            timed(&|| with_values(&measured, &without_guard(&o, &measured))),
        ];
        for (s, (filled, ms)) in scores.iter_mut().zip(&runs) {
            s.add(filled, &measured, &truth, &labels, &runs[0].0, *ms);
        }
        if let Some(dir) = &dump {
            let code: Vec<f32> = labels
                .kind
                .iter()
                .map(|k| match k {
                    Kind::None => 0.0,
                    Kind::Artifact => 1.0,
                    Kind::Opening => 2.0,
                })
                .collect();
            dump_npy(dir, &name, &measured, &truth, code, &runs[0].0);
        }
    }
    println!(
        "{n} scenes {W}x{H} (lacuna synth seeds {seed0}-{}), detect median {:.1} ms CPU per frame",
        seed0 + n - 1,
        median(&detect_ms)
    );
    println!();
    println!(
        "| method | MAE mm | RMSE mm | MAE mm, lacuna's pixels | filled > 10 cm off | artifact pixels filled | opening pixels filled | fill ms/frame (median CPU) |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for (name, s) in names.iter().zip(&scores) {
        let f = s.filled.max(1) as f64;
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.1} |",
            s.abs_mm / f,
            (s.sq_mm / f).sqrt(),
            s.common_abs_mm / s.common.max(1) as f64,
            100.0 * s.gross as f64 / f,
            100.0 * s.filled as f64 / s.artifact_pixels.max(1) as f64,
            100.0 * s.opening_filled as f64 / s.opening_pixels.max(1) as f64,
            median(&s.ms)
        );
    }
}

/// A neighbour frame's measured points rendered into the frame's pixels: the
/// nearest depth per pixel (z-buffer), each point splatted to the 2 x 2 pixels
/// around its projection (NaN: nothing rendered).
fn render_into(map: &DepthMap, neighbour: &DepthMap, to_map: &Pose) -> Vec<f64> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut z = vec![f64::INFINITY; w * h];
    for p in neighbour.points.iter().filter(|p| !p[0].is_nan()) {
        let Some((px, d)) = map.camera.project(to_map.apply(*p)) else {
            continue;
        };
        let (u0, v0) = (px[0].floor(), px[1].floor());
        for (du, dv) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (u, v) = (u0 + du, v0 + dv);
            if u >= 0.0 && v >= 0.0 && (u as usize) < w && (v as usize) < h {
                let i = v as usize * w + u as usize;
                z[i] = z[i].min(d);
            }
        }
    }
    z.iter()
        .map(|&d| if d.is_finite() { d } else { f64::NAN })
        .collect()
}

/// The measured reference of a frame's invalid pixels from its rendered
/// neighbours: the nearest rendered depth that at least one other neighbour
/// confirms within `tol(z)`, averaged with those that confirm it (NaN: no
/// reference).
///
/// With `far` the farthest such depth instead (averaged with those that
/// confirm it): the other end of the reference's ambiguity, for
/// `benches/fill_real_score.py` (the nearest rule takes Kinect's fattened
/// foreground edges in the neighbours when they are confirmed twice).
fn reference(
    measured: &[f64],
    rendered: &[Vec<f64>],
    tol: &dyn Fn(f64) -> f64,
    far: bool,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; measured.len()];
    let mut zs = Vec::new();
    for i in 0..measured.len() {
        if measured[i].is_finite() {
            continue;
        }
        zs.clear();
        zs.extend(rendered.iter().map(|r| r[i]).filter(|z| z.is_finite()));
        zs.sort_by(f64::total_cmp);
        if far {
            zs.reverse();
        }
        for (k, &z0) in zs.iter().enumerate() {
            let agree: Vec<f64> = zs[k..]
                .iter()
                .copied()
                .filter(|z| (z - z0).abs() <= tol(z0))
                .collect();
            if agree.len() >= 2 {
                out[i] = agree.iter().sum::<f64>() / agree.len() as f64;
                break;
            }
        }
    }
    out
}

/// Errors of one method against the real reference.
#[derive(Default, Clone)]
struct RealScore {
    abs_mm: f64,
    sq_mm: f64,
    filled: usize,
    common_abs_mm: f64,
    common: usize,
}

impl RealScore {
    fn add(&mut self, filled: &[f64], measured: &[f64], refd: &[f64], lacuna: &[f64]) {
        for i in 0..filled.len() {
            if measured[i].is_finite() || !refd[i].is_finite() || !filled[i].is_finite() {
                continue;
            }
            let e = (filled[i] - refd[i]) * 1000.0;
            self.abs_mm += e.abs();
            self.sq_mm += e * e;
            self.filled += 1;
            if lacuna[i].is_finite() {
                self.common_abs_mm += e.abs();
                self.common += 1;
            }
        }
    }
}

/// The real-frame reference (issue 12, item 5): every 7-Scenes frame of
/// `FILL_REAL` (default the shared multiview folder; skipped when missing) with
/// its neighbours at +-10 and +-20 frames reprojected into it (dataset pose
/// refined by the evidence module's ICP), the reference depth of its invalid
/// pixels from them ([`reference`]), and every method's error there; frames
/// 150-174 and the held-out 175-199 reported apart.
fn real_bench() {
    let dir =
        std::path::PathBuf::from(std::env::var("FILL_REAL").unwrap_or_else(|_| {
            "/work/shared/data/real/multiview/7scenes_tsdf_fusion/frames".into()
        }));
    let Ok(entries) = std::fs::read_dir(&dir) else {
        println!(
            "\n(no real frames at {}: real-frame reference skipped)",
            dir.display()
        );
        return;
    };
    let mut frames: Vec<std::path::PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".depth.png"))
        .collect();
    frames.sort();
    let mut config = Config::default();
    config.read.sensor = Some(lacuna::io::depth::Sensor::SevenScenes);
    config.read.intrinsics = Some(
        dir.parent()
            .expect("frames folder")
            .join("camera-intrinsics.txt")
            .display()
            .to_string(),
    );
    config.read.load_intrinsics().expect("intrinsics");
    let dump = std::env::var("FILL_DUMP_REAL")
        .ok()
        .map(std::path::PathBuf::from);
    let ev = lacuna::evidence::Params::default();
    let tol = |z: f64| ev.noise_sigmas * ev.noise_quadratic * z * z + ev.relative_tolerance * z;
    let pose_of = |p: &std::path::Path| {
        let s = p.to_string_lossy().replace(".depth.png", ".pose.txt");
        lacuna::io::poses::read_matrix_file(std::path::Path::new(&s)).expect("pose")
    };
    let read = |p: &std::path::Path| {
        lacuna::io::read_views(&lacuna::io::Input::Path(p.to_path_buf()), &config.read)
            .expect("reads")
            .remove(0)
    };
    let names = METHODS;
    // [split][method]; split 0: frames 150-174, 1: held-out 175-199
    let mut scores = vec![vec![RealScore::default(); names.len()]; 2];
    let mut invalid = [0usize; 2];
    let mut referenced = [0usize; 2];
    let number = |p: &std::path::Path| -> usize {
        let n = p.file_name().unwrap().to_string_lossy();
        n.trim_start_matches("frame-")[..6]
            .parse()
            .expect("frame number")
    };
    for (i, path) in frames.iter().enumerate() {
        let split = usize::from(number(path) >= 175);
        let view = read(path);
        let map = DepthMap::from_view(&view).expect("organized");
        let measured: Vec<f64> = map.depth.clone();
        let o = process_view(view, &config).expect("detects");
        let pose_i = pose_of(path);
        let mut rendered = Vec::new();
        for j in [
            i.checked_sub(20),
            i.checked_sub(10),
            Some(i + 10),
            Some(i + 20),
        ]
        .into_iter()
        .flatten()
        .filter(|&j| j < frames.len())
        {
            let nmap = DepthMap::from_view(&read(&frames[j])).expect("organized");
            let init = pose_of(&frames[j]).inverse().compose(&pose_i);
            let refined = icp::refine(&map, &nmap, init, ev.icp_iterations, ev.icp_stride, &tol);
            rendered.push(render_into(&map, &nmap, &refined.pose.inverse()));
        }
        let refd = reference(&measured, &rendered, &tol, false);
        invalid[split] += measured.iter().filter(|z| !z.is_finite()).count();
        referenced[split] += refd.iter().filter(|z| z.is_finite()).count();
        let lacuna = {
            let f = fill::fill_view(&o, &config.fill).expect("organized");
            with_values(&measured, &f.values)
        };
        let runs = [
            lacuna.clone(),
            with_values(&measured, &every_hole(&o, &measured)),
            neighbour_fill(&measured, false),
            neighbour_fill(&measured, true),
            ip_basic(&measured),
        ];
        for (s, filled) in scores[split].iter_mut().zip(&runs) {
            s.add(filled, &measured, &refd, &lacuna);
        }
        eprintln!(
            "{}: {} invalid, {} with a reference, lacuna filled {} of them",
            path.display(),
            measured.iter().filter(|z| !z.is_finite()).count(),
            refd.iter().filter(|z| z.is_finite()).count(),
            (0..measured.len())
                .filter(|&k| refd[k].is_finite()
                    && lacuna[k].is_finite()
                    && !measured[k].is_finite())
                .count()
        );
        if let Some(d) = &dump {
            let name = path
                .file_name()
                .unwrap()
                .to_string_lossy()
                .replace(".depth.png", "");
            // labels: 1 where a reference exists (scored like artifact pixels)
            let labels = refd
                .iter()
                .map(|z| f32::from(u8::from(z.is_finite())))
                .collect();
            dump_npy(d, &name, &measured, &refd, labels, &lacuna);
            let far = reference(&measured, &rendered, &tol, true);
            dump_one(d, &format!("{name}.truth-far"), as_f32(&far));
        }
    }
    println!();
    println!(
        "{} real 7-Scenes frames; reference: neighbours +-10, +-20 frames (ICP-refined poses), nearest depth confirmed by two",
        frames.len()
    );
    for (split, label) in ["frames 150-174", "held-out frames 175-199"]
        .iter()
        .enumerate()
    {
        println!();
        println!(
            "{label}: {} invalid pixels, {} ({:.1} %) with a reference",
            invalid[split],
            referenced[split],
            100.0 * referenced[split] as f64 / invalid[split].max(1) as f64
        );
        println!();
        println!(
            "| method | MAE mm | RMSE mm | referenced pixels filled | MAE mm, lacuna's pixels |"
        );
        println!("| --- | ---: | ---: | ---: | ---: |");
        for (name, s) in names.iter().zip(&scores[split]) {
            let f = s.filled.max(1) as f64;
            println!(
                "| {name} | {:.1} | {:.1} | {:.1} % | {:.1} |",
                s.abs_mm / f,
                (s.sq_mm / f).sqrt(),
                100.0 * s.filled as f64 / referenced[split].max(1) as f64,
                s.common_abs_mm / s.common.max(1) as f64
            );
        }
    }
}
