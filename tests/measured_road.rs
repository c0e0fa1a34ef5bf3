//! Measured road profiles (`[road] profile`). A random road written by `ridesweep road` and
//! driven as a measured profile gives the ride of its class and seed (point and footprint
//! contact, Parquet with the footprint's lines and CSV with one line per track); the profile's
//! fitted roughness and IRI land in the dataset; bad records are refused before anything is
//! written.

mod common;

use std::path::Path;

use arrow_array::{Array, Float64Array};
use common::{refused, ridesweep, run_text, stderr, table};
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_opt_str, column_str, read_parquet};

/// Columns that describe the road, not the ride: they differ by design.
const ROAD_COLUMNS: [&str; 5] = ["gd_n0_m3", "expected_iri_m_km", "road_band_lo_cpm", "measured_iri_m_km", "seed"];
/// The round trip's bound: the same road and the same ride, up to round-off in forming the
/// footprint average (per bin on one side, per sample on the other).
const ROUND_TRIP: f64 = 1e-9;

/// 4 s rides after 1 s settling at 40 and 90 km/h on class B (125 m of road at most). A
/// measured road is de-trended; the random road it was written from keeps its grade, whose
/// gravity component a tilted seat accelerometer reads as a constant that the weightings take
/// longer than the 1 s to remove: the comparison leaves it out (`tilt_gravity = false`).
fn sweep(road: &str, contact: &str) -> String {
    format!(
        r#"[sweep]
{road}speeds_kmh = [40, 90]
durations_s = [4]
[solver]
contact = "{contact}"
settle_s = 1
tilt_gravity = false
[output]
checkpoint_s = 2
psd_resolution_hz = 0.5
"#
    )
}

/// Class B over the band `ridesweep road` writes by default (the paper's): rides at 40 and
/// 90 km/h over the default band would drive two roads, each of its speed's band.
fn class_b(contact: &str) -> String {
    sweep(
        r#"classes = ["B"]
seeds = [1]
"#,
        contact,
    )
    .replace("[solver]", "[road]\nband_cpm = [0.011, 10]\n[solver]")
}

fn measured(file: &str, contact: &str) -> String {
    sweep("", contact).replace(
        "[solver]",
        &format!(
            r#"[road]
profile = "{file}"
[solver]"#
        ),
    )
}

/// `text` with bumps every 30 m and a pothole on its road (road events add to a measured road
/// as to a random one).
fn with_events(text: &str) -> String {
    let events = "events = [{ kind = \"bump\", height_m = 0.075, length_m = 3.7, every_m = 30 }, \
                  { kind = \"pothole\", depth_m = 0.05, length_m = 0.6, at_m = [20], side = \"left\" }]\n";
    match text.contains(
        r#"[road]
"#,
    ) {
        true => text.replace(
            r#"[road]
"#,
            &format!(
                r#"[road]
{events}"#
            ),
        ),
        false => text.replace(
            "[solver]",
            &format!(
                r#"[road]
{events}[solver]"#
            ),
        ),
    }
}

