//! Depth-image readers (16-bit PNG, ...) and intrinsics files, on images
//! generated here with an analytic depth and on the real Kinect frames shipped
//! in `data/7scenes/` (figures checked with an independent decoder, see
//! `docs/INPUTS.md`).

use std::io::Write;
use std::path::Path;

mod common;
use common::{data, files_in, run, run_ok, stderr, stdout, write};

use lacuna::io::depth::Sensor;
use lacuna::io::{Input, ReadError, ReadParams, read_views};
use lacuna::view::{InputKind, Intrinsics, RangeView};

// ---------------------------------------------------------------- helpers

fn temp_file(bytes: &[u8]) -> tempfile::NamedTempFile {
    let mut f = tempfile::NamedTempFile::new().expect("temp file");
    f.write_all(bytes).expect("write temp file");
    f
}

fn read_with(bytes: &[u8], params: &ReadParams) -> Result<Vec<RangeView>, ReadError> {
    let f = temp_file(bytes);
    read_views(&Input::Path(f.path().to_path_buf()), params)
}

fn one(bytes: &[u8], params: &ReadParams) -> RangeView {
    let mut v = read_with(bytes, params).expect("readable");
    assert_eq!(v.len(), 1);
    v.remove(0)
}

fn err_line(bytes: &[u8], params: &ReadParams) -> String {
    let line = read_with(bytes, params).expect_err("must fail").to_string();
    assert!(!line.contains('\n'), "one line: {line}");
    line
}

/// A 16-bit grayscale PNG written with the `png` crate (not lacuna's writer).
fn png16(width: u32, height: u32, samples: &[u16]) -> Vec<u8> {
    common::images::png16(width, height, samples)
}

const W: u32 = 8;
const H: u32 = 6;

/// Raw value of pixel (u, v) of the generated images: `1000 + 10 u + 100 v`,
/// except three invalid pixels on row 0: 0, 65535 and (in the TUM image) 0.
fn raw_at(u: u32, v: u32) -> u16 {
    match (u, v) {
        (0, 0) => 0,
        (1, 0) => 65535,
        _ => (1000 + 10 * u + 100 * v) as u16,
    }
}

fn raw_image() -> Vec<u16> {
    (0..H)
        .flat_map(|v| (0..W).map(move |u| raw_at(u, v)))
        .collect()
}

/// Checks that every valid point is the back-projection of its pixel with
/// depth `metres(raw)` through `k`.
fn assert_points(v: &RangeView, k: Intrinsics, metres: impl Fn(u16) -> Option<f64>) {
    let g = v.grid.as_ref().expect("organized");
    assert_eq!((g.width, g.height), (W, H));
    assert_eq!(v.intrinsics, Some(k));
    let mut expected = 0;
    for vv in 0..H {
        for u in 0..W {
            if metres(raw_at(u, vv)).is_some() {
                expected += 1;
            }
        }
    }
    assert_eq!(v.points.len(), expected);
    assert_eq!(v.invalid, (W * H) as usize - expected);
    for (p, &[u, vv]) in v.points.iter().zip(&g.pixels) {
        let z = metres(raw_at(u, vv)).expect("valid pixel");
        let want = [
            (f64::from(u) - k.cx) * z / k.fx,
            (f64::from(vv) - k.cy) * z / k.fy,
            z,
        ];
        for c in 0..3 {
            assert!(
                (p[c] - want[c]).abs() < 1e-12,
                "pixel ({u},{vv}): {p:?} vs {want:?}"
            );
        }
    }
}

// ---------------------------------------------------------------- PNG

#[test]
fn png_millimetres_by_default_with_hfov_intrinsics() {
    let v = one(&png16(W, H, &raw_image()), &ReadParams::default());
    assert_eq!(v.kind, InputKind::Png);
    // 65535 is a depth of 65.535 m unless declared invalid
    let k = Intrinsics::from_hfov(W, H, 60.0);
    assert_points(&v, k, |r| (r != 0).then(|| f64::from(r) / 1000.0));
}

