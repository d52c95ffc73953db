//! # lacuna
//!
//! Finds the holes in raw range-scanner data and tells acquisition artifacts
//! (occlusion shadows, dropouts: to be repaired) from genuine openings of the
//! object (to be kept), after Sanchez, Branch and Atencio, "A Metric for Automatic
//! Hole Characterization".
//!
//! Data flows one way: files -> [`view::RangeView`] -> triangulation ->
//! holes -> features -> classes -> files.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod batch;
pub mod calibrate;
pub mod characterize;
pub mod choice;
pub mod classify;
pub mod config;
pub mod cpu_time;
pub mod detect;
pub mod eval;
pub mod geom;
pub mod holes;
pub mod io;
pub mod isolate;
pub mod mesh;
pub mod model;
pub mod outcome;
pub mod pipeline;
pub mod plan;
pub mod render;
pub mod stages;
pub mod synth;
pub mod view;
