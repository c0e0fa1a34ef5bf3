//! Roads streamed block by block: a stationary multi-line filter over seeded white noise,
//! applied by overlap-save in the frequency domain (realfft), so a road of any length is made
//! in fixed memory and depends only on its seed.
//!
//! - **Noise**: per generated line, unit Gaussian white noise drawn by sample index: tiles of
//!   [`NOISE_TILE`] samples, each from its own position of a seekable ChaCha8 stream (stream =
//!   line, word position = tile). Sample i of line m is the same whatever block, ride length
//!   or thread asks for it. The noise is drawn on a grid d times coarser than the road (d = 4
//!   at Δx = 0.01 m: [`noise_decimation`]), at every d-th road sample, scaled by sqrt(d):
//!   below the coarse Nyquist bin its block spectrum is that of noise on every sample, and
//!   the responses are cut above it.
//! - **Filter**: per spatial-frequency bin of the design grid, the outputs are the lower
//!   Cholesky factor of a coherence times sqrt(G_d(n)/(2Δx)) times the noise (one-sided PSD of
//!   unit white noise at spacing Δx is 2Δx). The factor's rows are the track centre lines, then
//!   the outputs, each as the lines it averages; the coherence of two rows is the mean of
//!   z·K1(z) over their pairs of lines. Column m is noise line m, and each row depends on the
//!   rows before it only: a point-contact road needs two noise lines and is the centre lines
//!   of every road of its seed, a footprint road four (its centre lines and what the two
//!   footprint averages add to them) instead of one per line of the footprints, ten. A record
//!   of the lines themselves (`ridesweep road`) puts them after the footprint tracks, so
//!   their averages are the footprint inputs of a ride on that seed. Each output's response
//!   to each noise line is transformed to a centred impulse response of `2·half + 1` taps,
//!   Hann-windowed, and transformed back on the block
//!   grid. The window's main lobe, ±2/(2·half·Δx), rounds the band edges: `half` is chosen
//!   so that it spans [`EDGE_FRACTION`] of the band's narrowest feature (its lower edge, or
//!   its width), up to 2^17 taps each side. At Δx = 0.01 m the default band (0.011–10
//!   cycles/m) reaches that cap: ±1310 m, 14 wavelengths of its lowest frequency, edges
//!   rounded over ±7 % of 0.011 cycles/m. (With ±28 %, 3.6 wavelengths, the time path's MSDV
//!   at 110–120 km/h fell 7–10 % below the spectral expectation of the sharp band.)
//! - **Contact**: the footprint output is the mean of the track's lines (its row of the
//!   factor), then averaged along the track over the patch length L by a short symmetric FIR
//!   fitted to the continuous average's response sin(πnL)/(πnL) over the band: the FIR a
//!   measured profile's lines go through in the sample domain, applied here as its gain on
//!   each block bin (the block keeps `margin` more samples each side for it).
//! - **Blocks**: the noise lines' block spectra, summed per output with its responses on the
//!   bins below the coarse Nyquist bin, are transformed back as d inverses on the noise grid
//!   (one per phase of the road grid); what a block's noise shares with the next block's is
//!   kept for it ([`CarriedNoise`]).

use std::borrow::Cow;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use super::shipped::{self, Responses};
use super::spectrum::{displacement_psd, lateral_coherence, SpatialBand, REFERENCE_GD_N0_M3};
use super::surface::{along_track_average, Contact, RoadGrid, RoadOutput, SurfaceLayout};

/// Noise samples per independently seeded tile.
pub const NOISE_TILE: usize = 4096;
/// ChaCha words reserved per tile: 4096 normals take about 8 200 (the ziggurat rarely
/// draws twice), so tiles never overlap.
const TILE_WORDS: u128 = 1 << 20;
/// Half-width of the rounded band edges, as a fraction of the band's narrowest feature (its
/// lower edge or its width): the Hann window's main lobe, ±2/(design length·Δx).
pub const EDGE_FRACTION: f64 = 0.05;
/// Noise kept for the next blocks of the roads being read, at most (bytes): a footprint
/// road's four lines carry about 2 MB from block to block on 1 cm samples, so sixteen roads
/// read side by side.
const CARRIED_NOISE_BYTES: usize = 32 << 20;
/// Longest design grid (samples): bounds the filter's memory where the band is very narrow.
const MAX_DESIGN_LEN: usize = 1 << 18;
/// Frequencies per decade where the coherence factor is computed exactly.
const KNOTS_PER_DECADE: f64 = 256.0;
/// Largest part of a response's peak magnitude that may lie above the coarse noise grid's
/// Nyquist bin, where the block spectrum is cut (see [`noise_decimation`]).
const DROPPED_RESPONSE_FRACTION: f64 = 1e-14;
/// Coarsest noise grid, in road samples per noise sample.
const MAX_NOISE_DECIMATION: usize = 8;
/// Block FFT length in design-grid lengths: half of each transform is output. (Four: three
/// quarters, 25 % less work per sample, but every filter's response twice as long: the 3-hour
/// ride then peaked at 265 MB instead of 128 MB, measured before the coarse noise grid cut
/// the responses to a quarter of their bins.)
const BLOCK_DESIGN_RATIO: usize = 2;

/// The designed filter of one road family (layout, spectrum, spacing, outputs): seed-free.
pub struct StreamDesign {
    pub outputs: Vec<RoadOutput>,
    /// The noise lines the outputs depend on (columns of the factor that are not zero).
    noise_lines: Vec<usize>,
    geometry: BlockGeometry,
    /// The transforms on the design's noise grid.
    plans: CoarsePlans,
    /// Per output, per noise line: the block-grid response (real, zero-phase) on bins
    /// 0..=fft_len/(2·decimation), 1/fft_len and sqrt(decimation) included; `None` where the
    /// output does not depend on that line.
    response: Responses,
    carried_noise: Mutex<CarriedNoise>,
}

/// The transforms of a filter's blocks on the noise grid of `decimation` road samples per
/// noise sample.
struct CoarsePlans {
    /// Road samples per noise sample: the noise is drawn on a grid this much coarser, whose
    /// Nyquist frequency lies above every response (see [`noise_decimation`]).
    decimation: usize,
    /// The forward of the noise and of the responses (fft_len/decimation points).
    forward: Arc<dyn RealToComplex<f64>>,
    /// The blocks' inverse, on the coarse noise grid (fft_len/decimation points).
    inverse: Arc<dyn ComplexToReal<f64>>,
    /// e^(2πi·k·q/fft_len) for q = 1..decimation, on bins k = 0..=fft_len/(2·decimation): the
    /// delays between the noise grid and each phase of the road grid.
    phase_ramps: Vec<Vec<Complex<f64>>>,
}

impl CoarsePlans {
    /// Planned side by side (mostly twiddle factors, a `sin_cos` each).
    fn new(fft_len: usize, decimation: usize) -> Self {
        let (forward, (inverse, phase_ramps)) = rayon::join(
            || RealFftPlanner::<f64>::new().plan_fft_forward(fft_len / decimation),
            || {
                rayon::join(
                    || RealFftPlanner::<f64>::new().plan_fft_inverse(fft_len / decimation),
                    || phase_ramps(fft_len, decimation),
                )
            },
        );
        CoarsePlans { decimation, forward, inverse, phase_ramps }
    }
}

