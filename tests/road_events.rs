//! Discrete road events (`[road] events`): the wheel inputs follow the events' geometry
//! (point contact: the elevation under the wheel; footprint: its average over the contact
//! patch); a bump ride on a flat road is the linear model's own response to them; bumps raise
//! the crest factor and VDV more than a_w; bad events and the spectral path are refused.

mod common;

use std::path::Path;

use common::{refused, response_by_fft, ridesweep, run_text, table, write_file};
use ridesweep::model::poles::PoleResidue;
use ridesweep::model::statics::StaticEquilibrium;
use ridesweep::model::{LinearModel, DOF_NAMES};
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_opt_str};
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;
use ridesweep::solve::record::{record_ride, RideSeries};
use rustfft::num_complex::Complex64;

const BUMP_H_M: f64 = 0.075;
const BUMP_L_M: f64 = 3.7;
const BUMP_AT_M: f64 = 5.0;
const HOLE_D_M: f64 = 0.05;
const HOLE_L_M: f64 = 0.6;
const HOLE_AT_M: f64 = 15.0;

/// The circular arc through (0, 0), (L/2, h), (L, 0), from its chord and height alone.
fn arc_m(u: f64) -> f64 {
    if !(0.0..BUMP_L_M).contains(&u) {
        return 0.0;
    }
    let radius = (BUMP_L_M * BUMP_L_M / 4.0 + BUMP_H_M * BUMP_H_M) / (2.0 * BUMP_H_M);
    (radius * radius - (u - BUMP_L_M / 2.0).powi(2)).sqrt() - (radius - BUMP_H_M)
}

/// The flat road's elevation `x_m` into the ride on a right (FR, RR) or left track.
fn elevation_m(x_m: f64, right: bool) -> f64 {
    let hole = if right && (HOLE_AT_M..HOLE_AT_M + HOLE_L_M).contains(&x_m) { -HOLE_D_M } else { 0.0 };
    arc_m(x_m - BUMP_AT_M) + hole
}

/// A flat-road plan with the bump and the right-hand pothole, one constant-speed ride.
/// The linear model's ride over the events (its tyres pull where the road falls away).
fn event_plan(contact: &str, speed_kmh: f64, seconds: f64) -> Plan {
    forces_plan(contact, speed_kmh, seconds, "tyre_contact = \"linear\"\nbump_stops = false\n")
}

/// The ride over the events with the `[solver]` lines `forces`.
fn forces_plan(contact: &str, speed_kmh: f64, seconds: f64, forces: &str) -> Plan {
    let text = format!(
        r#"[sweep]
speeds_kmh = [{speed_kmh}]
durations_s = [{seconds}]
[road]
flat = true
events = [{{ kind = "bump", height_m = {BUMP_H_M}, length_m = {BUMP_L_M}, at_m = [{BUMP_AT_M}] }}, {{ kind = "pothole", depth_m = {HOLE_D_M}, length_m = {HOLE_L_M}, at_m = [{HOLE_AT_M}], side = "right" }}]
[solver]
settle_s = 1
contact = "{contact}"
{forces}[output]
checkpoint_s = 1
psd_resolution_hz = 0.5
"#
    );
    Plan::new(Scenarios::parse(&text, "events", Path::new(".")).unwrap(), None, None).unwrap()
}

/// The ride's record and each wheel's position along the ride at every step (m), from the
/// front axle at 0 when measurement starts.
fn ride(plan: &Plan) -> (RideSeries, Vec<[f64; 4]>) {
    let s = &plan.expansion.scenarios[0];
    let series = record_ride(plan, s, f64::INFINITY);
    let wheelbase = plan.expansion.design_points[0].params.vehicle.wheelbase();
    let x = (0..series.road_m.len())
        .map(|i| {
            let front = i as f64 * plan.dt_s * s.speed_m_s();
            [front, front, front - wheelbase, front - wheelbase]
        })
        .collect();
    (series, x)
}

/// Which wheels run on the right track: [FR, FL, RR, RL].
const RIGHT: [bool; 4] = [true, false, true, false];

