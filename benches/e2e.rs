//! End-to-end benchmark on generated views of 300k, 1M and 4M points, as an EXR
//! depth map and as a scattered-point PLY of the same scene.
//!
//! For each view it runs, in a fresh child process each time (so that peak RSS is
//! the run's own):
//! * the **floor** of this design: read the file into a `RangeView` and spade
//!   `bulk_load` its projected points, nothing else;
//! * the **full** pipeline (`lacuna::pipeline::run`: read, triangulate, detect,
//!   characterize, classify, write the annotated PLY and the report).
//!
//! and prints medians of the runs: per-stage seconds, throughput, peak RSS, and the
//! ratios full / floor for time and memory.
//!
//! ```text
//! cargo bench --bench e2e                      # 5 runs, all sizes
//! cargo bench --bench e2e -- --runs 3 --sizes 300000,1000000 --jobs 2
//! cargo bench --bench e2e -- --sizes 1000000 --write /tmp/views   # only write the views
//! cargo bench --bench e2e -- --frames 60 --runs 5 --sizes none    # batch of 640x480 frames
//! ```
//!
//! `--frames N` adds the batch throughput of N different 640 x 480 depth frames
//! (`lacuna synth` scenes: objects before walls, projector shadows, dropouts), run
//! as one batch with `--jobs` workers, with the report only and with annotated PLY
//! files too, for each mesher: frames per second, medians of the runs.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use lacuna::config::Config;
use lacuna::io::atomic::Target;
use lacuna::io::{Input, ReadParams, read_views};
use lacuna::pipeline::{Job, PlyOutput, run};
use lacuna::synth::fixtures::Rng;
use lacuna::view::Intrinsics;
use spade::{DelaunayTriangulation, Point2, Triangulation};

/// The scene: a far wall at 4 m, a near box at 2 m covering the middle, and round
/// dropouts (invalid depth) scattered over both, so that the view has occlusion
/// holes, dropout holes and a border.
fn depth(width: u32, height: u32, u: u32, v: u32) -> f32 {
    let (fu, fv) = (u as f64 / width as f64, v as f64 / height as f64);
    for i in 0..8 {
        for j in 0..6 {
            let (cu, cv) = ((i as f64 + 0.5) / 8.0, (j as f64 + 0.5) / 6.0);
            let r = 0.01 + 0.004 * ((i * 7 + j * 3) % 5) as f64;
            if (fu - cu).hypot((fv - cv) * height as f64 / width as f64) < r {
                return 0.0;
            }
        }
    }
    if (0.35..0.65).contains(&fu) && (0.3..0.7).contains(&fv) {
        2.0
    } else {
        4.0
    }
}

fn write_exr(path: &Path, width: u32, height: u32) {
    use exr::prelude::*;
    let mut z = Vec::with_capacity((width * height) as usize);
    for v in 0..height {
        for u in 0..width {
            z.push(depth(width, height, u, v));
        }
    }
    let ch = AnyChannel::new("Z", FlatSamples::F32(z));
    let image = Image::from_channels(
        (width as usize, height as usize),
        AnyChannels::sort(smallvec::smallvec![ch]),
    );
    image.write().to_file(path).expect("write the EXR");
}

fn write_ply(path: &Path, width: u32, height: u32) {
    let k = Intrinsics::from_hfov(width, height, 60.0);
    let mut rng = Rng::new(11);
    let mut body = Vec::new();
    let mut n = 0usize;
    for v in 0..height {
        for u in 0..width {
            let z = depth(width, height, u, v) as f64;
            if z <= 0.0 {
                continue;
            }
            // The sample position is jittered inside its pixel.
            let (su, sv) = (
                u as f64 + rng.next_f64() - 0.5,
                v as f64 + rng.next_f64() - 0.5,
            );
            for c in k.unproject_planar(su, sv, z) {
                body.extend_from_slice(&(c as f32).to_le_bytes());
            }
            n += 1;
        }
    }
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    )
    .into_bytes();
    out.extend_from_slice(&body);
    std::fs::write(path, out).expect("write the PLY");
}

