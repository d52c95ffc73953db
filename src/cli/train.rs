//! `lacuna train`: the hole classifier from labeled reports.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;
use lacuna::io::atomic::{Target, write_atomic};
use lacuna::model::train::{self, TrainParams};

use super::{dflt, stage_args};

/// The arguments of `lacuna train`.
#[derive(Args, Debug, Clone)]
pub struct TrainArgs {
    /// Training folders: `detect --report` JSON files and labels TSV files.
    #[arg(long, required = true, num_args = 1.., value_name = "DIR")]
    pub data: Vec<PathBuf>,

    /// Held-out folders: each is scored with the trained model and reported
    /// separately [default: none].
    #[arg(long, num_args = 1.., value_name = "DIR")]
    pub test: Vec<PathBuf>,

    /// Model file to write (`-` for standard output) [default: no file].
    #[arg(short, long, value_name = "FILE|-")]
    pub output: Option<String>,

    /// The fit's parameters.
    #[command(flatten)]
    pub params: TrainParamArgs,

    /// Model inputs, comma-separated feature names [default: every feature but
    /// the scene-unit perimeter and area].
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub features: Vec<String>,
}

stage_args! {
    /// The fit's parameters: [`TrainParams`].
    pub struct TrainParamArgs => TrainParams {
        #[arg(long, value_name = "LAMBDA",
              help = dflt("L2 penalty on the standardized coefficients", TrainParams::default().l2))]
        l2: Option<f64> => |p, v| p.l2 = v,

        /// Provenance note recorded in the model [default: empty].
        #[arg(long)]
        note: Option<String> => |p, v| p.note = v,
    }
}

/// Runs `lacuna train`: the report on stdout, the model to `--output`.
pub fn train(a: &TrainArgs) -> Result<ExitCode> {
    let mut set = train::LabeledSet::default();
    let mut per_folder = Vec::new();
    for d in &a.data {
        let s = train::load_dir(d)?;
        per_folder.push((d.display().to_string(), s.samples.clone()));
        set.samples.extend(s.samples);
        set.unmatched.extend(s.unmatched);
        set.unscored.extend(s.unscored);
    }
    let mut params = TrainParams::default();
    a.params.apply(&mut params)?;
    if !a.features.is_empty() {
        params.features.clear();
        for f in &a.features {
            let Some(&name) = lacuna::model::FEATURE_NAMES.iter().find(|n| **n == f) else {
                bail!(
                    "unknown feature {f:?}; known: {}",
                    lacuna::model::FEATURE_NAMES.join(", ")
                );
            };
            params.features.push(name);
        }
    }
    let data: Vec<String> = a.data.iter().map(|d| d.display().to_string()).collect();
    let mut model = train::train(&set.samples, &params, data.clone())?;
    // the canonical command that fits this model again (the output aside)
    let mut command = vec!["train".to_string(), "--data".to_string()];
    command.extend(data);
    command.extend(["--features".to_string(), params.features.join(",")]);
    command.extend(["--l2".to_string(), params.l2.to_string()]);
    if !params.note.is_empty() {
        command.extend(["--note".to_string(), params.note.clone()]);
    }
    model.training.command = command;
    model.training.unmatched = set.unmatched.len();
    model.training.unscored = set.unscored.len();
    let mut tests = Vec::new();
    for d in &a.test {
        tests.push((d.display().to_string(), train::load_dir(d)?.samples));
    }
    print!("{}", train::report(&model, &per_folder, &tests));
    if let Some(out) = &a.output {
        write_atomic(&Target::parse(out), model.to_json().as_bytes())?;
        if out != "-" {
            eprintln!("wrote {out}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
