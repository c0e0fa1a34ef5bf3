//! The `#[repr(C)]` structs the WGSL shader and its CPU twin share, written once over the
//! scalar `R`: f32 instances are the GPU buffers (bytemuck `Pod`), f64 instances the CPU
//! reference path. `tests/shader_layout.rs` holds them to the shader's declarations.

use bytemuck::{Pod, Zeroable};

use crate::dsp::filter::StateVariable;
use crate::dsp::real::{Arith, Real};
use crate::metrics::dose::DoseSums;
pub use crate::metrics::ride::{simulated_index, N_AXIS, N_SICK, SICKNESS_AXES, SIMULATED_AXES};
pub use crate::metrics::spine::SPINE_SECTIONS;
use crate::metrics::weighting::MAX_SECTIONS;
pub use crate::model::assembly::{N_DOF_SEATED, SEAT_FRAME as SEAT_FRAME_DOF};
pub use crate::model::{N_DOF, N_WHEEL};

/// Weighted channels: the simulated ISO axes ([`SIMULATED_AXES`]), then the floor at the seat
/// mount (vertical, Wk: the denominator of ISO 10326-1's SEAT).
pub const N_AXIS_CHANNELS: usize = N_AXIS + 1;
/// The floor's weighted channel.
pub const CHANNEL_FLOOR_Z: usize = N_AXIS;
/// Segments (DOFs 7..18) whose accelerations feed the organ PSDs.
pub const N_SEG: usize = 11;
/// The sprung mass's bounce DOF.
pub const SPRUNG_Z_DOF: usize = crate::model::assembly::SPRUNG_Z;
/// The sprung mass's pitch DOF.
pub const PITCH_DOF: usize = crate::model::assembly::PITCH;
/// The sprung mass's roll DOF.
pub const ROLL_DOF: usize = crate::model::assembly::ROLL;
/// The first of the four wheel DOFs (fr, fl, rr, rl).
pub const FIRST_WHEEL_DOF: usize = crate::model::assembly::FIRST_WHEEL;
/// The first of the driver's 11 segment DOFs.
pub const FIRST_SEGMENT_DOF: usize = crate::model::assembly::FIRST_SEGMENT;
/// Decimated ("slow") channels: the 11 segment accelerations, then sprung-mass bounce,
/// pitch and roll accelerations, the seat's fore-aft axis and a suspension seat's frame.
pub const N_SLOW: usize = 16;
/// Slow channel of the sprung mass's bounce acceleration.
pub const SLOW_SPRUNG_Z: usize = 11;
/// Slow channel of the sprung mass's pitch acceleration.
pub const SLOW_PITCH: usize = 12;
/// Slow channel of the sprung mass's roll acceleration.
pub const SLOW_ROLL: usize = 13;
/// Slow channel of the seat's fore-aft acceleration.
pub const SLOW_SEAT_X: usize = 14;
/// Slow channel of a suspension seat's frame acceleration (the last: a rigid seat's steps
/// skip it).
pub const SLOW_SEAT_FRAME: usize = 15;
/// The seat x and z axes' places in [`SIMULATED_AXES`] (and in the shader's axis array), and
/// those of the backrest's and the feet's x axes.
pub const AXIS_SEAT_X: usize = 0;
/// The seat's vertical axis in [`SIMULATED_AXES`].
pub const AXIS_SEAT_Z: usize = 2;
/// The backrest's fore-aft axis in [`SIMULATED_AXES`].
pub const AXIS_BACK_X: usize = 5;
/// The feet's fore-aft axis in [`SIMULATED_AXES`].
pub const AXIS_FEET_X: usize = 8;
/// Nonzeros of K and C kept per row (ELL layout). The densest rows (bounce, pitch, roll)
/// couple to themselves, each other, four wheels and the pelvis: 8. A fixed count makes every
/// loop of a step constant-trip, which shader compilers unroll (lavapipe also caps the
/// iterations of loops it cannot unroll at 65 535 per dispatch).
pub const ROW_NNZ: usize = 8;
/// Sections per comfort weighting (padded with identity sections).
pub const SECTIONS: usize = MAX_SECTIONS;

