//! The filter of a road family, designed once and seed-free: the coherence factor of its lines
//! per spatial-frequency bin, its responses on the coarse noise grid, and the block geometry.

use std::borrow::Cow;
use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealToComplex};

use super::noise::CarriedNoise;
use super::plans::{coarse_inverse, design_inverse, phase_ramps, wrap, CoarsePlans};
use crate::road::shipped::{self, Responses};
use crate::road::spectrum::{displacement_psd, lateral_coherence, SpatialBand, REFERENCE_GD_N0_M3};
use crate::road::surface::{along_track_average, Contact, RoadOutput, SurfaceLayout};

/// Half-width of the rounded band edges, as a fraction of the band's narrowest feature (its
/// lower edge or its width): the Hann window's main lobe, ±2/(design length·Δx).
pub(crate) const EDGE_FRACTION: f64 = 0.05;

/// Longest design grid (samples): bounds the filter's memory where the band is very narrow.
pub(super) const MAX_DESIGN_LEN: usize = 1 << 18;

/// Frequencies per decade where the coherence factor is computed exactly.
const KNOTS_PER_DECADE: f64 = 256.0;

/// Largest part of a response's peak magnitude that may lie above the coarse noise grid's
/// Nyquist bin, where the block spectrum is cut (see [`noise_decimation`]).
pub(super) const DROPPED_RESPONSE_FRACTION: f64 = 1e-14;

/// Coarsest noise grid, in road samples per noise sample.
const MAX_NOISE_DECIMATION: usize = 8;

/// Block FFT length in design-grid lengths: half of each transform is output. (Four: three
/// quarters, 25 % less work per sample, but every filter's response twice as long: the 3-hour
/// ride then peaked at 265 MB instead of 128 MB, measured before the coarse noise grid cut
/// the responses to a quarter of their bins.)
pub(super) const BLOCK_DESIGN_RATIO: usize = 2;

/// The designed filter of one road family (layout, spectrum, spacing, outputs): seed-free.
pub struct StreamDesign {
    pub(crate) outputs: Vec<RoadOutput>,
    /// The noise lines the outputs depend on (columns of the factor that are not zero).
    pub(super) noise_lines: Vec<usize>,
    pub(super) geometry: BlockGeometry,
    /// The transforms on the design's noise grid.
    pub(super) plans: CoarsePlans,
    /// Per output, per noise line: the block-grid response (real, zero-phase) on bins
    /// 0..=fft_len/(2·decimation), 1/fft_len and sqrt(decimation) included; `None` where the
    /// output does not depend on that line.
    pub(super) response: Responses,
    pub(super) carried_noise: Mutex<CarriedNoise>,
}

/// The sizes of a design's blocks, known before it is designed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BlockGeometry {
    /// Taps each side of the impulse response.
    pub(crate) half: usize,
    pub(crate) fft_len: usize,
    /// Samples each side of a footprint output read by the along-track average.
    pub(crate) margin: usize,
    /// Final samples per block.
    pub(crate) block_len: usize,
}

impl BlockGeometry {
    /// The blocks [`StreamDesign::new`] makes for these arguments.
    pub(crate) fn new(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand, outputs: &[RoadOutput]) -> Self {
        Self::with_ratio(layout, dx_m, band, outputs, BLOCK_DESIGN_RATIO)
    }

