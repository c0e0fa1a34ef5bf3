//! Second-order sections: analog prototypes, their bilinear (pre-warped) digital form, and the
//! streaming step shared by the CPU path, the WGSL shader's twin and `evaluate`.

use bytemuck::{Pod, Zeroable};
use rustfft::num_complex::Complex;

use super::real::{Arith, Coef};

pub type C64 = Complex<f64>;

/// A digital biquad y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) x, run in transposed
/// direct form II. The layout is shared with `shaders/integrate.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Biquad<R> {
    pub b0: R,
    pub b1: R,
    pub b2: R,
    pub a1: R,
    pub a2: R,
}

// SAFETY: five f32 fields, repr(C): no padding, every bit pattern valid.
unsafe impl Zeroable for Biquad<f32> {}
unsafe impl Pod for Biquad<f32> {}
unsafe impl Zeroable for Biquad<f64> {}
unsafe impl Pod for Biquad<f64> {}

impl<R: Arith> Biquad<R> {
    /// The section that passes its input unchanged (pads a weighting to a fixed count).
    pub fn identity() -> Self {
        Biquad { b0: R::ONE, b1: R::ZERO, b2: R::ZERO, a1: R::ZERO, a2: R::ZERO }
    }
}

impl Biquad<f64> {
    /// The same coefficients at another precision (rounded once, after the f64 design).
    pub fn cast<R: Arith>(&self) -> Biquad<R> {
        Biquad {
            b0: R::from_f64(self.b0),
            b1: R::from_f64(self.b1),
            b2: R::from_f64(self.b2),
            a1: R::from_f64(self.a1),
            a2: R::from_f64(self.a2),
        }
    }

    /// Frequency response at `freq_hz` for sampling rate `fs_hz`.
    pub fn response(&self, freq_hz: f64, fs_hz: f64) -> C64 {
        let z1 = C64::from_polar(1.0, -2.0 * std::f64::consts::PI * freq_hz / fs_hz);
        let z2 = z1 * z1;
        (self.b0 + z1 * self.b1 + z2 * self.b2) / (1.0 + z1 * self.a1 + z2 * self.a2)
    }
}

/// One step of a biquad with state `s` (transposed direct form II). The coefficients may be
/// scalars that every lane of `R` shares (`C` = f64 for lanes of f64): one broadcast each
/// instead of a lane-wide copy, the same bits.
#[inline(always)]
pub fn biquad_step<R: Arith, C: Coef<R>>(q: &Biquad<C>, s: &mut [R; 2], x: R) -> R {
    let (b0, b1, b2, a1, a2): (R, R, R, R, R) = (q.b0.into(), q.b1.into(), q.b2.into(), q.a1.into(), q.a2.into());
    let y = b0.mul_add(x, s[0]);
    s[0] = (-a1).mul_add(y, b1.mul_add(x, s[1]));
    s[1] = (-a2).mul_add(y, b2 * x);
    y
}

/// One step of a cascade of biquads, each with its own state.
#[inline(always)]
pub fn cascade_step<R: Arith, C: Coef<R>>(sections: &[Biquad<C>], states: &mut [[R; 2]], x: R) -> R {
    // An indexed loop: an iterator's `fold` is left out of line for eight f32 lanes, and so
    // compiled without the AVX of its caller.
    let mut y = x;
    for i in 0..sections.len().min(states.len()) {
        y = biquad_step(&sections[i], &mut states[i], y);
    }
    y
}

/// A cascade of f64 biquads whose state survives between calls: feed a long signal in
/// chunks of any size.
#[derive(Debug, Clone)]
pub struct SosFilter {
    sections: Vec<Biquad<f64>>,
    state: Vec<[f64; 2]>,
}

impl SosFilter {
    pub fn new(sections: Vec<Biquad<f64>>) -> Self {
        let state = vec![[0.0; 2]; sections.len()];
        SosFilter { sections, state }
    }

    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        cascade_step(&self.sections, &mut self.state, x)
    }
}

/// An analog second-order section (b0 + b1 s + b2 s²)/(a0 + a1 s + a2 s²) with the
/// frequency at which its digital form is pre-warped to be exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogSection {
    pub num: [f64; 3],
    pub den: [f64; 3],
    pub warp_hz: f64,
}