/// One nonzero of a row of K and C (same pattern: every link has both). A row's padding
/// comes after its nonzeros, with k = c = 0 and col = [`N_DOF`]: the shader stops at the first,
/// the CPU twin (summing rows in blocks) skips each.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KcEntry<R> {
    /// The DOF this entry couples its row to ([`N_DOF`] in padding).
    pub col: u32,
    /// Stiffness (N/m or N·m/rad).
    pub k: R,
    /// Damping (N·s/m or N·m·s/rad).
    pub c: R,
}

/// One DOF's part in an ISO axis ([`MotionTerm`](crate::metrics::axes::MotionTerm)): the
/// axis adds accel·z̈ + displacement·z + rate_squared·ż² of DOF `dof`. Unused slots have
/// dof 0 and zero gains.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisTerm<R> {
    /// The DOF whose motion the axis reads.
    pub dof: u32,
    /// Gain on its acceleration.
    pub accel: R,
    /// Gain on its displacement.
    pub displacement: R,
    /// Gain on its squared velocity.
    pub rate_squared: R,
}

/// One slow channel's part in a sickness channel's input: `gain·slow[channel]`. Unused slots
/// have channel 0 and gain 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlowTerm<R> {
    /// The slow channel read.
    pub channel: u32,
    /// Its gain.
    pub gain: R,
}

/// Terms per axis and per sickness channel.
pub const AXIS_TERMS: usize = crate::metrics::axes::MAX_AXIS_TERMS;

/// The coefficients of one parameter set for one time step, for a model of `D` DOFs
/// ([`N_DOF`] on a rigid seat, [`N_DOF_SEATED`] with a suspension seat's frame).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelCoeffs<R, const D: usize = N_DOF> {
    /// (M + C·Δt/2)⁻¹, row by row (1/kg).
    pub gain: [[R; D]; D],
    /// Nonzeros of K (N/m) and C (N·s/m), `ROW_NNZ` per row.
    pub kc: [[KcEntry<R>; ROW_NNZ]; D],
    /// Tyre stiffness per wheel (N/m): the road force is k_t·q + c_t·q̇ on the wheel DOF.
    pub tyre_k: [R; N_WHEEL],
    /// Tyre damping per wheel (N·s/m).
    pub tyre_c: [R; N_WHEEL],
    /// Each weighted channel's linear form in the motion, `AXIS_TERMS` per channel in
    /// [`N_AXIS_CHANNELS`] order (the x axes also add the longitudinal acceleration).
    pub axis_terms: [AxisTerm<R>; N_AXIS_CHANNELS * AXIS_TERMS],
    /// Each sickness channel's input from the slow channels, `AXIS_TERMS` per channel in
    /// [`SICKNESS_AXES`] order.
    pub sickness_terms: [SlowTerm<R>; N_SICK * AXIS_TERMS],
    /// Terms each axis uses before its padding (the step skips those).
    pub axis_term_count: [u32; N_AXIS_CHANNELS],
    /// Pitch moment per unit longitudinal acceleration (kg·m): Σ m·height above the road of
    /// the sprung mass and the driver on it, so dv/dt < 0 (braking) pitches the nose down.
    pub pitch_load: R,
    /// Static tyre load per wheel (N): a tyre's contact force is this plus its dynamic force.
    pub static_load: [R; N_WHEEL],
    /// Pitch and roll levers of the body corner above each wheel (m): suspension travel is
    /// z_r + lever·α + track·β − z_wheel.
    pub corner_lever: [R; N_WHEEL],
    /// Roll lever (half-track, m) of the body corner above each wheel.
    pub corner_track: [R; N_WHEEL],
    /// Travel from static to each wheel's jounce and rebound stop (m, both positive).
    pub jounce_travel: [R; N_WHEEL],
    /// Travel from static to each wheel's rebound stop (m, positive).
    pub rebound_travel: [R; N_WHEEL],
    /// Each stop's law k·δ²/(δ + δ0): k (N/m; 0 where the stops are off) and δ0 (m).
    pub jounce_stop_rate: [R; N_WHEEL],
    /// δ0 of each jounce stop (m).
    pub jounce_stop_progression: [R; N_WHEEL],
    /// k of each rebound stop (N/m; 0 where the stops are off).
    pub rebound_stop_rate: [R; N_WHEEL],
    /// δ0 of each rebound stop (m).
    pub rebound_stop_progression: [R; N_WHEEL],
    /// c·asymmetry of each damper (N·s/m): it adds −c·asymmetry·|ṡ| to the linear damper's
    /// force, giving c·(1 + asymmetry) in rebound and c·(1 − asymmetry) in compression.
    pub damper_asymmetry: [R; N_WHEEL],
    /// 1 where a tyre can only push (it leaves the road), 0 for the linear tyre.
    pub unilateral_tyre: R,
    /// Pitch lever g of the seat mount z_r + g·α − h·β (m; the frame's DOF exists only when
    /// `D` > [`SEAT_FRAME_DOF`], and the seat's terms are read only then).
    pub seat_mount_lever: R,
    /// Roll lever −h of the seat mount (m).
    pub seat_mount_track: R,
    /// Travel from static to either end stop of the seat, stroke/2 (m).
    pub seat_stop_travel: R,
    /// k of the seat's end-stop law k·δ²/(δ + δ0) (N/m; 0 where the stops are off).
    pub seat_stop_rate: R,
    /// δ0 of the seat's end stops (m).
    pub seat_stop_progression: R,
    /// Coulomb friction F of F·tanh(ṡ/v0) on the seat's travel rate (N).
    pub seat_friction: R,
    /// 1/v0 of the friction's smoothing (s/m).
    pub seat_friction_slope: R,
}

