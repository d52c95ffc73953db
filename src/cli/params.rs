//! The parameter flags of `detect`, one struct per stage, each converting into
//! that stage's `Params`; [`ParamArgs`] composes them into a validated
//! [`Config`].
//!
//! To add a parameter: add its field to the library's `Params` (with its
//! `Default`), then one entry in the matching table below: doc comment (the help
//! text, ending in `[default: ...]`, or `help = dflt(..)` from the `Default`), the
//! field, and the statement that sets it.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use lacuna::config::Config;
use lacuna::holes::Outer;
use lacuna::io::{DepthKind, Returns, SplitBy};
use lacuna::{characterize, classify, detect, evidence, fill, io};

use super::{
    dflt, dflt_opt, number_or_off, parse_choice, parse_flag, parse_numbers, parse_viewpoint,
    parse_xyz, stage_args,
};

fn defaults() -> Config {
    Config::default()
}

stage_args! {
    /// Readers: [`io::ReadParams`].
    #[command(next_help_heading = "Input")]
    pub struct ReadArgs => io::ReadParams {
        /// EXR depth channel [default: the first of Z, depth, Y, R that exists].
        #[arg(long)]
        channel: Option<String> => |p, v| p.channel = Some(v),

        /// EXR part, by name or index [default: the first part with the channel].
        #[arg(long)]
        part: Option<String> => |p, v| p.part = Some(v),

        #[arg(long, value_name = "planar|radial",
              help = dflt("depth-image convention: along the optical axis or along the ray", "planar"))]
        depth: Option<String> => |p, v| p.depth = match v.as_str() {
            "planar" => DepthKind::Planar,
            "radial" => DepthKind::Radial,
            other => bail!("--depth takes planar or radial, got '{other}'"),
        },

        /// Depth images: depths above this (metres) are invalid [default: none].
        #[arg(long, value_name = "Z")]
        max_depth: Option<f64> => |p, v| p.max_depth = Some(v),

        /// Depth images: metres = value / S [default: the --sensor preset's, else
        /// 1000 for integer images (PNG), 1 for float images (EXR)].
        #[arg(long, value_name = "S")]
        depth_scale: Option<f64> => |p, v| p.depth_scale = Some(v),

        /// Depth images: the sensor's convention: tum (/5000), redwood, realsense,
        /// kinect (/1000), sun ((d>>3)|(d<<13), /1000), nyu-raw (351.3/(1092.5-d),
        /// 2047 invalid), kitti (/256), 7scenes (/1000, 65535 invalid) [default: none].
        #[arg(long, value_name = "NAME")]
        sensor: Option<String> => |p, v| p.sensor = Some(parse_flag("sensor", &v)?),

        /// Depth images: raw values that mean "no reading", comma-separated, besides
        /// 0 and non-finite values (e.g. 65535) [default: none].
        #[arg(long, value_name = "V[,V...]")]
        invalid: Option<String> => |p, v| p.invalid = parse_numbers("invalid", &v)?,

        /// 16-bit PGM byte order: big (the netpbm spec) or little (NYU Depth V2)
        /// [default: detected from the data].
        #[arg(long, value_name = "big|little")]
        byte_order: Option<String> => |p, v| p.byte_order = Some(parse_flag("byte-order", &v)?),

        /// Depth images: intrinsics file: Open3D PinholeCameraIntrinsic JSON, ROS
        /// camera_info YAML, COLMAP cameras.txt (PINHOLE, SIMPLE_PINHOLE) or a plain
        /// 3x3 matrix; --fx --fy --cx --cy override its values [default: none].
        #[arg(long, value_name = "FILE")]
        intrinsics: Option<PathBuf> => |p, v| {
            p.intrinsics = Some(v.display().to_string());
            p.loaded_intrinsics = None;
        },

        #[arg(long, value_name = "DEG",
              help = dflt("horizontal field of view for default intrinsics, degrees", defaults().read.hfov))]
        hfov: Option<f64> => |p, v| p.hfov = v,

        /// Focal length along u, pixels [default: the --intrinsics file's, else
        /// (W/2)/tan(hfov/2)].
        #[arg(long)]
        fx: Option<f64> => |p, v| p.fx = Some(v),

        /// Focal length along v, pixels [default: the --intrinsics file's, else fx
        /// from hfov].
        #[arg(long)]
        fy: Option<f64> => |p, v| p.fy = Some(v),

        /// Principal point column, pixels [default: the --intrinsics file's, else
        /// (W-1)/2].
        #[arg(long)]
        cx: Option<f64> => |p, v| p.cx = Some(v),

        /// Principal point row, pixels [default: the --intrinsics file's, else
        /// (H-1)/2].
        #[arg(long)]
        cy: Option<f64> => |p, v| p.cy = Some(v),

        /// LAS/LAZ: one view per file (`none`) or per point source id (`source`)
        /// [default: none].
        #[arg(long, value_name = "none|source")]
        split_by: Option<String> => |p, v| p.split_by = match v.as_str() {
            "none" => SplitBy::None,
            "source" => SplitBy::Source,
            other => bail!("--split-by takes none or source, got '{other}'"),
        },

        /// LAS/LAZ: read every return (`all`) or only each pulse's first (`first`:
        /// the surface seen, without returns from inside vegetation) [default: all].
        #[arg(long, value_name = "all|first")]
        returns: Option<String> => |p, v| p.returns = match v.as_str() {
            "all" => Returns::All,
            "first" => Returns::First,
            other => bail!("--returns takes all or first, got '{other}'"),
        },

        /// Sensor position X,Y,Z for point inputs [default: the origin; assumed far
        /// along the mean surface normal for Stanford range grids].
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        viewpoint: Option<String> => |p, v| p.viewpoint = Some(parse_viewpoint(&v)?),
    }
}

