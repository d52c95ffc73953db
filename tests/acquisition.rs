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

/// A 160 x 120 depth image in millimetres (float EXR, read with `--depth-scale
/// 1000`): a wall at about 3 m, a box at 1.5 m in columns 100-139 and the box's
/// shadow on the wall beside it (columns 90-99, rows 30-89, not measured),
/// with the file's `emitter` attribute `attribute`.
fn shadow_scene_exr(dir: &std::path::Path, name: &str, attribute: Option<[f64; 3]>) -> String {
    let (w, h) = (160usize, 120usize);
    let wall = |u: usize| 1.0 / (1.0 / 3.0 + 0.0005 * (u as f64 - 80.0));
    let mut mm = vec![0f32; w * h];
    for v in 0..h {
        for u in 0..w {
            let boxed = (100..140).contains(&u) && (20..100).contains(&v);
            let shadow = (90..100).contains(&u) && (30..90).contains(&v);
            if !shadow {
                mm[v * w + u] = ((if boxed { 1.5 } else { wall(u) }) * 1000.0) as f32;
            }
        }
    }
    let bytes = lacuna::synth::encode_exr_with_emitter(160, 120, &mm, attribute).unwrap();
    s(&common::write(dir, name, bytes)).to_string()
}

#[test]
fn one_emitter_lookup_flag_then_file_then_preset_for_cues_and_fill() {
    // The acquisition cues and the fill's shadow geometry take the same emitter:
    // `--baseline`, else the file's `emitter` attribute, else the `--sensor`
    // preset's (7scenes: 7.5 cm at +x). Each run is compared with a run on the
    // same image without the attribute and the expected emitter as the flag:
    // the same cues and the same filled depths. The attribute (-3.125 cm, the
    // far side from the occluder: exact in the attribute's f32) and the preset
    // differ in side (the cues) and width (the fill: a cast shadow 200 x b x
    // (1/1.5 - 1/2.94) px wide), so a wrong precedence changes both.
    let dir = tempdir();
    let plain = shadow_scene_exr(dir.path(), "plain.exr", None);
    let marked = shadow_scene_exr(dir.path(), "marked.exr", Some([-0.03125, 0.0, 0.0]));
    let run_case = |input: &str, extra: &[&str], tag: &str| -> (Value, Vec<f64>) {
        let out = dir.path().join(format!("{tag}.out.exr"));
        let mut args = vec![
            "detect",
            "--no-timings",
            input,
            "--depth-scale",
            "1000",
            "--fx",
            "200",
            "--fy",
            "200",
            "--cx",
            "80",
            "--cy",
            "60",
            // every hole an artifact, so that the shadow is filled
            "--profile",
            "paper",
            "--threshold",
            "-1",
            "--fill",
            s(&out),
            "--report",
            "-",
        ];
        args.extend(extra);
        let report: Value = serde_json::from_str(&stdout(&run_ok(&args))).unwrap();
        let bytes = std::fs::read(&out).unwrap();
        let view = lacuna::io::read_views_from_bytes("o.exr", bytes, &Default::default())
            .unwrap()
            .remove(0);
        let src = view.depth.unwrap();
        let depths = (0..160 * 120).map(|i| src.image.samples.get(i)).collect();
        (report, depths)
    };
    // The emitter cues of the one hole (the shadow, joined with the box's
    // outline, whose long edges go too).
    let cues = |r: &Value| -> Vec<Option<f64>> {
        let holes = r["views"][0]["holes"].as_array().unwrap();
        assert_eq!(holes.len(), 1, "holes: {}", holes.len());
        ["shadow_side", "shadow_fit", "shadow_width"]
            .iter()
            .map(|n| feature(&holes[0], n))
            .collect()
    };
    let cases: [(&str, &str, Vec<&str>, &str); 4] = [
        // flag over attribute
        (
            "flag",
            &marked,
            vec!["--baseline", "0.05,0,0", "--sensor", "7scenes"],
            "0.05,0,0",
        ),
        // attribute over preset
        ("file", &marked, vec!["--sensor", "7scenes"], "-0.03125,0,0"),
        // the preset when nothing else
        ("preset", &plain, vec!["--sensor", "7scenes"], "0.075,0,0"),
        // the attribute alone
        ("file alone", &marked, vec![], "-0.03125,0,0"),
    ];
    let mut seen = Vec::new();
    for (tag, input, extra, expected) in &cases {
        let (report, depths) = run_case(input, extra, &tag.replace(' ', "_"));
        let (want_report, want_depths) = run_case(
            &plain,
            &["--baseline", expected],
            &format!("{}_want", tag.replace(' ', "_")),
        );
        let got = cues(&report);
        assert!(got[0].is_some(), "{tag}: {got:?}");
        assert_eq!(got, cues(&want_report), "{tag}: the cues' emitter");
        assert!(depths == want_depths, "{tag}: the fill's emitter");
        seen.push((got, depths));
    }
    // The three emitters give three different results (the test can fail).
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        assert_ne!(
            seen[i].0, seen[j].0,
            "cues of {} and {}",
            cases[i].0, cases[j].0
        );
        assert!(
            seen[i].1 != seen[j].1,
            "fill of {} and {}",
            cases[i].0,
            cases[j].0
        );
    }
    // The occluder is at +x of its shadow: the attribute's emitter is on the
    // wrong side, the flag's and the preset's on the right one.
    assert_eq!(seen[1].0[0], Some(0.0), "{:?}", seen[1].0);
    assert_eq!(seen[2].0[0], Some(1.0), "{:?}", seen[2].0);
    // No emitter at all: no emitter cues.
    let (none, _) = run_case(&plain, &[], "none");
    let holes = none["views"][0]["holes"].as_array().unwrap();
    assert!(holes.iter().all(|h| feature(h, "shadow_side").is_none()));
}

