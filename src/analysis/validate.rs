//! `validate`: hold one path to another, all of them read through the one evaluator
//! interface. GPU (f32) against the CPU reference (f64), metric by metric, with documented
//! tolerances; or the time-domain CPU path against the spectral expectation, within the
//! scatter the seeds themselves show. [`CANDIDATES`] lists the paths; [`validate`] runs one.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::evaluate::spectral::predicted_spread;
use crate::evaluate::{select, Backend, Evaluator, Method};
use crate::metrics::holding::{RoadHolding, LINEAR_MODEL_LIMIT};
use crate::metrics::ride::metric_name;
use crate::output::columns as column;
use crate::output::text::{number, table};
use crate::progress::Progress;
use crate::scenario::ScenarioResult;
use crate::solve::plan::Plan;

/// How a candidate's results are held to the reference's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Comparison {
    /// Scenario by scenario and metric by metric, within [`gpu_tolerance`].
    PerScenario,
    /// The reference's mean over the seeds of each group against the candidate's expectation.
    SeedMean,
}

/// A path `validate` holds against the CPU reference.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    /// The `--against` value.
    pub(crate) name: &'static str,
    /// One line for `--help`.
    pub(crate) help: &'static str,
    pub(crate) backend: Backend,
    pub(crate) method: Method,
    /// How the report names it.
    pub(crate) label: &'static str,
    pub(crate) comparison: Comparison,
}

/// Every path `validate` can hold against the CPU reference: a new evaluator is validated by
/// adding its line here.
pub(crate) const CANDIDATES: [Candidate; 3] = [
    Candidate {
        name: "gpu",
        help: "GPU (f32 WGSL shader) against the CPU reference (f64), per metric",
        backend: Backend::Gpu,
        method: Method::Time,
        label: "gpu (f32)",
        comparison: Comparison::PerScenario,
    },
    Candidate {
        name: "cpu-f32",
        help: "the GPU's f32 arithmetic in CPU lanes against the CPU reference (f64), per metric",
        backend: Backend::CpuF32,
        method: Method::Time,
        label: "cpu-f32",
        comparison: Comparison::PerScenario,
    },
    Candidate {
        name: "spectral",
        help: "CPU time integration against the spectral expectation, per group of seeds",
        backend: Backend::Cpu,
        method: Method::Spectral,
        label: "spectral",
        comparison: Comparison::SeedMean,
    },
];

/// The reference every candidate is held against: the f64 CPU time integration.
pub(crate) const REFERENCE: (Backend, Method, &str) = (Backend::Cpu, Method::Time, "cpu (f64)");

/// The outcome of one `validate`, printed as a table or serialised as JSON.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub(crate) enum Validation {
    Backends(BackendReport),
    Spectral(SpectralReport),
}

/// Time against spectral: every metric of every group of seeds.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct SpectralReport {
    pub(crate) against: &'static str,
    pub(crate) scenarios: usize,
    /// Scenarios compared pairwise by id; equals `scenarios` in a finished validation.
    pub(crate) compared: usize,
    pub(crate) pass: bool,
    pub(crate) metrics: Vec<SpectralDiff>,
    /// Groups of seeds not compared: the spectral path's lift-off or bump-stop probability
    /// passes [`LINEAR_MODEL_LIMIT`], where the time path's tyres leave the road and its
    /// stops engage, as the linear expectation's do not.
    pub(crate) outside_linear_model: Vec<String>,
}

