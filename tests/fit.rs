//! `fit` recovers a parameter set it did not start from, from targets that set produces, and
//! names the parameters a target set cannot pin down; `ridesweep fit` writes a parameter file
//! that loads and keeps the base file's keys.

mod common;

use std::path::Path;

use common::{ridesweep, stderr, stdout};

use ridesweep::analysis::fit::{fit, identifiability, Predictor};
use ridesweep::analysis::targets::FitFile;
use ridesweep::metrics::organs::OrganTable;
use ridesweep::model::params::{default_table, merge_overrides};

/// The free parameters of the recovery test and the values the targets are made with: four
/// coordinates of three subsystems (seat position, suspension, the driver's links), each moved
/// well away from the defaults the fit starts from. The seat is behind the centre of mass:
/// the seat's vibration barely tells g from −g.
const FREE: &str = r#"
[fit]
method = "spectral"
starts = 2
[fit.free]
"seat.g" = [-0.8, 0.0]
"vehicle.suspension_stiffness_front" = [20000, 60000]
"vehicle.suspension_damping_rear" = [800, 3200]
"human.stiffness.*" = { scale = [0.5, 2.0] }
"#;
const TRUTH: [f64; 4] = [-0.45, 41000.0, 2300.0, 1.35];

/// What is measured: the body modes, the driver on a rigid seat, and two seat axes of one ride.
const TARGETS: [&str; 9] = [
    "metric = \"undamped_hz\"\nmode = 1",
    "metric = \"undamped_hz\"\nmode = 3",
    "metric = \"damping_ratio\"\nmode = 3",
    "metric = \"damping_ratio\"\nmode = 1",
    "metric = \"seat_to_head_transmissibility\"\nfrequency_hz = 4.0",
    "metric = \"apparent_mass_kg\"\nfrequency_hz = 6.0",
    "metric = \"aw_seat_ry_rad_s2\"\nclass = \"C\"\nspeed_kmh = 60\nduration_s = 600",
    "metric = \"aw_seat_z_m_s2\"\nclass = \"C\"\nspeed_kmh = 60\nduration_s = 600",
    "metric = \"ovtv_m_s2\"\nclass = \"C\"\nspeed_kmh = 60\nduration_s = 600",
];

fn targets_file(free: &str, targets: &[&str], values: &[f64]) -> String {
    let mut text = free.to_string();
    for (t, v) in targets.iter().zip(values) {
        // 1 % residual scale: the recovery is judged on the parameters, not on the objective.
        text += &format!("\n[[target]]\n{t}\nvalue = {v}\nsigma = {}\n", 0.01 * v.abs());
    }
    text
}

fn parse(text: &str) -> FitFile {
    FitFile::parse(text, "test-targets.toml", Path::new("."), &default_table()).expect("valid targets")
}

#[test]
fn fit_recovers_a_known_parameter_set_from_the_targets_it_produces() {
    // The targets: the forward model at the true parameters (placeholders for the values).
    let placeholder = parse(&targets_file(FREE, &TARGETS, &[1.0; TARGETS.len()]));
    let forward = Predictor::new(&placeholder, default_table(), OrganTable::default()).unwrap();
    let measured = forward.predict(&TRUTH).unwrap();
    let file = parse(&targets_file(FREE, &TARGETS, &measured));
    let predictor = Predictor::new(&file, default_table(), OrganTable::default()).unwrap();
    let outcome = fit(&predictor, &|line| eprintln!("{line}")).unwrap();
    eprintln!("before {:?}\nafter  {:?}\ntruth  {TRUTH:?}", outcome.before, outcome.after);
    assert!(outcome.objective_before > 100.0, "the start is far from the truth: {}", outcome.objective_before);
    for ((name, got), want) in file.free.iter().map(|f| &f.name).zip(&outcome.after).zip(TRUTH) {
        let error = (got - want).abs() / want.abs();
        assert!(error < 0.01, "{name}: fitted {got}, true {want} ({:.3} %)", 100.0 * error);
    }
    let id = &outcome.identifiability;
    assert!(id.not_pinned.is_empty(), "every coordinate is pinned: {:?}", id.not_pinned);
    assert_eq!(id.singular_values.len(), 4);
}

