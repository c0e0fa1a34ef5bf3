//! The CPU twin made lane-wide: N scenarios integrated together in the SIMD lanes of
//! [`Lanes<T, N>`], through the very stages of `solve::cpu` (the shader's twin), instantiated
//! over the lane type: four in f64 (`Lanes<f64, 4>`, the reference) or eight in f32 (`Lanes<f32, 8>`, the
//! GPU's arithmetic). Each lane is the scalar operation sequence of its scenario at its
//! precision, so a scenario gives the same bits in a lane as alone
//! (`evaluate::cpu::tests::lanes_give_the_scalar_bits`).
//!
//! The lanes of a bundle share their timing (settling, measured and checkpoint steps: the
//! loop and its branches are common) and the sparsity pattern of K and C; each has its own
//! road, speed and class, and its own coefficients unless every lane is the same design
//! point (then one scalar copy is broadcast, as the filters always are). A bundle with fewer
//! than N scenarios repeats its first one in the spare lanes and discards them. Roads are
//! read through per-chunk windows of their streamed blocks, so a ride's memory does not grow
//! with its length.

use super::accumulate::{RideStore, RideTotals};
use super::cpu::{integrate_scenario, WheelInputs};
use super::driver::Integrator;
use super::layout::*;
use crate::dsp::lanes::Lanes;
use crate::dsp::real::{Arith, Real};
use crate::error::Result;
use crate::model::params::is_front_wheel;
use crate::road::cache::RoadSet;

/// N scenarios' wheel inputs, each lane reading its own stretch of one window at its own
/// speed: [`road_input`](super::cpu::road_input)'s arithmetic lane by lane, in vector
/// registers, without its modulo (a window holds every sample a chunk reads). The window is
/// the road set's f64, each sample rounded to T as it is read (as the f32 road is rounded).
struct LaneRoads<'a, T, const N: usize> {
    window: &'a [[f64; N_WHEEL]],
    /// Where each lane's legs start in `window`: its rear axle at the leg's first step.
    start: [[usize; N]; 2],
    front_offset_index: [usize; N],
    /// Each lane's cursor, and their start legs across the lanes.
    cursors: [Cursor<T>; N],
    start_legs: LaneLeg<T, N>,
    /// The first step any lane is on its knot leg.
    first_knot: u32,
    front_offset_frac: Lanes<T, N>,
    road_scale: Lanes<T, N>,
}

/// One [`Leg`] of each lane.
#[derive(Clone, Copy)]
struct LaneLeg<T, const N: usize> {
    rear_frac: Lanes<T, N>,
    step_samples: Lanes<T, N>,
    step_growth: Lanes<T, N>,
    slope_scale: Lanes<T, N>,
    slope_growth: Lanes<T, N>,
    accel_m_s2: Lanes<T, N>,
}

impl<T: Real, const N: usize> LaneLeg<T, N> {
    fn new(legs: [&Leg<T>; N]) -> Self {
        LaneLeg {
            rear_frac: Lanes(legs.map(|g| g.rear_frac)),
            step_samples: Lanes(legs.map(|g| g.step_samples)),
            step_growth: Lanes(legs.map(|g| g.step_growth)),
            slope_scale: Lanes(legs.map(|g| g.slope_scale)),
            slope_growth: Lanes(legs.map(|g| g.slope_growth)),
            accel_m_s2: Lanes(legs.map(|g| g.accel_m_s2)),
        }
    }
}

impl<T: Real, const N: usize> LaneRoads<'_, T, N> {
    /// The leg each lane is on at step `k`, its step on that leg, and where it starts in the
    /// window.
    #[inline(always)]
    fn leg_at(&self, k: u32) -> (LaneLeg<T, N>, Lanes<T, N>, [usize; N]) {
        if k < self.first_knot {
            return (self.start_legs, Lanes::from_f64(k as f64), self.start[0]);
        }
        let on_knot: [bool; N] = std::array::from_fn(|l| k >= self.cursors[l].knot_step);
        let c = &self.cursors;
        let leg = LaneLeg::new(std::array::from_fn(|l| if on_knot[l] { &c[l].knot } else { &c[l].start }));
        let j = Lanes(std::array::from_fn(|l| T::from_f64(if on_knot[l] { k - c[l].knot_step } else { k } as f64)));
        (leg, j, std::array::from_fn(|l| self.start[on_knot[l] as usize][l]))
    }
}