#[test]
fn png_scale_sensor_invalid_and_max_depth() {
    let bytes = png16(W, H, &raw_image());
    let k = Intrinsics {
        fx: 7.0,
        fy: 6.0,
        cx: 3.5,
        cy: 2.5,
    };
    let given = ReadParams {
        fx: Some(k.fx),
        fy: Some(k.fy),
        cx: Some(k.cx),
        cy: Some(k.cy),
        ..ReadParams::default()
    };
    let tum = ReadParams {
        sensor: Some(Sensor::Tum),
        invalid: vec![65535.0],
        ..given.clone()
    };
    assert_points(&one(&bytes, &tum), k, |r| {
        (r != 0 && r != 65535).then(|| f64::from(r) / 5000.0)
    });
    let scaled = ReadParams {
        depth_scale: Some(100.0),
        max_depth: Some(15.0),
        ..given.clone()
    };
    assert_points(&one(&bytes, &scaled), k, |r| {
        let d = f64::from(r) / 100.0;
        (r != 0 && d <= 15.0).then_some(d)
    });
    let kitti = ReadParams {
        sensor: Some(Sensor::Kitti),
        ..given.clone()
    };
    assert_points(&one(&bytes, &kitti), k, |r| {
        (r != 0).then(|| f64::from(r) / 256.0)
    });
}

#[test]
fn png_sun_rotation_and_nyu_disparity() {
    let k = Intrinsics::from_hfov(W, H, 60.0);
    // SUN3D stores depth in mm rotated left by 3 bits
    let rotated: Vec<u16> = raw_image().iter().map(|r| r.rotate_left(3)).collect();
    let p = ReadParams {
        sensor: Some(Sensor::Sun),
        invalid: vec![f64::from(65535u16.rotate_left(3))],
        ..ReadParams::default()
    };
    assert_points(&one(&png16(W, H, &rotated), &p), k, |r| {
        (r != 0 && r != 65535).then(|| f64::from(r) / 1000.0)
    });
    // NYU raw disparity: 2047 invalid; values past the pole invalid too
    let disparity: Vec<u16> = raw_image()
        .iter()
        .map(|&r| {
            if r == 65535 {
                2047
            } else {
                r.saturating_sub(400)
            }
        })
        .collect();
    let p = ReadParams {
        sensor: Some(Sensor::NyuRaw),
        ..ReadParams::default()
    };
    let v = one(&png16(W, H, &disparity), &p);
    let g = v.grid.as_ref().unwrap();
    for (pt, &[u, vv]) in v.points.iter().zip(&g.pixels) {
        let d = f64::from(raw_at(u, vv) - 400);
        assert!(d < 1092.5);
        assert!((pt[2] - 351.3 / (1092.5 - d)).abs() < 1e-12);
    }
    let expected = disparity
        .iter()
        .filter(|&&d| d != 0 && d != 2047 && f64::from(d) < 1092.5)
        .count();
    assert_eq!(v.points.len(), expected);
}

#[test]
fn png_that_is_not_a_depth_image_says_so() {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, 2, 2);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().unwrap();
    w.write_image_data(&[0u8; 12]).unwrap();
    w.finish().unwrap();
    let e = err_line(&out, &ReadParams::default());
    assert!(
        e.ends_with(
            ": PNG: 8-bit RGB image, not a depth image (depth PNGs are 16-bit single-channel grayscale)"
        ),
        "{e}"
    );
}

#[test]
fn png_all_invalid_is_too_few_points() {
    let e = err_line(&png16(4, 4, &[0; 16]), &ReadParams::default());
    assert!(
        e.contains("only 0 valid points (16 invalid dropped)"),
        "{e}"
    );
}

#[test]
fn png_truncated_is_an_error() {
    let bytes = png16(W, H, &raw_image());
    let e = err_line(&bytes[..bytes.len() - 20], &ReadParams::default());
    assert!(e.contains(": PNG: bad pixel data"), "{e}");
}

/// CRC-32 (ISO-HDLC) of a PNG chunk's type and data.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A valid small PNG whose IHDR announces 2^30 x 2^30 pixels (CRC fixed).
fn hostile_png() -> Vec<u8> {
    let mut b = png16(4, 4, &[1000; 16]);
    // signature (8), length (4), "IHDR" (4), width, height ...
    b[16..20].copy_from_slice(&(1u32 << 30).to_be_bytes());
    b[20..24].copy_from_slice(&(1u32 << 30).to_be_bytes());
    let crc = crc32(&b[12..29]);
    b[29..33].copy_from_slice(&crc.to_be_bytes());
    b
}

#[test]
fn png_hostile_header_is_refused_before_allocating() {
    let e = err_line(&hostile_png(), &ReadParams::default());
    assert!(
        e.contains(": PNG: 1073741824x1073741824 pixels need"),
        "{e}"
    );
    assert!(e.contains("implausible for a file of"), "{e}");
}