impl AnalogSection {
    pub fn response(&self, freq_hz: f64) -> C64 {
        let s = C64::new(0.0, 2.0 * std::f64::consts::PI * freq_hz);
        let poly = |c: &[f64; 3]| c[0] + s * c[1] + s * s * c[2];
        poly(&self.num) / poly(&self.den)
    }

    /// Bilinear transform with pre-warping at `warp_hz`, designed in f64.
    pub fn digital(&self, fs_hz: f64) -> Biquad<f64> {
        let w = 2.0 * std::f64::consts::PI * self.warp_hz;
        let k = w / (w / (2.0 * fs_hz)).tan();
        let map = |c: &[f64; 3]| {
            [c[0] + c[1] * k + c[2] * k * k, 2.0 * c[0] - 2.0 * c[2] * k * k, c[0] - c[1] * k + c[2] * k * k]
        };
        let (b, a) = (map(&self.num), map(&self.den));
        Biquad { b0: b[0] / a[0], b1: b[1] / a[0], b2: b[2] / a[0], a1: a[1] / a[0], a2: a[2] / a[0] }
    }
}

/// Response of a cascade of analog sections.
pub fn analog_response(sections: &[AnalogSection], freq_hz: f64) -> C64 {
    sections.iter().map(|s| s.response(freq_hz)).product()
}

/// Response of a cascade of digital sections.
pub fn digital_response(sections: &[Biquad<f64>], freq_hz: f64, fs_hz: f64) -> C64 {
    sections.iter().map(|s| s.response(freq_hz, fs_hz)).product()
}

/// 2nd-order Butterworth high-pass at `f_hz`: s²/(ω² + ω s/Q + s²), Q = 1/√2.
pub fn butterworth_high_pass(f_hz: f64) -> AnalogSection {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let s2 = 1.0 / (w * w);
    AnalogSection { num: [0.0, 0.0, s2], den: [1.0, std::f64::consts::SQRT_2 / w, s2], warp_hz: f_hz }
}

/// Low-pass with pole quality `q` at `f_hz`: 1/(1 + s/(Qω) + s²/ω²).
pub fn low_pass(f_hz: f64, q: f64) -> AnalogSection {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    AnalogSection { num: [1.0, 0.0, 0.0], den: [1.0, 1.0 / (q * w), 1.0 / (w * w)], warp_hz: f_hz }
}

/// A 4th-order Butterworth low-pass as two sections (Q = 0.5412 and 1.3066).
pub fn butterworth_low_pass_4(f_hz: f64) -> [AnalogSection; 2] {
    let q = |k: f64| 1.0 / (2.0 * (std::f64::consts::PI * (2.0 * k - 1.0) / 8.0).sin());
    [low_pass(f_hz, q(1.0)), low_pass(f_hz, q(2.0))]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_filtering_equals_one_pass() {
        let sections = vec![low_pass(3.0, 0.8).digital(500.0), butterworth_high_pass(0.5).digital(500.0)];
        let x: Vec<f64> = (0..5000).map(|i| ((i * 37 % 101) as f64 - 50.0) / 50.0).collect();
        let mut whole = SosFilter::new(sections.clone());
        let one: Vec<f64> = x.iter().map(|&v| whole.step(v)).collect();
        let mut chunked = SosFilter::new(sections);
        let mut two = Vec::new();
        for chunk in x.chunks(777) {
            two.extend(chunk.iter().map(|&v| chunked.step(v)));
        }
        assert_eq!(one, two);
    }

    #[test]
    fn bilinear_is_exact_at_the_warp_frequency() {
        let s = low_pass(10.0, 0.7);
        let d = s.digital(200.0);
        let (a, b) = (s.response(10.0), d.response(10.0, 200.0));
        assert!((a - b).norm() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn butterworth_4_is_3_db_down_at_its_corner_and_flat_below() {
        let bw = butterworth_low_pass_4(60.0);
        assert!((analog_response(&bw, 60.0).norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((analog_response(&bw, 6.0).norm() - 1.0).abs() < 1e-7);
    }

    #[test]
    fn streaming_step_matches_the_frequency_response() {
        let q = low_pass(5.0, 0.9).digital(1000.0);
        let mut s = [0.0; 2];
        let f = 7.0;
        let mut peak: f64 = 0.0;
        for i in 0..20_000 {
            let x = (2.0 * std::f64::consts::PI * f * i as f64 / 1000.0).sin();
            let y = biquad_step(&q, &mut s, x);
            if i > 10_000 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - q.response(f, 1000.0).norm()).abs() < 1e-3);
    }
}
