//! International Roughness Index by the ASTM E1926 golden car: a quarter car at 80 km/h
//! over the profile smoothed by a 250 mm moving average; IRI is the mean absolute
//! suspension stroke rate divided by speed.

use nalgebra::{Matrix4, Vector4};

/// Golden-car constants of ASTM E1926 (per unit sprung mass).
struct GoldenCar;

impl GoldenCar {
    const TYRE_K1: f64 = 653.0;
    const SUSPENSION_K2: f64 = 63.3;
    const DAMPING_C: f64 = 6.0;
    const MASS_RATIO_MU: f64 = 0.15;
    const SPEED_M_S: f64 = 80.0 / 3.6;
    const SMOOTHING_BASE_M: f64 = 0.25;
    const INIT_LENGTH_M: f64 = 11.0;
}

/// IRI (m/km) of a longitudinal profile sampled every `dx_m` metres.
pub fn iri_m_per_km(profile_m: &[f64], dx_m: f64) -> f64 {
    let smooth_len = ((GoldenCar::SMOOTHING_BASE_M / dx_m).round() as usize).max(1);
    if profile_m.len() < smooth_len + 2 {
        return f64::NAN;
    }
    // Moving average over the base length (only when samples are closer than 250 mm).
    let mut smoothed = Vec::with_capacity(profile_m.len() - smooth_len + 1);
    let mut window: f64 = profile_m[..smooth_len].iter().sum();
    smoothed.push(window / smooth_len as f64);
    for i in smooth_len..profile_m.len() {
        window += profile_m[i] - profile_m[i - smooth_len];
        smoothed.push(window / smooth_len as f64);
    }
    let v = GoldenCar::SPEED_M_S;
    let (k1, k2, c, mu) =
        (GoldenCar::TYRE_K1, GoldenCar::SUSPENSION_K2, GoldenCar::DAMPING_C, GoldenCar::MASS_RATIO_MU);
    // States relative to the road: [z_s − y, ż_s, z_u − y, ż_u]; input ẏ, constant over a
    // sample interval (linear interpolation of the elevation), discretised exactly.
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -k2, -c, k2, c,
        0.0, 0.0, 0.0, 1.0,
        k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu,
    );
    let b = Vector4::new(-1.0, 0.0, -1.0, 0.0);
    let dt = dx_m / v;
    let transition = (a * dt).exp();
    let input = a.try_inverse().expect("golden car A is regular") * (transition - Matrix4::identity()) * b;
    let init_samples = ((GoldenCar::INIT_LENGTH_M / dx_m).round() as usize).min(smoothed.len() - 1);
    let init_slope = (smoothed[init_samples] - smoothed[0]) / (init_samples as f64 * dx_m);
    let mut state = Vector4::new(0.0, v * init_slope, 0.0, v * init_slope);
    let mut stroke_sum = 0.0;
    let steps = smoothed.len() - 1;
    for i in 0..steps {
        let road_rate = (smoothed[i + 1] - smoothed[i]) / dt;
        state = transition * state + input * road_rate;
        stroke_sum += (state[1] - state[3]).abs();
    }
    stroke_sum / steps as f64 / v * 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ASTM E1926 calibration case: a sinusoid of 1.07 mm amplitude and 5 m wavelength
    /// has IRI 1.00 m/km.
    #[test]
    fn sinusoid_of_1_07_mm_and_5_m_gives_iri_1() {
        let dx = 0.05;
        let profile: Vec<f64> =
            (0..20_000).map(|i| 0.00107 * (2.0 * std::f64::consts::PI * i as f64 * dx / 5.0).sin()).collect();
        let iri = iri_m_per_km(&profile, dx);
        eprintln!("IRI of the 1.07 mm, 5 m sinusoid: {iri:.4} m/km");
        // 3× the measured 0.0033 m/km.
        assert!((iri - 1.0).abs() <= 0.01, "IRI {iri}");
    }

    #[test]
    fn flat_and_tilted_roads_have_zero_iri() {
        let flat = vec![0.0; 1000];
        assert!(iri_m_per_km(&flat, 0.1).abs() < 1e-12);
        let tilted: Vec<f64> = (0..1000).map(|i| 0.01 * i as f64 * 0.1).collect();
        assert!(iri_m_per_km(&tilted, 0.1).abs() < 1e-9);
    }
}