#[test]
fn png_hostile_header_stays_within_1gib() {
    common::run_ignored_test("child_hostile_png", None, Some(1 << 20));
}

#[test]
#[ignore]
fn child_hostile_png() {
    assert!(read_with(&hostile_png(), &ReadParams::default()).is_err());
}

#[test]
fn format_is_told_by_magic_not_name() {
    let f = tempfile::Builder::new().suffix(".exr").tempfile().unwrap();
    std::fs::write(f.path(), png16(W, H, &raw_image())).unwrap();
    let v = read_views(&Input::Path(f.path().to_path_buf()), &ReadParams::default()).unwrap();
    assert_eq!(v[0].kind, InputKind::Png);
}

// ---------------------------------------------------------------- PGM, TIFF, NPY

/// A raw PGM of the generated image, either byte order.
fn pgm16(little: bool) -> Vec<u8> {
    let mut b = format!("P5\n# depth\n{W} {H}\n65535\n").into_bytes();
    for r in raw_image() {
        b.extend_from_slice(&if little {
            r.to_le_bytes()
        } else {
            r.to_be_bytes()
        });
    }
    b
}

#[test]
fn pgm_both_byte_orders_read_the_same_depths() {
    let k = Intrinsics::from_hfov(W, H, 60.0);
    let p = ReadParams {
        invalid: vec![65535.0],
        ..ReadParams::default()
    };
    for little in [false, true] {
        let v = one(&pgm16(little), &p);
        assert_eq!(v.kind, InputKind::Pgm);
        assert_points(&v, k, |r| {
            (r != 0 && r != 65535).then(|| f64::from(r) / 1000.0)
        });
        let layout = &v.depth.as_ref().unwrap().layout;
        assert!(
            matches!(layout, lacuna::io::depth::Layout::Pgm { little_endian, detected: true, .. } if *little_endian == little),
            "{layout:?}"
        );
    }
    // forced the wrong way round, the samples are byte-swapped
    let p = ReadParams {
        byte_order: Some(lacuna::io::depth::ByteOrder::Big),
        ..ReadParams::default()
    };
    let v = one(&pgm16(true), &p);
    let g = v.grid.as_ref().unwrap();
    let i = g.pixels.iter().position(|&px| px == [2, 0]).unwrap();
    let z = v.points[i][2];
    assert_eq!(z, f64::from(raw_at(2, 0).swap_bytes()) / 1000.0);
}

#[test]
fn pgm_plain_ascii_and_bad_files() {
    let mut text = format!("P2\n{W} {H}\n65535\n");
    for r in raw_image() {
        text += &format!("{r}\n");
    }
    let v = one(text.as_bytes(), &ReadParams::default());
    assert_points(&v, Intrinsics::from_hfov(W, H, 60.0), |r| {
        (r != 0).then(|| f64::from(r) / 1000.0)
    });
    let e = err_line(&pgm16(false)[..60], &ReadParams::default());
    assert!(
        e.contains(": PGM: 8x6 16-bit samples need 96 bytes, the file holds"),
        "{e}"
    );
    let e = err_line(b"P5\n4 4\n255\n0123456789abcdef", &ReadParams::default());
    assert!(
        e.contains("8-bit PGM (maxval 255) cannot hold depth"),
        "{e}"
    );
    let e = err_line(
        b"P5\n1000000 1000000\n65535\n\0\0\0\0",
        &ReadParams::default(),
    );
    assert!(
        e.contains("need 2000000000000 bytes, the file holds 4"),
        "{e}"
    );
}

fn tiff_bytes<C: tiff::encoder::colortype::ColorType>(data: &[C::Inner]) -> Vec<u8>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    common::images::tiff::<C>(W, H, data)
}

