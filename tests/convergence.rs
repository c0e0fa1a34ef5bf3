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
use ridesweep::scenario::{ScenarioResult, Scenarios};
use ridesweep::solve::plan::Plan;

/// Every metric of every group of `plan`, time path against the spectral expectation.
/// |share × whole − band alone| / band alone of the band test.
const BAND_ALONE_TOLERANCE: f64 = 1e-4;
/// MSDV of the default road band against the ISO 8608 line continued to 0.0005 cycles/m.
const CONTINUED_BAND_TOLERANCE: f64 = 0.02;

fn time_against_spectral(plan: &Plan) -> Vec<SpectralDiff> {
    time_rides_against_spectral(plan).1
}

/// The time path's rides of `plan` and [`time_against_spectral`]'s comparison.
fn time_rides_against_spectral(plan: &Plan) -> (Vec<ScenarioResult>, Vec<SpectralDiff>) {
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let time = run_cpu(plan, &scenarios, &Progress::hidden()).unwrap();
    let spectral = SpectralEvaluator.evaluate(plan, &scenarios, &Progress::hidden()).unwrap();
    let pairs = pair_by_id(&time, &spectral).unwrap();
    assert_eq!(pairs.len(), scenarios.len());
    let spread: BTreeMap<u32, Vec<(String, f64)>> =
        scenarios.iter().map(|s| s.id).zip(predicted_spread(plan, &scenarios)).collect();
    let diffs = compare_spectral(&pairs, &spread).unwrap();
    (time, diffs)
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
    let text = r#"[sweep]
classes = ["C"]
speeds_kmh = [50, 110]
durations_s = [600]
seeds = [1, 2, 3, 4, 5, 6]
[factors]
"road.waviness" = [3.0]
[output]
checkpoint_s = 60
"#;
    let plan = Plan::new(Scenarios::parse(text, "waviness 3", Path::new(".")).unwrap(), None, None).unwrap();
    assert!(plan.expansion.design_points.iter().all(|p| p.waviness == 3.0));
    assert_plan_converges("waviness 3", &plan, 2);
}

