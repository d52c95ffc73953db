//! The streaming pipeline: the only module that knows threads and channels.
//!
//! ```text
//! reader ──views──▶ detect ×jobs ──contours──▶ characterize ×jobs ──┐
//!                        └──────────views / failures────────────────┴─▶ collector
//! ```
//!
//! * one reader thread reads the inputs in order and sends each view;
//! * `jobs` detection threads triangulate and detect; each hole contour then
//!   travels as its own message to `jobs` characterization workers;
//! * the collector (the calling thread) puts every view back together by index,
//!   writes its annotated PLY (and `--png` overlay) atomically, and emits report
//!   lines and summary lines in input order — so the output is byte-identical
//!   whatever `jobs` is.
//!
//! All channels are bounded: memory stays within a few views whatever the batch.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crossbeam_channel::{Receiver, Sender, bounded};
use thiserror::Error;

use crate::classify::Class;
use crate::config::Config;
use crate::cpu_time::ThreadTime;
use crate::io::atomic::{Target, stage, write_atomic};
use crate::io::{self, Input};
use crate::isolate;
use crate::outcome::ViewOutcome;
use crate::stages::{CharacterizedHole, DetectedView, assemble, characterize_stage, detect_stage};
use crate::view::RangeView;

/// Where annotated PLY files go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlyOutput {
    /// One file (a single input); multi-view inputs insert the view name.
    File(PathBuf),
    /// Standard output (a single view only).
    Stdout,
    /// A folder: `<stem>.ply` per input (`<stem>.<view>.ply` per view when an
    /// input has several).
    Dir(PathBuf),
}

/// A whole run.
#[derive(Debug, Clone)]
pub struct Job {
    /// The inputs, in order.
    pub inputs: Vec<Input>,
    /// Annotated PLY destination (none: no PLY).
    pub ply: Option<PlyOutput>,
    /// Overlay PNG destination, named like the PLY files (none: no PNG).
    pub png: Option<PlyOutput>,
    /// Repaired depth images (`--fill`): a file, or a folder where each input's
    /// repair takes the input's file name (none: no repair).
    pub fill: Option<PlyOutput>,
    /// Report destination (none: no report).
    pub report: Option<Target>,
    /// Every parameter.
    pub config: Config,
    /// Worker threads per parallel stage (at least 1).
    pub jobs: usize,
    /// Write ascii PLY instead of binary little endian.
    pub ascii: bool,
    /// Prefix the PLY's vertex annotations with `scalar_` (CloudCompare).
    pub scalar_prefix: bool,
    /// Put timings in the report (off: byte-identical reports across runs).
    pub timings: bool,
    /// Log each hole's top contributing features after its view's summary line.
    pub explain: bool,
    /// The inputs' poses, for cross-view evidence (`--poses`; none: no evidence).
    pub evidence: Option<Arc<crate::evidence::Plan>>,
}

/// Why a run could not start or finish; per-input failures are counted in
/// [`RunSummary`] instead.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RunError {
    /// The outputs asked for are inconsistent.
    #[error("{0}")]
    Outputs(String),
    /// The report could not be written.
    #[error(transparent)]
    Write(#[from] io::atomic::WriteError),
}

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunSummary {
    /// Inputs processed.
    pub files: usize,
    /// Inputs that failed.
    pub failed: usize,
    /// Views processed.
    pub views: usize,
    /// Holes found.
    pub holes: usize,
    /// Holes per class: artifact, opening, unclassified.
    pub by_class: [usize; 3],
    /// The decisive evidence verdicts, in input order (`--labels-out`).
    pub verdicts: Vec<VerdictRow>,
}

/// A decisive evidence verdict: one line of a labels TSV
/// (`input<TAB>view<TAB>hole<TAB>label`, `crate::calibrate::parse_labels`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VerdictRow {
    /// The input, as in the report.
    pub input: String,
    /// The view name (`None`: a file's only view).
    pub view: Option<String>,
    /// The hole id.
    pub hole: u32,
    /// `artifact` or `opening`.
    pub class: Class,
}

impl VerdictRow {
    /// Its labels TSV line, without the newline.
    pub fn tsv(&self) -> String {
        format!(
            "{}\t{}\t{}\t{}",
            self.input,
            self.view.as_deref().unwrap_or(""),
            self.hole,
            self.class.name()
        )
    }
}

