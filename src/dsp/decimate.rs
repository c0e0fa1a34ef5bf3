//! Decimation before the slow channels: the motion-sickness weighting Wf (0.08–0.63 Hz) and
//! the organ PSDs (up to 30 Hz) run at about 200 Hz instead of the solver rate.
//!
//! Why: Wf needs nothing above 2 Hz and the organ PSDs nothing above 30 Hz, so at 200 Hz Wf
//! runs five times less often and its poles sit 2.5·10⁻³ from z = 1 instead of 5·10⁻⁴ (the
//! state-variable sections keep them either way). 200 Hz rather than 10–20 Hz keeps the
//! bilinear frequency warping of Wf below 0.01 dB up to 2 Hz and leaves the organ bands
//! (≤ 30 Hz) below the anti-alias corner.

use super::filter::{butterworth_low_pass_4, StateVariable};

/// Target rate of the decimated channels (Hz).
pub(crate) const DECIMATED_RATE_HZ: f64 = 200.0;
/// Anti-alias corner as a fraction of the decimated rate: 60 Hz at 200 Hz keeps 30 Hz within
/// 0.02 dB and puts everything that folds onto 0–30 Hz (≥ 170 Hz) 42 dB down.
pub(crate) const ANTI_ALIAS_FRACTION: f64 = 0.3;

/// Integer decimation with a 4th-order Butterworth anti-alias filter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Decimation {
    /// Keep every `factor`-th sample.
    pub(crate) factor: u32,
    pub(crate) input_rate_hz: f64,
    pub(crate) output_rate_hz: f64,
    /// Anti-alias sections run at the input rate (identity when factor = 1).
    pub(crate) anti_alias: [StateVariable<f64>; 2],
}

impl Decimation {
    pub(crate) fn for_rate(input_rate_hz: f64) -> Self {
        let factor = (input_rate_hz / DECIMATED_RATE_HZ).round().max(1.0) as u32;
        let output_rate_hz = input_rate_hz / factor as f64;
        let anti_alias = if factor == 1 {
            [StateVariable::identity(), StateVariable::identity()]
        } else {
            butterworth_low_pass_4(ANTI_ALIAS_FRACTION * output_rate_hz).map(|s| s.digital(input_rate_hz))
        };
        Decimation { factor, input_rate_hz, output_rate_hz, anti_alias }
    }

    /// Response of the anti-alias filter at `freq_hz`.
    #[cfg(test)]
    pub(crate) fn anti_alias_response(&self, freq_hz: f64) -> super::filter::C64 {
        super::filter::digital_response(&self.anti_alias, freq_hz, self.input_rate_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn organ_bands_pass_the_anti_alias_filter() {
        let dec = Decimation::for_rate(1000.0);
        let at_30 = dec.anti_alias_response(30.0).norm();
        assert!((20.0 * at_30.log10()).abs() < 0.05, "{at_30}");
        let folded = dec.anti_alias_response(170.0).norm();
        assert!(20.0 * folded.log10() < -35.0, "{folded}");
    }
}
