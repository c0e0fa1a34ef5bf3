//! The CPU time integration: one ride per task on all cores, through the shader's CPU twin
//! (`solve::cpu`) and the chunk driver the GPU path shares. In f64 it is the reference; in
//! f32 it repeats the GPU's arithmetic.

use rayon::prelude::*;

use super::Evaluator;
use crate::dsp::real::Real;
use crate::error::Result;
use crate::progress::Progress;
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::driver::{drive, CpuIntegrator};
use crate::solve::layout::ModelCoeffs;
use crate::solve::plan::Plan;

/// The CPU reference path (f64).
pub struct CpuEvaluator;

impl Evaluator for CpuEvaluator {
    fn backend(&self) -> &str {
        "cpu"
    }
    fn method(&self) -> &str {
        "time"
    }
    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        run_cpu::<f64>(plan, scenarios, progress)
    }
}

/// Evaluate `scenarios` on the CPU path at precision `R`, one ride per task, in parallel.
/// Results come back in the order given.
pub fn run_cpu<R: Real>(plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
    let keys: Vec<usize> = scenarios.iter().map(|s| plan.road_of[s.id as usize]).collect();
    let roads = plan.roads.get(&keys);
    let filters = plan.filters.cast::<R>();
    let models: Vec<ModelCoeffs<R>> = plan.models.iter().map(|m| m.cast()).collect();
    // Each distinct road once at the solver's precision.
    let mut distinct: Vec<(usize, Vec<[R; 4]>)> = Vec::new();
    for (key, road) in keys.iter().zip(&roads) {
        if !distinct.iter().any(|(k, _)| k == key) {
            distinct.push((*key, road.samples.iter().map(|w| w.map(R::from_f64)).collect()));
        }
    }
    scenarios
        .par_iter()
        .zip(keys.par_iter().zip(roads.par_iter()))
        .map(|(s, (key, road))| {
            let (scn, state) = plan.ride_setup(s, road);
            let capacity = plan.slow_capacity();
            let samples = &distinct.iter().find(|(k, _)| k == key).expect("converted above").1;
            let mut integrator =
                CpuIntegrator::new(&filters, &models, vec![scn.cast()], samples, vec![state.cast()], capacity);
            let mut ride = [plan.accumulator()];
            drive(&mut integrator, &[scn], plan.chunk_steps, capacity, &mut ride, &mut |n| progress.advance(n))?;
            let [ride] = ride;
            Ok(ScenarioResult { scenario: (*s).clone(), metrics: ride.finish(&plan.organs), sensitivity: Vec::new() })
        })
        .collect()
}