#[test]
fn point_contact_reads_the_events_under_the_wheel_centre() {
    let plan = event_plan("point", 20.0, 6.0);
    let (series, x) = ride(&plan);
    let dx = plan.roads.grids[0].dx_m;
    let (mut interior, mut near_edge) = (0.0f64, 0.0f64);
    for (q, x) in series.road_m.iter().zip(&x) {
        for w in 0..4 {
            let error = (q[w] - elevation_m(x[w], RIGHT[w])).abs();
            // Linear interpolation between samples dx apart: κ·dx²/8 on the arc (κ = 1/R), and
            // up to a quarter of the jump or kink across one sample at the events' edges.
            let edges = [BUMP_AT_M, BUMP_AT_M + BUMP_L_M, HOLE_AT_M, HOLE_AT_M + HOLE_L_M];
            match edges.iter().any(|e| (x[w] - e).abs() <= dx) {
                true => near_edge = near_edge.max(error),
                false => interior = interior.max(error),
            }
        }
    }
    assert!(interior < 1e-6, "{interior} m off the arc and the pothole away from their edges");
    assert!(near_edge <= HOLE_D_M, "{near_edge} m off at an edge");
    let deepest = |w: usize| series.road_m.iter().map(|q| q[w]).fold(f64::INFINITY, f64::min);
    let highest = |w: usize| series.road_m.iter().map(|q| q[w]).fold(f64::NEG_INFINITY, f64::max);
    for w in 0..4 {
        assert!((highest(w) - BUMP_H_M).abs() < 1e-5, "wheel {w} tops the bump at {}", highest(w));
    }
    assert!((deepest(0) + HOLE_D_M).abs() < 1e-12 && (deepest(2) + HOLE_D_M).abs() < 1e-12);
    assert_eq!([deepest(1), deepest(3)], [0.0, 0.0], "the left wheels miss a right-hand pothole");
}

#[test]
fn the_footprint_averages_the_events_over_the_contact_patch() {
    let plan = event_plan("footprint", 20.0, 6.0);
    let patch_m = plan.expansion.design_points[0].params.tyre.patch_length;
    let (series, x) = ride(&plan);
    // The patch average of the closed form, by the midpoint rule on 2 000 strips.
    let average = |x: f64, right: bool| {
        let n = 2000;
        (0..n).map(|k| elevation_m(x - patch_m / 2.0 + (k as f64 + 0.5) * patch_m / n as f64, right)).sum::<f64>()
            / n as f64
    };
    let mut worst_bump = 0.0f64;
    let mut worst_hole = 0.0f64;
    for (q, x) in series.road_m.iter().zip(&x) {
        for w in 0..4 {
            let error = (q[w] - average(x[w], RIGHT[w])).abs();
            match x[w] < 10.0 {
                true => worst_bump = worst_bump.max(error),
                false => worst_hole = worst_hole.max(error),
            }
        }
    }
    // The footprint's along-track filter is the patch's sinc inside the road band (up to 10
    // cycles/m) only, so at the arc's kinks and the pothole's steps it differs from the exact
    // average by what lies beyond the band; the point contact is off by the whole step there.
    assert!(worst_bump < 1e-3 * BUMP_H_M, "bump: {worst_bump} m off the patch average");
    assert!(worst_hole < 0.05 * HOLE_D_M, "pothole: {worst_hole} m off the patch average");
}

/// A bump on a flat road at 20, 30 and 40 km/h: every DOF's acceleration is the linear
/// model's response to the wheel inputs the ride read, computed in the frequency domain
/// (pole–residue H(f) of M z̈ + C ż + K z = Kq q + Cq q̇, FFT of the inputs over a window the
/// response has died out in), not by stepping.
#[test]
fn a_bump_ride_is_the_linear_models_response_to_its_wheel_inputs() {
    for speed_kmh in [20.0, 30.0, 40.0] {
        let plan = event_plan("footprint", speed_kmh, 12.0);
        let (series, _) = ride(&plan);
        let params = &plan.expansion.design_points[0].params;
        let poles = PoleResidue::new(&LinearModel::full(params));
        let wheels: Vec<Vec<f64>> = (0..4).map(|w| series.road_m.iter().map(|q| q[w]).collect()).collect();
        let response = response_by_fft(&wheels, series.dt_s, |f| {
            let h = poles.displacement_response(f);
            let omega2 = (2.0 * std::f64::consts::PI * f).powi(2);
            (0..DOF_NAMES.len()).map(|d| (0..4).map(|w| h[(d, w)] * -omega2).collect()).collect()
        });
        for (d, name) in DOF_NAMES.iter().enumerate() {
            let expected = &response[d][..series.road_m.len()];
            let peak = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let error = series.acceleration.iter().zip(expected).fold(0.0f64, |m, (a, e)| m.max((a[d] - e).abs()));
            // Central differences shift a mode's frequency by O((ωΔt)²): about 2e-3 at the
            // wheel hop's 10 Hz with Δt = 1 ms, less for every slower mode.
            assert!(error < 2e-3 * peak, "{speed_kmh} km/h, {name}: {error} m/s² off the response (peak {peak})");
            assert!(peak > 0.5, "{speed_kmh} km/h, {name}: the bump barely moves it ({peak} m/s²)");
        }
    }
}