impl RunSummary {
    /// The last line of a batch, `seconds` its wall time:
    /// `3 files (0 failed), 3 views, 4 holes: 2 artifacts, 2 openings, 0 unclassified, 1.2 s`.
    ///
    /// ```
    /// let s = lacuna::pipeline::RunSummary { files: 1, failed: 0, views: 2, holes: 1, by_class: [0, 1, 0], ..Default::default() };
    /// assert_eq!(s.line(0.04), "1 file (0 failed), 2 views, 1 hole: 0 artifacts, 1 opening, 0 unclassified, 0.0 s");
    /// ```
    pub fn line(&self, seconds: f64) -> String {
        format!(
            "{} ({} failed), {}, {}: {}, {}, {} unclassified, {seconds:.1} s",
            counted(self.files, "file"),
            self.failed,
            counted(self.views, "view"),
            counted(self.holes, "hole"),
            counted(self.by_class[0], "artifact"),
            counted(self.by_class[1], "opening"),
            self.by_class[2],
        )
    }
}

/// `1 hole`, `2 holes`, `0 holes`.
fn counted(n: usize, singular: &str) -> String {
    if n == 1 {
        format!("1 {singular}")
    } else {
        format!("{n} {singular}s")
    }
}

/// What the pipeline tells its caller while it runs, in input order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event<'a> {
    /// A summary line of a view, or an input's error line (`error: ...`).
    Line(&'a str),
    /// An input is finished: `done` of `total`.
    InputDone {
        /// Inputs finished so far.
        done: usize,
        /// Inputs in the run.
        total: usize,
    },
}

/// Capacity of every channel: bounds the views and contours in flight.
const CAPACITY: usize = 4;

enum ToDetect {
    View {
        file: usize,
        index: usize,
        count: usize,
        view: Box<RangeView>,
        read_seconds: f64,
    },
    Failed {
        file: usize,
        error: String,
    },
}

struct ContourJob {
    file: usize,
    view: usize,
    hole: usize,
    shared: Arc<DetectedView>,
}

enum ToCollect {
    View {
        file: usize,
        index: usize,
        count: usize,
        detected: Arc<DetectedView>,
    },
    Hole {
        file: usize,
        view: usize,
        hole: usize,
        result: Box<CharacterizedHole>,
    },
    Failed {
        file: usize,
        error: String,
    },
}

/// The file name stem used for outputs of an input.
fn stem(input: &Input) -> String {
    match input {
        Input::Stdin => "stdin".into(),
        Input::Path(p) => p
            .file_stem()
            .map_or_else(|| "input".into(), |s| s.to_string_lossy().into_owned()),
    }
}

/// The name each input's outputs take in an output folder: its stem, or its
/// whole file name where inputs of other formats share the stem (the
/// `scene.exr` and `scene.ply` of one `lacuna synth` scene write
/// `scene.exr.ply` and `scene.ply.ply`). Names can still clash (the same file
/// name in two folders): [`Job::check_dest`] refuses them.
fn output_names(inputs: &[Input]) -> Vec<String> {
    let file_name = |i: &Input| match i {
        Input::Path(p) => p.file_name().map(|n| n.to_string_lossy().into_owned()),
        Input::Stdin => None,
    };
    let stems: Vec<String> = inputs.iter().map(stem).collect();
    let files: Vec<Option<String>> = inputs.iter().map(file_name).collect();
    let mut count: HashMap<&str, usize> = HashMap::new();
    for s in stems.iter().chain(files.iter().flatten()) {
        *count.entry(s).or_default() += 1;
    }
    stems
        .iter()
        .zip(&files)
        .map(|(s, f)| match f {
            // The whole file name where it tells the inputs apart.
            Some(f) if count[s.as_str()] > 1 && count[f.as_str()] == 1 => f.clone(),
            _ => s.clone(),
        })
        .collect()
}

/// An output kind: its command-line flag and file extension.
struct OutputKind {
    flag: &'static str,
    ext: &'static str,
}

const PLY: OutputKind = OutputKind {
    flag: "-o",
    ext: "ply",
};
const PNG: OutputKind = OutputKind {
    flag: "--png",
    ext: "png",
};

/// Whether the file at `p` starts with `LASF` (LAS/LAZ).
fn starts_with_lasf(p: &Path) -> bool {
    let mut head = [0u8; 4];
    std::fs::File::open(p)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok()
        && &head == b"LASF"
}

