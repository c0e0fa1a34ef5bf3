//! The CPU reference made lane-wide: four scenarios integrated together in the SIMD lanes of
//! [`F64x4`], through the very stages of `solve::cpu` (the shader's twin), instantiated over
//! the lane type. Each lane is the scalar f64 operation sequence of its scenario, so a
//! scenario gives the same bits in a lane as alone (`tests::lanes_give_the_scalar_bits`).
//!
//! The lanes of a bundle share their timing (settling, measured and checkpoint steps: the
//! loop and its branches are common) and the sparsity pattern of K and C; each has its own
//! road, speed and class, and its own coefficients unless every lane is the same design
//! point (then one scalar copy is broadcast, as the filters always are). A bundle with fewer
//! than four scenarios repeats its first one in the spare lanes and discards them. Roads are
//! read through per-chunk windows of their streamed blocks, so a ride's memory does not grow
//! with its length.

use super::accumulate::{RideStore, RideTotals};
use super::cpu::{integrate_scenario, WheelInputs};
use super::driver::Integrator;
use super::layout::*;
use crate::dsp::lanes::{F64x4, LANES};
use crate::dsp::real::Arith;
use crate::error::Result;
use crate::road::cache::RoadSet;

/// Four scenarios' wheel inputs, each lane reading its own stretch of one window at its own
/// speed: [`road_input`](super::cpu::road_input)'s arithmetic lane by lane, in vector
/// registers, without its modulo (a window holds every sample a chunk reads).
struct LaneRoads<'a> {
    window: &'a [[f64; N_WHEEL]],
    /// Where each lane's legs start in `window`: its rear axle at the leg's first step.
    start: [[usize; LANES]; 2],
    front_offset_index: [usize; LANES],
    /// Each lane's cursor, and their start legs across the lanes.
    cursors: [Cursor<f64>; LANES],
    start_legs: LaneLeg,
    /// The first step any lane is on its knot leg.
    first_knot: u32,
    front_offset_frac: F64x4,
    road_scale: F64x4,
}

/// One [`Leg`] of each lane.
#[derive(Clone, Copy)]
struct LaneLeg {
    rear_frac: F64x4,
    step_samples: F64x4,
    step_growth: F64x4,
    slope_scale: F64x4,
    slope_growth: F64x4,
    accel_m_s2: F64x4,
}

impl LaneLeg {
    fn new(legs: [&Leg<f64>; LANES]) -> Self {
        LaneLeg {
            rear_frac: F64x4(legs.map(|g| g.rear_frac)),
            step_samples: F64x4(legs.map(|g| g.step_samples)),
            step_growth: F64x4(legs.map(|g| g.step_growth)),
            slope_scale: F64x4(legs.map(|g| g.slope_scale)),
            slope_growth: F64x4(legs.map(|g| g.slope_growth)),
            accel_m_s2: F64x4(legs.map(|g| g.accel_m_s2)),
        }
    }
}

impl LaneRoads<'_> {
    /// The leg each lane is on at step `k`, its step on that leg, and where it starts in the
    /// window.
    #[inline(always)]
    fn leg_at(&self, k: u32) -> (LaneLeg, F64x4, [usize; LANES]) {
        if k < self.first_knot {
            return (self.start_legs, F64x4::from_f64(k as f64), self.start[0]);
        }
        let on_knot: [bool; LANES] = std::array::from_fn(|l| k >= self.cursors[l].knot_step);
        let c = &self.cursors;
        let leg = LaneLeg::new(std::array::from_fn(|l| if on_knot[l] { &c[l].knot } else { &c[l].start }));
        let j = F64x4(std::array::from_fn(|l| if on_knot[l] { k - c[l].knot_step } else { k } as f64));
        (leg, j, std::array::from_fn(|l| self.start[on_knot[l] as usize][l]))
    }
}