/// The same bump rides' tyre forces and suspension travels (`ride`'s tyre_force and
/// suspension_travel columns) are the linear model's response too: travel
/// z_r + lever·α + track·β − z_w and tyre force (k_t + iωc_t)·(q_w − z_w) from the displacement
/// responses, about the static loads of the model's static equilibrium.
#[test]
fn a_bump_rides_tyre_forces_and_suspension_travels_are_the_linear_models_response() {
    for speed_kmh in [20.0, 40.0] {
        let plan = event_plan("footprint", speed_kmh, 12.0);
        let (series, _) = ride(&plan);
        let params = &plan.expansion.design_points[0].params;
        let v = &params.vehicle;
        let poles = PoleResidue::new(&LinearModel::full(params));
        let statics = StaticEquilibrium::of(params);
        let corners = [(v.a, v.c), (v.a, -v.c), (-v.b, v.d), (-v.b, -v.d)];
        let wheels: Vec<Vec<f64>> = (0..4).map(|w| series.road_m.iter().map(|q| q[w]).collect()).collect();
        let response = response_by_fft(&wheels, series.dt_s, |f| {
            let h = poles.displacement_response(f);
            let tyre = Complex64::new(v.tyre_stiffness, 2.0 * std::f64::consts::PI * f * v.tyre_damping);
            let mut rows: Vec<Vec<Complex64>> = (0..4)
                .map(|w| (0..4).map(|j| tyre * (if j == w { 1.0 } else { 0.0 } - h[(3 + w, j)])).collect())
                .collect();
            rows.extend((0..4).map(|w| {
                let (lever, track) = corners[w];
                (0..4).map(|j| h[(0, j)] + h[(1, j)] * lever + h[(2, j)] * track - h[(3 + w, j)]).collect()
            }));
            rows
        });
        for w in 0..4 {
            let recorded: [Vec<f64>; 2] = [
                series.tyre_force_n.iter().map(|f| f[w] - statics.tyre_load_n[w]).collect(),
                series.suspension_travel_m.iter().map(|s| s[w]).collect(),
            ];
            for (kind, (got, expected)) in ["tyre force", "travel"].iter().zip(recorded.iter().zip([w, 4 + w])) {
                let expected = &response[expected][..got.len()];
                let peak = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let error = got.iter().zip(expected).fold(0.0f64, |m, (a, e)| m.max((a - e).abs()));
                assert!(
                    error < 2e-3 * peak,
                    "{speed_kmh} km/h, wheel {w} {kind}: {error} off the response (peak {peak})"
                );
            }
            let peak_force = recorded[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(peak_force > 500.0, "{speed_kmh} km/h, wheel {w}: the bump barely loads the tyre ({peak_force} N)");
        }
    }
}

/// On a class B road at 30 km/h, bumps of growing height raise the crest factor and VDV of
/// the seat's vertical axis, and raise a_w less (an r.m.s. spreads the bumps' peaks over the
/// ride; VDV's fourth power and the crest factor keep them).
#[test]
fn crest_factor_and_vdv_grow_with_bump_height_faster_than_a_w() {
    let dir = tempfile::tempdir().unwrap();
    let heights = [0.025, 0.05, 0.075, 0.1];
    let mut text = String::from(
        r#"[[sweep]]
classes = ["B"]
speeds_kmh = [30]
durations_s = [60]
seeds = [3]
events = []
"#,
    );
    for h in heights {
        text += &format!(
            r#"[[sweep]]
classes = ["B"]
speeds_kmh = [30]
durations_s = [60]
seeds = [3]
events = [{{ kind = "bump", height_m = {h}, length_m = 3.7, every_m = 100 }}]
"#
        );
    }
    text += r#"[solver]
settle_s = 2
[output]
checkpoint_s = 30
"#;
    let out = run_text(dir.path(), "heights", &text);
    let sc = table(&out, "scenarios");
    let ids = column_f64(&sc, column::SCENARIO_ID).unwrap();
    let by_id = |name: &str| {
        let v = column_f64(&sc, name).unwrap();
        let mut rows: Vec<(f64, f64)> = ids.iter().copied().zip(v).collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows.into_iter().map(|(_, v)| v).collect::<Vec<f64>>()
    };
    let (aw, vdv, crest) = (by_id("aw_seat_z_m_s2"), by_id("vdv_seat_z_m_s175"), by_id("crest_factor_seat_z"));
    let events = column_opt_str(&sc, "road_events").unwrap();
    assert_eq!(events.iter().filter(|e| e.is_none()).count(), 1);
    eprintln!("bump heights none, {heights:?} m: a_w {aw:.3?} m/s², VDV {vdv:.2?} m/s^1.75, crest factor {crest:.2?}");
    for i in 1..aw.len() {
        assert!(
            aw[i] > aw[i - 1] && vdv[i] > vdv[i - 1] && crest[i] > crest[i - 1],
            "row {i}: {aw:?} {vdv:?} {crest:?}"
        );
        let (aw_growth, vdv_growth) = (aw[i] / aw[i - 1], vdv[i] / vdv[i - 1]);
        assert!(vdv_growth > aw_growth, "row {i}: VDV ×{vdv_growth}, a_w ×{aw_growth}");
    }
}

#[test]
fn bad_events_and_the_spectral_path_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| write_file(dir.path(), name, text);
    let sweep = r#"[sweep]
classes = ["B"]
speeds_kmh = [30]
durations_s = [30]
seeds = [1]
"#;
    let bump = "events = [{ kind = \"bump\", height_m = 0.075, length_m = 3.7, every_m = 250 }]\n";
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "no_height.toml",
            format!(
                r#"{sweep}[road]
events = [{{ kind = "bump", length_m = 3, at_m = [9] }}]
"#
            ),
            &["road.events[0]", "a bump needs `height_m`"],
        ),
        (
            "kind.toml",
            format!(
                r#"{sweep}[road]
events = [{{ kind = "ramp", length_m = 3, at_m = [9] }}]
"#
            ),
            &["kind.toml", "ramp"],
        ),
        (
            "flat_classes.toml",
            format!(
                r#"{sweep}[road]
flat = true
{bump}"#
            ),
            &["sweep.classes", "road.flat = true is the road"],
        ),
        (
            "flat_empty.toml",
            r#"[sweep]
speeds_kmh = [30]
durations_s = [30]
[road]
flat = true
"#
            .into(),
            &["road.flat = true with no road events"],
        ),
        (
            "overlap.toml",
            format!(
                r#"{sweep}[road]
events = [{{ kind = "pothole", depth_m = 0.05, length_m = 2, every_m = 1 }}]
"#
            ),
            &["road.events[0].every_m = 1", "do not overlap"],
        ),
    ];
    for (name, text, needles) in cases {
        let file = write(name, &text);
        let out = dir.path().join(name.replace(".toml", ""));
        refused(&ridesweep(&["run", &file, "--out", out.to_str().unwrap(), "--backend", "cpu"]), needles);
        assert!(!out.exists(), "{name}: output written for a refused file");
    }
    let file = write(
        "spectral.toml",
        &format!(
            r#"{sweep}[road]
{bump}"#
        ),
    );
    let out = dir.path().join("spectral");
    refused(
        &ridesweep(&["run", &file, "--out", out.to_str().unwrap(), "--method", "spectral"]),
        &["--method spectral needs a stationary random road", "bump 0.075x3.7 m every 250 m"],
    );
    assert!(!out.exists());
}

