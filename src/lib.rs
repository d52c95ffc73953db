//! # lacuna
//!
//! Finds the holes in raw range-scanner data and tells acquisition artifacts
//! (occlusion shadows, dropouts: to be repaired) from genuine openings of the
//! object (to be kept), after Sanchez, Branch and Atencio, "A Metric for Automatic
//! Hole Characterization".
//!
//! Data flows one way: files -> [`view::RangeView`] -> triangulation ->
//! holes -> features -> classes -> files.
//!
//! # Start here
//!
//! [`Finder`] is the library in a few calls ([`api`]): build a [`Config`], read a
//! view (or make one from a depth image in memory), take its holes with their
//! classes.
//!
//! ```
//! let finder = lacuna::Finder::new(lacuna::Config::default())?;
//! for view in finder.read("data/dragonStandRight_48.ply")? {
//!     for hole in finder.holes(view)? {
//!         println!("hole {}: {} ({:?})", hole.id, hole.class.name(), hole.score);
//!     }
//! }
//! # Ok::<(), lacuna::Error>(())
//! ```
//!
//! The modules below are the stages themselves, each a plain function over plain
//! data with a `Params` struct (docs/ARCHITECTURE.md).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod api;
pub mod batch;
pub mod calibrate;
pub mod characterize;
pub mod choice;
pub mod classify;
pub mod config;
pub mod cpu_time;
pub mod detect;
pub mod eval;
pub mod evidence;
pub mod fill;
pub mod geom;
pub mod holes;
pub mod io;
pub mod isolate;
pub mod mesh;
pub mod model;
pub mod outcome;
pub mod pipeline;
pub mod plan;
pub mod pose;
pub mod render;
pub mod stages;
pub mod synth;
pub mod view;

pub use api::{Error, Finder, FoundHole};
pub use config::Config;
pub use outcome::{Class, ViewOutcome};
