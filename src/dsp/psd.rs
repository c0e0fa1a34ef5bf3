//! Welch power spectral density: Hann window, 50 % overlap, one-sided, no detrending.
//! One estimator serves the road checks (auto and cross spectra of whole records) and the
//! organ metrics (auto spectra streamed chunk by chunk, memory bounded by one segment).

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

pub type C64 = Complex<f64>;

/// Welch estimator for segments of `nperseg` samples at `fs` Hz.
#[derive(Clone)]
pub struct Welch {
    nperseg: usize,
    fs: f64,
    window: Vec<f64>,
    /// 1 / (fs Σ w²): the density scaling of one segment's periodogram.
    density_scale: f64,
    fft: Arc<dyn Fft<f64>>,
}

impl Welch {
    pub fn new(nperseg: usize, fs: f64) -> Self {
        assert!(nperseg >= 2, "a Welch segment needs at least two samples");
        // Periodic Hann: the standard choice for overlapped spectral averaging.
        let window: Vec<f64> =
            (0..nperseg).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / nperseg as f64).cos()).collect();
        let power: f64 = window.iter().map(|w| w * w).sum();
        let fft = FftPlanner::new().plan_fft_forward(nperseg);
        Welch { nperseg, fs, window, density_scale: 1.0 / (fs * power), fft }
    }

    /// Segment length for a frequency resolution of at most `resolution_hz`: the next power
    /// of two of fs / resolution.
    pub fn nperseg_for(fs: f64, resolution_hz: f64) -> usize {
        ((fs / resolution_hz).ceil() as usize).next_power_of_two()
    }

    pub fn nperseg(&self) -> usize {
        self.nperseg
    }

    /// Bin spacing (Hz).
    pub fn resolution_hz(&self) -> f64 {
        self.fs / self.nperseg as f64
    }

    /// Number of one-sided bins, DC to Nyquist.
    pub fn n_bins(&self) -> usize {
        self.nperseg / 2 + 1
    }

    pub fn frequency(&self, bin: usize) -> f64 {
        bin as f64 * self.resolution_hz()
    }

    fn windowed_spectrum(&self, segment: &[f64]) -> Vec<C64> {
        let mut buf: Vec<C64> = segment.iter().zip(&self.window).map(|(x, w)| C64::new(x * w, 0.0)).collect();
        self.fft.process(&mut buf);
        buf.truncate(self.n_bins());
        buf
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
    pub fn cross(&self, x: &[f64], y: &[f64]) -> Vec<C64> {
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

    /// Averaged one-sided PSD (units² / Hz).
    pub fn auto(&self, x: &[f64]) -> Vec<f64> {
        self.cross(x, x).into_iter().map(|c| c.re).collect()
    }
}

/// A Welch PSD fed chunk by chunk; keeps one segment of samples and the bins below `max_bin`.
#[derive(Clone)]
pub struct WelchStream {
    welch: Welch,
    buffer: Vec<f64>,
    sum: Vec<f64>,
    segments: usize,
}

impl WelchStream {
    /// Keep bins 0..=max_bin (clamped to Nyquist).
    pub fn new(welch: Welch, max_bin: usize) -> Self {
        let kept = (max_bin + 1).min(welch.n_bins());
        let capacity = welch.nperseg;
        WelchStream { welch, buffer: Vec::with_capacity(capacity), sum: vec![0.0; kept], segments: 0 }
    }

    pub fn push(&mut self, samples: &[f64]) {
        let n = self.welch.nperseg;
        for &s in samples {
            self.buffer.push(s);
            if self.buffer.len() == n {
                let spectrum = self.welch.windowed_spectrum(&self.buffer);
                for (k, acc) in self.sum.iter_mut().enumerate() {
                    *acc += spectrum[k].norm_sqr();
                }
                self.segments += 1;
                self.buffer.drain(..n / 2);
            }
        }
    }

    pub fn segments(&self) -> usize {
        self.segments
    }

    pub fn welch(&self) -> &Welch {
        &self.welch
    }

    /// The averaged PSD over the kept bins (units² / Hz); empty before the first segment.
    pub fn psd(&self) -> Vec<f64> {
        if self.segments == 0 {
            return Vec::new();
        }
        let norm = self.welch.density_scale / self.segments as f64;
        self.sum.iter().enumerate().map(|(k, s)| s * norm * self.welch.one_sided(k)).collect()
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

    #[test]
    fn streaming_equals_whole_record() {
        let x: Vec<f64> = (0..5000).map(|i| (i as f64 * 0.37).sin() + 0.1 * (i as f64 * 1.9).cos()).collect();
        let welch = Welch::new(512, 200.0);
        let whole = welch.auto(&x);
        let mut stream = WelchStream::new(welch.clone(), 100);
        for chunk in x.chunks(333) {
            stream.push(chunk);
        }
        let streamed = stream.psd();
        for k in 0..=100 {
            assert!((whole[k] - streamed[k]).abs() <= 1e-12 * whole[k].abs().max(1e-300), "bin {k}");
        }
    }
}
