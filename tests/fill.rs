//! `--fill`: repaired depth images through the binary. Pixels outside the
//! filled holes keep their raw value (checked sample by sample against the
//! input), openings and border regions stay invalid, shadows take the far
//! side's surface, dropouts the surface around them; every format is written
//! back in its own layout; a failed input leaves no file and an input is never
//! overwritten.

mod common;

use std::path::Path;

use common::{data, run, run_ok, s, stderr, tempdir, write};
use lacuna::io::depth::{DepthImage, Samples};
use serde_json::Value;

fn frame() -> String {
    data("7scenes/frame-000150.depth.png")
}

fn intrinsics() -> String {
    data("7scenes/camera-intrinsics.txt")
}

fn u16s(img: &DepthImage) -> &[u16] {
    match &img.samples {
        Samples::U16(s) => s,
        other => panic!("not 16-bit: {other:?}"),
    }
}

fn png(path: &Path) -> DepthImage {
    lacuna::io::png::decode("t", &std::fs::read(path).unwrap()).unwrap()
}

/// Runs detect with `--fill out` and a report; returns the repaired image and
/// the report.
fn fill(input: &str, out: &Path, extra: &[&str]) -> (Vec<u8>, Value) {
    let mut args = vec!["detect", "--no-timings", input, "--fill", s(out)];
    args.extend(extra);
    args.extend(["--report", "-"]);
    let o = run_ok(&args);
    let report = serde_json::from_slice(&o.stdout).unwrap();
    (std::fs::read(out).unwrap(), report)
}

/// Whether pixel `(u, v)` lies inside the closed polygon (even-odd rule).
fn inside(poly: &[[f64; 2]], u: f64, v: f64) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > v) != (b[1] > v) && u < a[0] + (v - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            c = !c;
        }
    }
    c
}

/// The holes of the report's only view: (class, contour pixels).
fn holes(report: &Value) -> Vec<(String, Vec<[f64; 2]>)> {
    report["views"][0]["holes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| {
            let px = h["contour_pixels"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
                .collect();
            (h["class"].as_str().unwrap().to_string(), px)
        })
        .collect()
}

/// Invalid pixels 4-connected to the image border.
fn border_region(valid: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut seen = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h)
        .filter(|&i| {
            let (u, v) = (i % w, i / w);
            (u == 0 || v == 0 || u == w - 1 || v == h - 1) && !valid[i]
        })
        .collect();
    while let Some(i) = stack.pop() {
        if seen[i] || valid[i] {
            continue;
        }
        seen[i] = true;
        let (u, v) = (i % w, i / w);
        if u > 0 {
            stack.push(i - 1);
        }
        if u + 1 < w {
            stack.push(i + 1);
        }
        if v > 0 {
            stack.push(i - w);
        }
        if v + 1 < h {
            stack.push(i + w);
        }
    }
    seen
}

#[test]
fn a_real_kinect_frame_is_filled_only_inside_its_artifact_holes() {
    let dir = tempdir();
    let out = dir.path().join("filled.png");
    let (_, report) = fill(
        &frame(),
        &out,
        &["--intrinsics", &intrinsics(), "--sensor", "7scenes"],
    );
    let before = png(Path::new(&frame()));
    let after = png(&out);
    assert_eq!((after.width, after.height), (before.width, before.height));
    let (w, h) = (before.width as usize, before.height as usize);
    let (a, b) = (u16s(&before), u16s(&after));
    let valid: Vec<bool> = a.iter().map(|&x| x != 0 && x != 65535).collect();
    let holes = holes(&report);
    let strictly = |class: &str| -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                holes
                    .iter()
                    .filter(|(c, _)| c == class)
                    .any(|(_, p)| inside(p, u, v))
            })
            .collect()
    };
    let artifact = strictly("artifact");
    let opening = strictly("opening");
    // Invalid pixels reached from the image border without entering a hole's
    // polygon: the border regions.
    let unclassified = strictly("unclassified");
    let any_hole: Vec<bool> = (0..w * h)
        .map(|i| artifact[i] || opening[i] || unclassified[i])
        .collect();
    let open: Vec<bool> = (0..w * h).map(|i| valid[i] || any_hole[i]).collect();
    let border = border_region(&open, w, h);
    // Within GROW (3) pixels of an artifact's inside: what the fill may reach
    // under the kept triangles along a contour.
    let near_artifact = |i: usize| {
        let (u, v) = ((i % w) as i64, (i / w) as i64);
        (-3i64..=3).any(|dv| {
            (-3i64..=3).any(|du| {
                let (x, y) = (u + du, v + dv);
                x >= 0
                    && y >= 0
                    && x < w as i64
                    && y < h as i64
                    && artifact[y as usize * w + x as usize]
            })
        })
    };
    let mut changed = 0;
    for i in 0..w * h {
        if a[i] == b[i] {
            continue;
        }
        changed += 1;
        assert!(!valid[i], "pixel {i}: a measured pixel changed");
        assert!(!border[i], "pixel {i}: a border region was filled");
        assert!(!opening[i], "pixel {i}: an opening was filled");
        assert!(near_artifact(i), "pixel {i}: filled away from artifacts");
        assert!(b[i] != 0 && b[i] != 65535, "pixel {i}: filled with invalid");
    }
    // Most invalid pixels inside artifacts are filled.
    let inside_artifacts = (0..w * h).filter(|&i| artifact[i] && !valid[i]).count();
    let artifacts = holes.iter().filter(|(c, _)| c == "artifact").count();
    assert!(
        artifacts > 0 && changed > 500,
        "{artifacts} artifacts, {changed} filled"
    );
    assert!(
        changed >= inside_artifacts * 9 / 10,
        "{changed} of {inside_artifacts}"
    );
    // The filled depths lie within the frame's range of measured depths.
    let (lo, hi) = a
        .iter()
        .filter(|&&x| x != 0 && x != 65535)
        .fold((u16::MAX, 0), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    for i in (0..w * h).filter(|&i| a[i] != b[i]) {
        assert!(b[i] >= lo / 2 && b[i] <= hi.saturating_mul(2), "{}", b[i]);
    }
}

