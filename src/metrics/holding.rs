//! Road holding and suspension working space beside comfort: how much the tyre loads vary
//! about their static values, how far the suspensions travel, and where the linear model
//! stops being true (a linear tyre that would pull on the road, a travel past the stops).
//!
//! Each metric is per axle, the larger of its two wheels.

use serde::Serialize;
use statrs::function::erf::erfc;

use crate::model::N_WHEEL;

/// The axles, in the order of every per-axle array here.
pub(crate) const AXLES: [&str; 2] = ["front", "rear"];

/// A common road-holding guideline: the RMS dynamic tyre load at most a third of the static
/// load, so that a Gaussian load leaves the road less than Φ(−3) = 0.13 % of the time
/// (Mitschke & Wallentowitz, Dynamik der Kraftfahrzeuge, the 3σ rule for the wheel load).
pub(crate) const TYRE_LOAD_RATIO_GUIDELINE: f64 = 1.0 / 3.0;

/// Above this probability or fraction of lift-off or of a travel past the stops a scenario is
/// outside the linear model: its linear tyre pulls on the road, or its travel passes the stops
/// the model does not have, often enough to matter for its metrics.
pub(crate) const LINEAR_MODEL_LIMIT: f64 = 1e-3;

/// Road holding of one ride, per axle ([`AXLES`]). The peaks and fractions need a time
/// history, the Gaussian probabilities a spectral solution: each path leaves the other's `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoadHolding {
    /// RMS of the dynamic tyre load over the static load of the same wheel.
    pub(crate) tyre_load_rms_ratio: [f64; 2],
    /// RMS suspension travel from static, body corner minus wheel (m).
    pub(crate) suspension_travel_rms_m: [f64; 2],
    /// Largest |travel| from static (m): the time path.
    pub(crate) suspension_travel_peak_m: Option<[f64; 2]>,
    /// Fraction of the measured time without contact force (the wheel in flight; a linear
    /// tyre: its force tensile): the time path.
    pub lift_off_fraction: Option<[f64; 2]>,
    /// Fraction of the measured time the travel is past a stop (without stops: where it
    /// would be): the time path.
    pub bump_stop_fraction: Option<[f64; 2]>,
    /// Gaussian probability that the tyre force is tensile, Φ(−1/ratio): the spectral path.
    pub(crate) lift_off_probability: Option<[f64; 2]>,
    /// Gaussian probability that the travel passes the jounce or the rebound limit: the
    /// spectral path.
    pub(crate) bump_stop_probability: Option<[f64; 2]>,
}

/// The larger of each axle's two wheels (front right and left, rear right and left).
fn per_axle(wheels: [f64; N_WHEEL]) -> [f64; 2] {
    [wheels[0].max(wheels[1]), wheels[2].max(wheels[3])]
}

/// Φ(−x), the upper tail of the standard normal distribution.
pub(crate) fn normal_tail(x: f64) -> f64 {
    0.5 * erfc(x / std::f64::consts::SQRT_2)
}

impl RoadHolding {
    /// The column names of [`Self::named`], in order.
    pub fn names() -> Vec<String> {
        Self::named(None).into_iter().map(|(name, _)| name).collect()
    }

    /// Every value of `holding` by its column name (NaN where it has none, or where there is
    /// no holding at all: measured signals), front then rear of each metric.
    pub(crate) fn named(holding: Option<&RoadHolding>) -> Vec<(String, f64)> {
        let none = [f64::NAN; 2];
        let get = |f: fn(&RoadHolding) -> Option<[f64; 2]>| holding.and_then(f).unwrap_or(none);
        let metrics: [(&str, &str, [f64; 2]); 7] = [
            ("tyre_load_rms_ratio", "", get(|h| Some(h.tyre_load_rms_ratio))),
            ("suspension_travel_rms", "_m", get(|h| Some(h.suspension_travel_rms_m))),
            ("suspension_travel_peak", "_m", get(|h| h.suspension_travel_peak_m)),
            ("lift_off_fraction", "", get(|h| h.lift_off_fraction)),
            ("bump_stop_fraction", "", get(|h| h.bump_stop_fraction)),
            ("lift_off_probability", "", get(|h| h.lift_off_probability)),
            ("bump_stop_probability", "", get(|h| h.bump_stop_probability)),
        ];
        let mut out = Vec::with_capacity(14);
        for (name, unit, values) in metrics {
            for (axle, v) in AXLES.iter().zip(values) {
                out.push((format!("{name}_{axle}{unit}"), v));
            }
        }
        out
    }

