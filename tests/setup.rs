//! Set-up truth: what the README and Cargo.toml promise a new user on a fresh
//! machine. The stated minimum Rust version is the real minimum of the locked
//! dependency tree; the README says how to get the `lacuna` command before its
//! first example. (What the README's first command writes is checked against
//! `.gitignore` by tests/docs.rs, which runs it.)

use std::process::Command;

use serde_json::Value;

fn root() -> &'static str {
    env!("CARGO_MANIFEST_DIR")
}

fn version(v: &str) -> Vec<u64> {
    let mut parts: Vec<u64> = v
        .split('.')
        .map(|p| p.parse().unwrap_or_else(|_| panic!("rust-version {v:?}")))
        .collect();
    parts.resize(3, 0);
    parts
}

/// `cargo metadata` of the locked tree: every platform's packages if cargo can
/// list them here, else (offline, another platform's crates not downloaded) the
/// host's.
fn metadata() -> Value {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let run = |extra: &[&str]| {
        Command::new(&cargo)
            .args(["metadata", "--format-version", "1", "--locked"])
            .args(extra)
            .current_dir(root())
            .output()
            .expect("cargo runs")
    };
    let mut out = run(&[]);
    if !out.status.success() {
        let host = Command::new(std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into()))
            .arg("-vV")
            .output()
            .expect("rustc runs");
        let host = String::from_utf8_lossy(&host.stdout)
            .lines()
            .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
            .expect("rustc -vV names the host");
        out = run(&["--filter-platform", &host]);
    }
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata is JSON")
}

#[test]
fn rust_version_is_the_minimum_of_the_locked_tree() {
    let m = metadata();
    let packages = m["packages"].as_array().expect("packages");
    let ours = packages
        .iter()
        .find(|p| p["name"] == "lacuna")
        .and_then(|p| p["rust_version"].as_str())
        .expect("Cargo.toml states rust-version");
    let (needed, by) = packages
        .iter()
        .filter(|p| p["name"] != "lacuna")
        .filter_map(|p| {
            let rv = p["rust_version"].as_str()?;
            Some((
                version(rv),
                format!("{} {} ({rv})", p["name"], p["version"]),
            ))
        })
        .max()
        .expect("some dependency states its rust-version");
    assert_eq!(
        version(ours),
        needed,
        "Cargo.toml says rust-version = {ours:?}, the locked tree needs {by}"
    );
    let readme = std::fs::read_to_string(format!("{}/README.md", root())).unwrap();
    let stated = format!("Rust {ours} or newer");
    assert!(
        readme.contains(&stated),
        "the README states the same minimum: {stated:?}"
    );
}

#[test]
fn readme_says_what_lacuna_means_before_its_first_example() {
    let readme = std::fs::read_to_string(format!("{}/README.md", root())).unwrap();
    let first_use = readme
        .lines()
        .position(|l| l.trim_start().starts_with("lacuna "))
        .expect("the README has lacuna examples");
    let install = readme
        .lines()
        .position(|l| l.contains("cargo install --path ."))
        .expect("the README gives `cargo install --path .`");
    assert!(
        install < first_use,
        "`cargo install --path .` (line {}) comes before the first `lacuna` example (line {})",
        install + 1,
        first_use + 1
    );
}
