//! Scenario files: parsing, expansion into scenarios (grid or design of experiments), shards.

pub mod expand;
pub mod file;

pub use expand::{DesignPoint, Expansion, Ride, Scenario, Shard};
pub use file::Scenarios;