/// Run every scenario of `plan` on the reference and on `candidate` and compare them.
/// `quiet` hides the progress bars.
pub(crate) fn validate(plan: &Plan, candidate: &Candidate, quiet: bool) -> Result<Validation> {
    // The candidate first: a missing GPU is reported before the reference's work.
    let mut candidate_path = select(candidate.backend, candidate.method, false)?;
    let (backend, method, reference_label) = REFERENCE;
    let mut reference_path = select(backend, method, false)?;
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let steps: u64 = scenarios.iter().map(|s| plan.total_steps(s)).sum();
    let run = |path: &mut dyn Evaluator, label: &str| -> Result<Vec<ScenarioResult>> {
        let progress = Progress::new(steps, quiet, label);
        let results = path.evaluate(plan, &scenarios, &progress);
        progress.finish();
        results
    };
    let reference = run(reference_path.as_mut(), backend.name())?;
    let results = run(candidate_path.as_mut(), candidate.name)?;
    let pairs = pair_by_id(&reference, &results)?;
    let compared = pairs.len();
    Ok(match candidate.comparison {
        Comparison::PerScenario => {
            let metrics = compare_backends(&pairs, plan.welch.resolution_hz())?;
            let pass = metrics.iter().all(|m| m.pass);
            Validation::Backends(BackendReport {
                reference: reference_label.into(),
                candidate: candidate.label.into(),
                adapter: candidate_path.adapter(),
                scenarios: scenarios.len(),
                compared,
                metrics,
                pass,
            })
        }
        Comparison::SeedMean => {
            let spread: BTreeMap<u32, Vec<(String, f64)>> =
                scenarios.iter().map(|s| s.id).zip(predicted_spread(plan, &scenarios)).collect();
            let metrics = compare_spectral(&pairs, &spread)?;
            let pass = metrics.iter().all(|m| m.pass);
            let mut outside: Vec<SeedGroup> =
                pairs.iter().filter(|(_, s)| outside_the_linear_model(s)).map(|(t, _)| seed_group(t)).collect();
            outside.sort();
            outside.dedup();
            let outside_linear_model = outside.into_iter().map(|g| g.name).collect();
            Validation::Spectral(SpectralReport {
                against: candidate.name,
                scenarios: scenarios.len(),
                compared,
                pass,
                metrics,
                outside_linear_model,
            })
        }
    })
}

impl Validation {
    pub(crate) fn pass(&self) -> bool {
        match self {
            Validation::Backends(r) => r.pass,
            Validation::Spectral(r) => r.pass,
        }
    }

    /// The printed report; `all` lists every spectral metric, not only the headline ones.
    pub(crate) fn text(&self, all: bool) -> String {
        match self {
            Validation::Backends(r) => r.table(),
            Validation::Spectral(r) => {
                let subset = if all { None } else { Some(&SPECTRAL_HEADLINE_METRICS[..]) };
                let mut text = spectral_table(&r.metrics, subset);
                let failed = r.metrics.iter().filter(|m| !m.pass).count();
                if !r.outside_linear_model.is_empty() {
                    text.push_str(&format!(
                        "not compared, outside the linear model (lift-off or bump-stop probability above {LINEAR_MODEL_LIMIT:e}): {}\n",
                        r.outside_linear_model.join("; ")
                    ));
                }
                text.push_str(&format!(
                    "{} scenarios compared pairwise by id; {failed} of {} comparisons outside their bound\n",
                    r.compared,
                    r.metrics.len()
                ));
                text
            }
        }
    }
}

