//! Detection on irregular and anisotropic sampling (issue 17): random (Poisson)
//! planes, scan lines at several angles and spacing ratios, overlapping strips of
//! different density, and the same rule for PLY points and LAS.

mod common;

use std::f64::consts::PI;

use common::{run_ok, s, tempdir, write};
use lacuna::detect::{Params, ViewDetection, detect_view};
use lacuna::holes;
use lacuna::synth::sampling::{Disk, Pattern, plane};
use lacuna::view::{InputKind, RangeView, ViewBuilder};

const SIDE: f64 = 2.0;
const DISTANCE: f64 = 3.0;
const RADIUS: f64 = 0.2;

fn view(kind: InputKind, points: &[[f64; 3]]) -> RangeView {
    let mut b = ViewBuilder::new(kind, [0.0, 0.0, 0.0]);
    for &p in points {
        b.push(p);
    }
    b.finish().expect("a valid view")
}

fn detect(kind: InputKind, points: &[[f64; 3]]) -> ViewDetection {
    let v = view(kind, points);
    let found = detect_view(&v, &Params::default()).expect("detection runs");
    holes::check(&found.mesh, &found.removal.removed, &found.detection).expect("hole invariants");
    found
}

fn hole_at(center: [f64; 2]) -> Disk {
    Disk {
        center,
        radius: RADIUS,
    }
}

/// The contour point counts of the holes found.
fn hole_sizes(found: &ViewDetection) -> Vec<usize> {
    found
        .detection
        .holes
        .iter()
        .map(|h| h.contour.len())
        .collect()
}

/// One hole, whose 3D contour length is within `tolerance` of the circle's.
fn assert_one_round_hole(name: &str, found: &ViewDetection, tolerance: f64) {
    let d = &found.detection;
    let sizes = hole_sizes(found);
    assert_eq!(
        d.holes.len(),
        1,
        "{name}: holes of {sizes:?} contour points"
    );
    let expected = 2.0 * PI * RADIUS;
    let perimeter = d.holes[0].perimeter;
    eprintln!(
        "{name}: contour {} points, length {perimeter:.4} (circle {expected:.4}), {} small regions",
        sizes[0],
        d.small_regions.len()
    );
    assert!(
        (perimeter - expected).abs() <= tolerance * expected,
        "{name}: contour length {perimeter:.4}, circle {expected:.4} +- {tolerance}"
    );
}

#[test]
fn poisson_plane_of_200k_points_with_one_hole_gives_exactly_that_hole() {
    // The case, as a user runs it: 200,000 uniformly random points on a
    // 2 m x 2 m plane at 3 m, a hole of radius 0.2 m (the 2nd-shortest-edge rule
    // reported 83 holes).
    let points = plane(
        &Pattern::Poisson,
        SIDE,
        DISTANCE,
        200_000,
        &[hole_at([0.0, 0.0])],
        1,
    );
    let dir = tempdir();
    let f32s: Vec<[f32; 3]> = points.iter().map(|p| p.map(|c| c as f32)).collect();
    let ply = write(
        dir.path(),
        "poisson.ply",
        lacuna::synth::encode_points_ply(&f32s, "poisson plane"),
    );
    let report = dir.path().join("report.json");
    run_ok(&["detect", "--no-timings", s(&ply), "--report", s(&report)]);
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let v = &r["views"][0];
    let holes = v["holes"].as_array().expect("holes");
    let sizes: Vec<&serde_json::Value> = holes.iter().map(|h| &h["contour_points"]).collect();
    assert_eq!(holes.len(), 1, "holes of {sizes:?} contour points");
    // The target in its own units: the contour's length over the mean
    // spacing sqrt(area / points) within 10 % of 2 pi r over the mean spacing.
    let mean_spacing = (SIDE * SIDE / 200_000.0).sqrt();
    let length = holes[0]["perimeter"].as_f64().unwrap() / mean_spacing;
    let expected = 2.0 * PI * RADIUS / mean_spacing;
    eprintln!(
        "poisson 200k: contour {} points, {length:.1} mean spacings (2 pi r: {expected:.1})",
        sizes[0]
    );
    assert!(
        (length - expected).abs() <= 0.1 * expected,
        "contour length {length:.1} mean spacings, circle {expected:.1}"
    );
    // The reported spacing is the random sampling's: sqrt(area / points) times
    // the median Delaunay edge of a Poisson process (about 1.0-1.1 of it), in the
    // perspective domain (1 / distance).
    let mean = (SIDE * SIDE / 200_000.0).sqrt() / DISTANCE;
    let spacing = v["spacing"].as_f64().unwrap();
    assert!(
        (0.9 * mean..1.3 * mean).contains(&spacing),
        "spacing {spacing}, sqrt(area / n) {mean}"
    );
}

