//! Scenario files: parsing, speed profiles, expansion into scenarios (grid or design of experiments), shards,
//! the method and backend a sweep runs by, and the result an evaluator returns for each scenario.

pub mod doe;
pub mod expand;
pub mod factor;
pub mod file;
pub mod levels;
pub mod method;
pub mod profile;
pub mod result;
pub mod shard;
pub mod speed_key;

pub use doe::{unit_latin_hypercube, SobolMatrix, SobolRole};
pub use expand::{DesignPoint, Expansion, Ride, Scenario};
pub use file::Scenarios;
pub use method::{Backend, Method};
pub use result::{BandShare, ScenarioResult};
pub use shard::Shard;
pub use speed_key::{SpeedKey, SPEED_RESOLUTION_KMH};