/// Largest relative difference of one metric over all scenarios (an organ metric relative to
/// the larger of its reference value and its floor, [`ORGAN_RESOLVED_SHARE`]).
#[derive(Debug, Clone, Serialize)]
pub struct MetricDiff {
    /// The metric's name (units in the name).
    pub metric: String,
    /// Its largest relative difference between the backends.
    pub max_rel_diff: f64,
    /// Where it occurs.
    pub scenario_id: u32,
    pub(crate) reference: f64,
    pub(crate) candidate: f64,
    /// The largest relative difference allowed.
    pub tolerance: f64,
    pub(crate) reason: &'static str,
    /// Whether `max_rel_diff` is within `tolerance`.
    pub pass: bool,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct BackendReport {
    pub(crate) reference: String,
    pub(crate) candidate: String,
    pub(crate) adapter: Option<String>,
    pub(crate) scenarios: usize,
    /// Scenarios compared pairwise by id; equals `scenarios` in a finished validation.
    pub(crate) compared: usize,
    pub(crate) metrics: Vec<MetricDiff>,
    pub(crate) pass: bool,
}

/// Tolerance of a metric family, f32 (GPU or CPU lanes) against the f64 reference, and why.
pub(crate) fn gpu_tolerance(metric: &str) -> (f64, &'static str) {
    if metric.ends_with("_peak_freq_hz") {
        (0.0, "the peak must fall in the same PSD bin (reported as Hz difference / bin width)")
    } else if metric.starts_with("lift_off_fraction") {
        (
            1e-4,
            "an absolute fraction of the measured time: the steps a tyre spends without contact force are \
             counted at a threshold, where an f32 force may fall on the other side of zero",
        )
    } else if metric.starts_with("segment_rms") {
        (1e-4, "unweighted f32 accelerations, partial sums folded in f64; measured <= 2e-6")
    } else if metric.starts_with("organ_") && metric.ends_with("_peak_psd_m2_s4_hz") {
        (
            2e-3,
            "a Welch PSD bin of f32 segment accelerations, relative to the larger of the peak and 0.1 % of \
             the segment's variance per Hz of band: f32 resolves a band to a fraction of the whole signal, \
             not of the band; measured <= 5.5e-4 on quick.toml, 1.2e-3 in the neck's band with the wheels in \
             flight (CPU lanes and GPU alike)",
        )
    } else if metric.starts_with("organ_") {
        (
            1e-3,
            "the band's power from a Welch PSD of f32 segment accelerations, relative to the larger of it and \
             0.1 % of the segment's variance (see the peak); measured <= 2.6e-4",
        )
    } else {
        (
            1e-3,
            "f32 state, trapezoidal state-variable sections (poles near z = 1 keep their place and their \
             round-off small) and per-chunk partial sums folded in f64; measured <= 1.5e-5 on quick.toml, \
             short point-contact rides, speed profiles, road events and flight",
        )
    }
}

/// The share of a segment's variance below which an organ band is compared against that
/// share instead of its own power (see [`gpu_tolerance`]).
pub(crate) const ORGAN_RESOLVED_SHARE: f64 = 1e-3;

/// What each organ metric of a reference result is compared relative to: the metric itself,
/// or [`ORGAN_RESOLVED_SHARE`] of its segment's variance (per Hz of band for a peak), whichever
/// is larger. By metric name; other metrics are compared relative to themselves.
fn organ_floors(r: &ScenarioResult) -> BTreeMap<String, f64> {
    let mut floors = BTreeMap::new();
    for o in &r.metrics.organs {
        let variance = ORGAN_RESOLVED_SHARE * o.rms_m_s2 * o.rms_m_s2;
        floors.insert(metric_name::organ_peak_psd(&o.organ), variance / (o.band_hi_hz - o.band_lo_hz));
        floors.insert(metric_name::organ_band_power(&o.organ), variance);
    }
    floors
}

/// Every compared metric of a result, by name.
pub(crate) fn metric_values(r: &ScenarioResult) -> Vec<(String, f64)> {
    r.metrics.named_values()
}

/// Pair every `candidate` result with the `reference` result of the same scenario id, in the
/// reference's order. A scenario missing from either side, present in only one, or present
/// twice is an error, and so is an empty comparison: nothing compared must never pass.
pub fn pair_by_id<'a>(
    reference: &'a [ScenarioResult],
    candidate: &'a [ScenarioResult],
) -> Result<Vec<(&'a ScenarioResult, &'a ScenarioResult)>> {
    fn index<'r>(side: &str, results: &'r [ScenarioResult]) -> Result<BTreeMap<u32, &'r ScenarioResult>> {
        let mut by_id = BTreeMap::new();
        for r in results {
            if by_id.insert(r.scenario.id, r).is_some() {
                return Err(Error::failed(format!("the {side} returned scenario {} twice", r.scenario.id)));
            }
        }
        Ok(by_id)
    }
    let listed = |ids: Vec<u32>| {
        let shown: Vec<String> = ids.iter().take(8).map(u32::to_string).collect();
        format!(
            "{}{}",
            shown.join(", "),
            if ids.len() > 8 { format!(" … ({} in all)", ids.len()) } else { String::new() }
        )
    };
    if reference.is_empty() {
        return Err(Error::failed("nothing to compare: the reference returned no scenario"));
    }
    let refs = index("reference", reference)?;
    let cands = index("candidate", candidate)?;
    let missing: Vec<u32> = refs.keys().filter(|id| !cands.contains_key(id)).copied().collect();
    if !missing.is_empty() {
        return Err(Error::failed(format!(
            "the candidate lacks {} of {} scenarios: {}",
            missing.len(),
            refs.len(),
            listed(missing)
        )));
    }
    let extra: Vec<u32> = cands.keys().filter(|id| !refs.contains_key(id)).copied().collect();
    if !extra.is_empty() {
        return Err(Error::failed(format!("the candidate returned scenarios the reference lacks: {}", listed(extra))));
    }
    Ok(reference.iter().map(|r| (r, cands[&r.scenario.id])).collect())
}