stage_args! {
    /// Triangulation and hole detection: [`detect::Params`].
    #[command(next_help_heading = "Detection")]
    pub struct DetectionArgs => detect::Params {
        /// Triangulation domain: pixel, perspective, spherical or xy [default: pixel
        /// for EXR and range_grid PLY, perspective for PLY points and meshes, xy for
        /// LAS].
        #[arg(long)]
        projection: Option<String> => |p, v|
            p.triangulate.projection = Some(parse_choice("projection", &v)?),

        /// How the Delaunay triangulation is computed: `grid` (exact fast path: full
        /// pixel cells split directly, spade only around missing pixels; the same
        /// triangles) or `delaunay` (spade on all points) [default: grid for
        /// organized views in the pixel projection, delaunay otherwise].
        #[arg(long, value_name = "grid|delaunay")]
        mesher: Option<String> => |p, v|
            p.triangulate.mesher = Some(parse_choice("mesher", &v)?),

        /// Local spacing h(v) is the k-th shortest incident Delaunay edge, for every
        /// view [default: 2 for pixel grids and meshes; scattered points (PLY
        /// points, LAS/LAZ) use the robust anisotropic spacing instead: the median
        /// Delaunay edge around each point, measured in the edge's own direction].
        #[arg(long)]
        k: Option<usize> => |p, v| p.long_edges.k = Some(v),

        #[arg(long,
              help = dflt("an edge longer than alpha local spacings spans a gap (alpha * min(h(a), h(b)); scattered points: alpha spacings in the edge's direction at both ends)", defaults().detect.long_edges.alpha))]
        alpha: Option<f64> => |p, v| p.long_edges.alpha = v,

        #[arg(long, value_name = "FRACTION|off",
              help = dflt_opt("a relative range difference above this marks a depth discontinuity", defaults().detect.long_edges.depth_jump))]
        depth_jump: Option<String> => |p, v|
            p.long_edges.depth_jump = number_or_off("depth-jump", &v)?,

        #[arg(long,
              help = dflt_opt("xy projection: an absolute height step above this marks a discontinuity", defaults().detect.long_edges.max_step))]
        max_step: Option<f64> => |p, v| p.long_edges.max_step = Some(v),

        #[arg(long,
              help = dflt_opt("an edge longer than this in 3D is too long", defaults().detect.long_edges.max_edge))]
        max_edge: Option<f64> => |p, v| p.long_edges.max_edge = Some(v),

        #[arg(long,
              help = dflt("regions whose contour has fewer points are noise, only counted", defaults().detect.holes.min_contour))]
        min_contour: Option<usize> => |p, v| p.holes.min_contour = v,

        /// Range meshes: `longest` takes the longest boundary loop of each connected
        /// component as its border; `none` makes every loop a hole (complete models)
        /// [default: longest].
        #[arg(long, value_name = "longest|none")]
        outer: Option<String> => |p, v| p.holes.outer = match v.as_str() {
            "longest" => Outer::Longest,
            "none" => Outer::None,
            other => bail!("--outer takes longest or none, got '{other}'"),
        },
    }
}