/// A band's share of a metric is what a road of that band alone gives: the shares of the
/// 80 km/h class C ride (full band) against (a) the spectral expectation of roads generated in
/// one third-octave band only, and (b) the time path on such roads (six 10-minute seeds, held
/// to the predicted scatter like the other convergence checks).
#[test]
fn a_bands_share_is_what_a_road_of_that_band_alone_gives() {
    let ride = r#"[sweep]
classes = ["C"]
speeds_kmh = [80]
durations_s = [600]
seeds = [1, 2, 3, 4, 5, 6]
[output]
checkpoint_s = 60
"#;
    let parse =
        |text: &str| Plan::new(Scenarios::parse(text, "one band", Path::new(".")).unwrap(), None, None).unwrap();
    let full = parse(ride);
    let spectral = |plan: &Plan| {
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().take(1).collect();
        SpectralEvaluator.evaluate(plan, &scenarios, &Progress::hidden()).unwrap().remove(0)
    };
    let whole = spectral(&full);
    // The band 0.0708–0.0891 cycles/m: the largest share of OVTV at this speed.
    let (lo, hi) = (10f64.powf(-1.15), 10f64.powf(-1.05));
    let narrow = parse(&format!(
        r#"{ride}[road]
band_cpm = [{lo}, {hi}]
"#
    ));
    let alone = spectral(&narrow);
    let mut worst: f64 = 0.0;
    for metric in
        ["aw_seat_z_m_s2", "aw_back_z_m_s2", "aw_feet_z_m_s2", "aw_seat_ry_rad_s2", "aw_back_x_m_s2", "msdv_m_s15"]
    {
        let bands: Vec<_> = whole.sensitivity.iter().filter(|b| b.metric == metric).collect();
        let share = bands
            .iter()
            .find(|b| (b.band_lo_cpm / lo - 1.0).abs() < 1e-9)
            .unwrap_or_else(|| panic!("{metric}: no band at {lo}"))
            .share;
        // The metric's value holds the generated band's part; the shares the road below it too.
        let generated: f64 = bands.iter().filter(|b| b.in_road_band).map(|b| b.share).sum();
        let value = |r: &ScenarioResult| r.metrics.named_values().into_iter().find(|(n, _)| n == metric).unwrap().1;
        let from_share = share / generated * value(&whole).powi(2);
        let rel = from_share / value(&alone).powi(2) - 1.0;
        eprintln!(
            "{metric}: share {share:.4} of the whole; band alone {:.4e}, share × whole {from_share:.4e}: {rel:+.2e}",
            value(&alone).powi(2)
        );
        worst = worst.max(rel.abs());
    }
    // The two integrate one integrand on different grids (135 points of the full band's grid
    // against 4000 of the narrow one): 3× the measured 2.9·10⁻⁵ (MSDV; the axes 2.5·10⁻⁶).
    assert!(worst < BAND_ALONE_TOLERANCE, "{worst}");
    // The weighted axes (the squared ones included, and the floor at the seat mount) and MSDV;
    // not the organ band powers, which a one-band road leaves empty in the expectation but not
    // in a finite Welch estimate.
    let diffs: Vec<_> = time_against_spectral(&narrow)
        .into_iter()
        .filter(|d| d.metric.starts_with("aw_") || d.metric.starts_with("msdv"))
        .collect();
    let names: Vec<&str> = diffs.iter().map(|d| d.metric.as_str()).collect();
    eprintln!("one band:\n{}", spectral_table(&diffs, Some(&names)));
    let failed: Vec<_> = diffs
        .iter()
        .filter(|d| !d.pass)
        .map(|d| format!("{} {:+.4} (bound {:.4})", d.metric, d.rel_diff, d.bound))
        .collect();
    assert!(diffs.len() == 19 && failed.is_empty(), "{} compared; outside their bound: {failed:#?}", diffs.len());
}

/// The predicted σ of one ride against the scatter of 40 seeds (5-minute rides of class C at
/// 40 and 100 km/h): per family of metrics, the root-mean-square ratio of the seeds' standard
/// deviation to the prediction lies in 0.7–1.4 (40 seeds estimate a standard deviation to
/// about ±11 %; metrics of one family share the roads, so they do not average that out).
#[test]
fn the_predicted_spread_matches_the_scatter_of_forty_seeds() {
    let seeds: Vec<String> = (1..=40).map(|s| s.to_string()).collect();
    let text = format!(
        r#"[sweep]
classes = ["C"]
speeds_kmh = [40, 100]
durations_s = [300]
seeds = [{}]
[output]
checkpoint_s = 60
"#,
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
        } else if m.starts_with("tyre_load") || m.starts_with("suspension_travel") {
            "road holding"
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
    assert_eq!(ratios.len(), 6);
    for (family, r) in ratios {
        let rms = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        eprintln!("{family:<22} {} metrics: seeds' SD / predicted SD, rms {rms:.3}", r.len());
        assert!((0.7..=1.4).contains(&rms), "{family}: the seeds scatter {rms:.3} × the prediction");
    }
}

/// `[output] msdv_fore_aft = true` on the spectral path: the total MSDV adds the fore-aft
/// channel by root-sum-of-squares (its expectation from the squared channel, as the time path
/// counts it), the channel itself is the same either way, and the MSDV's road-band shares
/// still sum to one with the fore-aft channel's part (∝ G_d²) in them.
#[test]
fn the_spectral_total_counts_the_fore_aft_channel_when_asked() {
    let ride = r#"[sweep]
classes = ["A", "D"]
speeds_kmh = [60]
durations_s = [300]
seeds = [1]
[output]
"#;
    let evaluate = |extra: &str| {
        let plan =
            Plan::new(Scenarios::parse(&format!("{ride}{extra}"), "fore-aft", Path::new(".")).unwrap(), None, None)
                .unwrap();
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
        SpectralEvaluator.evaluate(&plan, &scenarios, &Progress::hidden()).unwrap()
    };
    let (paper, counted) = (evaluate(""), evaluate("msdv_fore_aft = true\n"));
    for (p, c) in paper.iter().zip(&counted) {
        let value = |r: &ScenarioResult, name: &str| {
            r.metrics.named_values().into_iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name}")).1
        };
        let x = value(p, "msdv_x_m_s15");
        assert!(x > 0.0 && x == value(c, "msdv_x_m_s15"), "the fore-aft channel {x}");
        let want = (value(p, "msdv_m_s15").powi(2) + x * x).sqrt();
        assert!((value(c, "msdv_m_s15") / want - 1.0).abs() < 1e-12, "{} vs {want}", value(c, "msdv_m_s15"));
        let shares = |r: &ScenarioResult| -> Vec<f64> {
            r.sensitivity.iter().filter(|b| b.metric == "msdv_m_s15").map(|b| b.share).collect()
        };
        let (a, b) = (shares(p), shares(c));
        assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12, "shares sum to {}", b.iter().sum::<f64>());
        assert!(a.iter().zip(&b).any(|(u, v)| u != v), "the fore-aft channel is in the shares");
        eprintln!("{}: fore-aft {x:.3e}, total {:.5e} → {:.5e}", p.scenario.key(), value(p, "msdv_m_s15"), want);
    }
}

