//! `lacuna eval`: matching and metrics on constructed reports, and a small
//! end-to-end run of the real binary (synth -> detect -> eval -> calibrate).

use std::collections::BTreeMap;

use lacuna::eval::{LabeledScene, evaluate, match_reports};
use lacuna::synth::labels::{Labels, Region, SceneFileNames};
use lacuna::view::Intrinsics;
use serde_json::{Value, json};

const W: u32 = 40;
const H: u32 = 30;

/// A labeled scene with square regions: `(label, cause, [u0, v0, size], border)`.
fn scene(regions: &[(&str, &str, [u32; 3], bool)]) -> LabeledScene {
    let mut image = vec![0u32; (W * H) as usize];
    let mut out = Vec::new();
    for (i, &(label, cause, [u0, v0, s], border)) in regions.iter().enumerate() {
        let id = i as u32 + 1;
        for v in v0..v0 + s {
            for u in u0..u0 + s {
                image[(v * W + u) as usize] = id;
            }
        }
        out.push(Region {
            id,
            label: label.into(),
            cause: cause.into(),
            border,
            pixels: (s * s) as usize,
            centroid: [u0 as f64 + s as f64 / 2.0, v0 as f64 + s as f64 / 2.0],
            bbox: [u0, v0, u0 + s - 1, v0 + s - 1],
            object: "plate".into(),
            shape: None,
            behind: None,
            causes: BTreeMap::new(),
        });
    }
    LabeledScene {
        labels: Labels {
            scene: "s".into(),
            seed: 0,
            width: W,
            height: H,
            hfov: 60.0,
            intrinsics: Intrinsics::from_hfov(W, H, 60.0),
            projector: None,
            max_range: 10.0,
            files: SceneFileNames {
                exr: "s.exr".into(),
                ply: "s.ply".into(),
                label_image: "s.labels.pgm".into(),
            },
            objects: vec![],
            regions: out,
        },
        image,
        see_through: Default::default(),
    }
}

/// The pixel ring just outside the square `[u0, v0, size]`.
fn ring([u0, v0, s]: [u32; 3]) -> Vec<[i64; 2]> {
    let (a, b) = (u0 as i64 - 1, (u0 + s) as i64);
    let (c, d) = (v0 as i64 - 1, (v0 + s) as i64);
    let mut px = Vec::new();
    for u in a..=b {
        px.push([u, c]);
    }
    for v in c + 1..=d {
        px.push([b, v]);
    }
    for u in (a..b).rev() {
        px.push([u, d]);
    }
    for v in (c + 1..d).rev() {
        px.push([a, v]);
    }
    px
}

fn hole(id: u64, score: f64, px: &[[i64; 2]]) -> Value {
    json!({"id": id, "class": if score > 3.1 { "artifact" } else { "opening" },
           "score": score, "torsion_entropy": score / 2.0, "tangent_entropy": score / 2.0,
           "shape_index": null, "contour_points": px.len(), "contour_pixels": px})
}

const BOXES: [[u32; 3]; 5] = [[2, 2, 4], [10, 2, 6], [20, 2, 3], [2, 15, 5], [30, 20, 9]];

fn five() -> LabeledScene {
    scene(&[
        ("artifact", "shadow", BOXES[0], false),
        ("artifact", "dark", BOXES[1], false),
        ("opening", "plate_opening", BOXES[2], false),
        ("opening", "plate_opening", BOXES[3], false),
        ("artifact", "grazing", BOXES[4], true),
    ])
}

