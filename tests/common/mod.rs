//! What the integration tests share: running the real `lacuna` binary (with or
//! without standard input), re-running an ignored test of the current test binary
//! in a child process, temporary folders, the samples in `data/`, small file
//! helpers. Every `tests/*.rs` that runs a binary uses this module:
//!
//! ```ignore
//! mod common;
//! use common::{run, run_ok, stderr};
//! ```
//!
//! Each test binary uses a part of it, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

pub mod images;
pub mod lasfile;

/// The `lacuna` binary built for these tests, with standard input closed (a test
/// never waits on a terminal).
pub fn lacuna() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lacuna"));
    c.stdin(Stdio::null());
    c
}

/// The folder holding the `lacuna` binary (to put on `PATH`).
pub fn bin_dir() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_lacuna"))
        .parent()
        .expect("the binary is in a folder")
}

/// Runs `lacuna ARGS`, whatever its exit status.
pub fn run(args: &[&str]) -> Output {
    lacuna().args(args).output().expect("the binary runs")
}

/// Runs `lacuna ARGS` and asserts success (the message holds its stderr).
pub fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(o.status.success(), "lacuna {args:?} failed: {}", stderr(&o));
    o
}

/// Runs `lacuna ARGS` with `input` on its standard input.
pub fn run_with_stdin(args: &[&str], input: impl AsRef<[u8]>) -> Output {
    spawn_with_stdin(lacuna().args(args), input.as_ref())
}

/// Spawns `cmd` with `input` on its standard input and waits for its output.
pub fn spawn_with_stdin(cmd: &mut Command, input: &[u8]) -> Output {
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // The child may exit before reading everything (an error): a broken pipe
    // is then expected, and its status tells the rest.
    let _ = child.stdin.take().expect("piped stdin").write_all(input);
    child.wait_with_output().expect("the binary runs")
}

/// Runs the ignored test `name` of the current test binary alone, in a child
/// process (with `input` on its standard input, and its address space limited to
/// `memory_kib` KiB when given), and asserts that it ran and passed.
pub fn run_ignored_test(name: &str, input: Option<&[u8]>, memory_kib: Option<u64>) {
    let exe = std::env::current_exe().expect("the test binary");
    let mut cmd = match memory_kib {
        Some(kib) => {
            let mut c = Command::new("sh");
            c.arg("-c")
                .arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\""))
                .arg(exe);
            c
        }
        None => Command::new(exe),
    };
    cmd.args(["--exact", name, "--ignored", "--test-threads=1"]);
    let out = match input {
        Some(bytes) => spawn_with_stdin(&mut cmd, bytes),
        None => cmd.stdin(Stdio::null()).output().expect("the child runs"),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child {name} failed: {text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("1 passed"),
        "child {name} did not run: {text}"
    );
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh temporary folder, removed when dropped.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// The path of a sample shipped in `data/`.
pub fn data(name: &str) -> String {
    format!("{}/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("the file is written");
    p
}

/// The file names in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("the folder exists")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    v.sort();
    v
}

/// A path as `&str` (the tests' paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// An ascii PLY of a flat `n x n` grid of points 1 cm apart at z = 2 with a
/// round gap of radius `gap` (metres) in the middle: one hole.
pub fn plane_ply(n: usize, gap: f64) -> String {
    let mut pts = Vec::new();
    for v in 0..n {
        for u in 0..n {
            let (x, y) = (u as f64 * 0.01, v as f64 * 0.01);
            let c = n as f64 * 0.005;
            if (x - c).hypot(y - c) >= gap {
                pts.push(format!("{x} {y} 2"));
            }
        }
    }
    format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n{}\n",
        pts.len(),
        pts.join("\n")
    )
}
