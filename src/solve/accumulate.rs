//! The CPU twin of `shaders/accumulate.wgsl` (the vello pattern: same stages, same names,
//! same structs). After every chunk, `accumulate_main` folds each scenario's chunk sums into
//! its ride totals (`fold_chunk`), appends the chunk's slow samples to the ride's ring
//! (`append_slow`) and adds every Welch segment the ring has completed to the ride's PSD sums
//! (`accumulate_spectra`). On the GPU these stages run on the device, so a ride's samples
//! never leave it and only its totals are read back, once; the CPU paths run this twin over
//! host memory ([`RideStore`]). The twin transforms with rustfft in f64 where the shader runs
//! its own f32 Stockham FFT.
// Indexed loops on purpose: they read line by line like the shader's.
#![allow(clippy::needless_range_loop)]

use super::layout::*;
use crate::dsp::psd::Welch;
use crate::dsp::real::Real;
use crate::metrics::dose::DoseSums;

/// Entry point, one workgroup per scenario (`@compute fn accumulate_main` in WGSL).
/// Bindings: 0 info, 1 tables (the Welch window here), 2 bins, 3 accums, 4 slow_out,
/// 5 ring (rw), 6 rides (rw), 7 ckpt_sums (rw), 8 psd (rw: every `hi`, then every `lo`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn accumulate_main<R: Real>(
    info: &AccumulateInfo,
    welch: &Welch,
    bins: &[BinRange; N_SEG],
    accums: &[ChunkAccum<R>],
    slow_out: &[R],
    ring: &mut [R],
    rides: &mut [RideSums<R>],
    ckpt_sums: &mut [Pair<R>],
    psd: &mut [R],
) {
    let n = info.n_scenarios as usize;
    let (psd_hi, psd_lo) = psd.split_at_mut(n * info.bins_per_scenario());
    for id in 0..n {
        let ride = &mut rides[id];
        let acc = &accums[id];
        let (written, segments) = (ride.slow_written, ride.segments);
        fold_chunk(info, acc, ride, &mut ckpt_sums[id * info.ckpts_per_scenario()..][..info.ckpts_per_scenario()]);
        let ring = &mut ring[id * info.ring_per_scenario()..][..info.ring_per_scenario()];
        let per_slow = info.slow_capacity as usize * N_SEG;
        append_slow(info, acc.slow_samples, &slow_out[id * per_slow..][..per_slow], ring, written);
        let written = written + acc.slow_samples;
        let mut segment = segments;
        let base = id * info.bins_per_scenario();
        while segment * info.half + info.nperseg <= written {
            for c in 0..N_SEG {
                let kept = base + bins[c].offset as usize..base + (bins[c].offset + bins[c].count) as usize;
                accumulate_spectra(
                    info,
                    welch,
                    &bins[c],
                    &ring[c * info.ring_len as usize..][..info.ring_len as usize],
                    segment * info.half,
                    &mut psd_hi[kept.clone()],
                    &mut psd_lo[kept],
                );
            }
            segment += 1;
        }
        ride.slow_written = written;
        ride.segments = segment;
    }
}

