//! The names of the dataset's columns that readers look up by name (`analyze`, the report,
//! `validate`, `fit`, the tests), one constant each, which the writer (`schema`) uses too: a
//! rename is one edit and a misspelling a compile error.

pub use crate::metrics::ride::metric_name::{MSDV, MSI, MSI_ISO, OVTV};

// Every table.
pub const SCENARIO_ID: &str = "scenario_id";

// The scenarios table: what a ride is.
pub const ROUGHNESS_CLASS: &str = "roughness_class";
pub const CLASS_INDEX: &str = "class_index";
pub const SPEED_KMH: &str = "speed_kmh";
pub const DURATION_S: &str = "duration_s";
pub const DISTANCE_M: &str = "distance_m";
pub const RIDE_KIND: &str = "ride_kind";
pub const SEED: &str = "seed";
pub const DESIGN_POINT: &str = "design_point";
pub const SOBOL_SAMPLE: &str = "sobol_sample";
pub const SOBOL_MATRIX: &str = "sobol_matrix";
pub const SOBOL_FACTOR: &str = "sobol_factor";
pub const TYRE_CONTACT: &str = "tyre_contact";
pub const BUMP_STOPS: &str = "bump_stops";

// The scenarios table: metrics read by name.
pub const MSDV_X: &str = "msdv_x_m_s15";
/// The weighted r.m.s. of the seat's vertical axis (m/s² under both axis definitions).
pub const AW_SEAT_Z: &str = "aw_seat_z_m_s2";
pub const A8: &str = "a8_m_s2";
pub const VDV_8H: &str = "vdv_8h_m_s175";

// The organs table.
pub const ORGAN: &str = "organ";
pub const SEGMENT: &str = "segment";
pub const BAND_LO_HZ: &str = "band_lo_hz";
pub const BAND_HI_HZ: &str = "band_hi_hz";
pub const PEAK_PSD: &str = "peak_psd_m2_s4_hz";
pub const PEAK_FREQ_HZ: &str = "peak_freq_hz";
pub const PEAK_AT_BAND_EDGE: &str = "peak_at_band_edge";

// The dose table.
pub const T_S: &str = "t_s";

// The sensitivity table.
pub const METRIC: &str = "metric";
pub const BAND_LO_CPM: &str = "band_lo_cpm";
pub const BAND_HI_CPM: &str = "band_hi_cpm";
pub const SHARE: &str = "share";
pub const IN_ROAD_BAND: &str = "in_road_band";

// The spectra table.
pub const FREQ_HZ: &str = "freq_hz";
pub const PSD: &str = "psd_m2_s4_hz";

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
