// ridesweep: one chunk of central-difference steps for every scenario of a batch, one
// scenario per invocation. The twin of src/solve/cpu.rs: the same stages with the same names,
// over the same structs (src/solve/layout.rs; tests/shader_layout.rs holds the layouts equal).
// The host compiles it after shaders/common.wgsl, which declares what both passes share.

// The model's DOFs: 18 on a rigid seat; the host compiles a suspension seat's pipeline with
// 19, the seat frame the last (src/solve/gpu.rs: integrate_source).
const N_DOF: u32 = 18u;
const SEAT_FRAME_DOF: u32 = 18u;
const N_SLOW: u32 = 16u;
const SECTIONS: u32 = 4u;
const SPINE_SECTIONS: u32 = 6u;
const ROW_NNZ: u32 = 8u;

const SPRUNG_Z_DOF: u32 = 0u;
const PITCH_DOF: u32 = 1u;
const ROLL_DOF: u32 = 2u;
const FIRST_WHEEL_DOF: u32 = 3u;
const FIRST_SEGMENT_DOF: u32 = 7u;
const SLOW_SPRUNG_Z: u32 = 11u;
const SLOW_PITCH: u32 = 12u;
const SLOW_ROLL: u32 = 13u;
const SLOW_SEAT_X: u32 = 14u;
const SLOW_SEAT_FRAME: u32 = 15u;
// The slow channels a step filters: a rigid seat's have no frame (a constant trip count, which
// the compiler unrolls).
const SLOW_CHANNELS: u32 = select(SLOW_SEAT_FRAME, N_SLOW, N_DOF > SEAT_FRAME_DOF);
const AXIS_SEAT_X: u32 = 0u;
const AXIS_SEAT_Z: u32 = 2u;
const AXIS_BACK_X: u32 = 5u;
const AXIS_FEET_X: u32 = 8u;
const AXIS_TERMS: u32 = 3u;
// tanh as Arith::tanh computes it (src/dsp/real.rs): x·P(x²)/Q(x²) on x clamped to ±TANH_CLAMP.
const TANH_CLAMP: f32 = 7.905311107635498;
const TANH_P0: f32 = 4.89352455891786e-3;
const TANH_P1: f32 = 6.37261928875436e-4;
const TANH_P2: f32 = 1.48572235717979e-5;
const TANH_P3: f32 = 5.12229709037114e-8;
const TANH_P4: f32 = -8.60467152213735e-11;
const TANH_P5: f32 = 2.00018790482477e-13;
const TANH_P6: f32 = -2.76076847742355e-16;
const TANH_Q0: f32 = 4.89352518554385e-3;
const TANH_Q1: f32 = 2.268434632439e-3;
const TANH_Q2: f32 = 1.18534705686654e-4;
const TANH_Q3: f32 = 1.19825839466702e-6;

struct StateVariable {
    e: f32,
    g: f32,
    b: f32,
    c0: f32,
    c1: f32,
    d: f32,
}

struct KcEntry {
    col: u32,
    k: f32,
    c: f32,
}

struct AxisTerm {
    dof: u32,
    accel: f32,
    displacement: f32,
    rate_squared: f32,
}

struct SlowTerm {
    channel: u32,
    gain: f32,
}

struct ModelCoeffs {
    gain: array<f32, N_DOF * N_DOF>,
    kc: array<KcEntry, N_DOF * ROW_NNZ>,
    tyre_k: array<f32, 4>,
    tyre_c: array<f32, 4>,
    axis_terms: array<AxisTerm, 36>,
    sickness_terms: array<SlowTerm, 18>,
    axis_term_count: array<u32, 12>,
    pitch_load: f32,
    static_load: array<f32, 4>,
    corner_lever: array<f32, 4>,
    corner_track: array<f32, 4>,
    jounce_travel: array<f32, 4>,
    rebound_travel: array<f32, 4>,
    jounce_stop_rate: array<f32, 4>,
    jounce_stop_progression: array<f32, 4>,
    rebound_stop_rate: array<f32, 4>,
    rebound_stop_progression: array<f32, 4>,
    damper_asymmetry: array<f32, 4>,
    unilateral_tyre: f32,
    seat_mount_lever: f32,
    seat_mount_track: f32,
    seat_stop_travel: f32,
    seat_stop_rate: f32,
    seat_stop_progression: f32,
    seat_friction: f32,
    seat_friction_slope: f32,
}

