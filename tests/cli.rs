//! The real binary on generated files and on every sample in `data/`: outputs,
//! determinism across `--jobs`, standard input and output, and every bad-input rule
//! of the SPEC (one-line error naming the file, non-zero exit, no output file).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::{files_in, run, run_with_stdin, stderr, write};

/// An ascii PLY of scattered points on the plane z = 2 (viewpoint at the origin),
/// 60 x 60 points 1 cm apart, without those within `r` of (0.1, 0.05).
fn plane_with_gap(r: f64) -> String {
    let mut pts = Vec::new();
    for v in 0..60 {
        for u in 0..60 {
            let (x, y) = (u as f64 * 0.01 - 0.3, v as f64 * 0.01 - 0.3);
            if (x - 0.1).hypot(y - 0.05) >= r {
                pts.push([x, y, 2.0]);
            }
        }
    }
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        pts.len()
    );
    for p in pts {
        let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
    }
    s
}

#[test]
fn help_explains_every_flag_with_its_default() {
    let o = run(&["detect", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    // Split the help into option entries: each starts with a line whose first
    // non-blank character is '-'.
    let mut entries: Vec<String> = Vec::new();
    for line in help.lines() {
        let t = line.trim_start();
        if t.starts_with('-') {
            entries.push(t.to_string());
        } else if let Some(last) = entries.last_mut() {
            last.push(' ');
            last.push_str(t);
        }
    }
    let with_value: Vec<&String> = entries
        .iter()
        .filter(|e| {
            e.split_whitespace()
                .nth(1)
                .is_some_and(|w| w.starts_with('<'))
        })
        .collect();
    assert!(
        with_value.len() >= 35,
        "expected the full flag set, got {}",
        with_value.len()
    );
    for e in &with_value {
        assert!(e.contains("[default:"), "no default stated: {e}");
    }
    for (flag, default) in [
        ("--alpha", "[default: 3]"),
        ("--depth-jump", "[default: 0.05]"),
        ("--min-contour", "[default: 12]"),
        ("--hfov", "[default: 60]"),
        ("--q", "[default: 4]"),
        ("--history", "[default: 2]"),
        ("--bin-width", "[default: 0.1]"),
        ("--estimator", "[default: binned]"),
        ("--threshold", "[default: 0.0168"),
    ] {
        let e = entries
            .iter()
            .find(|e| e.starts_with(&format!("{flag} ")))
            .unwrap_or_else(|| panic!("{flag} listed"));
        assert!(e.contains(default), "{flag} shows {default}: {e}");
    }
}

#[test]
fn detects_the_gap_and_writes_ply_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "plane.ply", plane_with_gap(0.1));
    let out = dir.path().join("out.ply");
    let rep = dir.path().join("r.json");
    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "one summary line per view: {err}");
    // Singular and plural as English has them: "1 hole (1 artifact, 0 openings, ...".
    assert!(
        err.contains("plane.ply: ")
            && err.contains(
                " triangles, 1 hole (1 artifact, 0 openings, 0 unclassified), 1 border, 0 islands, "
            ),
        "{err}"
    );
    let v: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    let holes = v["views"][0]["holes"].as_array().unwrap();
    assert_eq!(holes.len(), 1);
    let perimeter = holes[0]["perimeter"].as_f64().unwrap();
    assert!(
        (perimeter - 2.0 * PI * 0.1).abs() < 0.1 * 2.0 * PI * 0.1,
        "perimeter {perimeter}"
    );
    let ply = std::fs::read(&out).unwrap();
    assert!(ply.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    assert_eq!(
        files_in(dir.path()),
        vec!["out.ply", "plane.ply", "r.json"],
        "no temporary file left"
    );
}

#[test]
fn output_is_byte_identical_whatever_jobs_is() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.ply", plane_with_gap(0.1));
    let b = write(dir.path(), "b.ply", plane_with_gap(0.06));
    let mut outputs = Vec::new();
    for jobs in ["1", "2", "5"] {
        let od = dir.path().join(format!("out{jobs}"));
        let rep = dir.path().join(format!("r{jobs}.jsonl"));
        let o = run(&[
            "detect",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            od.to_str().unwrap(),
            "--report",
            rep.to_str().unwrap(),
            "--jobs",
            jobs,
            "--no-timings",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push((
            std::fs::read(od.join("a.ply")).unwrap(),
            std::fs::read(od.join("b.ply")).unwrap(),
            std::fs::read(&rep).unwrap(),
        ));
    }
    assert!(
        outputs.windows(2).all(|w| w[0] == w[1]),
        "outputs differ across --jobs"
    );
    let report = String::from_utf8(outputs[0].2.clone()).unwrap();
    assert_eq!(
        report.lines().count(),
        2,
        "JSON Lines, one object per input"
    );
    let first: Value = serde_json::from_str(report.lines().next().unwrap()).unwrap();
    assert!(first["input"].as_str().unwrap().ends_with("a.ply"));
}

#[test]
fn reads_standard_input_and_writes_standard_output() {
    let ply = plane_with_gap(0.1);
    let o = run_with_stdin(&["detect", "-", "-o", "-"], &ply);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.starts_with(b"ply\n"));

    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.ply", &ply);
    let o = run(&["detect", input.to_str().unwrap(), "--report", "-"]);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["views"][0]["holes"].as_array().unwrap().len(), 1);

    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "--report",
        "-",
        "-o",
        "-",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("standard output"));
}