/// A 160 x 120 frame (millimetres, f = 200): a wall at 3 m tilted in `u`, a
/// box at 1.5 m on columns 100-139 (rows 20-99), its projector shadow on the wall at
/// columns 90-99 (rows 30-89), and a dark dropout disk on the wall around
/// (45, 60).
fn scene() -> (Vec<u16>, Vec<f64>) {
    let (w, h) = (160usize, 120usize);
    let wall = |u: usize| 1.0 / (1.0 / 3.0 + 0.0005 * (u as f64 - 80.0));
    let mut raw = vec![0u16; w * h];
    let mut truth = vec![0.0; w * h];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let z = if (100..140).contains(&u) && (20..100).contains(&v) {
                1.5
            } else {
                wall(u)
            };
            truth[i] = z;
            let shadow = (90..100).contains(&u) && (30..90).contains(&v);
            let dropout = (u as f64 - 45.0).hypot(v as f64 - 60.0) < 12.0;
            if !(shadow || dropout) {
                raw[i] = (z * 1000.0).round() as u16;
            }
        }
    }
    (raw, truth)
}

fn scene_png(dir: &Path) -> String {
    let (raw, _) = scene();
    let bytes = lacuna::io::png::encode_u16(160, 120, &raw).unwrap();
    s(&write(dir, "scene.png", bytes)).to_string()
}

const SCENE_K: [&str; 8] = ["--fx", "200", "--fy", "200", "--cx", "80", "--cy", "60"];

#[test]
fn shadows_take_the_far_wall_and_dropouts_the_surface_around() {
    let dir = tempdir();
    let input = scene_png(dir.path());
    let out = dir.path().join("out.png");
    // Both holes are artifacts here whatever the model says: the paper profile
    // with a threshold below every irregularity.
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "-1"]);
    let (_, report) = fill(&input, &out, &args);
    let (raw, truth) = scene();
    let after = png(&out);
    let b = u16s(&after);
    let classes: Vec<String> = holes(&report).into_iter().map(|h| h.0).collect();
    assert_eq!(classes, ["artifact", "artifact"], "{report}");
    let (mut shadow, mut dropout) = (Vec::new(), Vec::new());
    for i in 0..raw.len() {
        if raw[i] != 0 {
            assert_eq!(raw[i], b[i], "pixel {i}");
            continue;
        }
        let err = (f64::from(b[i]) / 1000.0 - truth[i]).abs();
        if i % 160 >= 90 && i % 160 < 100 {
            shadow.push(err);
        } else {
            dropout.push(err);
        }
    }
    let worst = |e: &[f64]| e.iter().copied().fold(0.0, f64::max);
    // Rounding to millimetres is the only error on a plane.
    assert!(
        !shadow.is_empty() && worst(&shadow) < 0.003,
        "{}",
        worst(&shadow)
    );
    assert!(
        !dropout.is_empty() && worst(&dropout) < 0.003,
        "{}",
        worst(&dropout)
    );
    let modes = sorted_modes(&report["views"][0]["fill"]["regions"]);
    assert_eq!(modes, ["far_side", "membrane"], "{report}");
}

/// The `mode` of every entry of a report list, sorted.
fn sorted_modes(list: &Value) -> Vec<&str> {
    let mut modes: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["mode"].as_str().unwrap())
        .collect();
    modes.sort_unstable();
    modes
}

#[test]
fn openings_and_unclassified_holes_stay_invalid() {
    let dir = tempdir();
    let input = scene_png(dir.path());
    let out = dir.path().join("out.png");
    // Every hole an opening: a threshold above every irregularity.
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "1e9"]);
    fill(&input, &out, &args);
    assert_eq!(png(&out), png(Path::new(&input)));
}