#[test]
fn tiff_u16_millimetres_and_f32_metres() {
    let k = Intrinsics::from_hfov(W, H, 60.0);
    let v = one(
        &tiff_bytes::<tiff::encoder::colortype::Gray16>(&raw_image()),
        &ReadParams::default(),
    );
    assert_eq!(v.kind, InputKind::Tiff);
    assert_points(&v, k, |r| (r != 0).then(|| f64::from(r) / 1000.0));
    // float metres: 65535 -> NaN, the rest raw / 1000 as f32
    let f: Vec<f32> = raw_image()
        .iter()
        .map(|&r| {
            if r == 65535 {
                f32::NAN
            } else {
                f32::from(r) / 1000.0
            }
        })
        .collect();
    let v = one(
        &tiff_bytes::<tiff::encoder::colortype::Gray32Float>(&f),
        &ReadParams::default(),
    );
    assert_points(&v, k, |r| {
        (r != 0 && r != 65535).then(|| f64::from(f32::from(r) / 1000.0))
    });
    // an RGB TIFF says what it is
    let rgb = {
        let mut out = std::io::Cursor::new(Vec::new());
        tiff::encoder::TiffEncoder::new(&mut out)
            .unwrap()
            .write_image::<tiff::encoder::colortype::RGB8>(2, 2, &[0u8; 12])
            .unwrap();
        out.into_inner()
    };
    let e = err_line(&rgb, &ReadParams::default());
    assert!(e.contains(": TIFF: RGB(8) image, not a depth image"), "{e}");
}

#[test]
fn tiff_hostile_dimensions_are_refused() {
    // the tag values of ImageWidth (256) and ImageLength (257) set to 2^31
    let mut b = tiff_bytes::<tiff::encoder::colortype::Gray16>(&raw_image());
    let ifd = u32::from_le_bytes([b[4], b[5], b[6], b[7]]) as usize;
    let entries = u16::from_le_bytes([b[ifd], b[ifd + 1]]) as usize;
    for i in 0..entries {
        let e = ifd + 2 + 12 * i;
        let tag = u16::from_le_bytes([b[e], b[e + 1]]);
        let typ = u16::from_le_bytes([b[e + 2], b[e + 3]]);
        if tag == 256 || tag == 257 {
            assert_eq!(typ, 4, "LONG");
            b[e + 8..e + 12].copy_from_slice(&(1u32 << 31).to_le_bytes());
        }
    }
    let e = err_line(&b, &ReadParams::default());
    assert!(e.contains(": TIFF: "), "{e}");
    assert!(!e.contains("panicked"));
}

/// An `.npy` file written by hand (version 1.0 header, padded to 64 bytes).
fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
    common::images::npy(descr, fortran, shape, data)
}

#[test]
fn npy_every_dtype_and_order() {
    let k = Intrinsics::from_hfov(W, H, 60.0);
    let shape = format!("({H}, {W})");
    let raw = raw_image();
    let le: Vec<u8> = raw.iter().flat_map(|r| r.to_le_bytes()).collect();
    let mm = |r: u16| (r != 0).then(|| f64::from(r) / 1000.0);
    let v = one(&npy("<u2", false, &shape, &le), &ReadParams::default());
    assert_eq!(v.kind, InputKind::Npy);
    assert_points(&v, k, mm);
    // big-endian, and (H, W, 1)
    let be: Vec<u8> = raw.iter().flat_map(|r| r.to_be_bytes()).collect();
    assert_points(
        &one(
            &npy(">u2", false, &format!("({H}, {W}, 1)"), &be),
            &ReadParams::default(),
        ),
        k,
        mm,
    );
    // Fortran order: column by column
    let cols: Vec<u8> = (0..W)
        .flat_map(|u| (0..H).map(move |v| raw_at(u, v)))
        .flat_map(|r| r.to_le_bytes())
        .collect();
    assert_points(
        &one(&npy("<u2", true, &shape, &cols), &ReadParams::default()),
        k,
        mm,
    );
    // float32 and float64 metres
    let m = |r: u16| (r != 0).then(|| f64::from(r) / 1000.0);
    let f4: Vec<u8> = raw
        .iter()
        .flat_map(|&r| (f32::from(r) / 1000.0).to_le_bytes())
        .collect();
    assert_points(
        &one(&npy("<f4", false, &shape, &f4), &ReadParams::default()),
        k,
        |r| m(r).map(|_| f64::from(f32::from(r) / 1000.0)),
    );
    let f8: Vec<u8> = raw
        .iter()
        .flat_map(|&r| (f64::from(r) / 1000.0).to_be_bytes())
        .collect();
    assert_points(
        &one(&npy(">f8", false, &shape, &f8), &ReadParams::default()),
        k,
        m,
    );
}

