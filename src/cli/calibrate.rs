//! `lacuna calibrate`: the class threshold from labelled holes.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use lacuna::config::Config;
use lacuna::io::atomic::{Target, write_atomic};

/// The arguments of `lacuna calibrate`.
#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// JSON reports written by `detect --report` (one object or JSON Lines each).
    #[arg(required = true, value_name = "REPORT")]
    pub reports: Vec<PathBuf>,

    /// Labels: TSV with the header `input<TAB>view<TAB>hole<TAB>label`, label
    /// `artifact` or `opening`, view empty for a file's only view.
    #[arg(long, value_name = "FILE")]
    pub labels: PathBuf,

    /// Save the parameters with the chosen threshold as a JSON config for
    /// `detect --config`: `classify.model_threshold` when the reports' profile is
    /// `model` (the default), `classify.threshold` for `paper`; the other
    /// parameters come from --config, else from the first report's `params`.
    #[arg(long, value_name = "FILE")]
    pub write_config: Option<PathBuf>,

    /// Base config for --write-config [default: the first report's params].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Write the irregularity plot (each labelled hole's score by true class,
    /// with the chosen threshold) as SVG [default: no plot].
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `lacuna calibrate`: the threshold and confusion table on stdout.
pub fn calibrate(a: &CalibrateArgs) -> Result<ExitCode> {
    use lacuna::calibrate::{calibrate, join_labels, parse_labels};
    let labels_text =
        std::fs::read_to_string(&a.labels).with_context(|| format!("{}", a.labels.display()))?;
    let labels = parse_labels(&labels_text).with_context(|| format!("{}", a.labels.display()))?;
    let mut reports = Vec::new();
    for p in &a.reports {
        let text = std::fs::read_to_string(p).with_context(|| format!("{}", p.display()))?;
        let parsed = lacuna::io::report::parse_reports(&text)
            .with_context(|| format!("{}: not a lacuna JSON report", p.display()))?;
        reports.extend(parsed);
    }
    let joined = join_labels(&labels, &reports)?;
    for l in &joined.unmatched {
        eprintln!(
            "warning: label matches no hole: {} view {:?} hole {}",
            l.input, l.view, l.hole
        );
    }
    if !joined.unscored.is_empty() {
        eprintln!(
            "note: {} labelled holes are unclassified (no score) and left out",
            joined.unscored.len()
        );
    }
    let cal = calibrate(&joined.samples)?;
    let c = &cal.confusion;
    println!("threshold {} ({:?})", cal.threshold, cal.rule);
    println!("ROC AUC {:.4}", cal.auc);
    println!("balanced accuracy {:.4}", cal.balanced_accuracy);
    println!("{} artifacts, {} openings", cal.artifacts, cal.openings);
    println!("                 called artifact  called opening");
    println!(
        "artifact         {:>15}  {:>14}",
        c.true_positives, c.false_negatives
    );
    println!(
        "opening          {:>15}  {:>14}",
        c.false_positives, c.true_negatives
    );
    if let Some(out) = &a.write_config {
        let mut config = match &a.config {
            Some(p) => Config::from_file(p)?,
            None => reports
                .iter()
                .find_map(|r| r.get("params"))
                .map(|p| serde_json::from_value::<Config>(p.clone()))
                .transpose()
                .context("the first report's params are not a lacuna config")?
                .unwrap_or_default(),
        };
        // The threshold goes where the reports' profile reads it.
        let field = match config.classify.profile {
            lacuna::classify::Profile::Model => {
                config.classify.model_threshold = Some(cal.threshold);
                "classify.model_threshold"
            }
            lacuna::classify::Profile::Paper => {
                config.classify.threshold = cal.threshold;
                "classify.threshold"
            }
        };
        eprintln!(
            "{field} = {} ({:?} profile)",
            cal.threshold, config.classify.profile
        );
        let mut bytes = serde_json::to_vec_pretty(&config)?;
        bytes.push(b'\n');
        write_atomic(&Target::Path(out.clone()), &bytes)?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(out) = &a.plot {
        use lacuna::render::plot::{Score, irregularity_svg, labelled_points};
        let points = labelled_points(&joined.samples);
        let score = Score::of_reports(&reports);
        let title = format!("{} of {} labelled holes", score.name(), points.len());
        let svg = irregularity_svg(&points, cal.threshold, score, &title);
        write_atomic(&Target::Path(out.clone()), svg.as_bytes())?;
        eprintln!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