/// The larger case (1.94 M points: 719 holes with the 2nd-shortest-edge
/// rule): the round hole, within 10 % of the circle's length, and false holes
/// within the 1 per 1M points. Heavy (two seeds, about 30 s each in
/// release): `cargo test --release --test sampling -- --ignored --nocapture`.
#[test]
#[ignore = "1.94 M points: run in release"]
fn poisson_plane_of_1_94m_points_has_its_hole_and_at_most_1_false_per_million() {
    let n = 1_940_000;
    for seed in [5, 6] {
        let points = plane(
            &Pattern::Poisson,
            SIDE,
            DISTANCE,
            n,
            &[hole_at([0.0, 0.0])],
            seed,
        );
        let found = detect(InputKind::PlyPoints, &points);
        let d = &found.detection;
        let mean_spacing = (SIDE * SIDE / n as f64).sqrt();
        let circle = 2.0 * PI * RADIUS;
        let round: Vec<&holes::Hole> = d
            .holes
            .iter()
            .filter(|h| (h.perimeter - circle).abs() <= 0.1 * circle)
            .collect();
        let false_holes: Vec<usize> = d
            .holes
            .iter()
            .filter(|h| (h.perimeter - circle).abs() > 0.1 * circle)
            .map(|h| h.contour.len())
            .collect();
        eprintln!(
            "poisson 1.94M seed {seed}: {} points, {} small regions, round hole {:?} \
             mean spacings (2 pi r: {:.1}), false holes of {false_holes:?} contour points",
            points.len(),
            d.small_regions.len(),
            round
                .iter()
                .map(|h| format!("{:.1}", h.perimeter / mean_spacing))
                .collect::<Vec<_>>(),
            circle / mean_spacing
        );
        assert_eq!(round.len(), 1, "seed {seed}: round holes");
        assert!(
            false_holes.len() as f64 <= points.len() as f64 / 1e6,
            "seed {seed}: {} false holes in {} points",
            false_holes.len(),
            points.len()
        );
    }
}

#[test]
fn poisson_plane_without_hole_has_no_hole() {
    for seed in [2, 3] {
        let points = plane(&Pattern::Poisson, SIDE, DISTANCE, 200_000, &[], seed);
        let found = detect(InputKind::PlyPoints, &points);
        let sizes = hole_sizes(&found);
        assert!(
            sizes.is_empty(),
            "seed {seed}: false holes of {sizes:?} contour points"
        );
    }
}

#[test]
fn line_scans_with_one_hole_give_that_hole_at_every_angle_and_ratio() {
    // Up to 1:30 (lines sqrt(30) ~ 5.5 mean spacings apart, 30 along-line
    // spacings: a shortest-edge spacing cuts every across-line edge there).
    for ratio in [5.0, 10.0, 30.0] {
        for angle_deg in [0.0, 30.0, 45.0, 80.0] {
            let pattern = Pattern::Lines { ratio, angle_deg };
            let points = plane(
                &pattern,
                SIDE,
                DISTANCE,
                100_000,
                &[hole_at([0.1, -0.05])],
                4,
            );
            let found = detect(InputKind::PlyPoints, &points);
            // The contour follows the scan lines, so it is longer than the circle
            // by up to a line spacing's zig-zag (b = 0.02 m at 1:10).
            assert_one_round_hole(&pattern.name(), &found, 0.15);
        }
    }
}

#[test]
fn two_overlapping_strips_of_different_density_have_no_hole() {
    for ratio in [4.0, 9.0] {
        let points = plane(&Pattern::Strips { ratio }, SIDE, DISTANCE, 150_000, &[], 5);
        let found = detect(InputKind::PlyPoints, &points);
        let sizes = hole_sizes(&found);
        assert!(
            sizes.is_empty(),
            "strips 1:{ratio}: false holes of {sizes:?} contour points"
        );
        assert_eq!(found.detection.borders.len(), 1, "one outer border");
    }
}

#[test]
fn a_hole_crossing_the_strip_boundary_is_one_hole() {
    // The dense strip starts at x = 0.4 side - side / 2 = -0.2 m: the hole's centre.
    let points = plane(
        &Pattern::Strips { ratio: 4.0 },
        SIDE,
        DISTANCE,
        150_000,
        &[hole_at([-0.2, 0.1])],
        6,
    );
    let found = detect(InputKind::PlyPoints, &points);
    assert_one_round_hole("strips across the hole", &found, 0.15);
}