#[test]
fn npy_bad_and_hostile_headers() {
    let e = err_line(
        &npy("<u2", false, "(1073741824, 1073741824)", &[0; 8]),
        &ReadParams::default(),
    );
    assert!(e.contains(": NPY: shape [1073741824, 1073741824] of <u2 needs 2305843009213693952 data bytes, the file holds 8"), "{e}");
    let e = err_line(
        &npy("<i4", false, "(2, 2)", &[0; 16]),
        &ReadParams::default(),
    );
    assert!(e.contains("dtype <i4; depth arrays are uint16"), "{e}");
    let e = err_line(
        &npy("<u2", false, "(2, 2, 3)", &[0; 24]),
        &ReadParams::default(),
    );
    assert!(
        e.contains("shape [2, 2, 3]; a depth array is (H, W)"),
        "{e}"
    );
    let e = err_line(b"\x93NUMPY\x01\x00\xff\xff{'descr'", &ReadParams::default());
    assert!(e.contains(": NPY: bad header"), "{e}");
}

// ---------------------------------------------------------------- known formats lacuna does not read

#[test]
fn unsupported_known_formats_say_what_to_do() {
    let p = ReadParams::default();
    let cases: [(&[u8], &str); 6] = [
        (
            b"# Blender OBJ\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "OBJ mesh is not read by lacuna: convert it to PLY",
        ),
        (
            b"\xff\xd8\xff\xe0\x00\x10JFIF",
            "JPEG is not read by lacuna: JPEG is 8-bit and lossy",
        ),
        (
            b"# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n",
            "PCD (PCL point cloud) is not read by lacuna: convert it to PLY (pcl_pcd2ply",
        ),
        (
            b"OFF\n3 1 0\n",
            "OFF mesh is not read by lacuna: convert it to PLY",
        ),
        (
            b"solid cube\n facet normal 0 0 1\n",
            "STL mesh is not read by lacuna",
        ),
        (
            b"ASTM-E57\x00\x00",
            "E57 is not read by lacuna: convert the scans to PLY",
        ),
    ];
    for (bytes, want) in cases {
        let e = err_line(bytes, &p);
        assert!(e.contains(want), "{e}");
    }
    let e = err_line(b"hello world\n", &p);
    assert!(
        e.ends_with(
            ": unknown format (expected PLY, LAS/LAZ, or a depth image: EXR, 16-bit PNG, PGM, TIFF, .npy)"
        ),
        "{e}"
    );
}

// ---------------------------------------------------------------- intrinsics files

#[test]
fn intrinsics_file_is_used_and_explicit_values_override_it() {
    let bytes = png16(W, H, &raw_image());
    let k_file = temp_file(b"6 0 3.5\n0 5 2.5\n0 0 1\n");
    let path = k_file.path().display().to_string();
    let p = ReadParams {
        intrinsics: Some(path.clone()),
        ..ReadParams::default()
    };
    // loaded lazily by the reader ...
    let from_file = Intrinsics {
        fx: 6.0,
        fy: 5.0,
        cx: 3.5,
        cy: 2.5,
    };
    assert_points(&one(&bytes, &p), from_file, |r| {
        (r != 0).then(|| f64::from(r) / 1000.0)
    });
    // ... or once, up front; --fx and --cy win over the file
    let mut p = ReadParams {
        fx: Some(9.0),
        cy: Some(2.0),
        ..p
    };
    p.load_intrinsics().unwrap();
    let mixed = Intrinsics {
        fx: 9.0,
        cy: 2.0,
        ..from_file
    };
    assert_points(&one(&bytes, &p), mixed, |r| {
        (r != 0).then(|| f64::from(r) / 1000.0)
    });
}

