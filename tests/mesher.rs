//! The grid fast path against spade on all points (`--mesher grid` vs
//! `--mesher delaunay`), through the binary: on benchmark scenes and on a Stanford
//! range grid, the two give the same holes, contours, features and classes, down
//! to byte-identical reports and annotated PLY files.

use std::path::Path;

use serde_json::Value;

mod common;
use common::run_ok as run;

/// Runs `detect` with `mesher` on `inputs`; returns the report's views (one JSON
/// line per input) and the bytes of every annotated PLY written.
fn detect(inputs: &[String], mesher: &str, out: &Path) -> (Vec<Value>, Vec<Vec<u8>>) {
    let dir = out.join(mesher);
    std::fs::create_dir_all(&dir).unwrap();
    let report = out.join(format!("{mesher}.jsonl"));
    let mut args = vec![
        "detect",
        "--mesher",
        mesher,
        "--no-timings",
        "--no-progress",
        "--report",
        report.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
    ];
    args.extend(inputs.iter().map(String::as_str));
    run(&args);
    let text = std::fs::read_to_string(&report).unwrap();
    // One JSON document per input (pretty-printed for a single input).
    let views = serde_json::Deserializer::from_str(&text)
        .into_iter::<Value>()
        .map(|v| {
            let mut v = v.unwrap();
            // The only field allowed to differ: the mesher asked for.
            assert_eq!(v["params"]["detect"]["triangulate"]["mesher"], mesher);
            v["params"]["detect"]["triangulate"]["mesher"] = Value::Null;
            v
        })
        .collect();
    let mut plys: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    plys.sort();
    (
        views,
        plys.iter().map(|p| std::fs::read(p).unwrap()).collect(),
    )
}

fn holes(views: &[Value]) -> usize {
    views
        .iter()
        .flat_map(|r| r["views"].as_array().unwrap())
        .map(|v| v["holes"].as_array().unwrap().len())
        .sum()
}

#[test]
fn grid_and_delaunay_agree_hole_for_hole_on_benchmark_scenes() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = tmp.path().join("scenes");
    // Held-out seeds of the labeled benchmark (docs/BENCHMARK.md), its size.
    run(&[
        "synth",
        "--out",
        scenes.to_str().unwrap(),
        "--seed",
        "10000",
        "--count",
        "12",
    ]);
    let inputs: Vec<String> = (10000..10012)
        .map(|s| {
            scenes
                .join(format!("scene-{s:05}.exr"))
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let (grid, grid_ply) = detect(&inputs, "grid", tmp.path());
    let (spade, spade_ply) = detect(&inputs, "delaunay", tmp.path());
    assert_eq!(grid.len(), 12);
    assert!(
        holes(&grid) >= 30,
        "too few holes to compare: {}",
        holes(&grid)
    );
    for (g, d) in grid.iter().zip(&spade) {
        assert_eq!(g, d, "{}", g["input"]);
    }
    assert_eq!(grid_ply.len(), 12);
    assert!(grid_ply == spade_ply, "annotated PLY files differ");
}

#[test]
fn grid_and_delaunay_agree_on_a_stanford_range_grid() {
    let tmp = tempfile::tempdir().unwrap();
    let input =
        vec![concat!(env!("CARGO_MANIFEST_DIR"), "/data/dragonStandRight_48.ply").to_string()];
    let (grid, grid_ply) = detect(&input, "grid", tmp.path());
    let (spade, spade_ply) = detect(&input, "delaunay", tmp.path());
    assert!(holes(&grid) >= 1);
    assert_eq!(grid, spade);
    assert!(grid_ply == spade_ply);
}

#[test]
fn the_grid_mesher_refuses_scattered_points_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = tmp.path().join("s");
    run(&["synth", "--out", scenes.to_str().unwrap(), "--count", "1"]);
    let ply = scenes.join("scene-00000.ply");
    let out = common::run(&["detect", "--mesher", "grid", ply.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("scene-00000.ply") && err.contains("mesher 'grid' needs an organized view"),
        "{err}"
    );
    assert_eq!(
        err.trim().lines().filter(|l| l.contains("error")).count(),
        1,
        "{err}"
    );
}