    /// From a time history's per-wheel sums over `steps` measured steps: Σ F² of the dynamic
    /// tyre force (N²), Σ s² of the travel (m²), the largest |s| (m), the steps without
    /// contact force and those past a stop; `static_load_n` the wheels' static loads.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_time(
        tyre_load_sum_sq: &[f64; N_WHEEL],
        travel_sum_sq: &[f64; N_WHEEL],
        travel_peak_m: &[f64; N_WHEEL],
        lift_off_steps: &[f64; N_WHEEL],
        stop_steps: &[f64; N_WHEEL],
        steps: u64,
        static_load_n: &[f64; N_WHEEL],
    ) -> Self {
        let n = steps.max(1) as f64;
        RoadHolding {
            tyre_load_rms_ratio: per_axle(std::array::from_fn(|w| (tyre_load_sum_sq[w] / n).sqrt() / static_load_n[w])),
            suspension_travel_rms_m: per_axle(std::array::from_fn(|w| (travel_sum_sq[w] / n).sqrt())),
            suspension_travel_peak_m: Some(per_axle(*travel_peak_m)),
            lift_off_fraction: Some(per_axle(std::array::from_fn(|w| lift_off_steps[w] / n))),
            bump_stop_fraction: Some(per_axle(std::array::from_fn(|w| stop_steps[w] / n))),
            lift_off_probability: None,
            bump_stop_probability: None,
        }
    }

    /// From the expected variances of a stationary Gaussian ride, per wheel: of the dynamic
    /// tyre force (N²) and of the travel (m²); `travel_limits_m` (jounce, rebound) per wheel.
    pub(crate) fn from_variances(
        tyre_force_var: &[f64; N_WHEEL],
        travel_var: &[f64; N_WHEEL],
        static_load_n: &[f64; N_WHEEL],
        travel_limits_m: &[(f64, f64); N_WHEEL],
    ) -> Self {
        let ratio: [f64; N_WHEEL] = std::array::from_fn(|w| tyre_force_var[w].sqrt() / static_load_n[w]);
        let travel_sd: [f64; N_WHEEL] = std::array::from_fn(|w| travel_var[w].sqrt());
        RoadHolding {
            tyre_load_rms_ratio: per_axle(ratio),
            suspension_travel_rms_m: per_axle(travel_sd),
            suspension_travel_peak_m: None,
            lift_off_fraction: None,
            bump_stop_fraction: None,
            lift_off_probability: Some(per_axle(ratio.map(|r| normal_tail(1.0 / r)))),
            bump_stop_probability: Some(per_axle(std::array::from_fn(|w| {
                let (jounce, rebound) = travel_limits_m[w];
                normal_tail(jounce / travel_sd[w]) + normal_tail(rebound / travel_sd[w])
            }))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_tail_is_the_tabulated_one() {
        // Abramowitz & Stegun, Table 26.1: Φ(−1) = 0.158655, Φ(−3) = 0.001350.
        assert!((normal_tail(1.0) - 0.158_655_25).abs() < 1e-8);
        assert!((normal_tail(3.0) - 0.001_349_90).abs() < 1e-8);
    }

    #[test]
    fn the_axle_takes_its_worse_wheel_and_names_carry_units() {
        let h = RoadHolding::from_time(
            &[4.0, 9.0, 16.0, 1.0],
            &[0.0, 0.0, 0.0, 0.0],
            &[0.01, 0.03, 0.02, 0.005],
            &[0.0, 1.0, 0.0, 0.0],
            &[0.0, 0.0, 0.0, 1.0],
            1,
            &[1.0, 1.0, 2.0, 2.0],
        );
        assert_eq!(h.tyre_load_rms_ratio, [3.0, 2.0]);
        assert_eq!(h.suspension_travel_peak_m, Some([0.03, 0.02]));
        assert_eq!(h.lift_off_fraction, Some([1.0, 0.0]));
        assert_eq!(h.bump_stop_fraction, Some([0.0, 1.0]));
        let names = RoadHolding::names();
        assert!(names.contains(&"suspension_travel_rms_rear_m".to_string()));
        assert!(names.contains(&"lift_off_probability_front".to_string()));
    }
}
