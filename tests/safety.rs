//! Nothing lost, nothing left behind (issue 15 items 2-4), through the real
//! binary: a panic in one input's processing is that input's error and the batch
//! goes on; SIGINT and SIGTERM leave no temporary file, `kill -9` leaves at most
//! one per output folder and the next run removes it; no output may overwrite an
//! input or another output (exit status 2, inputs untouched).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{files_in, lacuna, plane_ply, s, stderr, tempdir, write};

/// `n` small planes with one hole each in `dir`: scan00.ply, scan01.ply, ...
fn batch(dir: &Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            write(
                dir,
                &format!("scan{i:02}.ply"),
                plane_ply(24, 0.04 + 0.005 * (i % 4) as f64),
            )
        })
        .collect()
}

fn temporaries(dir: &Path) -> Vec<String> {
    files_in(dir)
        .into_iter()
        .filter(|f| f.starts_with(".lacuna-") && f.ends_with(".tmp"))
        .collect()
}

#[test]
fn a_panic_in_any_stage_is_that_inputs_error_and_the_batch_goes_on() {
    for stage in ["read", "detect", "index", "characterize", "write"] {
        let dir = tempdir();
        let scans = dir.path().join("scans");
        std::fs::create_dir(&scans).unwrap();
        batch(&scans, 3);
        let out = dir.path().join("out");
        let report = dir.path().join("r.jsonl");
        let o = lacuna()
            .env(lacuna::isolate::INJECT_VAR, format!("{stage}:scan01.ply"))
            .args(["detect", s(&scans), "-o", s(&out), "--report", s(&report)])
            .args(["--jobs", "2", "--no-timings", "--no-progress"])
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{stage}: {err}");
        let line = err
            .lines()
            .find(|l| l.starts_with("error:"))
            .unwrap_or_else(|| panic!("{stage}: no error line: {err}"));
        // the indexing helper thread is joined by the detect stage
        let caught_in = if stage == "index" { "detect" } else { stage };
        assert!(
            line.contains("scan01.ply")
                && line.contains(&format!("internal error in {caught_in}"))
                && line.contains(&format!("injected panic in {stage}")),
            "{stage}: {line}"
        );
        // one line per failure, no panic message or backtrace hint
        assert!(
            !err.contains("panicked at") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        assert_eq!(files_in(&out), ["scan00.ply", "scan02.ply"], "{stage}");
        assert!(err.contains("3 files (1 failed)"), "{stage}: {err}");
        let text = std::fs::read_to_string(&report).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{stage}: {text}");
        assert!(lines[1].contains("\"error\"") && lines[1].contains("internal error"));
        assert!(!lines[0].contains("\"error\"") && !lines[2].contains("\"error\""));
        assert!(temporaries(&out).is_empty() && temporaries(dir.path()).is_empty());
    }
}

/// A running batch with its report in `dir/rep` and PLY files in `dir/out`,
/// signalled with `signal` once its report's temporary file exists.
fn signalled_batch(signal: &str) -> (tempfile::TempDir, Option<i32>, u32) {
    let dir = tempdir();
    let scans = dir.path().join("scans");
    std::fs::create_dir(&scans).unwrap();
    batch(&scans, 400);
    let (out, rep) = (dir.path().join("out"), dir.path().join("rep"));
    std::fs::create_dir(&rep).unwrap();
    let mut child = lacuna()
        .args(["detect", s(&scans), "-o", s(&out)])
        .args(["--report", s(&rep.join("r.jsonl")), "--jobs", "1"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    let started = Instant::now();
    while temporaries(&rep).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch ended before it could be signalled"
        );
        assert!(started.elapsed() < Duration::from_secs(60), "no report yet");
        std::thread::sleep(Duration::from_millis(5));
    }
    let killed = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    (dir, status.code(), pid)
}

#[test]
fn sigint_and_sigterm_leave_no_temporary_file() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let (dir, status, _) = signalled_batch(signal);
        assert_eq!(status, Some(code), "{signal}");
        for sub in ["out", "rep"] {
            let d = dir.path().join(sub);
            assert!(temporaries(&d).is_empty(), "{signal}: {:?}", files_in(&d));
        }
        assert!(!dir.path().join("rep/r.jsonl").exists(), "{signal}");
        // what was finished before the signal is whole
        for f in files_in(&dir.path().join("out")) {
            let bytes = std::fs::read(dir.path().join("out").join(&f)).unwrap();
            assert!(bytes.starts_with(b"ply\n"), "{f}");
        }
    }
}

#[test]
fn kill_9_leaves_one_named_temporary_per_folder_and_the_next_run_removes_it() {
    let (dir, status, pid) = signalled_batch("-KILL");
    assert_eq!(status, None, "killed by the signal");
    let rep = dir.path().join("rep");
    let left = temporaries(&rep);
    assert_eq!(left.len(), 1, "{left:?}");
    let (host, owner) = lacuna::io::atomic::parse_temp_name(&left[0]).expect("a named one");
    assert_eq!((host, owner), (lacuna::io::atomic::host_name(), pid));
    assert!(temporaries(&dir.path().join("out")).len() <= 1);
    // Beside it: one of another host, which the next run leaves alone.
    let foreign = write(&rep, ".lacuna-elsewhere-1-abc123.tmp", "x");
    let scan = write(dir.path(), "one.ply", plane_ply(20, 0.03));
    let o = lacuna()
        .args(["detect", s(&scan), "--report", s(&rep.join("again.json"))])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(temporaries(&rep), [".lacuna-elsewhere-1-abc123.tmp"]);
    assert!(foreign.exists());
}

