//! Frame-rate benchmark on depth frames: the 50 real 7-Scenes Kinect frames and a
//! synthetic batch with many holes, each run as one batch (`lacuna::pipeline::run`,
//! report only, timings on) in a fresh child process.
//!
//! For each source and each `--jobs` value it prints frames per second (wall
//! clock of the whole batch, median of the runs), the median per-frame CPU time of
//! every stage (the report's `timings`: each stage's own thread CPU time), holes
//! and contour points per frame, and the characterization CPU time per contour
//! point. The row "1, one core" runs `--jobs 1` pinned to one core (`taskset`).
//! With `--fill` every frame's repaired depth image is written too (`lacuna
//! detect --fill DIR`: artifact holes filled, no evidence), so frames/s covers
//! PNG read to report and repaired image; the stage columns do not include the
//! fill, which runs on the collector thread.
//!
//! ```text
//! cargo bench --bench frames                          # 3 runs, jobs 1 and 2, 60 synth frames
//! cargo bench --bench frames -- --runs 5 --synth 60 --jobs 1,2
//! cargo bench --bench frames -- --fill                # also write the repaired depth images
//! cargo bench --bench frames -- --keep /tmp/frames    # only write the synthetic frames (for profiling)
//! ```
//!
//! The real frames are read from `$LACUNA_SHARED/data/real/multiview/
//! 7scenes_tsdf_fusion/frames` (default `LACUNA_SHARED=../shared`, the shared folder
//! beside the repository) as the 16-bit PNG depth images they are (millimetres,
//! 0 = no reading), with the 7-Scenes intrinsics (fx = fy = 585, cx = 320,
//! cy = 240) as reader parameters and the `7scenes` sensor preset (`--sensor
//! 7scenes`: 65535 invalid, the projector baseline of the shadow cues), as a user
//! of these frames runs them.
//!
//! The synthetic frames (seeds 0-) are 640 x 480 views of a wall behind six spheres
//! seen by a structured-light sensor (a shadow beside every sphere) with eight
//! dark ragged patches (dropouts) on the wall: about 14-20 holes per frame, many of
//! them with islands or long ragged contours.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use lacuna::config::Config;
use lacuna::synth::fixtures::Rng;
use lacuna::synth::raycast::{Frame, Shape};
use lacuna::synth::scene::{Object, Patch, PatchKind, Scene, Sensor, wall};

/// The 7-Scenes intrinsics (`camera-intrinsics.txt`).
const SEVEN_SCENES: [f64; 4] = [585.0, 585.0, 320.0, 240.0];

fn shared() -> PathBuf {
    PathBuf::from(std::env::var("LACUNA_SHARED").unwrap_or_else(|_| "../shared".into()))
}

/// The reader parameters of a source.
fn config(real: bool) -> Config {
    let mut c = Config::default();
    if real {
        let [fx, fy, cx, cy] = SEVEN_SCENES;
        (c.read.fx, c.read.fy, c.read.cx, c.read.cy) = (Some(fx), Some(fy), Some(cx), Some(cy));
        c.read.sensor = Some(lacuna::io::depth::Sensor::SevenScenes);
    }
    c
}

/// The folder of the real frames.
fn real_frames() -> PathBuf {
    shared().join("data/real/multiview/7scenes_tsdf_fusion/frames")
}

/// The frames of a batch: the real frames' 16-bit PNG depth images, or the
/// synthetic frames' EXR files, sorted.
fn inputs(dir: &Path, real: bool) -> Vec<PathBuf> {
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e} (set LACUNA_SHARED)", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            let name = p.to_string_lossy();
            if real {
                name.ends_with(".depth.png")
            } else {
                name.ends_with(".exr")
            }
        })
        .collect();
    inputs.sort();
    inputs
}