#[test]
fn matching_counts_spurious_border_and_fragment_holes() {
    let s = five();
    let mut holes: Vec<Value> = (0..4)
        .map(|i| hole(i as u64, [5.0, 3.0, 1.0, 4.0][i], &ring(BOXES[i])))
        .collect();
    // a contour far from every region: spurious
    holes.push(hole(4, 2.0, &ring([26, 10, 2])));
    // a contour around the border region
    holes.push(hole(5, 2.0, &ring([30, 20, 8])));
    // a second, shorter contour along the first region: a fragment
    holes.push(hole(6, 6.0, &ring(BOXES[0])[..5]));
    let report = json!({"input": "data/s.exr", "views": [{"name": null, "holes": holes}]});
    let scenes = BTreeMap::from([("s".to_string(), s)]);
    let m = match_reports(&[report], &scenes);
    let regions: Vec<Option<u32>> = m.holes.iter().map(|h| h.region).collect();
    assert_eq!(
        regions,
        [Some(1), Some(2), Some(3), Some(4), None, Some(5), Some(1)]
    );
    assert!(m.holes[6].fragment && !m.holes[0].fragment);
    let r = evaluate(&m, &scenes, 3.1, None, 1);
    assert_eq!(r.formats.len(), 1);
    let f = &r.formats[0];
    assert_eq!(f.format, "exr");
    assert_eq!((f.spurious, f.on_border, f.fragments), (1, 1, 1));
    assert_eq!((f.recall.artifact, f.recall.opening), (1.0, 1.0));
    // scored: artifacts 5, 3, 6 (fragment); openings 1, 4
    // AUC: (5>1, 5>4, 3>1, 3<4, 6>1, 6>4) = 5/6
    let score = f.score.as_ref().unwrap();
    assert!((score.auc.unwrap() - 5.0 / 6.0).abs() < 1e-12);
    assert_eq!(score.threshold, 3.1);
    // at 3.1: artifacts 5, 6 right, 3 wrong; openings 1 right, 4 wrong
    assert_eq!(score.confusion.true_positives, 2);
    assert_eq!(score.confusion.false_positives, 1);
    assert!((score.accuracy - 3.0 / 5.0).abs() < 1e-12);
    assert!((score.balanced_accuracy - (2.0 / 3.0 + 0.5) / 2.0).abs() < 1e-12);
    // size (contour points): artifacts 20, 28, 5 ; openings 16, 24
    let larger = f.size_larger.as_ref().unwrap();
    let smaller = f.size_smaller.as_ref().unwrap();
    assert!((larger.auc.unwrap() + smaller.auc.unwrap() - 1.0).abs() < 1e-12);
    assert!((larger.auc.unwrap() - 3.0 / 6.0).abs() < 1e-12);
    // per cause: shadow (artifacts 5 and the fragment 6) vs the openings 1, 4
    let shadow = f.causes.iter().find(|c| c.cause == "shadow").unwrap();
    assert_eq!((shadow.regions, shadow.detected, shadow.holes), (1, 1, 2));
    assert_eq!(shadow.score_auc, Some(1.0));
    assert_eq!(shadow.score_accuracy, Some(1.0));
    let dark = f.causes.iter().find(|c| c.cause == "dark").unwrap();
    assert_eq!(dark.score_auc, Some(0.5));
    assert_eq!(dark.score_accuracy, Some(0.0));
    // the entropies here are score / 2: same ranks as the score
    assert_eq!(
        f.length_correlation.torsion_entropy,
        f.length_correlation.score
    );
    // labels TSV for calibrate: the matched non-border holes
    let tsv = lacuna::eval::labels_tsv(&r);
    assert!(tsv.starts_with("input\tview\thole\tlabel\n"));
    assert!(tsv.contains("data/s.exr\t\t0\tartifact\n"));
    assert!(tsv.contains("data/s.exr\t\t2\topening\n"));
    assert_eq!(tsv.lines().count(), 1 + 5);
    let labels = lacuna::calibrate::parse_labels(&tsv).unwrap();
    assert_eq!(labels.len(), 5);
}

#[test]
fn point_contours_are_projected_with_the_scene_intrinsics() {
    let s = five();
    let k = s.labels.intrinsics;
    let z = 2.0;
    let contour: Vec<[f64; 3]> = ring(BOXES[3])
        .iter()
        .map(|&[u, v]| {
            let p = k.unproject_planar(u as f64, v as f64, z);
            [p[0], p[1], p[2]]
        })
        .collect();
    let report = json!({"input": "s.ply", "views": [{"name": null, "holes": [
        {"id": 0, "class": "opening", "score": 1.0, "contour_points": contour.len(),
         "contour": contour}]}]});
    let scenes = BTreeMap::from([("s".to_string(), s)]);
    let m = match_reports(&[report], &scenes);
    assert_eq!(m.holes[0].region, Some(4));
    assert_eq!(m.holes[0].format, "ply");
    assert_eq!(m.holes[0].label.as_deref(), Some("opening"));
}

#[test]
fn a_contour_bordering_no_region_matches_what_it_encloses() {
    let s = five();
    // a ring two pixels outside region 2 (box 10..16): no neighbour is labeled
    let px = ring([8, 0, 10]);
    let votes = lacuna::eval::contour_votes(&px, &s);
    assert_eq!(votes.get(&2), Some(&36));
}

