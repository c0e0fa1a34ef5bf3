//! The GPU time integration: a plan's scenarios packed into batches that fit the adapter's
//! bindings (each distinct design point once per batch, each distinct road as a ring that
//! `ring` fills chunk by chunk), each batch integrated and accumulated on the device by
//! `solve::gpu` under the shared driver, its rides' totals read back once.

use std::collections::HashSet;
use std::ops::Range;
use std::time::Instant;

use super::ring::RoadRings;
use super::{Backend, Evaluator, Method};
use crate::error::{Error, Result};
use crate::per_seat_kind;
use crate::progress::Progress;
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::accumulate::RideTotals;
use crate::solve::driver::{drive, Integrator};
use crate::solve::gpu::{spectrum_tables, GpuContext, GpuIntegrator, GpuTimings, RoadBuffer};
use crate::solve::layout::*;
use crate::solve::models::KindModels;
use crate::solve::plan::Plan;

/// The GPU time integration as a sweep evaluator.
pub struct GpuEvaluator {
    pub(crate) ctx: GpuContext,
    /// Time spent in setup, uploads, dispatches and read-backs, summed over the sweep.
    pub timings: GpuTimings,
    /// Host time spent folding chunk results into the rides (s).
    pub(crate) host_s: f64,
    /// Most scenarios one batch holds (the bindings' limit applies too); tests lower it to
    /// show that results do not depend on how a sweep is cut into batches.
    pub max_batch: usize,
    /// Batches integrated so far.
    pub batches: usize,
}

impl GpuEvaluator {
    /// Open the best adapter; a software one only with `allow_software` (`--backend gpu`
    /// accepts lavapipe and says so; `auto` wants hardware).
    pub fn new(allow_software: bool) -> Result<Self> {
        let ctx = GpuContext::new(allow_software)?;
        if ctx.is_software() {
            eprintln!("ridesweep: GPU backend on a software adapter: {}", ctx.describe());
        }
        Ok(GpuEvaluator { ctx, timings: GpuTimings::default(), host_s: 0.0, max_batch: usize::MAX, batches: 0 })
    }
}

impl Evaluator for GpuEvaluator {
    fn backend(&self) -> Backend {
        Backend::Gpu
    }
    fn method(&self) -> Method {
        Method::Time
    }
    fn adapter(&self) -> Option<String> {
        Some(self.ctx.describe())
    }

    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        self.accepts(plan)?;
        Ok(per_seat_kind!(plan, scenarios, |models, group| self.evaluate_of(plan, models, &group, progress)))
    }
}

impl GpuEvaluator {
    /// [`Evaluator::evaluate`] on the plan's `models` of `D` DOFs.
    fn evaluate_of<const D: usize>(
        &mut self,
        plan: &Plan,
        plan_models: &KindModels<D>,
        scenarios: &[&Scenario],
        progress: &Progress,
    ) -> Result<Vec<ScenarioResult>> {
        let filters = plan.filters.cast::<f32>();
        let capacity = plan.slow_capacity();
        let limit = self.ctx.max_binding_bytes();
        let tables = spectrum_tables(&plan.welch);
        let finish = plan.finish();
        // Design point by design point (stable): a workgroup's invocations then read one model.
        let mut order: Vec<usize> = (0..scenarios.len()).collect();
        order.sort_by_key(|&i| scenarios[i].design_point);
        let ordered: Vec<&Scenario> = order.iter().map(|&i| scenarios[i]).collect();
        let mut results = Vec::with_capacity(scenarios.len());
        // Every road's ring as long as the widest span of all its rides needs: a bound for
        // any batch of them.
        let keys: Vec<usize> = ordered.iter().map(|s| plan.road_of[s.id as usize]).collect();
        let (params, motions): (Vec<_>, Vec<_>) = ordered.iter().map(|s| plan.ride_motion(s)).unzip();
        let bound = RoadRings::new(plan, &keys, &params, &motions, plan.chunk_steps);
        let ring_bytes = |key: usize| bound.len_of(key) * std::mem::size_of::<[f32; 4]>() as u64;
        for range in batches::<D>(plan, &ordered, ring_bytes, limit, self.max_batch)? {
            self.batches += 1;
            let (batch, keys, motions) = (&ordered[range.clone()], &keys[range.clone()], &motions[range.clone()]);
            plan.roads.prepare(keys);
            let mut points: Vec<usize> = Vec::new();
            let mut host = Vec::with_capacity(batch.len());
            let mut states = Vec::with_capacity(batch.len());
            for ((s, scn), motion) in batch.iter().zip(&params[range]).zip(motions) {
                let model = match points.iter().position(|&p| p == s.design_point) {
                    Some(i) => i,
                    None => {
                        points.push(s.design_point);
                        points.len() - 1
                    }
                };
                states.push(plan.ride_start::<D>(s, scn, motion).cast::<f32>());
                host.push(ScenarioParams { model: model as u32, ..*scn });
            }
            let rings = RoadRings::new(plan, keys, &host, motions, plan.chunk_steps);
            rings.place(&mut host);
            let models: Vec<ModelCoeffs<f32, D>> = points.iter().map(|&p| plan_models.of(p).cast()).collect();
            let device_params: Vec<ScenarioParams<f32>> = host.iter().map(|p| p.cast()).collect();
            let info = plan.accumulate_info(batch.len());
            let gpu = GpuIntegrator::new(
                &self.ctx,
                &filters,
                &models,
                &device_params,
                RoadBuffer::Rings(rings.samples()),
                &states,
                info,
                &plan.psd_bins,
                &tables,
            )?;
            let mut integrator = RingFed { gpu, rings, plan };
            let started = Instant::now();
            let totals =
                drive(&mut integrator, &host, motions, plan.chunk_steps, capacity, &mut |n| progress.advance(n))?;
            let t = integrator.gpu.timings;
            let total = started.elapsed().as_secs_f64();
            let finished = Instant::now();
            results.extend(batch.iter().zip(totals).map(|(s, ride)| ScenarioResult {
                scenario: (*s).clone(),
                metrics: finish.metrics(ride, &plan.organs, plan.models.static_load(s.design_point)),
                sensitivity: Vec::new(),
            }));
            self.host_s += total - t.kernel_s - t.transfer_s + finished.elapsed().as_secs_f64();
            self.timings.kernel_s += t.kernel_s;
            self.timings.transfer_s += t.transfer_s;
            self.timings.setup_s += t.setup_s;
            self.timings.readback_bytes += t.readback_bytes;
            self.timings.road_upload_bytes += t.road_upload_bytes;
            self.timings.chunk_submissions += t.chunk_submissions;
            self.timings.wait_cpu_s += t.wait_cpu_s;
        }
        // Back in the order of `scenarios`.
        let mut placed: Vec<(usize, ScenarioResult)> = order.into_iter().zip(results).collect();
        placed.sort_by_key(|&(i, _)| i);
        Ok(placed.into_iter().map(|(_, r)| r).collect())
    }
}

