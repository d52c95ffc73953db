//! What the end-to-end benches share: one timed batch run of the pipeline.

use std::path::PathBuf;
use std::time::Instant;

use lacuna::config::Config;
use lacuna::io::Input;
use lacuna::io::atomic::Target;
use lacuna::pipeline::{Job, PlyOutput, run};

/// Runs `inputs` as one batch (timings on, report to `report`, annotated PLY
/// files to `ply` and repaired depth images to `fill` when given) and returns
/// its wall seconds.
pub fn timed_batch(
    inputs: Vec<PathBuf>,
    ply: Option<PlyOutput>,
    fill: Option<PlyOutput>,
    report: PathBuf,
    config: Config,
    jobs: usize,
) -> f64 {
    let job = Job {
        inputs: inputs.into_iter().map(Input::Path).collect(),
        ply,
        png: None,
        fill,
        report: Some(Target::Path(report)),
        config,
        jobs,
        ascii: false,
        scalar_prefix: false,
        explain: false,
        evidence: None,
        timings: true,
    };
    let t0 = Instant::now();
    run(&job, &mut |_| {}).expect("run");
    t0.elapsed().as_secs_f64()
}
