//! Second-order sections: analog prototypes, their bilinear (pre-warped) digital form, and the
//! streaming step shared by the CPU path, the WGSL shader's twin and `evaluate`.
//!
//! The digital form is a trapezoidal state-variable filter in its state space
//! ([`StateVariable`]), not a direct form: the comfort and sickness weightings have poles near
//! z = 1 (Wf's 0.08 Hz at 200 Hz, the 0.4 Hz high-passes at 1 kHz), where a direct form's
//! a₁ ≈ −2 and a₂ ≈ 1 leave the poles' place to f32 rounding and amplify round-off by about
//! 1/(1 − r)². In f32 it costs what the transposed direct form cost, since the input reaches
//! the output through one multiply-add.

use bytemuck::{Pod, Zeroable};
use rustfft::num_complex::Complex;

use super::real::{Arith, Coef};

pub(crate) type C64 = Complex<f64>;

/// A digital second-order section, the pre-warped bilinear transform of an analog one, run
/// as a trapezoidal state-variable filter (Zavalishin's topology-preserving SVF) in its state
/// space: s₀ the band-pass and s₁ the low-pass integrator,
///
/// s₀' = s₀ − e·s₀ + g·(x − s₁),  s₁' = s₁ + g·s₀ + b·(x − s₁),  y = d·x + c₀·s₀ + c₁·s₁,
///
/// with e = 2(1 − a₁), g = 2a₂, b = 2a₃ from the SVF's a₁ = 1/(1 + γ(γ + k)), a₂ = γ·a₁,
/// a₃ = γ·a₂ (γ = ω₀/K). Every coefficient of the update is a small quantity (γ, γk, γ²)
/// kept in its own digits, and the update matrix is near-normal, so poles near z = 1 keep
/// their place in f32 and their round-off stays small; the input reaches the output through
/// one multiply-add. The layout is shared with `shaders/integrate.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StateVariable<R> {
    /// 2(1 − a₁): the state's decay per step.
    pub e: R,
    /// 2a₂: the coupling between the two states.
    pub g: R,
    /// 2a₃: the input's gain into the second state.
    pub b: R,
    /// Output gain on the first state.
    pub c0: R,
    /// Output gain on the second state.
    pub c1: R,
    /// Direct gain from input to output.
    pub d: R,
}

// SAFETY: six fields of one float type, repr(C): no padding, every bit pattern valid.
unsafe impl Zeroable for StateVariable<f32> {}
unsafe impl Pod for StateVariable<f32> {}
unsafe impl Zeroable for StateVariable<f64> {}
unsafe impl Pod for StateVariable<f64> {}

impl<R: Arith> StateVariable<R> {
    /// The section that passes its input unchanged (pads a weighting to a fixed count).
    pub(crate) fn identity() -> Self {
        StateVariable { e: R::ZERO, g: R::ZERO, b: R::ZERO, c0: R::ZERO, c1: R::ZERO, d: R::ONE }
    }
}

impl StateVariable<f64> {
    /// The same coefficients at another precision (rounded once, after the f64 design).
    pub(crate) fn cast<R: Arith>(&self) -> StateVariable<R> {
        StateVariable {
            e: R::from_f64(self.e),
            g: R::from_f64(self.g),
            b: R::from_f64(self.b),
            c0: R::from_f64(self.c0),
            c1: R::from_f64(self.c1),
            d: R::from_f64(self.d),
        }
    }
}

impl<C: Copy> StateVariable<C> {
    /// One step with state `s` (the band-pass and low-pass integrators), in the shader's
    /// order of operations. The coefficients may be scalars that every lane of `R` shares
    /// (`C` = f64 for lanes of f64): one broadcast each instead of a lane-wide copy, the same bits.
    #[inline(always)]
    pub(crate) fn step<R: Arith>(&self, s: &mut [R; 2], x: R) -> R
    where
        C: Coef<R>,
    {
        let (e, g, b, c0, c1, d): (R, R, R, R, R, R) =
            (self.e.into(), self.g.into(), self.b.into(), self.c0.into(), self.c1.into(), self.d.into());
        let y = d.mul_add(x, c0.mul_add(s[0], c1 * s[1]));
        let v = x - s[1];
        let (s0, s1) = (s[0], s[1]);
        s[0] = (s0 - e * s0) + g * v;
        s[1] = (s1 + g * s0) + b * v;
        y
    }

    /// Frequency response at `freq_hz` for sampling rate `fs_hz` of the coefficients as they
    /// run (after any rounding to `C`), from the step's state space.
    #[cfg(test)]
    pub(crate) fn response(&self, freq_hz: f64, fs_hz: f64) -> C64
    where
        C: Into<f64>,
    {
        let [e, g, b, c0, c1, d]: [f64; 6] = [self.e, self.g, self.b, self.c0, self.c1, self.d].map(Into::into);
        // s' = A s + B x with A = [[1 − e, −g], [g, 1 − b]], B = [g, b].
        let z = C64::from_polar(1.0, 2.0 * std::f64::consts::PI * freq_hz / fs_hz);
        let (p, q, r, t) = (z - (1.0 - e), C64::from(g), C64::from(-g), z - (1.0 - b));
        let det = p * t - q * r;
        let x0 = (t * g - q * b) / det;
        let x1 = (p * b - r * g) / det;
        d + x0 * c0 + x1 * c1
    }
}