/// Runs `lacuna detect ARGS`, expecting a refusal: exit status 2, one line.
fn refused(args: &[&str], want: &str) {
    let o = lacuna().arg("detect").args(args).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(want),
        "{args:?}: {err}"
    );
}

#[test]
fn no_output_may_overwrite_an_input_or_another_output() {
    let dir = tempdir();
    let d = dir.path();
    let scans = d.join("scans");
    std::fs::create_dir(&scans).unwrap();
    let inputs = batch(&scans, 2);
    let original: Vec<Vec<u8>> = inputs.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let input = s(&inputs[0]);
    let overwrite = "would overwrite the input";
    let same = "both would write the same file";
    refused(&[input, "-o", input], overwrite);
    refused(&[input, "--report", input], overwrite);
    refused(&[input, "--png", input], overwrite);
    let x = d.join("x.out");
    refused(&[input, "-o", s(&x), "--report", s(&x)], same);
    refused(&[input, "-o", s(&x), "--png", s(&x)], same);
    // a batch writing into its own folder
    refused(&[s(&scans), "-o", s(&scans)], overwrite);
    // a symbolic link to the input as the output, and a path spelt otherwise
    let link = d.join("link.ply");
    std::os::unix::fs::symlink(&inputs[0], &link).unwrap();
    refused(&[input, "-o", s(&link)], overwrite);
    let dotted = format!("{}/../scans/scan00.ply", s(&scans));
    refused(&[input, "-o", &dotted], overwrite);
    // standard output under two names
    refused(&[input, "-o", "/dev/stdout", "--report", "-"], same);
    refused(&[input, "-o", "-", "--report", "-"], "standard output");
    // a --split-by source view name colliding with another input's output
    let las = write(&scans, "site.las", common::lasfile::bytes(false));
    let ply = write(&scans, "site.source-1.ply", plane_ply(20, 0.03));
    let out = d.join("out");
    refused(
        &[s(&las), s(&ply), "-o", s(&out), "--split-by", "source"],
        same,
    );
    assert!(!out.exists() || files_in(&out).is_empty());
    // ... or overwriting that input, when the outputs go beside the inputs
    refused(
        &[s(&las), s(&ply), "-o", s(&scans), "--split-by", "source"],
        overwrite,
    );
    for (p, bytes) in inputs.iter().zip(&original) {
        assert_eq!(&std::fs::read(p).unwrap(), bytes, "{} changed", p.display());
    }
    assert_eq!(
        std::fs::read(&ply).unwrap(),
        plane_ply(20, 0.03).into_bytes()
    );
    // /dev/null takes any number of outputs
    let o = lacuna()
        .args(["detect", input, "-o", "/dev/null", "--report", "/dev/null"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_failed_single_input_leaves_no_report_and_no_temporary() {
    let dir = tempdir();
    let bad = write(
        dir.path(),
        "bad.ply",
        "ply\nformat ascii 1.0\nelement vertex 9\n",
    );
    let report = dir.path().join("r.json");
    let o = lacuna()
        .args([
            "detect",
            s(&bad),
            "--report",
            s(&report),
            "-o",
            s(&dir.path().join("o.ply")),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(files_in(dir.path()), ["bad.ply"]);
}

#[test]
fn numeric_flags_out_of_range_are_refused_in_one_line() {
    let dir = tempdir();
    let scan = write(dir.path(), "one.ply", plane_ply(12, 0.02));
    for (flag, value, names) in [
        ("--history", "0", "characterize.history"),
        ("--history", "17", "characterize.history"),
        ("--history", "4294967296", "characterize.history"),
        ("--q", "0", "characterize.q"),
        ("--pca-neighbours", "2", "characterize.pca_neighbours"),
        ("--bin-width", "0", "characterize.bin_width"),
        ("--beta", "NaN", "characterize.beta"),
        (
            "--context-radius",
            "-1",
            "characterize.context_radius_factor",
        ),
        (
            "--growth-radius",
            "inf",
            "characterize.growth_radius_factor",
        ),
        ("--weight-sigma", "0", "characterize.weight_sigma"),
        ("--flatness", "-0.1", "characterize.flatness_tolerance"),
        ("--alpha", "inf", "detect.long_edges.alpha"),
        ("--max-edge", "0", "detect.long_edges.max_edge"),
        ("--max-depth", "inf", "read.max_depth"),
        ("--threshold", "NaN", "classify.threshold"),
        ("--jobs", "0", "--jobs"),
        ("--jobs", "100000", "--jobs"),
    ] {
        let started = Instant::now();
        refused(&[s(&scan), flag, value], names);
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{flag} {value}"
        );
    }
    assert!(temporaries(dir.path()).is_empty());
}