/// `base` with `.name` inserted before the extension (`ext` when it has none).
fn with_view_name(base: &Path, name: &str, ext: &str) -> PathBuf {
    let stem = base
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = base
        .extension()
        .map_or_else(|| ext.into(), |e| e.to_string_lossy().into_owned());
    base.with_file_name(format!("{stem}.{name}.{ext}"))
}

impl Job {
    fn check_outputs(&self) -> Result<(), RunError> {
        let several = self.inputs.len() > 1;
        if matches!(self.ply, Some(PlyOutput::Stdout))
            && matches!(self.report, Some(Target::Stdout))
        {
            return Err(RunError::Outputs(
                "-o - and --report - cannot both use standard output".into(),
            ));
        }
        if matches!(self.png, Some(PlyOutput::Stdout))
            && (matches!(self.ply, Some(PlyOutput::Stdout))
                || matches!(self.report, Some(Target::Stdout)))
        {
            return Err(RunError::Outputs(
                "--png - cannot share standard output with -o - or --report -".into(),
            ));
        }
        let names = output_names(&self.inputs);
        self.check_dest(self.png.as_ref(), &PNG, several, &names)?;
        self.check_dest(self.ply.as_ref(), &PLY, several, &names)?;
        self.check_fill(several)?;
        crate::plan::check(&self.inputs, &self.planned_outputs())
            .map_err(|e| RunError::Outputs(e.to_string()))
    }

    /// Every output of the run, per input, for [`crate::plan::check`].
    fn planned_outputs(&self) -> Vec<crate::plan::Planned> {
        use crate::plan::{Planned, PlannedTarget};
        let planned = |flag, target: &Target, views| Planned {
            flag,
            target: match target {
                Target::Stdout => PlannedTarget::Stdout,
                Target::Path(p) => PlannedTarget::File(p.clone()),
            },
            views,
        };
        let mut out = Vec::new();
        if let Some(r) = &self.report {
            out.push(planned("--report", r, false));
        }
        let split = self.config.read.split_by == io::SplitBy::Source;
        let names = output_names(&self.inputs);
        for (file, input) in self.inputs.iter().enumerate() {
            // Only LAS/LAZ inputs have several views (one per point source id).
            let views = split
                && match input {
                    Input::Path(p) => starts_with_lasf(p),
                    Input::Stdin => false,
                };
            for (dest, kind) in [(self.ply.as_ref(), &PLY), (self.png.as_ref(), &PNG)] {
                if let Ok(Some(t)) = self.output_target(dest, kind, &names[file], None, 1) {
                    out.push(planned(kind.flag, &t, views));
                }
            }
            if let Some(p) = self.fill_target(file) {
                out.push(planned("--fill", &Target::Path(p), false));
            }
        }
        out
    }

