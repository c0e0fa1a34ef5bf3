//! What a finished dataset or a pair of paths says: statistics, the `analyze` report
//! (partial correlations, comfort critical speeds, MSI against riding time), and validation
//! of one evaluator against another.

pub mod analyze;
pub mod stats;
pub mod validate;
