//! The acquisition cues (issue #13 item 3) through the binary: on simulated
//! scenes with the projector's baseline given, the simulator's shadows fit the
//! baseline and its openings do not; `--sensor 7scenes` sets a baseline; a range
//! grid with an assumed viewpoint reports no angular size and its decisions do
//! not rest on one.

use serde_json::Value;

mod common;
use common::{data, run, run_ok, s, stderr, stdout, tempdir};

fn feature(h: &Value, name: &str) -> Option<f64> {
    h["features"][name].as_f64()
}

#[test]
fn simulated_shadows_fit_the_projector_baseline_and_openings_do_not() {
    let dir = tempdir();
    let scenes = dir.path().join("scenes");
    run_ok(&[
        "synth",
        "--out",
        s(&scenes),
        "--seed",
        "200",
        "--count",
        "8",
    ]);
    let reports = dir.path().join("reports");
    std::fs::create_dir(&reports).unwrap();
    for seed in 200..208 {
        let stem = scenes.join(format!("scene-{seed:05}"));
        let labels: Value =
            serde_json::from_slice(&std::fs::read(stem.with_extension("labels.json")).unwrap())
                .unwrap();
        let b: Vec<String> = labels["projector"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().to_string())
            .collect();
        let out = reports.join(format!("scene-{seed:05}.json"));
        let baseline = format!("--baseline={}", b.join(","));
        let exr = stem.with_extension("exr");
        run_ok(&[
            "detect",
            "--no-timings",
            s(&exr),
            &baseline,
            "--report",
            s(&out),
        ]);
    }
    let eval = dir.path().join("eval.json");
    run_ok(&[
        "eval",
        "--data",
        s(&scenes),
        "--reports",
        s(&reports),
        "--json",
        s(&eval),
    ]);
    let eval: Value = serde_json::from_slice(&std::fs::read(&eval).unwrap()).unwrap();
    let (mut shadow, mut opening) = (Vec::new(), Vec::new());
    for m in eval["holes"].as_array().unwrap() {
        if m["border"].as_bool() == Some(true) || m["label"].is_null() {
            continue;
        }
        let name = std::path::Path::new(m["input"].as_str().unwrap())
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let r: Value =
            serde_json::from_slice(&std::fs::read(reports.join(format!("{name}.json"))).unwrap())
                .unwrap();
        let h = &r["views"][0]["holes"][m["hole"].as_u64().unwrap() as usize];
        let (Some(fit), Some(far)) = (feature(h, "shadow_fit"), feature(h, "far_rim")) else {
            continue;
        };
        match (m["label"].as_str(), m["cause"].as_str()) {
            (_, Some("shadow")) => shadow.push((fit, far)),
            (Some("opening"), _) => opening.push((fit, far)),
            _ => {}
        }
    }
    let mean = |v: &[(f64, f64)], k: usize| {
        v.iter()
            .map(|x| if k == 0 { x.0 } else { x.1 })
            .sum::<f64>()
            / v.len() as f64
    };
    assert!(
        shadow.len() >= 3 && opening.len() >= 5,
        "{shadow:?} {opening:?}"
    );
    // A shadow lies on the rim's own surface beside a nearer occluder, on the
    // projector's side, as wide as the baseline says; an opening's far side is
    // what is seen through it, inside.
    let msg = format!("shadows {shadow:?}\nopenings {opening:?}");
    assert!(mean(&shadow, 0) > mean(&opening, 0) + 0.25, "{msg}");
    assert!(mean(&shadow, 1) > mean(&opening, 1) + 0.3, "{msg}");
}

#[test]
fn the_7scenes_preset_sets_the_baseline_and_a_flag_overrides_it() {
    let frame = data("7scenes/frame-000150.depth.png");
    let k = data("7scenes/camera-intrinsics.txt");
    let report = |extra: &[&str]| -> Value {
        let mut args = vec!["detect", "--no-timings", &frame, "--intrinsics", &k];
        args.extend(extra);
        args.extend(["--report", "-"]);
        serde_json::from_str(&stdout(&run_ok(&args))).unwrap()
    };
    let holes = |r: &Value| r["views"][0]["holes"].as_array().unwrap().clone();
    let none = report(&[]);
    assert!(
        holes(&none)
            .iter()
            .all(|h| feature(h, "shadow_side").is_none())
    );
    assert!(
        holes(&none)
            .iter()
            .any(|h| feature(h, "continuity").is_some())
    );
    let preset = report(&["--sensor", "7scenes"]);
    let given = report(&["--baseline", "0.075,0,0"]);
    let sides = |r: &Value| -> Vec<Option<f64>> {
        holes(r).iter().map(|h| feature(h, "shadow_side")).collect()
    };
    assert!(sides(&preset).iter().any(Option::is_some));
    assert_eq!(sides(&preset), sides(&given));
    assert_eq!(
        preset["params"]["characterize"]["baseline"],
        Value::Null,
        "the preset is the sensor's, not a parameter"
    );
    let o = run(&["detect", &frame, "--baseline", "0.075,0", "--report", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--baseline takes X,Y,Z"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_range_grid_with_an_assumed_viewpoint_has_no_angular_size_or_depth_spread() {
    let o = run_ok(&[
        "detect",
        "--no-timings",
        &data("dragonStandRight_48.ply"),
        "--report",
        "-",
    ]);
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let holes = r["views"][0]["holes"].as_array().unwrap();
    assert_eq!(holes.len(), 2);
    for h in holes {
        assert!(feature(h, "angular_area").is_none(), "{h}");
        assert!(feature(h, "angular_perimeter").is_none(), "{h}");
        // A spread over the assumed range is made up as well.
        assert!(feature(h, "depth_spread").is_none(), "{h}");
        // Measured on the grid without the viewpoint's distance.
        assert!(feature(h, "step_share").is_some(), "{h}");
        for c in h["explanation"].as_array().unwrap() {
            let f = c["feature"].as_str().unwrap();
            assert!(!f.starts_with("angular_") && f != "depth_spread", "{h}");
        }
    }
}
