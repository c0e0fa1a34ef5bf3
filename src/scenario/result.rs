//! What an evaluator returns for one scenario: its inputs and the metrics of its ride.

use super::expand::Scenario;
use crate::metrics::ride::RideMetrics;

/// One evaluated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResult {
    /// The scenario evaluated.
    pub scenario: Scenario,
    /// Its ride's metrics.
    pub metrics: RideMetrics,
    /// Which road wavelengths carry each metric (the spectral path only; empty otherwise).
    pub sensitivity: Vec<BandShare>,
}

/// The share of a metric's mean square that one band of road spatial frequency contributes.
#[derive(Debug, Clone, PartialEq)]
pub struct BandShare {
    /// The `scenarios` column of the metric (`aw_*_m_s2`, `ovtv_m_s2`, `msdv_m_s15`).
    pub metric: String,
    /// The band's lower edge (cycles/m).
    pub band_lo_cpm: f64,
    pub(crate) band_hi_cpm: f64,
    /// Whether the band lies in the generated road band (the others carry what the ISO 8608
    /// line continued below it would add).
    pub in_road_band: bool,
    /// The band's share of the metric's mean square (0–1).
    pub share: f64,
}
