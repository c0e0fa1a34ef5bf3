//! Signal-processing tools shared by the road, the metrics and the solvers: the scalar trait
//! both precisions implement (and its four-lane bundle), second-order sections, decimation, the Welch estimator and
//! trapezoid quadrature.
//! Imports nothing of ridesweep above it.

pub(crate) mod decimate;
pub mod filter;
pub(crate) mod lanes;
pub(crate) mod psd;
pub(crate) mod quadrature;
pub(crate) mod real;

/// The time paths' tanh, which the shader mirrors (its layout test compares them).
pub use real::{TANH_CLAMP, TANH_DENOMINATOR, TANH_NUMERATOR};
