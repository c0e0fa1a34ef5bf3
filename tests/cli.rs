//! The command line as a user meets it: `params`, `modal`, `road`, `evaluate`, `run` on
//! scenarios/quick.toml (with the physics it must show), `analyze`, and the dataset read by
//! pyarrow, DuckDB, polars and pandas (RIDESWEEP_PYTHON; ignored unless asked for).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::{refused, ridesweep, run_quick, stderr, stdout, write_file};
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_str, read_parquet};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

#[test]
fn params_dump_prints_the_full_set_and_reads_back() {
    let o = ridesweep(&["params", "--dump"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table: toml::Table = stdout(&o).parse().expect("the dump is TOML");
    for section in ["vehicle", "seat", "tyre", "human"] {
        assert!(table.contains_key(section), "{section}");
    }
    assert_eq!(table["human"]["stiffness"].as_table().unwrap().len(), 12);
    let dir = tempfile::tempdir().unwrap();
    let dump = dir.path().join("dump.toml");
    std::fs::write(&dump, stdout(&o)).unwrap();
    let again = ridesweep(&["params", "--dump", "--params", dump.to_str().unwrap()]);
    assert_eq!(stdout(&again), stdout(&o));
    let partial = dir.path().join("partial.toml");
    std::fs::write(&partial, "[seat]\ng = 0.1\n").unwrap();
    let o = ridesweep(&["params", "--dump", "--params", partial.to_str().unwrap()]);
    let table: toml::Table = stdout(&o).parse().unwrap();
    assert_eq!(table["seat"]["g"].as_float(), Some(0.1));
    assert_eq!(table["seat"]["h"].as_float(), Some(0.37));
}

#[test]
fn bad_parameter_files_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (text, key) in [
        ("[vehicle]\nsprung_mas = 1\n", "vehicle.sprung_mas"),
        ("[human.mass]\npelvis = -3\n", "human.mass.pelvis"),
        ("[vehicle]\ntyre_stiffness = nan\n", "vehicle.tyre_stiffness"),
        ("[human.stiffness]\npelvis_seat = 0\n", "human.stiffness.pelvis_seat"),
        ("[vehicle\n", "invalid TOML"),
    ] {
        let path = dir.path().join("p.toml");
        std::fs::write(&path, text).unwrap();
        let o = ridesweep(&["modal", "--params", path.to_str().unwrap()]);
        refused(&o, &[key, "p.toml"]);
        assert!(stdout(&o).is_empty());
    }
    refused(&ridesweep(&["params", "--params", "/nonexistent/p.toml"]), &["/nonexistent/p.toml"]);
}

#[test]
fn modal_json_lists_eighteen_modes_ascending() {
    let o = ridesweep(&["modal", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let natural = |list: &str| -> Vec<f64> {
        v[list].as_array().unwrap().iter().map(|m| m["natural_hz"].as_f64().unwrap()).collect()
    };
    for list in ["normal_modes", "modes"] {
        let hz = natural(list);
        assert_eq!(hz.len(), 18, "{list}");
        assert!(hz.windows(2).all(|w| w[0] <= w[1]), "{list} ascending: {hz:?}");
    }
    let modes = v["modes"].as_array().unwrap();
    for m in modes {
        for key in ["natural_hz", "damped_hz", "damping_ratio", "overdamped", "real_poles_hz", "dominant_dof"] {
            assert!(m.get(key).is_some(), "{key} in {m}");
        }
    }
    assert!(modes.iter().any(|m| m["dominant_dof"] == "sprung_z"));
    assert!(modes.iter().any(|m| m["dominant_dof"] == "head"));
    // The static equilibrium: four tyre loads that carry the whole weight.
    let statics = &v["static_equilibrium"];
    let loads: Vec<f64> = statics["tyre_load_n"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let weight = statics["total_weight_n"].as_f64().unwrap();
    assert_eq!(loads.len(), 4);
    assert!((loads.iter().sum::<f64>() - weight).abs() <= 1e-9 * weight, "{loads:?} against {weight} N");
    assert!(loads.iter().all(|&l| l > 2000.0), "{loads:?}");
}

/// The shipped road-holding study (spectral): the classic trade-off, and `analyze`'s tables.
/// More damping holds the tyres better and shortens the travel; softer springs ride better
/// and travel further; the comfort-best designs are not the road-holding-best ones.
#[test]
fn the_holding_study_shows_the_comfort_road_holding_trade_off() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("holding");
    let study = repo("scenarios/holding.toml");
    let o =
        ridesweep(&["run", study.to_str().unwrap(), "--method", "spectral", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty() && stdout(&o).is_empty(), "--quiet printed: {}{}", stdout(&o), stderr(&o));
    let o = ridesweep(&["analyze", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let r = |response: &str, factor: &str| {
        let column = format!("factor_vehicle_{factor}");
        v["partial_correlations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["response"] == response && p["factor"] == column.as_str())
            .unwrap_or_else(|| panic!("{response} × {column}"))["r"]
            .as_f64()
            .unwrap()
    };
    for axle in ["front", "rear"] {
        assert!(r(&format!("tyre_load_rms_ratio_{axle}"), &format!("suspension_damping_{axle}")) < -0.4, "{axle}");
        assert!(r(&format!("suspension_travel_rms_{axle}_m"), &format!("suspension_damping_{axle}")) < -0.8, "{axle}");
        assert!(r(&format!("suspension_travel_rms_{axle}_m"), &format!("suspension_stiffness_{axle}")) < -0.3);
        assert!(r("ovtv_m_s2", &format!("suspension_stiffness_{axle}")) > 0.5, "{axle}: stiffer springs ride worse");
    }
    // Class C at 100 km/h keeps every design inside the linear model.
    let groups = v["road_holding"]["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 1);
    let (_, holding) = read_parquet(&out.join("analysis/road_holding.parquet")).unwrap();
    assert_eq!(column_f64(&holding, column::SPEED_KMH).unwrap(), vec![100.0]);
    let (_, speeds) = read_parquet(&out.join("analysis/holding_critical_speeds.parquet")).unwrap();
    assert_eq!(column_str(&speeds, "axle").unwrap(), vec!["front", "rear"]);
    // The comfort-best and the road-holding-best design points differ.
    let (_, sc) = read_parquet(&out.join("scenarios/part-00000-of-00001.parquet")).unwrap();
    let ovtv = column_f64(&sc, column::OVTV).unwrap();
    let (front, rear) =
        (column_f64(&sc, "tyre_load_rms_ratio_front").unwrap(), column_f64(&sc, "tyre_load_rms_ratio_rear").unwrap());
    let worse: Vec<f64> = front.iter().zip(&rear).map(|(f, r)| f.max(*r)).collect();
    let argmin = |x: &[f64]| (0..x.len()).min_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
    let (comfort_best, holding_best) = (argmin(&ovtv), argmin(&worse));
    assert!(ovtv[holding_best] > 1.2 * ovtv[comfort_best], "{} vs {}", ovtv[holding_best], ovtv[comfort_best]);
    assert!(worse[comfort_best] > 1.1 * worse[holding_best], "{} vs {}", worse[comfort_best], worse[holding_best]);
}

/// Roads rough enough that the linear tyre would pull on the road: `analyze` names the
/// classes and speeds outside the linear model, on both paths.
#[test]
fn analyze_names_where_the_linear_model_does_not_hold() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rough.toml");
    std::fs::write(
        &file,
        r#"[sweep]
classes = ["B", "E"]
speeds_kmh = [60, 120]
durations_s = [60]
seeds = [1]
[solver]
settle_s = 2
"#,
    )
    .unwrap();
    for method in ["spectral", "time"] {
        let out = dir.path().join(method);
        let o = ridesweep(&[
            "run",
            file.to_str().unwrap(),
            "--method",
            method,
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let o = ridesweep(&["analyze", out.to_str().unwrap()]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let text = stdout(&o);
        let (_, after) = text.split_once("Where the linear model does not hold").expect("the road-holding lines");
        let listed = after.split("\n\n").next().unwrap();
        assert!(listed.contains("class E at 60 km/h") && listed.contains("class E at 120 km/h"), "{method}: {listed}");
        assert!(!listed.contains("class B at"), "{method}: class B holds the road: {listed}");
        let (_, t) = read_parquet(&out.join("analysis/road_holding.parquet")).unwrap();
        let class = column_str(&t, column::ROUGHNESS_CLASS).unwrap();
        // The scenarios table's names: the spectral path's probability, the time path's fraction.
        let column = if method == "spectral" { "lift_off_probability_rear" } else { "lift_off_fraction_rear" };
        let lift = column_f64(&t, column).unwrap();
        for i in 0..class.len() {
            assert_eq!(class[i] == "E", lift[i] > 1e-3, "{method}: class {} lift-off {}", class[i], lift[i]);
        }
    }
}

#[test]
fn road_writes_lines_and_wheel_inputs_and_reports_fit_and_iri() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.parquet");
    let o = ridesweep(&[
        "road",
        "--class",
        "C",
        "--length-m",
        "2000",
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let wheels = v["wheels"].as_array().unwrap();
    assert_eq!(wheels.len(), 4);
    for w in wheels {
        // One 2 km realisation: the fitted roughness scatters around the class mean (256).
        let gd = w["gd_n0_1e6_m3"].as_f64().unwrap();
        assert!((128.0..512.0).contains(&gd), "{w}");
        assert!(w["iri_m_km"].as_f64().unwrap() > 0.5, "{w}");
    }
    let (schema, batches) = read_parquet(&out).unwrap();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    for col in ["x_m", "line_00_m", "line_09_m", "wheel_fr_m", "wheel_fl_m", "wheel_rr_m", "wheel_rl_m"] {
        assert!(names.contains(&col), "{col} in {names:?}");
    }
    // From 1 m before the rides' start (where a ride on it as a measured profile starts).
    let x = column_f64(&batches, "x_m").unwrap();
    assert_eq!(x.len(), 200_101);
    assert!((x[0] + 1.0).abs() < 1e-12 && (x.last().unwrap() - 2000.0).abs() < 1e-6);
    // Same seed, same road.
    let again = dir.path().join("again.parquet");
    ridesweep(&["road", "--class", "C", "--length-m", "2000", "--seed", "1", "--out", again.to_str().unwrap()]);
    assert_eq!(
        column_f64(&read_parquet(&again).unwrap().1, "wheel_fr_m").unwrap(),
        column_f64(&batches, "wheel_fr_m").unwrap()
    );
}

#[test]
fn road_refuses_an_unknown_class_and_a_non_positive_length() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.parquet");
    let o = ridesweep(&["road", "--class", "Z", "--length-m", "100", "--out", out.to_str().unwrap()]);
    refused(&o, &["--class", "Z"]);
    let o = ridesweep(&["road", "--class", "C", "--length-m", "-5", "--out", out.to_str().unwrap()]);
    refused(&o, &["--length-m"]);
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing is written");
}

const EXAMPLE: &str = "data/examples/seat_vibration.csv";

#[test]
fn evaluate_the_shipped_example_by_iso_axes() {
    let o = ridesweep(&[
        "evaluate",
        EXAMPLE,
        "--axis",
        "seat_z=seat_z_m_s2",
        "--axis",
        "back_z=back_z_m_s2",
        "--axis",
        "feet_z=floor_z_m_s2",
        "--axis",
        "seat_x=seat_x_m_s2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for key in ["columns", "ovtv", "comfort_level", "msdv", "msi_pct"] {
        assert!(v.get(key).is_some(), "{key}");
    }
    let seat = &v["columns"]["seat_z_m_s2"];
    for key in ["rms", "weighted_rms", "vdv", "mtvv", "crest_factor", "msdv"] {
        assert!(seat[key].as_f64().is_some_and(|x| x > 0.0), "{key}: {seat}");
    }
    assert!(v["ovtv"].as_f64().unwrap() > 0.0);
    let text = ridesweep(&["evaluate", EXAMPLE, "--weighting", "Wk"]);
    assert!(text.status.success() && stdout(&text).contains("seat_z_m_s2"), "{}", stderr(&text));
}

/// The example's MSIs by hand: ISO's is the seat_z column's Wf MSDV over 3; the paper's total
/// is the root-sum-of-squares of the z columns' MSDVs over 3; and the seat's MSDV itself is
/// the ISO Wf formula (its analog transfer function, not the digital filters) applied to the
/// signal's spectrum, MSDV² = T·Σ|Wf(f_k)|²·|X_k|²·2/N² for one period T of the signal
/// repeated: evaluate's MSDV² of ten periods less that of nine, the filters long settled.
#[test]
fn evaluate_gives_isos_msi_beside_the_papers_by_hand() {
    let args = ["evaluate", EXAMPLE, "--axis", "seat_z=seat_z_m_s2", "--axis", "back_z=back_z_m_s2"];
    let o = ridesweep(&[&args[..], &["--axis", "feet_z=floor_z_m_s2", "--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let msdv = |column: &str| v["columns"][column]["msdv"].as_f64().unwrap();
    let (z, back, feet) = (msdv("seat_z_m_s2"), msdv("back_z_m_s2"), msdv("floor_z_m_s2"));
    assert_eq!(v["msdv_z"].as_f64().unwrap(), z);
    assert!((v["msi_iso_pct"].as_f64().unwrap() - z / 3.0).abs() < 1e-15);
    let total = (z * z + back * back + feet * feet).sqrt();
    assert!((v["msdv"].as_f64().unwrap() / total - 1.0).abs() < 1e-12);
    assert!((v["msi_pct"].as_f64().unwrap() / (total / 3.0) - 1.0).abs() < 1e-12);
    assert_eq!(v["msdv_axes"], "seat_z, back_z, feet_z");
    // The seat's MSDV from its spectrum.
    let text = std::fs::read_to_string(EXAMPLE).unwrap();
    let seat: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    let (n, fs) = (seat.len(), 250.0);
    let mut x: Vec<rustfft::num_complex::Complex64> = seat.iter().map(|&a| a.into()).collect();
    rustfft::FftPlanner::new().plan_fft_forward(n).process(&mut x);
    let wf = ridesweep::metrics::weighting::Weighting::Wf;
    let power: f64 = (1..n / 2)
        .map(|k| wf.response(k as f64 * fs / n as f64).norm_sqr() * x[k].norm_sqr() * 2.0 / (n * n) as f64)
        .sum();
    let by_hand = power * n as f64 / fs;
    let dir = tempfile::tempdir().unwrap();
    let repeated = |periods: usize| -> f64 {
        let rows: Vec<String> = (0..periods * n).map(|i| format!("{},{}", i as f64 / fs, seat[i % n])).collect();
        let file = write_file(dir.path(), &format!("seat{periods}.csv"), &format!("t_s,seat\n{}\n", rows.join("\n")));
        let o = ridesweep(&["evaluate", &file, "--axis", "seat_z=seat", "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o)).unwrap()["msdv_z"].as_f64().unwrap().powi(2)
    };
    let one_period = repeated(10) - repeated(9);
    eprintln!(
        "seat MSDV² of one period: evaluate {one_period:.6}, by hand {by_hand:.6} ({:+.2e})",
        one_period / by_hand - 1.0
    );
    // 5× the measured 1.9e-6: the digital Wf against its analog formula, as in the sine test.
    assert!((one_period / by_hand - 1.0).abs() < 1e-5, "{one_period} against {by_hand}");
    // The text says the JSON's ISO MSI.
    let o = ridesweep(&["evaluate", EXAMPLE, "--axis", "seat_z=seat_z_m_s2"]);
    let said = format!("MSI {:.3} % (ISO 2631-1 Annex D", z / 3.0);
    assert!(stdout(&o).contains(&said), "`{said}` not in {}", stdout(&o));
}

#[test]
fn evaluate_refuses_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| write_file(dir.path(), name, text);
    refused(&ridesweep(&["evaluate", "/nonexistent.csv", "--fs", "1000"]), &["/nonexistent.csv"]);
    let words = write("words.csv", "a,b\nx,y\nz,w\n");
    refused(&ridesweep(&["evaluate", &words, "--fs", "1000"]), &["no numeric column"]);
    refused(&ridesweep(&["evaluate", EXAMPLE, "--axis", "seat_q=seat_z_m_s2"]), &["seat_q"]);
    refused(&ridesweep(&["evaluate", EXAMPLE, "--weighting", "Wz"]), &["Wz"]);
    let nan = write(
        "nan.csv",
        &format!(
            "a\n{}",
            (0..5000).map(|i| if i == 10 { "nan".to_string() } else { "0.1".into() }).collect::<Vec<_>>().join("\n")
        ),
    );
    refused(&ridesweep(&["evaluate", &nan, "--fs", "1000", "--weighting", "Wk"]), &["column `a`", "sample 10"]);
    let short = write("short.csv", &format!("a\n{}", vec!["0.1"; 500].join("\n")));
    refused(&ridesweep(&["evaluate", &short, "--fs", "1000", "--weighting", "Wk"]), &["settling time"]);
    refused(&ridesweep(&["evaluate", &short, "--weighting", "Wk"]), &["--fs"]);
}

/// quick.toml run once for the tests that read it.
fn quick_dataset() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        run_quick(dir.path());
        dir
    })
    .path()
}

#[test]
fn quick_sweep_shows_the_expected_physics() {
    let out = quick_dataset().join("quick");
    let (_, sc) = read_parquet(&out.join("scenarios/part-00000-of-00001.parquet")).unwrap();
    let class = column_str(&sc, column::ROUGHNESS_CLASS).unwrap();
    let kind = column_str(&sc, column::RIDE_KIND).unwrap();
    let speed = column_f64(&sc, column::SPEED_KMH).unwrap();
    let seed = column_f64(&sc, column::SEED).unwrap();
    let ovtv = column_f64(&sc, column::OVTV).unwrap();
    let msi = column_f64(&sc, column::MSI).unwrap();
    assert_eq!(ovtv.len(), 36);
    let pick = |c: &str, k: &str, s: f64, sd: f64| {
        (0..ovtv.len()).find(|&i| class[i] == c && kind[i] == k && speed[i] == s && seed[i] == sd).unwrap()
    };
    for sd in [1.0, 2.0] {
        for c in ["A", "B", "C"] {
            // OVTV and MSI over a fixed time rise with speed. Over a fixed distance MSI barely
            // moves: on an n⁻² road the car that follows it feels a_w² ∝ v for t = d/v, so
            // MSDV² = a_w²·t does not depend on v (the rides: within ±12 %).
            let o: Vec<f64> = [40.0, 80.0, 120.0].iter().map(|&s| ovtv[pick(c, "duration", s, sd)]).collect();
            assert!(o[0] < o[1] && o[1] < o[2], "class {c} seed {sd}: OVTV {o:?}");
            let m: Vec<f64> = [40.0, 80.0, 120.0].iter().map(|&s| msi[pick(c, "duration", s, sd)]).collect();
            assert!(m[0] < m[1] && m[1] < m[2], "class {c} seed {sd}: MSI over 120 s {m:?}");
            let m: Vec<f64> = [40.0, 80.0, 120.0].iter().map(|&s| msi[pick(c, "distance", s, sd)]).collect();
            let spread = m.iter().copied().fold(0.0, f64::max) / m.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(spread < 1.25, "class {c} seed {sd}: MSI over 2 km {m:?}");
        }
        for s in [40.0, 80.0, 120.0] {
            // OVTV rises with the roughness class.
            let o: Vec<f64> = ["A", "B", "C"].iter().map(|c| ovtv[pick(c, "duration", s, sd)]).collect();
            assert!(o[0] < o[1] && o[1] < o[2], "{s} km/h seed {sd}: OVTV {o:?}");
        }
    }
    // MSI grows with riding time along every ride.
    let (_, dose) = read_parquet(&out.join("dose/part-00000-of-00001.parquet")).unwrap();
    let (ids, t, m) = (
        column_f64(&dose, column::SCENARIO_ID).unwrap(),
        column_f64(&dose, column::T_S).unwrap(),
        column_f64(&dose, column::MSI).unwrap(),
    );
    for i in 1..ids.len() {
        if ids[i] == ids[i - 1] {
            assert!(t[i] > t[i - 1] && m[i] > m[i - 1], "scenario {}: MSI at {} s", ids[i], t[i]);
        }
    }
    let (_, organs) = read_parquet(&out.join("organs/part-00000-of-00001.parquet")).unwrap();
    assert_eq!(column_f64(&organs, column::SCENARIO_ID).unwrap().len(), 36 * 14);
}

#[test]
fn analyze_summarises_quick_and_writes_its_tables() {
    let out = quick_dataset().join("quick");
    let o = ridesweep(&["analyze", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in ["Partial correlations", "Comfort critical speeds", "MSI against riding time"] {
        assert!(text.contains(needle), "{needle}");
    }
    for t in ["partial_correlations", "critical_speeds", "msi_time"] {
        assert!(out.join("analysis").join(format!("{t}.parquet")).exists(), "{t}");
    }
    let o = ridesweep(&["analyze", out.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let r = v["partial_correlations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["response"] == "ovtv_m_s2" && p["factor"] == "speed_kmh")
        .unwrap();
    assert!(r["r"].as_f64().unwrap() > 0.5 && r["p_value"].as_f64().unwrap() < 0.01, "{r}");
}

/// The spectral path writes the band shares and `analyze` reports the wavelengths; the time
/// path writes the table empty and reports none.
#[test]
fn spectral_datasets_carry_band_shares_and_analyze_reports_the_wavelengths() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spectral");
    let quick = repo("scenarios/quick.toml");
    let o =
        ridesweep(&["run", quick.to_str().unwrap(), "--method", "spectral", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, sens) = read_parquet(&out.join("sensitivity/part-00000-of-00001.parquet")).unwrap();
    let (ids, metrics, his, shares) = (
        column_f64(&sens, column::SCENARIO_ID).unwrap(),
        column_str(&sens, column::METRIC).unwrap(),
        column_f64(&sens, column::BAND_HI_CPM).unwrap(),
        column_f64(&sens, column::SHARE).unwrap(),
    );
    let mut sums: std::collections::BTreeMap<(i64, String), f64> = Default::default();
    for i in 0..ids.len() {
        assert!(shares[i] >= 0.0, "a negative share");
        *sums.entry((ids[i] as i64, metrics[i].clone())).or_default() += shares[i];
    }
    // 36 scenarios × (11 axes + OVTV + MSDV).
    assert_eq!(sums.len(), 36 * 13);
    assert!(sums.values().all(|s| (s - 1.0).abs() < 1e-12), "shares of a metric sum to 1");
    // The bands end at the generated band's upper edge.
    assert!(his.iter().all(|h| *h <= 10.0 + 1e-9));
    let o = ridesweep(&["analyze", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let w = v["wavelengths"].as_array().unwrap();
    assert_eq!(w.len(), 3 * 3 * 2, "classes × speeds × (OVTV, MSDV)");
    assert!(out.join("analysis/wavelengths.parquet").exists());
    // Wf peaks at 0.1–0.25 Hz: the faster the ride, the longer the waves that make one sick,
    // so the part below the generated band grows with speed.
    let below = |speed: f64| {
        w.iter()
            .find(|x| x["roughness_class"] == "C" && x["metric"] == "msdv_m_s15" && x["speed_kmh"] == speed)
            .unwrap()["below_band_share"]
            .as_f64()
            .unwrap()
    };
    assert!(
        below(40.0) < below(80.0) && below(80.0) < below(120.0),
        "{} {} {}",
        below(40.0),
        below(80.0),
        below(120.0)
    );
    let time = quick_dataset().join("quick");
    let (_, empty) = read_parquet(&time.join("sensitivity/part-00000-of-00001.parquet")).unwrap();
    assert!(column_f64(&empty, column::SCENARIO_ID).unwrap().is_empty());
    let o = ridesweep(&["analyze", time.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["wavelengths"].as_array().unwrap().is_empty());
}

#[test]
fn analyze_refuses_an_incomplete_dataset_and_names_the_missing_shard() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("half");
    let o = ridesweep(&[
        "run",
        "scenarios/quick.toml",
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--shard",
        "0/2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    refused(&ridesweep(&["analyze", out.to_str().unwrap()]), &["1/2", "missing"]);
}

/// pyarrow, DuckDB, polars and pandas read the dataset as written.
#[test]
#[ignore = "needs RIDESWEEP_PYTHON: a Python with pyarrow, duckdb, polars and pandas"]
fn python_readers_load_the_dataset() {
    let python = std::env::var("RIDESWEEP_PYTHON")
        .expect("RIDESWEEP_PYTHON: a Python with pyarrow, duckdb, polars and pandas (.ci/run makes one in .venv)");
    let out = quick_dataset().join("quick");
    let o = Command::new(python).arg(repo("tests/readers.py")).arg(&out).arg("36").output().expect("python runs");
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    eprintln!("{}", stdout(&o));
}

/// A `sobol` design on the spectral path (N = 64, three factors: N·5 evaluations):
/// `analyze` writes sobol.parquet and quantiles.parquet and ranks by ST. On the model every
/// S1 ≤ ST and Σ S1 ≤ 1 within their intervals, and the rear jounce stop, which the linear
/// model does not have, gets ST = S1 = 0 exactly. The quantiles are those of the A and B rows.
#[test]
fn a_sobol_design_decomposes_the_variance_of_every_response() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"[sweep]
classes = ["C"]
speeds_kmh = [80]
durations_s = [600]
seeds = [1]
design = "sobol"
samples = 64
design_seed = 4
[factors]
"vehicle.suspension_stiffness_front" = [24000, 36000]
"seat.g" = { dist = "truncnormal", mean = -0.2, sd = 0.15, min = -0.5, max = 0.3 }
"vehicle.jounce_stop_rate_rear" = [1e5, 3e5]
[output]
checkpoint_s = 60
"#;
    let file = write_file(dir.path(), "sobol.toml", text);
    let out = dir.path().join("sobol");
    let o = ridesweep(&["run", &file, "--out", out.to_str().unwrap(), "--method", "spectral", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ridesweep(&["analyze", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = stdout(&o);
    assert!(summary.contains("Sobol' indices") && summary.contains("factors ranked by ST"), "{summary}");
    let (_, sobol) = read_parquet(&out.join("analysis/sobol.parquet")).unwrap();
    let metric = column_str(&sobol, column::METRIC).unwrap();
    let factor = column_str(&sobol, "factor").unwrap();
    let [s1, s1_conf, st, st_conf] = ["s1", "s1_conf", "st", "st_conf"].map(|c| column_f64(&sobol, c).unwrap());
    let mut metrics = metric.clone();
    metrics.dedup();
    assert!(metrics.len() >= 5, "{metrics:?}");
    for m in &metrics {
        let rows: Vec<usize> = (0..metric.len()).filter(|&i| &metric[i] == m).collect();
        assert_eq!(rows.len(), 3, "{m}");
        for &i in &rows {
            assert!(
                s1[i] - s1_conf[i] <= st[i] + st_conf[i],
                "{m} {}: S1 {} ± {} > ST {} ± {}",
                factor[i],
                s1[i],
                s1_conf[i],
                st[i],
                st_conf[i]
            );
            if factor[i] == "vehicle.jounce_stop_rate_rear" {
                assert_eq!((s1[i], st[i]), (0.0, 0.0), "{m}: the stop moves nothing on the linear model");
            }
        }
        let sum: f64 = rows.iter().map(|&i| s1[i]).sum();
        let conf = rows.iter().map(|&i| s1_conf[i].powi(2)).sum::<f64>().sqrt();
        assert!(sum - conf <= 1.0, "{m}: Σ S1 = {sum} ± {conf}");
    }
    // OVTV: the seat position and the front spring carry the variance.
    let ovtv_st =
        |f: &str| (0..metric.len()).find(|&i| metric[i] == "ovtv_m_s2" && factor[i] == f).map(|i| st[i]).unwrap();
    assert!(ovtv_st("seat.g") > 0.5 && ovtv_st("vehicle.suspension_stiffness_front") > 0.01);
    // quantiles.parquet against the A and B rows of the scenarios table.
    let (_, q) = read_parquet(&out.join("analysis/quantiles.parquet")).unwrap();
    let (qm, p50, points) = (
        column_str(&q, column::METRIC).unwrap(),
        column_f64(&q, "p50").unwrap(),
        column_f64(&q, "design_points").unwrap(),
    );
    let row = qm.iter().position(|m| m == "ovtv_m_s2").unwrap();
    let (_, sc) = read_parquet(&out.join("scenarios/part-00000-of-00001.parquet")).unwrap();
    let (matrix, ovtv) = (column_str(&sc, column::SOBOL_MATRIX).unwrap(), column_f64(&sc, column::OVTV).unwrap());
    let mut drawn: Vec<f64> =
        (0..ovtv.len()).filter(|&i| matrix[i] == "A" || matrix[i] == "B").map(|i| ovtv[i]).collect();
    drawn.sort_by(f64::total_cmp);
    assert_eq!((points[row], drawn.len()), (128.0, 128));
    assert!((p50[row] - 0.5 * (drawn[63] + drawn[64])).abs() < 1e-12, "{} vs {}", p50[row], drawn[63]);
    // The report draws the indices with their intervals, as analyze wrote them.
    let (_, sections) = ridesweep::report::build_sections(&out, &common::report_options(None)).unwrap();
    common::figures_read_as_drawn(&sections);
    let figure = sections.iter().flat_map(|s| &s.figures).find(|f| f.title == "Sobol' indices of ovtv_m_s2").unwrap();
    let ridesweep::report::figure::Plot::Bars(ridesweep::report::figure::BarPlot {
        categories, values, errors, ..
    }) = &figure.plot
    else {
        panic!("bars")
    };
    let k = categories.iter().position(|c| c == "seat.g").unwrap();
    let i = (0..metric.len()).find(|&i| metric[i] == "ovtv_m_s2" && factor[i] == "seat.g").unwrap();
    assert_eq!((values[k][1], errors[k][1]), (st[i], st_conf[i]));
}

/// `bench` ends with a whole run of 16 rides on the default backend, phase by phase: the
/// phases are each measured, and together they are the run's wall time less what `run`
/// spends outside its evaluator and its tables (claiming the directory, the manifest).
#[test]
fn bench_itemises_a_whole_run() {
    let o = ridesweep(&["bench", "--cpu-only", "--scenarios", "1", "--sim-s", "2", "--whole-run-s", "3", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let run = rows.iter().find(|r| r["path"].as_str().unwrap().starts_with("run-16x3s-")).expect("the whole-run row");
    assert_eq!(run["scenarios"], 16);
    let p = &run["phases"];
    let names =
        ["startup_s", "plan_s", "road_design_s", "first_blocks_s", "backend_choice_s", "integrate_s", "write_s"];
    let phases: Vec<f64> = names.iter().map(|n| p[n].as_f64().unwrap_or_else(|| panic!("{n}: {p}"))).collect();
    assert!(phases.iter().all(|&x| x > 0.0), "{p}");
    let (sum, wall) = (phases.iter().sum::<f64>(), run["wall_s"].as_f64().unwrap());
    assert!(sum <= wall && sum >= 0.5 * wall, "phases {sum} s of {wall} s");
}

/// `analyze` on logs: a class step quadruples G_d, which doubles every RMS of the linear model
/// exactly (the spectral path), so ln OVTV against the class index has the slope ln 2; rides of
/// one distance move ln riding time with ln speed, which `analyze` says; a grid's p-values are
/// labelled descriptive.
#[test]
fn analyze_gives_elasticities_and_says_what_the_design_confounds() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, rides: &str| -> serde_json::Value {
        let text =
            format!("[sweep]\nclasses = [\"A\", \"B\", \"C\"]\nspeeds_kmh = [40, 80, 120]\n{rides}seeds = [1]\n");
        let file = write_file(dir.path(), &format!("{name}.toml"), &text);
        let out = dir.path().join(name);
        let o = ridesweep(&["run", &file, "--method", "spectral", "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(
            (&manifest["axes"], &manifest["tilt_gravity"]),
            (&"iso".into(), &true.into()),
            "the manifest names the axes"
        );
        let text = ridesweep(&["analyze", out.to_str().unwrap()]);
        assert!(stdout(&text).contains("p (descriptive)"), "{}", stdout(&text));
        let o = ridesweep(&["analyze", out.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str(&stdout(&o)).unwrap()
    };
    let both = run("both", "durations_s = [60, 600]\ndistances_m = [2000]\n");
    let log = both["log_partial_correlations"].as_array().unwrap();
    let class = log
        .iter()
        .find(|p| p["response"] == "ln_ovtv_m_s2" && p["factor"] == "roughness_class_index")
        .expect("ln OVTV against the class index");
    let slope = class["slope"].as_f64().unwrap();
    assert!((slope - 2f64.ln()).abs() < 1e-9, "elasticity per class {slope}, ln 2 = {}", 2f64.ln());
    assert_eq!(both["sampled_design"], false);
    let distance = run("distance", "distances_m = [2000]\n");
    let pairs = distance["confounded"].as_array().unwrap();
    assert!(
        pairs.iter().any(|p| p[0] == "ln_speed_kmh"
            && p[1] == "ln_riding_time_s"
            && (p[2].as_f64().unwrap() + 1.0).abs() < 1e-9),
        "{pairs:?}"
    );
}
