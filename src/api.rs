//! The library in a few calls, for programs that embed lacuna instead of running
//! the binary: build a [`Config`], make a [`Finder`] of it, give it views (read
//! from files, or made from a depth image already in memory), and take the holes
//! with their classes.
//!
//! ```
//! use lacuna::{Class, Config, Finder};
//!
//! // The shipped defaults, with one parameter changed as `--min-contour 16` would.
//! let mut config = Config::default();
//! config.detect.holes.min_contour = 16;
//! let finder = Finder::new(config)?;
//!
//! // One view: the Stanford dragon range scan shipped in data/.
//! let view = finder.read("data/dragonStandRight_48.ply")?.remove(0);
//! let holes = finder.holes(view)?;
//! assert_eq!(holes.len(), 2);
//! for h in &holes {
//!     // Both are occlusion shadows between the dragon's coils.
//!     assert_eq!(h.class, Class::Artifact);
//!     assert!(h.score.is_some_and(|s| s > 0.5));
//!     assert!(h.contour.len() >= 16 && h.pixels.is_some());
//! }
//! # Ok::<(), lacuna::Error>(())
//! ```
//!
//! The whole result of a view (the kept surface, borders, every feature and the
//! model's explanation) is [`Finder::run`]'s [`ViewOutcome`]; the writers of the
//! binary take it as it is ([`crate::io::report`], [`crate::io::annotated_ply`],
//! [`crate::render::overlay`]). Batches with threads and output files are
//! [`crate::pipeline::run`]'s business; a [`Finder`] is `Sync`, so callers with
//! their own threads can share one.

use std::path::Path;

use thiserror::Error;

use crate::config::{Config, ConfigError};
use crate::io::depth::{self, DepthImage, Layout, Samples};
use crate::io::intrinsics::IntrinsicsError;
use crate::io::{Input, ReadError};
use crate::mesh::TriangulateError;
use crate::model::ModelError;
use crate::outcome::{Class, ViewOutcome};
use crate::view::{InputKind, P3, RangeView};

/// Why a [`Finder`] could not be made or could not process a view. `Display` is
/// one line; read and triangulation errors name the input.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter out of its range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The intrinsics file of `read.intrinsics` could not be used.
    #[error(transparent)]
    Intrinsics(#[from] IntrinsicsError),
    /// The model file of `classify.model` could not be used.
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// An input could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A view could not be triangulated.
    #[error("{name}: {source}")]
    Triangulate {
        /// The input (or view) name.
        name: String,
        /// What went wrong.
        source: TriangulateError,
    },
}

/// A configured hole finder: a validated [`Config`] with its model and
/// intrinsics files loaded.
#[derive(Debug, Clone)]
pub struct Finder {
    config: Config,
}

/// One hole of a view, summed up: what most callers want from
/// [`Finder::holes`]. The full record is [`crate::outcome::HoleOutcome`].
#[derive(Debug, Clone, PartialEq)]
pub struct FoundHole {
    /// Id within the view (as in the report and the annotated PLY).
    pub id: u32,
    /// Artifact (to be repaired), opening (to be kept) or unclassified.
    pub class: Class,
    /// The number the class threshold is applied to (higher means artifact): the
    /// model's artifact probability, or the paper's irregularity with
    /// `--profile paper`. `None` when unclassified.
    pub score: Option<f64>,
    /// Why the hole is unclassified.
    pub reason: Option<String>,
    /// The contour, in order, as 3D points of the view.
    pub contour: Vec<P3>,
    /// The contour as `[column, row]` pixels, for organized views.
    pub pixels: Option<Vec<[u32; 2]>>,
    /// Islands of surface inside the hole.
    pub islands: usize,
    /// 3D length of the contour, scene units.
    pub perimeter: f64,
    /// Area the contour spans (magnitude of its vector area), scene units squared.
    pub area: f64,
}

impl FoundHole {
    /// The holes of a processed view, by id.
    pub fn of(outcome: &ViewOutcome) -> Vec<FoundHole> {
        let points = &outcome.view.points;
        let grid = outcome.view.grid.as_ref();
        outcome
            .holes
            .iter()
            .map(|h| {
                let c = &h.classification;
                FoundHole {
                    id: h.hole.id,
                    class: c.class,
                    score: c.score,
                    reason: c.reason.clone(),
                    contour: h.hole.contour.iter().map(|&i| points[i as usize]).collect(),
                    pixels: grid.map(|g| {
                        h.hole
                            .contour
                            .iter()
                            .map(|&i| g.pixels[i as usize])
                            .collect()
                    }),
                    islands: h.hole.islands.len(),
                    perimeter: h.hole.perimeter,
                    area: h.hole.area,
                }
            })
            .collect()
    }
}

impl Finder {
    /// A finder with `config`: its ranges checked, the model file
    /// (`classify.model`) and the intrinsics file (`read.intrinsics`) read once.
    pub fn new(mut config: Config) -> Result<Finder, Error> {
        config.read.load_intrinsics()?;
        config.classify.load_model()?;
        config.validate()?;
        Ok(Finder { config })
    }

