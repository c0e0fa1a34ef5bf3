//! The bad-input corpus (tests/bad_input/): malformed scenario files, parameter files and
//! `evaluate` inputs, a directory where a file belongs, and a truncated Parquet part. Each
//! gets exit code 2, a message naming the file and the key or line, and nothing is written.

mod common;

use std::path::{Path, PathBuf};

use common::{refused as check, ridesweep};

fn corpus(name: &str) -> String {
    format!("tests/bad_input/{name}")
}

#[test]
fn malformed_scenario_files_are_refused_before_anything_is_written() {
    let cases: &[(&str, &[&str])] = &[
        ("scenario_unknown_key.toml", &["line 6", "speed"]),
        ("scenario_wrong_type.toml", &["line 3", "speeds_kmh", "expected a list of numbers"]),
        ("scenario_empty_seeds.toml", &["sweep.seeds", "at least one"]),
        ("scenario_nan_dt.toml", &["solver.dt_s", "NaN"]),
        ("scenario_huge_range.toml", &["sweep.speeds_kmh", "more than"]),
        ("scenario_bad_class.toml", &["sweep.classes[1]", "`Q`"]),
        ("scenario_unknown_factor.toml", &["vehicle.wings", "unknown key"]),
        (
            "scenario_unknown_factor_with_dist.toml",
            &["factors.\"vehicle.wing_area\": unknown parameter `vehicle.wing_area`", "expected one of"],
        ),
        ("scenario_unstable_factor.toml", &["human.mass.neck = 0.005", "highest natural frequency"]),
        ("scenario_negative_factor.toml", &["vehicle.tyre_stiffness = -1000", "positive"]),
        ("scenario_unknown_dist.toml", &["factors.\"vehicle.tyre_stiffness\".dist = \"weibull\"", "\"truncnormal\""]),
        ("scenario_zero_sd.toml", &["factors.\"vehicle.tyre_stiffness\".sd = 0", "sd > 0"]),
        ("scenario_sobol_not_power_of_two.toml", &["sweep.samples = 1000", "power of two", "512 or 1024"]),
        (
            "scenario_normal_goes_negative.toml",
            &["factors.\"vehicle.tyre_stiffness\"", "goes below 0,", "probability 1.35e-3", "truncnormal"],
        ),
        ("scenario_negative_duration.toml", &["sweep.durations_s[0]", "positive"]),
        ("scenario_bad_contact.toml", &["line 7", "footprint"]),
        ("scenario_broken_toml.toml", &["line 1"]),
        ("scenario_missing_params.toml", &["missing-params.toml", "No such file"]),
        ("scenario_zero_speed.toml", &["sweep.speeds_kmh[0] = 0", "0 < speed"]),
        ("scenario_negative_speed.toml", &["sweep.speeds_kmh[1] = -20", "0 < speed"]),
        ("scenario_negative_settle.toml", &["solver.settle_s = -5", ">= 0"]),
        ("scenario_old_worker.toml", &["exposure", "age 129", "static stress"]),
        ("scenario_bad_axes.toml", &["line 8", "`seat`", "iso", "paper"]),
        ("scenario_checkpoint_beyond_ride.toml", &["output.checkpoint_s = 120", "rides 30.0 s"]),
        ("scenario_bad_waviness.toml", &["road.waviness = 0.5", "from 1 to 4"]),
        ("scenario_bad_waviness_factor.toml", &["factors.\"road.waviness\" = 5", "from 1 to 4"]),
        ("scenario_repeated_class.toml", &["sweep.classes[2] = C repeats item [0]", "each value once"]),
        ("scenario_repeated_speed.toml", &["sweep.speeds_kmh[1] = 40 repeats item [0]"]),
        ("scenario_repeated_seed.toml", &["sweep.seeds[2] = 1 repeats item [0]"]),
        ("scenario_repeated_distance.toml", &["sweep.distances_m[1] = 500 repeats item [0]"]),
        ("scenario_repeated_factor_level.toml", &["factors.\"vehicle.tyre_stiffness\"[2] = 181000 repeats item [0]"]),
        ("scenario_speeds_within_resolution.toml", &["sweep.speeds_kmh[1] = 60.0004 is item [0] (60) to within 0.001"]),
        ("scenario_range_misses_its_end.toml", &["sweep.speeds_kmh", "to = 120", "the last level would be 100"]),
        ("scenario_events_overlap.toml", &["sweep.events[0].at_m", "events at 100 m and 100 m overlap"]),
        ("scenario_repeated_profile.toml", &["sweep.profiles[1]", "a second profile named `urban`"]),
        (
            "scenario_two_factors_one_key.toml",
            &["factors.\"human.mass.pelvis\" and factors.\"human.mass.*\" both set `human.mass.pelvis`"],
        ),
        (
            "scenario_sweeps_repeat_a_ride.toml",
            &["sweep[1] repeats the ride class=C speed_kmh=80 duration_s=30 seed=1", "of sweep[0]"],
        ),
        (
            "scenario_spring_in_kn.toml",
            &["design point 0", "vehicle.suspension_stiffness_front = 25", "static sag", "in N/m"],
        ),
        (
            "scenario_damper_in_kn.toml",
            &["vehicle.suspension_damping_front = 1.4", "bounce mode damped by ζ = 0.00", "N·s/m"],
        ),
        ("scenario_mass_in_tonnes.toml", &["design point 1", "vehicle.sprung_mass = 1.2", "bounce mode at", "in kg"]),
        ("scenario_tyre_in_kn.toml", &["vehicle.tyre_stiffness = 200", "tyre", "a third of tyre.radius"]),
        ("scenario_seat_below_floor.toml", &["design point 1", "seat.feet_z = 0.05", "below the floor"]),
        (
            "scenario_unstable_params.toml",
            &["solver.dt_s = 0.001", "params_unstable_at_1ms.toml", "highest natural frequency"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (file, needles) in cases {
        let out = dir.path().join(file);
        let o = ridesweep(&["run", &corpus(file), "--out", out.to_str().unwrap(), "--backend", "cpu"]);
        let mut all = needles.to_vec();
        if *file != "scenario_missing_params.toml" {
            all.push(file);
        }
        check(&o, &all);
        assert!(!out.exists(), "{file}: {} was created", out.display());
        // `slurm` refuses the same files before writing a script.
        let o = ridesweep(&["slurm", &corpus(file), "--out", out.to_str().unwrap(), "--shards", "2"]);
        check(&o, needles);
        assert!(!out.exists(), "{file}: slurm created {}", out.display());
    }
}

#[test]
fn malformed_parameter_files_are_refused() {
    let cases: &[(&str, &[&str])] = &[
        ("params_negative_mass.toml", &["human.mass.pelvis = -18"]),
        ("params_wrong_type.toml", &["vehicle.sprung_mass", "must be a float"]),
        ("params_unknown_key.toml", &["vehicle.wing_area", "unknown key"]),
        ("params_infinite.toml", &["seat.h = inf"]),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (file, needles) in cases {
        let mut all = needles.to_vec();
        all.push(file);
        check(&ridesweep(&["params", "--params", &corpus(file)]), &all);
        let out = dir.path().join(file);
        let o = ridesweep(&["run", "scenarios/quick.toml", "--params", &corpus(file), "--out", out.to_str().unwrap()]);
        check(&o, &all);
        assert!(!out.exists());
    }
}

/// A parameter file that is valid on its own but makes the model unstable at the scenario
/// file's time step: refused naming the time step, the parameter file and the scenario file.
#[test]
fn parameters_unstable_at_the_files_time_step_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let params = corpus("params_unstable_at_1ms.toml");
    let o = ridesweep(&["run", "scenarios/quick.toml", "--params", &params, "--out", out.to_str().unwrap()]);
    check(&o, &["scenarios/quick.toml", "solver.dt_s = 0.001", "params_unstable_at_1ms.toml", "mostly wheel_"]);
    assert!(!out.exists());
}

/// NaN, ±inf and empty cells of a Parquet input to `evaluate` are refused, naming the column
/// and the sample.
#[test]
fn non_finite_parquet_cells_are_refused_by_evaluate() {
    use ridesweep::output::table::{write_table, Table, Values};
    let dir = tempfile::tempdir().unwrap();
    for (name, bad, shown) in [
        ("nan", Some(f64::NAN), "NaN is not a finite number"),
        ("inf", Some(f64::INFINITY), "inf is not a finite number"),
        ("ninf", Some(f64::NEG_INFINITY), "-inf is not a finite number"),
        ("null", None, "the cell is empty"),
    ] {
        let mut signal: Vec<Option<f64>> = (0..4000).map(|i| Some((i as f64 * 0.0314).sin())).collect();
        signal[1234] = bad;
        let mut table = Table::default();
        table.push("t_s", Values::Float((0..4000).map(|i| Some(i as f64 / 1000.0)).collect()));
        table.push("seat_z", Values::Float(signal));
        let path = dir.path().join(format!("{name}.parquet"));
        write_table(&path, &table, &Vec::new()).unwrap();
        let o = ridesweep(&["evaluate", path.to_str().unwrap(), "--weighting", "Wk"]);
        check(&o, &[&format!("{name}.parquet"), "column `seat_z`", "sample 1234", shown]);
        assert!(common::stdout(&o).is_empty(), "{name}: printed a report");
    }
}

#[test]
fn malformed_evaluate_inputs_are_refused() {
    let cases: &[(&str, &[&str], &[&str])] = &[
        ("evaluate_nan.csv", &["--weighting", "Wk"], &["column `a`", "sample 1"]),
        ("evaluate_text.csv", &["--fs", "1000"], &["no numeric column"]),
        ("evaluate_empty.csv", &["--fs", "1000"], &["evaluate_empty.csv"]),
        ("evaluate_uneven_time.csv", &["--weighting", "Wk"], &["t_s", "uniformly"]),
        ("evaluate_ragged.csv", &["--fs", "1000"], &["line 3"]),
    ];
    for (file, flags, needles) in cases {
        let mut args = vec!["evaluate".to_string(), corpus(file)];
        args.extend(flags.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut all = needles.to_vec();
        all.push(file);
        check(&ridesweep(&args), &all);
    }
    // A directory where a file belongs.
    check(&ridesweep(&["evaluate", "tests/bad_input", "--fs", "100"]), &["tests/bad_input"]);
    check(&ridesweep(&["run", "tests/bad_input", "--out", "/tmp/never-written"]), &["tests/bad_input"]);
    // A huge claimed size: more samples than --length-m allows.
    check(&ridesweep(&["road", "--class", "A", "--length-m", "1e12", "--out", "/tmp/never.parquet"]), &["--length-m"]);
    assert!(!Path::new("/tmp/never.parquet").exists());
}

#[test]
fn a_truncated_parquet_part_is_named_by_analyze() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("small.toml");
    std::fs::write(
        &scenario,
        r#"[sweep]
classes = ["A"]
speeds_kmh = [60]
durations_s = [30]
seeds = [1]
[solver]
settle_s = 2
"#,
    )
    .unwrap();
    let out: PathBuf = dir.path().join("data");
    let o =
        ridesweep(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let part = out.join("organs/part-00000-of-00001.parquet");
    let bytes = std::fs::read(&part).unwrap();
    std::fs::write(&part, &bytes[..bytes.len() / 2]).unwrap();
    check(
        &ridesweep(&["analyze", out.to_str().unwrap()]),
        &["organs/part-00000-of-00001.parquet", "not a readable Parquet file"],
    );
    assert!(!out.join("analysis").exists());
}

#[test]
fn malformed_fit_targets_are_refused_before_anything_is_written() {
    let cases: &[(&str, &[&str])] = &[
        ("fit_unknown_path.toml", &["fit.free.\"vehicle.wings\"", "no parameter has this path"]),
        (
            "fit_bound_out_of_range.toml",
            &["fit.free.\"vehicle.tyre_stiffness\"", "lower bound -1000", "expected a positive"],
        ),
        ("fit_missing_metric.toml", &["target ovtv_ms2", "no metric `ovtv_ms2`", "ovtv_m_s2"]),
        ("fit_mode_without_number.toml", &["target[0]", "damped_hz", "expected `mode`"]),
        ("fit_pattern_without_scale.toml", &["fit.free.\"human.damping.*\"", "scale = [lower, upper]"]),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (file, needles) in cases {
        let out = dir.path().join(file);
        let o = ridesweep(&["fit", &corpus(file), "--out", out.to_str().unwrap(), "--quiet"]);
        let mut all = needles.to_vec();
        all.push(file);
        check(&o, &all);
        assert!(!out.exists(), "{file}: {} was created", out.display());
    }
}
