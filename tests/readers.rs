//! Reader tests on fixtures generated in code (PLY bytes written by hand, EXR
//! written with the `exr` crate, LAS/LAZ written with the `las` crate).

use std::path::{Path, PathBuf};

use lacuna::io::{Input, ReadError, ReadParams, SplitBy, read_views};
use lacuna::view::{InputKind, RangeView, ViewError};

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

#[allow(dead_code)]
fn unused(_: (ReadError, SplitBy, InputKind, RangeView, ViewError)) {}