/// What one scenario is: which model, which road, how long, how fast.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScenarioParams<R> {
    /// Index of this scenario's [`ModelCoeffs`] in the model buffer.
    pub model: u32,
    /// First sample of this scenario's road in the shared road buffer.
    pub road_offset: u32,
    /// Samples in the road buffer (read modulo this length; a ride stays inside it).
    pub road_len: u32,
    /// Steps simulated before measurement starts (filters and transients settle).
    pub n_settle: u32,
    /// Measured steps.
    pub n_measure: u32,
    /// Measured steps between MSDV checkpoints.
    pub ckpt_steps: u32,
    /// Whole samples from the rear axle to the front axle.
    pub front_offset_index: u32,
    /// Padding to a 16-byte multiple.
    pub _pad: u32,
    /// sqrt(G_d(n0) / G_ref): the stored unit road times this is the class road.
    pub road_scale: R,
    /// Fraction of a sample from the rear axle to the front axle.
    pub front_offset_frac: R,
}

/// A stretch of constant acceleration `accel_m_s2` within a chunk, from its first step j = 0:
/// the rear axle is at `rear_index + rear_frac + j·step_samples + j²·step_growth` samples and a sample
/// difference becomes a rate by `slope_scale + j·slope_growth` (road_scale·v/Δx, 1/s).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Leg<R> {
    /// Whole road sample behind the rear axle at j = 0.
    pub rear_index: u32,
    /// Fraction of a sample past `rear_index` at j = 0.
    pub rear_frac: R,
    /// v·Δt/Δx at j = 0: the samples travelled per step.
    pub step_samples: R,
    /// ½a·Δt²/Δx: the growth of the samples travelled per step.
    pub step_growth: R,
    /// road_scale·v/Δx at j = 0 (1/s).
    pub slope_scale: R,
    /// road_scale·a·Δt/Δx.
    pub slope_growth: R,
    /// The vehicle's longitudinal acceleration a (m/s²).
    pub accel_m_s2: R,
}

/// How the rear axle moves during a chunk (written by the host each chunk, in f64 there, so
/// no position is ever an absolute f32 coordinate): `start` from the chunk's first step, and
/// `knot` from step `knot_step` on, where a speed profile changes its acceleration
/// (`u32::MAX`: it does not in this chunk).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cursor<R> {
    /// The leg from the chunk's first step.
    pub start: Leg<R>,
    /// The leg from `knot_step` on.
    pub knot: Leg<R>,
    /// Step of the chunk where `knot` takes over (`u32::MAX`: none).
    pub knot_step: u32,
    /// Padding to a 16-byte multiple.
    pub _pad: u32,
}

