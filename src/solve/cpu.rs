//! The CPU twin of `shaders/integrate.wgsl` (the vello pattern): the same stages, with the
//! same names, over the same structs, in the same order (the drivers that call them first
//! here, last in the shader; `tests/shader_layout.rs` holds the order). `integrate_main` takes the
//! shader's bindings in binding order; one call advances every scenario by one chunk.
//! Run with R = f64 it is the reference path; with R = f32 it mirrors the GPU's arithmetic.
// Indexed loops on purpose: they read line by line like the shader's.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use super::layout::*;
use crate::dsp::filter::cascade_step;
use crate::dsp::real::{Arith, Coef, Real};
use crate::metrics::dose::{dose_step, running_ms_step};

/// Entry point, one invocation per scenario (`@compute fn integrate_main` in WGSL).
/// Bindings: 0 chunk, 1 filters, 2 models, 3 scenarios, 4 cursors, 5 road,
/// 6 states (rw), 7 accums (rw), 8 slow_out (rw). (The shader reads 1 and 2, uniforms there,
/// as words at these structs' offsets.)
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_main<R: Real, const D: usize>(
    chunk: &ChunkInfo,
    filters: &FilterBank<R>,
    models: &[ModelCoeffs<R, D>],
    scenarios: &[ScenarioParams<R>],
    cursors: &[Cursor<R>],
    road: &[[R; 4]],
    states: &mut [ScenarioState<R, D>],
    accums: &mut [ChunkAccum<R>],
    slow_out: &mut [R],
) {
    let per_scenario = chunk.slow_capacity as usize * N_SEG;
    states
        .par_iter_mut()
        .zip(accums.par_iter_mut())
        .zip(slow_out.par_chunks_mut(per_scenario.max(1)))
        .enumerate()
        .for_each(|(id, ((state, accum), slow))| {
            let scn = &scenarios[id];
            let inputs = RoadReader { scn, cursor: &cursors[id], road };
            integrate_scenario(chunk, filters, &models[scn.model as usize], scn, &inputs, state, accum, slow);
        });
}

/// Where a scenario's wheel inputs come from at step k of a chunk: one scenario's road
/// ([`RoadReader`]), or the roads of the scenarios in a bundle of SIMD lanes.
pub(crate) trait WheelInputs<R> {
    /// The wheels' road elevations and rates, and the vehicle's longitudinal acceleration.
    fn at(&self, k: u32) -> ([R; N_WHEEL], [R; N_WHEEL], R);
}

/// One scenario's wheel inputs, read from its road as the shader reads them.
pub(crate) struct RoadReader<'a, R> {
    pub(crate) scn: &'a ScenarioParams<R>,
    pub(crate) cursor: &'a Cursor<R>,
    pub(crate) road: &'a [[R; 4]],
}

impl<R: Real> WheelInputs<R> for RoadReader<'_, R> {
    #[inline(always)]
    fn at(&self, k: u32) -> ([R; N_WHEEL], [R; N_WHEEL], R) {
        road_input(self.scn, self.cursor, self.road, k)
    }
}

