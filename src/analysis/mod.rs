//! What a finished dataset or a pair of paths says: statistics, the `analyze` report
//! (partial correlations, comfort critical speeds, MSI against riding time, road holding,
//! the linear model's limits, Sobol' indices and percentiles over a design), validation
//! of one evaluator against another, and the calibration of parameters to targets (`fit`).

pub mod analyze;
pub mod fit;
pub(crate) mod holding;
pub(crate) mod nonlinear;
pub(crate) mod population;
pub(crate) mod series;
pub(crate) mod sobol;
pub(crate) mod stats;
pub(crate) mod summary;
pub mod targets;
pub mod validate;
