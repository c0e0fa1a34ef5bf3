//! The CPU time integration through the shader's CPU twin (`solve::cpu`) and the chunk driver
//! the GPU path shares. The reference path bundles four rides per task into f64 SIMD lanes
//! (`solve::lanes`, the same bits as one ride alone) on all cores; the f32 path bundles eight,
//! in the GPU's arithmetic (the same bits as the f32 twin of one ride); the scalar path, one
//! ride per task, runs at either precision.

use rayon::prelude::*;

use super::{Backend, Evaluator, Method};
use crate::dsp::real::Real;
use crate::error::{Error, Result};
use crate::per_seat_kind;
use crate::progress::Progress;
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::accumulate::{RideStore, RideTotals};
use crate::solve::driver::{drive, CpuIntegrator};
use crate::solve::lanes::{LaneIntegrator, LaneRide};
use crate::solve::layout::ScenarioParams;
use crate::solve::models::KindModels;
use crate::solve::plan::Plan;

/// The CPU paths: the f64 reference, or the GPU's f32 arithmetic in twice the lanes.
pub(crate) enum CpuEvaluator {
    Reference,
    F32,
}

impl Evaluator for CpuEvaluator {
    fn backend(&self) -> Backend {
        match self {
            CpuEvaluator::Reference => Backend::Cpu,
            CpuEvaluator::F32 => Backend::CpuF32,
        }
    }
    fn method(&self) -> Method {
        Method::Time
    }
    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        self.accepts(plan)?;
        match self {
            CpuEvaluator::Reference => run_cpu(plan, scenarios, progress),
            CpuEvaluator::F32 => run_cpu_f32(plan, scenarios, progress),
        }
    }
}

fn result(s: &Scenario, ride: RideTotals, plan: &Plan) -> ScenarioResult {
    ScenarioResult {
        scenario: s.clone(),
        metrics: plan.finish().metrics(ride, &plan.organs, plan.models.static_load(s.design_point)),
        sensitivity: Vec::new(),
    }
}

