// ridesweep: the accumulate pass after every chunk, one workgroup per scenario. It folds the
// chunk's sums into the ride's totals, appends the chunk's slow samples to the ride's ring and
// adds each Welch segment the ring completes (Hann window, 50 % overlap) to the ride's PSD
// sums, so a ride's samples never leave the device and the host reads its totals once. The
// twin of src/solve/accumulate.rs: the same stages with the same names, over the same structs
// (src/solve/layout.rs; tests/shader_layout.rs holds the layouts equal). The host compiles it
// after shaders/common.wgsl, which declares what both passes share.

// Invocations per workgroup (64: on lavapipe, where a barrier costs a switch per 8 lanes, it
// spent 30 % less CPU than 256 for the same work), and the largest complex FFT the workgroup
// holds: 2048 points of vec2<f32> are the 16 KiB of workgroup memory every adapter offers, a
// 4096-sample real segment (0.05 Hz at 200 Hz).
const WORKGROUP: u32 = 64u;
const MAX_HALF: u32 = 2048u;
// Butterflies per invocation per stage: MAX_HALF / 2 / WORKGROUP.
const BUTTERFLIES: u32 = 16u;

struct Pair {
    hi: f32,
    lo: f32,
}

struct DoseTotals {
    sum_sq: Pair,
    sum_q4: Pair,
    peak: f32,
    max_running_ms: f32,
}

struct RideSums {
    axis: array<DoseTotals, 12>,
    segment_sum_sq: array<Pair, 11>,
    sickness_sum_sq: array<Pair, 6>,
    spine_peaks_6: Pair,
    tyre_load_sum_sq: array<Pair, 4>,
    travel_sum_sq: array<Pair, 4>,
    travel_peak: array<f32, 4>,
    lift_off_steps: array<Pair, 4>,
    stop_steps: array<Pair, 4>,
    seat_travel_sum_sq: Pair,
    seat_travel_peak: f32,
    seat_stop_steps: Pair,
    steps: u32,
    steps_taken: u32,
    slow_written: u32,
    segments: u32,
    checkpoints: u32,
}

struct BinRange {
    first: u32,
    count: u32,
    offset: u32,
    _pad: u32,
}

