// ridesweep: what both passes share, compiled before shaders/integrate.wgsl and
// shaders/accumulate.wgsl (WGSL has no includes): the channel counts and one chunk's sums.

// The simulated ISO axes, and the weighted channels: those axes, then the floor at the seat
// mount (src/solve/layout.rs: N_AXIS_CHANNELS).
const N_AXIS: u32 = 11u;
const N_AXIS_CHANNELS: u32 = 12u;
const N_SICK: u32 = 6u;
const N_SEG: u32 = 11u;
const N_WHEEL: u32 = 4u;

struct DoseSums {
    sum_sq: f32,
    sum_q4: f32,
    peak: f32,
    max_running_ms: f32,
}

struct ChunkAccum {
    axis: array<DoseSums, 12>,
    segment_sum_sq: array<f32, 11>,
    sickness_sum_sq: array<f32, 6>,
    sickness_ckpt_sum_sq: array<f32, 6>,
    spine_peaks_6: f32,
    tyre_load_sum_sq: array<f32, 4>,
    travel_sum_sq: array<f32, 4>,
    travel_peak: array<f32, 4>,
    lift_off_steps: array<f32, 4>,
    stop_steps: array<f32, 4>,
    seat_travel_sum_sq: f32,
    seat_travel_peak: f32,
    seat_stop_steps: f32,
    steps: u32,
    slow_samples: u32,
    ckpt_hit: u32,
    steps_taken: u32,
}

