//! Output planning: before anything is read or written, every output of a run
//! (`-o`, `--report`, `--png`, `--fill`, per input and, with `--split-by source`,
//! per view name) is resolved and checked against every input and every other
//! output. A run that would overwrite one of its inputs, or write two outputs to
//! the same file, is refused as a whole (exit status 2).
//!
//! Files are compared by identity, not by spelling: an existing file by its
//! device and inode (so symbolic and hard links to an input are caught), a file
//! still to be created by its canonical folder and name. Standard output (`-`) is
//! the file descriptor 1's identity, so `-o /dev/stdout --report -` is refused
//! like `-o - --report -`. `/dev/null` may take any number of outputs.
//!
//! ```
//! use lacuna::plan::{Planned, check};
//! use lacuna::io::Input;
//! let dir = tempfile::tempdir().unwrap();
//! let scan = dir.path().join("scan.ply");
//! std::fs::write(&scan, "ply\n").unwrap();
//! let inputs = [Input::Path(scan.clone())];
//! let same = [Planned::file("-o", &scan)];
//! let e = check(&inputs, &same).unwrap_err();
//! assert!(e.to_string().contains("would overwrite the input"), "{e}");
//! let other = [Planned::file("-o", dir.path().join("out.ply"))];
//! check(&inputs, &other).unwrap();
//! ```

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::io::Input;

/// One output of a run, as planned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Planned {
    /// The flag that asked for it (`-o`, `--report`, ...), for messages.
    pub flag: &'static str,
    /// Where it goes.
    pub target: PlannedTarget,
    /// With `--split-by source`, an input with several views writes
    /// `<stem>.source-<id>.<ext>` beside this path instead.
    pub views: bool,
}

/// Where a planned output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlannedTarget {
    /// Standard output.
    Stdout,
    /// A file path.
    File(PathBuf),
}

impl Planned {
    /// A file output without view names.
    pub fn file(flag: &'static str, path: impl Into<PathBuf>) -> Planned {
        Planned {
            flag,
            target: PlannedTarget::File(path.into()),
            views: false,
        }
    }
}

/// Why the outputs of a run were refused.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlanError {
    /// An output is one of the inputs.
    #[error("{flag} {output}: would overwrite the input {input}; choose another output")]
    OverwritesInput {
        /// The output's flag.
        flag: &'static str,
        /// The output as planned.
        output: String,
        /// The input.
        input: String,
    },
    /// Two outputs are the same file.
    #[error("{flag} {output} and {other_flag} {other}: both would write the same file")]
    SameOutput {
        /// The first output's flag.
        flag: &'static str,
        /// The first output.
        output: String,
        /// The second output's flag.
        other_flag: &'static str,
        /// The second output.
        other: String,
    },
}

/// What a file is, for comparisons.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Identity {
    /// An existing file: device and inode (links followed).
    Inode(u64, u64),
    /// A file still to be created: canonical folder and name.
    Path(PathBuf),
}

fn display(t: &PlannedTarget) -> String {
    match t {
        PlannedTarget::Stdout => "-".into(),
        PlannedTarget::File(p) => p.display().to_string(),
    }
}

#[cfg(unix)]
fn inode(m: &std::fs::Metadata) -> Identity {
    use std::os::unix::fs::MetadataExt;
    Identity::Inode(m.dev(), m.ino())
}

#[cfg(not(unix))]
fn inode(_: &std::fs::Metadata) -> Identity {
    Identity::Path(PathBuf::new())
}

/// The identity of `path`: its inode when it exists, else its canonical folder
/// joined with its name (lexically absolute when the folder does not exist yet).
fn identity(path: &Path) -> Identity {
    if cfg!(unix)
        && let Ok(m) = std::fs::metadata(path)
    {
        return inode(&m);
    }
    if let Ok(c) = std::fs::canonicalize(path) {
        return Identity::Path(c);
    }
    let name = path.file_name().map(PathBuf::from).unwrap_or_default();
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(&parent)
        .or_else(|_| std::path::absolute(&parent))
        .unwrap_or(parent);
    Identity::Path(dir.join(name))
}

/// The identity of standard output (file descriptor 1).
fn stdout_identity() -> Identity {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        if let Ok(fd) = std::io::stdout().as_fd().try_clone_to_owned()
            && let Ok(m) = std::fs::File::from(fd).metadata()
        {
            return inode(&m);
        }
    }
    Identity::Path(PathBuf::from("<standard output>"))
}

