//! Welch power spectral density: Hann window, 50 % overlap, one-sided, no detrending.
//! One estimator serves the road checks (auto and cross spectra of whole records) and the
//! organ metrics (segments accumulated chunk by chunk in `solve::accumulate`).

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;

pub(crate) type C64 = Complex<f64>;

/// Welch estimator for segments of `nperseg` samples at `fs` Hz.
#[derive(Clone)]
pub struct Welch {
    nperseg: usize,
    fs: f64,
    window: Vec<f64>,
    /// 1 / (fs Σ w²): the density scaling of one segment's periodogram.
    density_scale: f64,
    fft: Arc<dyn RealToComplex<f64>>,
}

impl Welch {
    pub(crate) fn new(nperseg: usize, fs: f64) -> Self {
        assert!(nperseg >= 2, "a Welch segment needs at least two samples");
        // Periodic Hann: the standard choice for overlapped spectral averaging.
        let window: Vec<f64> =
            (0..nperseg).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / nperseg as f64).cos()).collect();
        let power: f64 = window.iter().map(|w| w * w).sum();
        let fft = RealFftPlanner::new().plan_fft_forward(nperseg);
        Welch { nperseg, fs, window, density_scale: 1.0 / (fs * power), fft }
    }

    /// Segment length for a frequency resolution of at most `resolution_hz`: the next power
    /// of two of fs / resolution.
    pub(crate) fn nperseg_for(fs: f64, resolution_hz: f64) -> usize {
        ((fs / resolution_hz).ceil() as usize).next_power_of_two()
    }

    pub(crate) fn nperseg(&self) -> usize {
        self.nperseg
    }

    /// Bin spacing (Hz).
    pub fn resolution_hz(&self) -> f64 {
        self.fs / self.nperseg as f64
    }

    /// Number of one-sided bins, DC to Nyquist.
    pub(crate) fn n_bins(&self) -> usize {
        self.nperseg / 2 + 1
    }

    pub(crate) fn frequency(&self, bin: usize) -> f64 {
        bin as f64 * self.resolution_hz()
    }

    /// The FFT of one Hann-windowed segment, bins DC to Nyquist.
    pub(crate) fn windowed_spectrum(&self, segment: &[f64]) -> Vec<C64> {
        let mut buf: Vec<f64> = segment.iter().zip(&self.window).map(|(x, w)| x * w).collect();
        let mut spectrum = self.fft.make_output_vec();
        self.fft.process(&mut buf, &mut spectrum).expect("sizes from the plan");
        spectrum
    }

    /// One-sided factor of bin k: 2 except at DC and Nyquist.
    fn one_sided(&self, bin: usize) -> f64 {
        if bin == 0 || 2 * bin == self.nperseg {
            1.0
        } else {
            2.0
        }
    }

    /// Averaged one-sided cross spectral density S_xy (units² / Hz), E[X conj(Y)].
    /// Returns zeros when the record is shorter than one segment.
    pub(crate) fn cross(&self, x: &[f64], y: &[f64]) -> Vec<C64> {
        assert_eq!(x.len(), y.len());
        let mut acc = vec![C64::new(0.0, 0.0); self.n_bins()];
        let step = self.nperseg / 2;
        let mut count = 0usize;
        let mut start = 0;
        while start + self.nperseg <= x.len() {
            let fx = self.windowed_spectrum(&x[start..start + self.nperseg]);
            let fy = self.windowed_spectrum(&y[start..start + self.nperseg]);
            for (k, a) in acc.iter_mut().enumerate() {
                *a += fx[k] * fy[k].conj();
            }
            count += 1;
            start += step;
        }
        let norm = if count == 0 { 0.0 } else { self.density_scale / count as f64 };
        acc.iter().enumerate().map(|(k, a)| a * norm * self.one_sided(k)).collect()
    }

    /// The window (periodic Hann, `nperseg` samples).
    pub(crate) fn window(&self) -> &[f64] {
        &self.window
    }

    /// The averaged one-sided PSD (units² / Hz) from Σ |X_k|² over `segments` segments
    /// (bins from DC up), made in the sums' own storage; empty before the first segment.
    pub(crate) fn density(&self, mut sums: Vec<f64>, segments: usize) -> Vec<f64> {
        if segments == 0 {
            sums.clear();
            return sums;
        }
        let norm = self.density_scale / segments as f64;
        for (k, s) in sums.iter_mut().enumerate() {
            *s = *s * norm * self.one_sided(k);
        }
        sums
    }

    /// Averaged one-sided PSD (units² / Hz).
    pub(crate) fn auto(&self, x: &[f64]) -> Vec<f64> {
        self.cross(x, x).into_iter().map(|c| c.re).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_has_flat_density_equal_to_variance_over_nyquist() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(3);
        let fs = 100.0;
        let x: Vec<f64> = (0..200_000).map(|_| StandardNormal.sample(&mut rng)).collect();
        let psd = Welch::new(256, fs).auto(&x);
        let mean: f64 = psd[5..120].iter().sum::<f64>() / 115.0;
        // Unit variance spread over 0..fs/2: density 2/fs.
        assert!((mean - 2.0 / fs).abs() / (2.0 / fs) < 0.02, "{mean}");
    }
}