/// The design grid's inverse for noise drawn every `decimation`-th road sample
/// (design_len/decimation points): needed only while designing.
fn design_inverse(design_len: usize, decimation: usize) -> Arc<dyn ComplexToReal<f64>> {
    RealFftPlanner::<f64>::new().plan_fft_inverse(design_len / decimation)
}

/// Noise lines one block drew that the next block of the same road reads too (consecutive
/// transforms overlap by about half, and drawing was the largest part of a block), by seed,
/// line and first noise sample. A block takes what its predecessor kept; the oldest are
/// dropped beyond [`CARRIED_NOISE_BYTES`]. The samples are those [`white_noise`] draws for
/// the same indices, so the road does not depend on whether they were kept.
#[derive(Default)]
struct CarriedNoise {
    lines: VecDeque<(u64, usize, i64, Vec<f64>)>,
    bytes: usize,
}

impl CarriedNoise {
    fn take(&mut self, seed: u64, line: usize, first: i64) -> Option<Vec<f64>> {
        let at = self.lines.iter().position(|&(s, l, f, _)| (s, l, f) == (seed, line, first))?;
        let (.., noise) = self.lines.remove(at).expect("just found");
        self.bytes -= std::mem::size_of_val(&noise[..]);
        Some(noise)
    }

    fn keep(&mut self, seed: u64, line: usize, first: i64, noise: Vec<f64>) {
        // A block made again (after the road cache dropped it) keeps what is kept already.
        if self.lines.iter().any(|&(s, l, f, _)| (s, l, f) == (seed, line, first)) {
            return;
        }
        self.bytes += std::mem::size_of_val(&noise[..]);
        self.lines.push_back((seed, line, first, noise));
        while self.bytes > CARRIED_NOISE_BYTES {
            let (.., oldest) = self.lines.pop_front().expect("bytes are held by lines");
            self.bytes -= std::mem::size_of_val(&oldest[..]);
        }
    }
}

/// A noise line's samples on the coarse grid and their spectrum (its transform's input and
/// output): the sizes of an inverse's output and input too.
type LineBuffers = (Vec<f64>, Vec<Complex<f64>>);

/// Blocks being generated now, of any road: they share the machine's cores.
static BLOCKS_IN_FLIGHT: AtomicUsize = AtomicUsize::new(0);

/// The sizes of a design's blocks, known before it is designed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockGeometry {
    /// Taps each side of the impulse response.
    pub half: usize,
    pub fft_len: usize,
    /// Samples each side of a footprint output read by the along-track average.
    pub margin: usize,
    /// Final samples per block.
    pub block_len: usize,
}

impl BlockGeometry {
    /// The blocks [`StreamDesign::new`] makes for these arguments.
    pub fn new(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand, outputs: &[RoadOutput]) -> Self {
        Self::with_ratio(layout, dx_m, band, outputs, BLOCK_DESIGN_RATIO)
    }

    fn with_ratio(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand, outputs: &[RoadOutput], ratio: usize) -> Self {
        let feature_cpm = band.lo_cpm.min(band.hi_cpm - band.lo_cpm);
        let design_len = ((2.0 / (EDGE_FRACTION * feature_cpm * dx_m)).ceil() as usize)
            .next_power_of_two()
            .clamp(64, MAX_DESIGN_LEN);
        let half = design_len / 2;
        let fft_len = ratio * design_len;
        let footprint = outputs.iter().any(|o| matches!(o, RoadOutput::Track { contact: Contact::Footprint, .. }));
        let margin = if footprint { footprint_margin(layout, dx_m) } else { 0 };
        BlockGeometry { half, fft_len, margin, block_len: fft_len - 2 * half - 2 * margin }
    }

    /// Bytes one generated block of `outputs` outputs holds.
    pub fn block_bytes(&self, outputs: usize) -> usize {
        outputs * self.block_len * std::mem::size_of::<f64>()
    }
}

/// Samples each side of a footprint output that its along-track average reads.
pub fn footprint_margin(layout: &SurfaceLayout, dx_m: f64) -> usize {
    (layout.patch_length_m / (2.0 * dx_m)).ceil() as usize + 2
}

/// The along-track average of the footprint (weights at offsets −margin..=margin, see
/// [`along_track_weights`]) for spacing `dx_m` and band `band`.
pub fn footprint_weights(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand) -> Vec<f64> {
    along_track_weights(layout.patch_length_m / (2.0 * dx_m), footprint_margin(layout, dx_m), band.hi_cpm * dx_m)
}

/// `len` samples of `input` averaged along the track by `weights`: out[i] = Σ_d w_d·input[i + d].
/// Tap by tap over the whole span: loops that vectorise (the first tap writes, so no zeroed
/// page is read before it is written).
pub fn along_track(weights: &[f64], input: &[f64], len: usize) -> Vec<f64> {
    let (w0, rest) = weights.split_first().expect("at least one tap");
    let mut out: Vec<f64> = input[..len].iter().map(|x| w0 * x).collect();
    for (d, w) in rest.iter().enumerate() {
        for (o, x) in out.iter_mut().zip(&input[d + 1..d + 1 + len]) {
            *o += w * x;
        }
    }
    out
}

impl StreamDesign {
    /// The filter of this road family: shipped in the binary for the default families
    /// ([`super::shipped`]), designed otherwise (its bins in parallel on the rayon pool: call
    /// it outside any lock a pool thread may wait on).
    pub fn new(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand, waviness: f64, outputs: &[RoadOutput]) -> Self {
        let key = shipped::key(layout, dx_m, band, waviness, outputs);
        let geometry = BlockGeometry::new(layout, dx_m, band, outputs);
        let rows = layout.tracks.len() + outputs.len();
        match shipped::find(&key, outputs.len(), rows, geometry.fft_len) {
            Some((decimation, response)) => {
                Self::assemble(outputs, geometry, CoarsePlans::new(geometry.fft_len, decimation), response)
            }
            None => Self::designed(layout, dx_m, band, waviness, outputs),
        }
    }

    /// The filter designed now, never taken from the shipped ones.
    pub fn designed(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &[RoadOutput],
    ) -> Self {
        Self::with_block_ratio(layout, dx_m, band, waviness, outputs, BLOCK_DESIGN_RATIO)
    }

    fn assemble(outputs: &[RoadOutput], geometry: BlockGeometry, plans: CoarsePlans, response: Responses) -> Self {
        let lines = response.first().map_or(0, Vec::len);
        StreamDesign {
            outputs: outputs.to_vec(),
            noise_lines: (0..lines).filter(|&m| response.iter().any(|r| r[m].is_some())).collect(),
            geometry,
            plans,
            response,
            carried_noise: Mutex::new(CarriedNoise::default()),
        }
    }

    /// Road samples per noise sample.
    pub fn decimation(&self) -> usize {
        self.plans.decimation
    }

    /// The responses of the outputs to the noise lines.
    pub fn responses(&self) -> &Responses {
        &self.response
    }