stage_args! {
    /// Contour characterization: [`characterize::Params`].
    #[command(next_help_heading = "Characterization")]
    pub struct CharacterizeArgs => characterize::Params {
        #[arg(long, help = dflt("derivative window half-width: 2q+1 contour points", defaults().characterize.q))]
        q: Option<usize> => |p, v| p.q = v,

        #[arg(long, value_name = "uniform|gaussian",
              help = dflt("weights of the derivative fit", "uniform"))]
        weights: Option<String> => |p, v| p.weights = parse_choice("weights", &v)?,

        #[arg(long,
              help = dflt("Gaussian weight sigma, fraction of the window's half arc length", defaults().characterize.weight_sigma))]
        weight_sigma: Option<f64> => |p, v| p.weight_sigma = v,

        #[arg(long, value_name = "M",
              help = dflt("history length m of the conditional entropy", defaults().characterize.history))]
        history: Option<usize> => |p, v| p.history = v,

        #[arg(long, value_name = "R",
              help = dflt("bin width (binned) or tolerance (apen, sampen) r, in standard deviations", defaults().characterize.bin_width))]
        bin_width: Option<f64> => |p, v| p.bin_width = v,

        #[arg(long, value_name = "binned|apen|sampen",
              help = dflt("conditional-entropy estimator", "binned"))]
        estimator: Option<String> => |p, v| p.estimator = parse_choice("estimator", &v)?,

        #[arg(long, value_name = "mean_std|median_mad|rank",
              help = dflt("standardization before the estimator", "rank"))]
        standardize: Option<String> => |p, v| p.standardize = parse_choice("standardize", &v)?,

        #[arg(long, value_name = "FACTOR",
              help = dflt("context radius, in median contour spacings", defaults().characterize.context_radius_factor))]
        context_radius: Option<f64> => |p, v| p.context_radius_factor = v,

        #[arg(long, value_name = "K",
              help = dflt("neighbours of the per-point PCA (normals, curvature)", defaults().characterize.pca_neighbours))]
        pca_neighbours: Option<usize> => |p, v| p.pca_neighbours = v,

        #[arg(long,
              help = dflt("region growing: variance limit of the PCA curvature in a cluster", defaults().characterize.beta))]
        beta: Option<f64> => |p, v| p.beta = v,

        #[arg(long, value_name = "FACTOR",
              help = dflt("region growing radius, in median nearest-neighbour distances", defaults().characterize.growth_radius_factor))]
        growth_radius: Option<f64> => |p, v| p.growth_radius_factor = v,

        #[arg(long,
              help = dflt("a cluster bending less than this (radians) is planar, without shape index", defaults().characterize.flatness_tolerance))]
        flatness: Option<f64> => |p, v| p.flatness_tolerance = v,

        #[arg(long,
              help = dflt("clusters with fewer points are dropped", defaults().characterize.min_cluster_size))]
        min_cluster: Option<usize> => |p, v| p.min_cluster_size = v,

        #[arg(long,
              help = dflt("contours with fewer points are unclassified (at least 2q+1 and m+2)", defaults().characterize.min_contour_points))]
        min_points: Option<usize> => |p, v| p.min_contour_points = v,

        /// Depth images: the emitter's position relative to the depth camera, in
        /// camera coordinates (metres; x right, y down): the projector of
        /// structured light (Kinect v1: about 0.075,0,0), the second camera of
        /// stereo; for the shadow cues and --fill [default: an EXR's emitter
        /// attribute, else the --sensor preset's: 7scenes and tum 0.075,0,0;
        /// none for the others].
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        baseline: Option<String> => |p, v| p.baseline = Some(parse_xyz("baseline", &v)?),
    }
}

stage_args! {
    /// Irregularity and class: [`classify::Params`].
    #[command(next_help_heading = "Classification")]
    pub struct ClassifyArgs => classify::Params {
        #[arg(long,
              help = dflt("paper profile: artifact when the irregularity exceeds this (calibrated on the synth benchmark's training scenes; the paper's own is 3.1)", defaults().classify.threshold))]
        threshold: Option<f64> => |p, v| p.threshold = v,

        /// `model`: the logistic classifier over paper features and physical cues;
        /// `paper`: the irregularity against --threshold [default: model].
        #[arg(long, value_name = "model|paper")]
        profile: Option<String> => |p, v| p.profile = parse_choice("profile", &v)?,

        /// Model profile: artifact when the model's score exceeds this, as written
        /// by `calibrate --write-config` [default: the model's own threshold, 0.5
        /// for the built-in model].
        #[arg(long, value_name = "P")]
        model_threshold: Option<f64> => |p, v| p.model_threshold = Some(v),

        /// Model profile: the share of openings expected among the holes (a class
        /// prior in (0, 1); e.g. 0.1 for room-scale RGB-D frames, where nearly
        /// every hole is an artifact) [default: none: the training data's 0.5].
        #[arg(long, value_name = "SHARE")]
        opening_prior: Option<f64> => |p, v| p.opening_prior = Some(v),

        /// Model file for the model profile, as written by `lacuna train`
        /// [default: the built-in model].
        #[arg(long, value_name = "FILE")]
        model: Option<PathBuf> => |p, v| {
            p.model = Some(v.display().to_string());
            p.loaded = None;
        },
    }
}

