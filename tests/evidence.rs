//! Poses and cross-view evidence on real data shipped in `data/`: the Stanford
//! bunny scans with their `.conf` (`data/bunny`) and 7-Scenes Kinect frames with
//! their per-frame poses (`data/7scenes`).

mod common;

use common::{run, run_ok, s, stderr, tempdir, write};

use std::path::{Path, PathBuf};

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use lacuna::evidence::camera::{Camera, DepthMap, median};
use lacuna::io::poses::PoseSource;
use lacuna::io::{Input, ReadParams};
use lacuna::pose::Pose;
use lacuna::view::{P3, RangeView};

fn data_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

fn read(path: &Path, params: &ReadParams) -> RangeView {
    lacuna::io::read_views(&Input::Path(path.to_path_buf()), params)
        .unwrap()
        .remove(0)
}

fn world(view: &RangeView, pose: &Pose) -> Vec<P3> {
    view.points.iter().map(|&p| pose.apply(p)).collect()
}

/// Distances from each of `a` to its nearest point of `b`.
fn nearest_distances(a: &[P3], b: &[P3]) -> Vec<f64> {
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(b).unwrap();
    let one = std::num::NonZeroUsize::new(1).unwrap();
    a.iter()
        .map(|p| {
            tree.query(p)
                .nearest_n::<SquaredEuclidean<f64>>(one)
                .execute()
                .first()
                .map_or(f64::INFINITY, |n| n.distance.sqrt())
        })
        .collect()
}

/// `(median distance of the points within 1 cm, share within 1 cm)`.
fn alignment(a: &[P3], b: &[P3]) -> (f64, f64) {
    let d = nearest_distances(a, b);
    let mut close: Vec<f64> = d.iter().copied().filter(|&x| x < 0.01).collect();
    let share = close.len() as f64 / d.len() as f64;
    (median(&mut close).unwrap_or(f64::INFINITY), share)
}

#[test]
fn stanford_conf_aligns_bun045_to_bun000_within_a_millimetre() {
    let params = ReadParams::default();
    let conf = PoseSource::load(&data_path("bunny/bun.conf")).unwrap();
    let (p0, p45) = (data_path("bunny/bun000.ply"), data_path("bunny/bun045.ply"));
    let (v0, v45) = (read(&p0, &params), read(&p45, &params));
    let (pose0, pose45) = (conf.pose_for(&p0).unwrap(), conf.pose_for(&p45).unwrap());
    let (med, share) = alignment(&world(&v45, &pose45), &world(&v0, &pose0));
    eprintln!("conf as read (conjugate quaternion): median {med:.6} m, {share:.3} within 1 cm");
    assert!(med < 1e-3, "median {med}");
    assert!(share > 0.5, "share {share}");
    // The quaternion as written (not inverted) does not align the scans.
    let as_written = Pose {
        r: pose45.inverse().r,
        t: pose45.t,
    };
    let (bad, bad_share) = alignment(&world(&v45, &as_written), &world(&v0, &pose0));
    eprintln!("quaternion as written: median {bad:.6} m, {bad_share:.3} within 1 cm");
    assert!(bad > 2.0 * med && bad_share < share, "{bad} {bad_share}");
}

#[test]
fn grid_camera_fits_the_bunny() {
    let v = read(&data_path("bunny/bun045.ply"), &ReadParams::default());
    let map = DepthMap::from_view(&v).unwrap();
    let Camera::Grid(g) = map.camera else {
        panic!("a range grid gets a grid camera")
    };
    eprintln!(
        "grid camera residual {:.4} cells, spacing {:.6}",
        g.residual, g.spacing
    );
    // A measured cell's point and depth come back through the camera.
    let i = map.points.iter().position(|p| !p[0].is_nan()).unwrap();
    let (w, d) = (map.width as usize, map.depth[i]);
    let (px, _) = map.camera.project(map.points[i]).unwrap();
    let back = map.camera.unproject(px[0], px[1], d);
    assert!(lacuna::geom::dist(back, map.points[i]) < 1e-9);
    assert!(((px[0] - (i % w) as f64).powi(2) + (px[1] - (i / w) as f64).powi(2)).sqrt() < 1.0);
    assert!(g.residual < 0.3, "{}", g.residual);
}

/// `(median |depth difference|, median depth)` of `b`'s points moved into `a`'s
/// frame and compared with `a`'s depth at the pixel they land on, where the two
/// differ by less than 5 cm (the overlap, without occlusions).
fn depth_agreement(a: &RangeView, b: &RangeView, b_to_a: &Pose) -> (f64, f64) {
    let map = DepthMap::from_view(a).unwrap();
    let (mut diffs, mut depths) = (Vec::new(), Vec::new());
    for p in b.points.iter().step_by(7) {
        let q = b_to_a.apply(*p);
        let Some((px, d)) = map.camera.project(q) else {
            continue;
        };
        let Some(i) = map.pixel_at(px) else { continue };
        let diff = (map.depth[i] - d).abs();
        if diff < 0.05 {
            diffs.push(diff);
            depths.push(d);
        }
    }
    (median(&mut diffs).unwrap(), median(&mut depths).unwrap())
}

