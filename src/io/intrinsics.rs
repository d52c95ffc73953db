//! Camera intrinsics files (`--intrinsics FILE`), told apart by their content:
//!
//! * **Open3D** `PinholeCameraIntrinsic` JSON: `width`, `height` and
//!   `intrinsic_matrix`, nine numbers in **column-major** order
//!   (`[fx, 0, 0, 0, fy, 0, cx, cy, 1]`);
//! * **ROS** `camera_info` YAML (camera_calibration_parsers): `image_width`,
//!   `image_height` and `camera_matrix: {rows: 3, cols: 3, data: [...]}`,
//!   row-major; a `K:`/`k:` list (a dumped `CameraInfo` message) is read too;
//! * **COLMAP** `cameras.txt`: `CAMERA_ID MODEL WIDTH HEIGHT PARAMS...` for
//!   models `PINHOLE` (`fx fy cx cy`) and `SIMPLE_PINHOLE` (`f cx cy`). COLMAP
//!   puts the centre of the first pixel at 0.5, lacuna (like OpenCV) at 0, so
//!   `cx` and `cy` are moved by -0.5;
//! * a plain **3x3 matrix**, row-major, three rows of three numbers separated by
//!   blanks, tabs or commas (7-Scenes `camera-intrinsics.txt`, many others).
//!
//! The matrix must be a pinhole matrix: positive focal lengths, finite
//! principal point, no skew, last row `0 0 1`. Every error is one line naming
//! the file and the field.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::view::Intrinsics;

/// Which kind of intrinsics file was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntrinsicsFormat {
    /// Open3D `PinholeCameraIntrinsic` JSON.
    Open3dJson,
    /// ROS `camera_info` YAML.
    RosYaml,
    /// COLMAP `cameras.txt`.
    Colmap,
    /// A plain 3x3 text matrix.
    Matrix,
}

/// The content of an intrinsics file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraFile {
    /// The file, as given.
    pub path: String,
    /// Its format.
    pub format: IntrinsicsFormat,
    /// The pinhole intrinsics, lacuna's pixel convention (first pixel centre at 0).
    pub intrinsics: Intrinsics,
    /// Image size `[width, height]` the file is for, when it says.
    pub size: Option<[u32; 2]>,
}

/// Why an intrinsics file could not be used: one line naming the file and the
/// field.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{path}: intrinsics: {field}: {message}")]
pub struct IntrinsicsError {
    /// The file.
    pub path: String,
    /// The field concerned (`intrinsic_matrix`, `camera_matrix.data`, `line 3`...).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// Reads and parses an intrinsics file.
pub fn read_file(path: &Path) -> Result<CameraFile, IntrinsicsError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| IntrinsicsError {
        path: name.clone(),
        field: "file".into(),
        message: super::one_line(e),
    })?;
    // intrinsics files are a few hundred bytes; a huge one is not one
    if bytes.len() > 1 << 20 {
        return Err(IntrinsicsError {
            path: name,
            field: "file".into(),
            message: format!("{} bytes is too large for an intrinsics file", bytes.len()),
        });
    }
    let text = String::from_utf8(bytes).map_err(|_| IntrinsicsError {
        path: name.clone(),
        field: "file".into(),
        message: "not a text file".into(),
    })?;
    parse(&name, &text)
}

/// Parses the text of an intrinsics file; `name` is used in messages.
///
/// ```
/// use lacuna::io::intrinsics::{parse, IntrinsicsFormat};
/// let c = parse("K.txt", "585 0 320\n0 585 240\n0 0 1\n").unwrap();
/// assert_eq!(c.format, IntrinsicsFormat::Matrix);
/// assert_eq!((c.intrinsics.fx, c.intrinsics.cy), (585.0, 240.0));
/// let c = parse("K.json", r#"{"width": 640, "height": 480,
///     "intrinsic_matrix": [525.0, 0.0, 0.0, 0.0, 525.0, 0.0, 319.5, 239.5, 1.0]}"#).unwrap();
/// assert_eq!((c.intrinsics.cx, c.size), (319.5, Some([640, 480])));
/// ```
pub fn parse(name: &str, text: &str) -> Result<CameraFile, IntrinsicsError> {
    let err = |field: &str, message: String| IntrinsicsError {
        path: name.to_string(),
        field: field.to_string(),
        message,
    };
    let trimmed = text.trim_start_matches('\u{feff}').trim_start();
    let (format, parsed) = if trimmed.starts_with('{') {
        (IntrinsicsFormat::Open3dJson, open3d(trimmed))
    } else if ros_key(text, "camera_matrix").is_some()
        || ros_key(text, "K").is_some()
        || ros_key(text, "k").is_some()
    {
        (IntrinsicsFormat::RosYaml, ros(text))
    } else if looks_like_colmap(text) {
        (IntrinsicsFormat::Colmap, colmap(text))
    } else {
        (IntrinsicsFormat::Matrix, matrix(text))
    };
    let (intrinsics, size) = parsed.map_err(|(field, message)| err(&field, message))?;
    Ok(CameraFile {
        path: name.to_string(),
        format,
        intrinsics,
        size,
    })
}