#[test]
fn intrinsics_for_another_image_size_is_an_error() {
    let k_file = temp_file(br#"{"width": 640, "height": 480, "intrinsic_matrix": [525, 0, 0, 0, 525, 0, 319.5, 239.5, 1]}"#);
    let p = ReadParams {
        intrinsics: Some(k_file.path().display().to_string()),
        ..ReadParams::default()
    };
    let e = err_line(&png16(W, H, &raw_image()), &p);
    assert!(e.contains("is for 640x480 images, this one is 8x6"), "{e}");
}

#[test]
fn bad_intrinsics_file_names_file_and_field() {
    let k_file =
        temp_file(b"camera_matrix:\n  rows: 3\n  cols: 3\n  data: [525, 0, 319.5, 0, 525]\n");
    let name = k_file.path().display().to_string();
    let mut p = ReadParams {
        intrinsics: Some(name.clone()),
        ..ReadParams::default()
    };
    let e = p.load_intrinsics().unwrap_err().to_string();
    assert_eq!(
        e,
        format!("{name}: intrinsics: camera_matrix.data: expected 9 numbers, found 5")
    );
    let missing = ReadParams {
        intrinsics: Some("/nonexistent/K.txt".into()),
        ..ReadParams::default()
    };
    let e = err_line(&png16(W, H, &raw_image()), &missing);
    assert!(e.contains("/nonexistent/K.txt: intrinsics: file: "), "{e}");
}

// ---------------------------------------------------------------- real frames (data/)

/// The shipped 7-Scenes frames, with the figures of an independent decoder
/// (numpy + zlib, `docs/INPUTS.md`): zero pixels, min and max raw value (mm),
/// and the sum of all raw values.
const SEVEN_SCENES: [(&str, usize, u16, u16, u64); 3] = [
    ("frame-000150.depth.png", 36874, 939, 2857, 489_973_122),
    ("frame-000160.depth.png", 39088, 1013, 2930, 517_605_718),
    ("frame-000170.depth.png", 25988, 1111, 2955, 568_601_258),
];

#[test]
fn real_7scenes_frames_read_in_metres_with_their_intrinsics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/7scenes");
    let mut p = ReadParams {
        intrinsics: Some(dir.join("camera-intrinsics.txt").display().to_string()),
        ..ReadParams::default()
    };
    p.load_intrinsics().unwrap();
    for (file, zeros, min, max, sum) in SEVEN_SCENES {
        let views = read_views(&Input::Path(dir.join(file)), &p).unwrap();
        let v = &views[0];
        assert_eq!(v.kind, InputKind::Png);
        assert_eq!(
            v.intrinsics,
            Some(Intrinsics {
                fx: 585.0,
                fy: 585.0,
                cx: 320.0,
                cy: 240.0
            })
        );
        assert_eq!(v.invalid, zeros, "{file}");
        assert_eq!(v.points.len(), 640 * 480 - zeros, "{file}");
        let z: Vec<f64> = v.points.iter().map(|p| p[2]).collect();
        let zmin = z.iter().cloned().fold(f64::INFINITY, f64::min);
        let zmax = z.iter().cloned().fold(0.0, f64::max);
        assert!(
            (zmin - f64::from(min) / 1000.0).abs() < 1e-12,
            "{file} {zmin}"
        );
        assert!(
            (zmax - f64::from(max) / 1000.0).abs() < 1e-12,
            "{file} {zmax}"
        );
        let mm: f64 = z.iter().map(|z| (z * 1000.0).round()).sum();
        assert_eq!(mm as u64, sum, "{file}");
        // a pixel's point lies on its ray: u = fx x / z + cx
        let g = v.grid.as_ref().unwrap();
        for (pt, &[u, vv]) in v.points.iter().zip(&g.pixels).step_by(997) {
            assert!((585.0 * pt[0] / pt[2] + 320.0 - f64::from(u)).abs() < 1e-9);
            assert!((585.0 * pt[1] / pt[2] + 240.0 - f64::from(vv)).abs() < 1e-9);
        }
    }
}

// ---------------------------------------------------------------- every real frame in ../shared

/// The shared real data (`$LACUNA_SHARED`, else `../shared` beside the
/// repository, else `/work/shared`).
fn shared_root() -> Option<std::path::PathBuf> {
    let candidates = [
        std::env::var_os("LACUNA_SHARED").map(Into::into),
        Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared")),
        Some("/work/shared".into()),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|p: &std::path::PathBuf| p.join("data/real/SOURCES.md").is_file())
}

/// A real frame: file, parameters, SOURCES.md range in metres (2 decimals) and
/// invalid share in percent, when it gives them.
type RealCase = (
    std::path::PathBuf,
    ReadParams,
    Option<(f64, f64)>,
    Option<f64>,
);

