//! Speed profiles (`[sweep] profiles`): a flat profile is its constant speed to the bit; on a
//! varying one the wheels read the road at ∫v dt; bad profiles and the spectral path are
//! refused before anything is written.

mod common;

use std::path::Path;

use common::{refused, ridesweep, run_text, table};
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_opt_str};
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;
use ridesweep::solve::record::record_ride;

#[test]
fn a_flat_profile_gives_the_bits_of_its_constant_speed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("flat.toml"), "name = \"flat\"\nt_s = [0, 7]\nspeed_kmh = [63, 63]\n").unwrap();
    let out = run_text(
        dir.path(),
        "sweep",
        r#"[sweep]
classes = ["C"]
speeds_kmh = [63]
profiles = ["flat.toml"]
durations_s = [9]
distances_m = [120]
seeds = [4]
[solver]
settle_s = 1
[output]
checkpoint_s = 3
psd_resolution_hz = 0.5
"#,
    );
    let sc = table(&out, "scenarios");
    assert_eq!(column_opt_str(&sc, "profile").unwrap(), [None, None, Some("flat".into()), Some("flat".into())]);
    let ids = column_f64(&sc, column::SCENARIO_ID).unwrap();
    // Rows 0, 1: 63 km/h for 9 s and for 120 m; rows 2, 3: the same on the flat profile.
    for name in ["scenarios", "organs", "dose"] {
        let t = table(&out, name);
        let schema = t[0].schema();
        let id = column_f64(&t, column::SCENARIO_ID).unwrap();
        for field in schema.fields() {
            let Ok(values) = column_f64(&t, field.name()) else { continue };
            if field.name() == "scenario_id" {
                continue;
            }
            for (constant, profile) in [(ids[0], ids[2]), (ids[1], ids[3])] {
                let a: Vec<u64> = (0..id.len()).filter(|&i| id[i] == constant).map(|i| values[i].to_bits()).collect();
                let b: Vec<u64> = (0..id.len()).filter(|&i| id[i] == profile).map(|i| values[i].to_bits()).collect();
                assert!(!a.is_empty() && a == b, "{name}.{}: constant {a:?}, flat profile {b:?}", field.name());
            }
        }
    }
}

/// On the urban stop-and-go cycle the rear wheels read the road where ∫v dt puts them at
/// every step (the profile's t = 0 where measurement starts, settling before it).
#[test]
fn the_wheels_read_the_road_at_the_integral_of_the_speed() {
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let text = r#"[sweep]
classes = ["B"]
profiles = ["profiles/urban.toml"]
durations_s = [70]
seeds = [1]
[solver]
settle_s = 3
contact = "point"
[output]
checkpoint_s = 10
"#;
    let plan = Plan::new(Scenarios::parse(text, "urban", &scenarios).unwrap(), None, None).unwrap();
    let s = &plan.expansion.scenarios[0];
    let profile = s.profile.clone().unwrap();
    let series = record_ride(&plan, s, 70.0);
    let road = plan.roads.get(&[plan.road_of[0]]).remove(0);
    let scale = s.roughness.road_scale();
    let dx = road.grid.dx_m;
    let mut worst: f64 = 0.0;
    let mut moved = 0;
    for (i, q) in series.road_m.iter().enumerate() {
        let t = i as f64 * plan.dt_s;
        // (Standing at the start, round-off may put it a hair behind x = 0.)
        let pos = ((profile.distance_m(t) - profile.distance_m(-3.0)) / dx).max(0.0);
        let (k, f) = (pos.floor() as usize, pos - pos.floor());
        // Rear right wheel.
        let expected = scale * (road.samples[k][2] + f * (road.samples[k + 1][2] - road.samples[k][2]));
        worst = worst.max((q[2] - expected).abs());
        moved += (i > 0 && q[2] != series.road_m[i - 1][2]) as usize;
    }
    let amplitude = series.road_m.iter().fold(0.0f64, |m, q| m.max(q[2].abs()));
    assert!(worst < 1e-9 * amplitude, "wheel input off the road at ∫v dt by {worst:e} m (road {amplitude:e} m)");
    // It stands still for 5 + 5 + 4 s of every 65, and the second period starts with 5 s more:
    // 19 s of the first 70 s.
    let standing = series.road_m.len() - 1 - moved;
    assert!((18_990..19_010).contains(&standing), "{standing} steps without a change of input");
}