/// The synthetic many-hole scene of `seed`.
pub fn many_hole_scene(seed: u64) -> Scene {
    let mut rng = Rng::new(seed ^ 0x00F4_A3E5);
    let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    let sensor = Sensor {
        width: 640,
        height: 480,
        hfov: 60.0,
        projector: Some([0.075, 0.0, 0.0]),
        max_range: 8.0,
        grazing_deg: 80.0,
        specular_deg: 25.0,
        noise: 0.0012,
        quantization: 0.0008,
    };
    let z_wall = r(3.2, 4.2);
    let mut back = wall(z_wall, r(-0.2, 0.2));
    let mut objects = Vec::new();
    let tan_h = (sensor.hfov.to_radians() / 2.0).tan();
    let aspect = sensor.height as f64 / sensor.width as f64;
    for i in 0..6 {
        let z = r(1.4, 2.6);
        let (col, row) = ((i % 3) as f64, (i / 3) as f64);
        let x = (-0.6 + 0.6 * col + r(-0.1, 0.1)) * z * tan_h;
        let y = (-0.45 + 0.9 * row + r(-0.1, 0.1)) * z * tan_h * aspect;
        objects.push(Object::new(
            "sphere",
            Shape::Sphere {
                radius: r(0.1, 0.22),
            },
            Frame::new([x, y, z], 0.0, 0.0, 0.0),
        ));
    }
    for _ in 0..8 {
        let (fu, fv) = (r(-0.85, 0.85), r(-0.8, 0.8));
        let center = [fu * z_wall * tan_h, fv * z_wall * tan_h * aspect, z_wall];
        let harmonics = (0..5).map(|_| (r(0.03, 0.12), r(0.0, 6.3))).collect();
        back.patches.push(Patch {
            kind: PatchKind::Dark,
            center,
            radius: r(0.05, 0.16),
            harmonics,
            lobes: Vec::new(),
        });
    }
    objects.insert(0, back);
    Scene {
        seed,
        sensor,
        objects,
    }
}

/// Writes `count` synthetic frames as EXR into `dir`.
fn prepare_synth(dir: &Path, count: usize) {
    for seed in 0..count as u64 {
        let scene = many_hole_scene(seed);
        let name = format!("many-{seed:03}");
        let files = lacuna::synth::scene_files(&scene, &name).expect("render the frame");
        std::fs::write(dir.join(format!("{name}.exr")), &files.exr).expect("write the frame");
    }
}

