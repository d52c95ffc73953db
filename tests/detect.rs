//! Hole detection against analytic truths: generated grids with gaps of known
//! shape, an occlusion scene, range meshes. Every result is also checked with the
//! mesh invariants (`holes::check`, `TriMesh::sanity_check`).

use std::f64::consts::PI;

use lacuna::detect::{Params, ViewDetection, detect_view};
use lacuna::holes::{self, Outer};
use lacuna::synth::fixtures::{Gap, PlaneGrid, TwoPlanes, plane_grid};
use lacuna::view::{InputKind, RangeView, ViewBuilder};
use proptest::prelude::*;

fn run(view: &RangeView, params: &Params) -> ViewDetection {
    let found = detect_view(view, params).expect("detection runs");
    found.mesh.sanity_check().expect("mesh invariants");
    holes::check(&found.mesh, &found.removal.removed, &found.detection).expect("hole invariants");
    found
}

fn assert_loop_is_simple(l: &[u32]) {
    let mut seen = std::collections::HashSet::new();
    for v in l {
        assert!(seen.insert(v), "vertex {v} repeats in loop {l:?}");
    }
}

fn circular_gap(organized: bool, jitter: f64) {
    let r = 0.15;
    let grid = PlaneGrid {
        gaps: vec![Gap::Disk {
            center: [0.4, 0.4],
            radius: r,
        }],
        organized,
        jitter,
        seed: 7,
        ..PlaneGrid::default()
    };
    let found = run(&plane_grid(&grid), &Params::default());
    let d = &found.detection;
    assert_eq!(d.holes.len(), 1, "exactly one hole");
    let hole = &d.holes[0];
    // Contour length in units of the spacing, against the circle's.
    let expected = 2.0 * PI * r / grid.spacing;
    let length = hole.perimeter / grid.spacing;
    eprintln!(
        "organized={organized}: contour {length:.2} spacings, {} points, circle {expected:.2}",
        hole.contour.len()
    );
    assert!(
        (length - expected).abs() <= 0.1 * expected,
        "contour length {length:.2} spacings, expected {expected:.2} +- 10%"
    );
    assert!(hole.islands.is_empty());
    assert!(!d.borders.is_empty(), "the outer border is found");
    assert_loop_is_simple(&hole.contour);
}

#[test]
fn circular_gap_in_organized_grid_is_one_hole() {
    circular_gap(true, 0.0);
}

#[test]
fn circular_gap_in_jittered_scattered_points_is_one_hole() {
    circular_gap(false, 0.3);
}

#[test]
fn gaps_touching_at_one_vertex_are_two_holes_whose_loops_do_not_cross() {
    // A pixel grid around P = (20, 20) without the points of two opposite wedges,
    // |dx| > |dy| and |dx| < 10: the holes meet only at P, with kept surface above
    // and below it. alpha = 1.5 keeps the grid's diagonals (1.41) and removes the
    // 2-spacing edges that would otherwise bridge the wedges' apex.
    let n = 41u32;
    let mut b = ViewBuilder::new_grid(InputKind::PlyGrid, [0.0; 3], n, n);
    let mut pinch = None;
    for v in 0..n {
        for u in 0..n {
            let (dx, dy) = (u as i64 - 20, v as i64 - 20);
            if dx.abs() > dy.abs() && dx.abs() < 10 {
                continue;
            }
            if (dx, dy) == (0, 0) {
                pinch = Some(b.len() as u32);
            }
            b.push_pixel([u as f64 * 0.01, v as f64 * 0.01, 2.0], u, v);
        }
    }
    let (view, pinch) = (b.finish().unwrap(), pinch.unwrap());
    let mut params = Params::default();
    params.long_edges.alpha = 1.5;
    let found = run(&view, &params);
    let holes = &found.detection.holes;
    assert_eq!(holes.len(), 2, "two holes");
    for h in holes {
        assert_loop_is_simple(&h.contour);
        assert!(
            h.contour.contains(&pinch),
            "each loop passes the pinch vertex"
        );
        assert!(h.islands.is_empty());
    }
    let a: std::collections::HashSet<_> = holes[0].contour.iter().collect();
    let shared: Vec<_> = holes[1].contour.iter().filter(|v| a.contains(v)).collect();
    assert_eq!(
        shared,
        vec![&pinch],
        "the loops share only the pinch vertex"
    );
}

#[test]
fn ring_gap_is_one_hole_with_one_island() {
    let grid = PlaneGrid {
        gaps: vec![Gap::Ring {
            center: [0.4, 0.4],
            inner: 0.06,
            outer: 0.2,
        }],
        organized: true,
        ..PlaneGrid::default()
    };
    let view = plane_grid(&grid);
    let found = run(&view, &Params::default());
    let d = &found.detection;
    assert_eq!(d.holes.len(), 1);
    assert_eq!(d.holes[0].islands.len(), 1);
    let island = lacuna::holes::hole::closed_length(&view.points, &d.holes[0].islands[0]);
    let expected = 2.0 * PI * 0.06;
    eprintln!("island {island} expected {expected}");
    assert!(
        (island - expected).abs() < 0.1 * expected,
        "island loop {island} vs {expected}"
    );
    assert!(d.holes[0].contour.len() > d.holes[0].islands[0].len());
}

