//! Reader tests on fixtures generated in code (PLY bytes written by hand, EXR
//! written with the `exr` crate, LAS/LAZ written with the `las` crate).

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lacuna::io::{DepthKind, Input, ReadError, ReadParams, SplitBy, read_views};
use lacuna::view::{InputKind, Intrinsics, P3, RangeView, ViewError};

// ---------------------------------------------------------------- helpers

/// Writes `bytes` to a temporary file and reads it with `params`.
fn read_with(bytes: &[u8], params: &ReadParams) -> Result<Vec<RangeView>, ReadError> {
    let mut f = tempfile::NamedTempFile::new().expect("temp file");
    f.write_all(bytes).expect("write temp file");
    read_views(&Input::Path(f.path().to_path_buf()), params)
}

fn read(bytes: &[u8]) -> Result<Vec<RangeView>, ReadError> {
    read_with(bytes, &ReadParams::default())
}

fn one(bytes: &[u8]) -> RangeView {
    let mut v = read(bytes).expect("readable");
    assert_eq!(v.len(), 1);
    v.remove(0)
}

fn err_line(bytes: &[u8]) -> String {
    let e = read(bytes).expect_err("must fail");
    let line = e.to_string();
    assert!(!line.contains('\n'), "one line: {line}");
    line
}

mod common;

/// Runs the ignored test `name` of this binary in a child process whose address
/// space is limited to 1 GiB, so that a hostile allocation aborts it.
fn run_memory_limited(name: &str) {
    common::run_ignored_test(name, None, Some(1 << 20));
}

/// Points of the scattered fixtures: the 4th is an invalid return at the origin.
const POINTS: [P3; 5] = [
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [1.0, 1.0, 1.5],
    [0.0, 0.0, 0.0],
    [2.0, 0.5, 1.25],
];

fn ascii_points_ply() -> Vec<u8> {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty float intensity\nend_header\n",
        POINTS.len()
    );
    for p in POINTS {
        s += &format!("{} {} {} 200 0.5\n", p[0], p[1], p[2]);
    }
    s.into_bytes()
}

/// A binary PLY of [`POINTS`] with an extra property between the coordinates.
fn binary_points_ply(big_endian: bool, double: bool) -> Vec<u8> {
    let (enc, t) = (
        if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        },
        if double { "double" } else { "float" },
    );
    let mut b = format!(
        "ply\nformat {enc} 1.0\nelement vertex {}\nproperty {t} x\nproperty uchar flags\nproperty {t} y\nproperty {t} z\nend_header\n",
        POINTS.len()
    )
    .into_bytes();
    for p in POINTS {
        for (k, c) in p.iter().enumerate() {
            match (double, big_endian) {
                (true, true) => b.extend(c.to_be_bytes()),
                (true, false) => b.extend(c.to_le_bytes()),
                (false, true) => b.extend((*c as f32).to_be_bytes()),
                (false, false) => b.extend((*c as f32).to_le_bytes()),
            }
            if k == 0 {
                b.push(7);
            }
        }
    }
    b
}

fn assert_is_points_fixture(v: &RangeView) {
    assert_eq!(v.kind, InputKind::PlyPoints);
    let expected: Vec<P3> = POINTS.iter().copied().filter(|p| *p != [0.0; 3]).collect();
    assert_eq!(v.points, expected);
    assert_eq!(v.invalid, 1);
    assert_eq!(v.viewpoint, [0.0; 3]);
    assert!(v.viewpoint_known);
    assert!(v.grid.is_none() && v.faces.is_none());
}

// ---------------------------------------------------------------- PLY

#[test]
fn ply_ascii_points_ignore_extra_properties() {
    assert_is_points_fixture(&one(&ascii_points_ply()));
}

#[test]
fn ply_binary_both_endians_float_and_double() {
    for big in [false, true] {
        for double in [false, true] {
            assert_is_points_fixture(&one(&binary_points_ply(big, double)));
        }
    }
}

