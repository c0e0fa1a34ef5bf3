//! Analysis of a dataset: partial correlations, comfort critical speeds, MSI against riding
//! time; and the spectral (frequency-domain) path.

pub mod report;
pub mod spectral;
pub mod stats;
pub mod validate;