/// The metrics of a pair, side by side; the two sides must name the same metrics in the same order.
fn paired_metrics(
    a: &ScenarioResult,
    b: &ScenarioResult,
    metrics: fn(&ScenarioResult) -> Vec<(String, f64)>,
) -> Result<Vec<(String, f64, f64)>> {
    let (x, y) = (metrics(a), metrics(b));
    if x.len() != y.len() || x.iter().zip(&y).any(|(p, q)| p.0 != q.0) {
        return Err(Error::failed(format!(
            "scenario {}: the candidate reports other metrics than the reference ({} against {})",
            a.scenario.id,
            y.len(),
            x.len()
        )));
    }
    Ok(x.into_iter().zip(y).map(|((name, v), (_, w))| (name, v, w)).collect())
}

/// Scenario pairs (reference, candidate) of one id, from [`pair_by_id`].
pub(crate) type Pairs<'a> = [(&'a ScenarioResult, &'a ScenarioResult)];

/// Compare the candidate with the reference, pair by pair. `bin_hz` is the organ PSD
/// resolution (a peak-frequency difference is counted in bins).
pub fn compare_backends(pairs: &Pairs, bin_hz: f64) -> Result<Vec<MetricDiff>> {
    let mut worst: BTreeMap<String, MetricDiff> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for &(a, b) in pairs {
        let floors = organ_floors(a);
        for (name, x, y) in paired_metrics(a, b, metric_values)? {
            let diff = if name.ends_with("_peak_freq_hz") {
                ((x - y).abs() / bin_hz).round()
            } else if name.starts_with("lift_off_fraction") {
                (y - x).abs()
            } else if x == y || (x.is_nan() && y.is_nan()) {
                0.0
            } else {
                let floor = floors.get(&name).copied().unwrap_or(0.0);
                (y - x).abs() / x.abs().max(floor).max(f64::MIN_POSITIVE)
            };
            let (tolerance, reason) = gpu_tolerance(&name);
            let entry = worst.entry(name.clone()).or_insert_with(|| {
                order.push(name.clone());
                MetricDiff {
                    metric: name.clone(),
                    max_rel_diff: -1.0,
                    scenario_id: a.scenario.id,
                    reference: x,
                    candidate: y,
                    tolerance,
                    reason,
                    pass: true,
                }
            });
            if diff > entry.max_rel_diff || diff.is_nan() {
                *entry = MetricDiff {
                    max_rel_diff: diff,
                    scenario_id: a.scenario.id,
                    reference: x,
                    candidate: y,
                    pass: diff <= tolerance,
                    ..entry.clone()
                };
            }
        }
    }
    Ok(order.into_iter().map(|n| worst.remove(&n).expect("inserted")).collect())
}

impl BackendReport {
    pub(crate) fn table(&self) -> String {
        let mut s = format!(
            "validate: {} against {} on {} scenarios, {} compared pairwise by id{}\n",
            self.candidate,
            self.reference,
            self.scenarios,
            self.compared,
            self.adapter.as_ref().map_or(String::new(), |a| format!(" (adapter {a})"))
        );
        let rows: Vec<Vec<String>> = self
            .metrics
            .iter()
            .map(|m| {
                vec![
                    m.metric.clone(),
                    number(m.max_rel_diff, 2),
                    m.scenario_id.to_string(),
                    number(m.tolerance, 2),
                    if m.pass { "ok" } else { "FAIL" }.to_string(),
                ]
            })
            .collect();
        s += &table(&["metric", "max rel diff", "scenario", "tolerance", ""], &rows, 0);
        writeln!(
            s,
            "{}",
            if self.pass { "all metrics within tolerance" } else { "some metrics exceed their tolerance" }
        )
        .ok();
        s
    }
}