/// A suspension seat tuned to a measured SEAT value and seat travel: the fit recovers the
/// seat's stiffness and damping from the values they produce (friction linearised per road).
#[test]
fn fit_tunes_a_suspension_seat_to_its_seat_value_and_travel() {
    let free = "[fit]\nmethod = \"spectral\"\nstarts = 2\n[fit.free]\n\
                \"seat.suspension.stiffness\" = [3000, 15000]\n\"seat.suspension.damping\" = [150, 1200]\n";
    let ride = "class = \"C\"\nspeed_kmh = 70\nduration_s = 600";
    let targets = [format!("metric = \"seat_factor\"\n{ride}"), format!("metric = \"seat_travel_rms_m\"\n{ride}")];
    let targets: Vec<&str> = targets.iter().map(String::as_str).collect();
    let truth = [10_500.0, 300.0];
    let mut base = default_table();
    let suspension: toml::Table = "[seat]\nkind = \"suspension\"\n".parse().unwrap();
    merge_overrides(&mut base, &suspension, "", "test").unwrap();
    let parse = |text: &str| FitFile::parse(text, "seat-targets.toml", Path::new("."), &base).expect("valid targets");
    let placeholder = parse(&targets_file(free, &targets, &[1.0; 2]));
    let measured = Predictor::new(&placeholder, base.clone(), OrganTable::default()).unwrap().predict(&truth).unwrap();
    let file = parse(&targets_file(free, &targets, &measured));
    let outcome = fit(&Predictor::new(&file, base.clone(), OrganTable::default()).unwrap(), &|_| {}).unwrap();
    eprintln!(
        "SEAT {:.4}, travel {:.2} mm; fitted {:?}, truth {truth:?}",
        measured[0],
        1e3 * measured[1],
        outcome.after
    );
    assert!(measured[0] < 1.0, "the seat isolates: SEAT {}", measured[0]);
    assert!(outcome.objective_before > 10.0, "the start is far from the truth: {}", outcome.objective_before);
    for (got, want) in outcome.after.iter().zip(truth) {
        assert!((got - want).abs() < 0.01 * want, "fitted {got}, true {want}");
    }
}

#[test]
fn parameters_the_targets_cannot_pin_down_are_named() {
    // Undamped frequencies do not depend on any damping; one frequency cannot separate the
    // front and rear springs.
    let free = r#"
[fit]
[fit.free]
"vehicle.tyre_damping" = [0, 500]
"vehicle.suspension_stiffness_front" = [20000, 60000]
"vehicle.suspension_stiffness_rear" = [20000, 60000]
"#;
    let file = parse(&targets_file(free, &["metric = \"undamped_hz\"\nmode = 1"], &[1.5]));
    let predictor = Predictor::new(&file, default_table(), OrganTable::default()).unwrap();
    let id = identifiability(&predictor, &predictor.base_values()).unwrap();
    eprintln!("{id:?}");
    let reason = |name: &str| id.not_pinned.iter().find(|(n, _)| n == name).map(|(_, r)| r.clone());
    assert_eq!(reason("vehicle.tyre_damping").as_deref(), Some("no target moves it"));
    for (spring, other) in [
        ("vehicle.suspension_stiffness_front", "vehicle.suspension_stiffness_rear"),
        ("vehicle.suspension_stiffness_rear", "vehicle.suspension_stiffness_front"),
    ] {
        let why = reason(spring).unwrap_or_else(|| panic!("{spring} is reported"));
        assert!(why.contains("only a combination with") && why.contains(other), "{spring}: {why}");
    }
    // The damping sits at its lower bound (0) and is left out; the springs are unresolved.
    assert!(
        id.standard_error[0].is_nan() && id.standard_error[1..].iter().all(|s| s.is_infinite()),
        "{:?}",
        id.standard_error
    );
    // A second frequency separates the springs; the damping stays free.
    let file = parse(&targets_file(
        free,
        &["metric = \"undamped_hz\"\nmode = 1", "metric = \"undamped_hz\"\nmode = 3"],
        &[1.5, 2.1],
    ));
    let predictor = Predictor::new(&file, default_table(), OrganTable::default()).unwrap();
    let id = identifiability(&predictor, &predictor.base_values()).unwrap();
    let names: Vec<&str> = id.not_pinned.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["vehicle.tyre_damping"], "{:?}", id.not_pinned);
}

