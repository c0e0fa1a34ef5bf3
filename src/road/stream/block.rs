//! A road's samples block by block: each noise line drawn (or carried) and transformed, summed
//! per output with its responses, and transformed back on the road grid.

use std::sync::atomic::{AtomicUsize, Ordering};

use realfft::num_complex::Complex;

use super::design::{BlockGeometry, StreamDesign};
use super::noise::white_noise;
use super::plans::{coarse_inverse, LineBuffers};
use crate::road::surface::{RoadGrid, RoadOutput, SurfaceLayout};

/// Blocks being generated now, of any road: they share the machine's cores.
static BLOCKS_IN_FLIGHT: AtomicUsize = AtomicUsize::new(0);

/// One block counted in [`BLOCKS_IN_FLIGHT`] while it lives: the count drops when the block is
/// done or its thread unwinds.
struct InFlight;

impl InFlight {
    /// Count one more block, and the workers it may use: the cores not taken by the others.
    fn enter() -> (Self, usize) {
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let others = BLOCKS_IN_FLIGHT.fetch_add(1, Ordering::Relaxed);
        (InFlight, (cores / (others + 1)).max(1))
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        BLOCKS_IN_FLIGHT.fetch_sub(1, Ordering::Relaxed);
    }
}

impl StreamDesign {
    /// Samples [b·block_len, (b+1)·block_len) of every output of road `seed`; with
    /// `next_follows`, the noise block b + 1 shares with it is kept for it.
    ///
    /// The noise lines are drawn and transformed on scoped threads, as many at a time as the
    /// cores not taken by other blocks being generated, then each output sums them in line
    /// order and is transformed back on a thread of its own: the bits do not depend on the
    /// thread count. (Not rayon: a pool thread waiting inside a block's generation could pick
    /// up a ride that waits for that very block.)
    pub(crate) fn block(&self, seed: u64, b: i64, next_follows: bool) -> Vec<Vec<f64>> {
        let (_in_flight, workers) = InFlight::enter();
        self.block_on(seed, b, workers, next_follows)
    }

    /// [`StreamDesign::block`] on `workers` threads.
    pub(super) fn block_on(&self, seed: u64, b: i64, workers: usize, next_follows: bool) -> Vec<Vec<f64>> {
        let (first_noise, shift) = self.noise_start(b);
        let kept_from = next_follows.then(|| self.noise_start(b + 1).0);
        // Each output's spectrum starts as its first line's term, not as zeros read and then
        // written (a calloc'd page read before its first write faults twice).
        let mut spectra: Vec<Vec<Complex<f64>>> = vec![Vec::new(); self.outputs.len()];
        // A group's buffers serve the next group and then the inverses: every fresh page
        // costs a fault.
        let mut spare: Vec<LineBuffers> = Vec::new();
        for group in self.noise_lines.chunks(workers) {
            let items = group.iter().map(|&m| (m, spare.pop())).collect();
            let noise = on_threads(items, group.len(), |(m, buffers)| {
                self.noise_spectrum(seed, m, first_noise, kept_from, buffers)
            });
            on_threads(spectra.iter_mut().zip(&self.response).collect(), workers, |(spectrum, response)| {
                for (&m, (_, noise_spectrum)) in group.iter().zip(&noise) {
                    match &response[m] {
                        Some(h) if spectrum.is_empty() => {
                            spectrum.extend(noise_spectrum.iter().zip(h.iter()).map(|(x, h)| x * *h));
                        }
                        Some(h) => {
                            for ((s, x), h) in spectrum.iter_mut().zip(noise_spectrum).zip(h.iter()) {
                                *s += x * *h;
                            }
                        }
                        None => {}
                    }
                }
            });
            spare = noise;
        }
        let items = spectra.into_iter().map(|spectrum| (spectrum, spare.pop())).collect();
        on_threads(items, workers, |(spectrum, buffers)| self.road_samples(&spectrum, shift, buffers))
    }

    /// The first noise sample of block `b`'s transform, and how many road samples it lies
    /// past the transform's first.
    pub(super) fn noise_start(&self, b: i64) -> (i64, usize) {
        let BlockGeometry { half, margin, block_len, .. } = self.geometry;
        let first = b * block_len as i64 - (margin + half) as i64;
        let d = self.plans.decimation as i64;
        let first_noise = first.div_euclid(d) + (first.rem_euclid(d) != 0) as i64;
        (first_noise, (first_noise * d - first) as usize)
    }