impl<T: Real, const N: usize> WheelInputs<Lanes<T, N>> for LaneRoads<'_, T, N> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn at(&self, k: u32) -> ([Lanes<T, N>; N_WHEEL], [Lanes<T, N>; N_WHEEL], Lanes<T, N>) {
        let (leg, j, start) = self.leg_at(k);
        let rear_pos = leg.rear_frac + j * leg.step_samples + j * j * leg.step_growth;
        let rear_whole = rear_pos.floor();
        let rear_frac = rear_pos - rear_whole;
        let slope_scale = leg.slope_scale + j * leg.slope_growth;
        let front_pos = rear_frac + self.front_offset_frac;
        let front_whole = front_pos.floor();
        let front_frac = front_pos - front_whole;
        // Per wheel, the two samples about its axle, lane by lane. Plain loops: closures and
        // `array::from_fn` would not be inlined into the AVX version.
        let mut front = [0; N];
        let mut rear = [0; N];
        for l in 0..N {
            rear[l] = start[l] + rear_whole.0[l].to_index() as usize;
            front[l] = rear[l] + self.front_offset_index[l] + front_whole.0[l].to_index() as usize;
        }
        let mut q = [Lanes::ZERO; N_WHEEL];
        let mut qdot = [Lanes::ZERO; N_WHEEL];
        for w in 0..N_WHEEL {
            let (at, frac) = if is_front_wheel(w) { (&front, front_frac) } else { (&rear, rear_frac) };
            let (mut lo, mut hi) = (Lanes::<T, N>::ZERO, Lanes::<T, N>::ZERO);
            for l in 0..N {
                lo.0[l] = T::from_f64(self.window[at[l]][w]);
                hi.0[l] = T::from_f64(self.window[at[l] + 1][w]);
            }
            q[w] = self.road_scale * (lo + frac * (hi - lo));
            qdot[w] = slope_scale * (hi - lo);
        }
        (q, qdot, leg.accel_m_s2)
    }
}

/// A bundle's model: one set of scalars where every lane is the same design point (1/N of
/// the bytes, broadcast), else each lane's own.
pub(super) enum LaneModel<T, const N: usize, const D: usize> {
    Shared(Box<ModelCoeffs<T, D>>),
    PerLane(Box<ModelCoeffs<Lanes<T, N>, D>>),
}

/// One bundle's coefficients, or `None` where the lanes' K and C patterns differ.
pub(super) fn pack_models<T: Real, const N: usize, const D: usize>(
    models: &[&ModelCoeffs<f64, D>; N],
) -> Option<LaneModel<T, N, D>> {
    let first = models[0];
    if models.iter().all(|m| *m == first) {
        return Some(LaneModel::Shared(Box::new(first.cast())));
    }
    let same_pattern = |m: &ModelCoeffs<f64, D>| {
        m.kc.as_flattened().iter().zip(first.kc.as_flattened()).all(|(a, b)| a.col == b.col)
            && m.axis_terms.iter().zip(&first.axis_terms).all(|(a, b)| a.dof == b.dof)
            && m.sickness_terms.iter().zip(&first.sickness_terms).all(|(a, b)| a.channel == b.channel)
            && m.axis_term_count == first.axis_term_count
    };
    if !models.iter().all(|m| same_pattern(m)) {
        return None;
    }
    let out = ModelCoeffs::zip_map(*models, |xs| Lanes(xs.map(T::from_f64)));
    Some(LaneModel::PerLane(Box::new(out)))
}

/// N scenarios' states in lanes (their step counters must agree).
fn pack_states<T: Real, const N: usize, const D: usize>(
    lanes: &[&ScenarioState<f64, D>; N],
) -> ScenarioState<Lanes<T, N>, D> {
    ScenarioState::zip_map(*lanes, |xs| Lanes(xs.map(T::from_f64)))
}

/// Lane `l` of a bundle's chunk sums.
fn lane_accum<T: Real, const N: usize>(acc: &ChunkAccum<Lanes<T, N>>, l: usize) -> ChunkAccum<T> {
    ChunkAccum::zip_map([acc], |[x]| x.lane(l))
}

