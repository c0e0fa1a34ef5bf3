//! Scenario files: parsing, speed profiles, expansion into scenarios (grid or design of experiments), shards,
//! and the result an evaluator returns for each scenario.

pub mod expand;
pub mod factor;
pub mod file;
pub mod levels;
pub mod profile;
pub mod result;
pub mod speed_key;

pub use expand::{unit_latin_hypercube, DesignPoint, Expansion, Ride, Scenario, Shard, SobolMatrix, SobolRole};
pub use file::Scenarios;
pub use result::{BandShare, ScenarioResult};
pub use speed_key::{SpeedKey, SPEED_RESOLUTION_KMH};
