//! The `lacuna` command: parses the arguments (declared in `src/cli/`, one
//! struct per stage) into a validated config and a job, and calls the library.
//! Nothing else lives here.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "lacuna",
    version,
    about = "Find the holes in range-scanner data and tell artifacts from openings"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Every subcommand accepts negative numbers as values (`--threshold -0.99`).
#[derive(Subcommand)]
enum Command {
    /// Detect and classify the holes of range views (PLY, LAS/LAZ, depth images: EXR, PNG, PGM, TIFF, .npy).
    #[command(allow_negative_numbers = true)]
    Detect(Box<cli::detect::DetectArgs>),
    /// Choose the class threshold from JSON reports and a labels file.
    #[command(allow_negative_numbers = true)]
    Calibrate(cli::calibrate::CalibrateArgs),
    /// Generate labeled scenes with a virtual range scanner (EXR, PLY, labels).
    #[command(allow_negative_numbers = true)]
    Synth(cli::synth::SynthArgs),
    /// Score detect reports against synth labels.
    #[command(allow_negative_numbers = true)]
    Eval(cli::eval::EvalArgs),
    /// Train the hole classifier on labeled reports (folders of `*.json`
    /// reports and `*.tsv` labels) and write the model.
    #[command(allow_negative_numbers = true)]
    Train(cli::train::TrainArgs),
}

fn main() -> ExitCode {
    // A panic is caught per input (lacuna::isolate) and reported in one line.
    lacuna::isolate::install_quiet_hook();
    cli::remove_temporaries_on_signals();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Detect(a) => cli::detect::detect(a),
        Command::Calibrate(a) => cli::calibrate::calibrate(a),
        Command::Synth(a) => cli::synth::synth(a),
        Command::Eval(a) => cli::eval::eval(a),
        Command::Train(a) => cli::train::train(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