/// Up to N scenarios with a common timing and a model of `D` DOFs, advanced in lanes at
/// precision T, each reading its road through a window that the host refills every chunk from
/// the road's streamed blocks.
pub(crate) struct LaneIntegrator<'a, 's, T: Real, const N: usize, const D: usize> {
    /// The same for every lane (one time step): read as scalars and broadcast.
    filters: FilterBank<T>,
    model: LaneModel<T, N, D>,
    scenarios: [ScenarioParams<T>; N],
    roads: &'s RoadSet,
    keys: [usize; N],
    /// The lanes' stretches of road for the current chunk, one after another.
    window: Vec<[f64; N_WHEEL]>,
    /// Where blocks ahead of the lanes are queued for generation, and the last one queued per lane.
    prefetch: Option<&'a rayon::Scope<'s>>,
    prefetched: [u64; N],
    state: Box<ScenarioState<Lanes<T, N>, D>>,
    acc: Box<ChunkAccum<Lanes<T, N>>>,
    slow_lanes: Vec<Lanes<T, N>>,
    n: usize,
    accums: Vec<ChunkAccum<T>>,
    slow: Vec<T>,
    store: RideStore<T>,
}

/// One ride of a bundle.
pub(crate) struct LaneRide<'m, const D: usize> {
    pub(crate) model: &'m ModelCoeffs<f64, D>,
    pub(crate) params: ScenarioParams<f64>,
    /// Its road: an index into the road set.
    pub(crate) road: usize,
    pub(crate) initial: ScenarioState<f64, D>,
}

impl<'a, 's, T: Real, const N: usize, const D: usize> LaneIntegrator<'a, 's, T, N, D> {
    /// `rides`: 1 to N scenarios on `roads`. `None` where their timings or K/C patterns
    /// differ (they cannot share lanes).
    /// With `prefetch`, the block after each lane's window is generated ahead on a free thread.
    pub(crate) fn new(
        filters: &FilterBank<f64>,
        rides: &[LaneRide<D>],
        roads: &'s RoadSet,
        prefetch: Option<&'a rayon::Scope<'s>>,
        store: RideStore<T>,
    ) -> Option<Self> {
        let n = rides.len();
        assert!((1..=N).contains(&n), "a bundle holds 1 to {N} scenarios");
        let lane = |l: usize| &rides[if l < n { l } else { 0 }];
        let timing = |s: &ScenarioParams<f64>| (s.n_settle, s.n_measure, s.ckpt_steps);
        let first = &rides[0];
        if rides.iter().any(|r| timing(&r.params) != timing(&first.params) || r.initial.step != first.initial.step) {
            return None;
        }
        let model = pack_models(&std::array::from_fn(|l| lane(l).model))?;
        let per = store.info.slow_capacity as usize * N_SEG;
        Some(LaneIntegrator {
            filters: filters.cast(),
            model,
            scenarios: std::array::from_fn(|l| lane(l).params.cast()),
            roads,
            keys: std::array::from_fn(|l| lane(l).road),
            window: Vec::new(),
            prefetch,
            prefetched: [u64::MAX; N],
            state: Box::new(pack_states(&std::array::from_fn(|l| &lane(l).initial))),
            acc: Box::new(ChunkAccum::zeroed()),
            slow_lanes: vec![Lanes::ZERO; per],
            n,
            accums: vec![ChunkAccum::zeroed(); n],
            slow: vec![T::ZERO; n * per],
            store,
        })
    }
}

impl<T: Real, const N: usize, const D: usize> Integrator<T> for LaneIntegrator<'_, '_, T, N, D> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<T>]) -> Result<()> {
        // Each lane's stretch: from its rear axle at the chunk's start to its front axle's
        // look-ahead sample at the chunk's end.
        self.window.clear();
        let n = self.n;
        let cursor_of = |l: usize| cursors[if l < n { l } else { 0 }];
        let (mut first_leg, mut knot_leg) = ([0; N], [0; N]);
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
        let cursors: [Cursor<T>; N] = std::array::from_fn(cursor_of);
        let inputs = LaneRoads {
            window: &self.window,
            start: [first_leg, knot_leg],
            front_offset_index: scns.each_ref().map(|s| s.front_offset_index as usize),
            start_legs: LaneLeg::new(cursors.each_ref().map(|c| &c.start)),
            first_knot: cursors.iter().map(|c| c.knot_step).min().unwrap_or(u32::MAX),
            cursors,
            front_offset_frac: Lanes(scns.each_ref().map(|s| s.front_offset_frac)),
            road_scale: Lanes(scns.each_ref().map(|s| s.road_scale)),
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