#[test]
fn every_depth_format_is_written_back_in_its_own_layout() {
    let dir = tempdir();
    let (raw, _) = scene();
    let image = DepthImage {
        width: 160,
        height: 120,
        samples: Samples::U16(raw.clone()),
    };
    let floats = DepthImage {
        width: 160,
        height: 120,
        samples: Samples::F32(raw.iter().map(|&r| f32::from(r) / 1000.0).collect()),
    };
    use lacuna::io::depth::Layout;
    let pgm = |little: bool, ascii: bool| Layout::Pgm {
        maxval: 65535,
        little_endian: little,
        detected: false,
        ascii,
    };
    let npy = |descr: &str, fortran: bool| Layout::Npy {
        descr: descr.into(),
        fortran_order: fortran,
    };
    let inputs: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "be.pgm",
            lacuna::io::pgm::encode(&image, &pgm(false, false)).unwrap(),
            vec!["--byte-order", "big"],
        ),
        (
            "le.pgm",
            lacuna::io::pgm::encode(&image, &pgm(true, false)).unwrap(),
            vec!["--byte-order", "little"],
        ),
        (
            "plain.pgm",
            lacuna::io::pgm::encode(&image, &pgm(false, true)).unwrap(),
            vec![],
        ),
        ("d16.tif", lacuna::io::tiff::encode(&image).unwrap(), vec![]),
        (
            "f32.tif",
            lacuna::io::tiff::encode(&floats).unwrap(),
            vec![],
        ),
        (
            "u2.npy",
            lacuna::io::npy::encode(&image, &npy("<u2", false)).unwrap(),
            vec![],
        ),
        (
            "f4.npy",
            lacuna::io::npy::encode(&floats, &npy(">f4", true)).unwrap(),
            vec![],
        ),
    ];
    let reference = dir.path().join("ref.png");
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "-1"]);
    let (_, _) = fill(&scene_png(dir.path()), &reference, &args);
    let expected = png(&reference);
    let outdir = dir.path().join("out");
    for (name, bytes, extra) in inputs {
        let input = write(dir.path(), name, &bytes);
        let mut a = args.clone();
        a.extend(extra.iter().copied());
        let out = outdir.join(name);
        std::fs::create_dir_all(&outdir).unwrap();
        let (written, report) = fill(s(&input), &out, &a);
        let layout = &report["views"][0]["depth_image"];
        // Read back with the same flags: the same layout, the same samples
        // outside the holes, the PNG's fill inside.
        let mut args = vec!["detect", "--no-timings", s(&out), "--report", "-"];
        args.extend(extra.iter().copied());
        let again: Value = serde_json::from_slice(&run_ok(&args).stdout).unwrap();
        assert_eq!(&again["views"][0]["depth_image"], layout, "{name}");
        let back = match name.rsplit('.').next() {
            Some("pgm") => {
                lacuna::io::pgm::decode(name, &written, extra.get(1).and_then(|o| o.parse().ok()))
                    .unwrap()
                    .0
            }
            Some("tif") => lacuna::io::tiff::decode(name, &written).unwrap(),
            _ => lacuna::io::npy::decode(name, &written).unwrap().0,
        };
        for (i, &r) in raw.iter().enumerate() {
            let got = back.samples.get(i);
            let want = f64::from(u16s(&expected)[i]);
            match back.samples {
                Samples::U16(_) => assert_eq!(got, want, "{name} pixel {i}"),
                _ if r != 0 => assert_eq!(got as f32, f32::from(r) / 1000.0, "{name} {i}"),
                _ => assert!(
                    (got * 1000.0 - want).abs() < 1.0,
                    "{name} {i}: {got} {want}"
                ),
            }
        }
    }
}

#[test]
fn fill_small_decides_whether_tiny_regions_are_filled() {
    let dir = tempdir();
    let (mut raw, _) = scene();
    // Three 3 x 3 dead blocks on the wall: 16-point contours, regions under
    // --min-contour 20, so not holes.
    let blocks = [(20usize, 20usize), (60, 100), (130, 110)];
    for (u, v) in blocks {
        for dv in 0..3 {
            for du in 0..3 {
                raw[(v + dv) * 160 + u + du] = 0;
            }
        }
    }
    let input = write(
        dir.path(),
        "dead.png",
        lacuna::io::png::encode_u16(160, 120, &raw).unwrap(),
    );
    let mut args = SCENE_K.to_vec();
    args.extend([
        "--profile",
        "paper",
        "--threshold",
        "1e9",
        "--min-contour",
        "20",
    ]);
    let without = dir.path().join("without.png");
    let (_, report) = fill(s(&input), &without, &args);
    assert!(
        report["views"][0]["small_regions"].as_u64().unwrap() >= 3,
        "{report}"
    );
    assert_eq!(png(&without), png(&input));
    args.push("--fill-small");
    let with = dir.path().join("with.png");
    fill(s(&input), &with, &args);
    let b = png(&with);
    for (u, v) in blocks {
        for (du, dv) in [(0, 0), (1, 1), (2, 2)] {
            let (u, v) = (u + du, v + dv);
            let z = f64::from(u16s(&b)[v * 160 + u]);
            let expected = 1000.0 / (1.0 / 3.0 + 0.0005 * (u as f64 - 80.0));
            assert!((z - expected).abs() <= 2.0, "({u}, {v}): {z} vs {expected}");
        }
    }
    let changed = (0..raw.len()).filter(|&i| raw[i] != u16s(&b)[i]).count();
    assert_eq!(changed, 27);
}