/// One metric of one group of rides (every input equal but the seed): the time-domain mean
/// over the seeds against the spectral expectation, within the scatter the spectral path
/// predicts for one ride (not the scatter the seeds show, which a wild seed would widen).
#[derive(Debug, Clone, Serialize)]
pub struct SpectralDiff {
    /// The group's inputs, seeds aside.
    pub group: String,
    /// The metric's name (units in the name).
    pub metric: String,
    /// Rides (seeds) in the group.
    pub seeds: usize,
    pub(crate) time_mean: f64,
    /// Standard error of the mean as the seeds show it (for information).
    pub time_se: f64,
    pub(crate) spectral: f64,
    /// Predicted standard deviation of one ride's value over road realisations.
    pub predicted_sd: f64,
    /// (time mean − spectral) / spectral.
    pub rel_diff: f64,
    /// The bound on |rel_diff|: `Z_MEAN`·predicted_sd/√seeds/spectral + `DISCRETISATION_ALLOWANCE`.
    pub bound: f64,
    /// The farthest seed from the expectation, in predicted standard deviations (after the
    /// discretisation allowance); each must stay within `Z_SEED`.
    pub worst_seed_sd: f64,
    /// Whether `rel_diff` is within `bound` and every seed within `Z_SEED`.
    pub pass: bool,
}

/// Systematic allowance of the time path against the analog, continuous oracle: digital
/// weighting (< 0.05 dB in band), central-difference dispersion and the AA filter (< 0.2 %).
pub(crate) const DISCRETISATION_ALLOWANCE: f64 = 0.01;

/// Standard deviations a group mean may stray from the expectation: about 6·10⁻⁵ two-sided
/// for a Gaussian, so the ~300 comparisons of the convergence check have a 2 % chance of one
/// false alarm.
pub(crate) const Z_MEAN: f64 = 4.0;

/// Standard deviations one seed may stray (7·10⁻⁶ two-sided: the ~1 500 per-seed checks).
pub(crate) const Z_SEED: f64 = 4.5;

/// The metrics `validate --against spectral` prints by default and the convergence test holds:
/// comfort, seat vertical RMS, motion sickness, and the band powers of the pelvis (pelvis,
/// urinary bladder) and abdomen (stomach, kidneys) PSDs.
pub const SPECTRAL_HEADLINE_METRICS: [&str; 7] = [
    column::OVTV,
    column::AW_SEAT_Z,
    column::MSDV,
    "organ_pelvis_band_power_m2_s4",
    "organ_urinary_bladder_band_power_m2_s4",
    "organ_stomach_band_power_m2_s4",
    "organ_kidneys_band_power_m2_s4",
];

/// Metrics compared with the spectral path (MTVV and crest factors have no expectation).
pub(crate) fn spectral_metrics(r: &ScenarioResult) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = metric_values(r)
        .into_iter()
        .filter(|(n, _)| {
            n == column::OVTV
                || n == column::MSDV
                || n == column::MSI
                || n.starts_with("aw_")
                || n.starts_with("msdv_")
                || n.starts_with("segment_rms")
                || n.ends_with("_band_power_m2_s4")
                || n.starts_with("tyre_load_rms_ratio")
                || n.starts_with("suspension_travel_rms")
        })
        .collect();
    out.dedup_by(|a, b| a.0 == b.0);
    out
}

/// A ride's group of seeds: everything but the seed, ordered as numbers (class, speed, ride
/// kind and length, design point), with its printed name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct SeedGroup {
    class: String,
    speed_mkmh: i64,
    ride: (u8, i64),
    point: usize,
    name: String,
}