/// A bad input: non-zero exit, one error line naming the file, no output file.
fn assert_rejected(name: &str, bytes: &[u8], expect: &str) {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), name, bytes);
    let out = dir.path().join("out.ply");
    let rep = dir.path().join("r.json");
    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{name}: exit status, stderr: {err}"
    );
    assert_eq!(err.lines().count(), 1, "{name}: one line: {err}");
    assert!(
        err.contains(name),
        "{name}: the error names the file: {err}"
    );
    assert!(
        err.to_lowercase().contains(expect),
        "{name}: expected '{expect}' in: {err}"
    );
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert_eq!(
        files_in(dir.path()),
        vec![name.to_string()],
        "{name}: no output file"
    );
}

fn binary_ply(count: usize, points: &[[f32; 3]]) -> Vec<u8> {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {count}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    )
    .into_bytes();
    for p in points {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    b
}

#[test]
fn bad_inputs_fail_cleanly() {
    let pts: Vec<[f32; 3]> = (0..20)
        .map(|i| [(i % 5) as f32, (i / 5) as f32, 3.0])
        .collect();
    let mut truncated = binary_ply(20, &pts);
    truncated.truncate(truncated.len() - 7);
    assert_rejected("truncated.ply", &truncated, "vertex");
    assert_rejected("huge_count.ply", &binary_ply(1 << 40, &pts[..4]), "vertex");
    assert_rejected("notes.txt", b"this is not a range file\n", "unknown format");
    assert_rejected("empty.ply", b"", "unknown format");
    let two = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 0 2\n0 1 2\n0 0 0\nnan 1 1\n";
    assert_rejected("two_valid.ply", two.as_bytes(), "valid points");
    let line = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 2\n1 1 2\n2 2 2\n3 3 2\n";
    assert_rejected("collinear.ply", line.as_bytes(), "collinear");
    let faces = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 2\n1 0 2\n0 1 2\n3 0 1 7\n";
    assert_rejected("bad_face.ply", faces.as_bytes(), "face");
}

fn exr_with(
    dir: &Path,
    name: &str,
    channel: &str,
    values: Vec<f32>,
    w: usize,
    h: usize,
) -> PathBuf {
    use exr::prelude::*;
    let path = dir.join(name);
    let ch = AnyChannel::new(channel, FlatSamples::F32(values));
    let image = Image::from_channels((w, h), AnyChannels::sort(smallvec::smallvec![ch]));
    image.write().to_file(&path).unwrap();
    path
}

#[test]
fn bad_exr_inputs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let no_depth = exr_with(dir.path(), "nodepth.exr", "foo", vec![1.0; 48], 8, 6);
    let zeros = exr_with(dir.path(), "zeros.exr", "Z", vec![0.0; 48], 8, 6);
    for (path, expect) in [(no_depth, "channel"), (zeros, "valid points")] {
        let bytes = std::fs::read(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_rejected(&name, &bytes, expect);
    }
}

#[test]
fn a_bad_file_in_a_batch_is_reported_and_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.ply", plane_with_gap(0.1));
    let bad = write(
        dir.path(),
        "bad.ply",
        b"ply\nformat ascii 1.0\nelement vertex 9\nend_header\n",
    );
    let od = dir.path().join("out");
    let rep = dir.path().join("r.jsonl");
    let o = run(&[
        "detect",
        bad.to_str().unwrap(),
        good.to_str().unwrap(),
        "-o",
        od.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.lines().next().unwrap().starts_with("error: ") && err.contains("bad.ply"),
        "{err}"
    );
    assert_eq!(files_in(&od), vec!["good.ply"]);
    let report = std::fs::read_to_string(&rep).unwrap();
    let lines: Vec<Value> = report
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert!(lines[0]["error"].as_str().unwrap().contains("bad.ply"));
    assert_eq!(lines[1]["views"][0]["holes"].as_array().unwrap().len(), 1);
}

