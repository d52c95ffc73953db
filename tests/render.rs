//! Pictures: the `--png` overlay of the real binary (sizes, names, no stray
//! files), class colours on the contours of a generated scene, and the
//! `calibrate --plot` SVG (well-formed XML, one mark per labelled hole).

use std::path::Path;

use lacuna::classify::Class;
use lacuna::config::Config;
use lacuna::render::overlay::{Frame, Params, render};
use lacuna::render::plot::{PlotPoint, Score, irregularity_svg};
use lacuna::render::{BLACK, class_colour};
use lacuna::stages::process_view;
use lacuna::synth::fixtures::{Gap, PlaneGrid, plane_grid};

mod common;
use common::{data, files_in, run};

/// Width and height from the PNG header, after checking the whole image decodes.
fn png_size(path: &Path) -> (u32, u32) {
    let file = std::fs::File::open(path).expect("the PNG exists");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("the image decodes");
    (info.width, info.height)
}

#[test]
fn organized_view_is_drawn_at_grid_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dragon.png");
    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h) = png_size(&out);
    // The grid is 474 x 268; the legend strip is below it.
    assert_eq!(w, 474);
    assert!(h > 268 && h < 268 + 200, "{h}");
    assert_eq!(files_in(dir.path()), ["dragon.png"]);
}

#[test]
fn folder_gets_one_png_per_input_next_to_the_ply() {
    let dir = tempfile::tempdir().unwrap();
    let pics = dir.path().join("pics");
    let plys = dir.path().join("plys");
    let o = run(&[
        "detect",
        &data("dragonStandRight_48.ply"),
        &data("autzen_trim.laz"),
        "--png",
        pics.to_str().unwrap(),
        "-o",
        plys.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        files_in(&pics),
        ["autzen_trim.png", "dragonStandRight_48.png"]
    );
    assert_eq!(
        files_in(&plys),
        ["autzen_trim.ply", "dragonStandRight_48.ply"]
    );
    // Scattered points: the longer side is clamped to [400, 2048].
    let (w, h) = png_size(&pics.join("autzen_trim.png"));
    assert!((400..=2048).contains(&w.max(h)), "{w} x {h}");
}

#[test]
fn several_inputs_make_the_png_path_a_folder_like_o() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pics");
    let input = data("dragonStandRight_48.ply");
    let o = run(&["detect", &input, &input, "--png", out.to_str().unwrap()]);
    // Two inputs with the same stem would write the same name: refused first.
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("dragonStandRight_48.png"), "{err}");
    assert!(!out.exists());
}