fn is_dev_null(id: &Identity) -> bool {
    *id == identity(Path::new("/dev/null"))
}

fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Whether `name` is `<stem>.source-<digits>.<ext>`, a view-named output of `base`.
fn is_view_name(base: &Path, name: &str) -> bool {
    let (Some(stem), Some(ext)) = (base.file_stem(), base.extension()) else {
        return false;
    };
    let (stem, ext) = (stem.to_string_lossy(), ext.to_string_lossy());
    name.strip_prefix(&*stem)
        .and_then(|r| r.strip_prefix(".source-"))
        .and_then(|r| r.strip_suffix(&*ext))
        .and_then(|r| r.strip_suffix('.'))
        .is_some_and(|id| !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()))
}

/// A file of a folder: its name, the output it is (none: an input), its path.
type Entry<'a> = (String, Option<&'a Planned>, &'a Path);

/// Checks the planned outputs of a run against its inputs and each other.
pub fn check(inputs: &[Input], outputs: &[Planned]) -> Result<(), PlanError> {
    let mut input_ids: HashMap<Identity, &Path> = HashMap::new();
    for i in inputs {
        if let Input::Path(p) = i {
            input_ids.insert(identity(p), p);
        }
    }
    let stdout = stdout_identity();
    let mut seen: HashMap<Identity, &Planned> = HashMap::new();
    for o in outputs {
        let id = match &o.target {
            PlannedTarget::Stdout => stdout.clone(),
            PlannedTarget::File(p) => identity(p),
        };
        if let Some(input) = input_ids.get(&id) {
            return Err(PlanError::OverwritesInput {
                flag: o.flag,
                output: display(&o.target),
                input: input.display().to_string(),
            });
        }
        if is_dev_null(&id) {
            continue;
        }
        if let Some(first) = seen.get(&id) {
            return Err(PlanError::SameOutput {
                flag: first.flag,
                output: display(&first.target),
                other_flag: o.flag,
                other: display(&o.target),
            });
        }
        seen.insert(id, o);
    }
    // View-named outputs: `<stem>.source-<id>.<ext>` must be no input and no
    // other output. Files are grouped by folder identity first (one look-up per
    // folder), so a batch of thousands stays fast.
    if !outputs.iter().any(|o| o.views) {
        return Ok(());
    }
    let mut folder_ids: HashMap<&Path, Identity> = HashMap::new();
    let mut by_folder: HashMap<Identity, Vec<Entry<'_>>> = HashMap::new();
    let files = inputs
        .iter()
        .filter_map(|i| match i {
            Input::Path(p) => Some((p.as_path(), None)),
            Input::Stdin => None,
        })
        .chain(outputs.iter().filter_map(|o| match &o.target {
            PlannedTarget::File(p) => Some((p.as_path(), Some(o))),
            PlannedTarget::Stdout => None,
        }));
    for (path, output) in files {
        let parent = parent_of(path);
        let dir = folder_ids
            .entry(parent)
            .or_insert_with(|| identity(parent))
            .clone();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        by_folder.entry(dir).or_default().push((name, output, path));
    }
    for o in outputs.iter().filter(|o| o.views) {
        let PlannedTarget::File(base) = &o.target else {
            continue;
        };
        let dir = folder_ids
            .get(parent_of(base))
            .cloned()
            .unwrap_or_else(|| identity(parent_of(base)));
        let views = || {
            let stem = base.file_stem().unwrap_or_default().to_string_lossy();
            let ext = base.extension().unwrap_or_default().to_string_lossy();
            format!("{} (views {stem}.source-<id>.{ext})", base.display())
        };
        for (name, other, path) in by_folder.get(&dir).into_iter().flatten() {
            if !is_view_name(base, name) {
                continue;
            }
            return Err(match other {
                None => PlanError::OverwritesInput {
                    flag: o.flag,
                    output: views(),
                    input: path.display().to_string(),
                },
                Some(other) => PlanError::SameOutput {
                    flag: o.flag,
                    output: views(),
                    other_flag: other.flag,
                    other: path.display().to_string(),
                },
            });
        }
    }
    Ok(())
}
