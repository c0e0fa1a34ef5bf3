//! Speed profiles (`[sweep] profiles`): a flat profile is its constant speed to the bit; on a
//! varying one the wheels read the road at ∫v dt; bad profiles and the spectral path are
//! refused before anything is written.

mod common;

use std::path::Path;

use common::{refused, ridesweep, stderr};
use ridesweep::output::table::{column_f64, column_opt_str, read_parquet};
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;
use ridesweep::solve::record::record_ride;

fn table(dataset: &Path, name: &str) -> Vec<arrow_array::RecordBatch> {
    let part = std::fs::read_dir(dataset.join(name)).unwrap().next().unwrap().unwrap().path();
    read_parquet(&part).unwrap().1
}

#[test]
fn a_flat_profile_gives_the_bits_of_its_constant_speed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("flat.toml"), "name = \"flat\"\nt_s = [0, 7]\nspeed_kmh = [63, 63]\n").unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [63]\nprofiles = [\"flat.toml\"]\ndurations_s = [9]\n\
         distances_m = [120]\nseeds = [4]\n[solver]\nsettle_s = 1\n[output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = ridesweep(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let sc = table(&out, "scenarios");
    assert_eq!(column_opt_str(&sc, "profile").unwrap(), [None, None, Some("flat".into()), Some("flat".into())]);
    let ids = column_f64(&sc, "scenario_id").unwrap();
    // Rows 0, 1: 63 km/h for 9 s and for 120 m; rows 2, 3: the same on the flat profile.
    for name in ["scenarios", "organs", "dose"] {
        let t = table(&out, name);
        let schema = t[0].schema();
        let id = column_f64(&t, "scenario_id").unwrap();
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
    let text = "[sweep]\nclasses = [\"B\"]\nprofiles = [\"profiles/urban.toml\"]\ndurations_s = [70]\nseeds = [1]\n\
                [solver]\nsettle_s = 3\ncontact = \"point\"\n[output]\ncheckpoint_s = 10\n";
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
        format!("[sweep]\nclasses = [\"B\"]\nprofiles = [\"{profile}\"]\ndurations_s = [30]\nseeds = [1]\n")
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
