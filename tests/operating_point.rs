//! The model profile's operating point (issue #13 item 2): a class prior
//! (`--opening-prior`) and a calibrated threshold (`--model-threshold`), and the
//! whole loop through the binary: `detect --report`, `calibrate
//! --write-config` on labelled holes, `detect --config` with the calls flipped.

use serde_json::Value;

mod common;
use common::{run_ok, s, stdout, tempdir, write};

/// (input, hole id, score, class) of every scored hole of a JSON Lines report.
fn holes(report: &str) -> Vec<(String, u64, f64, String)> {
    let mut out = Vec::new();
    for line in report.lines().filter(|l| !l.trim().is_empty()) {
        let r: Value = serde_json::from_str(line).unwrap();
        let input = r["input"].as_str().unwrap().to_string();
        for h in r["views"][0]["holes"].as_array().unwrap() {
            if let Some(score) = h["score"].as_f64() {
                let class = h["class"].as_str().unwrap().to_string();
                out.push((input.clone(), h["id"].as_u64().unwrap(), score, class));
            }
        }
    }
    out
}

/// Synth scenes and their default-profile report.
fn scenes_and_report(dir: &std::path::Path) -> (Vec<String>, String) {
    let scenes = dir.join("scenes");
    run_ok(&[
        "synth",
        "--out",
        s(&scenes),
        "--seed",
        "7",
        "--count",
        "4",
        "--width",
        "128",
        "--height",
        "96",
    ]);
    let inputs: Vec<String> = (7..11)
        .map(|seed| s(&scenes.join(format!("scene-{seed:05}.exr"))).to_string())
        .collect();
    let rep = dir.join("r.jsonl");
    let mut args: Vec<&str> = vec!["detect", "--no-timings", "--report"];
    let rep_s = s(&rep);
    args.push(rep_s);
    args.extend(inputs.iter().map(String::as_str));
    run_ok(&args);
    (inputs, std::fs::read_to_string(&rep).unwrap())
}

#[test]
fn calibrate_write_config_moves_the_default_profiles_threshold_and_detect_flips_calls() {
    let dir = tempdir();
    let (inputs, report) = scenes_and_report(dir.path());
    let mut h = holes(&report);
    assert!(h.len() >= 6, "{} scored holes", h.len());
    h.sort_by(|a, b| a.2.total_cmp(&b.2));
    // Label the holes so that the classes separate well above the model's 0.5:
    // the upper half of the holes called artifact are artifacts, everything below
    // them openings. The calibrated threshold (the midpoint of the gap) then lies
    // above 0.5, and the lower half of today's artifacts must become openings.
    let called: Vec<usize> = (0..h.len()).filter(|&i| h[i].3 == "artifact").collect();
    assert!(called.len() >= 2, "{h:?}");
    let first_artifact = called[called.len() / 2];
    let mut labels = String::from("input\tview\thole\tlabel\n");
    for (i, (input, id, _, _)) in h.iter().enumerate() {
        let label = if i >= first_artifact {
            "artifact"
        } else {
            "opening"
        };
        labels += &format!("{input}\t\t{id}\t{label}\n");
    }
    let labels = write(dir.path(), "labels.tsv", labels);
    let cfg = dir.path().join("cfg.json");
    let rep = dir.path().join("r.jsonl");
    let o = run_ok(&[
        "calibrate",
        s(&rep),
        "--labels",
        s(&labels),
        "--write-config",
        s(&cfg),
    ]);
    // the midpoint as calibrate computes it (lowest opening + half the gap)
    let (lo, hi) = (h[first_artifact - 1].2, h[first_artifact].2);
    let expected = lo + (hi - lo) / 2.0;
    assert!(expected > 0.5, "{expected}");
    assert!(
        stdout(&o).contains(&format!("threshold {expected}")),
        "{}",
        stdout(&o)
    );
    let config: Value = serde_json::from_slice(&std::fs::read(&cfg).unwrap()).unwrap();
    assert_eq!(config["classify"]["profile"], "model");
    // Written and read back exactly (serde_json's `float_roundtrip`: without it
    // a float may be read one unit in the last place off).
    let written = config["classify"]["model_threshold"].as_f64().unwrap();
    assert_eq!(written, expected);

    let rep2 = dir.path().join("r2.jsonl");
    let mut args: Vec<String> = ["detect", "--no-timings", "--config"]
        .map(String::from)
        .to_vec();
    args.extend([s(&cfg).to_string(), "--report".into(), s(&rep2).to_string()]);
    args.extend(inputs.iter().cloned());
    run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    // The binary read the config's threshold exactly (the report's parameters).
    let text = std::fs::read_to_string(&rep2).unwrap();
    let first: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(
        first["params"]["classify"]["model_threshold"].as_f64(),
        Some(expected)
    );
    let after = holes(&std::fs::read_to_string(&rep2).unwrap());
    let mut after_sorted = after.clone();
    after_sorted.sort_by(|a, b| a.2.total_cmp(&b.2));
    let mut flipped = 0;
    for (before, now) in h.iter().zip(&after_sorted) {
        assert_eq!((&before.0, before.1), (&now.0, now.1));
        assert_eq!(before.2, now.2, "the threshold does not change the score");
        let want = if now.2 > expected {
            "artifact"
        } else {
            "opening"
        };
        assert_eq!(now.3, want, "{now:?}");
        flipped += usize::from(before.3 != now.3);
    }
    assert!(flipped >= 1, "no call flipped: {after:?}");
    // Every labelled hole is now called its label.
    for (i, now) in after_sorted.iter().enumerate() {
        let label = if i >= first_artifact {
            "artifact"
        } else {
            "opening"
        };
        assert_eq!(now.3, label);
    }
}