/// Advance one scenario (or one bundle of lanes with a common timing) by `chunk.steps`
/// steps, or until its ride ends. `timing` gives the settling, measured and checkpoint
/// step counts; its scalar fields are not read.
///
/// Compiled for AVX2 and FMA as well as base x86-64 and chosen at run time (without FMA, each
/// `mul_add` is a library call). A bundle of lanes fuses exactly the `mul_add`s one scenario
/// fuses (Rust forms no other FMA), so a lane gives the scalar bits. The filters (`F`) and the
/// model (`M`) may be scalars the lanes share, broadcast where they are read: a bundle's
/// coefficients are then 8 KiB instead of 34.
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx+avx2+fma"))]
pub(crate) fn integrate_scenario<R: Arith, F: Coef<R>, M: Coef<R>, T, const D: usize>(
    chunk: &ChunkInfo,
    filters: &FilterBank<F>,
    model: &ModelCoeffs<M, D>,
    timing: &ScenarioParams<T>,
    inputs: &impl WheelInputs<R>,
    st: &mut ScenarioState<R, D>,
    acc: &mut ChunkAccum<R>,
    slow_out: &mut [R],
) {
    if chunk.first_step == 0 {
        *acc = ChunkAccum::zeroed();
    }
    let end = timing.n_settle + timing.n_measure;
    let (mut holding, mut motion) = (Holding::new(), Motion::new());
    let mut k = chunk.first_step;
    while k < chunk.first_step + chunk.steps && st.step < end {
        let (q, qdot, accel) = inputs.at(k);
        let measuring = st.step >= timing.n_settle;
        road_holding(model, st, &q, &qdot, &mut holding);
        if measuring {
            accumulate_holding(acc, &holding);
        }
        dynamics_step(model, st, &q, &qdot, &holding, accel, filters.dt.into(), &mut motion);
        let axes = iso_axes(model, &motion, accel);
        let weighted = weight_axes(filters, st, &axes);
        let spine_peak_6 = spinal_response(filters, st, axes[AXIS_SEAT_Z]);
        if measuring {
            acc.spine_peaks_6 += spine_peak_6;
        }
        for i in 0..N_AXIS_CHANNELS {
            running_ms_step(&mut st.running_ms[i], filters.running_alpha.into(), weighted[i]);
            if measuring {
                dose_step(&mut acc.axis[i], st.running_ms[i], weighted[i]);
            }
        }
        if measuring {
            for j in 0..N_SEG {
                acc.segment_sum_sq[j] += motion.a[FIRST_SEGMENT_DOF + j] * motion.a[FIRST_SEGMENT_DOF + j];
            }
            acc.steps += 1;
        }
        let slow = slow_channels(filters, st, &motion.a, axes[AXIS_SEAT_X]);
        if (st.step + 1) % filters.decimation == 0 {
            let sick = weight_sickness(filters, st, model, &slow);
            if measuring {
                for i in 0..N_SICK {
                    acc.sickness_sum_sq[i] += sick[i] * sick[i];
                }
                let base = acc.slow_samples as usize * N_SEG;
                slow_out[base..base + N_SEG].copy_from_slice(&slow[..N_SEG]);
                acc.slow_samples += 1;
            }
        }
        st.step += 1;
        acc.steps_taken += 1;
        if measuring && (st.step - timing.n_settle) % timing.ckpt_steps == 0 {
            acc.sickness_ckpt_sum_sq = acc.sickness_sum_sq;
            acc.ckpt_hit = 1;
        }
        k += 1;
    }
}

/// Road elevation q (m) and rate q̇ (m/s) under each wheel at step `k` of the chunk:
/// linear interpolation between stored samples, from an integer index plus a fraction, on
/// the cursor's leg that step lies on; and that leg's longitudinal acceleration (m/s²).
#[inline(always)]
pub(crate) fn road_input<R: Real>(
    scn: &ScenarioParams<R>,
    cursor: &Cursor<R>,
    road: &[[R; 4]],
    k: u32,
) -> ([R; N_WHEEL], [R; N_WHEEL], R) {
    let (leg, j) = if k >= cursor.knot_step { (&cursor.knot, k - cursor.knot_step) } else { (&cursor.start, k) };
    let j = R::from_f64(j as f64);
    let rear_pos = leg.rear_frac + j * leg.step_samples + j * j * leg.step_growth;
    let rear_whole = rear_pos.floor();
    let rear_frac = rear_pos - rear_whole;
    let rear_index = leg.rear_index + rear_whole.to_index();
    let slope_scale = leg.slope_scale + j * leg.slope_growth;
    let front_pos = rear_frac + scn.front_offset_frac;
    let front_whole = front_pos.floor();
    let front_frac = front_pos - front_whole;
    let front_index = rear_index + scn.front_offset_index + front_whole.to_index();
    let sample = |index: u32, step: u32| road[(scn.road_offset + (index + step) % scn.road_len) as usize];
    let (f0, f1) = (sample(front_index, 0), sample(front_index, 1));
    let (r0, r1) = (sample(rear_index, 0), sample(rear_index, 1));
    let mut q = [R::ZERO; N_WHEEL];
    let mut qdot = [R::ZERO; N_WHEEL];
    for w in 0..N_WHEEL {
        let (lo, hi, frac) = if w < 2 { (f0[w], f1[w], front_frac) } else { (r0[w], r1[w], rear_frac) };
        q[w] = scn.road_scale * (lo + frac * (hi - lo));
        qdot[w] = slope_scale * (hi - lo);
    }
    (q, qdot, leg.accel_m_s2)
}