fn seven_scenes_params() -> ReadParams {
    let mut p = ReadParams {
        sensor: Some("7scenes".parse().unwrap()),
        intrinsics: Some(common::data("7scenes/camera-intrinsics.txt")),
        ..ReadParams::default()
    };
    p.load_intrinsics().unwrap();
    p
}

#[test]
fn adjacent_7scenes_frames_agree_within_the_kinect_noise() {
    let params = seven_scenes_params();
    let dir = PoseSource::load(&data_path("7scenes")).unwrap();
    let (p150, p151) = (
        data_path("7scenes/frame-000150.depth.png"),
        data_path("7scenes/frame-000151.depth.png"),
    );
    let (a, b) = (read(&p150, &params), read(&p151, &params));
    let (pa, pb) = (dir.pose_for(&p150).unwrap(), dir.pose_for(&p151).unwrap());
    let (diff, z) = depth_agreement(&a, &b, &pa.inverse().compose(&pb));
    let sigma = 1.5e-3 * z * z;
    eprintln!("frames 150/151: median |dz| {diff:.4} m at {z:.2} m (Kinect sigma {sigma:.4} m)");
    // The difference of two readings has sigma sqrt(2) sigma, and the median of
    // its magnitude is 0.95 sigma: aligned frames are within that and quantization.
    assert!(
        diff < 1.5 * sigma,
        "median {diff} m exceeds 1.5 sigma ({sigma} m)"
    );
    // Without the poses (identity) the frames disagree by more.
    let (raw, _) = depth_agreement(&a, &b, &Pose::IDENTITY);
    eprintln!("without the poses: median |dz| {raw:.4} m");
    assert!(raw > 1.2 * diff, "{raw} vs {diff}");
}

#[test]
fn icp_refines_the_7scenes_poses_ten_frames_apart() {
    let params = seven_scenes_params();
    let dir = PoseSource::load(&data_path("7scenes")).unwrap();
    let (p150, p160) = (
        data_path("7scenes/frame-000150.depth.png"),
        data_path("7scenes/frame-000160.depth.png"),
    );
    let (a, b) = (read(&p150, &params), read(&p160, &params));
    let init = dir
        .pose_for(&p160)
        .unwrap()
        .inverse()
        .compose(&dir.pose_for(&p150).unwrap());
    let (ma, mb) = (
        DepthMap::from_view(&a).unwrap(),
        DepthMap::from_view(&b).unwrap(),
    );
    let tol = |z: f64| 3.0 * 1.5e-3 * z * z + 0.015 * z;
    let r = lacuna::evidence::icp::refine(&ma, &mb, init, 15, 4, &tol);
    let moved = r.pose.compose(&init.inverse());
    eprintln!(
        "ICP 150->160: {} pairs, median residual {:.4} -> {:.4} m, moved {:.4} m {:.3} deg",
        r.pairs,
        r.before,
        r.after,
        lacuna::geom::norm(moved.t),
        moved.angle().to_degrees()
    );
    assert!(r.kept && r.after < r.before, "{r:?}");
    assert!(r.pairs > 5000);
}