/// On the default road (its band follows the metrics), class C's MSDV rises with speed from 40
/// to 180 km/h on both paths, as the ISO 8608 line makes it: G_d ∝ n⁻² puts more
/// low-frequency acceleration under a faster car. The spectral expectation holds to within
/// [`CONTINUED_BAND_TOLERANCE`] of the road continued to 0.0005 cycles/m, and the time path
/// (linear tyres and no stops, so that it is the model the expectation is of) converges to it
/// like the other convergence checks; each speed's below-band share is near zero.
#[test]
fn motion_sickness_rises_with_speed_on_the_default_road() {
    let ride = r#"[sweep]
classes = ["C"]
speeds_kmh = [40, 80, 120, 180]
durations_s = [300]
seeds = [1, 2, 3, 4]
[solver]
tyre_contact = "linear"
bump_stops = false
[output]
checkpoint_s = 60
"#;
    let parse =
        |text: &str| Plan::new(Scenarios::parse(text, "default band", Path::new(".")).unwrap(), None, None).unwrap();
    let spectral = |plan: &Plan| {
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().filter(|s| s.seed == 1).collect();
        SpectralEvaluator.evaluate(plan, &scenarios, &Progress::hidden()).unwrap()
    };
    let default = parse(ride);
    let continued = parse(&format!("{ride}[road]\nband_cpm = [0.0005, 10]\n"));
    let msdv = |r: &ScenarioResult| r.metrics.named_values().into_iter().find(|(n, _)| n == "msdv_m_s15").unwrap().1;
    let (expected, wide) = (spectral(&default), spectral(&continued));
    for (e, w) in expected.iter().zip(&wide) {
        let below: f64 =
            e.sensitivity.iter().filter(|b| b.metric == "msdv_m_s15" && !b.in_road_band).map(|b| b.share).sum();
        let rel = msdv(e) / msdv(w) - 1.0;
        eprintln!(
            "{} km/h: MSDV {:.4} (continued {:.4}: {rel:+.2e}), below the band {below:.2e}",
            e.scenario.speed_kmh,
            msdv(e),
            msdv(w)
        );
        assert!(rel.abs() < CONTINUED_BAND_TOLERANCE, "{} km/h: {rel:+.4}", e.scenario.speed_kmh);
        assert!(below < 1e-3, "{} km/h: {below} of MSDV below the band", e.scenario.speed_kmh);
    }
    assert!(expected.windows(2).all(|p| msdv(&p[1]) > msdv(&p[0])), "the expectation does not rise with speed");
    let (time, diffs) = time_rides_against_spectral(&default);
    let mean_msdv = |v: f64| {
        let rides: Vec<f64> = time.iter().filter(|r| r.scenario.speed_kmh == v).map(msdv).collect();
        rides.iter().sum::<f64>() / rides.len() as f64
    };
    let means: Vec<f64> = [40.0, 80.0, 120.0, 180.0].into_iter().map(mean_msdv).collect();
    eprintln!("time path, mean of four seeds: {means:.4?}");
    assert!(means.windows(2).all(|p| p[1] > p[0]), "the time path does not rise with speed: {means:?}");
    let failed: Vec<_> =
        diffs.iter().filter(|d| !d.pass).map(|d| format!("{} {}: {:+.4}", d.group, d.metric, d.rel_diff)).collect();
    assert!(failed.is_empty(), "outside their bound: {failed:#?}");
}