struct ScenarioParams {
    model: u32,
    road_offset: u32,
    road_len: u32,
    n_settle: u32,
    n_measure: u32,
    ckpt_steps: u32,
    front_offset_index: u32,
    _pad: u32,
    road_scale: f32,
    front_offset_frac: f32,
}

// A stretch of constant acceleration accel_m_s2 within a chunk, from its first step j = 0:
// the rear axle is at rear_index + rear_frac + j·step_samples + j²·step_growth samples, and a
// sample difference becomes a rate by slope_scale + j·slope_growth.
struct Leg {
    rear_index: u32,
    rear_frac: f32,
    step_samples: f32,
    step_growth: f32,
    slope_scale: f32,
    slope_growth: f32,
    accel_m_s2: f32,
}

// The chunk's motion: `start` from its first step, `knot` from step knot_step on (a speed
// profile's change of acceleration; 0xffffffff: none in this chunk).
struct Cursor {
    start: Leg,
    knot: Leg,
    knot_step: u32,
    _pad: u32,
}

struct FilterBank {
    axis: array<StateVariable, 48>,
    anti_alias: array<StateVariable, 2>,
    sickness: array<StateVariable, 4>,
    spine: array<StateVariable, 6>,
    running_alpha: f32,
    dt: f32,
    decimation: u32,
    axis_sections: array<u32, 12>,
}

struct ScenarioState {
    z: array<f32, N_DOF>,
    v: array<f32, N_DOF>,
    axis_filter: array<array<f32, 2>, 48>,
    slow_filter: array<array<f32, 2>, 32>,
    sickness_filter: array<array<f32, 2>, 24>,
    spine_filter: array<array<f32, 2>, 6>,
    running_ms: array<f32, 12>,
    spine_peak: f32,
    step: u32,
}

