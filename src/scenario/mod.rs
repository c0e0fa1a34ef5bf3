//! Scenario files: parsing, speed profiles, expansion into scenarios (grid or design of experiments, each
//! sweep's own design), shards,
//! the method and backend a sweep runs by, and the result an evaluator returns for each scenario.

pub(crate) mod doe;
pub(crate) mod expand;
pub(crate) mod factor;
pub(crate) mod file;
pub(crate) mod levels;
pub(crate) mod method;
pub(crate) mod profile;
pub(crate) mod result;
pub(crate) mod shard;
pub(crate) mod speed_key;
pub(crate) mod sweep_design;

pub(crate) use doe::unit_latin_hypercube;
pub(crate) use expand::{DesignPoint, Expansion, Ride, Scenario};
pub use file::Scenarios;
pub use method::{Backend, Method};
pub use result::{BandShare, ScenarioResult};
pub(crate) use shard::Shard;
pub(crate) use speed_key::SpeedKey;
