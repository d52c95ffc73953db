//! Batch runs through the real binary: folders, list files (also on standard
//! input), shards, the final summary line and output naming.

use std::path::Path;

mod common;
use common::{files_in as outputs, run_with_stdin};

fn plane(n: usize, gap: f64) -> String {
    common::plane_ply(n, gap)
}

fn make_batch(dir: &Path, n: usize) {
    for i in 0..n {
        std::fs::write(
            dir.join(format!("scan{i:02}.ply")),
            plane(30, 0.05 + 0.01 * i as f64),
        )
        .unwrap();
    }
    std::fs::write(dir.join("README.txt"), "not an input").unwrap();
}

#[test]
fn a_folder_is_its_range_files_and_the_summary_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let scans = dir.path().join("scans");
    std::fs::create_dir(&scans).unwrap();
    make_batch(&scans, 4);
    let out = dir.path().join("out");
    let o = run_with_stdin(
        &[
            "detect",
            scans.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        "",
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        outputs(&out),
        ["scan00.ply", "scan01.ply", "scan02.ply", "scan03.ply"]
    );
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("4 files (0 failed), 4 views, 4 holes"),
        "{last}"
    );
    assert!(
        !err.contains('\u{1b}'),
        "no progress bar when stderr is not a terminal"
    );
}

#[test]
fn shards_split_a_list_from_standard_input_without_overlap() {
    let dir = tempfile::tempdir().unwrap();
    make_batch(dir.path(), 5);
    let list: String = (0..5)
        .map(|i| format!("{}\n", dir.path().join(format!("scan{i:02}.ply")).display()))
        .collect();
    let mut all = Vec::new();
    for k in 1..=2 {
        let out = dir.path().join(format!("out{k}"));
        let shard = format!("{k}/2");
        let o = run_with_stdin(
            &[
                "detect",
                "--list",
                "-",
                "--shard",
                &shard,
                "-o",
                out.to_str().unwrap(),
            ],
            format!("# five scans\n{list}"),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        all.extend(outputs(&out));
    }
    assert_eq!(
        all,
        [
            "scan00.ply",
            "scan02.ply",
            "scan04.ply",
            "scan01.ply",
            "scan03.ply"
        ]
    );
}

#[test]
fn bad_batch_arguments_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let pattern = format!("{}/*.ply", dir.path().display());
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let notes = dir.path().join("notes");
    std::fs::create_dir(&notes).unwrap();
    std::fs::write(notes.join("README.txt"), "not an input").unwrap();
    let (empty, notes) = (empty.to_str().unwrap(), notes.to_str().unwrap());
    let empty_msg =
        format!("{empty}: the folder holds no input file (it is empty; inputs end in .ply");
    let notes_msg = format!("{notes}: the folder holds no input file (1 other entry;");
    for (args, expect) in [
        (vec!["detect"], "no input"),
        (vec!["detect", empty], empty_msg.as_str()),
        (vec!["detect", notes, "x.ply"], notes_msg.as_str()),
        (vec!["detect", pattern.as_str()], "matches no file"),
        (vec!["detect", "x.ply", "--shard", "3/2"], "--shard"),
        (vec!["detect", "-", "--list", "-"], "standard input"),
    ] {
        let o = run_with_stdin(&args, "");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(expect),
            "{args:?}: expected '{expect}' in {err}"
        );
    }
}

/// Issue 12 item 7: the report's form follows its extension, never the number
/// of inputs: a shard holding one input still writes one line to `.jsonl`.
#[test]
fn report_form_follows_the_extension_not_the_number_of_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let scans = dir.path().join("scans");
    std::fs::create_dir(&scans).unwrap();
    make_batch(&scans, 2);
    let one = scans.join("scan00.ply");
    let one = one.to_str().unwrap();
    let dir_arg = scans.to_str().unwrap();
    let lines_of = |args: &[&str], report: &str| -> Vec<String> {
        let path = dir.path().join(report);
        let mut a = args.to_vec();
        a.extend(["--report", path.to_str().unwrap(), "--no-timings"]);
        let o = run_with_stdin(&a, "");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&path)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    for ext in ["jsonl", "ndjson", "JSONL"] {
        let single = lines_of(&["detect", one], &format!("one.{ext}"));
        assert_eq!(single.len(), 1, "{ext}: {single:?}");
        serde_json::from_str::<serde_json::Value>(&single[0]).unwrap();
        let shard = lines_of(
            &["detect", dir_arg, "--shard", "1/2"],
            &format!("shard.{ext}"),
        );
        assert_eq!(shard.len(), 1, "{ext}");
        assert_eq!(
            lines_of(&["detect", dir_arg], &format!("all.{ext}")).len(),
            2
        );
    }
    // `.json` is pretty-printed, for one input or several
    for (args, inputs) in [(vec!["detect", one], 1), (vec!["detect", dir_arg], 2)] {
        let pretty = lines_of(&args, "r.json");
        assert!(pretty.len() > 20 && pretty[0] == "{", "{:?}", &pretty[..2]);
        let text = pretty.join("\n");
        let docs = lacuna::io::report::parse_reports(&text).unwrap();
        assert_eq!(docs.len(), inputs);
    }
    // standard output: JSON Lines
    let o = run_with_stdin(&["detect", one, "--report", "-", "--no-timings"], "");
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 1);
}

