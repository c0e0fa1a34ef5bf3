//! The time-domain CPU path converges to the spectral expectation, within the scatter the
//! spectral path predicts for one ride (the variance of a time average of a stationary
//! Gaussian process over T, from the output spectra), never the scatter the seeds show:
//! - scenarios/convergence.toml: classes A and C at 40, 80 and 120 km/h, six seeds of
//!   20-minute rides, footprint contact, Δt = 1 ms;
//! - scenarios/convergence_point.toml: point contact, 20 km distance rides, Δt = 0.5 ms.
//!
//! Bound per group and metric: |mean over seeds − expectation| ≤ Z_MEAN·σ/√n + 1 %, and every
//! seed within Z_SEED·σ + 1 % (σ the predicted standard deviation of one ride, 1 % the
//! documented discretisation allowance of the digital path). A last test holds the predicted
//! σ itself to the scatter of forty seeds.

use std::collections::BTreeMap;
use std::path::Path;

use ridesweep::analysis::validate::{
    compare_spectral, pair_by_id, spectral_table, SpectralDiff, SPECTRAL_HEADLINE_METRICS,
};
use ridesweep::evaluate::cpu::run_cpu;
use ridesweep::evaluate::spectral::{predicted_spread, SpectralEvaluator};
use ridesweep::evaluate::Evaluator;
use ridesweep::progress::Progress;
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;

/// Every metric of every group of `plan`, time path against the spectral expectation.
fn time_against_spectral(plan: &Plan) -> Vec<SpectralDiff> {
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let time = run_cpu::<f64>(plan, &scenarios, &Progress::hidden()).unwrap();
    let spectral = SpectralEvaluator.evaluate(plan, &scenarios, &Progress::hidden()).unwrap();
    let pairs = pair_by_id(&time, &spectral).unwrap();
    assert_eq!(pairs.len(), scenarios.len());
    let spread: BTreeMap<u32, Vec<(String, f64)>> =
        scenarios.iter().map(|s| s.id).zip(predicted_spread(plan, &scenarios)).collect();
    compare_spectral(&pairs, &spread).unwrap()
}

fn load(name: &str) -> Plan {
    let path = format!("{}/scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Plan::new(Scenarios::load(Path::new(&path)).unwrap(), None, None).unwrap()
}

fn assert_converges(name: &str, groups: usize) {
    assert_plan_converges(name, &load(name), groups);
}

fn assert_plan_converges(name: &str, plan: &Plan, groups: usize) {
    let diffs = time_against_spectral(plan);
    eprintln!("{name}:\n{}", spectral_table(&diffs, Some(&SPECTRAL_HEADLINE_METRICS)));
    assert_eq!(diffs.iter().filter(|d| d.metric == "ovtv_m_s2").count(), groups);
    assert!(diffs.iter().all(|d| d.seeds == 6));
    // Every compared metric (all axes, per-channel MSDV, segment RMS, all organ band powers).
    let failed: Vec<_> = diffs
        .iter()
        .filter(|d| !d.pass)
        .map(|d| {
            format!(
                "{} {}: {:+.4} (bound {:.4}), worst seed {:.2} σ",
                d.group, d.metric, d.rel_diff, d.bound, d.worst_seed_sd
            )
        })
        .collect();
    assert!(failed.is_empty(), "{name}: outside their bound: {failed:#?}");
}

#[test]
fn time_domain_metrics_converge_to_the_spectral_expectation() {
    assert_converges("convergence.toml", 6);
}

#[test]
fn point_contact_distance_rides_and_half_the_time_step_converge_too() {
    assert_converges("convergence_point.toml", 2);
}

/// Roads of waviness 3 (generated with γ_w, the spectral inputs from it) at two speeds, as a
/// design factor beside w = 2: every metric converges as for w = 2.
#[test]
fn roads_of_another_waviness_converge_too() {
    let text = "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [50, 110]\ndurations_s = [600]\nseeds = [1, 2, 3, 4, 5, 6]\n\
                [factors]\n\"road.waviness\" = [3.0]\n[output]\ncheckpoint_s = 60\n";
    let plan = Plan::new(Scenarios::parse(text, "waviness 3", Path::new(".")).unwrap(), None, None).unwrap();
    assert!(plan.expansion.design_points.iter().all(|p| p.waviness == 3.0));
    assert_plan_converges("waviness 3", &plan, 2);
}

/// The predicted σ of one ride against the scatter of 40 seeds (5-minute rides of class C at
/// 40 and 100 km/h): per family of metrics, the root-mean-square ratio of the seeds' standard
/// deviation to the prediction lies in 0.7–1.4 (40 seeds estimate a standard deviation to
/// about ±11 %; metrics of one family share the roads, so they do not average that out).
#[test]
fn the_predicted_spread_matches_the_scatter_of_forty_seeds() {
    let seeds: Vec<String> = (1..=40).map(|s| s.to_string()).collect();
    let text = format!(
        "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [40, 100]\ndurations_s = [300]\nseeds = [{}]\n\
         [output]\ncheckpoint_s = 60\n",
        seeds.join(", ")
    );
    let plan = Plan::new(Scenarios::parse(&text, "forty seeds", Path::new(".")).unwrap(), None, None).unwrap();
    let diffs = time_against_spectral(&plan);
    let family = |m: &str| {
        if ["_x_", "_y_"].iter().any(|a| m.contains(a)) {
            "squared axes (x, y)"
        } else if m.starts_with("aw_") || m == "ovtv_m_s2" {
            "linear axes and OVTV"
        } else if m.starts_with("msdv") || m == "msi_pct" {
            "MSDV and MSI"
        } else if m.starts_with("segment_rms") {
            "segment RMS"
        } else {
            "organ band powers"
        }
    };
    let mut ratios: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for d in &diffs {
        assert_eq!(d.seeds, 40);
        let seeds_sd = d.time_se * (d.seeds as f64).sqrt();
        ratios.entry(family(&d.metric)).or_default().push(seeds_sd / d.predicted_sd);
    }
    assert_eq!(ratios.len(), 5);
    for (family, r) in ratios {
        let rms = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        eprintln!("{family:<22} {} metrics: seeds' SD / predicted SD, rms {rms:.3}", r.len());
        assert!((0.7..=1.4).contains(&rms), "{family}: the seeds scatter {rms:.3} × the prediction");
    }
}
