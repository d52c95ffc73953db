//! The classifier (issue #5): physical cues on constructed scenes, the model file,
//! the shipped model on the data samples, and a training run of the real binary.

use lacuna::config::Config;
use lacuna::io::{Input, ReadParams, read_views};
use lacuna::model::{FEATURE_NAMES, Model};
use lacuna::stages::process_view;
use lacuna::synth::fixtures::TwoPlanes;
use lacuna::synth::raycast::{Cutout, Frame, Shape};
use lacuna::synth::scene::{Object, Scene, Sensor, wall};
use lacuna::synth::scene_files;
use lacuna::view::{InputKind, Intrinsics, RangeView, ViewBuilder};
use serde_json::Value;

mod common;
use common::{data, run};

/// A plate at depth 2 seen frontally with a round hole of `radius` pixels, and a
/// wall at depth 4 behind it seen through the hole (an opening).
fn plate_with_hole_and_wall(radius: f64) -> RangeView {
    let (w, h) = (80u32, 60u32);
    let k = Intrinsics::from_hfov(w, h, 60.0);
    let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], w, h);
    b.intrinsics(k);
    for v in 0..h {
        for u in 0..w {
            let (uf, vf) = (f64::from(u), f64::from(v));
            let inside = (uf - 40.0).hypot(vf - 30.0) < radius;
            let z = if inside { 4.0 } else { 2.0 };
            b.push_pixel(k.unproject_planar(uf, vf, z), u, v);
        }
    }
    b.finish().unwrap()
}

#[test]
fn depth_relation_takes_opposite_signs_for_an_opening_and_an_occlusion() {
    let config = Config::default();
    let opening = process_view(plate_with_hole_and_wall(12.0), &config).unwrap();
    assert_eq!(opening.holes.len(), 1);
    let c = &opening.holes[0].features;
    let v = |name: &str| c.get(name).unwrap();
    assert!(v("median_range_diff") > 0.5, "{c:?}");
    assert!(v("farther_share") > 0.9, "{c:?}");
    assert!(v("island_range_diff") > 0.5, "{c:?}");
    assert!(v("compactness") > 0.85, "{c:?}");

    // A box in front of a wall: the rim is on the wall, the box across is nearer.
    let shadow = process_view(TwoPlanes::default().view(true), &config).unwrap();
    assert_eq!(shadow.holes.len(), 1);
    let c = &shadow.holes[0].features;
    let v = |name: &str| c.get(name).unwrap();
    assert!(v("median_range_diff") < -0.3, "{c:?}");
    assert!(v("nearer_share") > 0.9, "{c:?}");
    assert!(v("island_range_diff") < -0.3, "{c:?}");
}

/// The view a virtual range scan of `scene` gives (its EXR, read back).
fn scanned(scene: &Scene) -> RangeView {
    let files = scene_files(scene, "scene").unwrap();
    let dir = common::tempdir();
    let exr = common::write(dir.path(), "scene.exr", &files.exr);
    let mut views = read_views(&Input::Path(exr), &ReadParams::default()).unwrap();
    views.remove(0)
}