/// The same bump at 50 km/h with the default unilateral tyres: `ride`'s contact forces never
/// fall below zero, the wheels fly where the linear model's tyres pull, and the two rides
/// are the same until the first wheel leaves the road.
#[test]
fn unilateral_tyres_leave_the_road_where_linear_ones_pull() {
    let (unilateral, _) = ride(&forces_plan("footprint", 50.0, 6.0, ""));
    let (linear, _) = ride(&event_plan("footprint", 50.0, 6.0));
    let lowest = |s: &RideSeries| s.tyre_force_n.iter().flatten().fold(f64::INFINITY, |m, f| m.min(*f));
    assert!(lowest(&linear) < -100.0, "the linear tyre pulls ({} N)", lowest(&linear));
    assert_eq!(lowest(&unilateral), 0.0, "a unilateral tyre never pulls");
    let flight = unilateral.tyre_force_n.iter().filter(|f| f.iter().any(|&x| x <= 0.0)).count();
    let first = unilateral.tyre_force_n.iter().position(|f| f.iter().any(|&x| x <= 0.0)).unwrap();
    assert!(flight > 20, "{flight} steps with a wheel in the air");
    assert_eq!(unilateral.acceleration[..first], linear.acceleration[..first], "the same ride until lift-off");
}

/// `validate --against spectral` compares only where the linear model holds: a class E road
/// at 120 km/h, whose tyres the spectral path expects off the road a fifth of the time, is
/// named and left out; class B at the same speed is compared.
#[test]
fn validate_against_spectral_leaves_out_rides_outside_the_linear_model() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_file(
        dir.path(),
        "outside.toml",
        r#"[sweep]
classes = ["B", "E"]
speeds_kmh = [120]
durations_s = [60]
seeds = [1, 2]
[output]
checkpoint_s = 5
psd_resolution_hz = 0.5
"#,
    );
    let o = ridesweep(&["validate", &file, "--against", "spectral", "--json", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let outside: Vec<&str> =
        report["outside_linear_model"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(outside, ["class E 120 km/h 60 s point 0"]);
    let groups: Vec<&str> =
        report["metrics"].as_array().unwrap().iter().map(|m| m["group"].as_str().unwrap()).collect();
    assert!(groups.iter().all(|g| g.starts_with("class B")) && !groups.is_empty(), "{groups:?}");
}

/// A study beside the linear model: the same bump rides on both (a `[[sweep]]` of linear tyres
/// without stops), paired by `analyze` into `analysis/linear_model_effect.parquet` and its
/// summary, and each model its own series elsewhere.
#[test]
fn analyze_sets_the_default_forces_beside_the_linear_model() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = "speeds_kmh = [30, 50]\ndurations_s = [25]\n";
    let out = run_text(
        dir.path(),
        "beside",
        &format!(
            r#"[[sweep]]
{sweep}[[sweep]]
{sweep}tyre_contact = "linear"
bump_stops = false
[road]
flat = true
events = [{{ kind = "bump", height_m = 0.1, length_m = 3.7, every_m = 50 }}]
[solver]
contact = "point"
[output]
checkpoint_s = 5
psd_resolution_hz = 0.5
"#
        ),
    );
    let o = ridesweep(&["analyze", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Against the linear model"), "{text}");
    assert!(text.contains("flat · bump 0.1x3.7 m every 50 m · linear tyres, no stops at 50 km/h"), "{text}");
    let (_, t) = ridesweep::output::table::read_parquet(&out.join("analysis/linear_model_effect.parquet")).unwrap();
    assert_eq!(column_f64(&t, column::SPEED_KMH).unwrap(), vec![30.0, 50.0]);
    assert_eq!(column_f64(&t, "rides").unwrap(), vec![1.0, 1.0]);
    let flight = column_f64(&t, "lift_off_fraction_rear").unwrap();
    let tensile = column_f64(&t, "tensile_fraction_linear_rear").unwrap();
    let vdv = column_f64(&t, "vdv_seat_z_m_s175_ratio").unwrap();
    assert!(flight[1] > 0.01 && tensile[1] > 0.0, "at 50 km/h the wheels fly: {flight:?}, {tensile:?}");
    assert!((vdv[1] - 1.0).abs() > 1e-3, "flight changes the VDV: ×{}", vdv[1]);
}