mod common;
use common::run_ok as run;

#[test]
fn synth_detect_eval_calibrate_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = d.join("data");
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    run(&[
        "synth",
        "--out",
        &s(&data),
        "--seed",
        "4",
        "--count",
        "3",
        "--width",
        "64",
        "--height",
        "48",
    ]);
    let names: Vec<String> = (4..7).map(lacuna::synth::scene_name).collect();
    let reports = d.join("reports");
    std::fs::create_dir(&reports).unwrap();
    for ext in ["exr", "ply"] {
        let mut args = vec![
            "detect".to_string(),
            "--no-timings".into(),
            "--jobs".into(),
            "1".into(),
        ];
        args.extend(names.iter().map(|n| s(&data.join(format!("{n}.{ext}")))));
        args.push("--report".into());
        args.push(s(&reports.join(format!("{ext}.jsonl"))));
        run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let json = d.join("eval.json");
    let tsv = d.join("labels.tsv");
    let out = run(&[
        "eval",
        "--data",
        &s(&data),
        "--reports",
        &s(&reports),
        "--json",
        &s(&json),
        "--labels-out",
        &s(&tsv),
        "--plot",
        &s(&d.join("plot.svg")),
    ]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("== exr: 3 scenes"), "{table}");
    assert!(table.contains("== ply: 3 scenes"), "{table}");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(r["formats"].as_array().unwrap().len(), 2);
    // The plot holds one mark per matched, labelled and scored hole.
    let scored = r["holes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|h| h["label"].is_string() && h["score"].is_number())
        .count();
    let svg = std::fs::read_to_string(d.join("plot.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("the plot is well-formed XML");
    let marks = doc
        .descendants()
        .filter(|n| {
            n.attribute("class")
                .is_some_and(|c| c.split(' ').any(|w| w == "mark"))
        })
        .count();
    assert!(scored > 0);
    assert_eq!(marks, scored, "one mark per labelled hole");
    // held-out style: thresholds from the first run
    run(&[
        "eval",
        "--data",
        &s(&data),
        "--reports",
        &s(&reports),
        "--train",
        &s(&json),
    ]);
    let labels = std::fs::read_to_string(&tsv).unwrap();
    // seeds 4..7 at 64x48 hold both classes (scene 5: a plate with two openings)
    assert!(
        labels.contains("\tartifact") && labels.contains("\topening"),
        "{labels}"
    );
    {
        let out = run(&[
            "calibrate",
            &s(&reports.join("exr.jsonl")),
            &s(&reports.join("ply.jsonl")),
            "--labels",
            &s(&tsv),
        ]);
        assert!(String::from_utf8_lossy(&out.stdout).contains("ROC AUC"));
    }
}

#[test]
fn artifacts_whose_lost_surface_lies_behind_their_whole_rim_are_seen_through_a_gap() {
    use lacuna::eval::see_through_regions;
    // Region 1: a dropout on the floor seen between nearer objects (rim at
    // 2 m, the floor inside 3 m away). Region 2: a shadow on a wall beside
    // an object (rim 1 m left, 2 m right; the wall inside at 2 m). Region 3:
    // an opening with the background far behind: openings are never apart.
    let sc = scene(&[
        ("artifact", "grazing", [2, 2, 6], false),
        ("artifact", "shadow", [12, 2, 6], false),
        ("opening", "plate_opening", [22, 2, 6], false),
    ]);
    let depth: Vec<f64> = (0..W * H)
        .map(|i| {
            let (u, v) = (i % W, i / W);
            match sc.image[i as usize] {
                1 | 3 => 3.0,
                2 => 2.0,
                _ if (10..=14).contains(&u) && v < 10 => 1.0,
                _ => 2.0,
            }
        })
        .collect();
    let st = see_through_regions(&sc.labels, &sc.image, &depth);
    assert_eq!(st.into_iter().collect::<Vec<_>>(), vec![1]);
    // The floor only just behind the rim (by less than the margin): not apart.
    let near: Vec<f64> = depth
        .iter()
        .zip(&sc.image)
        .map(|(&d, &id)| if id == 1 { 2.05 } else { d })
        .collect();
    assert!(see_through_regions(&sc.labels, &sc.image, &near).is_empty());
}