/// What holds the car on the road at one step, per wheel, from the state z_n, v_n the step
/// starts from (the state the forces of that step act on), and the forces beyond the linear
/// model's that it puts on the car.
pub(crate) struct Holding<R> {
    /// The tyre's dynamic force: k_t·(q − z_w) + c_t·(q̇ − ż_w), or minus the static load
    /// where a unilateral tyre has left the road (N, pushing positive).
    pub(crate) tyre_force: [R; N_WHEEL],
    /// The static load plus the dynamic force: the contact force (N; never below 0 where the
    /// tyre is unilateral).
    pub(crate) contact_force: [R; N_WHEEL],
    /// The pull of a linear tyre that a unilateral one does not exert (N, ≥ 0): it comes off
    /// the linear model's force on the wheel.
    pub(crate) tyre_release: [R; N_WHEEL],
    /// Suspension travel from static, body corner minus wheel (m, extension positive).
    pub(crate) travel: [R; N_WHEEL],
    /// How far past its stops each travel is (m; 0 between them).
    pub(crate) stop_depth: [R; N_WHEEL],
    /// The suspension's force beyond its linear spring and damper, the stops' and the damper
    /// asymmetry's (N, pushing body corner and wheel apart positive).
    pub(crate) suspension_force: [R; N_WHEEL],
    /// A suspension seat's travel from static, frame minus mount (m, extension positive; 0 on
    /// a rigid seat).
    pub(crate) seat_travel: R,
    /// How far past an end stop the seat's travel is (m; 0 between them).
    pub(crate) seat_stop_depth: R,
    /// The seat's force beyond its linear spring and damper, its end stops' and its friction's
    /// (N, pushing frame and mount apart positive).
    pub(crate) seat_force: R,
}

impl<R: Arith> Holding<R> {
    pub(crate) fn new() -> Self {
        let wheels = [R::ZERO; N_WHEEL];
        Holding {
            tyre_force: wheels,
            contact_force: wheels,
            tyre_release: wheels,
            travel: wheels,
            stop_depth: wheels,
            suspension_force: wheels,
            seat_travel: R::ZERO,
            seat_stop_depth: R::ZERO,
            seat_force: R::ZERO,
        }
    }
}