/// A parse failure: (field, message).
type Fail = (String, String);

fn fail(field: &str, message: impl Into<String>) -> Fail {
    (field.to_string(), message.into())
}

/// Checks a row-major 3x3 pinhole matrix and takes its intrinsics.
fn pinhole(m: &[f64; 9], field: &str) -> Result<Intrinsics, Fail> {
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(fail(field, format!("element {i} is not a finite number")));
    }
    let (fx, fy) = (m[0], m[4]);
    if fx <= 0.0 || fy <= 0.0 {
        return Err(fail(
            field,
            format!("focal lengths must be positive, got fx {fx} and fy {fy}"),
        ));
    }
    let tol = 1e-9 * fx.max(fy);
    if m[1].abs() > tol {
        return Err(fail(
            field,
            format!("skew {} is not supported (pinhole without skew only)", m[1]),
        ));
    }
    if m[3].abs() > tol || m[6].abs() > tol || m[7].abs() > tol || (m[8] - 1.0).abs() > 1e-9 {
        return Err(fail(
            field,
            format!(
                "not a pinhole matrix: expected [fx 0 cx; 0 fy cy; 0 0 1], got rows [{} {} {}; {} {} {}; {} {} {}]",
                m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]
            ),
        ));
    }
    Ok(Intrinsics {
        fx,
        fy,
        cx: m[2],
        cy: m[5],
    })
}

fn nine(values: &[f64], field: &str) -> Result<[f64; 9], Fail> {
    <[f64; 9]>::try_from(values)
        .map_err(|_| fail(field, format!("expected 9 numbers, found {}", values.len())))
}

fn size_of(w: Option<f64>, h: Option<f64>, field: &str) -> Result<Option<[u32; 2]>, Fail> {
    match (w, h) {
        (None, None) => Ok(None),
        (Some(w), Some(h)) => {
            let ok = |v: f64| v.fract() == 0.0 && v >= 1.0 && v <= f64::from(u32::MAX);
            if ok(w) && ok(h) {
                Ok(Some([w as u32, h as u32]))
            } else {
                Err(fail(field, format!("image size {w}x{h} is not valid")))
            }
        }
        _ => Err(fail(field, "gives only one of width and height")),
    }
}

fn open3d(text: &str) -> Result<(Intrinsics, Option<[u32; 2]>), Fail> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| fail("json", super::one_line(e)))?;
    let m = v
        .get("intrinsic_matrix")
        .ok_or_else(|| fail("intrinsic_matrix", "missing"))?
        .as_array()
        .ok_or_else(|| fail("intrinsic_matrix", "not a list of 9 numbers"))?;
    let values: Vec<f64> = m
        .iter()
        .map(|x| x.as_f64().ok_or(()))
        .collect::<Result<_, _>>()
        .map_err(|_| fail("intrinsic_matrix", "holds something that is not a number"))?;
    let c = nine(&values, "intrinsic_matrix")?;
    // column-major: transpose into row-major
    let r = [c[0], c[3], c[6], c[1], c[4], c[7], c[2], c[5], c[8]];
    if (c[2] != 0.0 || c[5] != 0.0) && c[6] == 0.0 && c[7] == 0.0 {
        return Err(fail(
            "intrinsic_matrix",
            "looks row-major (cx, cy at positions 2 and 5); Open3D stores it column-major, [fx, 0, 0, 0, fy, 0, cx, cy, 1]",
        ));
    }
    let k = pinhole(&r, "intrinsic_matrix")?;
    let num = |key: &str| -> Result<Option<f64>, Fail> {
        match v.get(key) {
            None => Ok(None),
            Some(x) => x
                .as_f64()
                .map(Some)
                .ok_or_else(|| fail(key, "not a number")),
        }
    };
    let size = size_of(num("width")?, num("height")?, "width/height")?;
    Ok((k, size))
}