#[test]
fn failed_input_leaves_no_png() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ply");
    std::fs::write(
        &bad,
        "ply\nformat ascii 1.0\nelement vertex 5\nend_header\n",
    )
    .unwrap();
    let out = dir.path().join("bad.png");
    let o = run(&[
        "detect",
        bad.to_str().unwrap(),
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(files_in(dir.path()), ["bad.ply"]);
}

/// An organized plane with three round gaps, classes set by hand: artifact,
/// opening, unclassified, in hole order.
fn three_classes() -> lacuna::outcome::ViewOutcome {
    let grid = PlaneGrid {
        width: 120,
        height: 90,
        organized: true,
        gaps: vec![
            Gap::Disk {
                center: [0.25, 0.3],
                radius: 0.12,
            },
            Gap::Disk {
                center: [0.65, 0.3],
                radius: 0.12,
            },
            Gap::Ring {
                center: [0.45, 0.62],
                inner: 0.06,
                outer: 0.18,
            },
        ],
        ..PlaneGrid::default()
    };
    let mut out = process_view(plane_grid(&grid), &Config::default()).unwrap();
    assert_eq!(out.holes.len(), 3);
    for (h, class) in
        out.holes
            .iter_mut()
            .zip([Class::Artifact, Class::Opening, Class::Unclassified])
    {
        h.classification.class = class;
    }
    out
}

/// The image positions of the loop `lp`.
fn image_points(frame: &Frame, lp: &[u32]) -> Vec<[f64; 2]> {
    lp.iter().map(|&i| frame.point(i).unwrap()).collect()
}

/// How many points of the loop `lp` are drawn in `colour`.
fn drawn_in(
    canvas: &lacuna::render::canvas::Canvas,
    frame: &Frame,
    lp: &[u32],
    colour: [u8; 3],
) -> usize {
    lp.iter()
        .filter(|&&i| {
            let [x, y] = frame.point(i).unwrap();
            canvas.pixel(x as i64, y as i64) == Some(colour)
        })
        .count()
}

#[test]
fn contours_carry_their_class_colour() {
    let out = three_classes();
    let params = Params::default();
    let canvas = render(&out, &params);
    let frame = Frame::of(&out, &params);
    // 120 x 90 is enlarged by an integer factor to reach 400 on the longer side.
    assert_eq!((frame.width, frame.height), (480, 360));
    assert_eq!(canvas.width, 480);
    assert!(canvas.height > 360);
    for h in &out.holes {
        let colour = class_colour(h.classification.class);
        let on = drawn_in(&canvas, &frame, &h.hole.contour, colour);
        let n = h.hole.contour.len();
        // Labels may cover a few contour points, nothing else may.
        assert!(on * 10 >= n * 9, "hole {}: {on} of {n}", h.hole.id);
        // The hole's inside (its centroid) is background, outside the contour.
        let c = h
            .hole
            .contour
            .iter()
            .map(|&i| frame.point(i).unwrap())
            .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
        let c = [c[0] / n as f64, c[1] / n as f64];
        let inside = canvas.pixel(c[0] as i64 + 3, c[1] as i64 + 3).unwrap();
        if h.hole.islands.is_empty() {
            assert_eq!(inside, [255, 255, 255], "hole {}", h.hole.id);
        }
    }
    // The ring's island is marked in its hole's colour.
    let ring = out
        .holes
        .iter()
        .find(|h| !h.hole.islands.is_empty())
        .expect("the ring has an island");
    assert_eq!(ring.hole.islands.len(), 1);
    let island_colour = class_colour(ring.classification.class);
    let marked = drawn_in(&canvas, &frame, &ring.hole.islands[0], island_colour);
    assert!(marked > 0 && marked < ring.hole.islands[0].len(), "dashed");
    // Halo: a class colour never touches the grey surface directly along a
    // horizontal scan through the first hole.
    let y = frame.point(out.holes[0].hole.contour[0]).unwrap()[1] as i64;
    assert!((0..canvas.width as i64).any(|x| canvas.pixel(x, y) == Some(BLACK)));
}

#[test]
fn large_grids_scale_line_width_and_text() {
    let small = Frame::of(&three_classes(), &Params::default());
    let grid = PlaneGrid {
        width: 3000,
        height: 20,
        organized: true,
        spacing: 0.001,
        ..PlaneGrid::default()
    };
    let wide = process_view(plane_grid(&grid), &Config::default()).unwrap();
    let big = Frame::of(&wide, &Params::default());
    assert_eq!(big.width, 3000);
    assert!(big.unit > 5.0 * small.unit);
    assert!(big.text_scale() >= 3 * small.text_scale());
}

#[test]
fn scattered_points_keep_their_camera_orientation() {
    // 200 x 100 points seen along +z: wider than tall, gap on the left.
    let grid = PlaneGrid {
        width: 200,
        height: 100,
        gaps: vec![Gap::Disk {
            center: [0.5, 0.5],
            radius: 0.2,
        }],
        ..PlaneGrid::default()
    };
    let out = process_view(plane_grid(&grid), &Config::default()).unwrap();
    let frame = Frame::of(&out, &Params::default());
    assert!(
        frame.width > frame.height,
        "{} x {}",
        frame.width,
        frame.height
    );
    assert!((400..=2048).contains(&frame.width));
    let xs: Vec<f64> = out.holes[0]
        .hole
        .contour
        .iter()
        .map(|&i| frame.point(i).unwrap()[0])
        .collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    assert!(mean < f64::from(frame.width) / 2.0, "{mean}");
}

fn mark_count(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| {
            n.attribute("class")
                .is_some_and(|c| c.split(' ').any(|w| w == "mark"))
        })
        .count()
}

