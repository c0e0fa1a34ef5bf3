//! Dose values of a weighted acceleration, accumulated sample by sample: RMS, VDV, MTVV
//! (exponential running RMS, τ = 1 s) and the crest factor. The per-sample step is the one
//! the shader's twin runs; the accumulate pass folds the chunks' sums into ride totals.

use bytemuck::{Pod, Zeroable};
use serde::Serialize;

use crate::dsp::real::Arith;

/// Integration time of the running RMS behind MTVV (s), ISO 2631-1 §6.3.1.
pub(crate) const RUNNING_RMS_TAU_S: f64 = 1.0;

/// Partial sums of one weighted channel. Shared layout with `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DoseSums<R> {
    /// Σ a_w² over the samples.
    pub sum_sq: R,
    /// Σ a_w⁴ over the samples.
    pub sum_q4: R,
    /// max |a_w|.
    pub peak: R,
    /// max of the running mean square.
    pub max_running_ms: R,
}

// SAFETY: four R fields of one type, repr(C): no padding, all bit patterns valid.
unsafe impl Zeroable for DoseSums<f32> {}
unsafe impl Pod for DoseSums<f32> {}
unsafe impl Zeroable for DoseSums<f64> {}
unsafe impl Pod for DoseSums<f64> {}

/// Smoothing factor of the running mean square per sample: ms ← ms + α(a² − ms) with
/// α = 1 − e^(−Δt/τ), exact for the continuous exponential window at the samples.
pub(crate) fn running_ms_alpha(dt_s: f64) -> f64 {
    1.0 - (-dt_s / RUNNING_RMS_TAU_S).exp()
}

/// Advance the running mean square by one sample (always, so it is settled when
/// measurement starts).
#[inline(always)]
pub(crate) fn running_ms_step<R: Arith>(running_ms: &mut R, alpha: R, a: R) {
    *running_ms = alpha.mul_add(a * a - *running_ms, *running_ms);
}

/// Add one measured sample to the partial sums.
#[inline(always)]
pub(crate) fn dose_step<R: Arith>(sums: &mut DoseSums<R>, running_ms: R, a: R) {
    let a2 = a * a;
    sums.sum_sq += a2;
    sums.sum_q4 = a2.mul_add(a2, sums.sum_q4);
    sums.peak = sums.peak.max(a.abs());
    sums.max_running_ms = sums.max_running_ms.max(running_ms);
}

impl DoseSums<f64> {
    /// Dose values of `samples` samples at step `dt_s`.
    pub(crate) fn values(&self, samples: u64, dt_s: f64) -> DoseValues {
        let rms = (self.sum_sq / samples.max(1) as f64).sqrt();
        DoseValues {
            rms,
            vdv: (self.sum_q4 * dt_s).powf(0.25),
            mtvv: self.max_running_ms.sqrt(),
            crest_factor: if rms > 0.0 { self.peak / rms } else { f64::NAN },
        }
    }
}

/// Dose values of one weighted channel (m/s², VDV in m/s^1.75).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct DoseValues {
    pub(crate) rms: f64,
    pub(crate) vdv: f64,
    pub(crate) mtvv: f64,
    pub(crate) crest_factor: f64,
}

/// Stream a whole signal through the dose step (used by `evaluate` and the closed-form tests).
pub(crate) fn dose_of(signal: &[f64], dt_s: f64) -> DoseValues {
    let alpha = running_ms_alpha(dt_s);
    let mut sums = DoseSums::<f64>::default();
    let mut running = 0.0;
    for &a in signal {
        running_ms_step(&mut running, alpha, a);
        dose_step(&mut sums, running, a);
    }
    sums.values(signal.len() as u64, dt_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_rms_and_vdv_follow_their_closed_forms() {
        let (amp, f, fs, t) = (1.7, 3.0, 1000.0, 60.0);
        let n = (t * fs) as usize;
        let x: Vec<f64> = (0..n).map(|i| amp * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin()).collect();
        let d = dose_of(&x, 1.0 / fs);
        let rms = amp / 2f64.sqrt();
        let vdv = (3.0 * amp.powi(4) * t / 8.0).powf(0.25);
        eprintln!("sine: rms {} (closed form {rms}), vdv {} (closed form {vdv})", d.rms, d.vdv);
        assert!((d.rms / rms - 1.0).abs() < 1e-9);
        assert!((d.vdv / vdv - 1.0).abs() < 1e-9);
        assert!((d.crest_factor - 2f64.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn running_rms_of_a_step_rises_as_one_minus_exp() {
        let (amp, fs) = (2.0, 1000.0);
        let alpha = running_ms_alpha(1.0 / fs);
        let mut running = 0.0;
        for i in 1..=3000 {
            running_ms_step(&mut running, alpha, amp);
            let t = i as f64 / fs;
            let want = amp * (1.0 - (-t / RUNNING_RMS_TAU_S).exp()).sqrt();
            assert!((running.sqrt() - want).abs() < 1e-9, "t = {t}");
        }
        let x = vec![amp; 10_000];
        assert!((dose_of(&x, 1.0 / fs).mtvv - amp).abs() < 1e-3);
    }
}