/// The text after `key:` on a line whose first token is `key:` (any indent).
fn ros_key<'a>(text: &'a str, key: &str) -> Option<(usize, &'a str)> {
    text.lines().enumerate().find_map(|(i, line)| {
        let t = line.trim_start();
        let rest = t.strip_prefix(key)?.trim_start().strip_prefix(':')?;
        Some((i, rest))
    })
}

/// A YAML list starting at line `start` after a key: flow (`[a, b, ...]`, may
/// span lines) or block (`- a` lines).
fn yaml_list(text: &str, start: usize, rest: &str, field: &str) -> Result<Vec<f64>, Fail> {
    let lines: Vec<&str> = text.lines().collect();
    let number = |t: &str| -> Result<f64, Fail> {
        t.trim()
            .parse::<f64>()
            .map_err(|_| fail(field, format!("'{}' is not a number", t.trim())))
    };
    let rest = rest.trim();
    if let Some(flow) = rest.strip_prefix('[') {
        let mut body = flow.to_string();
        let mut i = start;
        while !body.contains(']') {
            i += 1;
            let Some(l) = lines.get(i) else {
                return Err(fail(field, "list not closed with ]"));
            };
            body.push(' ');
            body.push_str(l);
        }
        let inner = &body[..body.find(']').unwrap_or(body.len())];
        return inner
            .split(',')
            .filter(|t| !t.trim().is_empty())
            .map(number)
            .collect();
    }
    if !rest.is_empty() {
        return Err(fail(field, format!("expected a list, found '{rest}'")));
    }
    let mut out = Vec::new();
    for l in &lines[start + 1..] {
        let t = l.trim();
        match t.strip_prefix('-') {
            Some(v) => out.push(number(v)?),
            None if t.is_empty() || t.starts_with('#') => continue,
            None => break,
        }
    }
    Ok(out)
}

fn ros(text: &str) -> Result<(Intrinsics, Option<[u32; 2]>), Fail> {
    let (values, field) = if let Some((i, _)) = ros_key(text, "camera_matrix") {
        // the `data:` key of the camera_matrix block
        let block: String = text.lines().skip(i + 1).collect::<Vec<_>>().join("\n");
        let (j, rest) =
            ros_key(&block, "data").ok_or_else(|| fail("camera_matrix.data", "missing"))?;
        (
            yaml_list(&block, j, rest, "camera_matrix.data")?,
            "camera_matrix.data",
        )
    } else {
        let (key, (i, rest)) = ["K", "k"]
            .iter()
            .find_map(|k| ros_key(text, k).map(|r| (*k, r)))
            .ok_or_else(|| fail("camera_matrix", "missing"))?;
        let field = if key == "K" { "K" } else { "k" };
        (yaml_list(text, i, rest, field)?, field)
    };
    let k = pinhole(&nine(&values, field)?, field)?;
    let scalar = |keys: &[&str]| -> Result<Option<f64>, Fail> {
        for key in keys {
            if let Some((_, rest)) = ros_key(text, key) {
                let t = rest.split('#').next().unwrap_or("").trim();
                return t
                    .parse::<f64>()
                    .map(Some)
                    .map_err(|_| fail(key, format!("'{t}' is not a number")));
            }
        }
        Ok(None)
    };
    let size = size_of(
        scalar(&["image_width", "width"])?,
        scalar(&["image_height", "height"])?,
        "image_width/image_height",
    )?;
    Ok((k, size))
}

const COLMAP_MODELS: [&str; 11] = [
    "SIMPLE_PINHOLE",
    "PINHOLE",
    "SIMPLE_RADIAL",
    "RADIAL",
    "OPENCV",
    "OPENCV_FISHEYE",
    "FULL_OPENCV",
    "FOV",
    "SIMPLE_RADIAL_FISHEYE",
    "RADIAL_FISHEYE",
    "THIN_PRISM_FISHEYE",
];

fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn looks_like_colmap(text: &str) -> bool {
    data_lines(text).next().is_some_and(|(_, l)| {
        let t: Vec<&str> = l.split_whitespace().collect();
        t.len() >= 4
            && t[0].parse::<u64>().is_ok()
            && t[1].chars().all(|c| c.is_ascii_uppercase() || c == '_')
    })
}

fn colmap(text: &str) -> Result<(Intrinsics, Option<[u32; 2]>), Fail> {
    let mut cameras = Vec::new();
    for (n, line) in data_lines(text) {
        let field = format!("line {n}");
        let t: Vec<&str> = line.split_whitespace().collect();
        let model = t.get(1).copied().unwrap_or("");
        if !COLMAP_MODELS.contains(&model) {
            return Err(fail(&field, format!("unknown camera model '{model}'")));
        }
        let num = |i: usize| -> Result<f64, Fail> {
            let s = t
                .get(i)
                .ok_or_else(|| fail(&field, format!("model {model} needs more parameters")))?;
            s.parse::<f64>()
                .map_err(|_| fail(&field, format!("'{s}' is not a number")))
        };
        let (fx, fy, cx, cy, count) = match model {
            "PINHOLE" => (num(4)?, num(5)?, num(6)?, num(7)?, 8),
            "SIMPLE_PINHOLE" => (num(4)?, num(4)?, num(5)?, num(6)?, 7),
            other => {
                return Err(fail(
                    &field,
                    format!(
                        "camera model {other} has lens distortion; only PINHOLE and SIMPLE_PINHOLE are supported (undistort the images first, e.g. colmap image_undistorter)"
                    ),
                ));
            }
        };
        if t.len() != count {
            return Err(fail(
                &field,
                format!(
                    "model {model} takes {} parameters, found {}",
                    count - 4,
                    t.len().saturating_sub(4)
                ),
            ));
        }
        let size = size_of(Some(num(2)?), Some(num(3)?), &field)?;
        let m = [fx, 0.0, cx - 0.5, 0.0, fy, cy - 0.5, 0.0, 0.0, 1.0];
        cameras.push((pinhole(&m, &field)?, size, n));
    }
    let Some(&(k, size, _)) = cameras.first() else {
        return Err(fail("cameras", "no camera line"));
    };
    if let Some((_, _, n)) = cameras.iter().find(|c| c.0 != k || c.1 != size) {
        return Err(fail(
            &format!("line {n}"),
            format!(
                "the file holds {} different cameras; give a file with the one camera of these images",
                cameras.len()
            ),
        ));
    }
    Ok((k, size))
}