/// The tyre and suspension forces of the state the step starts from, written over `out`
/// (every member a step has; a rigid seat's stay 0). Branch-free: a tyre that keeps contact,
/// a travel between the stops and a symmetric damper add exact zeros, so such a ride keeps the
/// linear model's bits.
#[inline(always)]
pub(crate) fn road_holding<R: Arith, M: Coef<R>, const D: usize>(
    model: &ModelCoeffs<M, D>,
    st: &ScenarioState<R, D>,
    q: &[R; N_WHEEL],
    qdot: &[R; N_WHEEL],
    out: &mut Holding<R>,
) {
    if D > SEAT_FRAME_DOF {
        seat_holding(model, st, out);
    }
    // Wheel by wheel, lane by lane within each (per wheel on whole lane values, LLVM
    // vectorised the wheels and transposed every lane bundle): a wheel's coefficients and the
    // body's motion are one value per lane.
    let wheels = FIRST_WHEEL_DOF..FIRST_WHEEL_DOF + N_WHEEL;
    let (z, v, q, qdot) = (R::flat(&st.z[wheels.clone()]), R::flat(&st.v[wheels]), R::flat(q), R::flat(qdot));
    let lanes = z.len() / N_WHEEL;
    let (z_bounce, z_pitch, z_roll) = (one(&st.z[SPRUNG_Z_DOF]), one(&st.z[PITCH_DOF]), one(&st.z[ROLL_DOF]));
    let (v_bounce, v_pitch, v_roll) = (one(&st.v[SPRUNG_Z_DOF]), one(&st.v[PITCH_DOF]), one(&st.v[ROLL_DOF]));
    let unilateral: R = model.unilateral_tyre.into();
    let unilateral = one(&unilateral);
    let zero = <R::Scalar as Arith>::ZERO;
    let Holding { tyre_force, contact_force, tyre_release, travel, stop_depth, suspension_force, .. } = out;
    let (tyre_force, contact_force, tyre_release) =
        (R::flat_mut(tyre_force), R::flat_mut(contact_force), R::flat_mut(tyre_release));
    let (travel, stop_depth, suspension_force) =
        (R::flat_mut(travel), R::flat_mut(stop_depth), R::flat_mut(suspension_force));
    for w in 0..N_WHEEL {
        let c = |x: &[M; N_WHEEL]| -> R { x[w].into() };
        let (tyre_k, tyre_c, static_load) = (c(&model.tyre_k), c(&model.tyre_c), c(&model.static_load));
        let (lever, track) = (c(&model.corner_lever), c(&model.corner_track));
        let (jounce_travel, rebound_travel) = (c(&model.jounce_travel), c(&model.rebound_travel));
        let (jounce_rate, jounce_progression) = (c(&model.jounce_stop_rate), c(&model.jounce_stop_progression));
        let (rebound_rate, rebound_progression) = (c(&model.rebound_stop_rate), c(&model.rebound_stop_progression));
        let asymmetry = c(&model.damper_asymmetry);
        let (tyre_k, tyre_c, static_load, lever, track) =
            (one(&tyre_k), one(&tyre_c), one(&static_load), one(&lever), one(&track));
        let (jounce_travel, rebound_travel, asymmetry) = (one(&jounce_travel), one(&rebound_travel), one(&asymmetry));
        let (jounce_rate, jounce_progression) = (one(&jounce_rate), one(&jounce_progression));
        let (rebound_rate, rebound_progression) = (one(&rebound_rate), one(&rebound_progression));
        for l in 0..lanes {
            let i = w * lanes + l;
            let linear_force = tyre_k[l].mul_add(q[i] - z[i], tyre_c[l] * (qdot[i] - v[i]));
            let linear_contact = static_load[l] + linear_force;
            let release = unilateral[l] * (-linear_contact).max(zero);
            tyre_release[i] = release;
            tyre_force[i] = linear_force + release;
            contact_force[i] = linear_contact + release;
            let corner = track[l].mul_add(z_roll[l], lever[l].mul_add(z_pitch[l], z_bounce[l]));
            travel[i] = corner - z[i];
            let corner_rate = track[l].mul_add(v_roll[l], lever[l].mul_add(v_pitch[l], v_bounce[l]));
            let travel_rate = corner_rate - v[i];
            // At most one stop is engaged: one law, the jounce stop's pushing, the rebound's pulling.
            let jounce = (-(travel[i] + jounce_travel[l])).max(zero);
            let rebound = (travel[i] - rebound_travel[l]).max(zero);
            let depth = jounce + rebound;
            stop_depth[i] = depth;
            let rate = jounce.positive_or(jounce_rate[l], -rebound_rate[l]);
            let progression = jounce.positive_or(jounce_progression[l], rebound_progression[l]);
            let stop_force = rate * depth * depth / (depth + progression);
            suspension_force[i] = (-asymmetry[l]).mul_add(travel_rate.abs(), stop_force);
        }
    }
}