#[test]
fn ply_crlf_header_and_viewpoint_param() {
    let text = String::from_utf8(ascii_points_ply())
        .unwrap()
        .replace('\n', "\r\n");
    let params = ReadParams {
        viewpoint: Some([1.0, 0.0, 1.0]),
        ..ReadParams::default()
    };
    let v = read_with(text.as_bytes(), &params).unwrap().remove(0);
    // now the first point is the invalid one and the origin is valid
    assert_eq!(v.points.len(), 4);
    assert_eq!(v.points[2], [0.0; 3]);
    assert_eq!(v.viewpoint, [1.0, 0.0, 1.0]);
}

#[test]
fn format_is_detected_by_magic_not_extension() {
    let mut f = tempfile::Builder::new().suffix(".exr").tempfile().unwrap();
    f.write_all(&ascii_points_ply()).unwrap();
    let v = read_views(&Input::Path(f.path().to_path_buf()), &ReadParams::default()).unwrap();
    assert_eq!(v[0].kind, InputKind::PlyPoints);
    let line = err_line(b"PLY\nformat ascii 1.0\n");
    assert!(line.contains("unknown format"), "{line}");
    assert!(matches!(
        read(b"").unwrap_err(),
        ReadError::UnknownFormat { .. }
    ));
}

fn mesh_ply_ascii(index_type: &str, faces: &str) -> Vec<u8> {
    format!(
        "ply\nformat ascii 1.0\nelement vertex 5\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar {index_type} vertex_indices\nproperty uchar material\nend_header\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n2 0 1\n{faces}",
        faces.lines().count()
    )
    .into_bytes()
}

#[test]
fn ply_mesh_fans_quads_for_every_index_type() {
    for t in ["uchar", "char", "short", "ushort", "int", "uint"] {
        let v = one(&mesh_ply_ascii(t, "4 0 1 2 3 9\n3 1 4 2 9\n"));
        assert_eq!(v.kind, InputKind::PlyMesh, "{t}");
        assert_eq!(
            v.faces.as_ref().unwrap(),
            &vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]],
            "{t}"
        );
        assert_eq!(v.dropped_faces, 0);
    }
}