/// Reads every real depth frame of `data/real/depth_images` and
/// `data/real/multiview` with the convention SOURCES.md gives and checks the
/// metric range and invalid share it states; prints one line per frame (the
/// read check of the closing note). By hand:
/// `cargo test --test depth_images -- --ignored every_real_frame --nocapture`.
#[test]
#[ignore]
fn every_real_frame_reads_with_the_sources_ranges() {
    let root = shared_root().expect("shared data (set LACUNA_SHARED)");
    let real = root.join("data/real");
    let o3d = real.join("depth_images/open3d_testdata");
    // (file, params, SOURCES range in m (2 decimals), SOURCES invalid %)
    let sensor = |s| ReadParams {
        sensor: Some(s),
        ..ReadParams::default()
    };
    let mut cases: Vec<RealCase> = vec![
        (
            o3d.join("TUM_depth.png"),
            sensor(Sensor::Tum),
            Some((1.46, 9.33)),
            Some(19.2),
        ),
        (
            o3d.join("SUN_depth.png"),
            sensor(Sensor::Sun),
            Some((1.06, 9.87)),
            Some(18.2),
        ),
        (
            o3d.join("depth.png"),
            ReadParams::default(),
            Some((0.65, 2.49)),
            Some(16.5),
        ),
        (
            o3d.join("RGBD_depth_00000.png"),
            ReadParams::default(),
            Some((0.96, 2.70)),
            Some(13.0),
        ),
        (
            o3d.join("NYU_depth.pgm"),
            sensor(Sensor::NyuRaw),
            Some((1.39, 6.69)),
            Some(7.2),
        ),
    ];
    let frames = real.join("multiview/7scenes_tsdf_fusion/frames");
    let mut seven: Vec<_> = std::fs::read_dir(&frames)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".depth.png"))
        .collect();
    seven.sort();
    assert_eq!(seven.len(), 50);
    let mut k7 = ReadParams {
        sensor: Some(Sensor::SevenScenes),
        intrinsics: Some(
            real.join("multiview/7scenes_tsdf_fusion/camera-intrinsics.txt")
                .display()
                .to_string(),
        ),
        ..ReadParams::default()
    };
    k7.load_intrinsics().unwrap();
    for f in seven {
        cases.push((f, k7.clone(), None, None));
    }
    for (file, params, range, share) in cases {
        let v = &read_views(&Input::Path(file.clone()), &params).unwrap()[0];
        let plain = ReadParams {
            sensor: None,
            ..params.clone()
        };
        if file.extension().is_some_and(|e| e == "pgm") {
            let layout = &v.depth.as_ref().unwrap().layout;
            println!("  layout {layout:?}");
            assert!(matches!(
                layout,
                lacuna::io::depth::Layout::Pgm {
                    little_endian: true,
                    detected: true,
                    ..
                }
            ));
        }
        let saturated =
            v.invalid - read_views(&Input::Path(file.clone()), &plain).unwrap()[0].invalid;
        let g = v.grid.as_ref().unwrap();
        let n = (g.width * g.height) as usize;
        let z = v.points.iter().map(|p| p[2]);
        let zmin = z.clone().fold(f64::INFINITY, f64::min);
        let zmax = z.fold(0.0, f64::max);
        let pct = 100.0 * v.invalid as f64 / n as f64;
        println!(
            "{} | {}x{} | valid {} invalid {} ({pct:.2} %, {saturated} by the preset) | {zmin:.3}-{zmax:.3} m",
            file.file_name().unwrap().to_string_lossy(),
            g.width,
            g.height,
            v.points.len(),
            v.invalid
        );
        assert_eq!(v.points.len() + v.invalid, n);
        if let Some((lo, hi)) = range {
            assert!((zmin - lo).abs() <= 0.005 + 1e-9, "{file:?} min {zmin}");
            assert!((zmax - hi).abs() <= 0.005 + 1e-9, "{file:?} max {zmax}");
        } else {
            // Kinect v1 indoors: 0.5-8 m
            assert!(zmin > 0.5 && zmax < 8.0, "{file:?} {zmin}-{zmax}");
        }
        if let Some(s) = share {
            assert!((pct - s).abs() <= 0.05 + 1e-9, "{file:?} invalid {pct}");
        }
    }
}

// ---------------------------------------------------------------- the binary