/// A suspension seat's travel, end stops and friction, from the state the step starts from:
/// the stops' law is the bump stops', the friction F·tanh(ṡ/v0) opposes the travel's rate.
#[inline(always)]
fn seat_holding<R: Arith, M: Coef<R>, const D: usize>(
    model: &ModelCoeffs<M, D>,
    st: &ScenarioState<R, D>,
    out: &mut Holding<R>,
) {
    let c = |x: M| -> R { x.into() };
    let (lever, track) = (c(model.seat_mount_lever), c(model.seat_mount_track));
    let mount = track.mul_add(st.z[ROLL_DOF], lever.mul_add(st.z[PITCH_DOF], st.z[SPRUNG_Z_DOF]));
    let mount_rate = track.mul_add(st.v[ROLL_DOF], lever.mul_add(st.v[PITCH_DOF], st.v[SPRUNG_Z_DOF]));
    let travel = st.z[SEAT_FRAME_DOF] - mount;
    let travel_rate = st.v[SEAT_FRAME_DOF] - mount_rate;
    let stop_travel = c(model.seat_stop_travel);
    let (rate, progression) = (c(model.seat_stop_rate), c(model.seat_stop_progression));
    let jounce = (-(travel + stop_travel)).max(R::ZERO);
    let rebound = (travel - stop_travel).max(R::ZERO);
    let depth = jounce + rebound;
    let stop_force = jounce.positive_or(rate, -rate) * depth * depth / (depth + progression);
    let friction = c(model.seat_friction) * (travel_rate * c(model.seat_friction_slope)).tanh();
    out.seat_travel = travel;
    out.seat_stop_depth = depth;
    out.seat_force = stop_force - friction;
}

/// One lane value's scalars.
#[inline(always)]
fn one<R: Arith>(x: &R) -> &[R::Scalar] {
    R::flat(std::slice::from_ref(x))
}

/// Add one step's road holding to the chunk's sums, lane by lane along the flat wheel arrays
/// (written per wheel, LLVM vectorised it across the wheels and transposed every lane bundle).
#[inline(always)]
pub(crate) fn accumulate_holding<R: Arith>(acc: &mut ChunkAccum<R>, holding: &Holding<R>) {
    let (force, travel, contact) =
        (R::flat(&holding.tyre_force), R::flat(&holding.travel), R::flat(&holding.contact_force));
    let force_sq = R::flat_mut(&mut acc.tyre_load_sum_sq);
    for i in 0..force.len() {
        force_sq[i] = force[i].mul_add(force[i], force_sq[i]);
    }
    let travel_sq = R::flat_mut(&mut acc.travel_sum_sq);
    for i in 0..travel.len() {
        travel_sq[i] = travel[i].mul_add(travel[i], travel_sq[i]);
    }
    let peak = R::flat_mut(&mut acc.travel_peak);
    for i in 0..travel.len() {
        peak[i] = peak[i].max(travel[i].abs());
    }
    let (zero, one) = (<R::Scalar as Arith>::ZERO, <R::Scalar as Arith>::ONE);
    let lift_off = R::flat_mut(&mut acc.lift_off_steps);
    for i in 0..contact.len() {
        lift_off[i] += contact[i].positive_or(zero, one);
    }
    let depth = R::flat(&holding.stop_depth);
    let stopped = R::flat_mut(&mut acc.stop_steps);
    for i in 0..depth.len() {
        stopped[i] += depth[i].positive_or(one, zero);
    }
    let seat_travel = holding.seat_travel;
    acc.seat_travel_sum_sq = seat_travel.mul_add(seat_travel, acc.seat_travel_sum_sq);
    acc.seat_travel_peak = acc.seat_travel_peak.max(seat_travel.abs());
    acc.seat_stop_steps += holding.seat_stop_depth.positive_or(R::ONE, R::ZERO);
}

/// Rows of K/C summed together (divides [`N_DOF`]; a model of more DOFs sums its last rows
/// in a shorter block).
const KC_ROW_BLOCK: usize = 6;