    /// Probes every existing folder the run writes into (a registered
    /// temporary file created and removed at once), so that a read-only or otherwise
    /// unwritable output folder stops the run before the first input is read.
    /// Devices and FIFOs (`/dev/null`) are written in place and not probed;
    /// a missing folder (or a file where the folder should be) is named.
    fn probe_output_folders(&self) -> Result<(), io::atomic::WriteError> {
        let mut folders = std::collections::BTreeSet::new();
        for planned in self.planned_outputs() {
            let crate::plan::PlannedTarget::File(path) = &planned.target else {
                continue;
            };
            if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
                continue;
            }
            let folder = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            if folder.is_dir() {
                folders.insert(folder);
            } else {
                let why = if folder.exists() {
                    format!("{} is not a folder", folder.display())
                } else {
                    format!("the folder {} does not exist", folder.display())
                };
                return Err(io::atomic::WriteError {
                    path: path.display().to_string(),
                    source: std::io::Error::new(std::io::ErrorKind::NotFound, why),
                });
            }
        }
        for folder in folders {
            // A registered temporary file like any output's (named, removed by
            // the SIGINT/SIGTERM handler, swept after a `kill -9`), so that an
            // interrupted run never leaves the probe behind.
            match io::atomic::TempFile::beside(&folder.join("probe")) {
                Ok(probe) => drop(probe),
                Err(source) => {
                    return Err(io::atomic::WriteError {
                        path: folder.display().to_string(),
                        source,
                    });
                }
            }
        }
        Ok(())
    }

    /// `--fill`: a file for one input, else a folder, never standard input
    /// (overlaps with inputs and other outputs: [`crate::plan::check`]).
    fn check_fill(&self, several: bool) -> Result<(), RunError> {
        let Some(dest) = &self.fill else {
            return Ok(());
        };
        if let PlyOutput::File(p) = dest
            && several
        {
            return Err(RunError::Outputs(format!(
                "{}: several inputs need --fill to name a folder",
                p.display()
            )));
        }
        if matches!(dest, PlyOutput::Dir(_)) && self.inputs.contains(&Input::Stdin) {
            return Err(RunError::Outputs(
                "--fill DIR names each file like its input; standard input has no name".into(),
            ));
        }
        Ok(())
    }

    /// Where the repaired depth image of input `file` goes.
    fn fill_target(&self, file: usize) -> Option<PathBuf> {
        match (&self.fill, &self.inputs[file]) {
            (Some(PlyOutput::File(p)), _) => Some(p.clone()),
            (Some(PlyOutput::Dir(d)), Input::Path(p)) => p.file_name().map(|n| d.join(n)),
            _ => None,
        }
    }

    /// Checks one file destination against the inputs (`names`: their
    /// [`output_names`]).
    fn check_dest(
        &self,
        dest: Option<&PlyOutput>,
        kind: &OutputKind,
        several: bool,
        names: &[String],
    ) -> Result<(), RunError> {
        let OutputKind { flag, ext } = kind;
        match dest {
            Some(PlyOutput::Stdout) if several => Err(RunError::Outputs(format!(
                "{flag} - takes a single input; give {flag} DIR for several"
            ))),
            Some(PlyOutput::File(p)) if several => Err(RunError::Outputs(format!(
                "{}: several inputs need {flag} to name a folder (an existing one, or a path ending in /)",
                p.display()
            ))),
            Some(PlyOutput::Dir(_)) => {
                let mut seen = HashSet::new();
                for (i, name) in self.inputs.iter().zip(names) {
                    if !seen.insert(name) {
                        return Err(RunError::Outputs(format!(
                            "{}: two inputs would write the same output name '{name}.{ext}'",
                            i.display_name(),
                        )));
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Where the `kind` output of view `name` of the input whose
    /// [`output_names`] entry is `file_name` goes, for destination `dest`
    /// (`None`: no such output).
    fn output_target(
        &self,
        dest: Option<&PlyOutput>,
        kind: &OutputKind,
        file_name: &str,
        name: Option<&str>,
        views: usize,
    ) -> Result<Option<Target>, String> {
        let OutputKind { flag, ext } = kind;
        let name = name.filter(|_| views > 1);
        Ok(match (dest, name) {
            (None, _) => None,
            (Some(PlyOutput::Stdout), None) => Some(Target::Stdout),
            (Some(PlyOutput::Stdout), Some(_)) => {
                return Err(format!(
                    "has {views} views, but {flag} - writes a single view"
                ));
            }
            (Some(PlyOutput::File(p)), None) => Some(Target::Path(p.clone())),
            (Some(PlyOutput::File(p)), Some(n)) => Some(Target::Path(with_view_name(p, n, ext))),
            (Some(PlyOutput::Dir(d)), n) => {
                let base = d.join(format!("{file_name}.{ext}"));
                Some(Target::Path(match n {
                    Some(n) => with_view_name(&base, n, ext),
                    None => base,
                }))
            }
        })
    }
}

/// Per-view state in the collector.
struct ViewSlot {
    detected: Option<Arc<DetectedView>>,
    results: Vec<Option<CharacterizedHole>>,
    pending: usize,
}

impl ViewSlot {
    fn new() -> ViewSlot {
        ViewSlot {
            detected: None,
            results: Vec::new(),
            pending: usize::MAX,
        }
    }
    fn done(&self) -> bool {
        self.detected.is_some() && self.pending == 0
    }
}

#[derive(Default)]
struct FileSlot {
    count: Option<usize>,
    views: BTreeMap<usize, ViewSlot>,
    failed: Option<String>,
}

impl FileSlot {
    fn done(&self) -> bool {
        self.failed.is_some()
            || self
                .count
                .is_some_and(|c| self.views.len() == c && self.views.values().all(ViewSlot::done))
    }
}

/// The ordered output of the collector: report bytes and summary lines.
struct Sink<'a> {
    report: Option<ReportSink>,
    log: &'a mut dyn FnMut(Event<'_>),
    summary: RunSummary,
}

enum ReportSink {
    Stdout,
    /// A device or FIFO, written as lines come.
    InPlace {
        path: PathBuf,
        file: std::fs::File,
    },
    /// A regular file, through a temporary file created at the first write.
    File {
        path: PathBuf,
        tmp: Option<io::atomic::TempFile>,
    },
}

impl ReportSink {
    fn open(target: &Target) -> Result<ReportSink, io::atomic::WriteError> {
        let Target::Path(path) = target else {
            return Ok(ReportSink::Stdout);
        };
        let err = |source| io::atomic::WriteError {
            path: path.display().to_string(),
            source,
        };
        Ok(match io::atomic::destination(path).map_err(err)? {
            io::atomic::Destination::InPlace(p) => ReportSink::InPlace {
                file: std::fs::OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .map_err(err)?,
                path: p,
            },
            io::atomic::Destination::Replace(p) => ReportSink::File { tmp: None, path: p },
        })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), io::atomic::WriteError> {
        let (path, result) = match self {
            ReportSink::Stdout => return write_atomic(&Target::Stdout, bytes),
            ReportSink::InPlace { path, file } => (path, file.write_all(bytes)),
            ReportSink::File { path, tmp } => {
                let result = match tmp {
                    Some(t) => t.write_all(bytes),
                    None => io::atomic::TempFile::beside(path)
                        .and_then(|t| tmp.insert(t).write_all(bytes)),
                };
                (path, result)
            }
        };
        result.map_err(|source| io::atomic::WriteError {
            path: path.display().to_string(),
            source,
        })
    }

    fn finish(self) -> Result<(), io::atomic::WriteError> {
        match self {
            ReportSink::File {
                path,
                tmp: Some(tmp),
            } => tmp.publish(&path).map_err(|source| io::atomic::WriteError {
                path: path.display().to_string(),
                source,
            }),
            ReportSink::File { path, tmp: None } => write_atomic(&Target::Path(path), b""),
            _ => Ok(()),
        }
    }
}

/// One line per view for stderr.
pub fn summary_line(input: &str, o: &ViewOutcome) -> String {
    let name = o
        .view
        .name
        .as_deref()
        .map_or_else(String::new, |n| format!(" [{n}]"));
    let mut classes = [0usize; 3];
    for h in &o.holes {
        classes[class_index(h.classification.class)] += 1;
    }
    let islands: usize = o.holes.iter().map(|h| h.hole.islands.len()).sum();
    let t = &o.timings;
    format!(
        "{input}{name}: {}, {}, {} ({}, {}, {} unclassified), {}, {}, {:.2} s",
        counted(o.view.points.len(), "point"),
        counted(o.mesh.triangles, "triangle"),
        counted(o.holes.len(), "hole"),
        counted(classes[0], "artifact"),
        counted(classes[1], "opening"),
        classes[2],
        counted(o.detection.borders.len(), "border"),
        counted(islands, "island"),
        t.read + t.triangulate + t.detect + t.characterize
    )
}

fn class_index(c: Class) -> usize {
    match c {
        Class::Artifact => 0,
        Class::Opening => 1,
        Class::Unclassified => 2,
    }
}

/// Finishes one input: writes its PLY files (named `out_name`, its
/// [`output_names`] entry) and returns its report bytes, or the error line.
fn finish_file(
    job: &Job,
    file: usize,
    out_name: &str,
    slot: FileSlot,
    sink: &mut Sink<'_>,
) -> Result<(), RunError> {
    let input = job.inputs[file].display_name();
    let several = job.inputs.len() > 1;
    let written = {
        let _working = isolate::working_on(&input);
        isolate::catch("write", || {
            isolate::inject("write");
            let outcome: Result<Vec<ViewOutcome>, String> = match slot.failed {
                Some(e) => Err(e),
                None => Ok(slot
                    .views
                    .into_values()
                    .filter_map(|v| {
                        let results = v.results.into_iter().flatten().collect();
                        v.detected.map(|d| assemble(d, results))
                    })
                    .collect()),
            };
            outcome.and_then(|mut views| {
                if job.config.fill.mesh {
                    for o in views.iter_mut() {
                        o.mesh_fill = Some(crate::fill::mesh::fill_mesh(o));
                    }
                }
                // Write every PLY and PNG first (to temporary files beside their targets),
                // and make them visible only when all succeeded, so that a failure leaves no
                // file behind.
                let mut staged = Vec::new();
                let mut fills = Vec::new();
                for (k, o) in views.iter().enumerate() {
                    let target = |dest: Option<&PlyOutput>, kind: &OutputKind| {
                        job.output_target(dest, kind, out_name, o.view.name.as_deref(), views.len())
                            .map_err(|e| format!("{input}: {e}"))
                    };
                    if let Some(t) = target(job.ply.as_ref(), &PLY)? {
                        let options = crate::io::annotated_ply::PlyOptions {
                            ascii: job.ascii,
                            scalar_prefix: job.scalar_prefix,
                        };
                        let mut fill = |w: &mut dyn std::io::Write| {
                            crate::io::annotated_ply::write_to(o, &options, w)
                        };
                        staged.push(stage(&t, &mut fill).map_err(|e| e.to_string())?);
                    }
                    if let Some(t) = target(job.png.as_ref(), &PNG)? {
                        let title = match &o.view.name {
                            Some(n) => format!("{input} [{n}]"),
                            None => input.clone(),
                        };
                        let params = crate::render::overlay::Params {
                            title: Some(title),
                            ..Default::default()
                        };
                        let png = crate::render::overlay::png(o, &params);
                        let png = png.map_err(|e| format!("{input}: {e}"))?;
                        let mut fill = |w: &mut dyn std::io::Write| w.write_all(&png);
                        staged.push(stage(&t, &mut fill).map_err(|e| e.to_string())?);
                    }
                    if let Some((s, fill)) =
                        stage_fill(job, file, o).map_err(|e| format!("{input}: {e}"))?
                    {
                        staged.push(s);
                        fills.push((k, fill));
                    }
                }
                for (k, fill) in fills {
                    views[k].fill = Some(fill);
                }
                for s in staged {
                    s.commit().map_err(|e| e.to_string())?;
                }
                Ok(views)
            })
        })
        .unwrap_or_else(|e| Err(format!("{input}: {e}")))
    };
    sink.summary.files += 1;
    match written {
        Ok(views) => {
            for o in &views {
                (sink.log)(Event::Line(&summary_line(&input, o)));
                if job.explain {
                    for h in &o.holes {
                        (sink.log)(Event::Line(&h.explanation_line()));
                    }
                }
                sink.summary.views += 1;
                sink.summary.holes += o.holes.len();
                for h in &o.holes {
                    sink.summary.by_class[class_index(h.classification.class)] += 1;
                    if h.class_source == crate::outcome::ClassSource::Evidence {
                        sink.summary.verdicts.push(VerdictRow {
                            input: input.clone(),
                            view: o.view.name.clone(),
                            hole: h.hole.id,
                            class: h.classification.class,
                        });
                    }
                }
            }
            if let Some(r) = &mut sink.report {
                r.write(&crate::io::report::encode(
                    &input,
                    &job.config,
                    &views,
                    job.timings,
                    job.report.as_ref().is_some_and(io::report::pretty_for),
                ))?;
            }
        }
        Err(e) => {
            (sink.log)(Event::Line(&format!("error: {e}")));
            sink.summary.failed += 1;
            if let (Some(r), true) = (&mut sink.report, several) {
                r.write(&crate::io::report::encode_failure(&input, &e))?;
            }
        }
    }
    Ok(())
}

/// Repairs input `file`'s depth image (`--fill`) into a staged file.
fn stage_fill(
    job: &Job,
    file: usize,
    o: &ViewOutcome,
) -> Result<Option<(io::atomic::Staged, crate::outcome::FillOutcome)>, String> {
    let Some(path) = job.fill_target(file) else {
        return Ok(None);
    };
    let (Some(source), Some(fill)) = (&o.view.depth, crate::fill::fill_view(o, &job.config.fill))
    else {
        return Err(
            "--fill repairs depth images (PNG, PGM, TIFF, .npy, EXR), not point clouds or meshes"
                .into(),
        );
    };
    let (samples, written) = source.repaired(&fill.values);
    let bytes = source
        .encode(samples)
        .map_err(|e| format!("cannot write the repaired depth image: {e}"))?;
    let mut write = |w: &mut dyn std::io::Write| w.write_all(&bytes);
    let staged = stage(&Target::Path(path.clone()), &mut write).map_err(|e| e.to_string())?;
    let outcome = crate::outcome::FillOutcome {
        file: path.display().to_string(),
        filled: written,
        regions: fill.regions,
    };
    Ok(Some((staged, outcome)))
}

fn reader(inputs: Vec<Input>, config: Config, tx: Sender<ToDetect>) {
    for (file, input) in inputs.iter().enumerate() {
        let t0 = ThreadTime::now();
        let name = input.display_name();
        let _working = isolate::working_on(&name);
        let read = isolate::catch("read", || {
            isolate::inject("read");
            io::read_views(input, &config.read)
        });
        let msg = match read {
            Err(e) => vec![ToDetect::Failed {
                file,
                error: format!("{name}: {e}"),
            }],
            Ok(Err(e)) => vec![ToDetect::Failed {
                file,
                error: e.to_string(),
            }],
            Ok(Ok(views)) if views.is_empty() => vec![ToDetect::Failed {
                file,
                error: format!("{name}: no view in the file"),
            }],
            Ok(Ok(views)) => {
                let count = views.len();
                let read_seconds = t0.elapsed();
                views
                    .into_iter()
                    .enumerate()
                    .map(|(index, view)| ToDetect::View {
                        file,
                        index,
                        count,
                        view: Box::new(view),
                        read_seconds,
                    })
                    .collect()
            }
        };
        for m in msg {
            if tx.send(m).is_err() {
                return;
            }
        }
    }
}

/// A detection worker. `parallel`: index each view's surface on two threads
/// (several jobs: the characterization workers are idle until contours arrive).
fn detector(
    inputs: Arc<Vec<Input>>,
    config: Arc<Config>,
    evidence: Option<Arc<crate::evidence::Plan>>,
    rx: Receiver<ToDetect>,
    jobs_tx: Sender<ContourJob>,
    out: Sender<ToCollect>,
    parallel: bool,
) {
    for msg in rx {
        let sent = match msg {
            ToDetect::Failed { file, error } => out.send(ToCollect::Failed { file, error }).is_ok(),
            ToDetect::View {
                file,
                index,
                count,
                view,
                read_seconds,
            } => {
                let name = view.name.clone();
                let input = inputs[file].display_name();
                let _working = isolate::working_on(&input);
                let detected = isolate::catch("detect", || {
                    isolate::inject("detect");
                    detect_stage(*view, &config, read_seconds, parallel).map_err(|e| e.to_string())
                });
                match detected.unwrap_or_else(|e| Err(e.to_string())) {
                    Err(e) => {
                        let view = name.map_or_else(String::new, |n| format!(" [{n}]"));
                        out.send(ToCollect::Failed {
                            file,
                            error: format!("{input}{view}: {e}"),
                        })
                        .is_ok()
                    }
                    Ok(mut d) => {
                        if let Some(plan) = &evidence {
                            crate::stages::evidence_stage(&mut d, plan, file, &config);
                        }
                        let detected = Arc::new(d);
                        let holes = detected.detection.holes.len();
                        let mut ok = true;
                        for hole in 0..holes {
                            let job = ContourJob {
                                file,
                                view: index,
                                hole,
                                shared: Arc::clone(&detected),
                            };
                            ok &= jobs_tx.send(job).is_ok();
                        }
                        // Sent last and by move: once every hole result is in, the
                        // collector holds the only reference.
                        ok && out
                            .send(ToCollect::View {
                                file,
                                index,
                                count,
                                detected,
                            })
                            .is_ok()
                    }
                }
            }
        };
        if !sent {
            return;
        }
    }
}

fn characterizer(
    inputs: Arc<Vec<Input>>,
    config: Arc<Config>,
    rx: Receiver<ContourJob>,
    out: Sender<ToCollect>,
) {
    for job in rx {
        let input = inputs[job.file].display_name();
        let _working = isolate::working_on(&input);
        let result = isolate::catch("characterize", || {
            isolate::inject("characterize");
            Box::new(characterize_stage(&job.shared, job.hole, &config))
        });
        let (file, view, hole) = (job.file, job.view, job.hole);
        drop(job);
        let msg = match result {
            Ok(result) => ToCollect::Hole {
                file,
                view,
                hole,
                result,
            },
            Err(e) => ToCollect::Failed {
                file,
                error: format!("{input}: {e}"),
            },
        };
        if out.send(msg).is_err() {
            return;
        }
    }
}

/// Runs a whole job. Summary lines, per-input errors and progress go to `log`,
/// in input order. Returns what was done; per-input failures are counted, not
/// returned.
pub fn run(job: &Job, log: &mut dyn FnMut(Event<'_>)) -> Result<RunSummary, RunError> {
    job.check_outputs()?;
    let names = output_names(&job.inputs);
    for dest in [&job.ply, &job.png, &job.fill] {
        if let Some(PlyOutput::Dir(d)) = dest {
            std::fs::create_dir_all(d).map_err(|source| io::atomic::WriteError {
                path: d.display().to_string(),
                source,
            })?;
        }
    }
    job.probe_output_folders()?;
    let jobs = job.jobs.max(1);
    let (view_tx, view_rx) = bounded::<ToDetect>(CAPACITY);
    let (contour_tx, contour_rx) = bounded::<ContourJob>(CAPACITY * jobs);
    let (collect_tx, collect_rx) = bounded::<ToCollect>(CAPACITY * jobs);
    let inputs = Arc::new(job.inputs.clone());
    let config = Arc::new(job.config.clone());

    let mut sink = Sink {
        report: None,
        log,
        summary: RunSummary::default(),
    };
    let mut report_error = None;
    std::thread::scope(|scope| {
        {
            let (inputs, config) = (job.inputs.clone(), job.config.clone());
            scope.spawn(move || reader(inputs, config, view_tx));
        }
        for _ in 0..jobs {
            let (inputs, config) = (Arc::clone(&inputs), Arc::clone(&config));
            let (rx, jtx, out) = (view_rx.clone(), contour_tx.clone(), collect_tx.clone());
            let evidence = job.evidence.clone();
            scope.spawn(move || detector(inputs, config, evidence, rx, jtx, out, jobs > 1));
        }
        for _ in 0..jobs {
            let (inputs, config) = (Arc::clone(&inputs), Arc::clone(&config));
            let (rx, out) = (contour_rx.clone(), collect_tx.clone());
            scope.spawn(move || characterizer(inputs, config, rx, out));
        }
        drop((view_rx, contour_tx, contour_rx, collect_tx));

        if let Some(t) = &job.report {
            match ReportSink::open(t) {
                Ok(r) => sink.report = Some(r),
                Err(e) => report_error = Some(RunError::Write(e)),
            }
        }
        // Owned by this closure: should the collector panic, the receiver is
        // dropped while unwinding, so no worker stays blocked on a full channel.
        let collect_rx = collect_rx;
        let mut files: BTreeMap<usize, FileSlot> = BTreeMap::new();
        let mut next = 0usize;
        for msg in collect_rx.iter() {
            let file = match &msg {
                ToCollect::Failed { file, .. }
                | ToCollect::View { file, .. }
                | ToCollect::Hole { file, .. } => *file,
            };
            // Late messages of an input already finished (one of its views failed).
            if file < next {
                continue;
            }
            match msg {
                ToCollect::Failed { file, error } => {
                    let slot = files.entry(file).or_default();
                    slot.failed.get_or_insert(error);
                }
                ToCollect::View {
                    file,
                    index,
                    count,
                    detected,
                } => {
                    let slot = files.entry(file).or_default();
                    slot.count = Some(count);
                    let v = slot.views.entry(index).or_insert_with(ViewSlot::new);
                    let holes = detected.detection.holes.len();
                    v.results.resize_with(holes, || None);
                    let arrived = v.results.iter().filter(|r| r.is_some()).count();
                    v.pending = holes - arrived;
                    v.detected = Some(detected);
                }
                ToCollect::Hole {
                    file,
                    view,
                    hole,
                    result,
                } => {
                    let slot = files.entry(file).or_default();
                    let v = slot.views.entry(view).or_insert_with(ViewSlot::new);
                    if v.results.len() <= hole {
                        v.results.resize_with(hole + 1, || None);
                    }
                    v.results[hole] = Some(*result);
                    if v.detected.is_some() {
                        v.pending -= 1;
                    }
                }
            }
            // Emit every finished input in order.
            while files.get(&next).is_some_and(FileSlot::done) {
                let slot = files.remove(&next).unwrap_or_default();
                if report_error.is_none()
                    && let Err(e) = finish_file(job, next, &names[next], slot, &mut sink)
                {
                    report_error = Some(e);
                }
                next += 1;
                (sink.log)(Event::InputDone {
                    done: next,
                    total: job.inputs.len(),
                });
            }
        }
    });
    if let Some(e) = report_error {
        return Err(e);
    }
    let summary = sink.summary.clone();
    // A single input that failed leaves no report behind.
    let keep = !(job.inputs.len() == 1 && summary.failed == 1);
    if let Some(r) = sink.report.take()
        && keep
    {
        r.finish()?;
    }
    Ok(summary)
}
