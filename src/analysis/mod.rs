//! What a finished dataset or a pair of paths says: statistics, the `analyze` report
//! (partial correlations, comfort critical speeds, MSI against riding time, road holding,
//! the linear model's limits, Sobol' indices and percentiles over a design), validation
//! of one evaluator against another, and the calibration of parameters to targets (`fit`).

pub mod analyze;
pub mod fit;
pub mod holding;
pub mod nonlinear;
pub mod population;
pub mod sobol;
pub mod stats;
pub mod summary;
pub mod targets;
pub mod validate;