struct AccumulateInfo {
    n_scenarios: u32,
    row_width: u32,
    slow_capacity: u32,
    nperseg: u32,
    half: u32,
    log2_half: u32,
    ring_len: u32,
    bins: u32,
    ckpt_capacity: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> info: AccumulateInfo;
// The Hann window (nperseg values), then e^(−2πik/nperseg) for k = 0..=half as (re, im):
// designed in f64 on the host, rounded once.
@group(0) @binding(1) var<storage, read> tables: array<f32>;
// The bins each segment channel keeps (the organ bands on it), and where among a scenario's.
@group(0) @binding(2) var<storage, read> bins: array<BinRange, 11>;
@group(0) @binding(3) var<storage, read> accums: array<ChunkAccum>;
@group(0) @binding(4) var<storage, read> slow_out: array<f32>;
@group(0) @binding(5) var<storage, read_write> ring: array<f32>;
@group(0) @binding(6) var<storage, read_write> rides: array<RideSums>;
@group(0) @binding(7) var<storage, read_write> ckpt_sums: array<Pair>;
// Every scenario's PSD sums `hi`, then every `lo` (the host reads the first half only).
@group(0) @binding(8) var<storage, read_write> psd: array<f32>;

var<workgroup> spectrum: array<vec2<f32>, MAX_HALF>;
// The ride's slow samples written and segments done before this chunk, and the chunk's new
// samples: read by one invocation, shared uniformly.
var<workgroup> ride_head: vec3<u32>;

// Knuth's TwoSum, then Fast2Sum to renormalise: hi is the exact sum rounded once.
fn pair_add(p: Pair, x: f32) -> Pair {
    let s = p.hi + x;
    let b = s - p.hi;
    let err = (p.hi - (s - b)) + (x - b);
    let lo = p.lo + err;
    let hi = s + lo;
    return Pair(hi, lo - (hi - s));
}

fn twiddle(k: u32) -> vec2<f32> {
    let at = info.nperseg + 2u * k;
    return vec2<f32>(tables[at], tables[at + 1u]);
}

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

fn fold_chunk(id: u32) {
    let acc = accums[id];
    var ride = rides[id];
    if (acc.ckpt_hit != 0u && ride.checkpoints < info.ckpt_capacity) {
        let base = (id * info.ckpt_capacity + ride.checkpoints) * N_SICK;
        for (var i = 0u; i < N_SICK; i++) {
            ckpt_sums[base + i] = pair_add(ride.sickness_sum_sq[i], acc.sickness_ckpt_sum_sq[i]);
        }
        ride.checkpoints += 1u;
    }
    for (var i = 0u; i < N_AXIS_CHANNELS; i++) {
        ride.axis[i].sum_sq = pair_add(ride.axis[i].sum_sq, acc.axis[i].sum_sq);
        ride.axis[i].sum_q4 = pair_add(ride.axis[i].sum_q4, acc.axis[i].sum_q4);
        ride.axis[i].peak = max(ride.axis[i].peak, acc.axis[i].peak);
        ride.axis[i].max_running_ms = max(ride.axis[i].max_running_ms, acc.axis[i].max_running_ms);
    }
    for (var j = 0u; j < N_SEG; j++) {
        ride.segment_sum_sq[j] = pair_add(ride.segment_sum_sq[j], acc.segment_sum_sq[j]);
    }
    for (var i = 0u; i < N_SICK; i++) {
        ride.sickness_sum_sq[i] = pair_add(ride.sickness_sum_sq[i], acc.sickness_sum_sq[i]);
    }
    ride.spine_peaks_6 = pair_add(ride.spine_peaks_6, acc.spine_peaks_6);
    for (var w = 0u; w < N_WHEEL; w++) {
        ride.tyre_load_sum_sq[w] = pair_add(ride.tyre_load_sum_sq[w], acc.tyre_load_sum_sq[w]);
        ride.travel_sum_sq[w] = pair_add(ride.travel_sum_sq[w], acc.travel_sum_sq[w]);
        ride.travel_peak[w] = max(ride.travel_peak[w], acc.travel_peak[w]);
        ride.lift_off_steps[w] = pair_add(ride.lift_off_steps[w], acc.lift_off_steps[w]);
        ride.stop_steps[w] = pair_add(ride.stop_steps[w], acc.stop_steps[w]);
    }
    ride.seat_travel_sum_sq = pair_add(ride.seat_travel_sum_sq, acc.seat_travel_sum_sq);
    ride.seat_travel_peak = max(ride.seat_travel_peak, acc.seat_travel_peak);
    ride.seat_stop_steps = pair_add(ride.seat_stop_steps, acc.seat_stop_steps);
    ride.steps += acc.steps;
    ride.steps_taken += acc.steps_taken;
    rides[id] = ride;
}

// The chunk's `count` slow samples (interleaved by channel) go to the channels' rings after
// the `written` the ride holds; the workgroup's invocations share the copy.
fn append_slow(id: u32, lid: u32, count: u32, written: u32) {
    let slow_base = id * info.slow_capacity * N_SEG;
    let ring_base = id * N_SEG * info.ring_len;
    for (var e = lid; e < count * N_SEG; e += WORKGROUP) {
        let i = e / N_SEG;
        let c = e % N_SEG;
        ring[ring_base + c * info.ring_len + (written + i) % info.ring_len] = slow_out[slow_base + e];
    }
}

// The periodogram |X_k|² of the channel's segment that starts at slow sample `start`, added
// to its kept bins. The real segment x is packed as z_n = x_2n + i x_2n+1 (half points),
// transformed by a radix-2 Stockham FFT in workgroup memory, and unpacked per bin:
// X_k = E_k + e^(−2πik/N) O_k with E_k = (Z_k + conj Z_(half−k))/2, O_k = −i(Z_k − conj Z_(half−k))/2.
fn accumulate_spectra(id: u32, c: u32, start: u32, lid: u32) {
    // Read-only storage, the same value in every invocation: the return is uniform.
    let range = bins[c];
    if (range.count == 0u) {
        return;
    }
    let half = info.half;
    let base = (id * N_SEG + c) * info.ring_len;
    for (var n = lid; n < half; n += WORKGROUP) {
        let i = 2u * n;
        let x0 = ring[base + (start + i) % info.ring_len] * tables[i];
        let x1 = ring[base + (start + i + 1u) % info.ring_len] * tables[i + 1u];
        spectrum[n] = vec2<f32>(x0, x1);
    }
    workgroupBarrier();
    var ns = 1u;
    for (var stage = 0u; stage < info.log2_half; stage++) {
        var upper: array<vec2<f32>, BUTTERFLIES>;
        var lower: array<vec2<f32>, BUTTERFLIES>;
        for (var b = 0u; b < BUTTERFLIES; b++) {
            let j = lid + b * WORKGROUP;
            if (j < half / 2u) {
                let v0 = spectrum[j];
                let v1 = cmul(spectrum[j + half / 2u], twiddle((j % ns) * (half / ns)));
                upper[b] = v0 + v1;
                lower[b] = v0 - v1;
            }
        }
        workgroupBarrier();
        for (var b = 0u; b < BUTTERFLIES; b++) {
            let j = lid + b * WORKGROUP;
            if (j < half / 2u) {
                let to = (j / ns) * ns * 2u + j % ns;
                spectrum[to] = upper[b];
                spectrum[to + ns] = lower[b];
            }
        }
        workgroupBarrier();
        ns *= 2u;
    }
    let at = id * info.bins + range.offset;
    let lo_offset = info.n_scenarios * info.bins;
    for (var i = lid; i < range.count; i += WORKGROUP) {
        let k = range.first + i;
        let z = spectrum[k % half];
        let mirror = spectrum[(half - k % half) % half];
        let zc = vec2<f32>(mirror.x, -mirror.y);
        let even = 0.5 * (z + zc);
        let d = z - zc;
        let odd = 0.5 * vec2<f32>(d.y, -d.x);
        let x = even + cmul(twiddle(k), odd);
        let sum = pair_add(Pair(psd[at + i], psd[lo_offset + at + i]), dot(x, x));
        psd[at + i] = sum.hi;
        psd[lo_offset + at + i] = sum.lo;
    }
    workgroupBarrier();
}

@compute @workgroup_size(64)
fn accumulate_main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let id = wid.y * info.row_width + wid.x;
    if (id >= info.n_scenarios) {
        return;
    }
    if (lid == 0u) {
        ride_head = vec3<u32>(rides[id].slow_written, rides[id].segments, accums[id].slow_samples);
        fold_chunk(id);
    }
    let head = workgroupUniformLoad(&ride_head);
    append_slow(id, lid, head.z, head.x);
    storageBarrier();
    let written = head.x + head.z;
    var segment = head.y;
    while (segment * info.half + info.nperseg <= written) {
        for (var c = 0u; c < N_SEG; c++) {
            accumulate_spectra(id, c, segment * info.half, lid);
        }
        segment += 1u;
    }
    if (lid == 0u) {
        rides[id].slow_written = written;
        rides[id].segments = segment;
    }
}