#[test]
fn every_sample_in_data_runs() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let dir = tempfile::tempdir().unwrap();
    let mut seen = 0;
    for entry in std::fs::read_dir(&data).unwrap() {
        let path = entry.unwrap().path();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        if !["ply", "exr", "las", "laz"].contains(&ext.as_str()) {
            continue;
        }
        seen += 1;
        let out = dir.path().join("o.ply");
        let rep = dir.path().join("r.json");
        let o = run(&[
            "detect",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--report",
            rep.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
        let v: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
        assert!(
            v["views"][0]["points"].as_u64().unwrap() > 1000,
            "{}",
            path.display()
        );
        assert!(std::fs::read(&out).unwrap().starts_with(b"ply\n"));
    }
    assert!(
        seen >= 3,
        "data/ holds at least an EXR, a range scan and a LAS/LAZ"
    );
}

#[test]
fn invalid_returns_are_dropped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let mut ply = plane_with_gap(0.1);
    // Two more records: a RealSense-style (0, 0, 0) and a non-finite point.
    ply = ply.replacen("element vertex ", "element vertex_tmp ", 1);
    let count: usize = ply
        .lines()
        .find_map(|l| l.strip_prefix("element vertex_tmp "))
        .unwrap()
        .parse()
        .unwrap();
    ply = ply.replacen(
        &format!("element vertex_tmp {count}"),
        &format!("element vertex {}", count + 2),
        1,
    );
    ply.push_str("0 0 0\nnan 0.1 2\n");
    let input = write(dir.path(), "with_invalid.ply", ply);
    let o = run(&["detect", input.to_str().unwrap(), "--report", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["views"][0]["invalid"], 2);
    assert_eq!(v["views"][0]["points"].as_u64().unwrap() as usize, count);
}

#[test]
fn calibrate_chooses_a_threshold_that_detect_then_uses() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.ply", plane_with_gap(0.1));
    let b = write(dir.path(), "b.ply", plane_with_gap(0.06));
    let rep = dir.path().join("r.jsonl");
    // `--k 3`: on this exact lattice the k-th-shortest-edge rule leaves the two
    // round gaps contours of different paper scores (the default spacing of
    // scattered points traces both as smooth circles of score 0).
    let o = run(&[
        "detect",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
        "--no-timings",
        "--profile",
        "paper",
        "--k",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&rep).unwrap();
    let reports: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let score = |r: &Value| {
        r["views"][0]["holes"][0]["score"]
            .as_f64()
            .expect("a score")
    };
    let (sa, sb) = (score(&reports[0]), score(&reports[1]));
    assert_ne!(sa, sb);
    // Call the higher-scored hole the artifact.
    let (art, open) = if sa > sb { (&a, &b) } else { (&b, &a) };
    let labels = format!(
        "input\tview\thole\tlabel\n{}\t\t0\tartifact\n{}\t\t0\topening\n",
        art.display(),
        open.display()
    );
    let labels = write(dir.path(), "labels.tsv", labels);
    let cfg = dir.path().join("cfg.json");
    let o = run(&[
        "calibrate",
        rep.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
        "--write-config",
        cfg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let midpoint = (sa + sb) / 2.0;
    assert!(out.contains("ROC AUC 1.0000"), "{out}");
    assert!(out.contains(&format!("threshold {midpoint}")), "{out}");
    let config: Value = serde_json::from_slice(&std::fs::read(&cfg).unwrap()).unwrap();
    assert_eq!(config["classify"]["threshold"].as_f64().unwrap(), midpoint);

    let o = run(&[
        "detect",
        art.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--k",
        "3",
        "--report",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["params"]["classify"]["threshold"].as_f64().unwrap(),
        midpoint
    );
    assert_eq!(v["views"][0]["holes"][0]["class"], "artifact");
}

#[test]
fn config_errors_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.ply", plane_with_gap(0.1));
    let bad = write(
        dir.path(),
        "bad.json",
        "{\"detect\": {\"long_edges\": {\"alpha\": 0.5}}}",
    );
    let unknown = write(dir.path(), "unknown.json", "{\"detect\": {\"alhpa\": 3}}");
    for (args, expect) in [
        (vec!["--alpha=-1"], "alpha"),
        (vec!["--estimator", "magic"], "estimator"),
        (vec!["--config", bad.to_str().unwrap()], "alpha"),
        (vec!["--config", unknown.to_str().unwrap()], "unknown.json"),
    ] {
        let mut all = vec!["detect", input.to_str().unwrap()];
        all.extend(args);
        let o = run(&all);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(expect), "expected '{expect}' in: {err}");
    }
}

#[test]
fn scalar_prefix_renames_the_vertex_annotations_for_cloudcompare() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.ply", plane_with_gap(0.1));
    let out = dir.path().join("o.ply");
    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--scalar-prefix",
        "--ascii",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let header = &text[..text.find("end_header").unwrap()];
    for p in [
        "property int scalar_hole",
        "property uchar scalar_label",
        "property float scalar_irregularity",
    ] {
        assert!(header.contains(p), "{p} in {header}");
    }
    assert!(
        header.contains("element contour"),
        "the hole element keeps its own names"
    );
}

#[cfg(unix)]
#[test]
fn outputs_are_0644_devices_stay_devices_and_links_stay_links() {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.ply", plane_with_gap(0.1));
    let out = dir.path().join("o.ply");
    let real = write(dir.path(), "real.json", "old");
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--report",
        link.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::metadata(&out).unwrap().permissions().mode() & 0o777,
        0o644
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link is kept"
    );
    let report = std::fs::read_to_string(&real).unwrap();
    assert!(
        report.contains("\"views\""),
        "the link's target holds the report"
    );

    // Writing to a device must not replace it with a regular file.
    let o = run(&[
        "detect",
        input.to_str().unwrap(),
        "-o",
        "/dev/null",
        "--report",
        "/dev/null",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(t.is_char_device(), "/dev/null is still a device");
}

#[test]
fn a_failing_output_leaves_neither_the_streamed_ply_nor_its_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("gap.ply");
    std::fs::write(&input, plane_with_gap(0.08)).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let ply = out.join("gap.annotated.ply");
    // The PLY is streamed first (to a temporary file beside it); the PNG then
    // fails, its folder does not exist.
    let detect = |png: &Path| {
        run(&[
            "detect",
            input.to_str().unwrap(),
            "-o",
            ply.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
        ])
    };
    let o = detect(&dir.path().join("missing").join("gap.png"));
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("gap.png"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    // The same run with a good PNG path writes both.
    let png = out.join("gap.png");
    let o = detect(&png);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&ply).unwrap().starts_with(b"ply\n"));
    assert!(png.exists());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2);
}