    /// The configuration in force (a valid `--config` file when serialized).
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Every range view of the file at `path` (any format `lacuna detect`
    /// reads, told by its first bytes), with the config's reading parameters.
    pub fn read(&self, path: impl AsRef<Path>) -> Result<Vec<RangeView>, Error> {
        let input = Input::Path(path.as_ref().to_path_buf());
        Ok(crate::io::read_views(&input, &self.config.read)?)
    }

    /// A depth image held in memory (e.g. a frame from a camera driver) as an
    /// organized view, decoded like a depth-image file: the config's
    /// `read.sensor`, `read.depth_scale`, `read.invalid`, `read.max_depth`,
    /// `read.depth` and intrinsics apply. Integer samples are millimetres by
    /// default, float samples metres. `name` is used in messages.
    ///
    /// ```
    /// use lacuna::io::depth::{DepthImage, Samples};
    /// use lacuna::{Class, Config, Finder};
    ///
    /// // A wall 2 m away, 160 x 120 pixels, with a 12-pixel disk without returns.
    /// let (w, h) = (160u32, 120u32);
    /// let samples = (0..w * h)
    ///     .map(|i| {
    ///         let (u, v) = (f64::from(i % w), f64::from(i / w));
    ///         if (u - 80.0).hypot(v - 60.0) < 12.0 { 0 } else { 2000 }
    ///     })
    ///     .collect();
    /// let image = DepthImage { width: w, height: h, samples: Samples::U16(samples) };
    ///
    /// let finder = Finder::new(Config::default())?;
    /// let view = finder.depth_view("frame 0", image)?;
    /// assert_eq!(view.grid.as_ref().map(|g| g.pixels.len()), Some(19200 - 437));
    /// let holes = finder.holes(view)?;
    /// assert_eq!(holes.len(), 1);
    /// assert_ne!(holes[0].class, Class::Unclassified);
    /// # Ok::<(), lacuna::Error>(())
    /// ```
    pub fn depth_view(&self, name: &str, image: DepthImage) -> Result<RangeView, Error> {
        let descr = match &image.samples {
            Samples::U16(_) => "<u2",
            Samples::F32(_) => "<f4",
            Samples::F64(_) => "<f8",
        };
        let layout = Layout::Npy {
            descr: descr.to_string(),
            fortran_order: false,
        };
        Ok(depth::to_view(
            name,
            InputKind::Npy,
            image,
            layout,
            &self.config.read,
        )?)
    }

    /// Every stage on one view (triangulation, holes, characterization, class),
    /// on the calling thread.
    pub fn run(&self, view: RangeView) -> Result<ViewOutcome, Error> {
        let name = view.name.clone().unwrap_or_else(|| "view".to_string());
        crate::stages::process_view(view, &self.config)
            .map_err(|source| Error::Triangulate { name, source })
    }

    /// The holes of one view with their classes ([`Finder::run`], summed up).
    pub fn holes(&self, view: RangeView) -> Result<Vec<FoundHole>, Error> {
        Ok(FoundHole::of(&self.run(view)?))
    }

    /// Every view of the file at `path`, processed.
    pub fn run_file(&self, path: impl AsRef<Path>) -> Result<Vec<ViewOutcome>, Error> {
        let name = path.as_ref().display().to_string();
        self.read(path)?
            .into_iter()
            .map(|view| {
                let name = match &view.name {
                    Some(v) => format!("{name} ({v})"),
                    None => name.clone(),
                };
                crate::stages::process_view(view, &self.config)
                    .map_err(|source| Error::Triangulate { name, source })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let mut c = Config::default();
        c.read.hfov = 200.0;
        let e = Finder::new(c).unwrap_err();
        assert!(e.to_string().contains("read.hfov"), "{e}");
        let mut c = Config::default();
        c.classify.model = Some("/nonexistent/model.json".into());
        let e = Finder::new(c).unwrap_err();
        assert!(matches!(e, Error::Model(_)), "{e}");
    }

    #[test]
    fn a_missing_file_is_named() {
        let f = Finder::new(Config::default()).unwrap();
        let e = f.read("/nonexistent/scan.ply").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/scan.ply"), "{e}");
    }

    #[test]
    fn found_holes_match_the_outcome() {
        use crate::synth::fixtures::{Gap, PlaneGrid, plane_grid};
        // A ring-shaped gap: one hole with an island.
        let (center, inner, outer) = ([0.4, 0.4], 0.05, 0.15);
        let gaps = vec![Gap::Ring {
            center,
            inner,
            outer,
        }];
        let view = plane_grid(&PlaneGrid {
            organized: true,
            gaps,
            ..PlaneGrid::default()
        });
        let f = Finder::new(Config::default()).unwrap();
        let o = f.run(view).unwrap();
        let found = FoundHole::of(&o);
        assert_eq!(found.len(), 1);
        for (h, o) in found.iter().zip(&o.holes) {
            assert_eq!(h.id, o.hole.id);
            assert_eq!(h.class, o.classification.class);
            assert_eq!(h.contour.len(), o.hole.contour.len());
            assert_eq!(h.pixels.as_ref().map(Vec::len), Some(h.contour.len()));
            assert_eq!(h.perimeter, o.hole.perimeter);
        }
        assert_eq!(found.iter().map(|h| h.islands).sum::<usize>(), 1);
    }
}
