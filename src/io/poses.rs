//! Pose files (`detect --poses FILE|DIR`): where each view's sensor stood, as a
//! camera-to-world [`Pose`] (`p_world = R p_view + t`).
//!
//! * **Stanford `.conf`** (the Stanford 3D Scanning Repository's alignment
//!   files): a `camera tx ty tz qx qy qz qw` line (the viewer's camera, read and
//!   checked, not used) and one `bmesh FILE tx ty tz qx qy qz qw` line per scan.
//!   The scan's points are brought into the common frame by `R(q)^T p + t`: the
//!   quaternion applied *inverted* (its conjugate), as `docs/BENCHMARK.md` ("Real
//!   scans") first found and the test on `data/bunny` checks (bun045 lands within
//!   a millimetre of bun000). Scans are matched by file name.
//! * **A folder of 4x4 matrices** (7-Scenes): for the input `frame-000150.depth.png`
//!   the file `frame-000150.pose.txt` (else `frame-000150.txt`) of the folder,
//!   four rows of four numbers, camera-to-world, metres. Pose files beside the
//!   depth files: give the frames' own folder.
//! * **A TUM trajectory** (`timestamp tx ty tz qx qy qz qw` per line, `#`
//!   comments, camera-to-world): matched to inputs by the timestamp their file
//!   names start with (`1305031102.175304.png`), the nearest entry within
//!   [`TUM_MAX_GAP`] seconds.
//!
//! A file's kind is told by its lines: `camera`/`bmesh` is a `.conf`; eight
//! numbers a line is a TUM trajectory. Every error is one line naming the file
//! and, for a malformed line, its number.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::pose::{Pose, RigidError};

/// The largest gap, seconds, between a frame's timestamp and its TUM pose.
pub const TUM_MAX_GAP: f64 = 0.02;

/// A pose file could not be read, or has no pose for an input.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PoseError {
    /// The file or folder could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A line is malformed.
    #[error("{path}: line {line}: {message}")]
    Line {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// No pose for an input.
    #[error("{path}: no pose for {input}: {message}")]
    Missing {
        /// The pose file or folder.
        path: String,
        /// The input.
        input: String,
        /// What was looked for.
        message: String,
    },
}

/// Where the poses of a run come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseSource {
    /// A Stanford `.conf`: pose by scan file name.
    Conf {
        /// The file.
        path: PathBuf,
        /// `bmesh` entries by file name.
        poses: BTreeMap<String, Pose>,
    },
    /// A folder of per-frame 4x4 matrix files, read when asked for.
    Dir(PathBuf),
    /// A TUM trajectory, sorted by timestamp.
    Tum {
        /// The file.
        path: PathBuf,
        /// `(timestamp, pose)`, sorted.
        entries: Vec<(f64, Pose)>,
    },
}

fn read_error(path: &Path, e: impl std::fmt::Display) -> PoseError {
    PoseError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn line_error(path: &Path, line: usize, message: impl Into<String>) -> PoseError {
    PoseError::Line {
        path: path.display().to_string(),
        line,
        message: message.into(),
    }
}

fn rigid_error(path: &Path, line: usize, e: RigidError) -> PoseError {
    line_error(path, line, e.to_string())
}

/// The data lines of a text file: `(1-based number, trimmed text)`, without
/// blank lines and `#` comments.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn numbers(path: &Path, line: usize, fields: &[&str]) -> Result<Vec<f64>, PoseError> {
    fields
        .iter()
        .map(|f| {
            f.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| line_error(path, line, format!("'{f}' is not a finite number")))
        })
        .collect()
}

