//! The real binary on generated files and on every sample in `data/`: outputs,
//! determinism across `--jobs`, standard input and output, and every bad-input rule
//! of the SPEC (one-line error naming the file, non-zero exit, no output file).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

fn lacuna() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lacuna"))
}

fn run(args: &[&str]) -> Output {
    lacuna().args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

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

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn help_explains_every_flag_with_its_default() {
    let o = run(&["detect", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--output",
        "--report",
        "--config",
        "--jobs",
        "--ascii",
        "--channel",
        "--part",
        "--depth",
        "--max-depth",
        "--hfov",
        "--fx",
        "--cx",
        "--split-by",
        "--viewpoint",
        "--projection",
        "--alpha",
        "--depth-jump",
        "--max-step",
        "--max-edge",
        "--min-contour",
        "--outer",
    ] {
        assert!(help.contains(flag), "help mentions {flag}");
    }
    for default in [
        "[default: 3]",
        "[default: 0.05]",
        "[default: 12]",
        "[default: 60]",
        "[default: 2]",
    ] {
        assert!(help.contains(default), "help shows {default}");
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
    assert!(
        err.contains("plane.ply") && err.contains("1 holes") && err.contains("1 borders"),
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
    let mut child = lacuna()
        .args(["detect", "-", "-o", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(ply.as_bytes())
            .unwrap();
    }
    let o = child.wait_with_output().unwrap();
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