struct ChunkInfo {
    steps: u32,
    slow_capacity: u32,
    n_scenarios: u32,
    row_width: u32,
    first_step: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> chunk: ChunkInfo;
// The filters and the models are read from uniform buffers: every invocation reads the same
// filter words, and scenarios are packed design point by design point, so the invocations of a
// workgroup mostly read the same model words. A uniform read at one address is one load for all
// (lavapipe loads storage lane by lane: ×2.5 throughput there). The uniform address space
// wants 16-byte array strides, which FilterBank and ModelCoeffs (the twin's layouts, declared
// above) do not have, so both are read as 32-bit words at their members' word offsets
// (tests/shader_layout.rs holds these equal to the structs' offsets).
const STATE_VARIABLE_WORDS: u32 = 6u;
const KC_WORDS: u32 = 3u;
const AXIS_TERM_WORDS: u32 = 4u;
const SLOW_TERM_WORDS: u32 = 2u;
const FILTERS_AXIS: u32 = 0u;
const FILTERS_ANTI_ALIAS: u32 = 288u;
const FILTERS_SICKNESS: u32 = 300u;
const FILTERS_SPINE: u32 = 324u;
const FILTERS_RUNNING_ALPHA: u32 = 360u;
const FILTERS_DT: u32 = 361u;
const FILTERS_DECIMATION: u32 = 362u;
const FILTERS_AXIS_SECTIONS: u32 = 363u;
const FILTERS_VEC4S: u32 = 94u;
const MODEL_GAIN: u32 = 0u;
const MODEL_KC: u32 = 324u;
const MODEL_TYRE_K: u32 = 756u;
const MODEL_TYRE_C: u32 = 760u;
const MODEL_AXIS_TERMS: u32 = 764u;
const MODEL_SICKNESS_TERMS: u32 = 908u;
const MODEL_AXIS_TERM_COUNT: u32 = 944u;
const MODEL_PITCH_LOAD: u32 = 956u;
const MODEL_STATIC_LOAD: u32 = 957u;
const MODEL_CORNER_LEVER: u32 = 961u;
const MODEL_CORNER_TRACK: u32 = 965u;
const MODEL_JOUNCE_TRAVEL: u32 = 969u;
const MODEL_REBOUND_TRAVEL: u32 = 973u;
const MODEL_JOUNCE_STOP_RATE: u32 = 977u;
const MODEL_JOUNCE_STOP_PROGRESSION: u32 = 981u;
const MODEL_REBOUND_STOP_RATE: u32 = 985u;
const MODEL_REBOUND_STOP_PROGRESSION: u32 = 989u;
const MODEL_DAMPER_ASYMMETRY: u32 = 993u;
const MODEL_UNILATERAL_TYRE: u32 = 997u;
const MODEL_SEAT_MOUNT_LEVER: u32 = 998u;
const MODEL_SEAT_MOUNT_TRACK: u32 = 999u;
const MODEL_SEAT_STOP_TRAVEL: u32 = 1000u;
const MODEL_SEAT_STOP_RATE: u32 = 1001u;
const MODEL_SEAT_STOP_PROGRESSION: u32 = 1002u;
const MODEL_SEAT_FRICTION: u32 = 1003u;
const MODEL_SEAT_FRICTION_SLOPE: u32 = 1004u;
const MODEL_WORDS: u32 = 1005u;
// 64 KiB, the least uniform binding every adapter offers: 16 models. A batch of more design
// points is compiled with `models` in read-only storage (src/solve/gpu.rs: integrate_source).
const MODELS_VEC4S: u32 = 4096u;

@group(0) @binding(1) var<uniform> filters: array<vec4<u32>, FILTERS_VEC4S>;
@group(0) @binding(2) var<uniform> models: array<vec4<u32>, MODELS_VEC4S>;
@group(0) @binding(3) var<storage, read> scenarios: array<ScenarioParams>;
@group(0) @binding(4) var<storage, read> cursors: array<Cursor>;
@group(0) @binding(5) var<storage, read> road: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> states: array<ScenarioState>;
@group(0) @binding(7) var<storage, read_write> accums: array<ChunkAccum>;
@group(0) @binding(8) var<storage, read_write> slow_out: array<f32>;

fn filter_word(w: u32) -> u32 {
    return filters[w / 4u][w % 4u];
}

fn filter_f32(w: u32) -> f32 {
    return bitcast<f32>(filter_word(w));
}

fn filter_state_variable(w: u32) -> StateVariable {
    return StateVariable(
        filter_f32(w), filter_f32(w + 1u), filter_f32(w + 2u), filter_f32(w + 3u), filter_f32(w + 4u), filter_f32(w + 5u)
    );
}

fn model_word(m: u32, w: u32) -> u32 {
    let at = m * MODEL_WORDS + w;
    return models[at / 4u][at % 4u];
}

fn model_f32(m: u32, w: u32) -> f32 {
    return bitcast<f32>(model_word(m, w));
}

fn model_kc(m: u32, entry: u32) -> KcEntry {
    let w = MODEL_KC + entry * KC_WORDS;
    return KcEntry(model_word(m, w), model_f32(m, w + 1u), model_f32(m, w + 2u));
}

fn model_axis_term(m: u32, entry: u32) -> AxisTerm {
    let w = MODEL_AXIS_TERMS + entry * AXIS_TERM_WORDS;
    return AxisTerm(model_word(m, w), model_f32(m, w + 1u), model_f32(m, w + 2u), model_f32(m, w + 3u));
}

fn model_sickness_term(m: u32, entry: u32) -> SlowTerm {
    let w = MODEL_SICKNESS_TERMS + entry * SLOW_TERM_WORDS;
    return SlowTerm(model_word(m, w), model_f32(m, w + 1u));
}

// A section's step returns its output and its next state; the caller stores the state back
// (WGSL pointers into module-scope arrays are avoided).
struct SectionStep {
    y: f32,
    state: array<f32, 2>,
}

// A state-variable section's step: its band-pass (s[0]) and low-pass (s[1]) integrators, each
// a·b + c in the order of the twin's f32 `mul_add` (unfused, so the bits are the twin's where
// the adapter does not fuse).
fn state_variable_step(q: StateVariable, s: array<f32, 2>, x: f32) -> SectionStep {
    let y = q.d * x + (q.c0 * s[0] + q.c1 * s[1]);
    let v = x - s[1];
    return SectionStep(y, array<f32, 2>((s[0] - q.e * s[0]) + q.g * v, (s[1] + q.g * s[0]) + q.b * v));
}

fn running_ms_step(running_ms: f32, alpha: f32, a: f32) -> f32 {
    return running_ms + alpha * (a * a - running_ms);
}

fn dose_step(sums: DoseSums, running_ms: f32, a: f32) -> DoseSums {
    let a2 = a * a;
    return DoseSums(sums.sum_sq + a2, sums.sum_q4 + a2 * a2, max(sums.peak, abs(a)), max(sums.max_running_ms, running_ms));
}

// The wheels' road inputs and the vehicle's longitudinal acceleration.
struct RoadInput {
    q: array<f32, 4>,
    qdot: array<f32, 4>,
    accel: f32,
}

fn road_sample(scn: ScenarioParams, index: u32, step: u32) -> vec4<f32> {
    return road[scn.road_offset + (index + step) % scn.road_len];
}

// Road elevation q and rate q̇ under each wheel at step k of the chunk: linear interpolation
// from an integer index plus a fraction, on the cursor's leg that step lies on.
fn road_input(scn: ScenarioParams, cursor: Cursor, k: u32) -> RoadInput {
    var leg = cursor.start;
    var steps = k;
    if (k >= cursor.knot_step) {
        leg = cursor.knot;
        steps = k - cursor.knot_step;
    }
    let j = f32(steps);
    let rear_pos = leg.rear_frac + j * leg.step_samples + j * j * leg.step_growth;
    let rear_whole = floor(rear_pos);
    let rear_frac = rear_pos - rear_whole;
    let rear_index = leg.rear_index + u32(rear_whole);
    let slope_scale = leg.slope_scale + j * leg.slope_growth;
    let front_pos = rear_frac + scn.front_offset_frac;
    let front_whole = floor(front_pos);
    let front_frac = front_pos - front_whole;
    let front_index = rear_index + scn.front_offset_index + u32(front_whole);
    let f0 = road_sample(scn, front_index, 0u);
    let f1 = road_sample(scn, front_index, 1u);
    let r0 = road_sample(scn, rear_index, 0u);
    let r1 = road_sample(scn, rear_index, 1u);
    var out: RoadInput;
    for (var w = 0u; w < N_WHEEL; w++) {
        var lo: f32;
        var hi: f32;
        var frac: f32;
        if (w < 2u) {
            lo = f0[w];
            hi = f1[w];
            frac = front_frac;
        } else {
            lo = r0[w];
            hi = r1[w];
            frac = rear_frac;
        }
        out.q[w] = scn.road_scale * (lo + frac * (hi - lo));
        out.qdot[w] = slope_scale * (hi - lo);
    }
    out.accel = leg.accel_m_s2;
    return out;
}

// What holds the car on the road, per wheel, from the state the step starts from, and the
// forces beyond the linear model's it puts on the car: the tyre's dynamic force and contact
// force (static load included, never below 0 where the tyre is unilateral), the pull of a
// linear tyre a unilateral one does not exert, the suspension travel (body corner minus
// wheel), how far past its stops it is, and the stops' and the damper asymmetry's force.
struct Holding {
    tyre_force: array<f32, 4>,
    contact_force: array<f32, 4>,
    tyre_release: array<f32, 4>,
    travel: array<f32, 4>,
    stop_depth: array<f32, 4>,
    suspension_force: array<f32, 4>,
    seat_travel: f32,
    seat_stop_depth: f32,
    seat_force: f32,
}

fn road_holding(m: u32, st: ptr<function, ScenarioState>, input: RoadInput) -> Holding {
    var out: Holding;
    let unilateral = model_f32(m, MODEL_UNILATERAL_TYRE);
    for (var w = 0u; w < N_WHEEL; w++) {
        let wheel = FIRST_WHEEL_DOF + w;
        let linear_force = model_f32(m, MODEL_TYRE_K + w) * (input.q[w] - (*st).z[wheel])
            + model_f32(m, MODEL_TYRE_C + w) * (input.qdot[w] - (*st).v[wheel]);
        let linear_contact = model_f32(m, MODEL_STATIC_LOAD + w) + linear_force;
        let release = unilateral * max(-linear_contact, 0.0);
        out.tyre_release[w] = release;
        out.tyre_force[w] = linear_force + release;
        out.contact_force[w] = linear_contact + release;
        let lever = model_f32(m, MODEL_CORNER_LEVER + w);
        let track = model_f32(m, MODEL_CORNER_TRACK + w);
        let corner = track * (*st).z[ROLL_DOF] + (lever * (*st).z[PITCH_DOF] + (*st).z[SPRUNG_Z_DOF]);
        let travel = corner - (*st).z[wheel];
        out.travel[w] = travel;
        let corner_rate = track * (*st).v[ROLL_DOF] + (lever * (*st).v[PITCH_DOF] + (*st).v[SPRUNG_Z_DOF]);
        let travel_rate = corner_rate - (*st).v[wheel];
        // At most one stop is engaged: one law, the jounce stop's pushing, the rebound's pulling.
        let jounce = max(-(travel + model_f32(m, MODEL_JOUNCE_TRAVEL + w)), 0.0);
        let rebound = max(travel - model_f32(m, MODEL_REBOUND_TRAVEL + w), 0.0);
        let depth = jounce + rebound;
        out.stop_depth[w] = depth;
        let engaged_jounce = jounce > 0.0;
        let rate = select(-model_f32(m, MODEL_REBOUND_STOP_RATE + w), model_f32(m, MODEL_JOUNCE_STOP_RATE + w), engaged_jounce);
        let progression = select(
            model_f32(m, MODEL_REBOUND_STOP_PROGRESSION + w),
            model_f32(m, MODEL_JOUNCE_STOP_PROGRESSION + w),
            engaged_jounce,
        );
        let stop_force = rate * depth * depth / (depth + progression);
        out.suspension_force[w] = -model_f32(m, MODEL_DAMPER_ASYMMETRY + w) * abs(travel_rate) + stop_force;
    }
    if (N_DOF > SEAT_FRAME_DOF) {
        seat_holding(m, st, &out);
    }
    return out;
}

// A suspension seat's travel, end stops and friction, from the state the step starts from:
// the stops' law is the bump stops', the friction F·tanh(ṡ/v0) opposes the travel's rate.
fn seat_holding(m: u32, st: ptr<function, ScenarioState>, out: ptr<function, Holding>) {
    // The frame is the last DOF (a runtime index: a rigid seat's arrays have no SEAT_FRAME_DOF).
    let frame = N_DOF - 1u;
    let lever = model_f32(m, MODEL_SEAT_MOUNT_LEVER);
    let track = model_f32(m, MODEL_SEAT_MOUNT_TRACK);
    let mount = track * (*st).z[ROLL_DOF] + (lever * (*st).z[PITCH_DOF] + (*st).z[SPRUNG_Z_DOF]);
    let mount_rate = track * (*st).v[ROLL_DOF] + (lever * (*st).v[PITCH_DOF] + (*st).v[SPRUNG_Z_DOF]);
    let travel = (*st).z[frame] - mount;
    let travel_rate = (*st).v[frame] - mount_rate;
    let stop_travel = model_f32(m, MODEL_SEAT_STOP_TRAVEL);
    let rate = model_f32(m, MODEL_SEAT_STOP_RATE);
    let jounce = max(-(travel + stop_travel), 0.0);
    let rebound = max(travel - stop_travel, 0.0);
    let depth = jounce + rebound;
    let stop_force = select(-rate, rate, jounce > 0.0) * depth * depth / (depth + model_f32(m, MODEL_SEAT_STOP_PROGRESSION));
    let slip = travel_rate * model_f32(m, MODEL_SEAT_FRICTION_SLOPE);
    (*out).seat_travel = travel;
    (*out).seat_stop_depth = depth;
    (*out).seat_force = stop_force - model_f32(m, MODEL_SEAT_FRICTION) * rational_tanh(slip);
}

fn rational_tanh(v: f32) -> f32 {
    let x = clamp(v, -TANH_CLAMP, TANH_CLAMP);
    let x2 = x * x;
    let p = ((((((TANH_P6 * x2 + TANH_P5) * x2 + TANH_P4) * x2 + TANH_P3) * x2 + TANH_P2) * x2 + TANH_P1) * x2 + TANH_P0);
    let q = (((TANH_Q3 * x2 + TANH_Q2) * x2 + TANH_Q1) * x2 + TANH_Q0);
    return x * p / q;
}

// One step's road holding added to the chunk's sums.
fn accumulate_holding(acc: ptr<function, ChunkAccum>, holding: Holding) {
    for (var w = 0u; w < N_WHEEL; w++) {
        let force = holding.tyre_force[w];
        let travel = holding.travel[w];
        (*acc).tyre_load_sum_sq[w] = force * force + (*acc).tyre_load_sum_sq[w];
        (*acc).travel_sum_sq[w] = travel * travel + (*acc).travel_sum_sq[w];
        (*acc).travel_peak[w] = max((*acc).travel_peak[w], abs(travel));
        (*acc).lift_off_steps[w] = (*acc).lift_off_steps[w] + select(1.0, 0.0, holding.contact_force[w] > 0.0);
        (*acc).stop_steps[w] = (*acc).stop_steps[w] + select(0.0, 1.0, holding.stop_depth[w] > 0.0);
    }
    let seat_travel = holding.seat_travel;
    (*acc).seat_travel_sum_sq = seat_travel * seat_travel + (*acc).seat_travel_sum_sq;
    (*acc).seat_travel_peak = max((*acc).seat_travel_peak, abs(seat_travel));
    (*acc).seat_stop_steps = (*acc).seat_stop_steps + select(0.0, 1.0, holding.seat_stop_depth > 0.0);
}

struct Motion {
    a: array<f32, N_DOF>,
    vel: array<f32, N_DOF>,
    z: array<f32, N_DOF>,
}

// One central-difference step with the damping on the left-hand side, in summed form:
// a_n = (M + CΔt/2)⁻¹ (F_n − K z_n − C v_n), v_{n+1} = v_n + a_n Δt, z_{n+1} = z_n + v_{n+1} Δt;
// the forces beyond the linear model's (`holding`) join F_n.
fn dynamics_step(m: u32, st: ptr<function, ScenarioState>, input: RoadInput, holding: Holding, dt: f32) -> Motion {
    var residual: array<f32, N_DOF>;
    var bounce = 0.0;
    var pitch = 0.0;
    var roll = 0.0;
    for (var w = 0u; w < N_WHEEL; w++) {
        let suspension = holding.suspension_force[w];
        residual[FIRST_WHEEL_DOF + w] = (model_f32(m, MODEL_TYRE_K + w) * input.q[w] + model_f32(m, MODEL_TYRE_C + w) * input.qdot[w])
            + (holding.tyre_release[w] - suspension);
        bounce += suspension;
        pitch = model_f32(m, MODEL_CORNER_LEVER + w) * suspension + pitch;
        roll = model_f32(m, MODEL_CORNER_TRACK + w) * suspension + roll;
    }
    if (N_DOF > SEAT_FRAME_DOF) {
        let seat = holding.seat_force;
        residual[N_DOF - 1u] = seat;
        bounce -= seat;
        pitch = -model_f32(m, MODEL_SEAT_MOUNT_LEVER) * seat + pitch;
        roll = -model_f32(m, MODEL_SEAT_MOUNT_TRACK) * seat + roll;
    }
    residual[SPRUNG_Z_DOF] = bounce;
    residual[PITCH_DOF] = model_f32(m, MODEL_PITCH_LOAD) * input.accel + pitch;
    residual[ROLL_DOF] = roll;
    for (var row = 0u; row < N_DOF; row++) {
        for (var e = 0u; e < ROW_NNZ; e++) {
            let ent = model_kc(m, row * ROW_NNZ + e);
            if (ent.col >= N_DOF) {
                break;
            }
            residual[row] = residual[row] - ent.k * (*st).z[ent.col] - ent.c * (*st).v[ent.col];
        }
    }
    var out: Motion;
    for (var i = 0u; i < N_DOF; i++) {
        var sum = 0.0;
        for (var j = 0u; j < N_DOF; j++) {
            sum += model_f32(m, MODEL_GAIN + i * N_DOF + j) * residual[j];
        }
        out.a[i] = sum;
    }
    for (var i = 0u; i < N_DOF; i++) {
        let v_next = (*st).v[i] + out.a[i] * dt;
        out.vel[i] = 0.5 * ((*st).v[i] + v_next);
        (*st).v[i] = v_next;
        out.z[i] = (*st).z[i];
        (*st).z[i] += v_next * dt;
    }
    return out;
}

// Every weighted channel from the step's motion (SIMULATED_AXES, then the floor): each channel's terms
// (accelerations, displacements z at the step's start, squared mean rates) in the model's
// AxisTerms (the padding after them skipped); the x axes add the vehicle's longitudinal
// acceleration.
fn iso_axes(m: u32, motion: Motion, accel: f32) -> array<f32, 12> {
    var out: array<f32, 12>;
    for (var i = 0u; i < N_AXIS_CHANNELS; i++) {
        var sum = 0.0;
        for (var t = 0u; t < AXIS_TERMS; t++) {
            if (t >= model_word(m, MODEL_AXIS_TERM_COUNT + i)) {
                break;
            }
            let term = model_axis_term(m, i * AXIS_TERMS + t);
            let rate = motion.vel[term.dof];
            sum += term.accel * motion.a[term.dof] + term.displacement * motion.z[term.dof] + term.rate_squared * (rate * rate);
        }
        out[i] = sum;
    }
    out[AXIS_SEAT_X] += accel;
    out[AXIS_BACK_X] += accel;
    out[AXIS_FEET_X] += accel;
    return out;
}

fn weight_axes(st: ptr<function, ScenarioState>, axes: array<f32, 12>) -> array<f32, 12> {
    var out: array<f32, 12>;
    for (var i = 0u; i < N_AXIS_CHANNELS; i++) {
        var y = axes[i];
        for (var s = 0u; s < SECTIONS; s++) {
            if (s >= filter_word(FILTERS_AXIS_SECTIONS + i)) {
                break;
            }
            let idx = i * SECTIONS + s;
            let step = state_variable_step(filter_state_variable(FILTERS_AXIS + idx * STATE_VARIABLE_WORDS), (*st).axis_filter[idx], y);
            (*st).axis_filter[idx] = step.state;
            y = step.y;
        }
        out[i] = y;
    }
    return out;
}

// ISO 2631-5 spinal response of the seat's vertical acceleration, and its peaks: the largest
// value of each positive half-cycle, returned as A^6 at the step the response falls back to
// <= 0 (0 at every other step).
fn spinal_response(st: ptr<function, ScenarioState>, seat_z: f32) -> f32 {
    var y = seat_z;
    for (var s = 0u; s < SPINE_SECTIONS; s++) {
        let step = state_variable_step(filter_state_variable(FILTERS_SPINE + s * STATE_VARIABLE_WORDS), (*st).spine_filter[s], y);
        (*st).spine_filter[s] = step.state;
        y = step.y;
    }
    let peak = (*st).spine_peak;
    let cube = peak * peak * peak;
    (*st).spine_peak = select(0.0, max(peak, y), y > 0.0);
    return select(cube * cube, 0.0, y > 0.0);
}

// The last channel, a suspension seat's frame, is left at 0 on a rigid seat.
fn slow_channels(st: ptr<function, ScenarioState>, motion: Motion, seat_x: f32) -> array<f32, 16> {
    var inputs: array<f32, 16>;
    for (var j = 0u; j < N_SEG; j++) {
        inputs[j] = motion.a[FIRST_SEGMENT_DOF + j];
    }
    inputs[SLOW_SPRUNG_Z] = motion.a[SPRUNG_Z_DOF];
    inputs[SLOW_PITCH] = motion.a[PITCH_DOF];
    inputs[SLOW_ROLL] = motion.a[ROLL_DOF];
    inputs[SLOW_SEAT_X] = seat_x;
    if (N_DOF > SEAT_FRAME_DOF) {
        inputs[SLOW_SEAT_FRAME] = motion.a[N_DOF - 1u];
    }
    var out: array<f32, 16>;
    for (var c = 0u; c < SLOW_CHANNELS; c++) {
        var y = inputs[c];
        for (var s = 0u; s < 2u; s++) {
            let idx = c * 2u + s;
            let step = state_variable_step(filter_state_variable(FILTERS_ANTI_ALIAS + s * STATE_VARIABLE_WORDS), (*st).slow_filter[idx], y);
            (*st).slow_filter[idx] = step.state;
            y = step.y;
        }
        out[c] = y;
    }
    return out;
}

// Wf weighting at the slow rate of the sickness channels, each channel's input the model's
// SlowTerms of the slow channels.
fn weight_sickness(st: ptr<function, ScenarioState>, m: u32, slow: array<f32, 16>) -> array<f32, 6> {
    var out: array<f32, 6>;
    for (var c = 0u; c < N_SICK; c++) {
        var y = 0.0;
        for (var t = 0u; t < AXIS_TERMS; t++) {
            let term = model_sickness_term(m, c * AXIS_TERMS + t);
            y += term.gain * slow[term.channel];
        }
        for (var s = 0u; s < SECTIONS; s++) {
            let idx = c * SECTIONS + s;
            let step = state_variable_step(filter_state_variable(FILTERS_SICKNESS + s * STATE_VARIABLE_WORDS), (*st).sickness_filter[idx], y);
            (*st).sickness_filter[idx] = step.state;
            y = step.y;
        }
        out[c] = y;
    }
    return out;
}

fn integrate_scenario(id: u32) {
    let scn = scenarios[id];
    let cursor = cursors[id];
    let m = scn.model;
    var st = states[id];
    var acc = ChunkAccum();
    if (chunk.first_step != 0u) {
        acc = accums[id];
    }
    let end = scn.n_settle + scn.n_measure;
    let slow_base = id * chunk.slow_capacity * N_SEG;
    var k = chunk.first_step;
    while (k < chunk.first_step + chunk.steps && st.step < end) {
        let input = road_input(scn, cursor, k);
        let measuring = st.step >= scn.n_settle;
        let holding = road_holding(m, &st, input);
        if (measuring) {
            accumulate_holding(&acc, holding);
        }
        let motion = dynamics_step(m, &st, input, holding, filter_f32(FILTERS_DT));
        let axes = iso_axes(m, motion, input.accel);
        let weighted = weight_axes(&st, axes);
        let spine_peak_6 = spinal_response(&st, axes[AXIS_SEAT_Z]);
        if (measuring) {
            acc.spine_peaks_6 += spine_peak_6;
        }
        for (var i = 0u; i < N_AXIS_CHANNELS; i++) {
            st.running_ms[i] = running_ms_step(st.running_ms[i], filter_f32(FILTERS_RUNNING_ALPHA), weighted[i]);
            if (measuring) {
                acc.axis[i] = dose_step(acc.axis[i], st.running_ms[i], weighted[i]);
            }
        }
        if (measuring) {
            for (var j = 0u; j < N_SEG; j++) {
                let a = motion.a[FIRST_SEGMENT_DOF + j];
                acc.segment_sum_sq[j] += a * a;
            }
            acc.steps += 1u;
        }
        let slow = slow_channels(&st, motion, axes[AXIS_SEAT_X]);
        if ((st.step + 1u) % filter_word(FILTERS_DECIMATION) == 0u) {
            let sick = weight_sickness(&st, m, slow);
            if (measuring) {
                for (var i = 0u; i < N_SICK; i++) {
                    acc.sickness_sum_sq[i] += sick[i] * sick[i];
                }
                let base = slow_base + acc.slow_samples * N_SEG;
                for (var j = 0u; j < N_SEG; j++) {
                    slow_out[base + j] = slow[j];
                }
                acc.slow_samples += 1u;
            }
        }
        st.step += 1u;
        acc.steps_taken += 1u;
        if (measuring && (st.step - scn.n_settle) % scn.ckpt_steps == 0u) {
            acc.sickness_ckpt_sum_sq = acc.sickness_sum_sq;
            acc.ckpt_hit = 1u;
        }
        k += 1u;
    }
    states[id] = st;
    accums[id] = acc;
}

// Invocations per workgroup, set by the host (src/solve/gpu.rs: DEFAULT_WORKGROUP_SIZE).
override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn integrate_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let id = gid.y * chunk.row_width + gid.x;
    if (id >= chunk.n_scenarios) {
        return;
    }
    integrate_scenario(id);
}