/// Fold one chunk's sums into the ride's totals; a checkpoint inside the chunk records the
/// sickness totals as they were there.
pub(crate) fn fold_chunk<R: Real>(
    info: &AccumulateInfo,
    acc: &ChunkAccum<R>,
    ride: &mut RideSums<R>,
    ckpt: &mut [Pair<R>],
) {
    if acc.ckpt_hit != 0 && ride.checkpoints < info.ckpt_capacity {
        let base = ride.checkpoints as usize * N_SICK;
        for i in 0..N_SICK {
            ckpt[base + i] = pair_add(ride.sickness_sum_sq[i], acc.sickness_ckpt_sum_sq[i]);
        }
        ride.checkpoints += 1;
    }
    for i in 0..N_AXIS_CHANNELS {
        let (t, c) = (&mut ride.axis[i], &acc.axis[i]);
        t.sum_sq = pair_add(t.sum_sq, c.sum_sq);
        t.sum_q4 = pair_add(t.sum_q4, c.sum_q4);
        t.peak = t.peak.max(c.peak);
        t.max_running_ms = t.max_running_ms.max(c.max_running_ms);
    }
    for j in 0..N_SEG {
        ride.segment_sum_sq[j] = pair_add(ride.segment_sum_sq[j], acc.segment_sum_sq[j]);
    }
    for i in 0..N_SICK {
        ride.sickness_sum_sq[i] = pair_add(ride.sickness_sum_sq[i], acc.sickness_sum_sq[i]);
    }
    ride.spine_peaks_6 = pair_add(ride.spine_peaks_6, acc.spine_peaks_6);
    for w in 0..N_WHEEL {
        ride.tyre_load_sum_sq[w] = pair_add(ride.tyre_load_sum_sq[w], acc.tyre_load_sum_sq[w]);
        ride.travel_sum_sq[w] = pair_add(ride.travel_sum_sq[w], acc.travel_sum_sq[w]);
        ride.travel_peak[w] = ride.travel_peak[w].max(acc.travel_peak[w]);
        ride.lift_off_steps[w] = pair_add(ride.lift_off_steps[w], acc.lift_off_steps[w]);
        ride.stop_steps[w] = pair_add(ride.stop_steps[w], acc.stop_steps[w]);
    }
    ride.seat_travel_sum_sq = pair_add(ride.seat_travel_sum_sq, acc.seat_travel_sum_sq);
    ride.seat_travel_peak = ride.seat_travel_peak.max(acc.seat_travel_peak);
    ride.seat_stop_steps = pair_add(ride.seat_stop_steps, acc.seat_stop_steps);
    ride.steps += acc.steps;
    ride.steps_taken += acc.steps_taken;
}

/// Append the chunk's `count` slow samples (interleaved by channel) to the channels' rings,
/// after the `written` the ride holds so far.
pub(crate) fn append_slow<R: Real>(info: &AccumulateInfo, count: u32, slow: &[R], ring: &mut [R], written: u32) {
    let len = info.ring_len as usize;
    for i in 0..count as usize {
        let at = (written as usize + i) % len;
        for c in 0..N_SEG {
            ring[c * len + at] = slow[i * N_SEG + c];
        }
    }
}

/// Add the periodogram |X_k|² (Hann window, no scaling) of the segment of one channel's ring
/// that starts at slow sample `start` to its kept bins.
pub(crate) fn accumulate_spectra<R: Real>(
    info: &AccumulateInfo,
    welch: &Welch,
    bins: &BinRange,
    ring: &[R],
    start: u32,
    psd_hi: &mut [R],
    psd_lo: &mut [R],
) {
    let len = info.ring_len as usize;
    if bins.count == 0 {
        return;
    }
    // ring[(start + i) % len] for i < nperseg, read as the two runs it is (no division per sample).
    let (tail, head) = ring.split_at(start as usize % len);
    let n = info.nperseg as usize;
    let from_head = head.len().min(n);
    let mut segment: Vec<f64> = head[..from_head].iter().map(|x| x.to_f64()).collect();
    segment.extend(tail[..n - from_head].iter().map(|x| x.to_f64()));
    let spectrum = welch.windowed_spectrum(&segment);
    for k in 0..bins.count as usize {
        let power = spectrum[bins.first as usize + k].norm_sqr();
        let sum = pair_add(Pair { hi: psd_hi[k], lo: psd_lo[k] }, R::from_f64(power));
        psd_hi[k] = sum.hi;
        psd_lo[k] = sum.lo;
    }
}

/// One ride's totals in f64, as the host reads them at the ride's end.
#[derive(Debug, Clone, PartialEq)]
pub struct RideTotals {
    /// Σ of each simulated axis's weighted dose sums.
    pub axis: [DoseSums<f64>; N_AXIS_CHANNELS],
    /// Σ a² of each segment's unweighted acceleration (m²/s⁴).
    pub segment_sum_sq: [f64; N_SEG],
    /// Σ a_wf² of each sickness channel at the slow rate.
    pub sickness_sum_sq: [f64; N_SICK],
    /// Σ A⁶ of the spinal response's positive peaks.
    pub(crate) spine_peaks_6: f64,
    /// Per wheel: Σ F² of the tyre's dynamic force (N²), Σ s² of the suspension travel (m²),
    /// the largest |s| (m), the measured steps without contact force and those past a stop.
    pub(crate) tyre_load_sum_sq: [f64; N_WHEEL],
    pub(crate) travel_sum_sq: [f64; N_WHEEL],
    pub(crate) travel_peak: [f64; N_WHEEL],
    pub(crate) lift_off_steps: [f64; N_WHEEL],
    pub(crate) stop_steps: [f64; N_WHEEL],
    /// The seat's Σ s² of its travel (m²), largest |s| (m) and measured steps past an end stop
    /// (zeros on a rigid seat).
    pub(crate) seat_travel_sum_sq: f64,
    pub(crate) seat_travel_peak: f64,
    pub(crate) seat_stop_steps: f64,
    /// Measured steps.
    pub steps: u64,
    /// Steps taken, settling included.
    pub steps_taken: u64,
    /// The sickness channels' Σ a_wf² at each checkpoint, in order.
    pub checkpoints: Vec<[f64; N_SICK]>,
    /// Σ |X_k|² over the Welch segments of each segment channel, indexed from DC (zero below
    /// the channel's first kept bin).
    pub psd_sums: Vec<Vec<f64>>,
    /// Welch segments summed into `psd_sums`.
    pub segments: usize,
}