fn seed_group(r: &ScenarioResult) -> SeedGroup {
    let s = &r.scenario;
    let (ride, text) = match s.ride {
        crate::scenario::Ride::Duration(d) => ((0, (d * 1e6).round() as i64), format!("{d} s")),
        crate::scenario::Ride::Distance(m) => ((1, (m * 1e6).round() as i64), format!("{m} m")),
    };
    SeedGroup {
        class: s.roughness.to_string(),
        speed_mkmh: (s.speed_kmh * 1e3).round() as i64,
        ride,
        point: s.design_point,
        name: format!("class {} {} km/h {text} point {}", s.roughness, s.speed_kmh, s.design_point),
    }
}

/// Whether a spectral result expects the tyres to leave the road or the stops to engage more
/// often than [`LINEAR_MODEL_LIMIT`]: there the time path is not the linear model.
pub(crate) fn outside_the_linear_model(spectral: &ScenarioResult) -> bool {
    let h = spectral.metrics.holding.as_ref();
    let worst = |f: fn(&RoadHolding) -> Option<[f64; 2]>| h.and_then(f).map_or(0.0, |[a, b]| a.max(b));
    let seat_stop = spectral.metrics.seat.and_then(|s| s.seat_end_stop_probability).unwrap_or(0.0);
    worst(|h| h.lift_off_probability).max(worst(|h| h.bump_stop_probability)).max(seat_stop) > LINEAR_MODEL_LIMIT
}

/// Group the time results of `pairs` (time, spectral) by everything but the seed and compare
/// each group with its spectral expectation; `spread` gives the predicted standard deviation
/// of one ride's metrics by scenario id (`evaluate::spectral::predicted_spread`).
/// Groups of seeds only where the linear model holds (the others: [`outside_the_linear_model`]).
pub fn compare_spectral(pairs: &Pairs, spread: &BTreeMap<u32, Vec<(String, f64)>>) -> Result<Vec<SpectralDiff>> {
    let mut groups: BTreeMap<SeedGroup, (Vec<&ScenarioResult>, &ScenarioResult)> = BTreeMap::new();
    for &(t, s) in pairs {
        paired_metrics(t, s, spectral_metrics)?;
        if !outside_the_linear_model(s) {
            groups.entry(seed_group(t)).or_insert_with(|| (Vec::new(), s)).0.push(t);
        }
    }
    let mut out = Vec::new();
    for (group, (rides, expected)) in groups {
        let n = rides.len();
        let values: Vec<Vec<(String, f64)>> = rides.iter().map(|r| spectral_metrics(r)).collect();
        let sd_of = spread
            .get(&expected.scenario.id)
            .ok_or_else(|| Error::failed(format!("no predicted spread for scenario {}", expected.scenario.id)))?;
        for (i, (metric, spectral)) in spectral_metrics(expected).into_iter().enumerate() {
            let sd = sd_of.iter().find(|(m, _)| *m == metric).map(|(_, v)| *v).ok_or_else(|| {
                Error::failed(format!("no predicted spread of {metric} for scenario {}", expected.scenario.id))
            })?;
            let xs: Vec<f64> = values.iter().map(|v| v[i].1).collect();
            // A metric the time path does not give has nothing to compare.
            if xs.iter().all(|x| !x.is_finite()) {
                continue;
            }
            let mean = xs.iter().sum::<f64>() / n as f64;
            let time_se = if n > 1 {
                (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64 / n as f64).sqrt()
            } else {
                f64::NAN
            };
            let rel_diff = (mean - spectral) / spectral;
            let bound = Z_MEAN * sd / (n as f64).sqrt() / spectral.abs() + DISCRETISATION_ALLOWANCE;
            let allowance = DISCRETISATION_ALLOWANCE * spectral.abs();
            let worst_seed_sd = xs
                .iter()
                .map(|x| ((x - spectral).abs() - allowance).max(0.0) / sd.max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max);
            out.push(SpectralDiff {
                group: group.name.clone(),
                metric,
                seeds: n,
                time_mean: mean,
                time_se,
                spectral,
                predicted_sd: sd,
                rel_diff,
                bound,
                worst_seed_sd,
                pass: rel_diff.abs() <= bound && worst_seed_sd <= Z_SEED,
            });
        }
    }
    Ok(out)
}