/// The filters, designed in f64 on the host for the solver's time step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterBank<R> {
    /// Comfort weighting of each weighted channel, `SECTIONS` sections each.
    pub axis: [StateVariable<R>; N_AXIS_CHANNELS * SECTIONS],
    /// Anti-alias low-pass before decimation (4th-order Butterworth).
    pub anti_alias: [StateVariable<R>; 2],
    /// Wf at the decimated rate.
    pub sickness: [StateVariable<R>; SECTIONS],
    /// ISO 2631-5 seat-to-spine transfer function at the solver's rate.
    pub spine: [StateVariable<R>; SPINE_SECTIONS],
    /// Running-RMS smoothing per step, 1 − e^(−Δt/τ).
    pub running_alpha: R,
    /// Time step Δt (s).
    pub dt: R,
    /// Decimation factor to the slow rate.
    pub decimation: u32,
    /// Sections of each axis's weighting before its identity padding (the step skips those).
    pub axis_sections: [u32; N_AXIS_CHANNELS],
}

/// Everything that evolves along one ride of a model of `D` DOFs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioState<R, const D: usize = N_DOF> {
    /// Displacements from static equilibrium (m, rad).
    pub z: [R; D],
    /// Backward-difference velocities (z_n − z_{n−1})/Δt (m/s, rad/s).
    pub v: [R; D],
    /// State of each axis's weighting sections.
    pub axis_filter: [[R; 2]; N_AXIS_CHANNELS * SECTIONS],
    /// State of the anti-alias sections of each slow channel.
    pub slow_filter: [[R; 2]; N_SLOW * 2],
    /// State of each sickness channel's Wf sections.
    pub sickness_filter: [[R; 2]; N_SICK * SECTIONS],
    /// State of the ISO 2631-5 spine sections.
    pub spine_filter: [[R; 2]; SPINE_SECTIONS],
    /// Running mean square of each weighted axis (m²/s⁴).
    pub running_ms: [R; N_AXIS_CHANNELS],
    /// The largest spinal response of the positive half-cycle under way (0 between them, m/s²).
    pub spine_peak: R,
    /// Steps taken, settling included.
    pub step: u32,
}

/// What one chunk measured, per scenario (reset at the start of every chunk, so f32 partial
/// sums stay short; the host folds them into f64).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkAccum<R> {
    /// Σ of each weighted channel's dose sums in this chunk.
    pub axis: [DoseSums<R>; N_AXIS_CHANNELS],
    /// Σ a² of each segment's unweighted acceleration (m²/s⁴).
    pub segment_sum_sq: [R; N_SEG],
    /// Σ a_wf² of each sickness channel, at the slow rate.
    pub sickness_sum_sq: [R; N_SICK],
    /// `sickness_sum_sq` as it was at the checkpoint inside this chunk, if any.
    pub sickness_ckpt_sum_sq: [R; N_SICK],
    /// Σ A⁶ of the spinal response's positive peaks that closed while measuring (m⁶/s¹²).
    pub spine_peaks_6: R,
    /// Σ F² of each tyre's dynamic force (N²).
    pub tyre_load_sum_sq: [R; N_WHEEL],
    /// Σ s² of each suspension's travel from static (m²).
    pub travel_sum_sq: [R; N_WHEEL],
    /// Largest |s| of each suspension's travel (m).
    pub travel_peak: [R; N_WHEEL],
    /// Measured steps in which each tyre's contact force is not positive (as a float, one per
    /// lane; exact far beyond a chunk's steps).
    pub lift_off_steps: [R; N_WHEEL],
    /// Measured steps in which each suspension's travel is past a stop (as `lift_off_steps`).
    pub stop_steps: [R; N_WHEEL],
    /// Σ s² of the suspension seat's travel from static (m²; 0 on a rigid seat).
    pub seat_travel_sum_sq: R,
    /// Largest |s| of the seat's travel (m).
    pub seat_travel_peak: R,
    /// Measured steps in which the seat's travel is past an end stop.
    pub seat_stop_steps: R,
    /// Measured steps in this chunk.
    pub steps: u32,
    /// Slow samples written to the organ output in this chunk.
    pub slow_samples: u32,
    /// 1 when a checkpoint fell inside this chunk.
    pub ckpt_hit: u32,
    /// Steps taken in this chunk, settling included (the host checks it: a driver that cut a
    /// dispatch short is an error, not a shorter ride).
    pub steps_taken: u32,
}