fn seven_scenes_args(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["detect", "--sensor", "7scenes", "--intrinsics"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    v.push(common::data("7scenes/camera-intrinsics.txt"));
    for f in ["frame-000150", "frame-000160", "frame-000170"] {
        v.push(common::data(&format!("7scenes/{f}.depth.png")));
    }
    v.extend(extra.iter().map(|x| x.to_string()));
    v
}

#[test]
fn evidence_calls_the_chair_slat_gaps_openings_and_writes_labels() {
    let dir = tempdir();
    let report = dir.path().join("r.jsonl");
    let labels = dir.path().join("labels.tsv");
    let poses = common::data("7scenes");
    let args = seven_scenes_args(&[
        "--poses",
        &poses,
        "--report",
        s(&report),
        "--labels-out",
        s(&labels),
        "--no-timings",
        "--jobs",
        "2",
    ]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = run_ok(&args);
    assert!(
        stderr(&out).contains("decisive verdicts"),
        "{}",
        stderr(&out)
    );
    let text = std::fs::read_to_string(&report).unwrap();
    let reports = lacuna::io::report::parse_reports(&text).unwrap();
    let frame150 = &reports[0]["views"][0]["holes"];
    let mut slats = 0;
    let mut by_evidence = 0;
    for h in frame150.as_array().unwrap() {
        let px = h["contour_pixels"].as_array().unwrap();
        let n = px.len() as f64;
        let cu = px.iter().map(|p| p[0].as_f64().unwrap()).sum::<f64>() / n;
        let cv = px.iter().map(|p| p[1].as_f64().unwrap()).sum::<f64>() / n;
        if h["class_source"] == "evidence" {
            by_evidence += 1;
            assert_eq!(h["class"], h["evidence"]["verdict"]);
        }
        // The gaps between the chair's back slats (bottom right of the frame).
        if cu > 450.0 && cv > 400.0 && h["contour_points"].as_u64().unwrap() > 150 {
            slats += 1;
            assert_eq!(h["class"], "opening", "{h}");
            assert_eq!(h["class_source"], "evidence");
            assert!(
                h["evidence"]["seen_through"].as_f64().unwrap() > 0.5,
                "{}",
                h["evidence"]
            );
            let views = h["evidence"]["views"].as_array().unwrap();
            assert!(
                views.iter().any(|v| v == "frame-000160.depth.png"),
                "{views:?}"
            );
        }
    }
    assert_eq!(slats, 2);
    assert!(by_evidence >= 5, "{by_evidence}");
    // The labels file is what calibrate reads, one line per decisive verdict.
    let tsv = std::fs::read_to_string(&labels).unwrap();
    let parsed = lacuna::calibrate::parse_labels(&tsv).unwrap();
    let decisive: usize = reports
        .iter()
        .flat_map(|r| r["views"][0]["holes"].as_array().unwrap().clone())
        .filter(|h| h["class_source"] == "evidence")
        .count();
    assert_eq!(parsed.len(), decisive);
    // Byte-identical whatever --jobs is.
    let report1 = dir.path().join("r1.jsonl");
    let args1 = seven_scenes_args(&[
        "--poses",
        &poses,
        "--report",
        s(&report1),
        "--no-timings",
        "--jobs",
        "1",
    ]);
    let args1: Vec<&str> = args1.iter().map(String::as_str).collect();
    run_ok(&args1);
    assert_eq!(std::fs::read(&report1).unwrap(), text.as_bytes());
}

#[test]
fn bad_pose_inputs_are_one_line_errors() {
    let dir = tempdir();
    let img = common::data("7scenes/frame-000150.depth.png");
    // --labels-out needs poses.
    let o = run(&["detect", &img, "--labels-out", s(&dir.path().join("l.tsv"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("needs --poses"), "{}", stderr(&o));
    // A folder without the frame's pose file.
    let o = run(&["detect", &img, "--poses", s(dir.path())]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("frame-000150.pose.txt") && e.contains(s(dir.path())),
        "{e}"
    );
    // A non-rigid matrix names its file and line.
    write(
        dir.path(),
        "frame-000150.pose.txt",
        "1 0 0 0\n0 2 0 0\n0 0 1 0\n0 0 0 1\n",
    );
    let o = run(&["detect", &img, "--poses", s(dir.path())]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        e.contains("frame-000150.pose.txt: line 4") && e.contains("orthonormal"),
        "{e}"
    );
    // A malformed .conf line.
    let conf = write(
        dir.path(),
        "b.conf",
        "camera 0 0 0 0 0 0 1\nbmesh frame-000150.depth.png 0 0 0 0 0 1\n",
    );
    let o = run(&["detect", &img, "--poses", s(&conf)]);
    let e = stderr(&o);
    assert!(
        e.contains("b.conf: line 2") && e.contains("7 numbers"),
        "{e}"
    );
    // No output file was written.
    assert!(!dir.path().join("l.tsv").exists());
}

/// The eval JSON's evidence agreement of the first format.
fn evidence_of(eval_json: &Path) -> serde_json::Value {
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(eval_json).unwrap()).unwrap();
    e["formats"][0]["evidence"].clone()
}

#[test]
fn synth_views_verdicts_agree_with_the_simulators_truth() {
    let dir = tempdir();
    let out = dir.path().join("synth");
    run_ok(&[
        "synth",
        "--out",
        s(&out),
        "--views",
        "4",
        "--count",
        "1",
        "--seed",
        "21",
        "--width",
        "128",
        "--height",
        "96",
    ]);
    let scene = out.join("scene-00021");
    let mut frames = Vec::new();
    for k in 0..4 {
        let f = scene.join(format!("frame-{k:06}.exr"));
        assert!(f.is_file(), "{f:?}");
        for suffix in ["pose.txt", "labels.json", "labels.pgm", "ply"] {
            assert!(scene.join(format!("frame-{k:06}.{suffix}")).is_file());
        }
        frames.push(f);
    }
    // The cameras stand apart (the poses are read back as written).
    let poses = PoseSource::load(&scene).unwrap();
    let (p0, p2) = (
        poses.pose_for(&frames[0]).unwrap(),
        poses.pose_for(&frames[2]).unwrap(),
    );
    let gap = p0.inverse().compose(&p2).t;
    assert!((gap[0].hypot(gap[1]) - 0.3).abs() < 0.01, "{gap:?}");
    let report = dir.path().join("r.jsonl");
    let mut args = vec!["detect"];
    args.extend(frames.iter().map(|f| s(f)));
    args.extend(["--poses", s(&scene), "--report", s(&report), "--no-timings"]);
    run_ok(&args);
    let eval = dir.path().join("e.json");
    let o = run_ok(&[
        "eval",
        "--data",
        s(&scene),
        "--reports",
        s(&report),
        "--json",
        s(&eval),
    ]);
    assert!(
        common::stdout(&o).contains("evidence: "),
        "{}",
        common::stdout(&o)
    );
    let e = evidence_of(&eval);
    let n = |k: &str, i: usize| e[k][i].as_u64().unwrap();
    // Both verdicts occur, and they agree with the simulator's truth.
    assert!(n("artifacts", 0) >= 1 && n("openings", 1) >= 1, "{e}");
    assert!(e["agreement"].as_f64().unwrap() >= 0.98, "{e}");
    let decisive = e["decisive"].as_f64().unwrap();
    let share = e["decisive_share"].as_f64().unwrap();
    assert!((share - decisive / e["holes"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn synth_views_refuses_bad_rigs() {
    let dir = tempdir();
    let out = dir.path().join("o");
    let o = run(&["synth", "--out", s(&out), "--views", "0"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("0 views is outside 1..1000"),
        "{}",
        stderr(&o)
    );
    let o = run(&["synth", "--out", s(&out), "--view-spread", "0.2"]);
    assert!(!o.status.success(), "--view-spread needs --views");
    let o = run(&[
        "synth",
        "--out",
        s(&out),
        "--views",
        "2",
        "--sampling",
        "poisson",
    ]);
    assert!(stderr(&o).contains("does not combine"), "{}", stderr(&o));
}

#[test]
fn eval_labels_scores_reports_against_the_evidence_labels() {
    let dir = tempdir();
    let poses = common::data("7scenes");
    let (with, without) = (
        dir.path().join("with.jsonl"),
        dir.path().join("without.jsonl"),
    );
    let labels = dir.path().join("labels.tsv");
    for (report, extra) in [
        (&with, vec!["--poses", &poses, "--labels-out", s(&labels)]),
        (&without, vec![]),
    ] {
        let mut a = vec!["--report", s(report), "--no-timings"];
        a.extend(extra);
        let args = seven_scenes_args(&a);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        run_ok(&args);
    }
    let tsv = std::fs::read_to_string(&labels).unwrap();
    let parsed = lacuna::calibrate::parse_labels(&tsv).unwrap();
    let artifacts = parsed.iter().filter(|l| l.artifact).count() as f64;
    // The single-view calls scored against the labels.
    let eval = dir.path().join("e.json");
    let o = run_ok(&[
        "eval",
        "--labels",
        s(&labels),
        "--reports",
        s(&without),
        "--json",
        s(&eval),
    ]);
    let table = common::stdout(&o);
    assert!(
        table.contains(&format!("labels: {n} lines, {n} found", n = parsed.len())),
        "{table}"
    );
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&eval).unwrap()).unwrap();
    let f = &e["formats"][0];
    assert_eq!(f["format"], "png");
    assert_eq!(f["scored"]["artifact"].as_f64().unwrap(), artifacts);
    assert_eq!(
        f["scored"]["opening"].as_f64().unwrap(),
        parsed.len() as f64 - artifacts
    );
    let auc = f["score"]["auc"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&auc));
    assert!(f["evidence"].is_null(), "no --poses, no verdicts");
    // The evidence's own verdicts agree with the labels they wrote.
    let o = run_ok(&[
        "eval",
        "--labels",
        s(&labels),
        "--reports",
        s(&with),
        "--json",
        s(&eval),
    ]);
    assert!(common::stdout(&o).contains("evidence: "));
    let ev = evidence_of(&eval);
    assert_eq!(ev["decisive"].as_u64().unwrap() as usize, parsed.len());
    assert_eq!(ev["agreement"].as_f64().unwrap(), 1.0);
    // A bad labels file is a one-line error naming it.
    let bad = write(
        dir.path(),
        "bad.tsv",
        "input\tview\thole\tlabel\nx.png\t\t1\tmaybe\n",
    );
    let o = run(&["eval", "--labels", s(&bad), "--reports", s(&without)]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("bad.tsv") && err.contains("maybe"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
