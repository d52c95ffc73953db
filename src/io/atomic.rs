//! Output files appear whole or not at all: write to a temporary file in the
//! target folder, then rename it over the target.
//!
//! Temporary files are named `.lacuna-<host>-<pid>-<random>.tmp` and created only
//! when writing starts. Every live one is registered ([`TempFile`]): dropping it
//! (any error path) removes it, and [`remove_all_and_refuse_new`] (the binary's
//! SIGINT/SIGTERM handler) removes them all. After a `kill -9` at most the ones
//! being written remain; the next run that writes into the same folder removes
//! those of dead processes of the same host ([`remove_stale`]).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// Why an output could not be written. Display names the file and gives the
/// reason on one line; the reason is part of the message, so the error has no
/// separate `source` (an error chain would print it twice).
#[derive(Debug)]
pub struct WriteError {
    /// The output file (`-` for standard output).
    pub path: String,
    /// The underlying error.
    pub source: std::io::Error,
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `tempfile` appends ` at path "<temporary file>"`: a name the user never
        // chose and will not find, so it is left out.
        let reason = self.source.to_string();
        let reason = match reason.rsplit_once(" at path \"") {
            Some((r, _)) if reason.ends_with('"') => r,
            _ => &reason,
        };
        write!(f, "{}: cannot write: {reason}", self.path)
    }
}

impl std::error::Error for WriteError {}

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

/// An output written but not yet visible: a finished temporary file beside its
/// target, or (standard output, devices, FIFOs, which cannot be renamed over)
/// the bytes to write in place. [`Staged::commit`] makes it visible; dropping it
/// instead leaves nothing behind.
#[derive(Debug)]
pub struct Staged {
    target: Target,
    state: StagedState,
}

#[derive(Debug)]
enum StagedState {
    Temp(TempFile, PathBuf),
    Bytes(Vec<u8>),
}