    pub(super) fn with_ratio(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        outputs: &[RoadOutput],
        ratio: usize,
    ) -> Self {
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
    pub(crate) fn block_bytes(&self, outputs: usize) -> usize {
        outputs * self.block_len * std::mem::size_of::<f64>()
    }
}

/// Samples each side of a footprint output that its along-track average reads.
pub(crate) fn footprint_margin(layout: &SurfaceLayout, dx_m: f64) -> usize {
    (layout.patch_length_m / (2.0 * dx_m)).ceil() as usize + 2
}

/// The along-track average of the footprint (weights at offsets −margin..=margin, see
/// [`along_track_weights`]) for spacing `dx_m` and band `band`.
pub(crate) fn footprint_weights(layout: &SurfaceLayout, dx_m: f64, band: SpatialBand) -> Vec<f64> {
    along_track_weights(layout.patch_length_m / (2.0 * dx_m), footprint_margin(layout, dx_m), band.hi_cpm * dx_m)
}

/// `len` samples of `input` averaged along the track by `weights`: `out[i] = Σ_d w_d·input[i + d]`.
/// Tap by tap over the whole span: loops that vectorise (the first tap writes, so no zeroed
/// page is read before it is written).
pub(crate) fn along_track(weights: &[f64], input: &[f64], len: usize) -> Vec<f64> {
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
    /// ([`shipped`]), designed otherwise (its bins in parallel on the rayon pool: call
    /// it outside any lock a pool thread may wait on).
    pub(crate) fn new(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &[RoadOutput],
    ) -> Self {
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
    pub(crate) fn designed(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &[RoadOutput],
    ) -> Self {
        Self::with_block_ratio(layout, dx_m, band, waviness, outputs, BLOCK_DESIGN_RATIO)
    }

    pub(super) fn assemble(
        outputs: &[RoadOutput],
        geometry: BlockGeometry,
        plans: CoarsePlans,
        response: Responses,
    ) -> Self {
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
    pub(super) fn with_block_ratio(
        layout: &SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &[RoadOutput],
        ratio: usize,
    ) -> Self {
        let geometry = BlockGeometry::with_ratio(layout, dx_m, band, outputs, ratio);
        let design = FilterDesign::new(layout, dx_m, band, waviness, outputs, geometry);
        let (fft_len, design_len) = (geometry.fft_len, 2 * geometry.half);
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
                let full =
                    full_block_response(&design.class_line(), &design.window, fft_len, &likely, &*likely_inverse);
                noise_decimation(&full, fft_len)
            },
            || design.coarse_responses(&likely, &*likely_inverse),
        );
        let (plans, response) = if decimation == likely.decimation {
            (likely, on_likely)
        } else {
            let plans = CoarsePlans::new(fft_len, decimation);
            let response = design.coarse_responses(&plans, &*design_inverse(design_len, decimation));
            (plans, response)
        };
        Self::assemble(outputs, geometry, plans, response)
    }

    /// Final samples per block.
    pub(crate) fn block_len(&self) -> usize {
        self.geometry.block_len
    }

    /// Bytes one generated block holds.
    pub(crate) fn block_bytes(&self) -> usize {
        self.geometry.block_bytes(self.outputs.len())
    }
}

/// What a road family's responses are made from, on its design grid: the coherence factor at
/// knots across the band and, per bin, where the bin lies between them.
struct FilterDesign<'a> {
    layout: &'a SurfaceLayout,
    dx_m: f64,
    band: SpatialBand,
    outputs: &'a [RoadOutput],
    geometry: BlockGeometry,
    /// Rows of the factor: the track centre lines, then the outputs.
    n_rows: usize,
    /// Per knot, per output and noise line (`o·n_rows + m`): the factor's entry.
    knots: Vec<Vec<f64>>,
    /// Per design bin: the knot below it, the fraction to the next, and the class-line
    /// amplitude; `None` outside the band.
    at_bin: Vec<Option<(usize, f64, f64)>>,
    /// The Hann window of the impulse responses, taps 0..=half.
    window: Vec<f64>,
}

impl<'a> FilterDesign<'a> {
    fn new(
        layout: &'a SurfaceLayout,
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
        outputs: &'a [RoadOutput],
        geometry: BlockGeometry,
    ) -> Self {
        let rows = factor_rows(layout, outputs);
        let n_rows = rows.len();
        let knots = coherence_knots(layout, &rows, outputs.len(), band, waviness);
        let (log_lo, log_hi, n_knots) = knot_grid(band);
        let design_len = 2 * geometry.half;
        let dn = 1.0 / (design_len as f64 * dx_m);
        let at_bin: Vec<Option<(usize, f64, f64)>> = (0..design_len / 2 + 1)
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
        let window = hann_half(geometry.half);
        FilterDesign { layout, dx_m, band, outputs, geometry, n_rows, knots, at_bin, window }
    }