/// Peak resident set size of this process, bytes (Linux `VmHWM`).
fn peak_rss() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// One measured run, printed by the child as one line:
/// `read triangulate detect characterize write total peak_rss points`.
fn child(mode: &str, file: &Path, jobs: usize) {
    let input = Input::Path(file.to_path_buf());
    let t0 = Instant::now();
    if mode == "floor" {
        let views = read_views(&input, &ReadParams::default()).expect("read");
        let read = t0.elapsed().as_secs_f64();
        let view = &views[0];
        let projection = view.kind.default_projection();
        let projected = lacuna::mesh::projection::project(view, projection).expect("project");
        let vertices: Vec<Point2<f64>> = projected
            .positions
            .iter()
            .flatten()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let t1 = Instant::now();
        let dt = DelaunayTriangulation::<Point2<f64>>::bulk_load(vertices).expect("bulk_load");
        let tri = t1.elapsed().as_secs_f64();
        let total = t0.elapsed().as_secs_f64();
        println!(
            "{read} {tri} 0 0 0 {total} {} {}",
            peak_rss(),
            dt.num_vertices()
        );
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let job = Job {
        inputs: vec![input],
        ply: Some(PlyOutput::File(dir.path().join("out.ply"))),
        png: None,
        fill: None,
        report: Some(Target::Path(dir.path().join("r.json"))),
        config: Config::default(),
        jobs,
        ascii: false,
        scalar_prefix: false,
        explain: false,
        evidence: None,
        timings: true,
    };
    run(&job, &mut |_| {}).expect("run");
    let total = t0.elapsed().as_secs_f64();
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).expect("report"))
            .expect("json");
    let v = &report["views"][0];
    let t = |k: &str| v["timings"][k].as_f64().unwrap_or(0.0);
    let (read, tri, det, ch) = (t("read"), t("triangulate"), t("detect"), t("characterize"));
    // What is not read, triangulate, detect or (wall-clock share of) characterize:
    // characterization runs on `jobs` workers, so its summed seconds overstate wall time.
    let write = (total - read - tri - det - ch / jobs as f64).max(0.0);
    println!(
        "{read} {tri} {det} {ch} {write} {total} {} {}",
        peak_rss(),
        v["points"]
    );
}

/// One batch run over the frames in `dir`: prints the wall seconds.
fn child_frames(dir: &Path, mesher: &str, ply: bool, jobs: usize) {
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("frames")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "exr"))
        .collect();
    inputs.sort();
    let out = tempfile::tempdir().expect("temp dir");
    let mut config = Config::default();
    config.detect.triangulate.mesher =
        Some(lacuna::choice::parse("mesher", mesher).expect("mesher"));
    let ply = ply.then(|| PlyOutput::Dir(out.path().to_path_buf()));
    let seconds = common::timed_batch(inputs, ply, None, out.path().join("r.jsonl"), config, jobs);
    println!("{seconds}");
}

/// The `--frames` table.
fn frames(exe: &Path, count: usize, runs: usize, jobs: usize) {
    let dir = tempfile::tempdir().expect("temp dir");
    for seed in 0..count as u64 {
        let scene = lacuna::synth::scene::random_scene(20_000 + seed, 640, 480);
        let files = lacuna::synth::scene_files(&scene, &lacuna::synth::scene_name(seed))
            .expect("render the frame");
        std::fs::write(dir.path().join(format!("{}.exr", files.name)), &files.exr)
            .expect("write the frame");
    }
    println!();
    println!(
        "# {count} frames of 640x480 (synth seeds 20000-), one batch, {jobs} jobs: medians of {runs} runs"
    );
    println!("| mesher | outputs | wall s | frames/s |");
    println!("|---|---|---|---|");
    for mesher in ["grid", "delaunay"] {
        for ply in [false, true] {
            let secs: Vec<f64> = (0..runs)
                .map(|_| {
                    let args = [
                        "--child-frames",
                        dir.path().to_str().unwrap_or_default(),
                        mesher,
                        if ply { "ply" } else { "report" },
                        &jobs.to_string(),
                    ];
                    run_child(exe, &args).trim().parse().unwrap_or(f64::NAN)
                })
                .collect();
            let m = median(secs);
            let outputs = if ply {
                "report + annotated PLY"
            } else {
                "report"
            };
            println!(
                "| {mesher} | {outputs} | {m:.2} | {:.1} |",
                count as f64 / m
            );
        }
    }
}

