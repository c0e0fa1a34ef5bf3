//! Signal-processing tools shared by the road, the metrics and the solvers: the scalar trait
//! both precisions implement, second-order sections, decimation and the Welch estimator.
//! Imports nothing of ridesweep above it.

pub mod decimate;
pub mod filter;
pub mod psd;
pub mod real;