#[test]
fn negative_numbers_are_values() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.ply", plane_with_gap(0.1));
    let input = input.to_str().unwrap();
    let spaced = run(&[
        "detect",
        input,
        "--profile",
        "paper",
        "--threshold",
        "-0.99",
        "--viewpoint",
        "-0,0,0",
        "--report",
        "-",
        "--no-timings",
    ]);
    assert!(spaced.status.success(), "{}", stderr(&spaced));
    let v: Value = serde_json::from_slice(&spaced.stdout).unwrap();
    assert_eq!(v["params"]["classify"]["threshold"].as_f64(), Some(-0.99));
    let joined = run(&[
        "detect",
        input,
        "--profile",
        "paper",
        "--threshold=-0.99",
        "--viewpoint=-0,0,0",
        "--report",
        "-",
        "--no-timings",
    ]);
    assert_eq!(spaced.stdout, joined.stdout, "the same run either way");
    // A negative value out of range is still refused, in one line, exit 2.
    let o = run(&["detect", input, "--alpha", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("alpha"), "{}", stderr(&o));
}

/// Issue 16 item 2: a missing output folder is named as such, once, with no
/// temporary file name, before any input is processed, and with the same exit
/// status (2) for every output flag.
#[test]
fn a_missing_output_folder_is_named_once_before_any_input() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nodir");
    let frame = common::data("7scenes/frame-000150.depth.png");
    let poses = common::data("7scenes");
    for (flag, name) in [
        ("-o", "x.ply"),
        ("--report", "x.json"),
        ("--png", "x.png"),
        ("--fill", "x.png"),
        ("--labels-out", "x.tsv"),
    ] {
        let target = missing.join(name);
        let o = run(&[
            "detect",
            &frame,
            "--sensor",
            "7scenes",
            "--poses",
            &poses,
            flag,
            target.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert_eq!(err.lines().count(), 1, "{flag}: one line: {err}");
        let expect = format!("the folder {} does not exist", missing.display());
        assert!(err.contains(&expect), "{flag}: {err}");
        assert!(err.contains(target.to_str().unwrap()), "{flag}: {err}");
        assert!(
            !err.contains(".lacuna-") && !err.contains("points,"),
            "{flag}: {err}"
        );
    }
    assert!(!missing.exists());
}