    /// The class line's amplitude per design bin. The noise grid is chosen on it alone: every
    /// response is the line times a factor of magnitude at most 1 (an entry of a coherence's
    /// Cholesky factor, whose rows have norm ≤ 1) that varies smoothly in log n, so what spreads
    /// above the coarse Nyquist bin comes from the band's edges, where no response steps
    /// further than the line.
    fn class_line(&self) -> Vec<f64> {
        self.at_bin.iter().map(|at| at.map_or(0.0, |(_, _, amplitude)| amplitude)).collect()
    }

    /// Per output, per noise line, per bin up to the coarse Nyquist bin (the band ends below
    /// it): the responses on the noise grid of `plans.decimation` road samples per noise sample.
    fn coarse_responses(&self, plans: &CoarsePlans, design_inverse: &dyn ComplexToReal<f64>) -> Responses {
        let BlockGeometry { half, fft_len, margin, .. } = self.geometry;
        let (decimation, n_rows) = (plans.decimation, self.n_rows);
        let coarse_bins = 2 * half / (2 * decimation) + 1;
        let design_of = |o: usize, m: usize| -> Vec<f64> {
            let j = o * n_rows + m;
            self.at_bin[..coarse_bins]
                .iter()
                .map(|at| {
                    at.map_or(0.0, |(i, t, amplitude)| {
                        let (a, b) = (self.knots[i][j], self.knots[i + 1][j]);
                        amplitude * (a + t * (b - a))
                    })
                })
                .collect()
        };
        let along_track = if margin == 0 { vec![1.0] } else { footprint_weights(self.layout, self.dx_m, self.band) };
        let gain = along_track_gain(&along_track, margin, fft_len, fft_len / (2 * decimation) + 1);
        let scale = (decimation as f64).sqrt();
        (0..self.outputs.len())
            .into_par_iter()
            .map(|o| {
                let footprint = matches!(self.outputs[o], RoadOutput::Track { contact: Contact::Footprint, .. });
                (0..n_rows)
                    .into_par_iter()
                    .map(|m| {
                        let design = design_of(o, m);
                        let mut h = block_response(
                            &design,
                            &self.window,
                            decimation,
                            fft_len,
                            design_inverse,
                            &*plans.forward,
                        )?;
                        h.iter_mut().zip(&gain).for_each(|(x, g)| *x *= scale * if footprint { *g } else { 1.0 });
                        Some(Cow::Owned(h))
                    })
                    .collect()
            })
            .collect()
    }
}

/// The rows of the factor: the track centre lines first, so that the point-contact road of a
/// seed is the centre lines of its every road, then each output as the lines it averages
/// before the along-track step. Column m of the factor is noise line m.
fn factor_rows(layout: &SurfaceLayout, outputs: &[RoadOutput]) -> Vec<Vec<usize>> {
    let lines_of = |o: &RoadOutput| -> Vec<usize> {
        match *o {
            RoadOutput::Line(i) => vec![i],
            RoadOutput::Track { track, contact: Contact::Point } => vec![layout.tracks[track].centre_line],
            RoadOutput::Track { track, contact: Contact::Footprint } => layout.tracks[track].lines.clone(),
        }
    };
    layout.tracks.iter().map(|t| vec![t.centre_line]).chain(outputs.iter().map(lines_of)).collect()
}

/// log10 of the band's edges and the number of knots across it.
fn knot_grid(band: SpatialBand) -> (f64, f64, usize) {
    let (log_lo, log_hi) = (band.lo_cpm.log10(), band.hi_cpm.log10());
    (log_lo, log_hi, ((log_hi - log_lo) * KNOTS_PER_DECADE).ceil() as usize + 1)
}