impl RideTotals {
    /// From one ride's buffers: its sums, its checkpoint slots and the `hi` of its PSD bins.
    fn read<R: Real>(bins: &[BinRange; N_SEG], ride: &RideSums<R>, ckpts: &[Pair<R>], psd_hi: &[R]) -> Self {
        let channel = |r: &BinRange| {
            let kept = &psd_hi[r.offset as usize..][..r.count as usize];
            let mut sums = Vec::with_capacity(r.first as usize + kept.len());
            sums.resize(r.first as usize, 0.0);
            sums.extend(kept.iter().map(|x| x.to_f64()));
            sums
        };
        RideTotals {
            axis: ride.axis.map(|t| DoseSums {
                sum_sq: t.sum_sq.value(),
                sum_q4: t.sum_q4.value(),
                peak: t.peak.to_f64(),
                max_running_ms: t.max_running_ms.to_f64(),
            }),
            segment_sum_sq: ride.segment_sum_sq.map(|p| p.value()),
            sickness_sum_sq: ride.sickness_sum_sq.map(|p| p.value()),
            spine_peaks_6: ride.spine_peaks_6.value(),
            tyre_load_sum_sq: ride.tyre_load_sum_sq.map(|p| p.value()),
            travel_sum_sq: ride.travel_sum_sq.map(|p| p.value()),
            travel_peak: ride.travel_peak.map(|x| x.to_f64()),
            lift_off_steps: ride.lift_off_steps.map(|p| p.value()),
            stop_steps: ride.stop_steps.map(|p| p.value()),
            seat_travel_sum_sq: ride.seat_travel_sum_sq.value(),
            seat_travel_peak: ride.seat_travel_peak.to_f64(),
            seat_stop_steps: ride.seat_stop_steps.value(),
            steps: ride.steps as u64,
            steps_taken: ride.steps_taken as u64,
            checkpoints: ckpts[..ride.checkpoints as usize * N_SICK]
                .chunks(N_SICK)
                .map(|c| std::array::from_fn(|i| c[i].value()))
                .collect(),
            psd_sums: bins.iter().map(channel).collect(),
            segments: ride.segments as usize,
        }
    }
}

/// Every ride's totals from a batch's buffers: its sums, checkpoint slots and PSD `hi`s, in
/// scenario order.
pub(crate) fn ride_totals<R: Real>(
    info: &AccumulateInfo,
    bins: &[BinRange; N_SEG],
    rides: &[RideSums<R>],
    ckpt_sums: &[Pair<R>],
    psd_hi: &[R],
) -> Vec<RideTotals> {
    let (c, b) = (info.ckpts_per_scenario(), info.bins_per_scenario());
    rides
        .iter()
        .enumerate()
        .map(|(id, ride)| RideTotals::read(bins, ride, &ckpt_sums[id * c..][..c], &psd_hi[id * b..][..b]))
        .collect()
}

/// The rides' buffers in host memory, the CPU paths' counterpart of the GPU's device buffers.
pub struct RideStore<R> {
    pub(crate) info: AccumulateInfo,
    welch: Welch,
    bins: [BinRange; N_SEG],
    pub(crate) rides: Vec<RideSums<R>>,
    ring: Vec<R>,
    ckpt_sums: Vec<Pair<R>>,
    psd: Vec<R>,
}