/// Bundles of up to `lanes` scenarios (indices into `scenarios`) that can share lanes: the
/// same number of steps and the same K/C pattern; one design point together (its lanes then
/// share one copy of the coefficients), then neighbours on one road and speed.
fn bundles<const D: usize>(
    plan: &Plan,
    models: &KindModels<D>,
    scenarios: &[&Scenario],
    lanes: usize,
) -> Vec<Vec<usize>> {
    let mut patterns: Vec<Vec<u32>> = Vec::new();
    let pattern_of: Vec<usize> = scenarios
        .iter()
        .map(|s| {
            let cols: Vec<u32> = models.of(s.design_point).kc.as_flattened().iter().map(|e| e.col).collect();
            patterns.iter().position(|p| *p == cols).unwrap_or_else(|| {
                patterns.push(cols);
                patterns.len() - 1
            })
        })
        .collect();
    // What lanes must share (steps, K/C pattern), then what lets them share coefficients,
    // then what keeps neighbours on one road.
    let lanes_key = |i: usize| (plan.total_steps(scenarios[i]), pattern_of[i]);
    let mut order: Vec<usize> = (0..scenarios.len()).collect();
    order.sort_by(|&a, &b| {
        let road = |i: usize| plan.road_of[scenarios[i].id as usize];
        (lanes_key(a), scenarios[a].design_point, road(a))
            .cmp(&(lanes_key(b), scenarios[b].design_point, road(b)))
            .then(scenarios[a].speed_kmh.total_cmp(&scenarios[b].speed_kmh))
            .then(a.cmp(&b))
    });
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match out.last_mut() {
            Some(last) if last.len() < lanes && lanes_key(last[0]) == lanes_key(i) => last.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

/// Evaluate `scenarios` on the CPU reference path: f64, four rides per task in SIMD lanes,
/// tasks in parallel. Results come back in the order given.
pub fn run_cpu(plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
    run_lanes::<f64, 4>(plan, scenarios, progress)
}

/// Evaluate `scenarios` in the GPU's f32 arithmetic, eight rides per task in SIMD lanes (one
/// register, as four f64), tasks in parallel: the step at about 1.8× the reference's rate
/// (whole jobs 1.2–1.6×, their roads and spectra unchanged), within the GPU's tolerances of
/// it. Results come back in the order given.
pub(crate) fn run_cpu_f32(plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
    run_lanes::<f32, 8>(plan, scenarios, progress)
}

/// Evaluate `scenarios` at precision `T`, `N` rides per task in SIMD lanes, tasks in
/// parallel. Results come back in the order given.
fn run_lanes<T: Real, const N: usize>(
    plan: &Plan,
    scenarios: &[&Scenario],
    progress: &Progress,
) -> Result<Vec<ScenarioResult>> {
    Ok(per_seat_kind!(plan, scenarios, |models, group| run_lanes_of::<T, N, _>(plan, models, &group, progress)))
}

/// [`run_lanes`] on the plan's `models` of `D` DOFs.
fn run_lanes_of<T: Real, const N: usize, const D: usize>(
    plan: &Plan,
    models: &KindModels<D>,
    scenarios: &[&Scenario],
    progress: &Progress,
) -> Result<Vec<ScenarioResult>> {
    let capacity = plan.slow_capacity();
    let keys: Vec<usize> = scenarios.iter().map(|s| plan.road_of[s.id as usize]).collect();
    plan.roads.prepare(&keys);
    // The longest bundles first, and among equal ones the fastest (they read the most road, so
    // they make most of its blocks): each worker takes the next bundle when it is free.
    let mut bundles = bundles(plan, models, scenarios, N);
    let cost = |b: &Vec<usize>| {
        let s = scenarios[b[0]];
        (plan.total_steps(s), b.iter().map(|&i| scenarios[i].speed_kmh).fold(0.0, f64::max))
    };
    bundles.sort_by(|a, b| cost(b).partial_cmp(&cost(a)).unwrap_or(std::cmp::Ordering::Equal));
    let done: Vec<Vec<(usize, ScenarioResult)>> = rayon::in_place_scope(|scope| {
        bundles
            .iter()
            .par_bridge()
            .map(|bundle| {
                let rides: Vec<_> = bundle
                    .iter()
                    .map(|&i| {
                        let s = scenarios[i];
                        let (params, motion, initial) = plan.ride_setup(s);
                        let (model, road) = (models.of(s.design_point), plan.road_of[s.id as usize]);
                        (LaneRide { model, params, road, initial }, motion)
                    })
                    .collect();
                let (rides, motions): (Vec<_>, Vec<_>) = rides.into_iter().unzip();
                let host: Vec<_> = rides.iter().map(|r| r.params).collect();
                let store = RideStore::new(plan.accumulate_info(bundle.len()), plan.psd_bins, &plan.welch);
                let mut integrator =
                    LaneIntegrator::<T, N, D>::new(&plan.filters, &rides, &plan.roads, Some(scope), store)
                        .ok_or_else(|| Error::failed("a lane bundle mixed timings or K/C patterns"))?;
                let totals =
                    drive(&mut integrator, &host, &motions, plan.chunk_steps, capacity, &mut |n| progress.advance(n))?;
                Ok(bundle.iter().zip(totals).map(|(&i, ride)| (i, result(scenarios[i], ride, plan))).collect())
            })
            .collect::<Result<_>>()
    })?;
    let mut out: Vec<Option<ScenarioResult>> = (0..scenarios.len()).map(|_| None).collect();
    for (i, r) in done.into_iter().flatten() {
        out[i] = Some(r);
    }
    Ok(out.into_iter().map(|r| r.expect("every scenario is in one bundle")).collect())
}

/// Evaluate `scenarios` one ride per task at precision `R`, in parallel. Results come back
/// in the order given.
pub(crate) fn run_cpu_scalar<R: Real>(
    plan: &Plan,
    scenarios: &[&Scenario],
    progress: &Progress,
) -> Result<Vec<ScenarioResult>> {
    Ok(per_seat_kind!(plan, scenarios, |models, group| run_cpu_scalar_of::<R, _>(plan, models, &group, progress)))
}

/// [`run_cpu_scalar`] on the plan's `models` of `D` DOFs.
fn run_cpu_scalar_of<R: Real, const D: usize>(
    plan: &Plan,
    models: &KindModels<D>,
    scenarios: &[&Scenario],
    progress: &Progress,
) -> Result<Vec<ScenarioResult>> {
    let keys: Vec<usize> = scenarios.iter().map(|s| plan.road_of[s.id as usize]).collect();
    let roads = plan.roads.get(&keys);
    let filters = plan.filters.cast::<R>();
    // Each distinct road once at the solver's precision.
    let mut distinct: Vec<(usize, Vec<[R; 4]>)> = Vec::new();
    for (key, road) in keys.iter().zip(&roads) {
        if !distinct.iter().any(|(k, _)| k == key) {
            distinct.push((*key, road.samples.iter().map(|w| w.map(R::from_f64)).collect()));
        }
    }
    scenarios
        .par_iter()
        .zip(keys.par_iter())
        .map(|(s, key)| {
            let (scn, motion, state) = plan.ride_setup::<D>(s);
            // The integrator holds the one ride's model.
            let (model, scn) = (vec![models.of(s.design_point).cast::<R>()], ScenarioParams { model: 0, ..scn });
            let capacity = plan.slow_capacity();
            let samples = &distinct.iter().find(|(k, _)| k == key).expect("converted above").1;
            let store = RideStore::new(plan.accumulate_info(1), plan.psd_bins, &plan.welch);
            let mut integrator =
                CpuIntegrator::new(&filters, &model, vec![scn.cast()], samples, vec![state.cast()], store);
            let ride =
                drive(&mut integrator, &[scn], &[motion], plan.chunk_steps, capacity, &mut |n| progress.advance(n))?;
            Ok(result(s, ride.into_iter().next().expect("one ride"), plan))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scenario::Scenarios;

    /// Every metric of every ride of `text` (paths relative to `base`) on `N` lanes at
    /// precision `T` must be the scalar twin's at `T`, bit for bit, with bundles of one to `N`
    /// lanes; with `mixed`, some bundles hold one design point (shared coefficients) and some
    /// several (each lane its own).
    fn assert_lanes_give_the_scalar_bits<T: Real, const N: usize>(text: &str, base: &Path, mixed: bool) {
        let plan = Plan::new(Scenarios::parse(text, "lanes", base).unwrap(), None, None).unwrap();
        let scenarios: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        let bundled = match plan.models.seated.all() {
            Some(_) => bundles(&plan, &plan.models.seated, &scenarios, N),
            None => bundles(&plan, &plan.models.rigid, &scenarios, N),
        };
        let sizes: Vec<usize> = bundled.iter().map(Vec::len).collect();
        assert!(sizes.contains(&N) && sizes.iter().any(|&n| n < N), "bundle sizes {sizes:?}");
        let one_design_point =
            |b: &Vec<usize>| b.iter().all(|&i| scenarios[i].design_point == scenarios[b[0]].design_point);
        let full_shared = bundled.iter().filter(|b| b.len() == N && one_design_point(b)).count();
        let per_lane = bundled.iter().filter(|b| !one_design_point(b)).count();
        assert!(full_shared > 0 && (per_lane > 0) == mixed, "{full_shared} full one-point bundles, {per_lane} mixed");
        let lanes = run_lanes::<T, N>(&plan, &scenarios, &Progress::hidden()).unwrap();
        let scalar = run_cpu_scalar::<T>(&plan, &scenarios, &Progress::hidden()).unwrap();
        for (a, b) in lanes.iter().zip(&scalar) {
            assert_eq!(a.scenario, b.scenario);
            let (x, y) = (a.metrics.named_values(), b.metrics.named_values());
            assert_eq!(x.len(), y.len());
            for ((name, u), (_, v)) in x.iter().zip(&y) {
                assert!(u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()), "{name}: lanes {u}, scalar {v}");
            }
            assert_eq!(format!("{:?}", a.metrics), format!("{:?}", b.metrics));
        }
    }

    /// Rides of two lengths, `speeds`, two classes and three design points.
    fn design_sweep(speeds: &str) -> String {
        format!(
            "[sweep]\nclasses = [\"B\", \"D\"]\nspeeds_kmh = [{speeds}]\ndurations_s = [6, 9]\nseeds = [1]\n\
             design = \"lhs\"\nsamples = 3\ndesign_seed = 3\n\
             [factors]\n\"vehicle.suspension_damping_front\" = [1000, 1800]\n\
             [solver]\nsettle_s = 0.5\n[output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n"
        )
    }

    /// Speed profiles beside a constant speed, on `seeds`: lanes on their knot legs while
    /// others are not (the urban cycle changes acceleration at 5 and 15 s).
    fn profile_sweep(seeds: &str) -> String {
        format!(
            "[sweep]\nclasses = [\"B\"]\nspeeds_kmh = [40]\n\
             profiles = [\"profiles/urban.toml\", \"profiles/motorway_braking.toml\"]\n\
             durations_s = [6, 17]\nseeds = [{seeds}]\n[solver]\nsettle_s = 0.5\n\
             [output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n"
        )
    }

    /// Shocks on a flat road with point contact: 150 mm humps every 40 m (the wheels fly and
    /// the suspensions reach their stops) at nine speeds, on three design points with
    /// asymmetric dampers, beside the linear model.
    fn shock_sweep() -> String {
        let sweep =
            "speeds_kmh = [20, 25, 30, 35, 40, 45, 50, 55, 60]\ndurations_s = [6, 9]\ndesign = \"lhs\"\nsamples = 3\ndesign_seed = 5\n";
        format!(
            "[[sweep]]\n{sweep}[[sweep]]\n{sweep}tyre_contact = \"linear\"\nbump_stops = false\n\
             [road]\nflat = true\nevents = [{{ kind = \"bump\", height_m = 0.15, length_m = 3.7, every_m = 40 }}]\n\
             [factors]\n\"vehicle.damper_asymmetry_front\" = [0, 0.6]\n\"vehicle.damper_asymmetry_rear\" = [0, 0.6]\n\
             [solver]\nsettle_s = 0.5\ncontact = \"point\"\n[output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n"
        )
    }

    /// The shock sweep's rides fly and reach their stops (what the lanes are checked on).
    #[test]
    fn lanes_give_the_scalar_bits_where_wheels_fly_and_stops_engage() {
        let text = shock_sweep();
        let plan = Plan::new(Scenarios::parse(&text, "shocks", Path::new(".")).unwrap(), None, None).unwrap();
        let scenarios: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        let results = run_cpu_scalar::<f64>(&plan, &scenarios, &Progress::hidden()).unwrap();
        let worst = |f: fn(&crate::metrics::holding::RoadHolding) -> Option<[f64; 2]>| {
            results.iter().filter_map(|r| r.metrics.holding.as_ref().and_then(f)).flatten().fold(0.0, f64::max)
        };
        assert!(worst(|h| h.lift_off_fraction) > 0.01, "the wheels fly");
        assert!(worst(|h| h.bump_stop_fraction) > 0.01, "the stops engage");
        assert_lanes_give_the_scalar_bits::<f64, 4>(&text, Path::new("."), true);
        assert_lanes_give_the_scalar_bits::<f32, 8>(&text, Path::new("."), true);
    }

    /// A suspension seat (the shipped study's parameters) on three designs of its damping and
    /// stroke, at speeds where its frame strikes its end stops.
    fn seat_sweep() -> String {
        "params = \"seat_params.toml\"\n[sweep]\nclasses = [\"D\", \"E\"]\nspeeds_kmh = [60, 90, 120]\n\
         durations_s = [6, 9]\nseeds = [1, 2, 3]\ndesign = \"lhs\"\nsamples = 3\ndesign_seed = 7\n\
         [factors]\n\"seat.suspension.damping\" = [200, 900]\n\"seat.suspension.stroke\" = [0.04, 0.1]\n\
         [solver]\nsettle_s = 0.5\n[output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n"
            .to_string()
    }

    /// The 19-DOF solver in lanes, its seat in its end stops and its friction engaged.
    #[test]
    fn lanes_give_the_scalar_bits_on_a_suspension_seat_in_its_stops() {
        let text = seat_sweep();
        let plan = Plan::new(Scenarios::parse(&text, "seat", &scenario_dir()).unwrap(), None, None).unwrap();
        assert!(plan.models.seated.all().is_some(), "the seat's own DOF count");
        let scenarios: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        let results = run_cpu_scalar::<f64>(&plan, &scenarios, &Progress::hidden()).unwrap();
        let stopped = results.iter().filter_map(|r| r.metrics.seat.and_then(|s| s.seat_end_stop_fraction));
        assert!(stopped.fold(0.0, f64::max) > 0.01, "the seat strikes its end stops");
        assert_lanes_give_the_scalar_bits::<f64, 4>(&text, &scenario_dir(), true);
        assert_lanes_give_the_scalar_bits::<f32, 8>(&text, &scenario_dir(), true);
    }

    /// A study of both seat kinds runs each kind's rides in the solver of its DOF count: every
    /// ride's metrics are those of the same ride in a study of its kind alone, to the bit, in
    /// lanes and scalar, whatever order the rides come in.
    #[test]
    fn a_study_of_both_seat_kinds_gives_each_ride_its_own_kinds_results() {
        let rides = "classes = [\"D\"]\nspeeds_kmh = [60, 90]\ndurations_s = [6]\nseeds = [1, 2]\n";
        let design =
            "design = \"lhs\"\nsamples = 3\ndesign_seed = 7\n[factors]\n\"seat.suspension.damping\" = [200, 900]\n";
        let rest = "[solver]\nsettle_s = 0.5\n[output]\ncheckpoint_s = 3\npsd_resolution_hz = 0.5\n";
        let params = "params = \"seat_params.toml\"\n";
        let both = format!("{params}[[sweep]]\nseat = \"rigid\"\n{rides}[[sweep]]\n{rides}{design}{rest}");
        let alone = [format!("[sweep]\n{rides}{rest}"), format!("{params}[sweep]\n{rides}{design}{rest}")];
        let plan_of =
            |text: &str| Plan::new(Scenarios::parse(text, "seats", &scenario_dir()).unwrap(), None, None).unwrap();
        let plan = plan_of(&both);
        assert!(plan.models.rigid.all().is_none() && plan.models.seated.all().is_none(), "both kinds");
        let mut backwards: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        backwards.reverse();
        let mut expected = Vec::new();
        for text in &alone {
            let plan = plan_of(text);
            let scenarios: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
            expected.extend(run_cpu(&plan, &scenarios, &Progress::hidden()).unwrap());
        }
        assert_eq!(expected.len(), backwards.len());
        for mut results in [
            run_cpu(&plan, &backwards, &Progress::hidden()).unwrap(),
            run_cpu_scalar::<f64>(&plan, &backwards, &Progress::hidden()).unwrap(),
        ] {
            results.reverse();
            for (a, b) in results.iter().zip(&expected) {
                assert_eq!(a.scenario.ride_text(), b.scenario.ride_text());
                assert_eq!(format!("{:?}", a.metrics), format!("{:?}", b.metrics), "{}", a.scenario.key());
            }
        }
    }

    fn scenario_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }

    /// Bundles of one to four lanes with different coefficients, roads and speeds.
    #[test]
    fn lanes_give_the_scalar_bits() {
        assert_lanes_give_the_scalar_bits::<f64, 4>(&design_sweep("40, 90, 130"), Path::new("."), true);
    }

    #[test]
    fn lanes_give_the_scalar_bits_on_speed_profiles() {
        assert_lanes_give_the_scalar_bits::<f64, 4>(&profile_sweep("1, 2"), &scenario_dir(), false);
    }

    /// Eight f32 lanes give the f32 twin's bits (the GPU's arithmetic) on the same sweeps.
    #[test]
    fn f32_lanes_give_the_scalar_f32_bits() {
        assert_lanes_give_the_scalar_bits::<f32, 8>(&design_sweep("40, 60, 90, 110, 130"), Path::new("."), true);
    }

    #[test]
    fn f32_lanes_give_the_scalar_f32_bits_on_speed_profiles() {
        assert_lanes_give_the_scalar_bits::<f32, 8>(&profile_sweep("1, 2, 3, 4"), &scenario_dir(), false);
    }
}