/// Rows of the gain matrix summed together (as [`KC_ROW_BLOCK`]).
const GAIN_ROW_BLOCK: usize = 9;

/// `$body` for each block of `$block` rows of a `$d`-row matrix, `$first` its first row and
/// `$rows` its row count: the full blocks, then the shorter last one where `$block` does not
/// divide `$d` (its `$rows` the constant `$d % $block`). A macro rather than a function of a
/// closure: a closure run from two places is left out of line, and its `rows` a run-time count.
macro_rules! for_row_blocks {
    ($block:expr, $d:expr, |$first:ident, $rows:ident| $body:block) => {{
        let full = $d - $d % $block;
        let mut start = 0;
        while start < full {
            let ($first, $rows) = (start, $block);
            $body
            start += $block;
        }
        if $d % $block != 0 {
            let ($first, $rows) = (full, $d % $block);
            $body
        }
    }};
}

/// One step's motion, as the shader's `Motion`: the accelerations a_n, the central velocities
/// (z_{n+1} − z_{n−1})/(2Δt) and the displacements z_n the step started from. Written in place
/// by [`dynamics_step`]: returned, its arrays were copied out by a library call every step.
pub(crate) struct Motion<R, const D: usize> {
    pub(crate) a: [R; D],
    pub(crate) vel: [R; D],
    pub(crate) z: [R; D],
}

impl<R: Arith, const D: usize> Motion<R, D> {
    pub(crate) fn new() -> Self {
        Motion { a: [R::ZERO; D], vel: [R::ZERO; D], z: [R::ZERO; D] }
    }
}

/// One central-difference step with the damping on the left-hand side, in summed form:
/// a_n = (M + CΔt/2)⁻¹ (F_n − K z_n − C v_n), v_{n+1} = v_n + a_n Δt, z_{n+1} = z_n + v_{n+1} Δt,
/// with v_n = (z_n − z_{n−1})/Δt. Identical to the paper's three-level recurrence, but the
/// increments are carried instead of re-differenced (f32 keeps its digits). The forces
/// beyond the linear model's (`holding`: a tyre off the road, the stops, the dampers'
/// asymmetry) join F_n explicitly, from z_n and v_n.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn dynamics_step<R: Arith, M: Coef<R>, const D: usize>(
    model: &ModelCoeffs<M, D>,
    st: &mut ScenarioState<R, D>,
    q: &[R; N_WHEEL],
    qdot: &[R; N_WHEEL],
    holding: &Holding<R>,
    accel: R,
    dt: R,
    motion: &mut Motion<R, D>,
) {
    let mut residual = [R::ZERO; D];
    let (mut bounce, mut pitch, mut roll) = (R::ZERO, R::ZERO, R::ZERO);
    for w in 0..N_WHEEL {
        let (tyre_k, tyre_c): (R, R) = (model.tyre_k[w].into(), model.tyre_c[w].into());
        let suspension = holding.suspension_force[w];
        residual[FIRST_WHEEL_DOF + w] = tyre_k.mul_add(q[w], tyre_c * qdot[w]) + (holding.tyre_release[w] - suspension);
        bounce += suspension;
        pitch = model.corner_lever[w].into().mul_add(suspension, pitch);
        roll = model.corner_track[w].into().mul_add(suspension, roll);
    }
    if D > SEAT_FRAME_DOF {
        let seat = holding.seat_force;
        residual[SEAT_FRAME_DOF] = seat;
        bounce -= seat;
        pitch = (-model.seat_mount_lever.into()).mul_add(seat, pitch);
        roll = (-model.seat_mount_track.into()).mul_add(seat, roll);
    }
    residual[SPRUNG_Z_DOF] = bounce;
    residual[PITCH_DOF] = model.pitch_load.into() * accel + pitch;
    residual[ROLL_DOF] = roll;
    // Rows in blocks, slot by slot: each row's sum in the same order as alone (a chain of
    // 2·ROW_NNZ multiply-adds), but a block's chains in flight together.
    for_row_blocks!(KC_ROW_BLOCK, D, |block, rows| {
        let mut sums = [R::ZERO; KC_ROW_BLOCK];
        sums[..rows].copy_from_slice(&residual[block..block + rows]);
        for slot in 0..ROW_NNZ {
            for (b, sum) in sums[..rows].iter_mut().enumerate() {
                let e = &model.kc[block + b][slot];
                let col = e.col as usize;
                if col < D {
                    let (k, c): (R, R) = (e.k.into(), e.c.into());
                    *sum = (-c).mul_add(st.v[col], (-k).mul_add(st.z[col], *sum));
                }
            }
        }
        residual[block..block + rows].copy_from_slice(&sums[..rows]);
    });
    // Rows in blocks, column by column: each row's sum in the same order as alone, but a
    // block's sums are in flight together instead of one add chain at a time.
    let a = &mut motion.a;
    for_row_blocks!(GAIN_ROW_BLOCK, D, |block, rows| {
        let mut sums = [R::ZERO; GAIN_ROW_BLOCK];
        for (j, r) in residual.iter().enumerate() {
            for (b, sum) in sums[..rows].iter_mut().enumerate() {
                let gain: R = model.gain[block + b][j].into();
                *sum = gain.mul_add(*r, *sum);
            }
        }
        a[block..block + rows].copy_from_slice(&sums[..rows]);
    });
    // Lane by lane along the arrays (Δt is every lane's).
    let half = R::Scalar::from_f64(0.5);
    let dt = R::flat(std::slice::from_ref(&dt))[0];
    let Motion { a, vel, z: z_start } = motion;
    let (accel, vel, z_start) = (R::flat(a), R::flat_mut(vel), R::flat_mut(z_start));
    let (v, z) = (R::flat_mut(&mut st.v), R::flat_mut(&mut st.z));
    for i in 0..accel.len() {
        let v_next = accel[i].mul_add(dt, v[i]);
        vel[i] = half * (v[i] + v_next);
        v[i] = v_next;
        z_start[i] = z[i];
        z[i] = v_next.mul_add(dt, z[i]);
    }
}