/// Per-dispatch constants (a uniform buffer on the GPU: 32 bytes). A chunk may be advanced
/// in several dispatches ("slices"), each continuing the chunk's partial sums.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct ChunkInfo {
    /// Steps to advance in this dispatch.
    pub steps: u32,
    /// Slow samples per scenario the organ output holds.
    pub slow_capacity: u32,
    /// Scenarios in this dispatch.
    pub n_scenarios: u32,
    /// Invocations per row of the 2-D dispatch grid (the GPU integrator sets it).
    pub row_width: u32,
    /// Step of the chunk this dispatch starts at (0: reset the chunk's partial sums).
    pub first_step: u32,
    /// Padding to a 32-byte uniform.
    pub _pad0: u32,
    /// Padding to a 32-byte uniform.
    pub _pad1: u32,
    /// Padding to a 32-byte uniform.
    pub _pad2: u32,
}

/// A compensated sum: every addition is an error-free TwoSum followed by renormalisation,
/// so |lo| ≤ ½ ulp(hi) and `hi` alone is the exact sum rounded once. The device keeps f32
/// totals over hours of steps this way (no f64 needed); the host reads `hi` where one
/// rounding is enough.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pair<R> {
    /// The sum rounded once.
    pub hi: R,
    /// The rounding error `hi` leaves out.
    pub lo: R,
}

/// `p + x`, compensated (Knuth's TwoSum, then Fast2Sum to renormalise; `pair_add` in WGSL).
#[inline(always)]
pub(crate) fn pair_add<R: Arith>(p: Pair<R>, x: R) -> Pair<R> {
    let s = p.hi + x;
    let b = s - p.hi;
    let err = (p.hi - (s - b)) + (x - b);
    let lo = p.lo + err;
    let hi = s + lo;
    Pair { hi, lo: lo - (hi - s) }
}

impl<R: Real> Pair<R> {
    pub(crate) fn value(&self) -> f64 {
        self.hi.to_f64() + self.lo.to_f64()
    }
}

/// One weighted channel's ride totals (the ride-long form of [`DoseSums`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DoseTotals<R> {
    /// Σ a_w² over the measured steps (m²/s⁴).
    pub sum_sq: Pair<R>,
    /// Σ a_w⁴ over the measured steps (m⁴/s⁸), for the VDV.
    pub sum_q4: Pair<R>,
    /// Largest |a_w| (m/s²).
    pub peak: R,
    /// Largest running mean square (m²/s⁴), for the MTVV.
    pub max_running_ms: R,
}

/// One ride's totals, kept where the ride is integrated (device memory on the GPU) and read
/// back once at its end: chunk sums folded in by `fold_chunk`, the ring of slow samples and
/// the Welch segments accumulated so far by `accumulate_spectra`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideSums<R> {
    /// Ride totals of each weighted channel.
    pub axis: [DoseTotals<R>; N_AXIS_CHANNELS],
    /// Σ a² of each segment's unweighted acceleration (m²/s⁴).
    pub segment_sum_sq: [Pair<R>; N_SEG],
    /// Σ a_wf² of each sickness channel at the slow rate.
    pub sickness_sum_sq: [Pair<R>; N_SICK],
    /// Σ A⁶ of the spinal response's positive peaks (m⁶/s¹²).
    pub spine_peaks_6: Pair<R>,
    /// Σ F² of each tyre's dynamic force (N²).
    pub tyre_load_sum_sq: [Pair<R>; N_WHEEL],
    /// Σ s² of each suspension's travel from static (m²).
    pub travel_sum_sq: [Pair<R>; N_WHEEL],
    /// Largest |s| of each suspension's travel (m).
    pub travel_peak: [R; N_WHEEL],
    /// Measured steps with each tyre off the road.
    pub lift_off_steps: [Pair<R>; N_WHEEL],
    /// Measured steps with each suspension past a stop.
    pub stop_steps: [Pair<R>; N_WHEEL],
    /// Σ s² of the suspension seat's travel from static (m²).
    pub seat_travel_sum_sq: Pair<R>,
    /// Largest |s| of the seat's travel (m).
    pub seat_travel_peak: R,
    /// Measured steps with the seat past an end stop.
    pub seat_stop_steps: Pair<R>,
    /// Measured steps.
    pub steps: u32,
    /// Steps taken, settling included (the host checks it against the ride's length).
    pub steps_taken: u32,
    /// Slow samples appended to the ride's ring.
    pub slow_written: u32,
    /// Welch segments accumulated into the PSD sums.
    pub segments: u32,
    /// MSDV checkpoints recorded.
    pub checkpoints: u32,
}

