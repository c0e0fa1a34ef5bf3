//! The seat's figures beside comfort: ISO 10326-1's SEAT value (clause 10.2.2), the
//! frequency-weighted r.m.s. acceleration on the seat over the same on the floor under it, and
//! how far a suspension seat travels and how often it reaches its end stops.

use serde::Serialize;

use super::holding::normal_tail;

/// The floor's vertical Wk-weighted r.m.s. at the seat mount.
pub const AW_FLOOR_Z: &str = "aw_floor_z_m_s2";
/// ISO 10326-1's SEAT value.
pub const SEAT_FACTOR: &str = "seat_factor";

/// The seat figures of one ride. The peak and the end-stop fraction need a time history, the
/// Gaussian end-stop probability a spectral solution: each path leaves the other's `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeatRide {
    /// Wk-weighted r.m.s. vertical acceleration of the floor at the seat mount (m/s²).
    pub aw_floor_z_m_s2: f64,
    /// SEAT: the seat's vertical Wk-weighted r.m.s. over the floor's (ISO 10326-1). On ISO's
    /// axes the seat is the seat pan (1 on a rigid seat); on the paper's, the pelvis.
    pub seat_factor: f64,
    /// RMS seat travel, frame minus mount from static (m): 0 on a rigid seat.
    pub seat_travel_rms_m: f64,
    /// Largest |travel| (m): the time path.
    pub seat_travel_peak_m: Option<f64>,
    /// Fraction of the measured time past an end stop: the time path.
    pub seat_end_stop_fraction: Option<f64>,
    /// Gaussian probability that the travel passes an end stop: the spectral path.
    pub seat_end_stop_probability: Option<f64>,
}

impl SeatRide {
    /// The column names of [`Self::named`], in order.
    pub fn names() -> Vec<String> {
        Self::named(None).into_iter().map(|(name, _)| name).collect()
    }

    /// Every value of `seat` by its column name (NaN where it has none, or where there is no
    /// seat at all: measured signals).
    pub(crate) fn named(seat: Option<&SeatRide>) -> Vec<(String, f64)> {
        let get = |f: fn(&SeatRide) -> Option<f64>| seat.and_then(f).unwrap_or(f64::NAN);
        [
            (AW_FLOOR_Z, get(|s| Some(s.aw_floor_z_m_s2))),
            (SEAT_FACTOR, get(|s| Some(s.seat_factor))),
            ("seat_travel_rms_m", get(|s| Some(s.seat_travel_rms_m))),
            ("seat_travel_peak_m", get(|s| s.seat_travel_peak_m)),
            ("seat_end_stop_fraction", get(|s| s.seat_end_stop_fraction)),
            ("seat_end_stop_probability", get(|s| s.seat_end_stop_probability)),
        ]
        .into_iter()
        .map(|(name, v)| (name.to_string(), v))
        .collect()
    }

    /// From the expected mean squares of a stationary Gaussian ride: the Wk-weighted seat and
    /// floor (m²/s⁴) and the travel (m²); `half_stroke_m` the travel from static to either
    /// end stop (None on a rigid seat, whose travel is nil).
    pub(crate) fn from_variances(
        seat_wk_ms: f64,
        floor_wk_ms: f64,
        travel_var_m2: f64,
        half_stroke_m: Option<f64>,
    ) -> Self {
        let travel_sd = travel_var_m2.sqrt();
        SeatRide {
            aw_floor_z_m_s2: floor_wk_ms.sqrt(),
            seat_factor: (seat_wk_ms / floor_wk_ms).sqrt(),
            seat_travel_rms_m: travel_sd,
            seat_travel_peak_m: None,
            seat_end_stop_fraction: None,
            seat_end_stop_probability: Some(half_stroke_m.map_or(0.0, |s| 2.0 * normal_tail(s / travel_sd))),
        }
    }

    /// From a time history's sums over `steps` measured steps: the Wk-weighted r.m.s. of the
    /// seat and the floor (m/s²), Σ s² (m²) and the largest |s| (m) of the travel, and the
    /// steps past an end stop.
    pub(crate) fn from_time(
        seat_wk_rms: f64,
        floor_wk_rms: f64,
        travel_sum_sq_m2: f64,
        travel_peak_m: f64,
        stop_steps: f64,
        steps: u64,
    ) -> Self {
        let steps = steps.max(1) as f64;
        SeatRide {
            aw_floor_z_m_s2: floor_wk_rms,
            seat_factor: seat_wk_rms / floor_wk_rms,
            seat_travel_rms_m: (travel_sum_sq_m2 / steps).sqrt(),
            seat_travel_peak_m: Some(travel_peak_m),
            seat_end_stop_fraction: Some(stop_steps / steps),
            seat_end_stop_probability: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Gaussian travel with σ = half the half-stroke passes a stop with probability
    /// 2·Φ(−2) = 0.0455 (the normal table's 95.45 % within 2σ).
    #[test]
    fn end_stop_probability_is_both_gaussian_tails() {
        let s = SeatRide::from_variances(4.0, 1.0, 0.025f64.powi(2), Some(0.05));
        assert!((s.seat_end_stop_probability.unwrap() - 0.0455003).abs() < 1e-6);
        assert_eq!(s.seat_factor, 2.0);
        assert_eq!(SeatRide::from_variances(1.0, 1.0, 0.0, None).seat_end_stop_probability, Some(0.0));
    }
}