fn size_table_header(runs: usize, jobs: usize) {
    println!("# lacuna end-to-end: medians of {runs} runs, {jobs} jobs; seconds, points/s, MiB");
    println!(
        "| view | points | read | triangulate | detect | characterize (sum) | write | total | floor (read + bulk_load) | total / floor | Mpoints/s | peak RSS | floor RSS | RSS / floor |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
}

/// Runs this bench binary as a child with `args`; returns its standard output.
fn run_child(exe: &Path, args: &[&str]) -> String {
    let out = Command::new(exe)
        .args(args)
        .output()
        .expect("run the child");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn measure(exe: &Path, mode: &str, file: &Path, runs: usize, jobs: usize) -> Vec<f64> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for _ in 0..runs {
        let args = [
            "--child",
            mode,
            file.to_str().unwrap_or_default(),
            &jobs.to_string(),
        ];
        let line = run_child(exe, &args);
        rows.push(
            line.split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect(),
        );
    }
    (0..8)
        .map(|k| {
            median(
                rows.iter()
                    .map(|r| r.get(k).copied().unwrap_or(0.0))
                    .collect(),
            )
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        child(
            &args[i + 1],
            Path::new(&args[i + 2]),
            args[i + 3].parse().unwrap_or(1),
        );
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--child-frames") {
        child_frames(
            Path::new(&args[i + 1]),
            &args[i + 2],
            args[i + 3] == "ply",
            args[i + 4].parse().unwrap_or(1),
        );
        return;
    }
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let runs: usize = opt("--runs").and_then(|s| s.parse().ok()).unwrap_or(5);
    let jobs: usize = opt("--jobs")
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // `--sizes none` skips the size table.
    let sizes: Vec<u64> = opt("--sizes")
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![300_000, 1_000_000, 4_000_000]);
    let frame_count: usize = opt("--frames").and_then(|s| s.parse().ok()).unwrap_or(0);
    // `--write DIR`: only write the generated views (for profiling), then stop.
    let keep = opt("--write").map(PathBuf::from);
    let exe = std::env::current_exe().expect("own path");
    let dir = tempfile::tempdir().expect("temp dir");
    if !sizes.is_empty() {
        size_table_header(runs, jobs);
    }

    for &n in &sizes {
        // 4:3 frames of about n pixels.
        let width = ((n as f64 * 4.0 / 3.0).sqrt()).round() as u32;
        let height = (n as f64 / width as f64).round() as u32;
        let files: [(&str, PathBuf); 2] = [
            ("exr", dir.path().join(format!("v{n}.exr"))),
            ("ply", dir.path().join(format!("v{n}.ply"))),
        ];
        write_exr(&files[0].1, width, height);
        write_ply(&files[1].1, width, height);
        if let Some(k) = &keep {
            for (_, f) in &files {
                let name = f.file_name().unwrap_or_default();
                std::fs::copy(f, k.join(name)).expect("copy the view");
            }
            continue;
        }
        for (kind, file) in &files {
            let full = measure(&exe, "full", file, runs, jobs);
            let floor = measure(&exe, "floor", file, runs, jobs);
            let mib = |b: f64| b / (1024.0 * 1024.0);
            println!(
                "| {kind} {width}x{height} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2} | {:.0} | {:.0} | {:.2} |",
                full[7],
                full[0],
                full[1],
                full[2],
                full[3],
                full[4],
                full[5],
                floor[5],
                full[5] / floor[5],
                full[7] / full[5] / 1e6,
                mib(full[6]),
                mib(floor[6]),
                full[6] / floor[6]
            );
        }
    }
    if frame_count > 0 {
        frames(&exe, frame_count, runs, jobs);
    }
}