/// The GPU integrator with its road rings filled before each chunk.
struct RingFed<'p, 'g> {
    gpu: GpuIntegrator<'g>,
    rings: RoadRings,
    plan: &'p Plan,
}

impl Integrator<f32> for RingFed<'_, '_> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<f32>]) -> Result<()> {
        let gpu = &mut self.gpu;
        self.rings.advance(self.plan, chunk.steps, cursors, |at, samples| gpu.write_road(at, samples))?;
        self.gpu.advance(chunk, cursors)
    }

    fn totals(&mut self) -> Result<Vec<RideTotals>> {
        self.gpu.totals()
    }
}

/// Split scenarios into runs (batches) of at most `max_batch` whose road rings (`road_bytes` of
/// each distinct road) and per-scenario buffers (slow samples, states, rings, PSD sums,
/// checkpoints) fit one binding each.
fn batches<const D: usize>(
    plan: &Plan,
    scenarios: &[&Scenario],
    road_bytes: impl Fn(usize) -> u64,
    limit: u64,
    max_batch: usize,
) -> Result<Vec<Range<usize>>> {
    let info = plan.accumulate_info(1);
    let per_scenario = [
        info.slow_capacity as usize * N_SEG * 4,
        std::mem::size_of::<ScenarioState<f32, D>>(),
        info.ring_per_scenario() * 4,
        2 * info.bins_per_scenario() * 4,
        info.ckpts_per_scenario() * 8,
    ]
    .into_iter()
    .max()
    .expect("five buffers") as u64;
    let max_per_batch = ((limit / per_scenario).max(1) as usize).min(max_batch.max(1));
    let mut out: Vec<Range<usize>> = Vec::new();
    let mut keys_in_batch: HashSet<usize> = HashSet::new();
    let mut bytes = 0u64;
    for (i, &s) in scenarios.iter().enumerate() {
        let key = plan.road_of[s.id as usize];
        if road_bytes(key) > limit {
            return Err(Error::input(format!(
                "scenario {}: its road ring needs {} MiB (what its road's rides at different speeds can drift \
                 apart), more than the GPU's {} MiB per binding; shorten the rides or split the speeds into sweeps \
                 of their own",
                s.id,
                road_bytes(key) >> 20,
                limit >> 20
            )));
        }
        let new_key = !keys_in_batch.contains(&key);
        let extra = if new_key { road_bytes(key) } else { 0 };
        let full = out.last().is_none_or(|b| b.len() >= max_per_batch) || bytes + extra > limit;
        if full {
            out.push(i..i);
            keys_in_batch.clear();
            bytes = 0;
        }
        if keys_in_batch.insert(key) {
            bytes += road_bytes(key);
        }
        out.last_mut().expect("a batch").end = i + 1;
    }
    Ok(out)
}
