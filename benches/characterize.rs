//! Characterization cost per contour: wavy contours of 100, 1,000 and 10,000
//! points on a sphere, with the kept surface in a band of 12 spacings around them
//! (the context radius is 8 spacings).
//!
//! `cargo bench --bench characterize -- --warm-up-time 1 --measurement-time 5`

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lacuna::characterize::{Params, Surface, characterize};

/// A hole of `n` contour points and the surface around it.
struct Scene {
    contour: Vec<[f64; 3]>,
    surface: Surface,
    viewpoint: [f64; 3],
}

fn scene(n: usize) -> Scene {
    let h = 1e-3; // grid spacing, metres
    let r0 = n as f64 * h / TAU; // contour of about n spacings
    let rs = 4.0 * r0 + 0.05; // sphere radius
    let radius = |t: f64| r0 * (1.0 + 0.1 * (7.0 * t).sin());
    let height = |x: f64, y: f64| (rs * rs - x * x - y * y).max(0.0).sqrt();
    let band = 12.0 * h;
    let extent = 1.1 * r0 + band + h;
    let steps = (extent / h).ceil() as i64;
    let mut pts = Vec::new();
    for i in -steps..=steps {
        for j in -steps..=steps {
            let (x, y) = (i as f64 * h, j as f64 * h);
            let d = x.hypot(y) - radius(y.atan2(x));
            if (0.0..band).contains(&d) {
                pts.push([x, y, height(x, y)]);
            }
        }
    }
    let contour = (0..n)
        .map(|i| {
            let t = i as f64 * TAU / n as f64;
            let r = radius(t);
            let (x, y) = (r * t.cos(), r * t.sin());
            [x, y, height(x, y)]
        })
        .collect();
    Scene {
        contour,
        surface: Surface::new(pts),
        viewpoint: [0.0, 0.0, 3.0 * rs],
    }
}

fn bench(c: &mut Criterion) {
    let params = Params::default();
    let mut group = c.benchmark_group("characterize");
    for n in [100usize, 1_000, 10_000] {
        let s = scene(n);
        if n >= 10_000 {
            group.sample_size(10);
        }
        group.bench_with_input(BenchmarkId::from_parameter(n), &s, |b, s| {
            b.iter(|| {
                characterize(
                    black_box(&s.contour),
                    black_box(&s.surface),
                    s.viewpoint,
                    &params,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
