//! The transforms of a design's blocks on its coarse noise grid, and the small pieces of FFT
//! arithmetic the design and the blocks share.

use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

/// The transforms of a filter's blocks on the noise grid of `decimation` road samples per
/// noise sample.
pub(super) struct CoarsePlans {
    /// Road samples per noise sample: the noise is drawn on a grid this much coarser, whose
    /// Nyquist frequency lies above every response (see [`noise_decimation`](super::design::noise_decimation)).
    pub(super) decimation: usize,
    /// The forward of the noise and of the responses (fft_len/decimation points).
    pub(super) forward: Arc<dyn RealToComplex<f64>>,
    /// The blocks' inverse, on the coarse noise grid (fft_len/decimation points).
    pub(super) inverse: Arc<dyn ComplexToReal<f64>>,
    /// e^(2πi·k·q/fft_len) for q = 1..decimation, on bins k = 0..=fft_len/(2·decimation): the
    /// delays between the noise grid and each phase of the road grid.
    pub(super) phase_ramps: Vec<Vec<Complex<f64>>>,
}

impl CoarsePlans {
    /// Planned side by side (mostly twiddle factors, a `sin_cos` each).
    pub(super) fn new(fft_len: usize, decimation: usize) -> Self {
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
pub(super) fn design_inverse(design_len: usize, decimation: usize) -> Arc<dyn ComplexToReal<f64>> {
    RealFftPlanner::<f64>::new().plan_fft_inverse(design_len / decimation)
}

/// A noise line's samples on the coarse grid and their spectrum (its transform's input and
/// output): the sizes of an inverse's output and input too.
pub(super) type LineBuffers = (Vec<f64>, Vec<Complex<f64>>);

/// e^(2πi·k·q/len) for q = 1..decimation (outer) and k = 0..=len/(2·decimation), each as
/// e^(2πi·j·S/len)·e^(2πi·r/len) for k·q = j·S + r from two short tables: within an ulp or
/// two of its own `sin_cos`, at a fraction of the cost.
pub(super) fn phase_ramps(len: usize, decimation: usize) -> Vec<Vec<Complex<f64>>> {
    const S: usize = 256;
    let last = len / (2 * decimation);
    let root = |m: usize| Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * m as f64 / len as f64);
    let fine: Vec<Complex<f64>> = (0..S).map(root).collect();
    let coarse: Vec<Complex<f64>> = (0..=last * (decimation - 1) / S).map(|j| root(j * S)).collect();
    (1..decimation).map(|q| (0..=last).map(|k| coarse[k * q / S] * fine[k * q % S]).collect()).collect()
}

/// The inverse on the noise grid of `decimation` (as `inverse` plans it) of the bins
/// 0..=len/(2·decimation) of a real signal's spectrum on a grid `decimation` times finer,
/// zero above them, turned to one phase of that grid: its DC bin is real, and its coarse
/// Nyquist bin stands for the fine grid's bins ±len/(2·decimation), whose terms sum to twice
/// its real part (decimation 1: the fine grid's own Nyquist bin, counted once).
pub(super) fn coarse_inverse(
    turned: &mut [Complex<f64>],
    decimation: usize,
    inverse: &dyn ComplexToReal<f64>,
    out: &mut [f64],
) {
    let nyquist = turned.len() - 1;
    turned[0].im = 0.0;
    turned[nyquist] = Complex::new(if decimation > 1 { 2.0 } else { 1.0 } * turned[nyquist].re, 0.0);
    inverse.process(turned, out).expect("sizes from the plan");
}

/// Index k of a circular buffer of `len` for |k| < len (no division per tap).
pub(super) fn wrap(k: i64, len: usize) -> usize {
    if k < 0 {
        (k + len as i64) as usize
    } else {
        k as usize
    }
}