/// The PSD bins one segment channel keeps: `count` bins from `first` (the bins of the organ
/// bands on that channel, or DC up to the bands' top when the spectra are kept), stored at
/// `offset` among a scenario's bins.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct BinRange {
    /// First bin kept.
    pub first: u32,
    /// Bins kept.
    pub count: u32,
    /// Where the channel's bins start among the scenario's.
    pub offset: u32,
    /// Padding to 16 bytes.
    pub _pad: u32,
}

impl BinRange {
    /// Ranges of `first..=last` bins per channel (`None`: none kept), laid out one after another.
    pub(crate) fn layout(spans: [Option<(u32, u32)>; N_SEG]) -> [BinRange; N_SEG] {
        let mut offset = 0;
        spans.map(|span| {
            let (first, count) = span.map_or((0, 0), |(first, last)| (first, last + 1 - first));
            let range = BinRange { first, count, offset, _pad: 0 };
            offset += count;
            range
        })
    }
}

/// Constants of the accumulate pass (a uniform buffer on the GPU: 48 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct AccumulateInfo {
    /// Scenarios in this pass.
    pub n_scenarios: u32,
    /// Workgroups per row of the 2-D dispatch grid (one workgroup per scenario).
    pub row_width: u32,
    /// Slow samples per scenario the chunk's organ output holds.
    pub slow_capacity: u32,
    /// Welch segment length (a power of two); segments overlap by half.
    pub nperseg: u32,
    /// nperseg / 2: the complex FFT's length (two real samples per complex point) and the hop.
    pub half: u32,
    /// log2(half): the FFT's stages.
    pub log2_half: u32,
    /// Slow samples each channel's ring holds: one segment plus one chunk.
    pub ring_len: u32,
    /// PSD bins one scenario keeps, all channels ([`BinRange`]).
    pub bins: u32,
    /// Checkpoints each ride may record.
    pub ckpt_capacity: u32,
    /// Padding to a 48-byte uniform.
    pub _pad0: u32,
    /// Padding to a 48-byte uniform.
    pub _pad1: u32,
    /// Padding to a 48-byte uniform.
    pub _pad2: u32,
}

impl AccumulateInfo {
    pub(crate) fn new(
        n_scenarios: usize,
        slow_capacity: u32,
        nperseg: usize,
        ranges: &[BinRange; N_SEG],
        ckpt_capacity: u32,
    ) -> Self {
        assert!(nperseg.is_power_of_two() && nperseg >= 4, "Welch segments of 2^k ≥ 4 samples");
        assert!(ranges.iter().all(|r| r.first + r.count <= nperseg as u32 / 2 + 1), "bins beyond Nyquist");
        let half = nperseg as u32 / 2;
        AccumulateInfo {
            n_scenarios: n_scenarios as u32,
            row_width: n_scenarios as u32,
            slow_capacity,
            nperseg: nperseg as u32,
            half,
            log2_half: half.trailing_zeros(),
            ring_len: nperseg as u32 + slow_capacity,
            bins: ranges.iter().map(|r| r.count).sum(),
            ckpt_capacity,
            ..Default::default()
        }
    }

    /// Ring samples of one scenario (all channels).
    pub(crate) fn ring_per_scenario(&self) -> usize {
        N_SEG * self.ring_len as usize
    }

