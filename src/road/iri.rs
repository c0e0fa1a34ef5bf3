//! International Roughness Index by the ASTM E1926 golden car: a quarter car at 80 km/h
//! over the profile smoothed by a 250 mm moving average; IRI is the mean absolute
//! suspension stroke rate divided by speed. Also its expectation on a Gaussian road of given
//! PSD: the golden car is a linear filter, so the stroke rate is Gaussian with standard
//! deviation σ from the PSD, and its mean absolute value is σ·√(2/π).

use nalgebra::{Complex, Matrix4, Vector4};

use super::spectrum::{displacement_psd, SpatialBand};
use crate::dsp::quadrature::{log_spaced, trapezoid};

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
pub(crate) fn iri_m_per_km(profile_m: &[f64], dx_m: f64) -> f64 {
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

/// Points of the log grid over the band for [`expected_iri_m_km`].
const EXPECTED_IRI_GRID_POINTS: usize = 4000;

/// Stroke rate (ż_s − ż_u) per unit profile elevation at spatial frequency `n_cpm`, the
/// 250 mm moving average included.
fn stroke_rate_response(n_cpm: f64) -> Complex<f64> {
    let (k1, k2, c, mu) =
        (GoldenCar::TYRE_K1, GoldenCar::SUSPENSION_K2, GoldenCar::DAMPING_C, GoldenCar::MASS_RATIO_MU);
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * n_cpm * GoldenCar::SPEED_M_S);
    // [s² + cs + k2, −(cs + k2); −(cs + k2), μs² + cs + k2 + k1]·[Z_s; Z_u] = [0; k1·Y].
    let coupling = s * c + k2;
    let (a, d) = (s * s + coupling, s * s * mu + coupling + k1);
    let det = a * d - coupling * coupling;
    let (z_s, z_u) = (coupling * k1 / det, a * k1 / det);
    let x = std::f64::consts::PI * n_cpm * GoldenCar::SMOOTHING_BASE_M;
    let average = if x.abs() < 1e-12 { 1.0 } else { x.sin() / x };
    s * (z_s - z_u) * average
}

/// Expected IRI (m/km) of a Gaussian road with PSD G_d(n0)·(n/n0)^(−w) inside `band`:
/// E|stroke rate|/v with E|·| = σ·√(2/π), σ² = ∫ |H(n)|² G_d(n) dn.
pub(crate) fn expected_iri_m_km(gd_n0_m3: f64, waviness: f64, band: SpatialBand) -> f64 {
    let value = |n: f64| stroke_rate_response(n).norm_sqr() * displacement_psd(gd_n0_m3, n, waviness);
    let grid = log_spaced(band.lo_cpm, band.hi_cpm, EXPECTED_IRI_GRID_POINTS);
    let variance = trapezoid(grid.iter().map(|&n| (n, value(n))));
    (variance * 2.0 / std::f64::consts::PI).sqrt() / GoldenCar::SPEED_M_S * 1000.0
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

    /// The expectation against the golden car on generated roads: the centre line of eight
    /// 20 km class C roads (w = 2), and of four of w = 3.
    #[test]
    fn expected_iri_matches_the_golden_car_on_generated_roads() {
        use crate::model::Params;
        use crate::road::stream::generate;
        use crate::road::surface::{RoadGrid, RoadOutput, SurfaceLayout};
        use crate::road::{RoughnessClass, REFERENCE_GD_N0_M3};
        let layout = SurfaceLayout::new(&Params::default(), 1);
        let band = SpatialBand::default();
        let gd = RoughnessClass::C.gd_n0_m3();
        for (waviness, seeds) in [(2.0, 8), (3.0, 4)] {
            let grid = RoadGrid::covering(20_000.0, 0.02, band, waviness);
            let scale = (gd / REFERENCE_GD_N0_M3).sqrt();
            let measured: Vec<f64> = (0..seeds)
                .map(|seed| {
                    let line = &generate(&layout, &grid, seed, &[RoadOutput::Line(0)], 0)[0];
                    let profile: Vec<f64> = line.iter().map(|x| x * scale).collect();
                    iri_m_per_km(&profile, grid.dx_m)
                })
                .collect();
            let mean = measured.iter().sum::<f64>() / seeds as f64;
            let expected = expected_iri_m_km(gd, waviness, band);
            let error = mean / expected - 1.0;
            eprintln!(
                "w = {waviness}: golden car {measured:.3?} m/km, mean {mean:.4}; expected {expected:.4}: {error:+.4}"
            );
            // 3× the larger measured error (−0.0026 for w = 2, +0.0013 for w = 3); one 20 km
            // road scatters about 0.5 %.
            assert!(error.abs() < 0.008, "w = {waviness}: mean {mean} vs expected {expected}");
        }
    }
}