#[test]
fn fit_command_writes_a_parameter_file_that_loads_and_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base.toml");
    std::fs::write(&base, "[seat]\ng = -0.3\n").unwrap();
    let targets = dir.path().join("targets.toml");
    std::fs::write(
        &targets,
        r#"
[fit]
starts = 1
[fit.free]
"vehicle.suspension_damping_front" = [500, 3000]
"human.damping.*" = { scale = [0.5, 2.0] }
[[target]]
metric = "damping_ratio"
mode = 1
value = 0.25
[[target]]
metric = "seat_to_head_transmissibility"
frequency_hz = 4.5
value = 1.3
sigma = 0.02
"#,
    )
    .unwrap();
    let fitted = dir.path().join("fitted.toml");
    let args = ["fit", targets.to_str().unwrap(), "--out", fitted.to_str().unwrap()];
    let o = ridesweep(&[&args[..], &["--params", base.to_str().unwrap(), "--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("fit: start 1/1"), "progress on stderr: {}", stderr(&o));
    let report: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    let before = report["objective_before"].as_f64().unwrap();
    let after = report["objective_after"].as_f64().unwrap();
    assert!(after < 0.01 * before, "objective {before} -> {after}");
    assert!(report["evaluations"].as_u64().unwrap() > 10);
    let targets = report["targets"].as_array().unwrap();
    assert_eq!(targets.len(), 2);
    for t in targets {
        for key in ["metric", "value", "before", "after"] {
            assert!(t.get(key).is_some(), "{key} in {t}");
        }
    }
    let params = report["params"].as_object().unwrap();
    assert_eq!(params.len(), 13, "one damper of the car and the driver's 12: {params:?}");
    // The written file loads as --params, keeps the base file's key and holds the fitted values.
    let text = std::fs::read_to_string(&fitted).unwrap();
    assert!(text.starts_with("# ridesweep fit of"), "{text}");
    let dump = ridesweep(&["params", "--dump", "--params", fitted.to_str().unwrap()]);
    assert!(dump.status.success(), "{}", stderr(&dump));
    let table: toml::Table = stdout(&dump).parse().unwrap();
    assert_eq!(table["seat"]["g"].as_float(), Some(-0.3));
    for (path, value) in params {
        let mut cursor = &toml::Value::Table(table.clone());
        for part in path.split('.') {
            cursor = &cursor[part];
        }
        assert_eq!(cursor.as_float(), value.as_f64(), "{path}");
    }
    // Quiet and plain: the table names every target and says where the file went.
    let o = ridesweep(&[&args[..], &["--quiet"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "quiet: {}", stderr(&o));
    for needle in ["damping_ratio mode 1", "seat_to_head_transmissibility at 4.5 Hz", "written to"] {
        assert!(stdout(&o).contains(needle), "{needle}: {}", stdout(&o));
    }
}

/// The shipped calibration is what its targets file gives: the objective its header states is
/// the objective of its parameters, lower than that of the defaults.
#[test]
fn the_shipped_paper_fit_has_the_objective_its_header_states() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fitted_text = std::fs::read_to_string(repo.join("data/params-paper-fit.toml")).unwrap();
    let stated = |word: &str| -> f64 {
        let line = fitted_text.lines().find(|l| l.starts_with("# Objective")).expect("objective line");
        let at = line.find(word).unwrap_or_else(|| panic!("`{word}` in {line}"));
        let number = line[..at].trim_end().rsplit([' ', ',', ':']).next().unwrap();
        number.parse().unwrap_or_else(|_| panic!("{number} in {line}"))
    };
    let objective_of = |base: toml::Table| -> f64 {
        let file = FitFile::load(&repo.join("data/targets/paper.toml"), &base).unwrap();
        let predictor = Predictor::new(&file, base, OrganTable::default()).unwrap();
        predictor.objective(&predictor.predict(&predictor.base_values()).unwrap())
    };
    let mut fitted = default_table();
    let overrides: toml::Table = fitted_text.parse().unwrap();
    ridesweep::model::params::merge_overrides(&mut fitted, &overrides, "", "params-paper-fit.toml").unwrap();
    let (before, after) = (objective_of(default_table()), objective_of(fitted));
    eprintln!("paper targets: objective {before} with the defaults, {after} with the fitted set");
    assert!((before - stated("before")).abs() <= 1e-6 * before, "{before} vs {}", stated("before"));
    assert!((after - stated("after")).abs() <= 1e-6 * after, "{after} vs {}", stated("after"));
    assert!(after < before);
}

/// A time-path fit averages the rides of its seeds: its prediction at the fitted parameters is
/// the seed mean that `ridesweep run` gives for the same rides with the written file.
#[test]
fn time_method_predictions_are_the_seed_means_of_run() {
    let dir = tempfile::tempdir().unwrap();
    let targets = dir.path().join("targets.toml");
    std::fs::write(
        &targets,
        r#"
[fit]
method = "time"
seeds = [1, 2]
starts = 1
[fit.free]
"vehicle.suspension_damping_rear" = [800, 3000]
[[target]]
metric = "aw_seat_ry_rad_s2"
class = "C"
speed_kmh = 60
duration_s = 60
value = 0.1
[solver]
settle_s = 5
"#,
    )
    .unwrap();
    let fitted = dir.path().join("fitted.toml");
    let o = ridesweep(&["fit", targets.to_str().unwrap(), "--out", fitted.to_str().unwrap(), "--json", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let after = report["targets"][0]["after"].as_f64().unwrap();
    assert!(report["objective_after"].as_f64().unwrap() < report["objective_before"].as_f64().unwrap());
    let scenario = dir.path().join("rides.toml");
    std::fs::write(
        &scenario,
        r#"[sweep]
classes = ["C"]
speeds_kmh = [60]
durations_s = [60]
seeds = [1, 2]
[solver]
settle_s = 5
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let args = ["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"];
    let o = ridesweep(&[&args[..], &["--params", fitted.to_str().unwrap(), "--quiet"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let part = std::fs::read_dir(out.join("scenarios")).unwrap().next().unwrap().unwrap().path();
    let (_, batches) = ridesweep::output::table::read_parquet(&part).unwrap();
    let values = ridesweep::output::table::column_f64(&batches, "aw_seat_ry_rad_s2").unwrap();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    assert_eq!(values.len(), 2);
    assert!((mean - after).abs() <= 1e-12 * mean, "run's seed mean {mean}, fit's prediction {after}");
}
