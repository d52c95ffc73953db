//! Batch inputs: turn command-line arguments, folders, glob patterns and list
//! files into the ordered list of [`Input`]s of a run, and select a deterministic
//! shard of it so that one batch can be split across machines (GNU parallel,
//! Slurm job arrays).
//!
//! Rules, applied to each argument and to each line of a list file:
//! * `-` is standard input (a PLY stream);
//! * an existing folder stands for the files directly inside it whose extension is
//!   `ply`, `exr`, `las`, `laz`, `png`, `pgm`, `tif`, `tiff` or `npy` (any
//!   case), sorted by name; folders are
//!   not descended into. A `png` is taken only when its header says 16-bit
//!   grayscale, so the colour frames that datasets keep beside their depth
//!   frames are skipped (a colour PNG named explicitly is still an error);
//! * an argument with `*`, `?` or `[` that is not an existing path is a glob
//!   pattern, expanded in sorted order; a pattern that matches nothing is an error;
//! * anything else is a file path (a missing file fails when it is read).
//!
//! List files hold one argument per line; blank lines and lines starting with `#`
//! are skipped. The order of the arguments is kept, so the expansion is the same on
//! every machine for the same arguments and files.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::io::Input;

/// File extensions a folder is searched for.
pub const EXTENSIONS: [&str; 9] = [
    "ply", "exr", "las", "laz", "png", "pgm", "tif", "tiff", "npy",
];

/// One part of a batch split `count` ways: the inputs at positions `i` with
/// `i % count == index - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number `K`.
    pub index: usize,
    /// Number of shards `N`.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// Parses `K/N` with `1 <= K <= N`.
    ///
    /// ```
    /// let s: lacuna::batch::Shard = "2/5".parse().unwrap();
    /// assert_eq!((s.index, s.count), (2, 5));
    /// assert!("0/5".parse::<lacuna::batch::Shard>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Shard, String> {
        let err = || format!("--shard takes K/N with 1 <= K <= N, got '{s}'");
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let index: usize = k.trim().parse().map_err(|_| err())?;
        let count: usize = n.trim().parse().map_err(|_| err())?;
        if index == 0 || index > count {
            return Err(err());
        }
        Ok(Shard { index, count })
    }
}

/// Why the inputs could not be listed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BatchError {
    /// A folder or list file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The folder or list file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A glob pattern is malformed or matches nothing.
    #[error("{pattern}: {message}")]
    Pattern {
        /// The pattern.
        pattern: String,
        /// What is wrong.
        message: String,
    },
    /// A folder given as an input holds no file of a supported format.
    #[error("{path}: the folder holds no input file ({found}; inputs end in {expected})")]
    NoInputInFolder {
        /// The folder.
        path: String,
        /// What it holds instead (`it is empty`, `3 other files`).
        found: String,
        /// The supported endings.
        expected: String,
    },
    /// Standard input named twice (`-` as an input and as the list, or twice).
    #[error("standard input (-) can be used once: as one input or as the list")]
    StdinTwice,
    /// Nothing to do.
    #[error("no input: give files, folders, patterns or --list")]
    Empty,
}

fn has_glob_chars(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

/// Whether a folder's file `p` is an input: a supported extension, a PNG
/// holding depth, and not a label image of `lacuna synth` (`NAME.labels.pgm`,
/// region ids beside the scene's depth map), so that a folder `lacuna synth`
/// wrote is read as it is.
fn wanted(p: &Path) -> bool {
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase());
    if name.is_some_and(|n| n.ends_with(".labels.pgm")) {
        return false;
    }
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext.eq_ignore_ascii_case("png") {
        return png_holds_depth(p);
    }
    EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(ext))
}

/// Whether the PNG header of `p` says 16-bit grayscale (a depth image); files
/// that are not PNG at all are kept, for the reader to name the problem.
fn png_holds_depth(p: &Path) -> bool {
    let mut head = [0u8; 26];
    let read =
        std::fs::File::open(p).and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head));
    if read.is_err() || !head.starts_with(&crate::io::png::MAGIC) || &head[12..16] != b"IHDR" {
        return true;
    }
    // IHDR data: width (4), height (4), bit depth, colour type
    head[24] == 16 && head[25] == 0
}

fn expand_one(arg: &str, out: &mut Vec<Input>) -> Result<(), BatchError> {
    if arg == "-" {
        out.push(Input::Stdin);
        return Ok(());
    }
    let path = Path::new(arg);
    if path.is_dir() {
        let io_err = |source| BatchError::Io {
            path: arg.to_string(),
            source,
        };
        let mut files: Vec<PathBuf> = Vec::new();
        let mut others = 0usize;
        for entry in std::fs::read_dir(path).map_err(io_err)? {
            let p = entry.map_err(io_err)?.path();
            if p.is_file() && wanted(&p) {
                files.push(p);
            } else {
                others += 1;
            }
        }
        if files.is_empty() {
            return Err(BatchError::NoInputInFolder {
                path: arg.to_string(),
                found: match others {
                    0 => "it is empty".to_string(),
                    1 => "1 other entry".to_string(),
                    n => format!("{n} other entries"),
                },
                expected: EXTENSIONS
                    .iter()
                    .map(|e| format!(".{e}"))
                    .collect::<Vec<_>>()
                    .join(" "),
            });
        }
        files.sort();
        out.extend(files.into_iter().map(Input::Path));
        return Ok(());
    }
    if !path.exists() && has_glob_chars(arg) {
        let pattern_err = |message: String| BatchError::Pattern {
            pattern: arg.to_string(),
            message,
        };
        let paths = glob::glob(arg).map_err(|e| pattern_err(e.to_string()))?;
        let mut files: Vec<PathBuf> = paths
            .filter_map(Result::ok)
            .filter(|p| p.is_file())
            .collect();
        if files.is_empty() {
            return Err(pattern_err("the pattern matches no file".into()));
        }
        files.sort();
        out.extend(files.into_iter().map(Input::Path));
        return Ok(());
    }
    out.push(Input::Path(path.to_path_buf()));
    Ok(())
}

