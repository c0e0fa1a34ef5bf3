//! The time-domain CPU path converges to the spectral expectation: classes A and C at 40,
//! 80 and 120 km/h, six seeds of 20-minute rides (scenarios/convergence.toml). Bound per
//! group and metric: |mean over seeds − expectation| ≤ t(0.995, 5)·SE + 1 % (the seeds' own
//! scatter, plus the documented discretisation allowance of the digital path).

use std::path::Path;

use ridesweep::analysis::validate::{compare_spectral, pair_by_id, spectral_table, SPECTRAL_HEADLINE_METRICS};
use ridesweep::evaluate::cpu::run_cpu;
use ridesweep::evaluate::spectral::SpectralEvaluator;
use ridesweep::evaluate::Evaluator;
use ridesweep::progress::Progress;
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;

#[test]
fn time_domain_metrics_converge_to_the_spectral_expectation() {
    let file = Scenarios::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/convergence.toml"))).unwrap();
    let sweep = Plan::new(file, None, None).unwrap();
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    let time = run_cpu::<f64>(&sweep, &scenarios, &Progress::hidden()).unwrap();
    let spectral = SpectralEvaluator.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    let pairs = pair_by_id(&time, &spectral).unwrap();
    assert_eq!(pairs.len(), scenarios.len());
    let diffs = compare_spectral(&pairs).unwrap();
    let checked = SPECTRAL_HEADLINE_METRICS;
    eprintln!("{}", spectral_table(&diffs, Some(&checked)));
    let groups = diffs.iter().filter(|d| d.metric == "ovtv_m_s2").count();
    assert_eq!(groups, 6, "two classes × three speeds");
    for d in diffs.iter().filter(|d| checked.contains(&d.metric.as_str())) {
        assert_eq!(d.seeds, 6);
        assert!(d.pass, "{}: {} differs by {:+.4} (bound {:.4})", d.group, d.metric, d.rel_diff, d.bound);
    }
    // Every other compared metric (all axes, per-channel MSDV, segment RMS, all organ band
    // powers) stays inside its bound too.
    let failed: Vec<_> = diffs.iter().filter(|d| !d.pass).map(|d| format!("{} {}", d.group, d.metric)).collect();
    assert!(failed.is_empty(), "outside their bound: {failed:?}");
}
