//! Generated range views with known truth, for tests, benchmarks and examples.

pub mod fixtures;