#[test]
fn a_range_mesh_without_a_viewpoint_has_an_assumed_one() {
    // A PLY mesh records no scanner position (bun_zipper's origin is inside the
    // bunny): without --viewpoint its origin is only assumed, and the cues that
    // need the sensor's distance are left out, as for range grids. A 40 x 40
    // plane at z = 2 with a 10 x 10 square of missing faces.
    let n = 40;
    let mut verts = Vec::new();
    for v in 0..n {
        for u in 0..n {
            verts.push(format!("{} {} 2", u as f64 * 0.01, v as f64 * 0.01));
        }
    }
    let mut faces = Vec::new();
    for v in 0..n - 1 {
        for u in 0..n - 1 {
            if (15..25).contains(&u) && (15..25).contains(&v) {
                continue;
            }
            let i = v * n + u;
            faces.push(format!("3 {} {} {}", i, i + 1, i + n + 1));
            faces.push(format!("3 {} {} {}", i, i + n + 1, i + n));
        }
    }
    let ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n{}\n{}\n",
        verts.len(),
        faces.len(),
        verts.join("\n"),
        faces.join("\n")
    );
    let dir = tempdir();
    let input = common::write(dir.path(), "mesh.ply", ply);
    let report = |extra: &[&str]| -> Value {
        let mut args = vec!["detect", "--no-timings", s(&input), "--report", "-"];
        args.extend(extra);
        serde_json::from_str(&stdout(&run_ok(&args))).unwrap()
    };
    let sizes = ["angular_perimeter", "angular_area", "depth_spread"];
    for (extra, known) in [(&[][..], false), (&["--viewpoint", "0,0,0"][..], true)] {
        let r = report(extra);
        let view = &r["views"][0];
        assert_eq!(view["kind"], "ply_mesh", "{extra:?}");
        assert_eq!(view["viewpoint_known"], known, "{extra:?}");
        let holes = view["holes"].as_array().unwrap();
        assert_eq!(holes.len(), 1, "{extra:?}");
        for name in sizes {
            assert_eq!(
                feature(&holes[0], name).is_some(),
                known,
                "{name} {extra:?}"
            );
        }
        // The depth relation is measured in both (tolerance in footprints when
        // assumed): a flat plane's far side is the same surface.
        assert!(feature(&holes[0], "nearer_share").is_some(), "{extra:?}");
    }
}
