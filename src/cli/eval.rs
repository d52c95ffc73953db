//! `lacuna eval`: detect reports scored against synth labels or a labels TSV.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;
use lacuna::io::atomic::{Target, write_atomic};

/// The arguments of `lacuna eval`.
#[derive(Args, Debug, Clone)]
pub struct EvalArgs {
    /// Folder written by `lacuna synth` (its `*.labels.json` files).
    #[arg(long, value_name = "DIR", required_unless_present = "labels")]
    pub data: Option<PathBuf>,
    /// A labels TSV (`input<TAB>view<TAB>hole<TAB>label`, as `detect --labels-out`
    /// writes it: real labels from cross-view evidence) instead of synth scenes:
    /// the reports' holes are joined to it by input, view and hole id.
    #[arg(long, value_name = "FILE", conflicts_with = "data")]
    pub labels: Option<PathBuf>,
    /// Folder of `detect --report` JSON files (`*.json`, `*.jsonl`), or one file.
    #[arg(long, value_name = "DIR|FILE")]
    pub reports: PathBuf,
    /// Take the score and size thresholds from this earlier `eval --json` output
    /// (a training run) instead of calibrating them here.
    #[arg(long, value_name = "FILE")]
    pub train: Option<PathBuf>,
    /// Write the results as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the matched holes as a labels TSV for `lacuna calibrate --labels`.
    #[arg(long, value_name = "FILE")]
    pub labels_out: Option<PathBuf>,
    /// Write the score of every matched labelled hole by true class, with the
    /// threshold, as an SVG plot (the paper's figure 8) [default: no plot].
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Labeled regions with fewer pixels are left out of the recall.
    #[arg(long, default_value_t = 10)]
    pub min_pixels: usize,
}

/// Runs `lacuna eval`: the table on stdout, the optional files.
pub fn eval(a: &EvalArgs) -> Result<ExitCode> {
    let opts = lacuna::eval::EvalOptions {
        min_pixels: a.min_pixels,
        train: a.train.clone(),
    };
    let result = match (&a.data, &a.labels) {
        (Some(d), _) => lacuna::eval::eval_dirs(d, &a.reports, &opts)?,
        (None, Some(l)) => lacuna::eval::eval_labels(l, &a.reports, &opts)?,
        (None, None) => anyhow::bail!("eval needs --data DIR or --labels FILE"),
    };
    print!("{}", lacuna::eval::render_table(&result));
    if let Some(p) = &a.json {
        let mut bytes = serde_json::to_vec_pretty(&result)?;
        bytes.push(b'\n');
        write_atomic(&Target::Path(p.clone()), &bytes)?;
    }
    if let Some(p) = &a.labels_out {
        let tsv = lacuna::eval::labels_tsv(&result);
        write_atomic(&Target::Path(p.clone()), tsv.as_bytes())?;
    }
    if let Some(p) = &a.plot {
        use lacuna::render::plot::{Score, irregularity_svg};
        let (points, threshold) = lacuna::eval::plot_points(&result);
        let score = Score::of_reports(&lacuna::eval::load_reports(&a.reports)?);
        let title = format!(
            "{} of {} labelled holes by true class (lacuna eval)",
            score.name(),
            points.len()
        );
        let svg = irregularity_svg(&points, threshold, score, &title);
        write_atomic(&Target::Path(p.clone()), svg.as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}