/// One batch over the frames in `dir`, report to `report` (and the repaired
/// depth images into a temporary folder with `fill`): prints wall seconds.
fn child(dir: &Path, real: bool, jobs: usize, report: &Path, fill: bool) {
    let out = tempfile::tempdir().expect("temp dir");
    let seconds = common::timed_batch(
        inputs(dir, real),
        None,
        fill.then(|| lacuna::pipeline::PlyOutput::Dir(out.path().to_path_buf())),
        report.to_path_buf(),
        config(real),
        jobs,
    );
    println!("{seconds}");
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Per-frame figures of one report: CPU seconds per stage, holes, contour points.
#[derive(Default)]
struct FrameStats {
    stages: Vec<[f64; 4]>,
    holes: Vec<f64>,
    contour_points: Vec<f64>,
}

fn frame_stats(report: &Path) -> FrameStats {
    let text = std::fs::read_to_string(report).expect("report");
    let mut s = FrameStats::default();
    for r in lacuna::io::report::parse_reports(&text).expect("report JSON") {
        for v in r["views"].as_array().into_iter().flatten() {
            let t = |k: &str| v["timings"][k].as_f64().unwrap_or(f64::NAN);
            s.stages
                .push([t("read"), t("triangulate"), t("detect"), t("characterize")]);
            let holes = v["holes"].as_array().map_or(&[][..], |h| h.as_slice());
            s.holes.push(holes.len() as f64);
            let points: f64 = holes
                .iter()
                .filter_map(|h| h["contour_points"].as_f64())
                .sum();
            s.contour_points.push(points);
        }
    }
    s
}

fn run_child(exe: &Path, pin: bool, args: &[&str]) -> String {
    let mut cmd = if pin {
        let mut c = Command::new("taskset");
        c.args(["-c", "0"]).arg(exe);
        c
    } else {
        Command::new(exe)
    };
    let out = cmd.args(args).output().expect("run the child");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        child(
            Path::new(&args[i + 1]),
            args[i + 2] == "real",
            args[i + 3].parse().unwrap_or(1),
            Path::new(&args[i + 4]),
            args.get(i + 5).is_some_and(|a| a == "fill"),
        );
        return;
    }
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let runs: usize = opt("--runs").and_then(|s| s.parse().ok()).unwrap_or(3);
    let synth: usize = opt("--synth").and_then(|s| s.parse().ok()).unwrap_or(60);
    let jobs: Vec<usize> = opt("--jobs")
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 2]);
    let pinned = !args.iter().any(|a| a == "--no-pin");
    let fill = args.iter().any(|a| a == "--fill");
    let tmp = tempfile::tempdir().expect("temp dir");
    let keep = opt("--keep").map(PathBuf::from);
    let root = keep.clone().unwrap_or_else(|| tmp.path().to_path_buf());
    let (real_dir, synth_dir) = (real_frames(), root.join("synth"));
    std::fs::create_dir_all(&synth_dir).expect("synth dir");
    let real_count = inputs(&real_dir, true).len();
    prepare_synth(&synth_dir, synth);
    if keep.is_some() {
        println!("wrote {synth} synthetic frames under {}", root.display());
        return;
    }
    let exe = std::env::current_exe().expect("own path");
    println!(
        "# frames: medians of {runs} runs (wall: the whole batch{}; stages: CPU ms per frame)",
        if fill {
            ", repaired images written"
        } else {
            ""
        }
    );
    println!(
        "| frames | jobs | frames/s | wall ms / frame | read | triangulate | detect | characterize | CPU ms / frame | holes / frame | contour points / frame | characterize us / contour point |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut variants: Vec<(usize, bool)> = jobs.iter().map(|&j| (j, false)).collect();
    if pinned {
        variants.insert(0, (1, true));
    }
    for (label, dir, real, count) in [
        ("7-Scenes (real)", &real_dir, true, real_count),
        ("synth many holes", &synth_dir, false, synth),
    ] {
        if count == 0 {
            continue;
        }
        for &(j, pin) in &variants {
            let report = tmp.path().join(format!("r-{j}-{pin}.jsonl"));
            let mut walls = Vec::new();
            let mut stats = FrameStats::default();
            for _ in 0..runs {
                let line = run_child(
                    &exe,
                    pin,
                    &[
                        "--child",
                        dir.to_str().unwrap_or_default(),
                        if real { "real" } else { "synth" },
                        &j.to_string(),
                        report.to_str().unwrap_or_default(),
                        if fill { "fill" } else { "no-fill" },
                    ],
                );
                walls.push(line.trim().parse().unwrap_or(f64::NAN));
                let s = frame_stats(&report);
                stats.stages.extend(s.stages);
                stats.holes = s.holes;
                stats.contour_points = s.contour_points;
            }
            let wall = median(walls);
            let stage = |k: usize| median(stats.stages.iter().map(|s| s[k]).collect()) * 1e3;
            let cpu = median(stats.stages.iter().map(|s| s.iter().sum()).collect()) * 1e3;
            let total_points: f64 = stats.contour_points.iter().sum();
            let total_char: f64 = stats.stages.iter().map(|s| s[3]).sum::<f64>() / runs as f64;
            let jobs_label = if pin {
                format!("{j}, one core")
            } else {
                j.to_string()
            };
            println!(
                "| {label} | {jobs_label} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.1} |",
                count as f64 / wall,
                wall * 1e3 / count as f64,
                stage(0),
                stage(1),
                stage(2),
                stage(3),
                cpu,
                median(stats.holes.clone()),
                median(stats.contour_points.clone()),
                total_char / total_points * 1e6,
            );
        }
    }
}
