//! `lacuna detect`: inputs and outputs of a run, with the parameters of
//! [`ParamArgs`], into a [`Job`] for [`lacuna::pipeline::run`].

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;
use lacuna::io::Input;
use lacuna::io::atomic::Target;
use lacuna::pipeline::{Event, Job, PlyOutput, run};

use super::params::ParamArgs;

/// The arguments of `lacuna detect`.
#[derive(Args, Debug, Clone)]
pub struct DetectArgs {
    /// Inputs: PLY (points, range_grid or mesh), depth images (EXR, 16-bit PNG,
    /// PGM, TIFF, .npy), LAS/LAZ files; folders (their .ply .exr .png .pgm .tif
    /// .tiff .npy .las .laz files; only the 16-bit grayscale PNGs); glob
    /// patterns; `-` reads one file from standard input.
    #[arg(value_name = "INPUT")]
    pub inputs: Vec<String>,

    /// Also read inputs from a list file, one per line (`#` comments), `-` for
    /// standard input [default: none].
    #[arg(long, value_name = "FILE|-")]
    pub list: Option<String>,

    /// Process only shard K of N: the inputs at positions K, K+N, K+2N... (1-based)
    /// of the expanded, ordered input list [default: all inputs].
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,

    /// Never show the progress bar (it is shown on a terminal for several inputs).
    #[arg(long)]
    pub no_progress: bool,

    /// Annotated PLY output: a file (one input), `-` for standard output, or a
    /// folder (an existing one, a path ending in `/`, or for several inputs a
    /// path without an extension) [default: no PLY].
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<String>,

    /// JSON report: a file or `-` for standard output [default: no report].
    #[arg(long, value_name = "FILE|-")]
    pub report: Option<String>,

    /// Overlay PNG of each view (holes coloured by class, borders, ids, legend):
    /// a file, `-`, or a folder, named like -o [default: no PNG].
    #[arg(long, value_name = "FILE|DIR")]
    pub png: Option<String>,

    /// Repaired depth images: each depth-image input written again in its own
    /// format, scale and invalid value, with its artifact holes filled and every
    /// other pixel as read; a file (a single input) or a folder (one file per
    /// input, under the input's file name; never the input's own folder)
    /// [default: no repair].
    #[arg(long, value_name = "FILE|DIR")]
    pub fill: Option<String>,

    /// Worker threads per parallel stage [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,

    /// Write the annotated PLY as ascii instead of binary little endian.
    #[arg(long)]
    pub ascii: bool,

    /// Name the PLY's vertex annotations scalar_hole, scalar_label,
    /// scalar_irregularity, which CloudCompare loads as scalar fields without
    /// asking [default: hole, label, irregularity].
    #[arg(long)]
    pub scalar_prefix: bool,

    /// Leave timings out of the report (null), so that reports of the same input
    /// are byte-identical across runs.
    #[arg(long)]
    pub no_timings: bool,

    /// Print each hole's class, score and top contributing features on stderr.
    #[arg(long)]
    pub explain: bool,

    /// Camera-to-world poses of the inputs, for cross-view evidence: a Stanford
    /// .conf, a TUM trajectory, or a folder of 4x4 matrix files
    /// (frame-000150.pose.txt for frame-000150.depth.png; the frames' own folder
    /// when they lie beside them) [default: no evidence].
    #[arg(long, value_name = "FILE|DIR")]
    pub poses: Option<PathBuf>,

    /// Write the decisive evidence verdicts as a labels TSV
    /// (input, view, hole, label), as calibrate, train and eval --labels read
    /// them; needs --poses [default: no file].
    #[arg(long, value_name = "FILE")]
    pub labels_out: Option<PathBuf>,

    /// `--config` and every parameter flag (last: their help headings follow).
    #[command(flatten)]
    pub params: ParamArgs,
}

/// Most worker threads per stage (`--jobs`).
const MAX_JOBS: usize = 256;