impl WheelInputs<F64x4> for LaneRoads<'_> {
    #[inline(always)]
    fn at(&self, k: u32) -> ([F64x4; N_WHEEL], [F64x4; N_WHEEL], F64x4) {
        let (leg, j, start) = self.leg_at(k);
        let rear_pos = leg.rear_frac + j * leg.step_samples + j * j * leg.step_growth;
        let rear_whole = rear_pos.floor();
        let rear_frac = rear_pos - rear_whole;
        let slope_scale = leg.slope_scale + j * leg.slope_growth;
        let front_pos = rear_frac + self.front_offset_frac;
        let front_whole = front_pos.floor();
        let front_frac = front_pos - front_whole;
        // Per lane, the two samples about each axle; then wheel by wheel across the lanes.
        // Written out: closures and `array::from_fn` would not be inlined into the AVX version.
        let mut front = [[[0.0; N_WHEEL]; 2]; LANES];
        let mut rear = [[[0.0; N_WHEEL]; 2]; LANES];
        for l in 0..LANES {
            let r = start[l] + rear_whole.0[l] as u32 as usize;
            let f = r + self.front_offset_index[l] + front_whole.0[l] as u32 as usize;
            front[l] = [self.window[f], self.window[f + 1]];
            rear[l] = [self.window[r], self.window[r + 1]];
        }
        let mut q = [F64x4::ZERO; N_WHEEL];
        let mut qdot = [F64x4::ZERO; N_WHEEL];
        for w in 0..N_WHEEL {
            let (pairs, frac) = if w < 2 { (&front, front_frac) } else { (&rear, rear_frac) };
            let lo = F64x4([pairs[0][0][w], pairs[1][0][w], pairs[2][0][w], pairs[3][0][w]]);
            let hi = F64x4([pairs[0][1][w], pairs[1][1][w], pairs[2][1][w], pairs[3][1][w]]);
            q[w] = self.road_scale * (lo + frac * (hi - lo));
            qdot[w] = slope_scale * (hi - lo);
        }
        (q, qdot, leg.accel_m_s2)
    }
}

fn lanes_of(f: impl Fn(usize) -> f64) -> F64x4 {
    F64x4(std::array::from_fn(f))
}

/// A bundle's model: one set of scalars where every lane is the same design point (a
/// quarter of the bytes, broadcast), else each lane's own.
enum LaneModel {
    Shared(Box<ModelCoeffs<f64>>),
    PerLane(Box<ModelCoeffs<F64x4>>),
}

/// One bundle's coefficients, or `None` where the lanes' K and C patterns differ.
fn pack_models(models: &[&ModelCoeffs<f64>; LANES]) -> Option<LaneModel> {
    let first = models[0];
    if models.iter().all(|m| *m == first) {
        return Some(LaneModel::Shared(Box::new(*first)));
    }
    if models.iter().any(|m| m.kc.iter().zip(&first.kc).any(|(a, b)| a.col != b.col)) {
        return None;
    }
    let mut out: ModelCoeffs<F64x4> = bytemuck::Zeroable::zeroed();
    for (i, g) in out.gain.iter_mut().enumerate() {
        *g = lanes_of(|l| models[l].gain[i]);
    }
    for (i, e) in out.kc.iter_mut().enumerate() {
        *e = KcEntry { col: first.kc[i].col, k: lanes_of(|l| models[l].kc[i].k), c: lanes_of(|l| models[l].kc[i].c) };
    }
    out.tyre_k = std::array::from_fn(|w| lanes_of(|l| models[l].tyre_k[w]));
    out.tyre_c = std::array::from_fn(|w| lanes_of(|l| models[l].tyre_c[w]));
    out.axis_gain = std::array::from_fn(|i| lanes_of(|l| models[l].axis_gain[i]));
    out.pitch_load = lanes_of(|l| models[l].pitch_load);
    Some(LaneModel::PerLane(Box::new(out)))
}

fn pack_pairs(
    lanes: &[&ScenarioState<f64>; LANES],
    pick: impl Fn(&ScenarioState<f64>) -> &[[f64; 2]],
) -> Vec<[F64x4; 2]> {
    let len = pick(lanes[0]).len();
    (0..len).map(|i| [0, 1].map(|j| lanes_of(|l| pick(lanes[l])[i][j]))).collect()
}