#[test]
fn bad_profiles_and_the_spectral_path_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("open.toml"), "name = \"open\"\nt_s = [0, 5]\nspeed_kmh = [30, 50]\n").unwrap();
    std::fs::write(dir.path().join("go.csv"), "t_s,speed_kmh\n0,0\n4,40\n9,0\n").unwrap();
    let sweep = |profile: &str| {
        format!(
            r#"[sweep]
classes = ["B"]
profiles = ["{profile}"]
durations_s = [30]
seeds = [1]
"#
        )
    };
    let cases: Vec<(&str, String, &[&str], &[&str])> = vec![
        ("open", sweep("open.toml"), &["open.toml", "sweep.profiles[0]", "must end at its first speed"], &[]),
        ("missing", sweep("nowhere.toml"), &["nowhere.toml", "sweep.profiles[0]"], &[]),
        (
            "spectral",
            sweep("go.csv"),
            &["--method spectral", "speed profile `go`", "time path"],
            &["--method", "spectral"],
        ),
    ];
    for (name, text, needles, extra) in cases {
        let file = dir.path().join(format!("{name}_sweep.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join(name);
        let mut args = vec!["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        refused(&ridesweep(&args), needles);
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
}

/// Rides of `profiles` (file name, TOML text) on class B, seed 1, `duration_s` each, with
/// `output` added to the `[output]` table; returns (profile, msdv_x_m_s15, msdv_m_s15) per row.
/// The paper's axes: its fore-aft channel is the profile's acceleration and the road's tiny
/// α̇²g, which these closed forms hold; ISO's adds the body's pitch and its tilt under gravity
/// (`solve::tests::constant_braking_settles_at_the_closed_form_pitch_and_axle_loads`).
fn fore_aft_rides(profiles: &[(String, String)], output: &str, duration_s: f64) -> Vec<(String, f64, f64)> {
    let dir = tempfile::tempdir().unwrap();
    for (file, text) in profiles {
        std::fs::write(dir.path().join(file), text).unwrap();
    }
    let list: Vec<String> = profiles.iter().map(|(f, _)| format!("\"{f}\"")).collect();
    let text = format!(
        r#"[sweep]
classes = ["B"]
profiles = [{}]
durations_s = [{duration_s}]
seeds = [1]
[solver]
axes = "paper"
[output]
psd_resolution_hz = 0.5
{output}"#,
        list.join(", ")
    );
    let out = run_text(dir.path(), "sweep", &text);
    let sc = table(&out, "scenarios");
    let names = column_opt_str(&sc, "profile").unwrap();
    let (x, total) = (column_f64(&sc, column::MSDV_X).unwrap(), column_f64(&sc, column::MSDV).unwrap());
    names.into_iter().zip(x).zip(total).map(|((n, x), t)| (n.unwrap_or_default(), x, t)).collect()
}

/// A profile file from knots (s, km/h).
fn profile_toml(name: &str, knots: &[(f64, f64)]) -> (String, String) {
    let t: Vec<String> = knots.iter().map(|k| k.0.to_string()).collect();
    let v: Vec<String> = knots.iter().map(|k| k.1.to_string()).collect();
    (format!("{name}.toml"), format!("name = \"{name}\"\nt_s = [{}]\nspeed_kmh = [{}]\n", t.join(", "), v.join(", ")))
}

/// 36 km/h − A·cos(2πt/10 s), A = 0, 10, 20 km/h, knots every 0.25 s: the fore-aft MSDV grows
/// with A and is, after the road's tiny α̇²g part, that of the acceleration sine through Wf:
/// MSDV² = T·(a·|Wf(0.1 Hz)|)²/2, |Wf(0.1 Hz)| = 0.695 from ISO 2631-1 Table 3, and the
/// amplitude a = A·ω·sinc²(ωh/2) of the piecewise-linear profile's staircase of slopes at its
/// fundamental (each slope is the mean of the sine's derivative over its knot interval h, held
/// over h: two factors sinc(ωh/2)).
#[test]
fn fore_aft_msdv_is_the_sine_profiles_acceleration_through_wf() {
    let (period_s, h_s, duration_s) = (10.0, 0.25, 120.0);
    let omega = 2.0 * std::f64::consts::PI / period_s;
    let amplitudes_kmh = [0.0, 10.0, 20.0];
    let profiles: Vec<(String, String)> = amplitudes_kmh
        .iter()
        .map(|&a| {
            let knots: Vec<(f64, f64)> = (0..=(period_s / h_s) as usize)
                .map(|i| (i as f64 * h_s, 36.0 - a * (omega * i as f64 * h_s).cos()))
                .collect();
            profile_toml(&format!("sine{a}"), &knots)
        })
        .collect();
    let rides = fore_aft_rides(&profiles, "", duration_s);
    let x: Vec<f64> =
        amplitudes_kmh.iter().map(|a| rides.iter().find(|r| r.0 == format!("sine{a}")).unwrap().1).collect();
    eprintln!("fore-aft MSDV at ±0, ±10, ±20 km/h: {x:?} m/s^1.5");
    assert!(x[0] < x[1] && x[1] < x[2], "msdv_x_m_s15 does not grow with the amplitude: {x:?}");
    let half = omega * h_s / 2.0;
    let sinc2 = (half.sin() / half).powi(2);
    for (&a_kmh, &msdv) in amplitudes_kmh.iter().zip(&x).skip(1) {
        let accel = a_kmh / 3.6 * omega * sinc2;
        let want = accel * 0.695 / 2f64.sqrt() * duration_s.sqrt();
        eprintln!("±{a_kmh} km/h: {msdv:.6} against the closed form {want:.6} ({:.1e})", msdv / want - 1.0);
        // The table's three digits (±7·10⁻⁴); measured 1.4·10⁻⁴.
        assert!((msdv / want - 1.0).abs() < 1e-3, "±{a_kmh} km/h: {msdv} vs {want}");
    }
    // The flat profile keeps only α̇²g: measured 9·10⁻⁵ of the ±10 km/h ride's.
    assert!(x[0] < 1e-3 * x[1], "flat profile: {} against {}", x[0], x[1]);
}

/// A class-B ride on the urban stop-and-go cycle sickens more, fore and aft, than the same
/// ride at the cycle's mean speed, and the difference is the profile's acceleration: the
/// cycle about its mean with its accelerations scaled by 0 (the constant mean speed), 1/2
/// and 1 (the cycle itself) gives a fore-aft MSDV in proportion, the distance driven and the
/// mean speed held. The paper's total is unchanged by the option's default, and counts the
/// fore-aft channel when asked.
#[test]
fn the_urban_cycles_fore_aft_msdv_comes_from_its_acceleration() {
    let urban =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/profiles/urban.toml")).unwrap();
    let value: toml::Value = toml::from_str(&urban).unwrap();
    let list = |key: &str| -> Vec<f64> {
        value[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap())
            .collect()
    };
    let (t, v) = (list("t_s"), list("speed_kmh"));
    // The mean of the piecewise-linear cycle, by trapezoids.
    let area: f64 = t.windows(2).zip(v.windows(2)).map(|(t, v)| 0.5 * (v[0] + v[1]) * (t[1] - t[0])).sum();
    let mean_kmh = area / (t[t.len() - 1] - t[0]);
    let scaled =
        |k: f64| -> Vec<(f64, f64)> { t.iter().zip(&v).map(|(&t, &v)| (t, mean_kmh + k * (v - mean_kmh))).collect() };
    let profiles = vec![
        profile_toml("still", &scaled(0.0)),
        profile_toml("half", &scaled(0.5)),
        profile_toml("urban", &scaled(1.0)),
    ];
    let rides = fore_aft_rides(&profiles, "", 130.0);
    let x = |name: &str| rides.iter().find(|r| r.0 == name).unwrap().1;
    let (still, half, full) = (x("still"), x("half"), x("urban"));
    eprintln!("urban cycle about {mean_kmh:.3} km/h, accelerations ×0, ×½, ×1: fore-aft MSDV {still:.5}, {half:.5}, {full:.5} m/s^1.5");
    assert!(full > 100.0 * still, "urban {full} against its mean speed {still}");
    // MSDV_x² = k²·E_a + E_road, the road's α̇²g part ~10⁻⁴ of the acceleration's, and the
    // pitch the acceleration drives adds its own α̇²g; measured ratio 2·(1 + 4·10⁻⁵).
    assert!((full / half - 2.0).abs() < 1e-3, "×1 / ×½ = {}", full / half);
    // The total: the paper's five channels by default, the fore-aft one added when asked.
    let paper_total = rides.iter().find(|r| r.0 == "urban").unwrap().2;
    let counted = fore_aft_rides(&profiles[2..], "msdv_fore_aft = true\n", 130.0);
    let (x_again, with_x) = (counted[0].1, counted[0].2);
    assert_eq!(x_again.to_bits(), full.to_bits(), "the option changes the channel itself");
    let want = (paper_total * paper_total + full * full).sqrt();
    assert!((with_x / want - 1.0).abs() < 1e-12, "total with fore-aft {with_x}, root-sum-square {want}");
}

/// `analyze` takes the profiles as factors of the fore-aft MSDV, and `report` draws it against
/// speed with each profile a series of its own at its mean speed: the figure's points are the
/// dataset's means over seeds (the paper's axes, as [`fore_aft_rides`]).
#[test]
fn analyze_and_report_show_the_fore_aft_msdv_of_each_profile() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/profiles");
    let text = format!(
        r#"[sweep]
classes = ["B"]
speeds_kmh = [22.5, 60]
profiles = ["{}"]
durations_s = [65]
seeds = [1, 2]
[solver]
settle_s = 5
axes = "paper"
[output]
checkpoint_s = 20
psd_resolution_hz = 0.5
"#,
        shipped.join("urban.toml").display()
    );
    let out = run_text(dir.path(), "sweep", &text);
    let analysis = ridesweep::analysis::analyze::analyze(&out, Default::default()).unwrap();
    let r = analysis
        .partial_correlations
        .iter()
        .find(|c| c.response == "msdv_x_m_s15" && c.factor == "profile_urban")
        .expect("msdv_x_m_s15 against profile_urban");
    assert!(r.r > 0.99, "fore-aft MSDV against the urban indicator: r = {}", r.r);
    let (_, sections) = ridesweep::report::build_sections(&out, &common::report_options(None)).unwrap();
    common::figures_read_as_drawn(&sections);
    let figure = sections.iter().flat_map(|s| &s.figures).find(|f| f.name == "msdv_x_speed_duration").expect("drawn");
    let ridesweep::report::figure::Plot::Xy(ridesweep::report::figure::XyPlot { series, .. }) = &figure.plot else {
        panic!("an x-y figure")
    };
    let sc = table(&out, "scenarios");
    let (names, x) = (column_opt_str(&sc, "profile").unwrap(), column_f64(&sc, column::MSDV_X).unwrap());
    let speed = column_f64(&sc, column::SPEED_KMH).unwrap();
    let urban: Vec<usize> = (0..names.len()).filter(|&i| names[i].as_deref() == Some("urban")).collect();
    let mean = urban.iter().map(|&i| x[i]).sum::<f64>() / urban.len() as f64;
    let drawn = series.iter().find(|s| s.name == "class B · urban").expect("the urban series");
    assert_eq!(drawn.points, vec![(speed[urban[0]], mean)], "the urban point");
    let constant = series.iter().find(|s| s.name == "class B").expect("the constant speeds");
    assert_eq!(constant.points.len(), 2);
    assert!(constant.points.iter().all(|p| p.1 < 1e-2 * mean), "{:?} against {mean}", constant.points);
}