#[test]
fn plot_is_xml_with_one_mark_per_hole() {
    let pts: Vec<PlotPoint> = (0..7)
        .map(|i| PlotPoint {
            value: i as f64 * 0.7,
            class: [Class::Artifact, Class::Opening, Class::Unclassified][i % 3],
            label: Some(format!("a & b <{i}>")),
        })
        .collect();
    let svg = irregularity_svg(&pts, 3.1, Score::Irregularity, "holes & \"scores\"");
    assert_eq!(mark_count(&svg), 7);
    assert!(svg.contains("class=\"threshold\""));
}

#[test]
fn calibrate_writes_the_plot() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("dragon.json");
    let input = data("dragonStandRight_48.ply");
    let o = run(&["detect", &input, "--report", report.to_str().unwrap()]);
    assert!(o.status.success());
    // One label per detected hole: the first an artifact, the others openings.
    let holes = serde_json::from_slice::<serde_json::Value>(&std::fs::read(&report).unwrap())
        .unwrap()["views"][0]["holes"]
        .as_array()
        .unwrap()
        .len();
    assert!(
        holes >= 2,
        "the dragon sample has holes of both labels to plot"
    );
    let mut tsv = String::from("input\tview\thole\tlabel\n");
    for h in 0..holes {
        let label = if h == 0 { "artifact" } else { "opening" };
        tsv.push_str(&format!("{input}\t\t{h}\t{label}\n"));
    }
    let labels = dir.path().join("labels.tsv");
    std::fs::write(&labels, tsv).unwrap();
    let plot = dir.path().join("plot.svg");
    let o = run(&[
        "calibrate",
        report.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert_eq!(mark_count(&svg), holes);
    // The shipped profile is the model's: the title and axis say so.
    assert!(
        svg.contains(&format!(
            "Model artifact probability of {holes} labelled holes"
        )),
        "{svg}"
    );
    assert!(svg.contains(">artifact probability (model)</text>"));
}

#[test]
fn stanford_range_grids_are_drawn_upright() {
    // plane_grid(organized) is a PlyGrid view, whose rows run bottom to top like
    // the Stanford scans: grid row 0 must be drawn at the bottom of the image.
    let grid = lacuna::synth::fixtures::PlaneGrid {
        width: 40,
        height: 30,
        organized: true,
        ..Default::default()
    };
    let view = lacuna::synth::fixtures::plane_grid(&grid);
    let px = view.grid.as_ref().unwrap().pixels.clone();
    let o = lacuna::stages::process_view(view, &lacuna::config::Config::default()).unwrap();
    let frame = lacuna::render::overlay::Frame::of(&o, &lacuna::render::overlay::Params::default());
    let bottom = px.iter().position(|p| p[1] == 0).unwrap() as u32;
    let top = px.iter().position(|p| p[1] == 29).unwrap() as u32;
    assert!(frame.point(bottom).unwrap()[1] > frame.point(top).unwrap()[1]);
}

/// A 400 x 300 organized plane (drawn one image pixel per grid pixel, one unit
/// = 1 pixel) with two round gaps: radius `small` at grid pixel (100, 100) and
/// radius `big` at (280, 150); 0.01 per pixel.
fn plane_400(small: f64, big: f64, config: &Config) -> lacuna::outcome::ViewOutcome {
    let disk = |x: f64, y: f64, radius: f64| Gap::Disk {
        center: [x, y],
        radius,
    };
    let grid = PlaneGrid {
        width: 400,
        height: 300,
        organized: true,
        gaps: vec![disk(1.0, 1.0, small), disk(2.8, 1.5, big)],
        ..PlaneGrid::default()
    };
    process_view(plane_grid(&grid), config).unwrap()
}

#[test]
fn holes_of_a_few_pixels_are_ringed() {
    use lacuna::render::overlay::MARK_SIDE;
    // A hole 5 pixels across (0.01 per pixel; its contour is short, so
    // min_contour is lowered) and one 60 pixels across.
    let mut config = Config::default();
    config.detect.holes.min_contour = 4;
    let out = plane_400(0.025, 0.3, &config);
    assert_eq!(
        out.holes.len(),
        2,
        "small regions: {:?}",
        out.detection.small_regions
    );
    let params = Params::default();
    let frame = Frame::of(&out, &params);
    assert_eq!(frame.unit, 1.0);
    let canvas = render(&out, &params);
    let sides: Vec<f64> = out
        .holes
        .iter()
        .map(|h| {
            let pts = image_points(&frame, &h.hole.contour);
            let (xs, ys) = (pts.iter().map(|p| p[0]), pts.iter().map(|p| p[1]));
            let span = |v: Vec<f64>| {
                v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().cloned().fold(f64::INFINITY, f64::min)
            };
            span(xs.collect()).max(span(ys.collect()))
        })
        .collect();
    assert!(sides[0] < MARK_SIDE && sides[1] > MARK_SIDE, "{sides:?}");
    // Around the small hole, clear of its own contour (and short of its id
    // label), pixels of its class colour in every octant: the ring.
    let h = &out.holes[0];
    let pts = image_points(&frame, &h.hole.contour);
    let c = pts.iter().fold([0.0, 0.0], |a, p| {
        [
            a[0] + p[0] / pts.len() as f64,
            a[1] + p[1] / pts.len() as f64,
        ]
    });
    let reach = pts
        .iter()
        .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
        .fold(0.0, f64::max);
    let colour = class_colour(h.classification.class);
    let mut octants = [0usize; 8];
    for y in (c[1] - 12.0) as i64..(c[1] + 12.0) as i64 {
        for x in (c[0] - 12.0) as i64..(c[0] + 12.0) as i64 {
            let (dx, dy) = (x as f64 + 0.5 - c[0], y as f64 + 0.5 - c[1]);
            let d = dx.hypot(dy);
            if d > reach + 1.6 && d < 10.0 && canvas.pixel(x, y) == Some(colour) {
                let a = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
                octants[((a / std::f64::consts::FRAC_PI_4) as usize).min(7)] += 1;
            }
        }
    }
    assert!(octants.iter().all(|&n| n >= 2), "{octants:?}");
}

#[test]
fn small_regions_are_drawn_faintly() {
    use lacuna::render::{SMALL, SMALL_FILL};
    // A 3 x 3 block of missing pixels: the long-edge rule removes the
    // triangles across its middle only, a region whose contour (4 points) is
    // under min_contour, so it is not a hole; a 40-pixel gap is.
    let out = plane_400(0.015, 0.2, &Config::default());
    assert_eq!(out.holes.len(), 1);
    assert_eq!(out.detection.small_regions.len(), 1);
    let n_small = out.detection.small_regions[0].len();
    assert!((3..12).contains(&n_small), "{n_small}");
    let params = Params::default();
    let frame = Frame::of(&out, &params);
    let canvas = render(&out, &params);
    // The missing pixel (grid 100, 100; rows are drawn bottom up) is pale, its
    // rim thin purple; the hole's inside stays white.
    let row = frame.height as i64 - 1 - 100;
    assert_eq!(canvas.pixel(100, row), Some(SMALL_FILL));
    let rim = drawn_in(&canvas, &frame, &out.detection.small_regions[0], SMALL);
    assert!(rim + 1 >= n_small, "{rim} of {n_small}");
    let c = out.holes[0]
        .hole
        .contour
        .iter()
        .map(|&i| frame.point(i).unwrap())
        .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
    let n = out.holes[0].hole.contour.len() as f64;
    assert_eq!(
        canvas.pixel((c[0] / n) as i64, (c[1] / n) as i64),
        Some([255, 255, 255])
    );
}