impl<R: Real> RideStore<R> {
    /// The totals of `info.n_scenarios` rides, keeping the PSD bins `bins` of `welch`'s segments.
    pub fn new(info: AccumulateInfo, bins: [BinRange; N_SEG], welch: &Welch) -> Self {
        let n = info.n_scenarios as usize;
        RideStore {
            info,
            welch: welch.clone(),
            bins,
            rides: vec![RideSums::zeroed(); n],
            ring: vec![R::ZERO; n * info.ring_per_scenario()],
            ckpt_sums: vec![Pair::default(); n * info.ckpts_per_scenario()],
            psd: vec![R::ZERO; 2 * n * info.bins_per_scenario()],
        }
    }

    /// Run the accumulate pass over one chunk's output.
    pub(crate) fn accumulate(&mut self, accums: &[ChunkAccum<R>], slow_out: &[R]) {
        accumulate_main(
            &self.info,
            &self.welch,
            &self.bins,
            accums,
            slow_out,
            &mut self.ring,
            &mut self.rides,
            &mut self.ckpt_sums,
            &mut self.psd,
        );
    }

    pub(crate) fn totals(&self) -> Vec<RideTotals> {
        ride_totals(&self.info, &self.bins, &self.rides, &self.ckpt_sums, &self.psd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two channels' records pushed through the ring chunk by chunk give the kept bins of the
    /// whole-record Welch estimate, segment count included.
    #[test]
    fn ring_segments_give_the_whole_record_welch_psd() {
        let fs = 200.0;
        let welch = Welch::new(512, fs);
        let signal = |c: usize, i: usize| ((i as f64) * 0.37 * (c + 1) as f64).sin() + 0.1 * (i as f64 * 1.9).cos();
        let (chunk, chunks) = (201u32, 25usize);
        // Channel 0 keeps DC up, channel 7 a band inside the spectrum; the others nothing.
        let mut spans = [None; N_SEG];
        spans[0] = Some((0, 99));
        spans[7] = Some((40, 90));
        let bins = BinRange::layout(spans);
        let info = AccumulateInfo::new(1, chunk, 512, &bins, 1);
        let mut store = RideStore::<f64>::new(info, bins, &welch);
        let mut acc = ChunkAccum::zeroed();
        acc.slow_samples = chunk;
        for k in 0..chunks {
            let slow: Vec<f64> =
                (0..chunk as usize).flat_map(|i| (0..N_SEG).map(move |c| signal(c, k * chunk as usize + i))).collect();
            store.accumulate(&[acc], &slow);
        }
        let totals = &store.totals()[0];
        let record_len = chunks * chunk as usize;
        assert_eq!(totals.segments, (record_len - 512) / 256 + 1);
        for (c, first, last) in [(0, 0, 99), (7, 40, 90)] {
            let record: Vec<f64> = (0..record_len).map(|i| signal(c, i)).collect();
            let whole = welch.auto(&record);
            let streamed = welch.density(totals.psd_sums[c].clone(), totals.segments);
            assert_eq!(streamed.len(), last + 1, "channel {c}: bins from DC to its last kept one");
            for k in first..=last {
                assert!((whole[k] - streamed[k]).abs() <= 1e-12 * whole[k].abs().max(1e-300), "channel {c}, bin {k}");
            }
            assert!(streamed[..first].iter().all(|&p| p == 0.0));
        }
        assert!(totals.psd_sums[3].is_empty(), "a channel without bins keeps none");
    }

    /// TwoSum pairs keep a long f32 total exact to one rounding where a plain f32 sum drifts.
    #[test]
    fn pairs_keep_long_f32_sums_exact_to_one_rounding() {
        let (mut pair, mut plain, mut exact) = (Pair::<f32>::default(), 0.0f32, 0.0f64);
        for i in 0..1_000_000u32 {
            let x = 1.0 + (i % 7) as f32 * 0.1;
            pair = pair_add(pair, x);
            plain += x;
            exact += x as f64;
        }
        assert!((pair.value() - exact).abs() <= 1e-12 * exact, "{} vs {exact}", pair.value());
        assert!(((pair.hi as f64) - exact).abs() <= 0.5 * exact * f32::EPSILON as f64, "hi is the sum rounded once");
        assert!(((plain as f64) - exact).abs() > 1e-4 * exact, "the plain f32 sum should drift here");
    }
}