#[test]
fn ply_binary_mesh_with_vertex_index_name() {
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_index\nend_header\n".to_vec();
    for p in [[0f32, 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 1., 1.]] {
        for c in p {
            b.extend(c.to_be_bytes());
        }
    }
    for face in [&[0i32, 1, 2][..], &[0, 2, 3]] {
        b.push(face.len() as u8);
        for i in face {
            b.extend(i.to_be_bytes());
        }
    }
    let v = one(&b);
    assert_eq!(v.faces.unwrap(), vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn ply_face_index_out_of_range_names_face_and_index() {
    let e = read(&mesh_ply_ascii("int", "3 0 1 2 0\n3 0 1 7 0\n")).unwrap_err();
    match &e {
        ReadError::Ply { element, index, .. } => {
            assert_eq!(element.as_deref(), Some("face"));
            assert_eq!(*index, Some(1));
        }
        other => panic!("wrong error {other:?}"),
    }
    let line = e.to_string();
    assert!(
        line.contains("element face record 1") && line.contains("vertex 7"),
        "{line}"
    );
    let e = read(&mesh_ply_ascii("int", "3 0 -1 2 0\n")).unwrap_err();
    assert!(e.to_string().contains("element face record 0"), "{e}");
}

/// A Stanford-like range grid: 4 columns x 3 rows, cells row-major from row 0,
/// `y` growing with the row (as in the Stanford scans), two empty cells and the
/// `bye` lines of the dragon and happy Buddha scans.
fn range_grid_ply() -> Vec<u8> {
    let (cols, rows) = (4, 3);
    let mut verts = Vec::new();
    let mut cells = Vec::new();
    for v in 0..rows {
        for u in 0..cols {
            if (u, v) == (1, 1) || (u, v) == (3, 0) {
                cells.push("0".to_string());
                continue;
            }
            cells.push(format!("1 {}", verts.len()));
            verts.push(format!(
                "{} {} {}",
                u as f64 * 0.1,
                v as f64 * 0.1,
                0.01 * u as f64
            ));
        }
    }
    let mut s = format!(
        "ply\nformat ascii 1.0\nobj_info is_cyberware_data 1\nobj_info num_cols {cols}\nobj_info num_rows {rows}\nbye\nbye\ncomment x\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement range_grid {}\nproperty list uchar int vertex_indices\nend_header\n",
        verts.len(),
        cells.len()
    );
    for l in verts.iter().chain(&cells) {
        s += l;
        s += " \n";
    }
    s.into_bytes()
}

#[test]
fn ply_range_grid_with_bye_lines_and_empty_cells() {
    let v = one(&range_grid_ply());
    assert_eq!(v.kind, InputKind::PlyGrid);
    let g = v.grid.as_ref().unwrap();
    assert_eq!((g.width, g.height), (4, 3));
    assert_eq!(v.points.len(), 10);
    assert_eq!(v.invalid, 0);
    // u = column, v = row, rows from 0 in file order
    for (p, px) in v.points.iter().zip(&g.pixels) {
        assert!((p[0] - px[0] as f64 * 0.1).abs() < 1e-6, "{p:?} {px:?}");
        assert!((p[1] - px[1] as f64 * 0.1).abs() < 1e-6, "{p:?} {px:?}");
    }
    assert!(!g.pixels.contains(&[1, 1]) && !g.pixels.contains(&[3, 0]));
    // assumed viewpoint: in front of the surface (+z for x right, y up), far away
    assert!(!v.viewpoint_known);
    assert!(v.viewpoint[2] > 3.0, "{:?}", v.viewpoint);
    let normal = [-0.1f64, 0.0, 1.0]; // the fixture's plane z = 0.1 x
    let d: Vec<f64> = (0..3)
        .map(|k| v.viewpoint[k] - [0.15, 0.1, 0.015][k])
        .collect();
    let len = d.iter().map(|c| c * c).sum::<f64>().sqrt();
    let nlen = normal.iter().map(|c| c * c).sum::<f64>().sqrt();
    let cos = (0..3).map(|k| d[k] * normal[k]).sum::<f64>() / (len * nlen);
    assert!(cos > 0.999, "viewpoint along the normal, cos {cos}");
}

#[test]
fn ply_range_grid_given_viewpoint_is_known() {
    let params = ReadParams {
        viewpoint: Some([0.0, 0.0, 5.0]),
        ..ReadParams::default()
    };
    let v = read_with(&range_grid_ply(), &params).unwrap().remove(0);
    assert!(v.viewpoint_known);
    assert_eq!(v.viewpoint, [0.0, 0.0, 5.0]);
}

#[test]
fn ply_range_grid_errors() {
    let text = String::from_utf8(range_grid_ply()).unwrap();
    let line = err_line(text.replace("num_cols 4", "num_cols 5").as_bytes());
    assert!(
        line.contains("element range_grid") && line.contains("num_cols 5"),
        "{line}"
    );
    let line = err_line(text.replacen("\n0 \n", "\n2 0 1 \n", 1).as_bytes());
    assert!(
        line.contains("element range_grid record") && line.contains("expected 0 or 1"),
        "{line}"
    );
    let line = err_line(text.replace("1 9 \n", "1 99 \n").as_bytes());
    assert!(
        line.contains("element range_grid record 11") && line.contains("vertex 99"),
        "{line}"
    );
    let line = err_line(text.replace("obj_info num_rows 3\n", "").as_bytes());
    assert!(line.contains("num_rows"), "{line}");
}

#[test]
fn ply_truncated_binary_is_a_clear_error() {
    let full = binary_points_ply(false, true);
    let line = err_line(&full[..full.len() - 5]);
    assert!(
        line.contains("PLY: element vertex announces 5 records but the file holds at most 4"),
        "{line}"
    );
    // truncated inside a list: found while reading
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    b.extend([0u8; 36]);
    b.push(3);
    b.extend([0u8; 12]);
    b.push(3);
    b.extend([0u8; 5]);
    let line = err_line(&b);
    assert!(
        line.contains("element face record 1") && line.contains("end of file"),
        "{line}"
    );
    let line = err_line(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5");
    assert!(line.contains("element vertex"), "{line}");
}

fn hostile_ply() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    b.resize(1024, 0);
    b
}

#[test]
fn ply_hostile_count_fails_fast() {
    let t = Instant::now();
    let line = err_line(&hostile_ply());
    assert!(t.elapsed() < Duration::from_secs(1));
    assert!(
        line.contains(
            "element vertex announces 1099511627776 records but the file holds at most 74"
        ),
        "{line}"
    );
    let ascii = b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    let line = err_line(ascii);
    assert!(line.contains("announces 4000000000 records"), "{line}");
}

#[test]
fn ply_hostile_inputs_stay_within_1gib() {
    run_memory_limited("child_hostile_inputs");
}

/// Run by [`ply_hostile_inputs_stay_within_1gib`] under a memory limit.
#[test]
#[ignore]
fn child_hostile_inputs() {
    assert!(read(&hostile_ply()).is_err());
    // a face announcing a list of 2^31 indices
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint uint vertex_indices\nend_header\n".to_vec();
    b.extend([0u8; 36]);
    b.extend(0x8000_0000u32.to_le_bytes());
    b.extend([0u8; 64]);
    assert!(read(&b).is_err());
    assert!(read(&hostile_exr()).is_err());
    assert!(read(&forged_las_count()).is_err());
}

#[test]
fn ply_other_bad_inputs() {
    let line = err_line(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
    assert!(line.contains("end_header"), "{line}");
    let line = err_line(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
    assert!(
        line.contains("element vertex") && line.contains("no property z"),
        "{line}"
    );
    let line = err_line(b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n1 x 3\n");
    assert!(line.contains("element vertex record 1"), "{line}");
    let line = err_line(b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n");
    assert!(line.contains("no element vertex"), "{line}");
    let line = err_line(b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nelement vertex 0\nproperty float y\nend_header\n");
    assert!(line.contains("declared twice"), "{line}");
}

#[test]
fn fewer_than_three_valid_points_is_an_error() {
    let b = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n0 0 0\n4 5 6\n";
    let e = read(b).unwrap_err();
    assert!(
        matches!(
            e,
            ReadError::View {
                source: ViewError::TooFewPoints {
                    valid: 2,
                    invalid: 1
                },
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn ply_from_standard_input() {
    common::run_ignored_test(
        "child_reads_stdin",
        Some(&binary_points_ply(true, false)),
        None,
    );
}

/// Run by [`ply_from_standard_input`] with a PLY on standard input.
#[test]
#[ignore]
fn child_reads_stdin() {
    let v = read_views(&Input::Stdin, &ReadParams::default()).unwrap();
    assert_is_points_fixture(&v[0]);
}

/// Prints views, points and invalid returns, or the error line, for every file
/// under the shared real-data folders. By hand only: `cargo test --test readers
/// -- --ignored survey --nocapture`.
#[test]
#[ignore]
fn survey_shared_real_data() {
    let roots = [
        "/work/shared/data/real/range_scans",
        "/work/shared/data/real/exr",
        "/work/shared/data/real/lidar_las",
    ];
    let mut files = Vec::new();
    for r in roots {
        collect(Path::new(r), &mut files);
    }
    files.sort();
    for f in files {
        let t = std::time::Instant::now();
        let line = match read_views(&Input::Path(f.clone()), &ReadParams::default()) {
            Ok(views) => {
                let points: usize = views.iter().map(|v| v.points.len()).sum();
                let invalid: usize = views.iter().map(|v| v.invalid).sum();
                let mut line = format!("views {} points {points} invalid {invalid}", views.len());
                for v in views.iter().filter(|v| v.kind == InputKind::PlyGrid) {
                    line += &grid_orientation(v);
                }
                line
            }
            Err(e) => format!("ERROR {e}"),
        };
        println!("{} | {line} | {:.2?}", f.display(), t.elapsed());
    }
}

/// For a range grid: how `x` and `y` change with the column and the row, and the
/// assumed viewpoint (evidence for the row direction documented in INPUTS.md).
fn grid_orientation(v: &RangeView) -> String {
    let Some(g) = &v.grid else {
        return String::new();
    };
    let n = v.points.len() as f64;
    let mean = |f: &dyn Fn(usize) -> f64| (0..v.points.len()).map(f).sum::<f64>() / n;
    let (mu, mv) = (
        mean(&|i| g.pixels[i][0] as f64),
        mean(&|i| g.pixels[i][1] as f64),
    );
    let (mx, my) = (mean(&|i| v.points[i][0]), mean(&|i| v.points[i][1]));
    let cov = |a: &dyn Fn(usize) -> f64, b: &dyn Fn(usize) -> f64| mean(&|i| a(i) * b(i));
    let dx_du = cov(&|i| g.pixels[i][0] as f64 - mu, &|i| v.points[i][0] - mx);
    let dy_dv = cov(&|i| g.pixels[i][1] as f64 - mv, &|i| v.points[i][1] - my);
    format!(
        " | cov(u,x) {dx_du:+.4} cov(v,y) {dy_dv:+.4} viewpoint [{:.3}, {:.3}, {:.3}]",
        v.viewpoint[0], v.viewpoint[1], v.viewpoint[2]
    )
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}

// ---------------------------------------------------------------- EXR

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding as ExrEncoding, FlatSamples, Image, ImageAttributes,
    IntegerBounds, Layer, LayerAttributes, SmallVec, Vec2, WritableImage, f16,
};

type ExrLayer = Layer<AnyChannels<FlatSamples>>;

const W: usize = 5;
const H: usize = 4;

/// Depth of the EXR fixtures: `1 + 0.1 u + 0.2 v`, except four invalid or far
/// pixels on row 0: 0, NaN, 100 (far), -1.
fn depth_at(u: usize, v: usize) -> f32 {
    match (u, v) {
        (0, 0) => 0.0,
        (1, 0) => f32::NAN,
        (2, 0) => 100.0,
        (3, 0) => -1.0,
        _ => 1.0 + 0.1 * u as f32 + 0.2 * v as f32,
    }
}

fn depths() -> Vec<f32> {
    (0..H)
        .flat_map(|v| (0..W).map(move |u| depth_at(u, v)))
        .collect()
}

fn exr_layer(
    name: Option<&str>,
    position: Vec2<i32>,
    channels: Vec<(&str, FlatSamples)>,
) -> ExrLayer {
    let mut attributes = name.map_or_else(LayerAttributes::default, LayerAttributes::named);
    attributes.layer_position = position;
    let list: Vec<AnyChannel<FlatSamples>> = channels
        .into_iter()
        .map(|(n, s)| AnyChannel::new(n, s))
        .collect();
    Layer::new(
        (W, H),
        attributes,
        ExrEncoding::FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(list)),
    )
}

fn exr_bytes(layers: Vec<ExrLayer>) -> Vec<u8> {
    let bounds = IntegerBounds::new(Vec2(0, 0), Vec2(W, H));
    let image = Image::from_layers(ImageAttributes::new(bounds), layers);
    let mut c = Cursor::new(Vec::new());
    image.write().to_buffered(&mut c).expect("write exr");
    c.into_inner()
}

fn z_exr(samples: FlatSamples, position: Vec2<i32>) -> Vec<u8> {
    exr_bytes(vec![exr_layer(
        None,
        position,
        vec![("Z", samples), ("G", FlatSamples::F32(vec![0.5; W * H]))],
    )])
}

/// Checks the view against [`depth_at`] through `k` (planar depth, tolerance `tol`).
fn assert_depth_view(v: &RangeView, max_valid: f32, tol: f64) {
    assert_eq!(v.kind, InputKind::Exr);
    let k = v.intrinsics.expect("intrinsics");
    let g = v.grid.as_ref().unwrap();
    assert_eq!((g.width, g.height), (W as u32, H as u32));
    let expected_valid = depths()
        .iter()
        .filter(|d| d.is_finite() && **d > 0.0 && **d <= max_valid)
        .count();
    assert_eq!(v.points.len(), expected_valid);
    assert_eq!(v.invalid, W * H - expected_valid);
    for (p, &[u, row]) in v.points.iter().zip(&g.pixels) {
        let want = k.unproject_planar(
            u as f64,
            row as f64,
            depth_at(u as usize, row as usize) as f64,
        );
        for c in 0..3 {
            assert!(
                (p[c] - want[c]).abs() < tol,
                "pixel ({u},{row}): {p:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn exr_float_depth_with_offset_data_window() {
    let v = one(&z_exr(FlatSamples::F32(depths()), Vec2(-7, 20)));
    assert_depth_view(&v, 1000.0, 1e-6);
    assert_eq!(
        v.intrinsics.unwrap(),
        Intrinsics::from_hfov(W as u32, H as u32, 60.0)
    );
    assert_eq!(v.viewpoint, [0.0; 3]);
}

#[test]
fn exr_half_depth() {
    let half = depths().into_iter().map(f16::from_f32).collect();
    assert_depth_view(
        &one(&z_exr(FlatSamples::F16(half), Vec2(0, 0))),
        1000.0,
        2e-3 * 100.0,
    );
}

#[test]
fn exr_uint_depth() {
    let ints: Vec<u32> = (0..W * H).map(|i| i as u32).collect();
    let v = one(&z_exr(FlatSamples::U32(ints), Vec2(3, 3)));
    assert_eq!(v.points.len(), W * H - 1); // only depth 0 is invalid
    let g = v.grid.unwrap();
    let i = g.pixels.iter().position(|&px| px == [4, 3]).unwrap();
    assert!((v.points[i][2] - 19.0).abs() < 1e-12);
}

#[test]
fn exr_max_depth_radial_and_given_intrinsics() {
    let bytes = z_exr(FlatSamples::F32(depths()), Vec2(0, 0));
    let params = ReadParams {
        max_depth: Some(50.0),
        fx: Some(100.0),
        cy: Some(0.0),
        hfov: 90.0,
        ..ReadParams::default()
    };
    let v = read_with(&bytes, &params).unwrap().remove(0);
    assert_depth_view(&v, 50.0, 1e-6);
    let k = v.intrinsics.unwrap();
    let d = Intrinsics::from_hfov(W as u32, H as u32, 90.0);
    assert_eq!(
        k,
        Intrinsics {
            fx: 100.0,
            fy: d.fy,
            cx: d.cx,
            cy: 0.0
        }
    );
    let params = ReadParams {
        depth: DepthKind::Radial,
        ..ReadParams::default()
    };
    let v = read_with(&bytes, &params).unwrap().remove(0);
    let g = v.grid.unwrap();
    for (p, &[u, row]) in v.points.iter().zip(&g.pixels) {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((n - depth_at(u as usize, row as usize) as f64).abs() < 1e-6);
    }
}

fn multipart_exr() -> Vec<u8> {
    let rgb = exr_layer(
        Some("rgb"),
        Vec2(0, 0),
        vec![
            ("R", FlatSamples::F32(vec![2.0; W * H])),
            ("G", FlatSamples::F32(vec![0.0; W * H])),
            ("B", FlatSamples::F32(vec![0.0; W * H])),
        ],
    );
    let cam = exr_layer(
        Some("cam"),
        Vec2(0, 0),
        vec![("Z", FlatSamples::F32(depths()))],
    );
    exr_bytes(vec![rgb, cam])
}

#[test]
fn exr_multipart_part_and_channel_selection() {
    let bytes = multipart_exr();
    assert_depth_view(&one(&bytes), 1000.0, 1e-6); // Z of part 1 beats R of part 0
    let with = |part: Option<&str>, channel: Option<&str>| {
        let params = ReadParams {
            part: part.map(str::to_string),
            channel: channel.map(str::to_string),
            ..ReadParams::default()
        };
        read_with(&bytes, &params)
    };
    let r = with(Some("0"), None).unwrap().remove(0);
    assert_eq!(r.points.len(), W * H);
    assert!(r.points.iter().all(|p| p[2] == 2.0));
    assert_depth_view(&with(Some("cam"), None).unwrap()[0], 1000.0, 1e-6);
    assert_depth_view(&with(None, Some("cam.Z")).unwrap()[0], 1000.0, 1e-6);
    assert_depth_view(&with(Some("1"), Some("Z")).unwrap()[0], 1000.0, 1e-6);
    let line = with(Some("7"), None).unwrap_err().to_string();
    assert!(
        line.contains("no part 7") && line.contains("1 (cam)"),
        "{line}"
    );
    let line = with(None, Some("rgb.Z")).unwrap_err().to_string();
    assert!(
        line.contains("no depth channel rgb.Z") && line.contains("B, G, R"),
        "{line}"
    );
}

#[test]
fn exr_without_depth_channel_lists_channels() {
    let bytes = exr_bytes(vec![exr_layer(
        None,
        Vec2(0, 0),
        vec![
            ("A", FlatSamples::F32(vec![1.0; W * H])),
            ("B", FlatSamples::F32(vec![1.0; W * H])),
        ],
    )]);
    let line = err_line(&bytes);
    assert!(
        line.contains("no depth channel Z or depth or Y or R") && line.contains("A, B"),
        "{line}"
    );
}

#[test]
fn exr_all_invalid_depth_is_too_few_points() {
    let e = read(&z_exr(
        FlatSamples::F32(vec![f32::INFINITY; W * H]),
        Vec2(0, 0),
    ))
    .unwrap_err();
    assert!(
        matches!(
            e,
            ReadError::View {
                source: ViewError::TooFewPoints {
                    valid: 0,
                    invalid: 20
                },
                ..
            }
        ),
        "{e:?}"
    );
}

/// Where the value of header attribute `key` (`name\0type\0`) starts.
fn attribute_value(b: &[u8], key: &[u8]) -> Option<usize> {
    b.windows(key.len())
        .position(|w| w == key)
        .map(|at| at + key.len() + 4)
}

/// A valid uncompressed EXR (one scanline per chunk) whose data window is then
/// forged to 2^28 x 2^28 pixels, with a matching chunk count so that the `exr`
/// crate's own checks pass and ours must refuse it.
fn hostile_exr() -> Vec<u8> {
    let mut layer = exr_layer(None, Vec2(0, 0), vec![("Z", FlatSamples::F32(depths()))]);
    layer.encoding = ExrEncoding::UNCOMPRESSED;
    let mut b = exr_bytes(vec![layer]);
    let side = 1i32 << 28;
    let at = attribute_value(&b, b"dataWindow\0box2i\0").expect("dataWindow");
    b[at + 8..at + 12].copy_from_slice(&(side - 1).to_le_bytes());
    b[at + 12..at + 16].copy_from_slice(&(side - 1).to_le_bytes());
    if let Some(at) = attribute_value(&b, b"chunkCount\0int\0") {
        b[at..at + 4].copy_from_slice(&side.to_le_bytes());
    }
    b
}

#[test]
fn exr_hostile_data_window_is_refused() {
    let t = Instant::now();
    let line = err_line(&hostile_exr());
    assert!(t.elapsed() < Duration::from_secs(1));
    assert!(
        line.contains("EXR: data window 268435456x268435456 needs"),
        "{line}"
    );
}

#[test]
fn exr_truncated_is_an_error() {
    let b = z_exr(FlatSamples::F32(depths()), Vec2(0, 0));
    for cut in [20, b.len() / 2, b.len() - 3] {
        let line = err_line(&b[..cut]);
        assert!(line.contains("EXR"), "{line}");
    }
}

/// The deep sample of the OpenEXR test images; by hand only (reads /work/shared).
#[test]
#[ignore]
fn exr_deep_is_refused() {
    let p = "/work/shared/data/real/exr/openexr_images/LowResLeftView_Trunks_deep.exr";
    let e = read_views(&Input::Path(p.into()), &ReadParams::default()).unwrap_err();
    assert!(e.to_string().contains("deep EXR is not supported"), "{e}");
}

// ---------------------------------------------------------------- LAS / LAZ

fn las_points() -> Vec<(P3, u16)> {
    common::lasfile::points()
}

fn las_bytes(compressed: bool) -> Vec<u8> {
    common::lasfile::bytes(compressed)
}

#[test]
fn las_and_laz_one_view_or_split_by_source() {
    for compressed in [false, true] {
        let bytes = las_bytes(compressed);
        let v = one(&bytes);
        assert_eq!(v.kind, InputKind::Las);
        assert_eq!(v.name, None);
        let want: Vec<P3> = las_points().into_iter().map(|(p, _)| p).collect();
        assert_eq!(v.points.len(), want.len());
        for (a, b) in v.points.iter().zip(&want) {
            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-6), "{a:?} {b:?}");
        }
        let params = ReadParams {
            split_by: SplitBy::Source,
            ..ReadParams::default()
        };
        let views = read_with(&bytes, &params).unwrap();
        let names: Vec<_> = views.iter().map(|v| v.name.clone().unwrap()).collect();
        assert_eq!(names, ["source-1", "source-7"]);
        assert_eq!(views[0].points.len(), 3);
        assert_eq!(views[1].points.len(), 4);
        assert!((views[1].points[1][0] - 500_002.25).abs() < 1e-6);
    }
}

#[test]
fn las_default_origin_viewpoint_is_assumed() {
    for compressed in [false, true] {
        let bytes = las_bytes(compressed);
        let v = one(&bytes);
        assert!(!v.viewpoint_known);
        assert_eq!(v.viewpoint, [0.0; 3]);
        let params = ReadParams {
            viewpoint: Some([500_000.0, 4_000_000.0, 3000.0]),
            split_by: SplitBy::Source,
            ..ReadParams::default()
        };
        for v in read_with(&bytes, &params).unwrap() {
            assert!(v.viewpoint_known);
            assert_eq!(v.viewpoint, [500_000.0, 4_000_000.0, 3000.0]);
        }
    }
}

/// A LAS whose header announces 2^32 - 1 points for 7 records.
fn forged_las_count() -> Vec<u8> {
    let mut b = las_bytes(false);
    b[107..111].copy_from_slice(&u32::MAX.to_le_bytes());
    b
}

#[test]
fn las_bad_and_truncated_files() {
    let line = err_line(&forged_las_count());
    assert!(line.contains("LAS"), "{line}");
    let b = las_bytes(false);
    let line = err_line(&b[..b.len() - 10]);
    assert!(line.contains("LAS"), "{line}");
    let line = err_line(&b[..50]);
    assert!(line.contains("LAS"), "{line}");
    let z = las_bytes(true);
    let line = err_line(&z[..z.len() - 30]);
    assert!(line.contains("LAS"), "{line}");
}

/// Truncated point data is named as docs/INPUTS.md promises: `LAS: point <i> of
/// <n>: <reason>`, for the LAZ sample cut anywhere in its points and for a LAS
/// cut inside a record.
#[test]
fn truncated_las_and_laz_name_the_point() {
    let laz = std::fs::read(common::data("autzen_trim.laz")).unwrap();
    for keep in [3_000, 200_000, laz.len() - 21] {
        let line = err_line(&laz[..keep]);
        assert!(line.contains("LAS: point 0 of 110000: "), "{keep}: {line}");
        assert!(line.contains("(truncated)"), "{keep}: {line}");
    }
    let las = las_bytes(false);
    let line = err_line(&las[..las.len() - 10]);
    assert!(
        line.contains("LAS: point ") && line.contains(" of 7"),
        "{line}"
    );
}

/// Binary vertices of mixed scalar types, both endiannesses: the one-pass decoder
/// reads `x y z` wherever they sit in the record, whatever their types.
#[test]
fn binary_vertices_of_mixed_scalar_types_decode_exactly() {
    for big in [false, true] {
        let format = if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement vertex 3\nproperty uchar a\nproperty short x\nproperty double y\nproperty float z\nproperty int b\nend_header\n"
        )
        .into_bytes();
        let pts: [(i16, f64, f32); 3] = [(-3, 0.125, 2.5), (7, -1.0e-3, 3.25), (1000, 2.0, 4.0)];
        for (i, (x, y, z)) in pts.iter().enumerate() {
            bytes.push(i as u8);
            if big {
                bytes.extend_from_slice(&x.to_be_bytes());
                bytes.extend_from_slice(&y.to_be_bytes());
                bytes.extend_from_slice(&z.to_be_bytes());
                bytes.extend_from_slice(&(i as i32 * 11).to_be_bytes());
            } else {
                bytes.extend_from_slice(&x.to_le_bytes());
                bytes.extend_from_slice(&y.to_le_bytes());
                bytes.extend_from_slice(&z.to_le_bytes());
                bytes.extend_from_slice(&(i as i32 * 11).to_le_bytes());
            }
        }
        let views = lacuna::io::read_views_from_bytes(
            "mixed.ply",
            bytes.clone(),
            &lacuna::io::ReadParams::default(),
        )
        .unwrap();
        let got = &views[0].points;
        for (p, (x, y, z)) in got.iter().zip(pts) {
            assert_eq!(*p, [f64::from(x), y, f64::from(z)], "{format}");
        }
        // One byte short: a clear error naming the element and the record.
        bytes.pop();
        let err = lacuna::io::read_views_from_bytes(
            "mixed.ply",
            bytes,
            &lacuna::io::ReadParams::default(),
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("mixed.ply") && msg.contains("vertex"), "{msg}");
    }
}