impl PoseSource {
    /// Reads `path`: a folder of matrix files, a Stanford `.conf` or a TUM
    /// trajectory (told by its lines).
    ///
    /// ```
    /// let dir = tempfile::tempdir().unwrap();
    /// let conf = dir.path().join("a.conf");
    /// std::fs::write(&conf, "camera 0 0 0 0 0 0 1\nbmesh a.ply 0.1 0 0 0 0 0 1\n").unwrap();
    /// let s = lacuna::io::poses::PoseSource::load(&conf).unwrap();
    /// let p = s.pose_for(std::path::Path::new("scans/a.ply")).unwrap();
    /// assert_eq!(p.t, [0.1, 0.0, 0.0]);
    /// assert!(s.pose_for(std::path::Path::new("b.ply")).is_err());
    /// ```
    pub fn load(path: &Path) -> Result<PoseSource, PoseError> {
        if path.is_dir() {
            return Ok(PoseSource::Dir(path.to_path_buf()));
        }
        let text = std::fs::read_to_string(path).map_err(|e| read_error(path, e))?;
        let first = data_lines(&text).next();
        let Some((_, first)) = first else {
            return Err(read_error(path, "no pose in the file"));
        };
        let word = first.split_whitespace().next().unwrap_or("");
        if word == "camera" || word == "bmesh" {
            parse_conf(path, &text)
        } else if first.split_whitespace().count() == 8 {
            parse_tum(path, &text)
        } else if first.split_whitespace().count() == 4 {
            Err(read_error(
                path,
                "a single 4x4 matrix is one frame's pose; give the folder of the per-frame pose files",
            ))
        } else {
            Err(line_error(
                path,
                data_lines(&text).next().map_or(1, |(n, _)| n),
                "neither a Stanford .conf line (camera/bmesh) nor a TUM line (timestamp tx ty tz qx qy qz qw)",
            ))
        }
    }

    /// The pose of the view read from `input`.
    pub fn pose_for(&self, input: &Path) -> Result<Pose, PoseError> {
        let name = input
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let missing = |path: &Path, message: String| PoseError::Missing {
            path: path.display().to_string(),
            input: input.display().to_string(),
            message,
        };
        match self {
            PoseSource::Conf { path, poses } => poses
                .get(&name)
                .copied()
                .ok_or_else(|| missing(path, format!("no 'bmesh {name} ...' line"))),
            PoseSource::Dir(dir) => {
                let base = frame_base(&name);
                let candidates = [format!("{base}.pose.txt"), format!("{base}.txt")];
                for c in &candidates {
                    let p = dir.join(c);
                    if p.is_file() {
                        return read_matrix_file(&p);
                    }
                }
                Err(missing(
                    dir,
                    format!("looked for {} and {}", candidates[0], candidates[1]),
                ))
            }
            PoseSource::Tum { path, entries } => {
                let Some(ts) = leading_timestamp(&name) else {
                    return Err(missing(
                        path,
                        "the file name does not start with a timestamp".into(),
                    ));
                };
                let i = entries.partition_point(|(t, _)| *t < ts);
                let best = [i.checked_sub(1), Some(i)]
                    .into_iter()
                    .flatten()
                    .filter_map(|k| entries.get(k))
                    .min_by(|a, b| (a.0 - ts).abs().total_cmp(&(b.0 - ts).abs()));
                match best {
                    Some((t, p)) if (t - ts).abs() <= TUM_MAX_GAP => Ok(*p),
                    Some((t, _)) => Err(missing(
                        path,
                        format!(
                            "the nearest entry ({t:.6}) is {:.3} s from {ts:.6} (at most {TUM_MAX_GAP} s)",
                            (t - ts).abs()
                        ),
                    )),
                    None => Err(missing(path, "the trajectory is empty".into())),
                }
            }
        }
    }
}

/// `frame-000150.depth.png` -> `frame-000150`: the name without its extension
/// and a `.depth` suffix.
fn frame_base(name: &str) -> String {
    let stem = match name.rfind('.') {
        Some(i) if i > 0 => &name[..i],
        _ => name,
    };
    stem.strip_suffix(".depth").unwrap_or(stem).to_string()
}

/// The timestamp a TUM-style file name starts with (`1305031102.175304.png`).
fn leading_timestamp(name: &str) -> Option<f64> {
    let end = name
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || (c == '.' && name[i + 1..].starts_with(|d: char| d.is_ascii_digit())))
        })
        .map_or(name.len(), |(i, _)| i);
    name[..end].parse().ok()
}

fn parse_conf(path: &Path, text: &str) -> Result<PoseSource, PoseError> {
    let mut poses = BTreeMap::new();
    for (n, line) in data_lines(text) {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f[0] {
            "camera" => {
                if f.len() != 8 {
                    return Err(line_error(
                        path,
                        n,
                        format!("'camera' takes 7 numbers, found {}", f.len() - 1),
                    ));
                }
                numbers(path, n, &f[1..])?;
            }
            "bmesh" => {
                if f.len() != 9 {
                    return Err(line_error(
                        path,
                        n,
                        format!(
                            "'bmesh' takes a file name and 7 numbers (tx ty tz qx qy qz qw), found {} fields",
                            f.len() - 1
                        ),
                    ));
                }
                let v = numbers(path, n, &f[2..])?;
                let [tx, ty, tz, qx, qy, qz, qw] = [v[0], v[1], v[2], v[3], v[4], v[5], v[6]];
                // The conjugate: the files' rotations map the common frame to the scan.
                let pose = Pose::from_unit_quaternion([-qx, -qy, -qz, qw], [tx, ty, tz])
                    .map_err(|e| rigid_error(path, n, e))?;
                if poses.insert(f[1].to_string(), pose).is_some() {
                    return Err(line_error(path, n, format!("{} is listed twice", f[1])));
                }
            }
            other => {
                return Err(line_error(
                    path,
                    n,
                    format!("unknown keyword '{other}' (expected camera or bmesh)"),
                ));
            }
        }
    }
    Ok(PoseSource::Conf {
        path: path.to_path_buf(),
        poses,
    })
}