    /// [`StreamDesign::new`] with blocks of `ratio` design lengths (the road is the same for
    /// any ratio ≥ 2, up to round-off).
    fn with_block_ratio(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &[RoadOutput],
        ratio: usize,
    ) -> Self {
        // The rows of the factor: the track centre lines first, so that the point-contact road
        // of a seed is the centre lines of its every road, then each output as the lines it
        // averages before the along-track step. Column m of the factor is noise line m.
        let lines_of = |o: &RoadOutput| -> Vec<usize> {
            match *o {
                RoadOutput::Line(i) => vec![i],
                RoadOutput::Track { track, contact: Contact::Point } => vec![layout.tracks[track].centre_line],
                RoadOutput::Track { track, contact: Contact::Footprint } => layout.tracks[track].lines.clone(),
            }
        };
        let rows: Vec<Vec<usize>> =
            layout.tracks.iter().map(|t| vec![t.centre_line]).chain(outputs.iter().map(lines_of)).collect();
        let (n_rows, first_output_row) = (rows.len(), layout.tracks.len());
        let BlockGeometry { half, fft_len, margin, block_len } =
            BlockGeometry::with_ratio(layout, dx_m, band, outputs, ratio);
        let design_len = 2 * half;

        // Design-grid response of each output to each noise line, bin by bin in parallel.
        // The lines lie on a regular grid, so few separations recur: z·K1(z) once per distinct ρ,
        // and each pair of rows is the list of its line pairs' separations.
        let n_bins = design_len / 2 + 1;
        let mut separations: Vec<f64> = Vec::new();
        let mut separation_of = |i: usize, j: usize| {
            let rho = (layout.lines_y_m[i] - layout.lines_y_m[j]).abs();
            separations.iter().position(|&r| (r - rho).abs() < 1e-12).unwrap_or_else(|| {
                separations.push(rho);
                separations.len() - 1
            })
        };
        let row_pairs: Vec<Vec<usize>> = (0..n_rows * n_rows)
            .map(|rs| {
                let (r, s) = (rs / n_rows, rs % n_rows);
                rows[r]
                    .iter()
                    .flat_map(|&i| rows[s].iter().map(move |&j| (i, j)))
                    .map(|(i, j)| separation_of(i, j))
                    .collect()
            })
            .collect();
        // The factor's entries vary slowly with log n: exact at KNOTS_PER_DECADE frequencies
        // across the band, linear in log n between them (error ~1e-6).
        let combination = |n: f64| -> Vec<f64> {
            let gamma: Vec<f64> = separations.iter().map(|&rho| lateral_coherence(n, rho, waviness)).collect();
            // The coherence of two rows: the mean of their lines' pairwise coherences.
            let mut coherence: Vec<f64> = row_pairs
                .iter()
                .map(|pairs| pairs.iter().map(|&k| gamma[k]).sum::<f64>() / pairs.len() as f64)
                .collect();
            semidefinite_cholesky(&mut coherence, n_rows);
            let mut row = vec![0.0; outputs.len() * n_rows];
            for o in 0..outputs.len() {
                let r = first_output_row + o;
                row[o * n_rows..o * n_rows + r + 1].copy_from_slice(&coherence[r * n_rows..=r * n_rows + r]);
            }
            row
        };
        let (log_lo, log_hi) = (band.lo_cpm.log10(), band.hi_cpm.log10());
        let n_knots = ((log_hi - log_lo) * KNOTS_PER_DECADE).ceil() as usize + 1;
        let knot_log = |i: usize| log_lo + (log_hi - log_lo) * i as f64 / (n_knots - 1) as f64;
        let knots: Vec<Vec<f64>> = (0..n_knots).into_par_iter().map(|i| combination(10f64.powf(knot_log(i)))).collect();
        let dn = 1.0 / (design_len as f64 * dx_m);
        // Per bin: the knot below it, the fraction to the next, and the class-line amplitude.
        let at_bin: Vec<Option<(usize, f64, f64)>> = (0..n_bins)
            .into_par_iter()
            .map(|bin| {
                let n = bin as f64 * dn;
                if bin == 0 || !band.contains(n) {
                    return None;
                }
                let at = (n.log10() - log_lo) / (log_hi - log_lo) * (n_knots - 1) as f64;
                let i = (at.floor() as usize).min(n_knots - 2);
                let amplitude = (displacement_psd(REFERENCE_GD_N0_M3, n, waviness) / (2.0 * dx_m)).sqrt();
                Some((i, at - i as f64, amplitude))
            })
            .collect();
        let window = hann_half(half);
        // The noise grid is chosen on the class line alone: every response is the line times a
        // factor of magnitude at most 1 (an entry of a coherence's Cholesky factor, whose rows
        // have norm ≤ 1) that varies smoothly in log n, so what spreads above the coarse Nyquist
        // bin comes from the band's edges, where no response steps further than the line.
        let class_line: Vec<f64> = at_bin.iter().map(|at| at.map_or(0.0, |(_, _, amplitude)| amplitude)).collect();
        // Per output, per noise line, per bin up to the coarse Nyquist bin (the band ends below
        // it): the responses on the noise grid of `plans.decimation` road samples per noise sample.
        let coarse_responses = |plans: &CoarsePlans, design_inverse: &dyn ComplexToReal<f64>| -> Responses {
            let decimation = plans.decimation;
            let coarse_bins = design_len / (2 * decimation) + 1;
            let design: Vec<Vec<Vec<f64>>> = (0..outputs.len())
                .map(|o| {
                    (0..n_rows)
                        .map(|m| {
                            let j = o * n_rows + m;
                            at_bin[..coarse_bins]
                                .iter()
                                .map(|at| {
                                    at.map_or(0.0, |(i, t, amplitude)| {
                                        let (a, b) = (knots[i][j], knots[i + 1][j]);
                                        amplitude * (a + t * (b - a))
                                    })
                                })
                                .collect()
                        })
                        .collect()
                })
                .collect();
            let mut response: Vec<Vec<Option<Vec<f64>>>> = design
                .par_iter()
                .map(|per_noise| {
                    per_noise
                        .par_iter()
                        .map(|d| block_response(d, &window, decimation, fft_len, design_inverse, &*plans.forward))
                        .collect()
                })
                .collect();
            let scale = (decimation as f64).sqrt();
            let kept_bins = fft_len / (2 * decimation) + 1;
            // A footprint output's along-track average, as the gain of its FIR on each block bin.
            let along_track = if margin == 0 { vec![1.0] } else { footprint_weights(layout, dx_m, band) };
            let along_track_gain: Vec<f64> = (0..kept_bins)
                .into_par_iter()
                .map(|k| {
                    // cos(d·θ) for d = 1..=margin by the Chebyshev recurrence (one cosine per bin).
                    let cos_phase = (2.0 * std::f64::consts::PI * k as f64 / fft_len as f64).cos();
                    let (mut previous, mut current, mut sum) = (1.0, cos_phase, 0.0);
                    for d in 1..=margin {
                        sum += along_track[margin + d] * current;
                        (previous, current) = (current, 2.0 * cos_phase * current - previous);
                    }
                    along_track[margin] + 2.0 * sum
                })
                .collect();
            response.par_iter_mut().zip(outputs).for_each(|(per_noise, output)| {
                let footprint = matches!(output, RoadOutput::Track { contact: Contact::Footprint, .. });
                per_noise.par_iter_mut().flatten().for_each(|h| {
                    h.iter_mut()
                        .zip(&along_track_gain)
                        .for_each(|(x, g)| *x *= scale * if footprint { *g } else { 1.0 });
                });
            });
            response.into_iter().map(|per_noise| per_noise.into_iter().map(|h| h.map(Cow::Owned)).collect()).collect()
        };
        // The filter is made on the likely grid (the coarsest whose Nyquist frequency lies above
        // the band) while the check that picks the grid runs on the same plans, and made again
        // only where the check picks another grid.
        let likely_decimation = likely_decimation(dx_m, band, fft_len);
        let (likely, likely_inverse) = rayon::join(
            || CoarsePlans::new(fft_len, likely_decimation),
            || design_inverse(design_len, likely_decimation),
        );
        let (decimation, on_likely) = rayon::join(
            || {
                noise_decimation(
                    &full_block_response(&class_line, &window, fft_len, &likely, &*likely_inverse),
                    fft_len,
                )
            },
            || coarse_responses(&likely, &*likely_inverse),
        );
        let (plans, response) = if decimation == likely.decimation {
            (likely, on_likely)
        } else {
            let plans = CoarsePlans::new(fft_len, decimation);
            let response = coarse_responses(&plans, &*design_inverse(design_len, decimation));
            (plans, response)
        };
        Self::assemble(outputs, BlockGeometry { half, fft_len, margin, block_len }, plans, response)
    }