/// A read-only output folder is found before the first input is processed:
/// nothing is read, no summary line is printed and the report is not written.
/// As root, `chmod` does not stop writes, so the folder is Linux's sysfs root,
/// which refuses new files to everyone.
#[cfg(target_os = "linux")]
#[test]
fn a_read_only_output_folder_stops_the_batch_before_the_first_input() {
    let sys = Path::new("/sys");
    if !sys.is_dir() || tempfile::tempfile_in(sys).is_ok() {
        eprintln!("skipped: /sys is missing or writable here");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    make_batch(dir.path(), 3);
    let report = dir.path().join("batch.jsonl");
    let o = common::run(&[
        "detect",
        dir.path().to_str().unwrap(),
        "-o",
        "/sys/",
        "--report",
        report.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("/sys") && err.contains("cannot write"),
        "{err}"
    );
    assert!(!err.contains("scan00"), "an input was processed: {err}");
    assert!(!report.exists(), "the report was written");
    // A writable folder runs the same batch.
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let o = common::run(&[
        "detect",
        dir.path().to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(outputs(&out).len(), 3);
}

/// Issue 16 item 3: `-o name.ply` or `--png name.png` with several inputs is an
/// error that writes nothing (not a new folder called `name.ply`), while `-o
/// out` (no extension) still makes a folder.
#[test]
fn an_output_file_name_with_several_inputs_is_an_error() {
    let dir = common::tempdir();
    make_batch(dir.path(), 2);
    let scans = dir.path().join("scan00.ply");
    let other = dir.path().join("scan01.ply");
    for (flag, name) in [("-o", "name.ply"), ("--png", "name.png")] {
        let target = dir.path().join(name);
        let o = common::run(&[
            "detect",
            common::s(&scans),
            common::s(&other),
            flag,
            common::s(&target),
        ]);
        let err = common::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("several inputs need {flag} to name a folder")),
            "{err}"
        );
        assert!(!target.exists(), "{flag} {name} was created");
    }
    let out = dir.path().join("out");
    common::run_ok(&[
        "detect",
        common::s(&scans),
        common::s(&other),
        "-o",
        common::s(&out),
    ]);
    assert_eq!(outputs(&out), ["scan00.ply", "scan01.ply"]);
}

/// Issue 16 item 3: a folder written by `lacuna synth` is given to `detect` as
/// it is: its label images (`NAME.labels.pgm`) are no inputs, and the depth map
/// and the points of one scene (`NAME.exr`, `NAME.ply`) write `NAME.exr.ply`
/// and `NAME.ply.ply` (PNGs likewise) instead of being refused as a clash; the
/// report then scores with `lacuna eval`. The same file name in two folders is
/// still refused, naming the output.
#[test]
fn a_synth_folder_is_detected_as_it_is() {
    let dir = common::tempdir();
    let scenes = dir.path().join("scenes");
    let s = common::s(&scenes);
    common::run_ok(&[
        "synth", "--out", s, "--count", "2", "--width", "64", "--height", "48",
    ]);
    let out = dir.path().join("out");
    let report = dir.path().join("r.jsonl");
    let o = common::run_ok(&[
        "detect",
        s,
        "-o",
        common::s(&out),
        "--png",
        common::s(&out),
        "--report",
        common::s(&report),
    ]);
    let err = common::stderr(&o);
    assert!(!err.contains("labels.pgm"), "a label image was read: {err}");
    assert!(
        err.lines()
            .last()
            .unwrap()
            .starts_with("4 files (0 failed)"),
        "{err}"
    );
    let mut expected = Vec::new();
    for scene in ["scene-00000", "scene-00001"] {
        for ext in ["exr.ply", "exr.png", "ply.ply", "ply.png"] {
            expected.push(format!("{scene}.{ext}"));
        }
    }
    assert_eq!(outputs(&out), expected);
    let eval = common::run_ok(&["eval", "--data", s, "--reports", common::s(&report)]);
    let table = common::stdout(&eval);
    assert!(
        table.contains("== exr: 2 scenes") && table.contains("== ply: 2 scenes"),
        "{table}"
    );

    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for d in [&a, &b] {
        std::fs::create_dir(d).unwrap();
        std::fs::write(d.join("x.ply"), plane(30, 0.05)).unwrap();
    }
    let o = common::run(&[
        "detect",
        common::s(&a.join("x.ply")),
        common::s(&b.join("x.ply")),
        "-o",
        common::s(&dir.path().join("o2")),
    ]);
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("two inputs would write the same output name 'x.ply'"),
        "{err}"
    );
}
