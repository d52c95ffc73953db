//! The docs cannot go stale silently: every shell block of README.md and docs/*.md
//! that uses the samples of `data/` is run here, with the binary under test as
//! `lacuna` (and as `cargo run --release --`), in a scratch copy of the repository's
//! `data/` and `docs/`.
//!
//! Rules, for whoever writes docs:
//! * A fenced block whose info string is `sh`, `bash` or `shell` and which
//!   mentions `data/` is run with `bash -e -o pipefail`; it must exit 0. Other
//!   `cargo` lines in it (`cargo test`, `cargo build`) are left out.
//! * A block that cannot run from a clone (it needs `../shared`, the network, a
//!   release build, Python packages) opts out with this line just above its fence:
//!   `<!-- docs-test: skip (needs ../shared) -->` (the reason is free text). A block
//!   that mentions `data/` together with `../shared` and does not opt out fails.
//! * `<!-- docs-test: stderr of the block above -->` above a `text` block: each of its
//!   lines must appear on the standard error of the last block run (a final
//!   `, 0.03 s` wall time is not compared).
//! * Files a block creates inside the clone must be covered by `.gitignore`; files it
//!   rewrites (the pictures of docs/images) must come out byte-identical to the
//!   committed ones: regenerate and commit them with the code that changes them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const MARK: &str = "<!-- docs-test:";

struct Block {
    /// `README.md:18`.
    place: String,
    info: String,
    text: String,
    /// The `docs-test` marker just above the fence, if any.
    marker: Option<String>,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn doc_files() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

fn blocks(path: &Path) -> Vec<Block> {
    let name = path.strip_prefix(root()).unwrap().display().to_string();
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    let mut last_line = "";
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if let Some(rest) = t.strip_prefix("```") {
            match open.take() {
                Some(b) => out.push(b),
                None => {
                    let marker = last_line.trim();
                    open = Some(Block {
                        place: format!("{name}:{}", i + 1),
                        info: rest.trim().to_string(),
                        text: String::new(),
                        marker: marker
                            .strip_prefix(MARK)
                            .map(|m| m.trim_end_matches("-->").trim().to_string()),
                    });
                }
            }
        } else if let Some(b) = open.as_mut() {
            b.text.push_str(line);
            b.text.push('\n');
        }
        if !t.is_empty() {
            last_line = line;
        }
    }
    assert!(open.is_none(), "{name}: a code fence is not closed");
    out
}

fn is_shell(b: &Block) -> bool {
    matches!(b.info.as_str(), "sh" | "bash" | "shell")
}

fn skipped(b: &Block) -> bool {
    b.marker.as_deref().is_some_and(|m| m.starts_with("skip"))
}

/// The block as a script: `cargo run --release --` is `lacuna`, other `cargo`
/// lines are left out.
fn script(b: &Block) -> String {
    b.text
        .lines()
        .map(|l| {
            let l = l.replace("cargo run --release --", "lacuna");
            if l.trim_start().starts_with("cargo ") {
                format!("# (left out by tests/docs.rs) {l}")
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), &dest).unwrap();
        }
    }
}

/// Every file below `dir`, relative, with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Whether `.gitignore` covers `rel` (a path relative to the root): enough of
/// git's rules for the patterns we write (anchored `/name`, globs, `dir/`).
fn ignored(rel: &str) -> bool {
    let text = std::fs::read_to_string(root().join(".gitignore")).unwrap();
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .any(|pat| {
            let dir_only = pat.ends_with('/');
            let pat = pat.trim_end_matches('/');
            let anchored = pat.starts_with('/') || pat.contains('/');
            let pattern = glob::Pattern::new(pat.trim_start_matches('/')).unwrap();
            let parts: Vec<&str> = rel.split('/').collect();
            (0..parts.len()).any(|i| {
                // a match on a leading folder covers everything below it
                let prefix = parts[..=i].join("/");
                let whole = i + 1 == parts.len();
                if dir_only && whole {
                    return false;
                }
                if anchored {
                    pattern.matches(&prefix)
                } else {
                    pattern.matches(parts[i])
                }
            })
        })
}