#[test]
fn gap_reaching_the_edge_is_border_not_hole() {
    for organized in [true, false] {
        let grid = PlaneGrid {
            gaps: vec![Gap::Disk {
                center: [0.0, 0.4],
                radius: 0.15,
            }],
            organized,
            ..PlaneGrid::default()
        };
        let found = run(&plane_grid(&grid), &Params::default());
        assert_eq!(found.detection.holes.len(), 0, "organized={organized}");
        assert_eq!(found.detection.borders.len(), 1, "organized={organized}");
    }
}

#[test]
fn near_rectangle_before_far_plane_leaves_a_hole_on_the_far_plane_with_an_island() {
    let scene = TwoPlanes::default();
    for organized in [false, true] {
        let view = scene.view(organized);
        let found = run(&view, &Params::default());
        let d = &found.detection;
        assert_eq!(d.holes.len(), 1, "organized={organized}");
        let h = &d.holes[0];
        assert!(
            h.contour
                .iter()
                .all(|&i| (view.points[i as usize][2] - scene.far).abs() < 1e-9),
            "the contour lies on the far plane"
        );
        assert_eq!(h.islands.len(), 1, "the near rectangle is the island");
        assert!(
            h.islands[0]
                .iter()
                .all(|&i| (view.points[i as usize][2] - scene.near).abs() < 1e-9)
        );
        // The near rectangle's own rim: 16 x 16 pixels -> 60 boundary pixels.
        assert_eq!(h.islands[0].len(), 60);
        assert!(d.removed_triangles > 0);
    }
}

/// A `n x n` grid mesh at z = 1 with the faces of the given cells missing.
fn grid_mesh(n: u32, missing: impl Fn(u32, u32) -> bool) -> RangeView {
    let mut b = ViewBuilder::new(InputKind::PlyMesh, [0.5 * n as f64, 0.5 * n as f64, -10.0]);
    b.track_for_mesh();
    for v in 0..n {
        for u in 0..n {
            b.push([u as f64, v as f64, 1.0]);
        }
    }
    let id = |u: u32, v: u32| (v * n + u) as i64;
    let mut f = 0;
    for v in 0..n - 1 {
        for u in 0..n - 1 {
            if !missing(u, v) {
                b.push_face(f, &[id(u, v), id(u + 1, v), id(u + 1, v + 1), id(u, v + 1)])
                    .unwrap();
                f += 1;
            }
        }
    }
    b.finish().unwrap()
}

#[test]
fn range_mesh_holes_come_from_boundary_loops() {
    let view = grid_mesh(30, |u, v| {
        ((5..9).contains(&u) && (5..9).contains(&v))
            || ((15..20).contains(&u) && (12..14).contains(&v))
    });
    let found = run(&view, &Params::default());
    let d = &found.detection;
    assert_eq!(d.removed_triangles, 0, "a mesh removes nothing");
    assert_eq!(d.holes.len(), 2);
    assert_eq!(d.borders.len(), 1);
    assert_eq!(d.borders[0].points, 4 * 29);
    let mut sizes: Vec<usize> = d.holes.iter().map(|h| h.contour.len()).collect();
    sizes.sort();
    assert_eq!(sizes, vec![14, 16]);
    assert!((d.holes.iter().map(|h| h.perimeter).sum::<f64>() - 30.0).abs() < 1e-9);
    assert!(d.holes.iter().any(|h| (h.area - 16.0).abs() < 1e-9));

    // --outer none: the outer loop is a hole too.
    let mut p = Params::default();
    p.holes.outer = Outer::None;
    let found = run(&view, &p);
    assert_eq!(found.detection.holes.len(), 3);
    assert!(found.detection.borders.is_empty());
}

#[test]
fn min_contour_turns_tiny_regions_into_counted_noise() {
    let grid = PlaneGrid {
        gaps: vec![
            Gap::Disk {
                center: [0.2, 0.2],
                radius: 0.025,
            },
            Gap::Disk {
                center: [0.5, 0.5],
                radius: 0.12,
            },
        ],
        organized: true,
        ..PlaneGrid::default()
    };
    let found = run(&plane_grid(&grid), &Params::default());
    assert_eq!(found.detection.holes.len(), 1);
    assert_eq!(found.detection.small_regions.len(), 1);
    let mut p = Params::default();
    p.holes.min_contour = 3;
    assert_eq!(run(&plane_grid(&grid), &p).detection.holes.len(), 2);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    /// Whatever the gaps and jitter, the detection keeps its invariants.
    #[test]
    fn invariants_hold_for_random_gaps(
        seed in 0u64..1000,
        jitter in 0.0f64..0.6,
        gaps in proptest::collection::vec((0.05f64..0.35, 0.05f64..0.35, 0.01f64..0.08), 1..5),
    ) {
        let grid = PlaneGrid {
            width: 40,
            height: 40,
            gaps: gaps.iter().map(|&(x, y, r)| Gap::Disk { center: [x, y], radius: r }).collect(),
            jitter,
            seed,
            ..PlaneGrid::default()
        };
        let view = plane_grid(&grid);
        let found = detect_view(&view, &Params::default()).unwrap();
        prop_assert!(found.mesh.sanity_check().is_ok());
        let checked = holes::check(&found.mesh, &found.removal.removed, &found.detection);
        prop_assert!(checked.is_ok(), "{:?}", checked);
    }
}
