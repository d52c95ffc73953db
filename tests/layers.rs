//! The dependency rules of docs/ARCHITECTURE.md, read from the source: the
//! writers and the outcome depend on plain data only, `model` does not import
//! `classify` (no cycle), `characterize` knows `view` and `geom` only, nothing in
//! the library depends on `pipeline`, and the library never sees clap. Code after
//! `#[cfg(test)]` and comments do not count. And the integration tests run binaries
//! through `tests/common/mod.rs` only.

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The library modules `file` names (`crate::x` paths, `x` for the first
/// segment, `x::y` for two), outside comments and test modules.
fn uses(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = Vec::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let path: String = rest[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let path = path.trim_end_matches(':');
            if !path.is_empty() {
                out.push(path.to_string());
            }
            rest = &rest[i + 7..];
        }
        // `use crate::{a, b}` groups
        if let Some(group) = line.trim_start().strip_prefix("use crate::{") {
            out.extend(
                group
                    .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .filter(|s| !s.is_empty())
                    .map(str::to_string),
            );
        }
    }
    out
}

fn module_of(path: &str) -> &str {
    path.split("::").next().unwrap_or(path)
}

fn check(files: &[&str], allowed: &[&str], why: &str) {
    let mut bad = Vec::new();
    for f in files {
        let path = src().join(f);
        let mut found = Vec::new();
        if path.is_dir() {
            rust_files(&path, &mut found);
        } else {
            found.push(path);
        }
        for file in found {
            for u in uses(&file) {
                let ok = allowed
                    .iter()
                    .any(|a| u == *a || u.starts_with(&format!("{a}::")) || module_of(&u) == *a);
                if !ok {
                    bad.push(format!("{}: crate::{u}", file.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{why}:\n{}", bad.join("\n"));
}

#[test]
fn writers_depend_on_plain_outcome_data() {
    check(
        &["io/annotated_ply.rs", "io/report.rs", "outcome.rs"],
        &["outcome", "view", "config", "holes::hole", "io", "geom"],
        "the writers and the outcome reach an algorithm module",
    );
}

#[test]
fn model_does_not_import_classify() {
    check(
        &["model"],
        &[
            "model",
            "characterize",
            "outcome",
            "calibrate",
            "io",
            "view",
            "geom",
        ],
        "model imports a module above it (classify uses model)",
    );
}

#[test]
fn characterize_knows_the_view_only() {
    check(
        &["characterize"],
        &["characterize", "view", "geom"],
        "characterize reaches beyond the view",
    );
}

#[test]
fn nothing_in_the_library_depends_on_the_pipeline_or_on_clap() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    for f in files {
        let rel = f.strip_prefix(src()).unwrap().display().to_string();
        if rel == "main.rs" || rel.starts_with("cli/") {
            continue;
        }
        if rel != "pipeline.rs" && rel != "lib.rs" {
            assert!(
                !uses(&f).iter().any(|u| module_of(u) == "pipeline"),
                "{rel} depends on pipeline"
            );
        }
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(!text.contains("clap::"), "{rel} uses clap");
    }
}

#[test]
fn integration_tests_run_binaries_through_the_common_module() {
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    for e in std::fs::read_dir(&tests).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "rs") || p.ends_with("layers.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        for spawn in ["CARGO_BIN_EXE", "current_exe()"] {
            assert!(
                !text.contains(spawn),
                "{}: uses {spawn}; use tests/common/mod.rs (run, run_with_stdin, run_ignored_test)",
                p.display()
            );
        }
    }
}