/// The factor's output rows at each knot: exact at [`KNOTS_PER_DECADE`] frequencies across the
/// band (its entries vary slowly with log n; linear in log n between knots, error ~1e-6).
/// The lines lie on a regular grid, so few separations recur: z·K1(z) once per distinct ρ,
/// and each pair of rows is the list of its line pairs' separations.
fn coherence_knots(
    layout: &SurfaceLayout,
    rows: &[Vec<usize>],
    n_outputs: usize,
    band: SpatialBand,
    waviness: f64,
) -> Vec<Vec<f64>> {
    let (n_rows, first_output_row) = (rows.len(), layout.tracks.len());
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
    let combination = |n: f64| -> Vec<f64> {
        let gamma: Vec<f64> = separations.iter().map(|&rho| lateral_coherence(n, rho, waviness)).collect();
        // The coherence of two rows: the mean of their lines' pairwise coherences.
        let mut coherence: Vec<f64> =
            row_pairs.iter().map(|pairs| pairs.iter().map(|&k| gamma[k]).sum::<f64>() / pairs.len() as f64).collect();
        semidefinite_cholesky(&mut coherence, n_rows);
        let mut row = vec![0.0; n_outputs * n_rows];
        for o in 0..n_outputs {
            let r = first_output_row + o;
            row[o * n_rows..o * n_rows + r + 1].copy_from_slice(&coherence[r * n_rows..=r * n_rows + r]);
        }
        row
    };
    let (log_lo, log_hi, n_knots) = knot_grid(band);
    let knot_log = |i: usize| log_lo + (log_hi - log_lo) * i as f64 / (n_knots - 1) as f64;
    (0..n_knots).into_par_iter().map(|i| combination(10f64.powf(knot_log(i)))).collect()
}

/// A footprint output's along-track average (`weights` at offsets −margin..=margin) as the
/// gain of its FIR on block bins 0..`bins` of an `fft_len`-point transform.
fn along_track_gain(weights: &[f64], margin: usize, fft_len: usize, bins: usize) -> Vec<f64> {
    (0..bins)
        .into_par_iter()
        .map(|k| {
            // cos(d·θ) for d = 1..=margin by the Chebyshev recurrence (one cosine per bin).
            let cos_phase = (2.0 * std::f64::consts::PI * k as f64 / fft_len as f64).cos();
            let (mut previous, mut current, mut sum) = (1.0, cos_phase, 0.0);
            for d in 1..=margin {
                sum += weights[margin + d] * current;
                (previous, current) = (current, 2.0 * cos_phase * current - previous);
            }
            weights[margin] + 2.0 * sum
        })
        .collect()
}

/// The Hann window of the impulse responses, at taps 0..=half (it is even, and zero at ±half).
pub(super) fn hann_half(half: usize) -> Vec<f64> {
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
pub(super) fn block_response(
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

/// [`block_response`] of `design` without decimation, on every bin 0..=fft_len/2, from the
/// transforms of `plans` on its noise grid of d road samples per noise sample (none planned at
/// full length): the taps t ≡ r (mod d) of each phase r are the coarse inverse of the design
/// turned by e^(2πi·k·r/design_len), windowed and transformed on the coarse block grid, and
/// full bin k sums the phases' bins k mod (fft_len/d) turned by e^(−2πi·k·r/fft_len). The
/// design must be zero above the coarse Nyquist bin design_len/(2d), as the class line is on
/// the likely grid.
pub(super) fn full_block_response(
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
pub(super) fn likely_decimation(dx_m: f64, band: SpatialBand, fft_len: usize) -> usize {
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
pub(super) fn noise_decimation(response: &[f64], fft_len: usize) -> usize {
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
/// cycles/sample] weighted `IN_BAND_WEIGHT` times the rest; scaled to unit DC gain.
/// (Quadrature rules on the samples miss it by (πfΔx)²/3 at the band's top; an in-band-only
/// fit is exact there but rings above it.)
pub(super) fn along_track_weights(h: f64, margin: usize, top: f64) -> Vec<f64> {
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

/// Lower Cholesky factor of a positive semidefinite matrix, in place (row-major, lower part).
/// Pivots that vanish (lines fully coherent with earlier ones at long wavelengths) give a
/// zero column instead of a failure.
fn semidefinite_cholesky(a: &mut [f64], n: usize) {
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
