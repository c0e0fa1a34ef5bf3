//! What an evaluator returns for one scenario: its inputs and the metrics of its ride.

use super::expand::Scenario;
use crate::metrics::ride::RideMetrics;

/// One evaluated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResult {
    pub scenario: Scenario,
    pub metrics: RideMetrics,
}