    /// PSD bins of one scenario (all channels); the device holds a `hi` and a `lo` of each.
    pub(crate) fn bins_per_scenario(&self) -> usize {
        self.bins as usize
    }

    /// Checkpoint sums of one scenario.
    pub(crate) fn ckpts_per_scenario(&self) -> usize {
        N_SICK * self.ckpt_capacity as usize
    }
}

macro_rules! zeroable_and_pod_f32 {
    ($($t:ident),*) => {$(
        // SAFETY: zero is a valid value of every field (integers and floats).
        unsafe impl<R: Arith> Zeroable for $t<R> {}
        // SAFETY: with R = f32 every field is a 4-byte scalar or an array of them, so repr(C)
        // inserts no padding; every bit pattern is a valid u32/f32. Sizes are checked against
        // the WGSL layout in tests/shader_layout.rs.
        unsafe impl Pod for $t<f32> {}
    )*};
}

zeroable_and_pod_f32!(
    KcEntry,
    AxisTerm,
    SlowTerm,
    ScenarioParams,
    Leg,
    Cursor,
    FilterBank,
    ChunkAccum,
    Pair,
    DoseTotals,
    RideSums
);

macro_rules! zeroable_and_pod_f32_dof {
    ($($t:ident),*) => {$(
        // SAFETY: as `zeroable_and_pod_f32`, for every DOF count.
        unsafe impl<R: Arith, const D: usize> Zeroable for $t<R, D> {}
        // SAFETY: as `zeroable_and_pod_f32`, for every DOF count.
        unsafe impl<const D: usize> Pod for $t<f32, D> {}
    )*};
}

zeroable_and_pod_f32_dof!(ModelCoeffs, ScenarioState);

impl<R: Arith, const D: usize> ScenarioState<R, D> {
    pub(crate) fn zeroed() -> Self {
        Zeroable::zeroed()
    }
}

impl<R: Arith> ChunkAccum<R> {
    pub(crate) fn zeroed() -> Self {
        Zeroable::zeroed()
    }
}

impl<R: Arith> RideSums<R> {
    pub(crate) fn zeroed() -> Self {
        Zeroable::zeroed()
    }
}

impl ScenarioParams<f64> {
    /// The same parameters at the solver's precision.
    pub fn cast<R: Arith>(&self) -> ScenarioParams<R> {
        ScenarioParams {
            model: self.model,
            road_offset: self.road_offset,
            road_len: self.road_len,
            n_settle: self.n_settle,
            n_measure: self.n_measure,
            ckpt_steps: self.ckpt_steps,
            front_offset_index: self.front_offset_index,
            _pad: 0,
            road_scale: R::from_f64(self.road_scale),
            front_offset_frac: R::from_f64(self.front_offset_frac),
        }
    }
}

impl<const D: usize> ModelCoeffs<f64, D> {
    /// The same coefficients at the solver's precision (rounded once).
    pub fn cast<R: Arith>(&self) -> ModelCoeffs<R, D> {
        ModelCoeffs::zip_map([self], |[x]| R::from_f64(x))
    }
}

impl FilterBank<f64> {
    /// The same filters at the solver's precision (designed in f64, rounded once).
    pub fn cast<R: Arith>(&self) -> FilterBank<R> {
        FilterBank {
            axis: self.axis.map(|b| b.cast()),
            anti_alias: self.anti_alias.map(|b| b.cast()),
            sickness: self.sickness.map(|b| b.cast()),
            spine: self.spine.map(|b| b.cast()),
            running_alpha: R::from_f64(self.running_alpha),
            dt: R::from_f64(self.dt),
            decimation: self.decimation,
            axis_sections: self.axis_sections,
        }
    }
}

impl<const D: usize> ScenarioState<f64, D> {
    /// The state at the solver's precision.
    pub fn cast<R: Arith>(&self) -> ScenarioState<R, D> {
        ScenarioState::zip_map([self], |[x]| R::from_f64(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::SEGMENTS;

    #[test]
    fn channel_indices_name_the_segments_they_claim() {
        assert_eq!(crate::model::DOF_NAMES[FIRST_SEGMENT_DOF], SEGMENTS[0]);
    }
}