    /// The block's samples from each output's block spectrum (bins 0..=fft_len/(2d), zero
    /// above, for noise decimation d), the noise drawn from `shift` samples past the block's
    /// first: the road grid's inverse taken as d inverses on the noise grid, one per phase r.
    /// Road sample d·j + r is sample j of the coarse inverse of the spectrum delayed by
    /// shift − r road samples: its bins are the same, turned by e^(2πi·k·(r − shift)/fft_len).
    /// (One inverse at fft_len points, three quarters of its bins zero, cost three times more.)
    pub(super) fn road_samples(
        &self,
        spectrum: &[Complex<f64>],
        shift: usize,
        buffers: Option<LineBuffers>,
    ) -> Vec<f64> {
        let BlockGeometry { half, margin, block_len, .. } = self.geometry;
        let d = self.plans.decimation;
        // The response spans ±half taps, and a footprint's along-track average ±margin more.
        let first = half + margin;
        let mut samples = vec![0.0; block_len];
        let (mut coarse, mut turned) =
            buffers.unwrap_or_else(|| (self.plans.inverse.make_output_vec(), self.plans.inverse.make_input_vec()));
        for r in 0..d {
            // Delays of either sign: the ramp of |r − shift|, conjugated where it is negative.
            match r.abs_diff(shift) {
                0 => turned.copy_from_slice(spectrum),
                q => {
                    let ramp = &self.plans.phase_ramps[q - 1];
                    for ((t, s), w) in turned.iter_mut().zip(spectrum).zip(ramp) {
                        *t = s * if r > shift { *w } else { w.conj() };
                    }
                }
            }
            coarse_inverse(&mut turned, d, &*self.plans.inverse, &mut coarse);
            // Road samples first + i with first + i ≡ r (mod d), from coarse sample j0.
            let j0 = (first + d - 1 - r) / d;
            for (out, x) in samples[d * j0 + r - first..].iter_mut().step_by(d).zip(&coarse[j0..]) {
                *out = *x;
            }
        }
        samples
    }

    /// The spectrum of noise line `m` of road `seed` over the block's transform, on the coarse
    /// noise grid from its sample `first_noise`, in `buffers` if given (every value is
    /// overwritten), with the noise buffer it was transformed from.
    /// The noise the next block's transform shares with this one (from `kept_from`, if it
    /// follows) is kept for it, and what the previous block kept is taken instead of drawn again.
    pub(super) fn noise_spectrum(
        &self,
        seed: u64,
        m: usize,
        first_noise: i64,
        kept_from: Option<i64>,
        buffers: Option<LineBuffers>,
    ) -> LineBuffers {
        let (mut noise, mut spectrum) = buffers.unwrap_or_else(|| {
            (vec![0.0; self.geometry.fft_len / self.plans.decimation], self.plans.forward.make_output_vec())
        });
        let carried = self.carried_noise.lock().expect("carried noise lock").take(seed, m, first_noise);
        let drawn_from = carried.map_or(0, |c| {
            noise[..c.len()].copy_from_slice(&c);
            c.len()
        });
        white_noise(seed, m as u64, first_noise + drawn_from as i64, &mut noise[drawn_from..]);
        if let Some(next_first) = kept_from {
            let shared = noise[(next_first - first_noise) as usize..].to_vec();
            self.carried_noise.lock().expect("carried noise lock").keep(seed, m, next_first, shared);
        }
        self.plans.forward.process(&mut noise, &mut spectrum).expect("sizes from the plan");
        (noise, spectrum)
    }

    /// Samples [start, start + len) of every output of road `seed`, assembled from blocks.
    pub(crate) fn samples(&self, seed: u64, start: i64, len: usize) -> Vec<Vec<f64>> {
        let mut out = vec![Vec::with_capacity(len); self.outputs.len()];
        let spans: Vec<_> = block_spans(start, len, self.geometry.block_len).collect();
        let last = spans.last().map(|(b, _)| *b);
        for (b, within) in spans {
            let block = self.block(seed, b, Some(b) != last);
            for (o, samples) in out.iter_mut().zip(&block) {
                o.extend_from_slice(&samples[within.clone()]);
            }
        }
        out
    }
}

/// The blocks of `block_len` samples that samples [start, start + len) lie in, each with the
/// range of its own samples they take (blocks left of x = 0 have negative indices).
pub(crate) fn block_spans(
    start: i64,
    len: usize,
    block_len: usize,
) -> impl Iterator<Item = (i64, std::ops::Range<usize>)> {
    let s = block_len as i64;
    let end = start + len as i64;
    (start.div_euclid(s)..(end + s - 1).div_euclid(s))
        .map(move |b| (b, (start.max(b * s) - b * s) as usize..(end.min((b + 1) * s) - b * s) as usize))
}

/// The requested outputs of road realisation `seed` at the reference roughness
/// [`REFERENCE_GD_N0_M3`](crate::road::spectrum::REFERENCE_GD_N0_M3) (scale by sqrt(G_d(n0)/G_ref) for a class), streamed
/// ([`StreamDesign`]): `grid.n_samples` samples each from sample `first`, x = i·dx.
pub(crate) fn generate(
    layout: &SurfaceLayout,
    grid: &RoadGrid,
    seed: u64,
    outputs: &[RoadOutput],
    first: i64,
) -> Vec<Vec<f64>> {
    StreamDesign::new(layout, grid.dx_m, grid.band, grid.waviness, outputs).samples(seed, first, grid.n_samples)
}

/// `f` of every item, `threads` at a time: the first of each batch on this thread, the others
/// on scoped threads of their own; in item order.
pub(super) fn on_threads<T: Send, U: Send>(items: Vec<T>, threads: usize, f: impl Fn(T) -> U + Sync) -> Vec<U> {
    let f = &f;
    let mut out = Vec::with_capacity(items.len());
    let mut items = items.into_iter().peekable();
    while items.peek().is_some() {
        let batch: Vec<T> = items.by_ref().take(threads.max(1)).collect();
        std::thread::scope(|scope| {
            let mut batch = batch.into_iter();
            let own = batch.next().expect("a batch is never empty");
            let others: Vec<_> = batch.map(|item| scope.spawn(move || f(item))).collect();
            out.push(f(own));
            out.extend(others.into_iter().map(|h| h.join().expect("a road thread panicked")));
        });
    }
    out
}