/// One step of a cascade of sections, each with its own state.
#[inline(always)]
pub(crate) fn cascade_step<R: Arith, C: Coef<R>>(sections: &[StateVariable<C>], states: &mut [[R; 2]], x: R) -> R {
    // An indexed loop: an iterator's `fold` is left out of line for eight f32 lanes, and so
    // compiled without the AVX of its caller.
    let mut y = x;
    for i in 0..sections.len().min(states.len()) {
        y = sections[i].step(&mut states[i], y);
    }
    y
}

/// A cascade of f64 sections whose state survives between calls: feed a long signal in
/// chunks of any size.
#[derive(Debug, Clone)]
pub(crate) struct SosFilter {
    sections: Vec<StateVariable<f64>>,
    state: Vec<[f64; 2]>,
}

impl SosFilter {
    pub(crate) fn new(sections: Vec<StateVariable<f64>>) -> Self {
        let state = vec![[0.0; 2]; sections.len()];
        SosFilter { sections, state }
    }

    #[inline]
    pub(crate) fn step(&mut self, x: f64) -> f64 {
        cascade_step(&self.sections, &mut self.state, x)
    }
}

/// An analog second-order section (b0 + b1 s + b2 s²)/(a0 + a1 s + a2 s²) with the
/// frequency at which its digital form is pre-warped to be exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogSection {
    pub(crate) num: [f64; 3],
    pub(crate) den: [f64; 3],
    pub(crate) warp_hz: f64,
}

impl AnalogSection {
    pub(crate) fn response(&self, freq_hz: f64) -> C64 {
        let s = C64::new(0.0, 2.0 * std::f64::consts::PI * freq_hz);
        let poly = |c: &[f64; 3]| c[0] + s * c[1] + s * s * c[2];
        poly(&self.num) / poly(&self.den)
    }

    /// Bilinear transform with pre-warping at `warp_hz`, designed in f64. With s = ω₀·σ the section is
    /// (n₀ + n₁σ + n₂σ²)/(1 + kσ + σ²), and the transform maps σ to (1/g)·(z − 1)/(z + 1).
    /// A second-order denominator is required (every section here has one).
    pub(crate) fn digital(&self, fs_hz: f64) -> StateVariable<f64> {
        let [d0, d1, d2] = self.den;
        assert!(d0 > 0.0 && d2 > 0.0, "a second-order section needs den[0], den[2] > 0: {self:?}");
        let w0 = (d0 / d2).sqrt();
        let k = d1 / (d2 * w0);
        let [n0, n1, n2] = [self.num[0] / d0, self.num[1] * w0 / d0, self.num[2] * w0 * w0 / d0];
        let w = 2.0 * std::f64::consts::PI * self.warp_hz;
        let g = w0 * (w / (2.0 * fs_hz)).tan() / w;
        let a1 = 1.0 / (1.0 + g * (g + k));
        let (a2, a3) = (g * a1, g * g * a1);
        let (m0, m1, m2) = (n2, n1 - k * n2, n0 - n2);
        StateVariable {
            e: 2.0 * a1 * g * (g + k),
            g: 2.0 * a2,
            b: 2.0 * a3,
            c0: m1 * a1 + m2 * a2,
            c1: m2 * (1.0 - a3) - m1 * a2,
            d: m0 + m1 * a2 + m2 * a3,
        }
    }
}

/// Response of a cascade of analog sections.
pub fn analog_response(sections: &[AnalogSection], freq_hz: f64) -> C64 {
    sections.iter().map(|s| s.response(freq_hz)).product()
}

/// Response of a cascade of digital sections.
#[cfg(test)]
pub(crate) fn digital_response(sections: &[StateVariable<f64>], freq_hz: f64, fs_hz: f64) -> C64 {
    sections.iter().map(|s| s.response(freq_hz, fs_hz)).product()
}

/// 2nd-order Butterworth high-pass at `f_hz`: s²/(ω² + ω s/Q + s²), Q = 1/√2.
pub(crate) fn butterworth_high_pass(f_hz: f64) -> AnalogSection {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let s2 = 1.0 / (w * w);
    AnalogSection { num: [0.0, 0.0, s2], den: [1.0, std::f64::consts::SQRT_2 / w, s2], warp_hz: f_hz }
}

/// Low-pass with pole quality `q` at `f_hz`: 1/(1 + s/(Qω) + s²/ω²).
pub(crate) fn low_pass(f_hz: f64, q: f64) -> AnalogSection {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    AnalogSection { num: [1.0, 0.0, 0.0], den: [1.0, 1.0 / (q * w), 1.0 / (w * w)], warp_hz: f_hz }
}