/// `ridesweep road --class B --seed 1` over 300 m into `dir`/road.parquet.
fn export(dir: &Path) -> std::path::PathBuf {
    let road = dir.join("road.parquet");
    let o = ridesweep(&["road", "--class", "B", "--seed", "1", "--length-m", "300", "--out", road.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    road
}

/// Every float column of every table of two datasets of the same scenarios, row by row, within
/// `bound` relative (entries below 10⁻¹² of their column's largest are round-off of a zero).
fn assert_same_rides(a: &Path, b: &Path, bound: f64) {
    for name in ["scenarios", "organs", "dose"] {
        let (ta, tb) = (table(a, name), table(b, name));
        let schema = ta[0].schema();
        let mut compared = 0;
        for field in schema.fields() {
            let column = field.name();
            if ROAD_COLUMNS.contains(&column.as_str()) {
                continue;
            }
            if ta[0].column_by_name(column).unwrap().as_any().downcast_ref::<Float64Array>().is_none() {
                continue;
            }
            let (x, y) = (column_f64(&ta, column).unwrap(), column_f64(&tb, column).unwrap());
            assert_eq!(x.len(), y.len(), "{name}.{column}");
            let scale = x.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (p, q)) in x.iter().zip(&y).enumerate() {
                if p.is_nan() && q.is_nan() {
                    continue;
                }
                let gap = (p - q).abs();
                let allowed = bound * p.abs().max(q.abs()).max(1e-12 * scale / bound);
                assert!(gap <= allowed, "{name}.{column}[{i}]: {p} against {q} ({:.2e} relative)", gap / p.abs());
            }
            compared += 1;
        }
        assert!(compared >= 3, "{name}: only {compared} float columns compared");
    }
}

#[test]
fn a_written_random_road_driven_as_a_measured_profile_gives_its_rides() {
    let dir = tempfile::tempdir().unwrap();
    let road = export(dir.path());
    for contact in ["footprint", "point"] {
        let class = run_text(dir.path(), &format!("class_{contact}"), &class_b(contact));
        let profile = run_text(dir.path(), &format!("profile_{contact}"), &measured("road.parquet", contact));
        assert_same_rides(&class, &profile, ROUND_TRIP);
        let sc = table(&profile, "scenarios");
        assert!(column_str(&sc, column::ROUGHNESS_CLASS).unwrap().iter().all(|c| c == "measured:road"));
        // The profile's own roughness: one 300 m realisation of class B scatters around the
        // class mean (64·10⁻⁶ m³) within the class's bounds, and its IRI around the IRI a
        // Gaussian class-B road has on average (computed from the spectrum, not the road).
        let gd = column_f64(&sc, "gd_n0_m3").unwrap()[0];
        assert!((32e-6..128e-6).contains(&gd), "fitted G_d(n0) {gd:e}");
        let iri = column_f64(&sc, "measured_iri_m_km").unwrap()[0];
        let expected = column_f64(&table(&class, "scenarios"), "expected_iri_m_km").unwrap()[0];
        assert!((iri / expected - 1.0).abs() < 0.25, "IRI {iri} against the class's {expected}");
        assert!(column_f64(&sc, column::CLASS_INDEX).unwrap()[0].is_nan(), "a measured road has no class index");
        let class = run_text(dir.path(), &format!("class_events_{contact}"), &with_events(&class_b(contact)));
        let profile = run_text(
            dir.path(),
            &format!("profile_events_{contact}"),
            &with_events(&measured("road.parquet", contact)),
        );
        assert_same_rides(&class, &profile, ROUND_TRIP);
        let events = column_opt_str(&table(&profile, "scenarios"), "road_events").unwrap();
        assert!(events.iter().all(|e| e.as_deref().is_some_and(|e| e.starts_with("bump 0.075x3.7 m every 30 m"))));
    }
    // The point contact reads one line per track: the same road as CSV `left_m,right_m`
    // (the centre lines of the written footprints, lines 2 and 7 of 10).
    let (_, batches) = read_parquet(&road).unwrap();
    let x = column_f64(&batches, "x_m").unwrap();
    let (left, right) = (column_f64(&batches, "line_02_m").unwrap(), column_f64(&batches, "line_07_m").unwrap());
    let mut csv = String::from("x_m,left_m,right_m\n");
    for i in 0..x.len() {
        csv.push_str(&format!("{},{},{}\n", x[i], left[i], right[i]));
    }
    std::fs::write(dir.path().join("tracks.csv"), csv).unwrap();
    let profile = run_text(dir.path(), "csv_point", &measured("tracks.csv", "point"));
    assert_same_rides(&dir.path().join("class_point"), &profile, ROUND_TRIP);
}

#[test]
fn bad_profiles_and_sweeps_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    export(dir.path());
    let regular = |i: usize| format!("{},{:e},{:e}\n", i as f64 * 0.01, 1e-3 * (i as f64).sin(), 0.0);
    let write = |name: &str, rows: &dyn Fn(usize) -> String, n: usize| {
        let text: String = std::iter::once("x_m,left_m,right_m\n".to_string()).chain((0..n).map(rows)).collect();
        std::fs::write(dir.path().join(name), text).unwrap();
    };
    write("short.csv", &regular, 5_000);
    write("repeated.csv", &|i| if i == 700 { regular(699) } else { regular(i) }, 30_000);
    write("irregular.csv", &|i| if i == 900 { format!("{},0,0\n", 9.0 + 0.003) } else { regular(i) }, 30_000);
    std::fs::write(dir.path().join("unnamed.csv"), "x_m,a,b\n0,0,0\n0.01,0,0\n0.02,0,0\n").unwrap();
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("short", measured("short.csv", "footprint"), &["short.csv", "too short", "holds 49.0 m"]),
        ("repeated", measured("repeated.csv", "point"), &["repeated.csv", "not increasing", "row 700"]),
        ("irregular", measured("irregular.csv", "point"), &["irregular.csv", "irregular sampling", "row 899"]),
        ("unnamed", measured("unnamed.csv", "point"), &["unnamed.csv", "left_m", "line_NN_m"]),
        ("missing", measured("nowhere.parquet", "point"), &["nowhere.parquet"]),
        (
            "with_classes",
            measured("road.parquet", "point").replace(
                r#"[sweep]
"#,
                r#"[sweep]
classes = ["B"]
"#,
            ),
            &["sweep.classes", "give no roughness classes"],
        ),
        (
            "with_seeds",
            measured("road.parquet", "point").replace(
                r#"[sweep]
"#,
                r#"[sweep]
seeds = [1]
"#,
            ),
            &["sweep.seeds", "give no seeds"],
        ),
    ];
    for (name, text, needles) in cases {
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join(name);
        let o = ridesweep(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"]);
        refused(&o, needles);
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
    // The spectral path needs a random road's spectrum.
    let file = dir.path().join("spectral.toml");
    std::fs::write(&file, measured("road.parquet", "footprint")).unwrap();
    let out = dir.path().join("spectral");
    let o = ridesweep(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--method", "spectral"]);
    refused(&o, &["--method spectral", "measured road", "time path"]);
    assert!(!out.exists(), "spectral: {} was created", out.display());
}
