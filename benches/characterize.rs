//! Characterization cost per contour: wavy contours of 100, 1,000 and 10,000
//! points on a sphere, with the kept surface in a band of 12 spacings around them
//! (the context radius is 8 spacings); and the whole characterization stage
//! (context, PCA, region growing, shapes, cues, classification) of a hole of
//! about 100, 1,000 and 10,000 contour points in an organized depth map, once
//! with the pixel-window neighbourhoods of organized views and once with the
//! k-d trees of the reference path (`--mesher delaunay`); both give the same
//! features.
//!
//! Times are the benchmark thread's CPU time (`lacuna::cpu_time`), not wall
//! time: the build machine is shared, and CPU time is what other work on it
//! does not inflate much. Each benchmark's throughput is its contour points, so
//! criterion also prints points per second (the inverse of the cost per point).
//!
//! `cargo bench --bench characterize -- --warm-up-time 1 --measurement-time 5`

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lacuna::characterize::{Params, Surface, characterize};
use lacuna::config::Config;
use lacuna::cpu_time::ThreadTime;
use lacuna::mesh::Mesher;
use lacuna::stages::{DetectedView, characterize_stage, detect_stage};
use lacuna::view::{InputKind, Intrinsics, ViewBuilder};

/// Criterion's measurement: the calling thread's CPU time, in nanoseconds.
struct CpuTime;

impl Measurement for CpuTime {
    type Intermediate = ThreadTime;
    type Value = f64;
    fn start(&self) -> ThreadTime {
        ThreadTime::now()
    }
    fn end(&self, start: ThreadTime) -> f64 {
        start.elapsed() * 1e9
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, value: &f64) -> f64 {
        *value
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Nanoseconds of CPU, scaled like wall durations; throughputs in points per
/// CPU second.
struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = match typical {
            t if t < 1e3 => (1.0, "ns (CPU)"),
            t if t < 1e6 => (1e-3, "us (CPU)"),
            t if t < 1e9 => (1e-6, "ms (CPU)"),
            _ => (1e-9, "s (CPU)"),
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let count = match *throughput {
            Throughput::Elements(n) | Throughput::ElementsAndBytes { elements: n, .. } => n,
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Bits(n) => n,
        } as f64;
        values.iter_mut().for_each(|v| *v = count * 1e9 / *v);
        "points/s (CPU)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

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

fn bench(c: &mut Criterion<CpuTime>) {
    let params = Params::default();
    let mut group = c.benchmark_group("characterize");
    for n in [100usize, 1_000, 10_000] {
        let s = scene(n);
        if n >= 10_000 {
            group.sample_size(10);
        }
        group.throughput(Throughput::Elements(n as u64));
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

/// An organized depth map (pinhole, 60 degrees) of a gently curved wall at
/// about 2 m with one ragged hole of about `n` contour points, and a band of
/// 30 pixels of surface around it; detected with `mesher`.
fn organized_hole(n: usize, mesher: Mesher) -> DetectedView {
    let r0 = n as f64 / (TAU * 0.72); // contour points per unit radius, measured
    let band = 30.0;
    let size = (2.0 * (1.2 * r0 + band) + 8.0).ceil() as u32;
    let k = Intrinsics::from_hfov(size.max(640), size.max(480), 60.0);
    let k = Intrinsics {
        cx: size as f64 / 2.0,
        cy: size as f64 / 2.0,
        ..k
    };
    let c = size as f64 / 2.0;
    let mut b = ViewBuilder::new_grid(InputKind::Exr, [0.0; 3], size, size);
    b.intrinsics(k);
    for v in 0..size {
        for u in 0..size {
            let (x, y) = (u as f64 - c, v as f64 - c);
            let t = y.atan2(x);
            let rim = r0 * (1.0 + 0.08 * (5.0 * t).sin() + 0.04 * (11.0 * t).cos());
            let d = x.hypot(y) - rim;
            if !(0.0..band).contains(&d) {
                continue;
            }
            let z = 2.0 + 0.05 * (x / 40.0).sin() + 0.03 * (y / 55.0).cos();
            b.push_pixel(k.unproject_planar(u as f64, v as f64, z), u, v);
        }
    }
    let mut config = Config::default();
    config.detect.triangulate.mesher = Some(mesher);
    let d = detect_stage(b.finish().expect("view"), &config, 0.0, false).expect("detect");
    assert_eq!(d.detection.holes.len(), 1, "one hole");
    d
}

fn bench_stage(c: &mut Criterion<CpuTime>) {
    let mut group = c.benchmark_group("characterize_organized");
    for n in [100usize, 1_000, 10_000] {
        for (name, mesher) in [("pixels", Mesher::Grid), ("kd_tree", Mesher::Delaunay)] {
            let mut config = Config::default();
            config.detect.triangulate.mesher = Some(mesher);
            let d = organized_hole(n, mesher);
            let points = d.detection.holes[0].contour.len();
            if n >= 10_000 {
                group.sample_size(10);
            }
            group.throughput(Throughput::Elements(points as u64));
            group.bench_with_input(
                BenchmarkId::new(name, format!("{n} ({points} points)")),
                &d,
                |b, d| b.iter(|| characterize_stage(black_box(d), 0, &config)),
            );
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = bench, bench_stage
}
criterion_main!(benches);