#[test]
fn an_input_is_never_overwritten_and_a_failure_leaves_no_file() {
    let dir = tempdir();
    let input = scene_png(dir.path());
    let before = std::fs::read(&input).unwrap();
    // The input's own folder, and the input itself.
    for target in [s(dir.path()), &input] {
        let o = run(&["detect", &input, "--fill", target]);
        assert!(!o.status.success());
        assert!(
            stderr(&o).contains("would overwrite the input"),
            "{}",
            stderr(&o)
        );
        assert_eq!(std::fs::read(&input).unwrap(), before);
    }
    // A point cloud cannot be repaired: an error, no file.
    let out = dir.path().join("dragon.ply.fill");
    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        "--fill",
        s(&out),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--fill repairs depth images"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    // A batch into a folder: one file per input, named like it.
    let outdir = dir.path().join("filled");
    let second = write(dir.path(), "second.png", &before);
    run_ok(&["detect", &input, s(&second), "--fill", s(&outdir)]);
    assert_eq!(common::files_in(&outdir), ["scene.png", "second.png"]);
}

/// Every channel of every part of an EXR file: (part, channel name, samples as
/// f64, sample type name).
fn exr_channels(bytes: &[u8]) -> Vec<(usize, String, Vec<f64>, &'static str)> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .unwrap();
    let mut out = Vec::new();
    for (k, layer) in image.layer_data.iter().enumerate() {
        for c in &layer.channel_data.list {
            let (v, t): (Vec<f64>, _) = match &c.sample_data {
                FlatSamples::F16(s) => (s.iter().map(|x| f64::from(x.to_f32())).collect(), "f16"),
                FlatSamples::F32(s) => (s.iter().map(|&x| f64::from(x)).collect(), "f32"),
                FlatSamples::U32(s) => (s.iter().map(|&x| f64::from(x)).collect(), "u32"),
            };
            out.push((k, c.name.to_string(), v, t));
        }
    }
    out
}

#[test]
fn an_exr_input_is_written_back_as_exr_with_its_other_channels() {
    use exr::prelude::*;
    let dir = tempdir();
    let (raw, _) = scene();
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "-1"]);
    let reference = dir.path().join("ref.png");
    fill(&scene_png(dir.path()), &reference, &args);
    let expected = png(&reference);
    let n = raw.len();
    let metres: Vec<f32> = raw.iter().map(|&r| f32::from(r) / 1000.0).collect();
    let green: Vec<f32> = (0..n).map(|i| i as f32 * 0.25).collect();
    let ids: Vec<u32> = (0..n as u32).map(|i| i * 7 + 1).collect();
    let write_exr = |layers: Vec<Layer<AnyChannels<FlatSamples>>>| {
        let image = Image::from_layers(
            ImageAttributes::new(IntegerBounds::from_dimensions((160, 120))),
            SmallVec::from_vec(layers),
        );
        let mut out = std::io::Cursor::new(Vec::new());
        image.write().to_buffered(&mut out).unwrap();
        out.into_inner()
    };
    let layer = |name: &str, channels: Vec<AnyChannel<FlatSamples>>| {
        Layer::new(
            (160, 120),
            LayerAttributes::named(name),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        )
    };
    // One part: a half depth channel beside a float and a uint channel.
    let half = write_exr(vec![layer(
        "main",
        vec![
            AnyChannel::new("G", FlatSamples::F32(green.clone())),
            AnyChannel::new("R", FlatSamples::U32(ids.clone())),
            AnyChannel::new(
                "Z",
                FlatSamples::F16(metres.iter().map(|&m| f16::from_f32(m)).collect()),
            ),
        ],
    )]);
    // Two parts: colour first, float depth in the second.
    let parts = write_exr(vec![
        layer(
            "colour",
            vec![AnyChannel::new("Y", FlatSamples::F32(green.clone()))],
        ),
        layer(
            "depth",
            vec![AnyChannel::new("Z", FlatSamples::F32(metres.clone()))],
        ),
    ]);
    for (name, bytes, depth_part, tol) in
        [("half.exr", half, 0, 4e-3), ("parts.exr", parts, 1, 1.5e-3)]
    {
        let input = write(dir.path(), name, &bytes);
        let out = dir.path().join(format!("filled-{name}"));
        let mut a = args.clone();
        if depth_part == 1 {
            a.extend(["--channel", "Z"]);
        }
        let (written, report) = fill(s(&input), &out, &a);
        assert_eq!(
            report["views"][0]["depth_image"]["format"], "exr",
            "{report}"
        );
        let before = exr_channels(&bytes);
        let after = exr_channels(&written);
        assert_eq!(
            before.iter().map(|c| (c.0, &c.1, c.3)).collect::<Vec<_>>(),
            after.iter().map(|c| (c.0, &c.1, c.3)).collect::<Vec<_>>(),
            "{name}: the same parts, channels and sample types"
        );
        let mut changed = 0;
        for (b, a) in before.iter().zip(&after) {
            if !(b.0 == depth_part && b.1 == "Z") {
                assert_eq!(b.2, a.2, "{name}: channel {} kept", b.1);
                continue;
            }
            for (i, &r) in raw.iter().enumerate() {
                if r != 0 {
                    assert_eq!(a.2[i].to_bits(), b.2[i].to_bits(), "{name} pixel {i}");
                    continue;
                }
                let want = f64::from(u16s(&expected)[i]) / 1000.0;
                if want > 0.0 {
                    assert!(
                        (a.2[i] - want).abs() < tol,
                        "{name} {i}: {} vs {want}",
                        a.2[i]
                    );
                    changed += 1;
                } else {
                    assert_eq!(a.2[i], 0.0, "{name} {i}: kept invalid");
                }
            }
        }
        assert!(changed > 100, "{name}: {changed}");
        assert_eq!(report["views"][0]["fill"]["filled"], changed, "{name}");
    }
}