fn parse_tum(path: &Path, text: &str) -> Result<PoseSource, PoseError> {
    let mut entries = Vec::new();
    for (n, line) in data_lines(text) {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 8 {
            return Err(line_error(
                path,
                n,
                format!(
                    "expected 8 numbers (timestamp tx ty tz qx qy qz qw), found {}",
                    f.len()
                ),
            ));
        }
        let v = numbers(path, n, &f)?;
        let pose = Pose::from_unit_quaternion([v[4], v[5], v[6], v[7]], [v[1], v[2], v[3]])
            .map_err(|e| rigid_error(path, n, e))?;
        entries.push((v[0], pose));
    }
    entries.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(PoseSource::Tum {
        path: path.to_path_buf(),
        entries,
    })
}

/// Reads one 4x4 camera-to-world matrix file (four rows of four numbers).
pub fn read_matrix_file(path: &Path) -> Result<Pose, PoseError> {
    let text = std::fs::read_to_string(path).map_err(|e| read_error(path, e))?;
    let mut m = [[0.0; 4]; 4];
    let mut rows = 0;
    let mut last_line = 1;
    for (n, line) in data_lines(&text) {
        last_line = n;
        let f: Vec<&str> = line.split_whitespace().collect();
        if rows == 4 {
            return Err(line_error(path, n, "more than 4 rows in a 4x4 matrix"));
        }
        if f.len() != 4 {
            return Err(line_error(
                path,
                n,
                format!("a 4x4 matrix row has 4 numbers, found {}", f.len()),
            ));
        }
        let v = numbers(path, n, &f)?;
        m[rows].copy_from_slice(&v);
        rows += 1;
    }
    if rows < 4 {
        return Err(line_error(
            path,
            last_line,
            format!("a 4x4 matrix has 4 rows, found {rows}"),
        ));
    }
    Pose::from_matrix(&m).map_err(|e| line_error(path, last_line, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names() {
        assert_eq!(frame_base("frame-000150.depth.png"), "frame-000150");
        assert_eq!(frame_base("scan.png"), "scan");
        assert_eq!(
            leading_timestamp("1305031102.175304.png"),
            Some(1305031102.175304)
        );
        assert_eq!(leading_timestamp("depth.png"), None);
    }

    #[test]
    fn tum_matches_the_nearest_timestamp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("groundtruth.txt");
        std::fs::write(
            &p,
            "# timestamp tx ty tz qx qy qz qw\n100.00 1 0 0 0 0 0 1\n100.05 2 0 0 0 0 0 1\n",
        )
        .unwrap();
        let s = PoseSource::load(&p).unwrap();
        let got = s.pose_for(Path::new("100.041.png")).unwrap();
        assert_eq!(got.t[0], 2.0);
        let e = s
            .pose_for(Path::new("100.025.png"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("groundtruth.txt") && e.contains("0.025 s"),
            "{e}"
        );
    }

    #[test]
    fn bad_lines_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let conf = dir.path().join("b.conf");
        std::fs::write(&conf, "camera 0 0 0 0 0 0 1\n\nbmesh a.ply 0 0 x 0 0 0 1\n").unwrap();
        let e = PoseSource::load(&conf).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("{}: line 3: 'x' is not a finite number", conf.display())
        );
        let m = dir.path().join("f.pose.txt");
        std::fs::write(&m, "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n").unwrap();
        let e = read_matrix_file(&m).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("not orthonormal"), "{e}");
        std::fs::write(&m, "1 0 0 0\n0 1 0 0\n0 0 1 0\n").unwrap();
        let e = read_matrix_file(&m).unwrap_err().to_string();
        assert!(e.contains("found 3"), "{e}");
        let s = PoseSource::load(dir.path()).unwrap();
        let e = s
            .pose_for(Path::new("g.depth.png"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("g.pose.txt"), "{e}");
    }
}
