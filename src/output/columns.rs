//! The names of the dataset's columns that readers look up by name (`analyze`, the report,
//! `validate`, `fit`, the tests), one constant each, which the writer (`schema`) uses too: a
//! rename is one edit and a misspelling a compile error.

pub use crate::metrics::ride::metric_name::{MSDV, MSI, MSI_ISO, OVTV};

// Every table.
/// The scenario's number, unique in its dataset.
pub const SCENARIO_ID: &str = "scenario_id";

// The scenarios table: what a ride is.
/// ISO 8608 class of the road ("A" … "H", or a measured road's name).
pub const ROUGHNESS_CLASS: &str = "roughness_class";
/// The class's place from A = 0: G_d(n0) grows by 4× per step.
pub const CLASS_INDEX: &str = "class_index";
/// Speed (km/h).
pub const SPEED_KMH: &str = "speed_kmh";
pub(crate) const DURATION_S: &str = "duration_s";
pub(crate) const DISTANCE_M: &str = "distance_m";
/// How the ride's length was set: "duration" (riding time) or "distance".
pub const RIDE_KIND: &str = "ride_kind";
/// Seed of the road realisation.
pub const SEED: &str = "seed";
pub(crate) const DESIGN_POINT: &str = "design_point";
pub(crate) const SOBOL_SAMPLE: &str = "sobol_sample";
/// Which Saltelli matrix a Sobol' scenario belongs to (A, B, AB or BA).
pub const SOBOL_MATRIX: &str = "sobol_matrix";
pub(crate) const SOBOL_FACTOR: &str = "sobol_factor";
pub(crate) const TYRE_CONTACT: &str = "tyre_contact";
pub(crate) const BUMP_STOPS: &str = "bump_stops";
/// The seat the ride's driver sits on: "rigid" or "suspension".
pub const SEAT_KIND: &str = "seat_kind";

// The scenarios table: metrics read by name.
/// MSDV of the seat's fore-aft axis (m/s^1.5).
pub const MSDV_X: &str = "msdv_x_m_s15";
/// The weighted r.m.s. of the seat's vertical axis (m/s² under both axis definitions).
pub(crate) const AW_SEAT_Z: &str = "aw_seat_z_m_s2";
pub(crate) const A8: &str = "a8_m_s2";
pub(crate) const VDV_8H: &str = "vdv_8h_m_s175";

// The organs table.
/// The organ's name.
pub const ORGAN: &str = "organ";
pub(crate) const SEGMENT: &str = "segment";
pub(crate) const BAND_LO_HZ: &str = "band_lo_hz";
pub(crate) const BAND_HI_HZ: &str = "band_hi_hz";
/// The peak of the segment's acceleration PSD within the organ's band (m²/s⁴/Hz).
pub const PEAK_PSD: &str = "peak_psd_m2_s4_hz";
/// The frequency of that peak (Hz).
pub const PEAK_FREQ_HZ: &str = "peak_freq_hz";
pub(crate) const PEAK_AT_BAND_EDGE: &str = "peak_at_band_edge";

// The dose table.
/// Riding time at a dose checkpoint (s).
pub const T_S: &str = "t_s";

// The sensitivity table.
/// The metric a sensitivity row explains.
pub const METRIC: &str = "metric";
pub(crate) const BAND_LO_CPM: &str = "band_lo_cpm";
/// The road wavenumber band's upper edge (cycles/m).
pub const BAND_HI_CPM: &str = "band_hi_cpm";
/// The share of the metric's mean square from that band.
pub const SHARE: &str = "share";
pub(crate) const IN_ROAD_BAND: &str = "in_road_band";

// The spectra table.
pub(crate) const FREQ_HZ: &str = "freq_hz";
pub(crate) const PSD: &str = "psd_m2_s4_hz";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::axes::AxisDefinition;
    use crate::metrics::comfort::IsoAxis;
    use crate::metrics::ride::metric_name;

    #[test]
    fn named_metrics_are_the_names_the_metrics_are_written_by() {
        for axes in [AxisDefinition::Paper, AxisDefinition::Iso] {
            assert_eq!(metric_name::aw(IsoAxis::SeatZ, axes), AW_SEAT_Z);
        }
        assert_eq!(metric_name::msdv(crate::metrics::sickness::FORE_AFT_AXIS, AxisDefinition::Paper), MSDV_X);
    }
}