/// Four scenarios' states in lanes (their step counters must agree).
fn pack_states(lanes: &[&ScenarioState<f64>; LANES]) -> ScenarioState<F64x4> {
    let mut out = ScenarioState::<F64x4>::zeroed();
    out.z = std::array::from_fn(|i| lanes_of(|l| lanes[l].z[i]));
    out.v = std::array::from_fn(|i| lanes_of(|l| lanes[l].v[i]));
    out.axis_filter.copy_from_slice(&pack_pairs(lanes, |s| &s.axis_filter));
    out.slow_filter.copy_from_slice(&pack_pairs(lanes, |s| &s.slow_filter));
    out.sickness_filter.copy_from_slice(&pack_pairs(lanes, |s| &s.sickness_filter));
    out.spine_filter.copy_from_slice(&pack_pairs(lanes, |s| &s.spine_filter));
    out.running_ms = std::array::from_fn(|i| lanes_of(|l| lanes[l].running_ms[i]));
    out.spine_peak = lanes_of(|l| lanes[l].spine_peak);
    out.step = lanes[0].step;
    out
}

/// Lane `l` of a bundle's chunk sums.
fn lane_accum(acc: &ChunkAccum<F64x4>, l: usize) -> ChunkAccum<f64> {
    let mut out = ChunkAccum::<f64>::zeroed();
    for (o, a) in out.axis.iter_mut().zip(&acc.axis) {
        o.sum_sq = a.sum_sq.lane(l);
        o.sum_q4 = a.sum_q4.lane(l);
        o.peak = a.peak.lane(l);
        o.max_running_ms = a.max_running_ms.lane(l);
    }
    out.segment_sum_sq = acc.segment_sum_sq.map(|x| x.lane(l));
    out.sickness_sum_sq = acc.sickness_sum_sq.map(|x| x.lane(l));
    out.sickness_ckpt_sum_sq = acc.sickness_ckpt_sum_sq.map(|x| x.lane(l));
    out.spine_peaks_6 = acc.spine_peaks_6.lane(l);
    out.steps = acc.steps;
    out.slow_samples = acc.slow_samples;
    out.ckpt_hit = acc.ckpt_hit;
    out.steps_taken = acc.steps_taken;
    out
}

/// Up to four scenarios with a common timing, advanced in lanes, each reading its road
/// through a window that the host refills every chunk from the road's streamed blocks.
pub struct LaneIntegrator<'a, 's> {
    /// The same for every lane (one time step): read as scalars and broadcast.
    filters: FilterBank<f64>,
    model: LaneModel,
    scenarios: [ScenarioParams<f64>; LANES],
    roads: &'s RoadSet,
    keys: [usize; LANES],
    /// The lanes' stretches of road for the current chunk, one after another.
    window: Vec<[f64; N_WHEEL]>,
    /// Where blocks ahead of the lanes are queued for generation, and the last one queued per lane.
    prefetch: Option<&'a rayon::Scope<'s>>,
    prefetched: [u64; LANES],
    state: Box<ScenarioState<F64x4>>,
    acc: Box<ChunkAccum<F64x4>>,
    slow_lanes: Vec<F64x4>,
    n: usize,
    accums: Vec<ChunkAccum<f64>>,
    slow: Vec<f64>,
    store: RideStore<f64>,
}

/// One ride of a bundle: its coefficients, parameters, road (index into the set) and initial state.
pub type LaneRide<'m> = (&'m ModelCoeffs<f64>, ScenarioParams<f64>, usize, ScenarioState<f64>);