#[test]
fn scanned_scenes_separate_by_depth_relation() {
    // `lacuna synth`'s scanner (projector beside the camera, noise, quantization):
    // a box before a wall casts a shadow whose rim is on the wall (the box across
    // it is nearer); a plate with a round opening shows the wall behind it.
    let sensor = Sensor {
        width: 128,
        height: 96,
        projector: Some([0.08, 0.0, 0.0]),
        ..Sensor::default()
    };
    let boxed = Object::new(
        "box",
        Shape::Cuboid {
            half: [0.3, 0.3, 0.1],
        },
        Frame::new([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
    );
    let plate = Object::new(
        "plate",
        Shape::Plate {
            half: [1.5, 1.2],
            cutouts: vec![Cutout::Circle {
                c: [0.0, 0.0],
                r: 0.25,
            }],
        },
        Frame::new([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
    );
    let mut signs = Vec::new();
    for objects in [vec![wall(4.0, 0.0), boxed], vec![wall(4.0, 0.0), plate]] {
        let scene = Scene {
            seed: 0,
            sensor: sensor.clone(),
            objects,
        };
        let out = process_view(scanned(&scene), &Config::default()).unwrap();
        assert_eq!(out.holes.len(), 1);
        let d = out.holes[0].features.get("median_range_diff").unwrap();
        signs.push(d.signum());
    }
    assert_eq!(signs, [-1.0, 1.0]);
}

#[test]
fn model_file_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let m = Model::builtin().unwrap();
    let p = dir.path().join("m.json");
    std::fs::write(&p, m.to_json()).unwrap();
    assert_eq!(&Model::from_file(&p).unwrap(), m);
    std::fs::write(&p, "{\"format\": \"lacuna-logistic-1\"}").unwrap();
    assert!(Model::from_file(&p).is_err());
}

fn check_holes(report: &Value, paper: bool) -> usize {
    let mut n = 0;
    for view in report["views"].as_array().unwrap() {
        for h in view["holes"].as_array().unwrap() {
            let features = h["features"].as_object().unwrap();
            assert_eq!(features.len(), FEATURE_NAMES.len());
            if h["contour_points"].as_u64().unwrap() < 12 || !h["reason"].is_null() {
                continue;
            }
            n += 1;
            assert!(matches!(h["class"].as_str(), Some("artifact" | "opening")));
            let score = h["score"].as_f64().unwrap();
            let explanation = h["explanation"].as_array().unwrap();
            if paper {
                assert_eq!(h["score"], h["irregularity"]);
                assert!(explanation.is_empty());
            } else {
                assert!((0.0..=1.0).contains(&score), "{score}");
                assert!(!explanation.is_empty() && explanation.len() <= 5);
                let c: Vec<f64> = explanation
                    .iter()
                    .map(|e| e["contribution"].as_f64().unwrap().abs())
                    .collect();
                assert!(c.windows(2).all(|w| w[0] >= w[1]), "{c:?}");
            }
        }
    }
    n
}

#[test]
fn default_model_classifies_the_data_samples() {
    let mut holes = 0;
    for f in ["dragonStandRight_48.ply", "autzen_trim.laz"] {
        let o = run(&["detect", &data(f), "--report", "-", "--explain"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["params"]["classify"]["profile"], "model");
        holes += check_holes(&v, false);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("  hole 0: "), "{err}");
    }
    assert!(holes >= 3, "{holes}");
    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        "--report",
        "-",
        "--profile",
        "paper",
    ]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["params"]["classify"]["profile"], "paper");
    assert!(check_holes(&v, true) > 0);
}

#[test]
fn train_on_a_few_synth_scenes_writes_a_model_that_detect_uses() {
    // benches/cls_train.sh in miniature: synth, detect --report, eval --labels-out,
    // train; then detect with the trained model.
    let dir = tempfile::tempdir().unwrap();
    let p = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    let scenes = p("scenes");
    let o = run(&[
        "synth", "--out", &scenes, "--seed", "1", "--count", "4", "--width", "128", "--height",
        "96",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reports = p("reports");
    std::fs::create_dir(&reports).unwrap();
    let mut args = vec!["detect".to_string()];
    for seed in 1..5 {
        args.push(format!("{scenes}/scene-{seed:05}.exr"));
    }
    args.extend(["--report".into(), format!("{reports}/exr.jsonl")]);
    let o = run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let labels = format!("{reports}/labels.tsv");
    let o = run(&[
        "eval",
        "--data",
        &scenes,
        "--reports",
        &reports,
        "--labels-out",
        &labels,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the model profile's threshold in force is the model's
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("0.5000 (report"), "{table}");

    let train = |out: &str, extra: &[&str]| {
        let mut args = vec!["train", "--data", &reports];
        args.extend(extra);
        args.extend([
            "--features",
            "nearer_share,farther_share,angular_area",
            "-o",
            out,
        ]);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let model = p("model.json");
    let o = train(&model, &["--test", &reports]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("| all training | training |") && out.contains("nearer_share"),
        "{out}"
    );
    let m = Model::from_file(std::path::Path::new(&model)).unwrap();
    let names: Vec<&str> = m.features.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["nearer_share", "farther_share", "angular_area"]);
    assert!(m.training.artifacts > 0 && m.training.openings > 0);
    assert_eq!(m.training.data, [reports.as_str()]);
    // Training is deterministic.
    let again = p("again.json");
    train(&again, &[]);
    assert_eq!(
        std::fs::read(&model).unwrap(),
        std::fs::read(&again).unwrap()
    );

    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        "--model",
        &model,
        "--report",
        "-",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["params"]["classify"]["model"], model.as_str());
    assert!(check_holes(&v, false) > 0);

    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        "--model",
        "/nonexistent.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let bad = run(&["train", "--data", &reports, "--features", "nope"]);
    assert!(!bad.status.success());
    let bad = run(&["train", "--data", &scenes]);
    assert!(!bad.status.success(), "a folder without reports and labels");
}

#[test]
fn the_shipped_model_is_the_synth_trained_one() {
    let m = Model::builtin().unwrap();
    assert!(
        m.training.note.contains("lacuna synth"),
        "{}",
        m.training.note
    );
    assert!(m.features.iter().all(|f| f.name != "irregularity"));
}

#[test]
fn the_shipped_model_is_rebuilt_byte_for_byte_by_its_documented_training_command() {
    let m = Model::builtin().unwrap();
    let command = &m.training.command;
    assert_eq!(
        command.first().map(String::as_str),
        Some("train"),
        "{command:?}"
    );
    // the training set is shipped in data/training/, and docs/BENCHMARK.md shows
    // the command (tests/docs.rs runs that block)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/BENCHMARK.md")).unwrap();
    for folder in &m.training.data {
        assert!(folder.starts_with("data/training/"), "{folder}");
        assert!(root.join(folder).is_dir(), "{folder}");
        assert!(
            doc.contains(folder.as_str()),
            "docs/BENCHMARK.md does not name {folder}"
        );
    }
    assert!(doc.contains("lacuna train --data data/training/"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("model.json");
    let o = common::lacuna()
        .current_dir(root)
        .args(command)
        .args(["-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rebuilt = std::fs::read_to_string(&out).unwrap();
    let shipped = std::fs::read_to_string(root.join("src/model/default.json")).unwrap();
    assert!(
        rebuilt == shipped,
        "the training command gives another model:\n{rebuilt}"
    );
}

/// The dragon sample is a Cyberware range grid with no recorded viewpoint (one
/// is assumed 2.5 m away); its two holes are occlusion shadows at 70 mm depth
/// steps (data/real_labels.tsv). In footprints of its 1 mm grid the step is
/// seen on both sides of both holes (the occluder nearer across from the far
/// rim, the far surface across from the occluder's); a 2 % range tolerance
/// (50 mm) saw it on 15 % of hole 1's rays.
#[test]
fn depth_relation_on_a_range_grid_with_an_assumed_viewpoint_sees_the_shadows_steps() {
    let o = run(&["detect", &data("dragonStandRight_48.ply"), "--report", "-"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let view = &v["views"][0];
    assert_eq!(view["viewpoint_known"], false);
    let holes = view["holes"].as_array().unwrap();
    assert_eq!(holes.len(), 2);
    for h in holes {
        let f = &h["features"];
        let (near, far) = (
            f["nearer_share"].as_f64().unwrap(),
            f["farther_share"].as_f64().unwrap(),
        );
        assert!(near > 0.25 && far > 0.25, "hole {}: {near} {far}", h["id"]);
    }
}