/// Runs one block in a scratch clone; returns its stderr, or the failures.
fn run_block(b: &Block, failures: &mut Vec<String>) -> String {
    let dir = common::tempdir();
    copy_dir(&root().join("data"), &dir.path().join("data"));
    copy_dir(&root().join("docs"), &dir.path().join("docs"));
    let before = snapshot(dir.path());
    let path = std::env::join_paths(std::iter::once(common::bin_dir().to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    let out = Command::new("bash")
        .args(["-e", "-o", "pipefail", "-c", &script(b)])
        .current_dir(dir.path())
        .env("PATH", path)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("bash runs");
    let err = common::stderr(&out);
    if !out.status.success() {
        failures.push(format!(
            "{}: the block fails ({}):\n{err}",
            b.place, out.status
        ));
        return err;
    }
    for (rel, bytes) in snapshot(dir.path()) {
        match before.get(&rel) {
            None if !ignored(&rel) => failures.push(format!(
                "{}: writes {rel}, which .gitignore does not cover",
                b.place
            )),
            Some(old) if *old != bytes && rel.starts_with("docs/") => failures.push(format!(
                "{}: writes a different {rel} than the committed one: run the block and commit the result",
                b.place
            )),
            _ => {}
        }
    }
    err
}

/// `line` with a final `, 0.03 s` cut off.
fn without_wall_time(line: &str) -> &str {
    match line.rsplit_once(", ") {
        Some((head, t)) if t.ends_with(" s") => head,
        _ => line,
    }
}

#[test]
fn every_command_block_on_data_runs() {
    let mut failures = Vec::new();
    let mut ran = Vec::new();
    for file in doc_files() {
        let mut last_stderr: Option<String> = None;
        for b in blocks(&file) {
            if b.marker.as_deref().is_some_and(|m| m.starts_with("stderr")) {
                let Some(err) = &last_stderr else {
                    failures.push(format!("{}: no block ran above this stderr", b.place));
                    continue;
                };
                for want in b.text.lines().filter(|l| !l.trim().is_empty()) {
                    let want = without_wall_time(want);
                    if !err.lines().any(|l| without_wall_time(l) == want) {
                        failures.push(format!(
                            "{}: expected on stderr: {want}\ngot:\n{err}",
                            b.place
                        ));
                    }
                }
                continue;
            }
            if !is_shell(&b) || !b.text.contains("data/") || skipped(&b) {
                continue;
            }
            if b.text.contains("../shared") || b.text.contains("/work/shared") {
                failures.push(format!(
                    "{}: uses ../shared; put `{MARK} skip (needs ../shared) -->` above it",
                    b.place
                ));
                continue;
            }
            last_stderr = Some(run_block(&b, &mut failures));
            ran.push(b.place);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(
        ran.iter().any(|p| p.starts_with("README.md")) && ran.len() >= 3,
        "too few blocks found, the parser may be broken: {ran:?}"
    );
}

#[test]
fn the_gitignore_check_reads_patterns_like_git() {
    assert!(ignored("dragon.json"));
    assert!(ignored("target/debug/lacuna"));
    assert!(ignored("x/y.tmp"));
    assert!(!ignored("docs/images/new.png"));
    assert!(!ignored("sub/dragon.json"), "anchored to the root");
}

/// The `"key": scalar` lines at nesting depth `depth` (root object = 1) of a JSONC
/// example; comments stripped, objects, arrays and `...` left out.
fn example_scalars(text: &str, depth: usize) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::new();
    let mut level = 0usize;
    for line in text.lines() {
        let code = line.split(" //").next().unwrap_or("").trim();
        if level == depth
            && let Some((key, value)) = code.split_once("\": ")
            && let Some(key) = key.strip_prefix('"')
            && let Ok(v) = serde_json::from_str::<serde_json::Value>(value.trim_end_matches(','))
            && !v.is_object()
            && !v.is_array()
        {
            out.push((key.to_string(), v));
        }
        for c in code.chars() {
            match c {
                '{' | '[' => level += 1,
                '}' | ']' => level = level.saturating_sub(1),
                _ => {}
            }
        }
    }
    out
}

#[test]
fn the_report_example_shows_the_real_view_fields() {
    let mut checked = 0;
    for file in doc_files() {
        for b in blocks(&file) {
            let Some(input) = b
                .marker
                .as_deref()
                .and_then(|m| m.strip_prefix("view fields of "))
            else {
                continue;
            };
            let o = common::run_ok(&[
                "detect",
                &common::data(input.trim_start_matches("data/")),
                "--report",
                "-",
                "--no-timings",
            ]);
            let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let view = &report["views"][0];
            let fields = example_scalars(&b.text, 3);
            assert!(
                fields.len() >= 10,
                "{}: too few view fields read: {fields:?}",
                b.place
            );
            for (key, shown) in fields {
                assert_eq!(view[&key], shown, "{}: \"{key}\" of {input}", b.place);
                checked += 1;
            }
        }
    }
    assert!(checked > 0, "no report example is marked");
}

#[test]
fn every_input_flag_is_in_inputs_md() {
    let help = common::stdout(&common::run_ok(&["detect", "--help"]));
    let inputs = std::fs::read_to_string(root().join("docs/INPUTS.md")).unwrap();
    let section = help
        .split("\nInput:\n")
        .nth(1)
        .expect("an Input section in the help")
        .split("\n\n")
        .next()
        .unwrap();
    let flags: Vec<&str> = section
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|w| w.starts_with("--"))
        .collect();
    assert!(flags.len() >= 10, "{flags:?}");
    for f in flags {
        // the flag as a whole word: `--fx` does not count for `--fx-file`
        let named = inputs.match_indices(f).any(|(i, _)| {
            !inputs[i + f.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '-')
        });
        assert!(named, "docs/INPUTS.md does not document {f}");
    }
}

/// Issue 16 item 5: two statements the docs once got wrong stay right: the
/// errors section of ARCHITECTURE.md says the annotated PLY is streamed (it
/// said "PLY bytes are encoded completely before the atomic write"), and the
/// README no longer calls the picture labels illustrative (PICTURES.md says
/// which of them are judged).
#[test]
fn corrected_statements_stay_corrected() {
    let read = |f: &str| std::fs::read_to_string(root().join(f)).unwrap();
    let arch = read("docs/ARCHITECTURE.md");
    let errors = arch
        .split("\n## Errors\n")
        .nth(1)
        .expect("ARCHITECTURE.md has an Errors section");
    assert!(
        errors.contains("streamed to") && !errors.contains("encoded completely"),
        "ARCHITECTURE.md, Errors: the PLY is streamed to a temporary file"
    );
    let readme = read("README.md");
    assert!(
        !readme.contains("illustrative"),
        "README.md: the picture labels are judged (docs/PICTURES.md), not illustrative"
    );
    assert!(read("docs/PICTURES.md").contains("judged"));
}
