//! The f32 CPU lanes (`--backend cpu-f32`) as a user meets them: held to the f64 reference by
//! `validate` within the GPU's documented tolerances on every quick.toml scenario, named as
//! such in the dataset, and refused where they do not apply.

mod common;

use common::{refused, ridesweep, stderr, stdout};

#[test]
fn f32_lanes_match_the_reference_within_the_gpu_tolerances_on_quick() {
    let o = ridesweep(&["validate", "scenarios/quick.toml", "--against", "cpu-f32", "--json", "--quiet"]);
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["candidate"], "cpu-f32");
    assert_eq!(v["reference"], "cpu (f64)");
    assert_eq!((v["scenarios"].as_u64(), v["compared"].as_u64()), (Some(36), Some(36)));
    let metrics = v["metrics"].as_array().unwrap();
    assert!(metrics.len() > 80, "{} metrics", metrics.len());
    for m in metrics {
        assert_eq!(m["pass"], true, "{m}");
    }
    // f32, not a second f64 run (which agrees to 1e-12): the comfort value moves by f32
    // round-off, within its tolerance.
    let ovtv = metrics.iter().find(|m| m["metric"] == "ovtv_m_s2").unwrap();
    let diff = ovtv["max_rel_diff"].as_f64().unwrap();
    assert!(diff > 1e-9 && diff < 1e-3, "OVTV differs by {diff}");
}

#[test]
fn the_dataset_names_the_f32_lanes_and_spectral_refuses_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f32");
    let o =
        ridesweep(&["run", "scenarios/quick.toml", "--out", out.to_str().unwrap(), "--backend", "cpu-f32", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shards = std::fs::read_dir(out.join("_shards")).unwrap();
    let records: Vec<serde_json::Value> =
        shards.map(|e| serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap()).collect();
    assert_eq!(records.len(), 1);
    assert_eq!(records[0]["backend"], "cpu-f32", "{}", records[0]);
    let spectral = dir.path().join("spectral");
    let args = ["run", "scenarios/quick.toml", "--out", spectral.to_str().unwrap(), "--method", "spectral"];
    refused(&ridesweep(&[&args[..], &["--backend", "cpu-f32"]].concat()), &["spectral", "--backend cpu"]);
    assert!(!spectral.exists(), "nothing written");
}

/// The f32 lanes against the f64 reference where f32 drifted before the filters became
/// state-variable sections: short point-contact rides with a 2 s settle, speed profiles
/// (fore-aft acceleration at 0.1 Hz), road events on a B road and a flat one, and flight with
/// the stops engaged. `validate` holds every metric to its tolerance (10⁻³; organ peaks
/// 2·10⁻³); beyond that, every ride metric must stay within 10⁻⁴ (measured ≤ 10⁻⁵), a
/// regression guard far inside the contract.
#[test]
fn f32_lanes_match_the_reference_on_short_rides_profiles_events_and_flight() {
    for name in ["point_distance", "profiles", "events", "events_flat", "flight"] {
        let file = format!("tests/data/f32/{name}.toml");
        let o = ridesweep(&["validate", &file, "--against", "cpu-f32", "--json", "--quiet"]);
        assert!(o.status.success(), "{file}: {}\n{}", stdout(&o), stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(v["compared"], v["scenarios"], "{file}");
        for m in v["metrics"].as_array().unwrap() {
            assert_eq!(m["pass"], true, "{file}: {m}");
            let (metric, diff) = (m["metric"].as_str().unwrap(), m["max_rel_diff"].as_f64().unwrap());
            assert!(metric.starts_with("organ_") || diff <= 1e-4, "{file}: {metric} differs by {diff}");
            if !metric.ends_with("_peak_freq_hz") && !metric.starts_with("lift_off_fraction") {
                assert!(m["tolerance"].as_f64().unwrap() <= 2e-3, "{file}: {metric} tolerance {}", m["tolerance"]);
            }
        }
    }
}

/// `--backend auto` without a hardware GPU runs the f32 lanes, says so under `-v`, and the
/// manifest's shard record keeps which backend ran and why (a machine with a hardware GPU
/// runs the GPU and names its adapter instead).
#[test]
fn auto_runs_the_f32_lanes_without_a_hardware_gpu_and_records_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto");
    let o = ridesweep(&["-v", "run", "scenarios/quick.toml", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let record = &manifest["shards"]["0/1"];
    let because = record["backend_chosen_because"].as_str().unwrap_or_else(|| panic!("no reason: {record}"));
    let backend = record["backend"].as_str().unwrap();
    assert!(stderr(&o).contains(&format!("--backend auto runs {backend}: ")), "{}", stderr(&o));
    if backend == "gpu" {
        assert!(because.contains("hardware GPU"), "{because}");
    } else {
        assert_eq!(backend, "cpu-f32", "{record}");
        assert!(because.contains("f32 CPU lanes") && because.contains("--backend cpu"), "{because}");
    }
    let named = dir.path().join("named");
    let o =
        ridesweep(&["run", "scenarios/quick.toml", "--out", named.to_str().unwrap(), "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(named.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["shards"]["0/1"]["backend"], "cpu");
    assert!(manifest["shards"]["0/1"].get("backend_chosen_because").is_none(), "a named backend needs no reason");
}
