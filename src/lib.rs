//! ridesweep: how road roughness, speed and riding time shake a seated driver.
//!
//! The pipeline, one module each: [`model`] → [`road`] → [`solve`] → [`metrics`] →
//! [`analysis`] → [`output`], driven by [`scenario`] files and the [`sweep`] runner.

pub mod analysis;
pub mod cli;
pub mod error;
pub mod metrics;
pub mod model;
pub mod output;
pub mod road;
pub mod scenario;
pub mod solve;
pub mod sweep;
