//! Signal-processing tools shared by the road, the metrics and the solvers: the scalar trait
//! both precisions implement (and its four-lane bundle), second-order sections, decimation, the Welch estimator and
//! trapezoid quadrature.
//! Imports nothing of ridesweep above it.

pub mod decimate;
pub mod filter;
pub mod lanes;
pub mod psd;
pub mod quadrature;
pub mod real;