/// Reads the arguments of a list file (or of standard input for `-`).
pub fn read_list(source: &str) -> Result<Vec<String>, BatchError> {
    let io_err = |source_err| BatchError::Io {
        path: source.to_string(),
        source: source_err,
    };
    let lines: Vec<String> = if source == "-" {
        std::io::stdin()
            .lock()
            .lines()
            .collect::<Result<_, _>>()
            .map_err(io_err)?
    } else {
        std::fs::read_to_string(source)
            .map_err(io_err)?
            .lines()
            .map(str::to_string)
            .collect()
    };
    Ok(lines
        .into_iter()
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect())
}

/// Expands `args` (then the lines of `list`, when given) into inputs, keeps the
/// shard, and checks that standard input is used at most once.
///
/// ```
/// use lacuna::batch::{expand, Shard};
/// use lacuna::io::Input;
/// let args: Vec<String> = (0..5).map(|i| format!("scan{i}.ply")).collect();
/// let all = expand(&args, &[], None).unwrap();
/// assert_eq!(all.len(), 5);
/// let second = expand(&args, &[], Some(Shard { index: 2, count: 2 })).unwrap();
/// assert_eq!(second, vec![Input::Path("scan1.ply".into()), Input::Path("scan3.ply".into())]);
/// ```
pub fn expand(
    args: &[String],
    list: &[String],
    shard: Option<Shard>,
) -> Result<Vec<Input>, BatchError> {
    let mut out = Vec::new();
    for a in args.iter().chain(list) {
        expand_one(a, &mut out)?;
    }
    if out.iter().filter(|i| **i == Input::Stdin).count() > 1 {
        return Err(BatchError::StdinTwice);
    }
    if out.is_empty() {
        return Err(BatchError::Empty);
    }
    if let Some(s) = shard {
        out = out
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % s.count == s.index - 1)
            .map(|(_, x)| x)
            .collect();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_globs_and_lists_expand_in_order() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["b.ply", "a.PLY", "c.exr", "notes.txt", "d.laz"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        // a depth PNG is taken, a colour PNG beside it is not
        let png = |color: u8, bits: u8| {
            let mut b = crate::io::png::MAGIC.to_vec();
            b.extend_from_slice(&[0, 0, 0, 13]);
            b.extend_from_slice(b"IHDR");
            b.extend_from_slice(&[0, 0, 0, 4, 0, 0, 0, 4, bits, color, 0, 0, 0]);
            b
        };
        std::fs::write(dir.path().join("f.depth.png"), png(0, 16)).unwrap();
        std::fs::write(dir.path().join("f.color.png"), png(2, 8)).unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(dir.path().join("sub/e.ply"), b"x").unwrap();
        let d = dir.path().to_str().unwrap().to_string();
        let names = |v: Vec<Input>| -> Vec<String> {
            v.iter()
                .map(|i| match i {
                    Input::Path(p) => p.file_name().unwrap().to_string_lossy().into_owned(),
                    Input::Stdin => "-".into(),
                })
                .collect()
        };
        assert_eq!(
            names(expand(std::slice::from_ref(&d), &[], None).unwrap()),
            ["a.PLY", "b.ply", "c.exr", "d.laz", "f.depth.png"]
        );
        let pattern = format!("{d}/*.ply");
        assert_eq!(names(expand(&[pattern], &[], None).unwrap()), ["b.ply"]);
        let none = format!("{d}/*.xyz");
        assert!(matches!(
            expand(&[none], &[], None),
            Err(BatchError::Pattern { .. })
        ));
        let list = std::fs::write(
            dir.path().join("list.txt"),
            format!("# comment\n\n{d}/c.exr\n-\n"),
        );
        list.unwrap();
        let lines = read_list(dir.path().join("list.txt").to_str().unwrap()).unwrap();
        assert_eq!(
            names(expand(&["x.ply".into()], &lines, None).unwrap()),
            ["x.ply", "c.exr", "-"]
        );
        assert!(matches!(
            expand(&["-".into()], &lines, None),
            Err(BatchError::StdinTwice)
        ));
        assert!(matches!(expand(&[], &[], None), Err(BatchError::Empty)));
    }

    #[test]
    fn shards_partition_the_batch() {
        let args: Vec<String> = (0..10).map(|i| format!("{i}.ply")).collect();
        let mut seen = Vec::new();
        for k in 1..=3 {
            seen.extend(expand(&args, &[], Some(Shard { index: k, count: 3 })).unwrap());
        }
        assert_eq!(seen.len(), 10);
        let mut sorted = seen.clone();
        sorted.sort_by_key(|i| format!("{i:?}"));
        sorted.dedup();
        assert_eq!(sorted.len(), 10, "no input in two shards");
    }
}