/// An ascii annotated PLY: vertices (x, y, z, hole, label), faces, and the
/// contours by hole id with each hole's label.
struct Ply {
    vertices: Vec<([f64; 3], i64, u8)>,
    faces: Vec<[usize; 3]>,
    contours: std::collections::BTreeMap<i64, Vec<usize>>,
    labels: std::collections::BTreeMap<i64, u8>,
    lines: Vec<String>,
}

fn read_ascii_ply(path: &Path) -> Ply {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    let count = |name: &str| -> usize {
        let l = lines
            .iter()
            .find(|l| l.starts_with(&format!("element {name} ")))
            .unwrap();
        l.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let (nv, nf, nh, nc) = (
        count("vertex"),
        count("face"),
        count("hole"),
        count("contour"),
    );
    let start = lines.iter().position(|l| l == "end_header").unwrap() + 1;
    let num = |l: &str| -> Vec<f64> { l.split(' ').map(|t| t.parse().unwrap()).collect() };
    let body = &lines[start..];
    let vertices = body[..nv]
        .iter()
        .map(|l| {
            let v = num(l);
            ([v[0], v[1], v[2]], v[3] as i64, v[4] as u8)
        })
        .collect();
    let faces = body[nv..nv + nf]
        .iter()
        .map(|l| {
            let v = num(l);
            [v[1] as usize, v[2] as usize, v[3] as usize]
        })
        .collect();
    let mut labels = std::collections::BTreeMap::new();
    for l in &body[nv + nf..nv + nf + nh] {
        let t: Vec<&str> = l.split(' ').collect();
        labels.insert(t[0].parse().unwrap(), t[1].parse().unwrap());
    }
    let mut contours: std::collections::BTreeMap<i64, Vec<usize>> = Default::default();
    for l in &body[nv + nf + nh..nv + nf + nh + nc] {
        let v = num(l);
        contours.entry(v[0] as i64).or_default().push(v[1] as usize);
    }
    Ply {
        vertices,
        faces,
        contours,
        labels,
        lines,
    }
}

/// How many faces use each undirected edge, and whether a directed edge
/// repeats (inconsistent orientation).
fn edge_uses(faces: &[[usize; 3]]) -> (std::collections::HashMap<(usize, usize), usize>, bool) {
    let mut uses = std::collections::HashMap::new();
    let mut directed = std::collections::HashSet::new();
    let mut repeated = false;
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            repeated |= !directed.insert((a, b));
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    (uses, repeated)
}

#[test]
fn fill_mesh_closes_artifact_holes_watertight_and_leaves_openings_open() {
    let dir = tempdir();
    let input = scene_png(dir.path());
    let before = std::fs::read(&input).unwrap();
    let run_ply = |name: &str, threshold: &str, mesh: bool| {
        let out = dir.path().join(name);
        let mut args = vec!["detect", "--no-timings", &input, "--ascii", "-o", s(&out)];
        args.extend(SCENE_K);
        args.extend(["--profile", "paper", "--threshold", threshold]);
        if mesh {
            args.push("--fill-mesh");
        }
        args.extend(["--report", "-"]);
        let report: Value = serde_json::from_slice(&run_ok(&args).stdout).unwrap();
        (read_ascii_ply(&out), report)
    };
    // Both holes artifacts: closed.
    let (base, plain_report) = run_ply("base.ply", "-1", false);
    let (filled, report) = run_ply("filled.ply", "-1", true);
    assert!(plain_report["views"][0].get("mesh_fill").is_none());
    let closed = report["views"][0]["mesh_fill"]["holes"].as_array().unwrap();
    assert_eq!(closed.len(), 2, "{report}");
    assert_eq!(
        report["views"][0]["mesh_fill"]["skipped"],
        serde_json::json!([])
    );
    assert_eq!(std::fs::read(&input).unwrap(), before, "input untouched");
    let (nv, nf) = (base.vertices.len(), base.faces.len());
    assert!(
        filled.vertices.len() > nv + 300,
        "{}",
        filled.vertices.len()
    );
    assert!(filled.faces.len() > nf);
    let sum = |k: &str| {
        closed
            .iter()
            .map(|h| h[k].as_u64().unwrap() as usize)
            .sum::<usize>()
    };
    assert_eq!(nv + sum("points"), filled.vertices.len());
    assert_eq!(nf + sum("faces"), filled.faces.len());
    // Only additions: the view's points and kept faces come first, unchanged.
    let start = |p: &Ply| p.lines.iter().position(|l| l == "end_header").unwrap() + 1;
    assert_eq!(
        base.lines[start(&base)..start(&base) + nv],
        filled.lines[start(&filled)..start(&filled) + nv]
    );
    assert_eq!(base.faces[..], filled.faces[..nf]);
    assert_eq!(base.contours, filled.contours);
    let (uses, repeated) = edge_uses(&filled.faces);
    assert!(!repeated, "consistently oriented");
    // Watertight around the filled holes: each contour edge and each edge at a
    // new point has two faces.
    for (id, c) in &filled.contours {
        assert_eq!(filled.labels[id], 3, "hole {id} is an artifact");
        for k in 0..c.len() {
            let (a, b) = (c[k], c[(k + 1) % c.len()]);
            if a != b {
                assert_eq!(uses[&(a.min(b), a.max(b))], 2, "hole {id} edge {a}-{b}");
            }
        }
    }
    for (&(a, b), &n) in &uses {
        if a >= nv || b >= nv {
            assert_eq!(n, 2, "edge {a}-{b} at a new point");
        }
    }
    // New points carry their hole and the artifact label; those of the
    // dropout on the wall (a plane in 3D) lie on it.
    let wall_z = |x: f64| {
        // 1/z = 1/3 + 0.0005 (u - 80), u = 200 x / z + 80  =>  z = (1 - 0.1 x) * 3
        3.0 * (1.0 - 0.1 * x)
    };
    let mut on_wall = 0;
    for (p, hole, label) in &filled.vertices[nv..] {
        assert_eq!(*label, 3);
        assert!(filled.contours.contains_key(hole));
        let u = 200.0 * p[0] / p[2] + 80.0;
        if u < 70.0 {
            assert!(
                (p[2] - wall_z(p[0])).abs() < 2e-3,
                "{p:?} vs {}",
                wall_z(p[0])
            );
            on_wall += 1;
        }
    }
    assert!(on_wall > 300, "{on_wall}");
    // Every hole an opening: nothing added, the contours stay boundaries.
    let (open, _) = run_ply("open.ply", "1e9", true);
    let (plain, _) = run_ply("plain.ply", "1e9", false);
    assert_eq!(open.lines, plain.lines);
    let (uses, _) = edge_uses(&open.faces);
    for c in open.contours.values() {
        for k in 0..c.len() {
            let (a, b) = (c[k], c[(k + 1) % c.len()]);
            if a != b {
                assert_eq!(uses[&(a.min(b), a.max(b))], 1);
            }
        }
    }
    // Without -o there is nothing to close: an error.
    let o = run(&["detect", &input, "--fill-mesh"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--fill-mesh"), "{}", stderr(&o));
}

#[test]
fn an_exr_emitter_attribute_gives_the_fill_its_shadow_geometry() {
    // The scene's 10-pixel shadow band (columns 90-99) beside the box at 1.5 m
    // on the wall at 3 m, stored as EXR in metres: without an emitter the whole
    // band takes the wall. With the file's emitter 3 cm to the side (along x; an
    // emitter along y could not cast this band, and the cues say so), a cast shadow is 200 x 0.03 x
    // (1/1.5 - 1/2.94) = 1.96 px wide (+ 2 px slack), so the band's pixels more
    // than 3.96 steps from the wall's rim at column 89 (columns 93-99) are the
    // box's own side and take the box's plane (rows far from the band's ends).
    let dir = tempdir();
    let (raw, truth) = scene();
    let metres: Vec<f32> = raw.iter().map(|&r| f32::from(r) / 1000.0).collect();
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "-1"]);
    let exr_of = |emitter: Option<[f64; 3]>| {
        lacuna::synth::encode_exr_with_emitter(160, 120, &metres, emitter).unwrap()
    };
    let depths = |bytes: &[u8]| -> Vec<f64> {
        let view =
            lacuna::io::read_views_from_bytes("out.exr", bytes.to_vec(), &Default::default())
                .unwrap()
                .remove(0);
        let src = view.depth.unwrap();
        (0..raw.len()).map(|i| src.image.samples.get(i)).collect()
    };
    let mut fills = Vec::new();
    for (name, emitter) in [
        ("none", None),
        ("x", Some([0.03, 0.0, 0.0])),
        ("y", Some([0.0, -0.03, 0.0])),
    ] {
        let input = write(dir.path(), &format!("{name}.exr"), exr_of(emitter));
        let out = dir.path().join(format!("{name}.out.exr"));
        let (bytes, report) = fill(s(&input), &out, &args);
        let recorded = &report["views"][0]["depth_image"]["emitter"];
        match emitter {
            None => assert!(recorded.is_null(), "{report}"),
            Some(e) => {
                let got: Vec<f64> = serde_json::from_value(recorded.clone()).unwrap();
                for (g, e) in got.iter().zip(e) {
                    assert!((g - e).abs() < 1e-6, "{got:?} vs {e}");
                }
                // The repaired EXR keeps the attribute.
                let again = run_ok(&["detect", "--no-timings", s(&out), "--report", "-"]);
                let again: Value = serde_json::from_slice(&again.stdout).unwrap();
                assert_eq!(&again["views"][0]["depth_image"]["emitter"], recorded);
            }
        }
        // The acquisition cues take the same emitter (io::depth::emitter): along
        // y, the direction a vertical emitter's shadows run, the wall continues
        // across the band, so it is no shadow of that emitter: a dropout.
        let mode = &report["views"][0]["fill"]["regions"][0]["mode"];
        assert_eq!(
            mode,
            if name == "y" { "membrane" } else { "far_side" },
            "{name}"
        );
        fills.push(depths(&bytes));
    }
    let band = |v: usize| (90..100).map(move |u| v * 160 + u);
    // Rows 40-79: more than 4 steps from the wall above and below the band too.
    for v in 40..80 {
        for i in band(v) {
            let u = i % 160;
            let wall = truth[i];
            assert!(
                (fills[0][i] - wall).abs() < 0.003,
                "no emitter, column {u}: {}",
                fills[0][i]
            );
            for f in &fills[1..2] {
                let want = if u >= 93 { 1.5 } else { wall };
                assert!(
                    (f[i] - want).abs() < 0.003,
                    "emitter, column {u}: {} vs {want}",
                    f[i]
                );
            }
        }
    }
    // Every pixel the sensor measured keeps its value.
    for f in &fills {
        for (i, &r) in raw.iter().enumerate() {
            if r != 0 {
                assert_eq!(f[i], f64::from(metres[i]), "pixel {i}");
            }
        }
    }
}

#[test]
fn synth_scenes_record_their_projector_in_the_exr() {
    // Every generated scene's measured EXR carries its projector (where it has
    // one), so `--fill` on it knows the shadow geometry without a preset.
    let mut with = 0;
    for seed in 0..6 {
        let scene = lacuna::synth::scene::random_scene(seed, 64, 48);
        let files = lacuna::synth::scene_files(&scene, "s").unwrap();
        let view = lacuna::io::read_views_from_bytes("s.exr", files.exr, &Default::default())
            .unwrap()
            .remove(0);
        let got = view.depth.unwrap().emitter();
        match scene.sensor.projector {
            Some(p) => {
                with += 1;
                let got = got.expect("an emitter");
                for (g, p) in got.iter().zip(p) {
                    assert!((g - p).abs() < 1e-6, "seed {seed}: {got:?} vs {p}");
                }
            }
            None => assert_eq!(got, None, "seed {seed}"),
        }
    }
    assert!(with > 0);
}

/// Runs detect on `input` with `--fill-mesh` (ascii PLY), `--fill` and `args`;
/// returns the PLY without and with the mesh fill, the repaired depth image and
/// the report.
fn mesh_and_depth_fill(input: &str, args: &[&str]) -> (Ply, Ply, DepthImage, Value) {
    let dir = tempdir();
    let run_ply = |name: &str, mesh: bool| {
        let out = dir.path().join(name);
        let png_out = dir.path().join(format!("{name}.png"));
        let mut all = vec!["detect", "--no-timings", input, "--ascii", "-o", s(&out)];
        all.extend(args);
        if mesh {
            all.extend(["--fill-mesh", "--fill", s(&png_out)]);
        }
        all.extend(["--report", "-"]);
        let report: Value = serde_json::from_slice(&run_ok(&all).stdout).unwrap();
        let depth = mesh.then(|| png(&png_out));
        (read_ascii_ply(&out), depth, report)
    };
    let (base, _, _) = run_ply("base.ply", false);
    let (filled, depth, report) = run_ply("filled.ply", true);
    (base, filled, depth.unwrap(), report)
}

#[test]
fn fill_mesh_follows_the_depth_fill_across_a_shadow_wider_than_its_cast_part() {
    // The scene's 10-pixel band (columns 90-99) beside the box at 1.5 m, with
    // the 7scenes preset's 7.5 cm emitter baseline: a cast shadow is 200 x
    // 0.075 x (1/1.5 - 1/2.96) = 4.9 px wide (+ 2 px slack), so columns 96-99
    // (7 or more steps from the wall's rim at column 89) are the box's own
    // side. The mesh patch takes the depth fill's surfaces there: the wall on
    // columns 90-95, the box's plane on 96-99; a membrane from rim to rim would
    // run between the two.
    let dir = tempdir();
    let input = scene_png(dir.path());
    let mut args = SCENE_K.to_vec();
    args.extend([
        "--profile",
        "paper",
        "--threshold",
        "-1",
        "--sensor",
        "7scenes",
    ]);
    let (base, filled, depth, report) = mesh_and_depth_fill(&input, &args);
    let mesh_fill = &report["views"][0]["mesh_fill"];
    let modes = sorted_modes(&mesh_fill["holes"]);
    assert_eq!(modes, ["far_side", "membrane"], "{report}");
    assert_eq!(mesh_fill["see_through"], serde_json::json!([]));
    let nv = base.vertices.len();
    let (_, truth) = scene();
    let d = u16s(&depth);
    let (mut wall, mut side) = (0, 0);
    for (p, _, _) in &filled.vertices[nv..] {
        let (u, v) = (200.0 * p[0] / p[2] + 80.0, 200.0 * p[1] / p[2] + 60.0);
        let (ur, vr) = (u.round(), v.round());
        assert!((u - ur).abs() < 1e-6 && (v - vr).abs() < 1e-6, "{u} {v}");
        let i = vr as usize * 160 + ur as usize;
        // Every new point is the depth fill's pixel (millimetre rounding).
        assert!(
            (p[2] - f64::from(d[i]) / 1000.0).abs() < 6e-4,
            "({u}, {v}): {} vs {}",
            p[2],
            d[i]
        );
        if (40.0..80.0).contains(&v) && (90.0..100.0).contains(&u) {
            let want = if u >= 96.0 { 1.5 } else { truth[i] };
            assert!((p[2] - want).abs() < 3e-3, "({u}, {v}): {} vs {want}", p[2]);
            if u >= 96.0 {
                side += 1;
            } else {
                wall += 1;
            }
        }
    }
    assert_eq!((wall, side), (6 * 40, 4 * 40));
    let (uses, repeated) = edge_uses(&filled.faces);
    assert!(!repeated);
    for (&(a, b), &n) in &uses {
        if a >= nv || b >= nv {
            assert_eq!(n, 2, "edge {a}-{b} at a new point");
        }
    }
}

#[test]
fn fill_mesh_leaves_a_gap_that_shows_the_background_open() {
    // A plate at 1.5 m facing the camera with a square gap (columns 50-109,
    // rows 30-89): through its centre (columns 62-97, rows 42-77) the wall at
    // 3 m is measured, the 12-pixel band around it is not. Both holes are
    // artifacts here (paper profile, threshold -1), but the gap's outer rim is
    // one layer and its island lies behind: the depth fill withholds it
    // (see_through), and so does the mesh fill. A dropout disk on the plate is
    // closed.
    let dir = tempdir();
    let (w, h) = (160usize, 120usize);
    let mut raw = vec![1500u16; w * h];
    for v in 0..h {
        for u in 0..w {
            let gap = (50..110).contains(&u) && (30..90).contains(&v);
            let centre = (62..98).contains(&u) && (42..78).contains(&v);
            let dropout = (u as f64 - 25.0).hypot(v as f64 - 60.0) < 8.0;
            if centre {
                raw[v * w + u] = 3000;
            } else if gap || dropout {
                raw[v * w + u] = 0;
            }
        }
    }
    let bytes = lacuna::io::png::encode_u16(160, 120, &raw).unwrap();
    let input = s(&write(dir.path(), "gap.png", bytes)).to_string();
    let mut args = SCENE_K.to_vec();
    args.extend(["--profile", "paper", "--threshold", "-1"]);
    let (base, filled, depth, report) = mesh_and_depth_fill(&input, &args);
    let view = &report["views"][0];
    let regions = view["fill"]["regions"].as_array().unwrap();
    let gap: Vec<u64> = regions
        .iter()
        .filter(|r| r["mode"] == "see_through")
        .map(|r| r["hole"].as_u64().unwrap())
        .collect();
    assert_eq!(gap.len(), 1, "{report}");
    assert_eq!(view["mesh_fill"]["see_through"], serde_json::json!(gap));
    let closed = view["mesh_fill"]["holes"].as_array().unwrap();
    assert_eq!(closed.len(), 1, "{report}");
    assert_eq!(closed[0]["mode"], "membrane");
    // The gap stays invalid in the depth image and open in the mesh: each of
    // its contour edges has the one kept face it had.
    let d = u16s(&depth);
    for v in 30..90 {
        for u in 50..110 {
            let i = v * w + u;
            assert_eq!(d[i], raw[i], "({u}, {v})");
        }
    }
    let (uses, _) = edge_uses(&filled.faces);
    let (base_uses, _) = edge_uses(&base.faces);
    let c = &filled.contours[&(gap[0] as i64)];
    for k in 0..c.len() {
        let (a, b) = (c[k], c[(k + 1) % c.len()]);
        if a != b {
            let e = (a.min(b), a.max(b));
            assert_eq!(uses[&e], base_uses[&e], "edge {a}-{b}");
        }
    }
    // The dropout's new points lie on the plate.
    let nv = base.vertices.len();
    assert!(filled.vertices.len() > nv + 100);
    for (p, hole, _) in &filled.vertices[nv..] {
        assert_eq!(*hole, closed[0]["hole"].as_i64().unwrap());
        assert!((p[2] - 1.5).abs() < 1e-3, "{p:?}");
    }
}