/// The report of `detect --opening-prior PRIOR` on `inputs`.
fn report_with_prior(inputs: &[String], prior: f64) -> String {
    let prior = prior.to_string();
    let mut args = vec!["detect", "--no-timings", "--opening-prior", &prior];
    args.extend(["--report", "-"]);
    args.extend(inputs.iter().map(String::as_str));
    stdout(&run_ok(&args))
}

#[test]
fn an_opening_prior_moves_the_log_odds_by_its_logit() {
    let dir = tempdir();
    let (inputs, report) = scenes_and_report(dir.path());
    let base = holes(&report);
    let logit = |p: f64| (p / (1.0 - p)).ln();
    let artifacts =
        |h: &[(String, u64, f64, String)]| h.iter().filter(|h| h.3 == "artifact").count();
    let mut called = Vec::new();
    for prior in [0.1f64, 0.9] {
        let text = report_with_prior(&inputs, prior);
        let now = holes(&text);
        assert_eq!(now.len(), base.len());
        let shift = ((1.0 - prior) / prior).ln();
        for (b, n) in base.iter().zip(&now) {
            let moved = logit(n.2) - logit(b.2);
            // Scores far in the tails lose precision in the logit.
            if b.2 > 1e-9 && b.2 < 1.0 - 1e-9 {
                assert!((moved - shift).abs() < 1e-6, "{b:?} -> {n:?}");
            }
            assert_eq!(n.3, if n.2 > 0.5 { "artifact" } else { "opening" });
        }
        let r: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
        assert_eq!(
            r["params"]["classify"]["opening_prior"].as_f64(),
            Some(prior)
        );
        called.push(artifacts(&now));
    }
    // A prior of 0.1 calls more artifacts than none, 0.9 fewer.
    let (none, more, fewer) = (artifacts(&base), called[0], called[1]);
    assert!(
        more >= none && none >= fewer && more > fewer,
        "{fewer} {none} {more}"
    );
}

#[test]
fn bad_priors_and_thresholds_are_one_line_errors() {
    for (flag, value) in [
        ("--opening-prior", "0"),
        ("--opening-prior", "1"),
        ("--opening-prior", "1.5"),
        ("--model-threshold", "NaN"),
    ] {
        let o = common::run(&[
            "detect",
            "--report",
            "-",
            &common::data("dragonStandRight_48.ply"),
            flag,
            value,
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        let e = common::stderr(&o);
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(e.contains("classify."), "{e}");
    }
}