/// Every weighted channel from the step's motion (the [`SIMULATED_AXES`], then the floor):
/// each channel's terms (accelerations, displacements at the step's start, squared mean rates)
/// in the model's [`AxisTerm`]s (the padding after them skipped); the x axes add the vehicle's
/// longitudinal acceleration `accel`.
#[inline(always)]
pub(crate) fn iso_axes<R: Arith, M: Coef<R>, const D: usize>(
    model: &ModelCoeffs<M, D>,
    motion: &Motion<R, D>,
    accel: R,
) -> [R; N_AXIS_CHANNELS] {
    let Motion { a, vel, z } = motion;
    let mut out = [R::ZERO; N_AXIS_CHANNELS];
    for (i, axis) in out.iter_mut().enumerate() {
        for term in &model.axis_terms[i * AXIS_TERMS..i * AXIS_TERMS + model.axis_term_count[i] as usize] {
            let d = term.dof as usize;
            let (ga, gz, gv): (R, R, R) = (term.accel.into(), term.displacement.into(), term.rate_squared.into());
            *axis += ga * a[d] + gz * z[d] + gv * (vel[d] * vel[d]);
        }
    }
    for i in [AXIS_SEAT_X, AXIS_BACK_X, AXIS_FEET_X] {
        out[i] += accel;
    }
    out
}

/// Comfort weighting of every simulated axis (its sections in cascade; the identity padding
/// after them is skipped).
#[inline(always)]
pub(crate) fn weight_axes<R: Arith, F: Coef<R>, const D: usize>(
    filters: &FilterBank<F>,
    st: &mut ScenarioState<R, D>,
    axes: &[R; N_AXIS_CHANNELS],
) -> [R; N_AXIS_CHANNELS] {
    let mut out = [R::ZERO; N_AXIS_CHANNELS];
    for i in 0..N_AXIS_CHANNELS {
        let range = i * SECTIONS..i * SECTIONS + filters.axis_sections[i] as usize;
        out[i] = cascade_step(&filters.axis[range.clone()], &mut st.axis_filter[range], axes[i]);
    }
    out
}