#[test]
fn las_and_ply_points_use_the_same_rule() {
    // A frontal plane: the perspective domain is the xy domain scaled by 1/3,
    // and the rule is scale-free, so both formats find the same contour.
    let points = plane(
        &Pattern::Poisson,
        SIDE,
        DISTANCE,
        40_000,
        &[hole_at([0.3, 0.2])],
        8,
    );
    let ply = detect(InputKind::PlyPoints, &points);
    let las = detect(InputKind::Las, &points);
    assert_eq!(ply.detection.holes.len(), 1);
    assert_eq!(las.detection.holes.len(), 1);
    let sorted = |d: &ViewDetection| {
        let mut c = d.detection.holes[0].contour.clone();
        c.sort_unstable();
        c
    };
    assert_eq!(sorted(&ply), sorted(&las));
    assert_eq!(ply.removal.count, las.removal.count);
}

#[test]
fn small_hole_under_sparse_scan_lines_is_kept_and_characterized() {
    // Under 1:10 scan lines (100k points on 2 x 2 m: lines ~2 cm apart) a hole of
    // radius 5 cm is crossed by ~5 lines: its contour has fewer than the 12 points
    // of `--min-contour`, but its rim spans far more than 12 local spacings, so it
    // is a hole (not a small region), and its descriptors are computed on the
    // contour resampled to the 12 points characterization needs.
    for angle_deg in [0.0, 30.0] {
        let pattern = Pattern::Lines {
            ratio: 10.0,
            angle_deg,
        };
        let small = Disk {
            center: [0.1, -0.05],
            radius: 0.04,
        };
        let points = plane(&pattern, SIDE, DISTANCE, 100_000, &[small], 4);
        let found = detect(InputKind::PlyPoints, &points);
        let d = &found.detection;
        let sizes: Vec<usize> = d.holes.iter().map(|h| h.contour.len()).collect();
        assert_eq!(
            sizes.len(),
            1,
            "{}: holes of {sizes:?} points",
            pattern.name()
        );
        assert!(
            sizes[0] < 12,
            "{}: contour of {} points",
            pattern.name(),
            sizes[0]
        );
        let length = holes::metric_length(&found.mesh, &found.removal.metrics, &d.holes[0].contour);
        assert!(
            length >= 12.0,
            "{}: rim of {length:.1} spacings",
            pattern.name()
        );

        let dir = tempdir();
        let f32s: Vec<[f32; 3]> = points.iter().map(|p| p.map(|c| c as f32)).collect();
        let ply = write(
            dir.path(),
            "lines.ply",
            lacuna::synth::encode_points_ply(&f32s, "lines"),
        );
        let report = dir.path().join("report.json");
        run_ok(&["detect", "--no-timings", s(&ply), "--report", s(&report)]);
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        let h = &r["views"][0]["holes"][0];
        assert_eq!(h["contour_points"].as_u64(), Some(sizes[0] as u64));
        assert!(h["tangent_entropy"].is_f64(), "{}: {h}", pattern.name());
        assert_ne!(
            h["class"],
            "unclassified",
            "{}: {}",
            pattern.name(),
            h["reason"]
        );
    }
    // Under isotropic sampling points are the rim's length: a small region stays one.
    let points = plane(&Pattern::Poisson, SIDE, DISTANCE, 100_000, &[], 5);
    let found = detect(InputKind::PlyPoints, &points);
    assert!(found.detection.holes.is_empty());
}

#[test]
fn las_first_returns_reads_only_each_pulses_first_return() {
    // autzen_trim.laz: 110,000 returns, of which 99,257 have return number 1
    // (9,021 second, 1,623 third, 99 fourth: counted with laspy).
    let dir = tempdir();
    let points = |flags: &[&str]| {
        let report = dir.path().join("report.json");
        let mut args = vec!["detect", "--no-timings"];
        args.extend_from_slice(flags);
        let input = common::data("autzen_trim.laz");
        args.extend_from_slice(&[input.as_str(), "--report", s(&report)]);
        run_ok(&args);
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        (
            r["views"][0]["points"].as_u64().unwrap(),
            r["params"]["read"]["returns"].clone(),
        )
    };
    assert_eq!(points(&[]), (110_000, serde_json::Value::Null));
    assert_eq!(points(&["--returns", "all"]).0, 110_000);
    assert_eq!(points(&["--returns", "first"]), (99_257, "first".into()));
    let bad = common::run(&[
        "detect",
        "--returns",
        "second",
        &common::data("autzen_trim.laz"),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let err = common::stderr(&bad);
    assert!(
        err.contains("--returns takes all or first, got 'second'")
            && err.trim().lines().count() == 1,
        "{err}"
    );
}