#[test]
fn cli_reads_a_real_frame_with_intrinsics_file_and_overrides() {
    let frame = data("7scenes/frame-000150.depth.png");
    let k = data("7scenes/camera-intrinsics.txt");
    let out = run_ok(&[
        "detect",
        &frame,
        "--intrinsics",
        &k,
        "--fx",
        "600",
        "--sensor",
        "kinect",
        "--invalid",
        "65535",
        "--report",
        "-",
        "--no-timings",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let view = &v["views"][0];
    assert_eq!(view["kind"], "png");
    assert_eq!(view["points"], 640 * 480 - 36874);
    assert_eq!(view["invalid"], 36874);
    assert_eq!(
        view["intrinsics"],
        serde_json::json!({"fx": 600.0, "fy": 585.0, "cx": 320.0, "cy": 240.0})
    );
    let read = &v["params"]["read"];
    assert_eq!(read["intrinsics"], k.as_str());
    assert_eq!(read["sensor"], "kinect");
    assert_eq!(read["invalid"], serde_json::json!([65535.0]));
    assert_eq!(read["fx"], 600.0);
}

#[test]
fn cli_bad_intrinsics_and_depth_flags_are_one_line_errors() {
    let dir = common::tempdir();
    let frame = data("7scenes/frame-000150.depth.png");
    let bad = write(
        dir.path(),
        "K.json",
        r#"{"intrinsic_matrix": [585, 0, 320, 0, 585, 240, 0, 0]}"#,
    );
    let report = dir.path().join("r.json");
    let (bad_s, report_s) = (bad.display().to_string(), report.display().to_string());
    let cases: [(Vec<&str>, String); 4] = [
        (
            vec!["--intrinsics", &bad_s],
            format!("{bad_s}: intrinsics: intrinsic_matrix: expected 9 numbers, found 8"),
        ),
        (
            vec!["--sensor", "asus"],
            "--sensor: unknown sensor 'asus' (expected one of tum, redwood".into(),
        ),
        (
            vec!["--invalid", "65535,x"],
            "--invalid: 'x' is not a number".into(),
        ),
        (
            vec!["--sensor", "nyu-raw", "--depth-scale", "1000"],
            "read.depth_scale = 1000: cannot be combined with sensor nyu-raw".into(),
        ),
    ];
    for (flags, want) in cases {
        let mut args = vec!["detect", frame.as_str(), "--report", report_s.as_str()];
        args.extend(flags);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = stderr(&o);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains(&want), "{e}");
        assert!(!report.exists());
    }
}

#[test]
fn cli_folder_takes_depth_pngs_and_skips_colour_frames() {
    let dir = common::tempdir();
    let depth: Vec<u16> = (0..32 * 24).map(|i| 1500 + (i % 7) as u16).collect();
    write(dir.path(), "a.depth.png", png16(32, 24, &depth));
    let mut colour = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut colour, 4, 4);
        enc.set_color(png::ColorType::Rgb);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[9u8; 48]).unwrap();
    }
    write(dir.path(), "a.color.png", &colour);
    let reports = common::tempdir();
    let r = reports.path().join("r.jsonl");
    let o = run_ok(&[
        "detect",
        common::s(dir.path()),
        "--report",
        common::s(&r),
        "--no-progress",
    ]);
    let text = std::fs::read_to_string(&r).unwrap();
    let reports = lacuna::io::report::parse_reports(&text).unwrap();
    assert_eq!(reports.len(), 1, "{text}");
    assert!(
        reports[0]["input"]
            .as_str()
            .unwrap()
            .ends_with("a.depth.png")
    );
    assert!(!stderr(&o).contains("a.color.png"));
    assert_eq!(files_in(r.parent().unwrap()), ["r.jsonl"]);
    // named explicitly, the colour frame is an error that says why
    let o = run(&["detect", common::s(&dir.path().join("a.color.png"))]);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("PNG: 8-bit RGB image, not a depth image"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn cli_report_records_how_a_depth_image_was_decoded() {
    let dir = common::tempdir();
    // a smooth little-endian PGM: 16 x 12 pixels of 1200-1300 mm
    let mut b = b"P5\n16 12\n65535\n".to_vec();
    for v in 0..12u16 {
        for u in 0..16u16 {
            b.extend_from_slice(&(1200 + 5 * u + 3 * v).to_le_bytes());
        }
    }
    let f = write(dir.path(), "nyu_like.pgm", b);
    let out = run_ok(&["detect", common::s(&f), "--report", "-", "--no-timings"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let view = &v["views"][0];
    assert_eq!(view["kind"], "pgm");
    assert_eq!(
        view["depth_image"],
        serde_json::json!({"format": "pgm", "maxval": 65535, "little_endian": true,
            "detected": true, "ascii": false, "sample": "uint16", "scale": 1000.0,
            "sensor": null, "invalid": []})
    );
    // forced, no detection
    let out = run_ok(&[
        "detect",
        common::s(&f),
        "--byte-order",
        "little",
        "--report",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["views"][0]["depth_image"]["detected"], false);
    assert_eq!(v["params"]["read"]["byte_order"], "little");
    let o = run(&["detect", common::s(&f), "--byte-order", "middle"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--byte-order: unknown byte order 'middle' (expected big or little)")
    );
}