/// Writes an output through `fill` without making it visible yet: for a
/// regular file, streamed into a temporary file in the target's folder (so a
/// large output is never held in memory); otherwise gathered in memory.
///
/// ```
/// use std::io::Write;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("out.txt");
/// let target = lacuna::io::atomic::Target::Path(path.clone());
/// let staged = lacuna::io::atomic::stage(&target, &mut |w| w.write_all(b"hello")).unwrap();
/// assert!(!path.exists());
/// staged.commit().unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello");
/// ```
pub fn stage(
    target: &Target,
    fill: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<Staged, WriteError> {
    let error = |source| WriteError {
        path: match target {
            Target::Path(p) => p.display().to_string(),
            Target::Stdout => "-".into(),
        },
        source,
    };
    let in_memory = |fill: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>| {
        let mut bytes = Vec::new();
        fill(&mut bytes).map(|()| bytes)
    };
    let state = match target {
        Target::Stdout => StagedState::Bytes(in_memory(fill).map_err(error)?),
        Target::Path(path) => match destination(path).map_err(error)? {
            Destination::InPlace(_) => StagedState::Bytes(in_memory(fill).map_err(error)?),
            Destination::Replace(p) => {
                let tmp = TempFile::beside(&p).map_err(error)?;
                let mut w = std::io::BufWriter::new(tmp.as_file());
                fill(&mut w).and_then(|()| w.flush()).map_err(error)?;
                drop(w);
                StagedState::Temp(tmp, p)
            }
        },
    };
    Ok(Staged {
        target: target.clone(),
        state,
    })
}

impl Staged {
    /// Makes the output visible: renames the temporary file over the target, or
    /// writes the gathered bytes.
    pub fn commit(self) -> Result<(), WriteError> {
        match self.state {
            StagedState::Bytes(bytes) => write_atomic(&self.target, &bytes),
            StagedState::Temp(tmp, path) => tmp.publish(&path).map_err(|source| WriteError {
                path: path.display().to_string(),
                source,
            }),
        }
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

/// The live temporary files of this process, and whether new ones are refused
/// (the process is being interrupted).
struct Live {
    paths: Vec<PathBuf>,
    refusing: bool,
    swept: Vec<PathBuf>,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    paths: Vec::new(),
    refusing: false,
    swept: Vec::new(),
});

fn live() -> std::sync::MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// This machine's name as used in temporary file names (`/`, spaces and other
/// unusual characters replaced by `_`).
pub fn host_name() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .unwrap_or_default();
    let name: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() { "host".into() } else { name }
}

/// The prefix of this process's temporary files: `.lacuna-<host>-<pid>-`.
pub fn temp_prefix() -> String {
    format!(".lacuna-{}-{}-", host_name(), std::process::id())
}

/// `(host, pid)` of a temporary file name `.lacuna-<host>-<pid>-<random>.tmp`.
///
/// ```
/// use lacuna::io::atomic::parse_temp_name;
/// assert_eq!(parse_temp_name(".lacuna-my-box-42-a1B2c3.tmp"), Some(("my-box".into(), 42)));
/// assert_eq!(parse_temp_name("scan.ply"), None);
/// ```
pub fn parse_temp_name(name: &str) -> Option<(String, u32)> {
    let rest = name.strip_prefix(".lacuna-")?.strip_suffix(".tmp")?;
    let mut parts = rest.rsplitn(3, '-');
    let random = parts.next()?;
    let pid = parts.next()?.parse().ok()?;
    let host = parts.next()?;
    (!random.is_empty() && random.chars().all(|c| c.is_ascii_alphanumeric()) && !host.is_empty())
        .then(|| (host.to_string(), pid))
}

/// Whether process `pid` of this machine is alive (unknown: assumed alive).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes the temporary files that dead lacuna processes of this host left in
/// `dir` (after a `kill -9` or a power cut); returns how many. Files of other
/// hosts (a shared folder) and of live processes are left alone.
pub fn remove_stale(dir: &Path) -> usize {
    let (host, me) = (host_name(), std::process::id());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some((h, pid)) = name.to_str().and_then(parse_temp_name) else {
            continue;
        };
        if h == host && pid != me && !alive(pid) && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Removes every live temporary file of this process and makes further
/// [`TempFile::beside`] calls fail: what the binary does on SIGINT or SIGTERM,
/// before it exits. Returns how many files were removed.
pub fn remove_all_and_refuse_new() -> usize {
    let mut l = live();
    l.refusing = true;
    let paths = std::mem::take(&mut l.paths);
    paths
        .iter()
        .filter(|p| std::fs::remove_file(p).is_ok())
        .count()
}

/// The number of live temporary files of this process.
pub fn live_temporaries() -> usize {
    live().paths.len()
}

/// A registered temporary file beside its target: removed when dropped unless
/// [`TempFile::publish`]ed.
#[derive(Debug)]
pub struct TempFile {
    file: Option<tempfile::NamedTempFile>,
}

impl TempFile {
    /// Creates a temporary file in the folder of `path` (first removing the stale
    /// ones of dead processes there, once per folder and run).
    pub fn beside(path: &Path) -> std::io::Result<TempFile> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let mut l = live();
        if l.refusing {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted",
            ));
        }
        if !l.swept.iter().any(|d| d == dir) {
            l.swept.push(dir.to_path_buf());
            remove_stale(dir);
        }
        let file = tempfile::Builder::new()
            .prefix(&temp_prefix())
            .suffix(".tmp")
            .tempfile_in(dir)?;
        l.paths.push(file.path().to_path_buf());
        Ok(TempFile { file: Some(file) })
    }

    /// The open file.
    pub fn as_file(&self) -> &std::fs::File {
        self.file.as_ref().expect("a live temporary file").as_file()
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        self.file.as_ref().expect("a live temporary file").path()
    }

    /// Gives the finished file ordinary permissions and renames it over `path`.
    /// (Temporary files are created private, `0600`; outputs are meant to be
    /// shared like any file the user writes: `0644`.)
    pub fn publish(mut self, path: &Path) -> std::io::Result<()> {
        let file = self.file.take().expect("a live temporary file");
        let tmp_path = file.path().to_path_buf();
        let unregister = |l: &mut Live| l.paths.retain(|p| *p != tmp_path);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::Permissions::from_mode(0o644);
            if let Err(e) = file.as_file().set_permissions(mode) {
                let mut l = live();
                unregister(&mut l);
                drop(file);
                return Err(e);
            }
        }
        if let Err(e) = file.as_file().sync_all() {
            let mut l = live();
            unregister(&mut l);
            drop(file);
            return Err(e);
        }
        let mut l = live();
        unregister(&mut l);
        if l.refusing {
            drop(file);
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted",
            ));
        }
        // On failure the temporary file is removed as it drops.
        file.persist(path).map(|_| ()).map_err(|e| e.error)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let mut l = live();
            let path = file.path().to_path_buf();
            l.paths.retain(|p| *p != path);
            drop(file); // removes it
        }
    }
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.as_file().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.as_file().flush()
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    match destination(path)? {
        Destination::InPlace(p) => std::fs::OpenOptions::new()
            .write(true)
            .open(p)?
            .write_all(bytes),
        Destination::Replace(p) => {
            let mut tmp = TempFile::beside(&p)?;
            tmp.write_all(bytes)?;
            tmp.publish(&p)
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_reason_leaves_out_the_temporary_file_name() {
        let dir = tempfile::tempdir().unwrap();
        let prefix = super::temp_prefix();
        let source = tempfile::Builder::new()
            .prefix(&prefix)
            .tempfile_in(dir.path().join("missing"))
            .unwrap_err();
        assert!(
            source.to_string().contains(&prefix),
            "tempfile's message changed: {source}"
        );
        let text = super::WriteError {
            path: "out.ply".into(),
            source,
        }
        .to_string();
        assert!(text.starts_with("out.ply: cannot write: "), "{text}");
        assert!(
            !text.contains("at path") && !text.contains(&prefix),
            "{text}"
        );
    }
}