/// The inputs expanded and the outputs planned.
pub fn build_job(a: &DetectArgs) -> Result<Job> {
    let config = a.params.config()?;
    let list = match &a.list {
        Some(l) => lacuna::batch::read_list(l)?,
        None => Vec::new(),
    };
    if a.list.as_deref() == Some("-") && a.inputs.iter().any(|i| i == "-") {
        bail!("standard input (-) can be used once: as one input or as the list");
    }
    let shard = a
        .shard
        .as_deref()
        .map(str::parse::<lacuna::batch::Shard>)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let inputs: Vec<Input> = lacuna::batch::expand(&a.inputs, &list, shard)?;
    if a.labels_out.is_some() && a.poses.is_none() {
        bail!("--labels-out writes evidence verdicts: it needs --poses");
    }
    let evidence = match &a.poses {
        Some(p) => {
            let source = lacuna::io::poses::PoseSource::load(p)?;
            Some(std::sync::Arc::new(lacuna::evidence::Plan::new(
                &inputs, &source,
            )?))
        }
        None => None,
    };
    let dest = |o: &str| {
        let p = PathBuf::from(o);
        if o == "-" {
            PlyOutput::Stdout
        } else if p.is_dir() || o.ends_with('/') || (inputs.len() > 1 && p.extension().is_none()) {
            PlyOutput::Dir(p)
        } else {
            PlyOutput::File(p)
        }
    };
    let ply = a.output.as_deref().map(dest);
    if config.fill.mesh && ply.is_none() {
        bail!("--fill-mesh closes the holes of the annotated PLY: give it with -o/--output");
    }
    let png = a.png.as_deref().map(dest);
    if a.fill.as_deref() == Some("-") {
        bail!("--fill writes a file or a folder, not standard output");
    }
    let fill = a.fill.as_deref().map(dest);
    let jobs = match a.jobs {
        Some(n) if !(1..=MAX_JOBS).contains(&n) => {
            bail!("--jobs {n}: must be between 1 and {MAX_JOBS}")
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    Ok(Job {
        inputs,
        ply,
        png,
        fill,
        report: a.report.as_deref().map(Target::parse),
        config,
        jobs,
        ascii: a.ascii,
        scalar_prefix: a.scalar_prefix,
        timings: !a.no_timings,
        explain: a.explain,
        evidence,
    })
}

/// Runs `lacuna detect`: exit status 1 when an input failed.
pub fn detect(a: &DetectArgs) -> Result<ExitCode> {
    use std::io::IsTerminal;
    let started = std::time::Instant::now();
    let job = build_job(a)?;
    let total = job.inputs.len();
    let bar = (total > 1 && !a.no_progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} inputs, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut log = |event: Event<'_>| match (event, &bar) {
        (Event::Line(line), Some(b)) => b.println(line),
        // Not eprintln!: it panics when stderr is closed or a broken pipe.
        (Event::Line(line), None) => {
            let _ = writeln!(std::io::stderr(), "{line}");
        }
        (Event::InputDone { done, .. }, Some(b)) => b.set_position(done as u64),
        (Event::InputDone { .. }, None) => {}
    };
    let summary = run(&job, &mut log)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if total > 1 {
        eprintln!("{}", summary.line(started.elapsed().as_secs_f64()));
    }
    if let Some(p) = &a.labels_out {
        let mut text = format!(
            "# Decisive cross-view evidence verdicts written by lacuna {} detect --poses {}\n",
            env!("CARGO_PKG_VERSION"),
            a.poses
                .as_ref()
                .map_or_else(String::new, |p| p.display().to_string())
        );
        text.push_str("input\tview\thole\tlabel\n");
        for r in &summary.verdicts {
            text.push_str(&r.tsv());
            text.push('\n');
        }
        lacuna::io::atomic::write_atomic(&Target::Path(p.clone()), text.as_bytes())?;
        let openings = summary
            .verdicts
            .iter()
            .filter(|r| r.class == lacuna::classify::Class::Opening)
            .count();
        eprintln!(
            "wrote {}: {} decisive verdicts ({} artifacts, {openings} openings)",
            p.display(),
            summary.verdicts.len(),
            summary.verdicts.len() - openings
        );
    }
    Ok(if summary.failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
