//! Output files appear whole or not at all: write to a temporary file in the
//! target folder, then rename it over the target.

use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Where an output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A file, written atomically.
    Path(PathBuf),
    /// Standard output (`-`).
    Stdout,
}

impl Target {
    /// `-` is standard output, anything else a path.
    pub fn parse(s: &str) -> Target {
        if s == "-" {
            Target::Stdout
        } else {
            Target::Path(PathBuf::from(s))
        }
    }
}

/// Why an output could not be written. Display names the file.
#[derive(Debug, Error)]
#[error("{path}: cannot write: {source}")]
pub struct WriteError {
    /// The output file (`-` for standard output).
    pub path: String,
    /// The underlying error.
    pub source: std::io::Error,
}

/// Writes `bytes` to `target`: for a path, through a temporary file in the same
/// folder renamed over the target, so a reader never sees a partial file.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("out.txt");
/// let target = lacuna::io::atomic::Target::Path(path.clone());
/// lacuna::io::atomic::write_atomic(&target, b"hello").unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello");
/// ```
pub fn write_atomic(target: &Target, bytes: &[u8]) -> Result<(), WriteError> {
    match target {
        Target::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)
                .and_then(|_| out.flush())
                .map_err(|source| WriteError {
                    path: "-".into(),
                    source,
                })
        }
        Target::Path(path) => write_file(path, bytes).map_err(|source| WriteError {
            path: path.display().to_string(),
            source,
        }),
    }
}

/// How an output path is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A regular file (or a new one): written to a temporary file beside it and
    /// renamed over it. Symbolic links are followed, so the link stays a link.
    Replace(PathBuf),
    /// A device, FIFO or socket (`/dev/null`, `/dev/stdout`, a named pipe): written
    /// in place, since renaming over it would replace it with a regular file.
    InPlace(PathBuf),
}

/// Decides how `path` is written; refuses folders.
pub fn destination(path: &Path) -> std::io::Result<Destination> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "is a folder",
        )),
        Ok(m) if m.is_file() => Ok(Destination::Replace(std::fs::canonicalize(path)?)),
        Ok(_) => Ok(Destination::InPlace(path.to_path_buf())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Ok(Destination::Replace(path.to_path_buf()))
        }
        Err(e) => Err(e),
    }
}

/// A temporary file in the folder of `path`, to be [`publish`]ed over it.
pub fn temporary_beside(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    tempfile::Builder::new()
        .prefix(".lacuna-")
        .suffix(".tmp")
        .tempfile_in(dir)
}

fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    match destination(path)? {
        Destination::InPlace(p) => std::fs::OpenOptions::new()
            .write(true)
            .open(p)?
            .write_all(bytes),
        Destination::Replace(p) => {
            let mut tmp = temporary_beside(&p)?;
            tmp.write_all(bytes)?;
            publish(tmp, &p)
        }
    }
}

/// Gives a finished temporary file ordinary permissions and renames it over
/// `path`. (Temporary files are created private, `0600`; outputs are meant to be
/// shared like any file the user writes: `0644`.)
pub fn publish(tmp: tempfile::NamedTempFile, path: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}