/// The printed table of a spectral comparison (a chosen subset of metrics, or all).
pub fn spectral_table(diffs: &[SpectralDiff], metrics: Option<&[&str]>) -> String {
    let rows: Vec<Vec<String>> = diffs
        .iter()
        .filter(|d| metrics.is_none_or(|m| m.contains(&d.metric.as_str())))
        .map(|d| {
            vec![
                d.group.clone(),
                d.metric.clone(),
                d.seeds.to_string(),
                number(d.time_mean, 5),
                number(d.time_se, 3),
                number(d.spectral, 5),
                number(d.predicted_sd, 3),
                format!("{:+.4}", d.rel_diff),
                format!("{:.4}", d.bound),
                format!("{:.2}", d.worst_seed_sd),
                if d.pass { "ok" } else { "FAIL" }.to_string(),
            ]
        })
        .collect();
    let header =
        ["group", "metric", "seeds", "time mean", "time SE", "spectral", "pred. SD", "rel diff", "bound", "seed z", ""];
    table(&header, &rows, 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::cpu::run_cpu;
    use crate::scenario::Scenarios;

    /// Four short rides (two classes, two speeds) on the CPU reference.
    fn results() -> Vec<ScenarioResult> {
        let text = "[sweep]\nclasses = [\"A\", \"C\"]\nspeeds_kmh = [50, 90]\ndurations_s = [3]\nseeds = [1]\n\
                    [solver]\nsettle_s = 1\n[output]\ncheckpoint_s = 1\npsd_resolution_hz = 1.0\n";
        let plan = Plan::new(Scenarios::parse(text, "pairs", std::path::Path::new(".")).unwrap(), None, None).unwrap();
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
        run_cpu(&plan, &scenarios, &Progress::hidden()).unwrap()
    }

    #[test]
    fn a_truncated_candidate_is_an_error_naming_the_missing_scenario() {
        let reference = results();
        let err = pair_by_id(&reference, &reference[..3]).unwrap_err();
        assert_eq!(err.exit_code(), 2);
        assert!(err.message.contains("lacks 1 of 4 scenarios: 3"), "{err}");
    }

    /// Results attributed to the wrong scenarios (ids permuted, values in place) must fail
    /// the comparison: pairing by position would compare each row with itself and pass.
    #[test]
    fn a_candidate_with_permuted_ids_fails_the_comparison() {
        let reference = results();
        let mut candidate = reference.clone();
        let ids: Vec<u32> = candidate.iter().rev().map(|r| r.scenario.id).collect();
        for (r, id) in candidate.iter_mut().zip(ids) {
            r.scenario.id = id;
        }
        let pairs = pair_by_id(&reference, &candidate).unwrap();
        assert_eq!(pairs.len(), 4);
        let diffs = compare_backends(&pairs, 1.0).unwrap();
        assert!(diffs.iter().any(|d| d.metric == "ovtv_m_s2" && !d.pass), "{diffs:?}");
    }

    /// The same results in another order are paired by id: everything compares equal.
    #[test]
    fn a_reordered_candidate_is_paired_by_id_and_compares_equal() {
        let reference = results();
        let candidate: Vec<ScenarioResult> = reference.iter().rev().cloned().collect();
        let pairs = pair_by_id(&reference, &candidate).unwrap();
        assert!(pairs.iter().all(|(a, b)| a.scenario.id == b.scenario.id));
        let diffs = compare_backends(&pairs, 1.0).unwrap();
        assert!(!diffs.is_empty());
        assert!(diffs.iter().all(|d| d.max_rel_diff == 0.0 && d.pass), "{diffs:?}");
    }

    #[test]
    fn duplicated_extra_and_empty_comparisons_are_errors() {
        let reference = results();
        let mut duplicated = reference.clone();
        duplicated[3] = reference[0].clone();
        assert!(pair_by_id(&reference, &duplicated).unwrap_err().message.contains("scenario 0 twice"));
        let mut extra = reference.clone();
        let mut stray = reference[0].clone();
        stray.scenario.id = 99;
        extra.push(stray);
        assert!(pair_by_id(&reference, &extra).unwrap_err().message.contains("reference lacks: 99"));
        assert!(pair_by_id(&[], &[]).unwrap_err().message.contains("nothing to compare"));
    }
}
