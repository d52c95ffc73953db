//! Characterization of one hole contour (paper sections 3 and 4, SPEC
//! "Characterization"): curve derivatives, torsion and tangent-angle entropies, and
//! the context shape index of the surface around the hole.
//!
//! Every function here is a plain function over plain data; the pipeline calls
//! [`characterize`] once per contour, from a pool of workers.
//!
//! * [`curve`]: weighted least-squares derivatives (eq. 7-10), torsion, tangent angle.
//! * [`entropy`]: conditional entropy estimators (eq. 11-12).
//! * [`context`]: context points, PCA curvature and normals, region growing (eq. 1-3,
//!   Algorithm 1), size-weighted shape index (eq. 5).
//! * [`shape_index`]: quadric fit, principal curvatures, Koenderink's index (eq. 4).
//! * [`cues`]: physical cues beyond the paper (length-normalized entropies, depth
//!   relation across the hole, size, 2D shape, 3D bending), for the classifier.
//! * [`acquisition`]: cues of organized views that hold on real sensors
//!   (continuity across the hole, the emitter's shadow geometry, incidence).
//! * [`surface`]: the kept surface indexed for the neighbourhood queries (k-d
//!   trees, or pixel windows on organized views; the same answers).
//!
//! `docs/ALGORITHM.md` walks through every step and lists where we read the paper
//! differently from its letter.

pub mod acquisition;
pub mod context;
pub mod cues;
pub mod curve;
pub mod entropy;
pub mod shape_index;
pub mod surface;

use serde::{Deserialize, Serialize};

pub use curve::Weights;
pub use entropy::{Estimator, Standardize};
pub use surface::{Domain, Neighbour, Surface};

use crate::view::P3;

/// Parameters of the characterization stage. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Half-width of the derivative window: 2q+1 contour points (default 4).
    pub q: usize,
    /// Weights of the derivative fit (default `uniform`, as in the paper).
    pub weights: Weights,
    /// Gaussian weight sigma, as a fraction of the window's half arc length
    /// (default 0.5; used only with `weights = gaussian`).
    pub weight_sigma: f64,
    /// History length `m` of the conditional entropy (default 2, the paper's).
    pub history: usize,
    /// Bin width (binned) or tolerance (ApEn, SampEn) `r`, in standardized units
    /// (default 0.1, the paper's "10% of the standard deviation").
    pub bin_width: f64,
    /// Conditional-entropy estimator (default `binned`, the paper's, until the
    /// labeled benchmark picks one).
    pub estimator: Estimator,
    /// Standardization before the estimator (default `rank`, chosen on the
    /// labeled benchmark, docs/BENCHMARK.md; `mean_std` is the paper's).
    pub standardize: Standardize,
    /// Context radius as a multiple of the contour's median 3D point spacing
    /// (default 8, SPEC).
    pub context_radius_factor: f64,
    /// Neighbours `k` of the per-point PCA, the point itself included (default 16).
    pub pca_neighbours: usize,
    /// Organized views: half-width of the pixel window whose moments give each
    /// context point's curvature `c` (default 2: 5x5 pixels, chosen with the
    /// depth gate on the validation seeds and the 7-Scenes training frames,
    /// docs/BENCHMARK.md);
    /// 0 takes the `pca_neighbours` nearest instead, as on scattered points.
    pub moment_window: usize,
    /// Organized views: a window pixel enters the moments only when its depth
    /// differs from the context point's by at most this fraction of it
    /// (default 0.02: a window across a depth step measures the step, not the
    /// surface; `None`: every valid pixel of the window).
    pub moment_depth_gate: Option<f64>,
    /// Region growing: a candidate joins a cluster while the variance of the PCA
    /// curvature `c` over the cluster stays below this (default 1e-2, chosen on
    /// the labeled benchmark, docs/BENCHMARK.md: `c` lies in [0, 1/3], and on
    /// noisy range data 1e-3 and below split the context into many small
    /// clusters; 1e-2, 3e-2 and 1e-1 give the same results there).
    pub beta: f64,
    /// Growth radius of the region growing, as a multiple of the median distance
    /// from a context point to its nearest surface neighbour (default 2: reaches
    /// the 8-neighbourhood of a grid and the natural neighbours of scattered points).
    pub growth_radius_factor: f64,
    /// A cluster is planar (no shape index) when `max(|k1|, |k2|)` times its radius
    /// (the bending angle across it, radians) is below this (default 0.05, about
    /// 3 degrees).
    pub flatness_tolerance: f64,
    /// Clusters with fewer points are dropped (default 6, SPEC; also the minimum
    /// that determines a quadric).
    pub min_cluster_size: usize,
    /// Contours with fewer points are unclassified (default 12, the SPEC's
    /// `--min-contour`); the effective minimum is
    /// `max(2q + 1, history + 2, min_contour_points)`.
    pub min_contour_points: usize,
    /// The emitter's position relative to the camera, camera coordinates
    /// (metres): the projector of structured light, the emitter of time of
    /// flight, the second camera of stereo; for the shadow cues of
    /// [`acquisition`] and the fill (default none: an EXR's `emitter`
    /// attribute, else the `--sensor` preset's, if any; the lookup is
    /// `io::depth::emitter`).
    pub baseline: Option<[f64; 3]>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            q: 4,
            weights: Weights::Uniform,
            weight_sigma: 0.5,
            history: 2,
            bin_width: 0.1,
            estimator: Estimator::Binned,
            standardize: Standardize::Rank,
            context_radius_factor: 8.0,
            pca_neighbours: 16,
            moment_window: 2,
            moment_depth_gate: Some(0.02),
            beta: 1e-2,
            growth_radius_factor: 2.0,
            flatness_tolerance: 0.05,
            min_cluster_size: 6,
            min_contour_points: 12,
            baseline: None,
        }
    }
}