impl<'a, 's> LaneIntegrator<'a, 's> {
    /// `rides`: 1 to 4 scenarios on `roads`. `None` where their timings or K/C patterns
    /// differ (they cannot share lanes).
    /// With `prefetch`, the block after each lane's window is generated ahead on a free thread.
    pub fn new(
        filters: &FilterBank<f64>,
        rides: &[LaneRide],
        roads: &'s RoadSet,
        prefetch: Option<&'a rayon::Scope<'s>>,
        store: RideStore<f64>,
    ) -> Option<Self> {
        let n = rides.len();
        assert!((1..=LANES).contains(&n), "a bundle holds 1 to {LANES} scenarios");
        let lane = |l: usize| &rides[if l < n { l } else { 0 }];
        let timing = |s: &ScenarioParams<f64>| (s.n_settle, s.n_measure, s.ckpt_steps);
        if rides.iter().any(|r| timing(&r.1) != timing(&rides[0].1) || r.3.step != rides[0].3.step) {
            return None;
        }
        let model = pack_models(&std::array::from_fn(|l| lane(l).0))?;
        let per = store.info.slow_capacity as usize * N_SEG;
        Some(LaneIntegrator {
            filters: *filters,
            model,
            scenarios: std::array::from_fn(|l| lane(l).1),
            roads,
            keys: std::array::from_fn(|l| lane(l).2),
            window: Vec::new(),
            prefetch,
            prefetched: [u64::MAX; LANES],
            state: Box::new(pack_states(&std::array::from_fn(|l| &lane(l).3))),
            acc: Box::new(ChunkAccum::zeroed()),
            slow_lanes: vec![F64x4::default(); per],
            n,
            accums: vec![ChunkAccum::zeroed(); n],
            slow: vec![0.0; n * per],
            store,
        })
    }
}

impl Integrator<f64> for LaneIntegrator<'_, '_> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<f64>]) -> Result<()> {
        // Each lane's stretch: from its rear axle at the chunk's start to its front axle's
        // look-ahead sample at the chunk's end.
        self.window.clear();
        let n = self.n;
        let cursor_of = |l: usize| cursors[if l < n { l } else { 0 }];
        let (mut first_leg, mut knot_leg) = ([0; LANES], [0; LANES]);
        for (l, scn) in self.scenarios.iter().enumerate() {
            let cursor = cursor_of(l);
            let len = cursor.reach(chunk.steps).ceil() as usize + scn.front_offset_index as usize + 3;
            first_leg[l] = self.window.len();
            knot_leg[l] = first_leg[l] + (cursor.knot.rear_index - cursor.start.rear_index) as usize;
            self.roads.wheel_samples(self.keys[l], cursor.start.rear_index as u64, len, &mut self.window);
            if let Some(scope) = self.prefetch {
                let next = (cursor.start.rear_index as u64 + len as u64) / self.roads.block_len(self.keys[l]) + 1;
                if next != self.prefetched[l] {
                    self.roads.prefetch(scope, self.keys[l], next);
                    self.prefetched[l] = next;
                }
            }
        }
        let scns = &self.scenarios;
        let cursors: [Cursor<f64>; LANES] = std::array::from_fn(cursor_of);
        let inputs = LaneRoads {
            window: &self.window,
            start: [first_leg, knot_leg],
            front_offset_index: scns.map(|s| s.front_offset_index as usize),
            start_legs: LaneLeg::new(cursors.each_ref().map(|c| &c.start)),
            first_knot: cursors.iter().map(|c| c.knot_step).min().unwrap_or(u32::MAX),
            cursors,
            front_offset_frac: lanes_of(|l| scns[l].front_offset_frac),
            road_scale: lanes_of(|l| scns[l].road_scale),
        };
        let (timing, state, acc, slow) = (&self.scenarios[0], &mut *self.state, &mut *self.acc, &mut self.slow_lanes);
        match &self.model {
            LaneModel::Shared(m) => integrate_scenario(chunk, &self.filters, &**m, timing, &inputs, state, acc, slow),
            LaneModel::PerLane(m) => integrate_scenario(chunk, &self.filters, &**m, timing, &inputs, state, acc, slow),
        }
        let per = self.slow_lanes.len();
        for l in 0..self.n {
            self.accums[l] = lane_accum(&self.acc, l);
            for (out, x) in self.slow[l * per..(l + 1) * per].iter_mut().zip(&self.slow_lanes) {
                *out = x.lane(l);
            }
        }
        self.store.accumulate(&self.accums, &self.slow);
        Ok(())
    }

    fn totals(&mut self) -> Result<Vec<RideTotals>> {
        Ok(self.store.totals())
    }
}