    /// Final samples per block.
    pub fn block_len(&self) -> usize {
        self.geometry.block_len
    }

    /// Bytes one generated block holds.
    pub fn block_bytes(&self) -> usize {
        self.geometry.block_bytes(self.outputs.len())
    }

    /// Samples [b·block_len, (b+1)·block_len) of every output of road `seed`; with
    /// `next_follows`, the noise block b + 1 shares with it is kept for it.
    ///
    /// The noise lines are drawn and transformed on scoped threads, as many at a time as the
    /// cores not taken by other blocks being generated, then each output sums them in line
    /// order and is transformed back on a thread of its own: the bits do not depend on the
    /// thread count. (Not rayon: a pool thread waiting inside a block's generation could pick
    /// up a ride that waits for that very block.)
    pub fn block(&self, seed: u64, b: i64, next_follows: bool) -> Vec<Vec<f64>> {
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let workers = (cores / (BLOCKS_IN_FLIGHT.fetch_add(1, Ordering::Relaxed) + 1)).max(1);
        let out = self.block_on(seed, b, workers, next_follows);
        BLOCKS_IN_FLIGHT.fetch_sub(1, Ordering::Relaxed);
        out
    }

    /// [`StreamDesign::block`] on `workers` threads.
    fn block_on(&self, seed: u64, b: i64, workers: usize, next_follows: bool) -> Vec<Vec<f64>> {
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
    fn noise_start(&self, b: i64) -> (i64, usize) {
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
    fn road_samples(&self, spectrum: &[Complex<f64>], shift: usize, buffers: Option<LineBuffers>) -> Vec<f64> {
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
    fn noise_spectrum(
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
    pub fn samples(&self, seed: u64, start: i64, len: usize) -> Vec<Vec<f64>> {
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
pub fn block_spans(start: i64, len: usize, block_len: usize) -> impl Iterator<Item = (i64, std::ops::Range<usize>)> {
    let s = block_len as i64;
    let end = start + len as i64;
    (start.div_euclid(s)..(end + s - 1).div_euclid(s))
        .map(move |b| (b, (start.max(b * s) - b * s) as usize..(end.min((b + 1) * s) - b * s) as usize))
}

/// The requested outputs of road realisation `seed` at the reference roughness
/// [`super::REFERENCE_GD_N0_M3`] (scale by sqrt(G_d(n0)/G_ref) for a class), streamed
/// ([`StreamDesign`]): `grid.n_samples` samples each from sample `first`, x = i·dx.
pub fn generate(
    layout: &SurfaceLayout,
    grid: &RoadGrid,
    seed: u64,
    outputs: &[RoadOutput],
    first: i64,
) -> Vec<Vec<f64>> {
    StreamDesign::new(layout, grid.dx_m, grid.band, grid.waviness, outputs).samples(seed, first, grid.n_samples)
}

/// e^(2πi·k·q/len) for q = 1..decimation (outer) and k = 0..=len/(2·decimation), each as
/// e^(2πi·j·S/len)·e^(2πi·r/len) for k·q = j·S + r from two short tables: within an ulp or
/// two of its own `sin_cos`, at a fraction of the cost.
fn phase_ramps(len: usize, decimation: usize) -> Vec<Vec<Complex<f64>>> {
    const S: usize = 256;
    let last = len / (2 * decimation);
    let root = |m: usize| Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * m as f64 / len as f64);
    let fine: Vec<Complex<f64>> = (0..S).map(root).collect();
    let coarse: Vec<Complex<f64>> = (0..=last * (decimation - 1) / S).map(|j| root(j * S)).collect();
    (1..decimation).map(|q| (0..=last).map(|k| coarse[k * q / S] * fine[k * q % S]).collect()).collect()
}

/// The Hann window of the impulse responses, at taps 0..=half (it is even, and zero at ±half).
fn hann_half(half: usize) -> Vec<f64> {
    (0..=half).into_par_iter().map(|k| 0.5 * (1.0 + (std::f64::consts::PI * k as f64 / half as f64).cos())).collect()
}

/// The block-grid response of a zero-phase filter given on the design grid: its centred
/// impulse response, tapered by `window` (taps 0..=half) and placed circularly, transformed;
/// on bins 0..=fft_len/(2d) for noise decimation d, from bins 0..=design_len/(2d) of `design`
/// (zero above them) through plans of lengths design_len/d and fft_len/d.
///
/// A design that is zero above bin design_len/(2d) has every d-th tap of its impulse response
/// in the coarse inverse; those taps, transformed, give the full response's bins divided by d
/// plus its bins above fft_len/(2d) folded onto them, which [`noise_decimation`] keeps below
/// [`DROPPED_RESPONSE_FRACTION`] of the peak. So d times fewer samples in both transforms.
fn block_response(
    design: &[f64],
    window: &[f64],
    decimation: usize,
    fft_len: usize,
    design_inverse: &dyn ComplexToReal<f64>,
    forward: &dyn RealToComplex<f64>,
) -> Option<Vec<f64>> {
    let half = window.len() - 1;
    let design_len = 2 * half;
    if design.iter().all(|&d| d == 0.0) {
        return None;
    }
    let mut spectrum: Vec<Complex<f64>> = design.iter().map(|&d| Complex::new(d, 0.0)).collect();
    let mut taps = design_inverse.make_output_vec();
    design_inverse.process(&mut spectrum, &mut taps).expect("sizes from the plan");
    // Zeros written, not calloc'd: the transform reads and then overwrites its input, and a
    // read of a never-written page maps the zero page, so the write after it would fault twice.
    let (coarse_len, coarse_half) = (fft_len / decimation, (half / decimation) as i64);
    let mut kernel = Vec::with_capacity(coarse_len);
    kernel.resize(coarse_len, 0.0);
    for k in -coarse_half..=coarse_half {
        // The design inverse is unnormalised (×design_len); the block inverse will be (×fft_len).
        let tap = taps[wrap(k, taps.len())] / design_len as f64 * window[k.unsigned_abs() as usize * decimation];
        kernel[wrap(k, coarse_len)] = tap / fft_len as f64 * decimation as f64;
    }
    let mut out = forward.make_output_vec();
    forward.process(&mut kernel, &mut out).expect("sizes from the plan");
    Some(out.iter().map(|c| c.re).collect())
}

/// The inverse on the noise grid of `decimation` (as `inverse` plans it) of the bins
/// 0..=len/(2·decimation) of a real signal's spectrum on a grid `decimation` times finer,
/// zero above them, turned to one phase of that grid: its DC bin is real, and its coarse
/// Nyquist bin stands for the fine grid's bins ±len/(2·decimation), whose terms sum to twice
/// its real part (decimation 1: the fine grid's own Nyquist bin, counted once).
fn coarse_inverse(turned: &mut [Complex<f64>], decimation: usize, inverse: &dyn ComplexToReal<f64>, out: &mut [f64]) {
    let nyquist = turned.len() - 1;
    turned[0].im = 0.0;
    turned[nyquist] = Complex::new(if decimation > 1 { 2.0 } else { 1.0 } * turned[nyquist].re, 0.0);
    inverse.process(turned, out).expect("sizes from the plan");
}

/// Index k of a circular buffer of `len` for |k| < len (no division per tap).
fn wrap(k: i64, len: usize) -> usize {
    if k < 0 {
        (k + len as i64) as usize
    } else {
        k as usize
    }
}

/// [`block_response`] of `design` without decimation, on every bin 0..=fft_len/2, from the
/// transforms of `plans` on its noise grid of d road samples per noise sample (none planned at
/// full length): the taps t ≡ r (mod d) of each phase r are the coarse inverse of the design
/// turned by e^(2πi·k·r/design_len), windowed and transformed on the coarse block grid, and
/// full bin k sums the phases' bins k mod (fft_len/d) turned by e^(−2πi·k·r/fft_len). The
/// design must be zero above the coarse Nyquist bin design_len/(2d), as the class line is on
/// the likely grid.
fn full_block_response(
    design: &[f64],
    window: &[f64],
    fft_len: usize,
    plans: &CoarsePlans,
    design_inverse: &dyn ComplexToReal<f64>,
) -> Vec<f64> {
    let d = plans.decimation;
    let half = window.len() - 1;
    let design_len = 2 * half;
    let (coarse_design, coarse_fft) = (design_len / d, fft_len / d);
    let nyquist = coarse_design / 2;
    assert!(design[nyquist + 1..].iter().all(|&x| x == 0.0), "the design reaches above the coarse Nyquist bin");
    let design_ramps = phase_ramps(design_len, d);
    let phases: Vec<Vec<Complex<f64>>> = (0..d)
        .into_par_iter()
        .map(|r| {
            let mut turned: Vec<Complex<f64>> = match r {
                0 => design[..=nyquist].iter().map(|&x| Complex::new(x, 0.0)).collect(),
                _ => design[..=nyquist].iter().zip(&design_ramps[r - 1]).map(|(&x, w)| w * x).collect(),
            };
            let mut taps = design_inverse.make_output_vec();
            coarse_inverse(&mut turned, d, design_inverse, &mut taps);
            // Tap t = d·j + r at j of the phase's block grid, normalised as `block_response`'s.
            let mut kernel = vec![0.0; coarse_fft];
            // j from ⌈(−half − r)/d⌉ to ⌊(half − r)/d⌋.
            let first = -(((half + r) / d) as i64);
            for j in first..=(half as i64 - r as i64).div_euclid(d as i64) {
                let t = d as i64 * j + r as i64;
                let tap = taps[wrap(j, coarse_design)] / design_len as f64 * window[t.unsigned_abs() as usize];
                kernel[wrap(j, coarse_fft)] = tap / fft_len as f64;
            }
            let mut out = plans.forward.make_output_vec();
            plans.forward.process(&mut kernel, &mut out).expect("sizes from the plan");
            if r > 0 {
                out.iter_mut().zip(&plans.phase_ramps[r - 1]).for_each(|(x, w)| *x *= w.conj());
            }
            out
        })
        .collect();
    // Bin k = m·coarse_fft + k′: a phase's bin k′ above its Nyquist is the conjugate of bin
    // coarse_fft − k′, its turn e^(−2πi·k′·r/fft_len) that bin's conjugated times e^(−2πi·r/d).
    // The response is real: only the real parts are summed. (d is a power of two.)
    let roots: Vec<Complex<f64>> =
        (0..d).map(|x| Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * x as f64 / d as f64)).collect();
    (0..=fft_len / 2)
        .into_par_iter()
        .map(|k| {
            let (m, k1) = (k / coarse_fft, k % coarse_fft);
            let (upper, bin, sign) = if k1 <= coarse_fft / 2 { (0, k1, 1.0) } else { (1, coarse_fft - k1, -1.0) };
            phases
                .iter()
                .enumerate()
                .map(|(r, phase)| {
                    let (root, x) = (roots[(r * (m + upper)) & (d - 1)], phase[bin]);
                    root.re * x.re - sign * root.im * x.im
                })
                .sum::<f64>()
        })
        .collect()
}

/// The noise grid [`noise_decimation`] picks unless the band's top lies within a response's
/// leakage of a coarse Nyquist frequency: the coarsest grid whose Nyquist, 1/(2dΔx), lies above
/// the band (the filter is made for it while that check runs).
fn likely_decimation(dx_m: f64, band: SpatialBand, fft_len: usize) -> usize {
    let mut d = 1;
    while 2 * d <= MAX_NOISE_DECIMATION && fft_len / (4 * d) >= 64 && 1.0 / (4.0 * d as f64 * dx_m) > band.hi_cpm {
        d *= 2;
    }
    d
}

/// Road samples per noise sample: the largest power of two d (up to
/// [`MAX_NOISE_DECIMATION`]) for which the block response of `fft_len` points is below
/// [`DROPPED_RESPONSE_FRACTION`] of its peak magnitude above bin fft_len/(2d).
///
/// Unit white noise drawn every d-th sample and scaled by sqrt(d) has the same spectrum as
/// unit white noise on every sample up to that bin, repeated above it; a filter that is zero
/// there makes of both the same stationary Gaussian road. The coarse draw needs d times
/// fewer noise samples and forward transforms d times shorter.
fn noise_decimation(response: &[f64], fft_len: usize) -> usize {
    let peak = response.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let quiet_above =
        |d: usize| response[fft_len / (2 * d) + 1..].iter().all(|x| x.abs() <= DROPPED_RESPONSE_FRACTION * peak);
    let mut d = 1;
    while 2 * d <= MAX_NOISE_DECIMATION && fft_len / (2 * d) >= 64 && quiet_above(2 * d) {
        d *= 2;
    }
    d
}

/// Taps at offsets −margin..=margin of the along-track average over a patch of `2h` samples:
/// the symmetric FIR closest, by weighted least squares, to the continuous average's response
/// sinc(π·f·2h) at every frequency f up to the Nyquist limit, the generated band [0, `top`
/// cycles/sample] weighted [`IN_BAND_WEIGHT`] times the rest; scaled to unit DC gain.
/// (Quadrature rules on the samples miss it by (πfΔx)²/3 at the band's top; an in-band-only
/// fit is exact there but rings above it.)
fn along_track_weights(h: f64, margin: usize, top: f64) -> Vec<f64> {
    const FIT_FREQUENCIES: usize = 1024;
    const IN_BAND_WEIGHT: f64 = 100.0;
    if margin == 0 {
        return vec![1.0];
    }
    let f = |j: usize| 0.5 * j as f64 / FIT_FREQUENCIES as f64;
    let weight = |j: usize| if f(j) <= top { IN_BAND_WEIGHT } else { 1.0 };
    let basis = DMatrix::from_fn(FIT_FREQUENCIES + 1, margin + 1, |j, k| {
        let c = if k == 0 { 1.0 } else { 2.0 * (2.0 * std::f64::consts::PI * f(j) * k as f64).cos() };
        weight(j) * c
    });
    let target = DVector::from_fn(FIT_FREQUENCIES + 1, |j, _| weight(j) * along_track_average(f(j), 2.0 * h));
    let taps = basis.svd(true, true).solve(&target, 1e-12).expect("U and V were computed");
    let dc = taps[0] + 2.0 * taps.iter().skip(1).sum::<f64>();
    (0..=2 * margin).map(|i| taps[i.abs_diff(margin)] / dc).collect()
}

/// Unit white noise of line `line` of road `seed` at samples first..first + out.len().
fn white_noise(seed: u64, line: u64, first: i64, out: &mut [f64]) {
    let tile_of = |i: i64| i.div_euclid(NOISE_TILE as i64);
    let mut i = first;
    let end = first + out.len() as i64;
    while i < end {
        let tile = tile_of(i);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(line);
        // Tiles left of x = 0 exist too (the filter reads before the road's start).
        rng.set_word_pos((tile as i128 + (1i128 << 62)) as u128 * TILE_WORDS);
        let tile_start = tile * NOISE_TILE as i64;
        let tile_end = (tile_start + NOISE_TILE as i64).min(end);
        for j in tile_start..tile_end {
            let x: f64 = StandardNormal.sample(&mut rng);
            if j >= i {
                out[(j - first) as usize] = x;
            }
        }
        i = tile_end;
    }
}

/// `f` of every item, `threads` at a time: the first of each batch on this thread, the others
/// on scoped threads of their own; in item order.
fn on_threads<T: Send, U: Send>(items: Vec<T>, threads: usize, f: impl Fn(T) -> U + Sync) -> Vec<U> {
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

/// Lower Cholesky factor of a positive semidefinite matrix, in place (row-major, lower part).
/// Pivots that vanish (lines fully coherent with earlier ones at long wavelengths) give a
/// zero column instead of a failure.
pub(super) fn semidefinite_cholesky(a: &mut [f64], n: usize) {
    const RELATIVE_PIVOT_FLOOR: f64 = 1e-12;
    for j in 0..n {
        let diag = a[j * n + j];
        let mut d = diag;
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= RELATIVE_PIVOT_FLOOR * diag {
            for i in j..n {
                a[i * n + j] = 0.0;
            }
            continue;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / l;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::psd::Welch;
    use crate::model::Params;
    use crate::road::spectrum::DEFAULT_WAVINESS;

    fn layout() -> SurfaceLayout {
        SurfaceLayout::new(&Params::default(), 5)
    }

    fn design(outputs: &[RoadOutput], ratio: usize) -> StreamDesign {
        design_on(&layout(), 0.02, outputs, ratio)
    }

    fn design_on(layout: &SurfaceLayout, dx_m: f64, outputs: &[RoadOutput], ratio: usize) -> StreamDesign {
        StreamDesign::with_block_ratio(layout, dx_m, SpatialBand::default(), DEFAULT_WAVINESS, outputs, ratio)
    }

    const FOOTPRINT: [RoadOutput; 2] = [
        RoadOutput::Track { track: 0, contact: Contact::Footprint },
        RoadOutput::Track { track: 1, contact: Contact::Footprint },
    ];

    #[test]
    fn a_road_depends_on_its_seed_not_on_how_it_is_read() {
        assert_read_alike(&layout(), 0.02);
    }

    #[test]
    fn a_road_on_the_coarse_noise_grid_does_not_depend_on_where_its_blocks_start() {
        // A 0.13 m patch on 1 cm samples: margins of 9 samples, so blocks start off the 4 cm
        // noise grid, by amounts that differ between block lengths.
        let mut layout = layout();
        layout.patch_length_m = 0.13;
        let d = design_on(&layout, 0.01, &FOOTPRINT, BLOCK_DESIGN_RATIO);
        assert_eq!((d.plans.decimation, d.geometry.margin % 4), (4, 1));
        assert_read_alike(&layout, 0.01);
    }

    /// Road 3 on `layout` at `dx_m` read across a block boundary and inside one block, and
    /// made of blocks twice as long.
    fn assert_read_alike(layout: &SurfaceLayout, dx_m: f64) {
        let design = |ratio: usize| design_on(layout, dx_m, &FOOTPRINT, ratio);
        let d = design(BLOCK_DESIGN_RATIO);
        let s = d.block_len() as u64;
        // One read across a block boundary against the same samples read inside a longer one.
        let long = d.samples(3, 0, 2 * s as usize + 10);
        let part = d.samples(3, s as i64 - 100, 300);
        for (a, b) in long.iter().zip(&part) {
            assert_eq!(&a[(s - 100) as usize..(s + 200) as usize], &b[..]);
        }
        // Blocks twice as long: the same filter on the same noise, equal up to round-off.
        let other = design(2 * BLOCK_DESIGN_RATIO);
        let wide = other.samples(3, 0, 2 * s as usize + 10);
        let scale = long[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst =
            long.iter().zip(&wide).flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max);
        assert!(worst < 1e-12 * scale, "block-size difference {worst:e} of {scale:e}");
        assert_ne!(d.samples(4, 0, 100), d.samples(3, 0, 100));
    }

    #[test]
    fn a_block_is_the_same_on_any_number_of_threads() {
        let d = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
        assert_eq!(d.noise_lines, [0, 1, 2, 3]);
        let alone = d.block_on(5, 1, 1, true);
        for workers in [2, 3, 16] {
            assert!(d.block_on(5, 1, workers, true) == alone, "{workers} threads change the road's bits");
        }
    }

    #[test]
    fn road_samples_are_the_road_grid_inverse_of_the_delayed_noise_spectrum() {
        // Against one inverse at the block's full length of the spectrum zero-padded and
        // delayed by `shift` road samples (sin_cos per bin), for every shift on the noise grid.
        let d = design_on(&layout(), 0.01, &FOOTPRINT, BLOCK_DESIGN_RATIO);
        let (n, dec) = (d.geometry.fft_len, d.plans.decimation);
        assert_eq!(dec, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        // Every bin up to the coarse Nyquist one, which is complex here (the road's is ~0).
        let spectrum: Vec<Complex<f64>> = (0..=n / (2 * dec))
            .map(|_| Complex::new(StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng)))
            .collect();
        let inverse = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        let first = d.geometry.half + d.geometry.margin;
        for shift in 0..dec {
            let mut full = vec![Complex::new(0.0, 0.0); n / 2 + 1];
            for (k, (f, s)) in full.iter_mut().zip(&spectrum).enumerate() {
                let (sin, cos) = (-2.0 * std::f64::consts::PI * (k * shift) as f64 / n as f64).sin_cos();
                *f = s * Complex::new(cos, sin);
            }
            full[0].im = 0.0;
            let mut line = inverse.make_output_vec();
            inverse.process(&mut full, &mut line).expect("sizes from the plan");
            let expected = &line[first..first + d.geometry.block_len];
            let scale = expected.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let got = d.road_samples(&spectrum, shift, None);
            let worst = got.iter().zip(expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-12 * scale, "shift {shift}: {worst:e} of {scale:e}");
        }
    }

    #[test]
    fn a_block_is_the_same_whether_its_noise_was_carried_or_drawn() {
        let d = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
        let drawn = d.block_on(5, 2, 1, true);
        let carried_lines = |d: &StreamDesign| d.carried_noise.lock().unwrap().lines.len();
        // Block 2 kept block 3's shared noise, once even where it is made again; a fresh design
        // has none to give.
        assert_eq!(carried_lines(&d), d.noise_lines.len());
        assert!(d.block_on(5, 2, 1, true) == drawn);
        assert_eq!(carried_lines(&d), d.noise_lines.len());
        let fresh = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
        fresh.block_on(5, 1, 1, true);
        let carried = fresh.block_on(5, 2, 1, true);
        // Block 1's noise taken by block 2, block 2's kept for block 3.
        assert_eq!(carried_lines(&fresh), d.noise_lines.len());
        assert!(carried == drawn, "carried noise changes the road's bits");
    }

    #[test]
    fn point_contact_reads_the_centre_lines_of_the_footprint_road() {
        let layout = SurfaceLayout::new(&Params::default(), 5);
        let centre = layout.tracks[1].centre_line;
        let point = design(&[RoadOutput::Track { track: 1, contact: Contact::Point }], BLOCK_DESIGN_RATIO);
        let line = design(&[RoadOutput::Line(centre), RoadOutput::Line(0)], BLOCK_DESIGN_RATIO);
        assert_eq!(point.noise_lines, [0, 1], "the centre lines lead the factor");
        assert_eq!(point.samples(9, 500, 1000)[0], line.samples(9, 500, 1000)[0]);
    }

    #[test]
    fn along_track_taps_follow_the_continuous_patch_average() {
        // 0.2 m patch on 0.01 m samples, band to 10 cycles/m: 0.1 cycles/sample.
        let (h, top) = (10.0, 0.1);
        let w = along_track_weights(h, 12, top);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let mut worst: f64 = 0.0;
        for j in 0..=1000 {
            let f = top * j as f64 / 1000.0;
            let response: f64 =
                w.iter().enumerate().map(|(i, x)| x * (2.0 * std::f64::consts::PI * f * (i as f64 - 12.0)).cos()).sum();
            worst = worst.max((response - along_track_average(f, 2.0 * h)).abs());
        }
        let largest = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        eprintln!("along-track FIR: worst response error {worst:.2e} over the band, largest tap {largest:.3e}");
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn same_seed_same_road_and_later_outputs_do_not_change_the_draw() {
        let l = layout();
        let grid = RoadGrid::covering(200.0, 0.02, SpatialBand::default(), DEFAULT_WAVINESS);
        let a = generate(&l, &grid, 7, &[RoadOutput::Line(3)], 0);
        assert_eq!(a, generate(&l, &grid, 7, &[RoadOutput::Line(3)], 0));
        // An output's row of the factor depends on the rows before it only.
        let b = generate(&l, &grid, 7, &[RoadOutput::Line(3), RoadOutput::Line(0)], 0);
        let scale = a[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(a[0].iter().zip(&b[0]).all(|(x, y)| (x - y).abs() <= 1e-12 * scale));
        let c = generate(&l, &grid, 8, &[RoadOutput::Line(3)], 0);
        assert_ne!(a[0], c[0]);
    }

    /// Band averages (1/3 octave) of the Welch PSD over several realisations of waviness w,
    /// against the class line, and of the measured coherence against γ_w(z), for the two wheel
    /// tracks (ρ = 2c) and two neighbouring lines of one footprint. Returns the worst errors
    /// (error, band centre cycles/m) of the PSD and of the coherence.
    fn worst_psd_and_coherence_errors(waviness: f64, dx_m: f64) -> ((f64, f64), (f64, f64)) {
        let l = layout();
        // 32 km records, 327 m segments: about 1500 segments over the realisations, so the
        // scatter of the lowest band (two bins) is about 2.5 %, well inside the 10 % bound.
        let grid = RoadGrid::covering(32_000.0, dx_m, SpatialBand::default(), waviness);
        let welch = Welch::new((327.68 / dx_m).round() as usize, 1.0 / grid.dx_m);
        let picked = [l.tracks[0].centre_line, l.tracks[1].centre_line, l.tracks[0].centre_line + 1];
        let nb = welch.n_bins();
        let mut auto = [vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]];
        let mut cross = [vec![0.0; nb], vec![0.0; nb]];
        let realisations = 8;
        for seed in 0..realisations {
            let outputs: Vec<RoadOutput> = picked.iter().map(|&i| RoadOutput::Line(i)).collect();
            let r = generate(&l, &grid, seed, &outputs, 0);
            for (acc, x) in auto.iter_mut().zip(&r) {
                acc.iter_mut().zip(welch.auto(x)).for_each(|(a, p)| *a += p);
            }
            for (acc, other) in cross.iter_mut().zip([&r[1], &r[2]]) {
                acc.iter_mut().zip(welch.cross(&r[0], other)).for_each(|(a, p)| *a += p.re);
            }
        }
        let rho = [picked[1], picked[2]].map(|i| l.lines_y_m[i] - l.lines_y_m[picked[0]]);
        let (mut worst_psd, mut worst_coh) = ((0.0f64, 0.0), (0.0f64, 0.0));
        let mut centre: f64 = 0.025;
        while centre < 8.5 {
            let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
            let bins: Vec<usize> = (1..nb).filter(|&k| (lo..hi).contains(&welch.frequency(k))).collect();
            let band_sum = |v: &Vec<f64>| bins.iter().map(|&k| v[k]).sum::<f64>();
            let expected: f64 =
                bins.iter().map(|&k| displacement_psd(REFERENCE_GD_N0_M3, welch.frequency(k), waviness)).sum();
            let measured = (band_sum(&auto[0]) + band_sum(&auto[1])) / (2.0 * realisations as f64);
            let error = (measured / expected - 1.0).abs();
            if error > worst_psd.0 {
                worst_psd = (error, centre);
            }
            for (pair, other) in [(0, 1), (1, 2)] {
                let measured = band_sum(&cross[pair]) / (band_sum(&auto[0]) * band_sum(&auto[other])).sqrt();
                let want =
                    bins.iter().map(|&k| lateral_coherence(welch.frequency(k), rho[pair], waviness)).sum::<f64>()
                        / bins.len() as f64;
                if (measured - want).abs() > worst_coh.0 {
                    worst_coh = ((measured - want).abs(), centre);
                }
            }
            centre *= 2f64.powf(1.0 / 3.0);
        }
        eprintln!(
            "w = {waviness}: road PSD: worst 1/3-octave band error {worst_psd:?}; coherence: worst error {worst_coh:?}"
        );
        (worst_psd, worst_coh)
    }

    #[test]
    fn welch_psd_follows_the_class_line_and_coherence_follows_z_k1() {
        let (psd, coh) = worst_psd_and_coherence_errors(DEFAULT_WAVINESS, 0.04);
        // Bounds set at 3× what the whole-record generator measured (0.031, 0.0092), kept for
        // the streamed road: it measures 0.081 (the lowest band, 0.025 cycles/m, two Welch
        // bins) and 0.014 with these seeds, 0.024 and 0.0062 over 40 realisations, so the
        // lowest band's excess here is scatter plus the Welch window's +2 % bias on the
        // steep spectrum, not the filter (fixed seeds: the estimates are deterministic).
        assert!(psd.0 < 0.095, "worst PSD band error {psd:?} (error, band centre cycles/m)");
        assert!(coh.0 < 0.028, "worst coherence error {coh:?} (error, band centre cycles/m)");
    }

    #[test]
    fn roads_of_waviness_3_follow_their_line_and_coherence() {
        let (psd, coh) = worst_psd_and_coherence_errors(3.0, 0.04);
        // 3× what the whole-record generator measured, 0.041 (the lowest band: the steeper
        // slope bends the Welch estimate more) and 0.012; the streamed road measures 0.095
        // (same band and seeds as above) and 0.018.
        assert!(psd.0 < 0.125, "worst PSD band error {psd:?} (error, band centre cycles/m)");
        assert!(coh.0 < 0.037, "worst coherence error {coh:?} (error, band centre cycles/m)");
    }

    #[test]
    fn noise_is_drawn_as_coarse_as_the_band_allows() {
        let band = SpatialBand::default();
        let decimation = |dx_m: f64| {
            let layout = layout();
            StreamDesign::new(&layout, dx_m, band, DEFAULT_WAVINESS, &FOOTPRINT).plans.decimation
        };
        // Coarse Nyquist 1/(2·d·Δx) above the band's 10 cycles/m: 12.5 at d = 4 on 1 cm.
        assert_eq!([0.01, 0.02, 0.04].map(decimation), [4, 2, 1]);
    }

    #[test]
    fn a_band_that_nears_the_likely_grids_nyquist_gets_the_grid_its_check_picks() {
        // 12.49 cycles/m on 1 cm samples: below the 4 cm grid's Nyquist (12.5), so that grid is
        // the likely one, but the window's leakage reaches past it.
        let band = SpatialBand { lo_cpm: 0.011, hi_cpm: 12.49 };
        let d = StreamDesign::new(&layout(), 0.01, band, DEFAULT_WAVINESS, &FOOTPRINT);
        let fft_len = d.geometry.fft_len;
        assert_eq!(likely_decimation(0.01, band, fft_len), 4);
        assert_eq!(likely_decimation(0.01, SpatialBand::default(), fft_len), 4);
        assert_eq!(d.plans.decimation, 2);
        // The whole filter is on that grid.
        assert_eq!(d.plans.forward.len(), fft_len / 2);
        assert_eq!(d.plans.inverse.len(), fft_len / 2);
        assert_eq!(d.plans.phase_ramps.len(), 1);
        let bins = fft_len / 4 + 1;
        assert!(d.response.iter().flatten().flatten().all(|h| h.len() == bins));
    }

    /// The class line of the default band on 1 cm samples, through the solver's design length,
    /// with a smooth coherence-like factor on it; its window; design_len; fft_len.
    fn smooth_default_design() -> (Vec<f64>, Vec<f64>, usize, usize) {
        let (dx_m, band, design_len) = (0.01, SpatialBand::default(), MAX_DESIGN_LEN);
        let (half, fft_len) = (design_len / 2, BLOCK_DESIGN_RATIO * design_len);
        let design: Vec<f64> = (0..=half)
            .map(|bin| {
                let n = bin as f64 / (design_len as f64 * dx_m);
                let factor = 1.0 / (1.0 + (n / 0.3).powi(2)).sqrt();
                if bin > 0 && band.contains(n) {
                    displacement_psd(1.0, n, DEFAULT_WAVINESS).sqrt() * factor
                } else {
                    0.0
                }
            })
            .collect();
        (design, hann_half(half), design_len, fft_len)
    }

    /// `design`'s block response on the noise grid of `d`, through plans of its own.
    fn response_on(design: &[f64], window: &[f64], d: usize, fft_len: usize) -> Vec<f64> {
        let design_len = 2 * (window.len() - 1);
        let mut planner = RealFftPlanner::<f64>::new();
        let (inverse, forward) = (planner.plan_fft_inverse(design_len / d), planner.plan_fft_forward(fft_len / d));
        block_response(&design[..=design_len / (2 * d)], window, d, fft_len, &*inverse, &*forward).unwrap()
    }

    #[test]
    fn responses_from_the_coarse_grid_are_the_full_grid_ones() {
        // The full-grid transforms define the response.
        let (design, window, _, fft_len) = smooth_default_design();
        let full = response_on(&design, &window, 1, fft_len);
        let d = noise_decimation(&full, fft_len);
        assert_eq!(d, 4, "12.5 cycles/m, the coarse Nyquist frequency, lies above the band");
        let coarse = response_on(&design, &window, d, fft_len);
        let peak = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = coarse.iter().zip(&full).map(|(c, f)| (c - f).abs()).fold(0.0, f64::max);
        eprintln!("coarse-grid responses: worst difference {:.2e} of the peak", worst / peak);
        // The full response above the cut, folded d − 1 times, plus round-off.
        assert!(worst <= (d - 1) as f64 * DROPPED_RESPONSE_FRACTION * peak, "{worst:e} of {peak:e}");
        assert_eq!(coarse.len(), fft_len / (2 * d) + 1);
    }

    #[test]
    fn the_grid_check_assembled_from_the_likely_grids_phases_is_the_full_grid_response() {
        // What the check compares with DROPPED_RESPONSE_FRACTION of the peak on each bin above a
        // cut: the phases must give the full-grid transforms' bins within those transforms' own
        // round-off, ε·log2(fft_len) of the peak (4.2e-15, below a half of the fraction).
        let (design, window, design_len, fft_len) = smooth_default_design();
        let full = response_on(&design, &window, 1, fft_len);
        let peak = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let round_off = f64::EPSILON * (fft_len as f64).log2() * peak;
        for d in [1, 2, 4] {
            let assembled = full_block_response(
                &design,
                &window,
                fft_len,
                &CoarsePlans::new(fft_len, d),
                &*design_inverse(design_len, d),
            );
            assert_eq!(assembled.len(), full.len());
            let worst = assembled.iter().zip(&full).map(|(a, f)| (a - f).abs()).fold(0.0, f64::max);
            eprintln!("d = {d}: assembled full response, worst difference {:.2e} of the peak", worst / peak);
            assert!(worst <= round_off, "d = {d}: {worst:e} of {peak:e}");
            assert_eq!(noise_decimation(&assembled, fft_len), noise_decimation(&full, fft_len), "d = {d}");
        }
    }

    #[test]
    fn roads_on_the_coarse_noise_grid_follow_their_line_and_coherence() {
        // The solver's 1 cm spacing draws the noise every 4 cm (see the test above): the same
        // statistics as the 4 cm road, whose noise is drawn on every sample.
        let (psd, coh) = worst_psd_and_coherence_errors(DEFAULT_WAVINESS, 0.01);
        assert!(psd.0 < 0.095, "worst PSD band error {psd:?} (error, band centre cycles/m)");
        assert!(coh.0 < 0.028, "worst coherence error {coh:?} (error, band centre cycles/m)");
    }
}
