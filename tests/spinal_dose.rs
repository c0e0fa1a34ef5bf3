//! ISO 2631-5:2018 spinal dose per scenario (`dz_m_s2`, `dzd_8h_m_s2`, `sd_mpa`): the swept
//! dose, streamed through bilinear sections at the solver's rate, is Formulae 2 and 3 applied
//! to the ride's own seat acceleration in the frequency domain; identical isolated shocks add
//! as the sixth root of their count.

mod common;

use std::path::Path;

use common::response_by_fft;

use ridesweep::dsp::filter::analog_response;
use ridesweep::evaluate::cpu::run_cpu;
use ridesweep::metrics::spine::{response_peaks, transfer_sections, SpinalDose, DOSE_FACTOR};
use ridesweep::model::DOF_NAMES;
use ridesweep::progress::Progress;
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;
use ridesweep::solve::record::record_ride;

/// Rides of 70 s at 20 km/h on a flat road with 75 mm bumps at `at_m` (point contact).
fn bump_plan(at_m: &[&str]) -> Plan {
    let sweeps: String = at_m
        .iter()
        .map(|at| {
            format!(
                r#"[[sweep]]
speeds_kmh = [20]
durations_s = [70]
events = [{{ kind = "bump", height_m = 0.075, length_m = 3.7, at_m = [{at}] }}]
"#
            )
        })
        .collect();
    let text = format!(
        r#"{sweeps}[road]
flat = true
[solver]
settle_s = 1
contact = "point"
[output]
checkpoint_s = 10
psd_resolution_hz = 0.5
"#
    );
    Plan::new(Scenarios::parse(&text, "spine", Path::new(".")).unwrap(), None, None).unwrap()
}

/// Formula 2 in the frequency domain (the analog H(f) of Formula 1 on the FFT of the record,
/// zero-padded so the response dies out), then the positive peaks and Formula 3.
fn dose_by_fft(seat_z: &[f64], dt_s: f64) -> f64 {
    let sections = transfer_sections();
    let response = response_by_fft(&[seat_z.to_vec()], dt_s, |f| vec![vec![analog_response(&sections, f)]]).remove(0);
    let sum_6: f64 = response_peaks(&response).iter().map(|p| p.powi(6)).sum();
    DOSE_FACTOR * sum_6.powf(1.0 / 6.0)
}

#[test]
fn the_swept_dose_is_formulae_2_and_3_of_the_rides_seat_acceleration() {
    let plan = bump_plan(&["20, 120, 220, 320"]);
    let s = &plan.expansion.scenarios[0];
    let swept = run_cpu(&plan, &[s], &Progress::hidden()).unwrap().remove(0).metrics.spinal;
    let series = record_ride(&plan, s, f64::INFINITY);
    // ISO's seat pan on the rigid seat: the body's seat point, z̈ + g·α̈ − h·β̈.
    let dof = |name: &str| DOF_NAMES.iter().position(|d| *d == name).unwrap();
    let (z, pitch, roll) = (dof("sprung_z"), dof("pitch"), dof("roll"));
    let seat = &plan.expansion.design_points[0].params.seat;
    let seat_z: Vec<f64> = series.acceleration.iter().map(|a| a[z] + seat.g * a[pitch] - seat.h * a[roll]).collect();
    let by_fft = dose_by_fft(&seat_z, series.dt_s);
    // The bilinear sections warp frequency by about (πf/fs)²/3: 1e-3 at 20 Hz at 1 kHz, far
    // less where a bump's response lies (near the 5 Hz resonance).
    let gap = (swept.dz_m_s2 / by_fft - 1.0).abs();
    assert!(gap < 1e-3, "swept D_z {} against {by_fft} by FFT ({gap:.2e})", swept.dz_m_s2);
    let day = SpinalDose::of((swept.dz_m_s2 / DOSE_FACTOR).powi(6), 70.0, &Default::default());
    assert!((swept.sd_mpa / day.sd_mpa - 1.0).abs() < 1e-12 && swept.sd_mpa > 0.0);
}

#[test]
fn identical_isolated_shocks_add_as_the_sixth_root_of_their_count() {
    let plan = bump_plan(&["100", "20, 120, 220, 320"]);
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let results = run_cpu(&plan, &scenarios, &Progress::hidden()).unwrap();
    let (one, four) = (results[0].metrics.spinal.dz_m_s2, results[1].metrics.spinal.dz_m_s2);
    let ratio = four / one;
    // The bumps lie whole steps apart (100 m at 20 km/h is 18 000 steps), so each shock's
    // response is the same to round-off.
    assert!((ratio / 4f64.powf(1.0 / 6.0) - 1.0).abs() < 1e-9, "four bumps give {ratio}× one bump's D_z");
}