fn matrix(text: &str) -> Result<(Intrinsics, Option<[u32; 2]>), Fail> {
    let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
    for (n, line) in data_lines(text) {
        let field = format!("line {n}");
        let row: Vec<f64> = line
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .map(|t| t.trim_matches(|c| c == '[' || c == ']'))
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| fail(&field, format!("'{t}' is not a number")))
            })
            .collect::<Result<_, _>>()?;
        if row.is_empty() {
            continue;
        }
        if row.len() != 3 {
            return Err(fail(
                &field,
                format!(
                    "a 3x3 matrix row has 3 numbers, found {} (formats read: 3x3 text matrix, Open3D JSON, ROS camera_info YAML, COLMAP cameras.txt)",
                    row.len()
                ),
            ));
        }
        rows.push((n, row));
    }
    if rows.len() != 3 {
        return Err(fail(
            "matrix",
            format!("expected 3 rows of 3 numbers, found {} rows", rows.len()),
        ));
    }
    let flat: Vec<f64> = rows.iter().flat_map(|(_, r)| r.iter().copied()).collect();
    Ok((pinhole(&nine(&flat, "matrix")?, "matrix")?, None))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(fx: f64, fy: f64, cx: f64, cy: f64) -> Intrinsics {
        Intrinsics { fx, fy, cx, cy }
    }

    #[test]
    fn seven_scenes_matrix_with_tabs() {
        let t = " 5.85000000e+02\t 0.00000000e+00\t 3.20000000e+02\t\n 0.00000000e+00\t 5.85000000e+02\t 2.40000000e+02\t\n 0.00000000e+00\t 0.00000000e+00\t 1.00000000e+00\t\n";
        let c = parse("camera-intrinsics.txt", t).unwrap();
        assert_eq!(c.intrinsics, k(585.0, 585.0, 320.0, 240.0));
        assert_eq!((c.format, c.size), (IntrinsicsFormat::Matrix, None));
    }

    #[test]
    fn open3d_is_column_major() {
        let t = r#"{"width": 640, "height": 480, "intrinsic_matrix": [525.0, 0.0, 0.0, 0.0, 520.0, 0.0, 319.5, 239.5, 1.0]}"#;
        let c = parse("cam.json", t).unwrap();
        assert_eq!(c.intrinsics, k(525.0, 520.0, 319.5, 239.5));
        assert_eq!(c.size, Some([640, 480]));
        let row_major = r#"{"intrinsic_matrix": [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]}"#;
        let e = parse("cam.json", row_major).unwrap_err().to_string();
        assert!(
            e.starts_with("cam.json: intrinsics: intrinsic_matrix: looks row-major"),
            "{e}"
        );
        let e = parse("cam.json", r#"{"width": 640}"#)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "cam.json: intrinsics: intrinsic_matrix: missing");
    }

    /// The intrinsics of `text` read as the file `name`, after checking the
    /// format and image size found.
    fn parsed(
        name: &str,
        text: &str,
        format: IntrinsicsFormat,
        size: Option<[u32; 2]>,
    ) -> Intrinsics {
        let c = parse(name, text).unwrap();
        assert_eq!((c.format, c.size), (format, size));
        c.intrinsics
    }

    #[test]
    fn ros_camera_info_yaml() {
        let t = "image_width: 640\nimage_height: 480\ncamera_name: kinect\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [570.3, 0, 319.5,\n    0, 570.3, 239.5, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n";
        let c = parsed("cam.yaml", t, IntrinsicsFormat::RosYaml, Some([640, 480]));
        assert_eq!(c, k(570.3, 570.3, 319.5, 239.5));
        let block =
            "width: 64\nheight: 48\nK:\n- 50.0\n- 0\n- 31.5\n- 0\n- 50.0\n- 23.5\n- 0\n- 0\n- 1\n";
        let c = parse("info.yaml", block).unwrap();
        assert_eq!(c.intrinsics, k(50.0, 50.0, 31.5, 23.5));
        let bad = "camera_matrix:\n  rows: 3\n  data: [570.3, 0, 319.5, 0, 570.3]\n";
        let e = parse("cam.yaml", bad).unwrap_err().to_string();
        assert_eq!(
            e,
            "cam.yaml: intrinsics: camera_matrix.data: expected 9 numbers, found 5"
        );
    }

    #[test]
    fn colmap_pinhole_models_shift_the_principal_point() {
        let t = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n1 PINHOLE 640 480 585 586 320.5 240.5\n";
        let c = parsed("cameras.txt", t, IntrinsicsFormat::Colmap, Some([640, 480]));
        assert_eq!(c, k(585.0, 586.0, 320.0, 240.0));
        let c = parse("cameras.txt", "3 SIMPLE_PINHOLE 320 240 300 160 120\n").unwrap();
        assert_eq!(c.intrinsics, k(300.0, 300.0, 159.5, 119.5));
        let e = parse(
            "cameras.txt",
            "1 OPENCV 640 480 585 585 320 240 0.1 0 0 0\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "cameras.txt: intrinsics: line 1: camera model OPENCV has lens distortion"
            ),
            "{e}"
        );
        let two = "1 PINHOLE 640 480 585 585 320 240\n2 PINHOLE 640 480 500 500 320 240\n";
        let e = parse("cameras.txt", two).unwrap_err().to_string();
        assert!(
            e.contains("line 2: the file holds 2 different cameras"),
            "{e}"
        );
    }

    #[test]
    fn bad_matrices_name_the_field() {
        let e = parse("K.txt", "585 0 320\n0 585 240\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "K.txt: intrinsics: matrix: expected 3 rows of 3 numbers, found 2 rows"
        );
        let e = parse("K.txt", "585 0 320\n0 x 240\n0 0 1\n")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "K.txt: intrinsics: line 2: 'x' is not a number");
        let e = parse("K.txt", "-585 0 320\n0 585 240\n0 0 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("matrix: focal lengths must be positive"), "{e}");
        let e = parse("K.txt", "585 0 320\n0 585 240\n0 0 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a pinhole matrix"), "{e}");
        let e = parse("K.txt", "585 3 320\n0 585 240\n0 0 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("skew 3 is not supported"), "{e}");
        assert!(!e.contains('\n'));
    }
}