impl Params {
    /// The fewest contour points that can be characterized:
    /// `max(2q + 1, history + 2, min_contour_points)`.
    pub fn min_points(&self) -> usize {
        (2 * self.q + 1)
            .max(self.history + 2)
            .max(self.min_contour_points)
    }

    /// The entropy settings these parameters describe.
    pub fn entropy(&self) -> entropy::EntropyConfig {
        entropy::EntropyConfig {
            estimator: self.estimator,
            standardize: self.standardize,
            m: self.history,
            r: self.bin_width,
        }
    }

    /// The derivative weighting these parameters describe.
    pub fn weighting(&self) -> curve::Weighting {
        curve::Weighting {
            weights: self.weights,
            sigma: self.weight_sigma,
        }
    }
}

/// What characterization measured for one contour.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Features {
    /// Conditional entropy of the torsion sequence, `S_tau`.
    pub torsion_entropy: Option<f64>,
    /// Conditional entropy of the tangent-angle sequence, `S_T`.
    pub tangent_entropy: Option<f64>,
    /// Size-weighted context shape index `SI` (eq. 5); `None` when undefined.
    pub shape_index: Option<f64>,
    /// Why the contour could not be characterized (too short, empty context, ...).
    pub reason: Option<String>,
    /// Number of contour points.
    pub contour_points: usize,
    /// Median 3D distance between successive contour points.
    pub median_spacing: f64,
    /// Context radius used (scene units).
    pub context_radius: f64,
    /// Number of surface points in the context.
    pub context_points: usize,
    /// Number of kept clusters (at least `min_cluster_size` points).
    pub clusters: usize,
    /// Number of kept clusters with a shape index (neither planar nor undetermined).
    pub shaped_clusters: usize,
    /// Median absolute torsion along the contour (1/scene units), for diagnosis.
    pub median_abs_torsion: Option<f64>,
    /// The physical cues ([`cues::compute`]; filled by the characterization stage,
    /// which knows the view's 2D domain).
    pub cues: Box<cues::Cues>,
    /// The acquisition cues of organized views ([`acquisition::compute`]; filled
    /// by the characterization stage; all `None` for scattered points and meshes).
    pub acquisition: acquisition::AcquisitionCues,
}

/// The paper's irregularity (eq. 13) `I = |SI| (S_tau + S_T)`, or `S_T` when `SI` is undefined;
/// `None` when an entropy is missing.
///
/// ```
/// use lacuna::characterize::Features;
/// use lacuna::characterize::irregularity;
/// let f = Features { torsion_entropy: Some(1.0), tangent_entropy: Some(2.0),
///                    shape_index: Some(-0.5), ..Features::default() };
/// assert_eq!(irregularity(&f), Some(1.5));
/// let planar = Features { shape_index: None, ..f };
/// assert_eq!(irregularity(&planar), Some(2.0));
/// ```
pub fn irregularity(features: &Features) -> Option<f64> {
    let s_t = features.tangent_entropy?;
    let i = match features.shape_index {
        Some(si) => si.abs() * (features.torsion_entropy? + s_t),
        None => s_t,
    };
    i.is_finite().then_some(i)
}

/// Characterizes one closed contour (`contour[i]` to `contour[i+1]`, cyclic).
///
/// ```
/// use lacuna::characterize::{characterize, Params, Surface};
/// let contour: Vec<[f64; 3]> = (0..60)
///     .map(|i| { let t = i as f64 * std::f64::consts::TAU / 60.0; [t.cos(), t.sin(), 5.0] })
///     .collect();
/// let f = characterize(&contour, &Surface::new(Vec::new()), [0.0; 3], &Params::default());
/// assert!(f.tangent_entropy.is_some());
/// assert!(f.reason.is_some()); // no surface around it
/// ```
pub fn characterize(contour: &[P3], surface: &Surface, viewpoint: P3, params: &Params) -> Features {
    let n = contour.len();
    let mut f = Features {
        contour_points: n,
        ..Features::default()
    };
    if !contour.iter().flatten().all(|v| v.is_finite()) {
        f.reason = Some("contour has non-finite coordinates".into());
        return f;
    }
    let min = params.min_points();
    if n < min {
        f.reason = Some(format!(
            "contour has {n} points; the derivative and entropy windows need at least {min}"
        ));
        return f;
    }
    let derivs = curve::derivatives_cyclic(contour, params.q, params.weighting());
    let tau: Vec<f64> = derivs.iter().map(curve::torsion).collect();
    let theta = curve::tangent_angles(&derivs);
    let cfg = params.entropy();
    f.torsion_entropy = Some(entropy::conditional_entropy(&tau, &cfg));
    f.tangent_entropy = Some(entropy::conditional_entropy(&theta, &cfg));
    let mut abs_tau: Vec<f64> = tau.iter().map(|t| t.abs()).collect();
    abs_tau.sort_by(f64::total_cmp);
    f.median_abs_torsion = abs_tau.get(n / 2).copied();

    let ctx = context::analyze_context(contour, surface, viewpoint, params);
    f.median_spacing = context::median_spacing(contour);
    f.context_radius = ctx.radius;
    f.context_points = ctx.points.len();
    f.clusters = ctx.clusters.len();
    f.shaped_clusters = ctx
        .clusters
        .iter()
        .filter(|c| c.shape_index.is_some())
        .count();
    f.shape_index = ctx.shape_index;
    if ctx.points.is_empty() {
        f.reason = Some(format!(
            "no kept surface points within the context radius {:.3e}",
            ctx.radius
        ));
    }
    f
}
