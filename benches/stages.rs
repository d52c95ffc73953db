//! Cost of each detection stage on generated views: triangulation (projection and
//! the grid fast path for the organized view, spade `bulk_load` for the scattered
//! one and, for comparison, for the organized one too), the long-edge rule, regions and contours, and the annotated
//! PLY encoding; for an organized 640 x 480 view (a depth frame) and for 300k
//! jittered scattered points.
//!
//! `cargo bench --bench stages -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lacuna::config::Config;
use lacuna::holes;
use lacuna::io::annotated_ply;
use lacuna::mesh::{self, long_edges};
use lacuna::stages::process_view;
use lacuna::synth::fixtures::{Gap, PlaneGrid, plane_grid};
use lacuna::view::RangeView;

/// A plane with a few dozen round gaps of assorted sizes.
fn view(width: u32, height: u32, organized: bool) -> RangeView {
    let spacing = 0.01;
    let mut gaps = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            let c = [
                (i as f64 + 0.5) * width as f64 * spacing / 6.0,
                (j as f64 + 0.5) * height as f64 * spacing / 5.0,
            ];
            gaps.push(Gap::Disk {
                center: c,
                radius: spacing * (3.0 + 2.0 * ((i + j) % 5) as f64),
            });
        }
    }
    plane_grid(&PlaneGrid {
        width,
        height,
        spacing,
        gaps,
        jitter: if organized { 0.0 } else { 0.4 },
        seed: 3,
        organized,
        ..PlaneGrid::default()
    })
}

fn stages(c: &mut Criterion) {
    let config = Config::default();
    for (name, v) in [
        ("organized_640x480", view(640, 480, true)),
        ("scattered_300k", view(600, 500, false)),
    ] {
        let mut g = c.benchmark_group(format!("stages/{name}"));
        g.throughput(Throughput::Elements(v.points.len() as u64));
        g.sample_size(10);
        g.bench_function(BenchmarkId::new("triangulate", v.points.len()), |b| {
            b.iter(|| mesh::triangulate(black_box(&v), &config.detect.triangulate).unwrap())
        });
        if v.grid.is_some() {
            // The default for organized views is the grid fast path; spade on all
            // points for comparison (the same triangles).
            let spade = mesh::Params {
                mesher: Some(mesh::Mesher::Delaunay),
                ..config.detect.triangulate.clone()
            };
            g.bench_function(
                BenchmarkId::new("triangulate_delaunay", v.points.len()),
                |b| b.iter(|| mesh::triangulate(black_box(&v), &spade).unwrap()),
            );
        }
        let m = mesh::triangulate(&v, &config.detect.triangulate).unwrap();
        g.bench_function(BenchmarkId::new("long_edges", v.points.len()), |b| {
            b.iter(|| long_edges::remove_long_edges(black_box(&v), &m, &config.detect.long_edges))
        });
        let removal = long_edges::remove_long_edges(&v, &m, &config.detect.long_edges);
        g.bench_function(BenchmarkId::new("regions_contours", v.points.len()), |b| {
            b.iter(|| {
                holes::detect(
                    black_box(&v),
                    &m,
                    &removal.removed,
                    &removal.metrics,
                    &config.detect.holes,
                )
            })
        });
        let outcome = process_view(v.clone(), &config).unwrap();
        g.bench_function(BenchmarkId::new("write_ply", v.points.len()), |b| {
            b.iter(|| annotated_ply::encode(black_box(&outcome), false))
        });
        g.finish();
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