/// ISO 2631-5 spinal response of the seat's vertical acceleration `seat_z`, and its peaks:
/// the largest value of each positive half-cycle, returned as A⁶ at the step the response
/// falls back to ≤ 0 (0 at every other step).
#[inline(always)]
pub(crate) fn spinal_response<R: Arith, F: Coef<R>, const D: usize>(
    filters: &FilterBank<F>,
    st: &mut ScenarioState<R, D>,
    seat_z: R,
) -> R {
    let response = cascade_step(&filters.spine, &mut st.spine_filter, seat_z);
    let peak = st.spine_peak;
    let cube = peak * peak * peak;
    st.spine_peak = response.positive_or(peak.max(response), R::ZERO);
    response.positive_or(R::ZERO, cube * cube)
}

/// Anti-alias low-pass of the slow channels, every step: segments, bounce, pitch, roll, the
/// seat's fore-aft axis `seat_x` and, on a suspension seat, the seat frame (the last channel,
/// left at 0 on a rigid seat).
#[inline(always)]
pub(crate) fn slow_channels<R: Arith, F: Coef<R>, const D: usize>(
    filters: &FilterBank<F>,
    st: &mut ScenarioState<R, D>,
    a: &[R; D],
    seat_x: R,
) -> [R; N_SLOW] {
    let mut inputs = [R::ZERO; SLOW_SEAT_FRAME];
    inputs[..N_SEG].copy_from_slice(&a[FIRST_SEGMENT_DOF..FIRST_SEGMENT_DOF + N_SEG]);
    inputs[SLOW_SPRUNG_Z] = a[SPRUNG_Z_DOF];
    inputs[SLOW_PITCH] = a[PITCH_DOF];
    inputs[SLOW_ROLL] = a[ROLL_DOF];
    inputs[SLOW_SEAT_X] = seat_x;
    let mut out = [R::ZERO; N_SLOW];
    let anti_alias = &filters.anti_alias;
    // The seat frame's channel apart: a loop of 16 trips was compiled to several times the
    // instructions of the 15 before it.
    for c in 0..SLOW_SEAT_FRAME {
        out[c] = cascade_step(anti_alias, &mut st.slow_filter[c * 2..c * 2 + 2], inputs[c]);
    }
    if D > SEAT_FRAME_DOF {
        let c = SLOW_SEAT_FRAME;
        out[c] = cascade_step(anti_alias, &mut st.slow_filter[c * 2..c * 2 + 2], a[SEAT_FRAME_DOF]);
    }
    out
}

/// Wf weighting at the slow rate of the sickness channels, in [`SICKNESS_AXES`] order (seat z,
/// back z, feet z, rx, ry, then seat fore-aft), each channel's input the model's
/// [`SlowTerm`]s of the slow channels.
#[inline(always)]
pub(crate) fn weight_sickness<R: Arith, F: Coef<R>, M: Coef<R>, const D: usize>(
    filters: &FilterBank<F>,
    st: &mut ScenarioState<R, D>,
    model: &ModelCoeffs<M, D>,
    slow: &[R; N_SLOW],
) -> [R; N_SICK] {
    let mut inputs = [R::ZERO; N_SICK];
    for (c, input) in inputs.iter_mut().enumerate() {
        for term in &model.sickness_terms[c * AXIS_TERMS..(c + 1) * AXIS_TERMS] {
            let gain: R = term.gain.into();
            *input += gain * slow[term.channel as usize];
        }
    }
    let mut out = [R::ZERO; N_SICK];
    for c in 0..N_SICK {
        let range = c * SECTIONS..(c + 1) * SECTIONS;
        out[c] = cascade_step(&filters.sickness, &mut st.sickness_filter[range], inputs[c]);
    }
    out
}