/// The shipped study's suspension seat (scenarios/seat_params.toml) on class C at 40 and
/// 80 km/h, six 5-minute seeds, with `extra` appended to the sweep.
fn seat_plan(extra: &str) -> Plan {
    let text = format!(
        "params = \"seat_params.toml\"\n[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [40, 80]\ndurations_s = [300]\n\
         seeds = [1, 2, 3, 4, 5, 6]\n{extra}[output]\ncheckpoint_s = 60\n"
    );
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let plan = Plan::new(Scenarios::parse(&text, "suspension seat", &base).unwrap(), None, None).unwrap();
    assert!(plan.models.seated.all().is_some(), "the 19-DOF solver");
    plan
}

/// A linear suspension seat (no friction, end stops, tyre lift-off or bump stops): the 19-DOF
/// time path converges to the spectral expectation on every metric, like the rigid seat's, with
/// the seat pan on the frame and the floor at the mount among them.
#[test]
fn a_linear_suspension_seat_converges_to_the_spectral_expectation() {
    let plan = seat_plan(
        "[factors]\n\"seat.suspension.friction\" = [0.0]\n[solver]\nbump_stops = false\ntyre_contact = \"linear\"\n",
    );
    let diffs = time_against_spectral(&plan);
    assert!(diffs.iter().any(|d| d.metric == "aw_floor_z_m_s2"), "the floor is compared");
    assert_plan_converges("linear suspension seat", &plan, 2);
}

/// The seat's friction (30 N smoothed over 0.01 m/s) is statistically linearised on the
/// spectral path; against the time path, which integrates it, the linearisation's accuracy on
/// the comfort figures is 10 % (OVTV, MSDV, seat and floor aw; the worst, the seat pan's aw at
/// 40 km/h, 8 % under: a friction seat sticks at small travel rates, which an equivalent
/// damper does not). The organ band powers above a few hertz, which the friction's harmonics
/// feed, are outside it (docs/methods.md, "Suspension seat").
#[test]
fn the_linearised_friction_holds_the_comfort_figures_to_ten_percent() {
    let plan = seat_plan("");
    let diffs = time_against_spectral(&plan);
    eprintln!("friction seat:\n{}", spectral_table(&diffs, Some(&SPECTRAL_HEADLINE_METRICS)));
    for metric in ["ovtv_m_s2", "msdv_m_s15", "aw_seat_z_m_s2", "aw_floor_z_m_s2"] {
        let of: Vec<_> = diffs.iter().filter(|d| d.metric == metric).collect();
        assert_eq!(of.len(), 2, "{metric} in both groups");
        for d in of {
            assert!(d.rel_diff.abs() <= 0.10, "{} {metric}: {:+.4}", d.group, d.rel_diff);
        }
    }
}