/// A 4th-order Butterworth low-pass as two sections (Q = 0.5412 and 1.3066).
pub(crate) fn butterworth_low_pass_4(f_hz: f64) -> [AnalogSection; 2] {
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
        for s in [low_pass(10.0, 0.7), butterworth_high_pass(10.0)] {
            let (a, b) = (s.response(10.0), s.digital(200.0).response(10.0, 200.0));
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn butterworth_4_is_3_db_down_at_its_corner_and_flat_below() {
        let bw = butterworth_low_pass_4(60.0);
        assert!((analog_response(&bw, 60.0).norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((analog_response(&bw, 6.0).norm() - 1.0).abs() < 1e-7);
    }

    /// A 7 Hz sine through a 5 Hz low-pass: the streamed output's amplitude is the magnitude
    /// of the response the coefficients claim.
    #[test]
    fn streaming_step_matches_the_frequency_response() {
        let q = low_pass(5.0, 0.9).digital(1000.0);
        let mut s = [0.0; 2];
        let f = 7.0;
        let mut peak: f64 = 0.0;
        for i in 0..20_000 {
            let x = (2.0 * std::f64::consts::PI * f * i as f64 / 1000.0).sin();
            let y = q.step(&mut s, x);
            if i > 10_000 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - q.response(f, 1000.0).norm()).abs() < 1e-3);
    }

    /// The same analog section as the transposed direct form II biquad this module replaced
    /// (b and a from the pre-warped bilinear transform), stepped at precision `R`.
    fn direct_form<R: Arith>(s: &AnalogSection, fs_hz: f64) -> impl FnMut(R) -> R {
        let w = 2.0 * std::f64::consts::PI * s.warp_hz;
        let k = w / (w / (2.0 * fs_hz)).tan();
        let map = |c: &[f64; 3]| {
            [c[0] + c[1] * k + c[2] * k * k, 2.0 * c[0] - 2.0 * c[2] * k * k, c[0] - c[1] * k + c[2] * k * k]
        };
        let (b, a) = (map(&s.num), map(&s.den));
        let [b0, b1, b2, a1, a2] = [b[0] / a[0], b[1] / a[0], b[2] / a[0], a[1] / a[0], a[2] / a[0]].map(R::from_f64);
        let mut state = [R::ZERO; 2];
        move |x| {
            let y = b0.mul_add(x, state[0]);
            state[0] = (-a1).mul_add(y, b1.mul_add(x, state[1]));
            state[1] = (-a2).mul_add(y, b2 * x);
            y
        }
    }

    /// Poles near z = 1 in f32: a broadband signal (white noise high-passed at 1.5 Hz, like a
    /// body's pitch acceleration) through Wf's low-frequency sections at 200 Hz keeps about
    /// 2·10⁻³ of its level. The sections in f32 stay within 10⁻⁵ of themselves in f64 in RMS;
    /// the direct form they replaced is off by 10⁻² (so this test fails with it).
    #[test]
    fn f32_sections_keep_poles_near_z_1_where_a_direct_form_does_not() {
        let fs = 200.0;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut noise = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut high_pass = SosFilter::new(vec![butterworth_high_pass(1.5).digital(fs)]);
        let input: Vec<f64> = (0..24_000).map(|_| high_pass.step(noise())).collect();
        let wf = [butterworth_high_pass(0.08), low_pass(0.63, std::f64::consts::FRAC_1_SQRT_2), low_pass(0.25, 0.86)];
        let rms_error = |mut reference: Box<dyn FnMut(f64) -> f64>, mut candidate: Box<dyn FnMut(f32) -> f32>| {
            let (mut sq64, mut sq32, mut sq_in) = (0.0, 0.0, 0.0);
            for (i, &x) in input.iter().enumerate() {
                let (y64, y32) = (reference(x), candidate(x as f32) as f64);
                if i >= 4000 {
                    (sq64, sq32, sq_in) = (sq64 + y64 * y64, sq32 + y32 * y32, sq_in + x * x);
                }
            }
            ((sq32 / sq64).sqrt() - 1.0, (sq64 / sq_in).sqrt())
        };
        let sections: Vec<StateVariable<f64>> = wf.iter().map(|s| s.digital(fs)).collect();
        let sections32: Vec<StateVariable<f32>> = sections.iter().map(|s| s.cast()).collect();
        let mut states = (vec![[0.0f64; 2]; 3], vec![[0.0f32; 2]; 3]);
        let (s64, s32) = (&mut states.0, &mut states.1);
        let (error, kept) =
            rms_error(Box::new(|x| cascade_step(&sections, s64, x)), Box::new(|x| cascade_step(&sections32, s32, x)));
        assert!(kept < 1e-2, "the test needs a signal the sections mostly remove: {kept}");
        assert!(error.abs() < 1e-5, "state-variable sections in f32: {error}");
        let mut direct64: Vec<_> = wf.iter().map(|s| direct_form::<f64>(s, fs)).collect();
        let mut direct32: Vec<_> = wf.iter().map(|s| direct_form::<f32>(s, fs)).collect();
        let (error, _) = rms_error(
            Box::new(move |x| direct64.iter_mut().fold(x, |y, f| f(y))),
            Box::new(move |x| direct32.iter_mut().fold(x, |y, f| f(y))),
        );
        assert!(error.abs() > 1e-3, "the direct form should drift here: {error}");
    }
}