stage_args! {
    /// Depth-image repair: [`fill::Params`].
    #[command(next_help_heading = "Fill")]
    pub struct FillArgs => fill::Params {
        /// With --fill: also fill the regions whose contour has fewer than
        /// --min-contour points (they are not holes, so neither artifacts nor
        /// openings) [default: false: left invalid].
        #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "true|false")]
        fill_small: Option<bool> => |p, v| p.fill_small = v,

        /// Close the artifact holes of the annotated PLY (--ply) with new
        /// triangles and faired new vertices; openings stay open, the input is
        /// never changed [default: false].
        #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "true|false")]
        fill_mesh: Option<bool> => |p, v| p.mesh = v,
    }
}

stage_args! {
    /// Cross-view evidence (with `--poses`): [`evidence::Params`].
    #[command(next_help_heading = "Evidence (with --poses)")]
    pub struct EvidenceArgs => evidence::Params {
        /// Neighbour views of each view: auto (every other view up to 12 views,
        /// else the views 10, 20 and 40 inputs before and after), all, or
        /// input-order offsets such as 5,15 [default: auto].
        #[arg(long, value_name = "auto|all|N,...")]
        neighbours: Option<String> => |p, v| p.neighbours = match v.as_str() {
            "auto" => evidence::Neighbours::Auto,
            "all" => evidence::Neighbours::All,
            list => evidence::Neighbours::Offsets(
                list.split(',')
                    .map(|t| parse_flag::<usize>("neighbours", t.trim()))
                    .collect::<Result<_>>()?,
            ),
        },

        #[arg(long, value_name = "N",
              help = dflt("ICP iterations refining each neighbour's pose (0: dataset poses as they are)", defaults().evidence.icp_iterations))]
        icp_iterations: Option<usize> => |p, v| p.icp_iterations = v,

        #[arg(long, value_name = "SHARE",
              help = dflt("opening when other views see through this share of the hole's area", defaults().evidence.opening_through))]
        opening_through: Option<f64> => |p, v| p.opening_through = v,

        #[arg(long, value_name = "SHARE",
              help = dflt("artifact when other views measured surface on this share of the hole's area", defaults().evidence.artifact_surface))]
        artifact_surface: Option<f64> => |p, v| p.artifact_surface = v,
    }
}

/// Every parameter of a run: `--config FILE`, then each stage's flags over it.
#[derive(Args, Debug, Clone)]
pub struct ParamArgs {
    /// JSON config file (as written by `calibrate --write-config`); flags given
    /// on the command line override it [default: the built-in defaults].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Reading.
    #[command(flatten)]
    pub read: ReadArgs,
    /// Detection.
    #[command(flatten)]
    pub detect: DetectionArgs,
    /// Characterization.
    #[command(flatten)]
    pub characterize: CharacterizeArgs,
    /// Classification.
    #[command(flatten)]
    pub classify: ClassifyArgs,
    /// Depth-image repair.
    #[command(flatten)]
    pub fill: FillArgs,
    /// Cross-view evidence.
    #[command(flatten)]
    pub evidence: EvidenceArgs,
}

impl ParamArgs {
    /// The config file (or the defaults) with the flags applied, the model
    /// loaded, and every range checked.
    pub fn config(&self) -> Result<Config> {
        let mut c = match &self.config {
            Some(p) => Config::from_file(p)?,
            None => Config::default(),
        };
        self.read.apply(&mut c.read)?;
        c.read.load_intrinsics()?;
        self.detect.apply(&mut c.detect)?;
        self.characterize.apply(&mut c.characterize)?;
        self.classify.apply(&mut c.classify)?;
        self.evidence.apply(&mut c.evidence)?;
        c.classify.load_model()?;
        self.fill.apply(&mut c.fill)?;
        c.validate()?;
        Ok(c)
    }
}
