//! Motion sickness, ISO 2631-1 Annex D: MSDV = (∫ a_wf² dt)^½ per channel and
//! MSI (%) = K_m·MSDV_z with K_m = 1/3 (a mixed population of adult men and women), MSDV_z
//! that of the seat's vertical axis. The source paper (Section 2.3) applies K_m to a total
//! instead, the root-sum-of-squares (factors 1) of five channels: its MSI is kept beside
//! ISO's and labelled as the paper's.
//!
//! Beyond the paper, the seat's fore-aft acceleration has a Wf channel of its own. ISO 2631-1
//! defines Wf for vertical motion only; horizontal motion sickness peaks in the same band
//! (near 0.2 Hz for fore-aft and lateral oscillation: Golding, Mueller & Gresty 2001, Aviat.
//! Space Environ. Med. 72(3); Donohew & Griffin 2004, ibid. 75(8)), and Wf-weighted fore-aft
//! and lateral MSDVs are how Turner & Griffin (1999, Ergonomics 42(3)) related road-vehicle
//! motion to sickness. The total leaves it out unless asked ([`MsdvTotal`]).

use super::axes::AxisDefinition;
use super::comfort::{IsoAxis, MeasurementPoint};

/// The fore-aft Wf channel: the seat's x axis, the motion of stop-and-go traffic.
pub(crate) const FORE_AFT_AXIS: IsoAxis = IsoAxis::SeatX;

/// K_m of ISO 2631-1 Annex D and of the paper's Eq. (33) (% per m/s^1.5).
pub(crate) const MSI_PCT_PER_MSDV: f64 = 1.0 / 3.0;
/// The exposures K_m rests on (ISO 2631-1 Annex D: from about 20 min to 6 h, s): an MSI of a
/// shorter or longer exposure is an extrapolation of the relation.
pub(crate) const ANNEX_D_EXPOSURE_S: (f64, f64) = (1200.0, 21_600.0);

/// MSDV (m/s^1.5) from Σ a_wf² of samples `dt_s` apart.
pub(crate) fn msdv_from_sum_sq(sum_sq: f64, dt_s: f64) -> f64 {
    (sum_sq * dt_s).sqrt()
}

/// Which Wf channels the total MSDV sums (root-sum-of-squares, factors 1): the paper's five
/// (seat, back and feet z, seat rx and ry) and, with `fore_aft`, the seat's x
/// (`[output] msdv_fore_aft`), over the channels as `axes` defines them. The rotations count
/// only with the paper's axes, where they are lever-armed m/s²: by ISO's definition they are
/// rad/s², which a sum of accelerations cannot take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct MsdvTotal {
    pub(crate) fore_aft: bool,
    pub(crate) axes: AxisDefinition,
}

impl MsdvTotal {
    pub(crate) fn includes(self, axis: IsoAxis) -> bool {
        let rotation = axis.point() == MeasurementPoint::SeatRotational;
        let paper_channel = axis.in_motion_sickness() && (self.axes == AxisDefinition::Paper || !rotation);
        paper_channel || (self.fore_aft && axis == FORE_AFT_AXIS)
    }

    /// The total of per-channel MSDVs (m/s^1.5); channels it does not include are skipped.
    pub(crate) fn of(self, channels: impl IntoIterator<Item = (IsoAxis, f64)>) -> f64 {
        channels.into_iter().filter(|(a, _)| self.includes(*a)).map(|(_, m)| m * m).sum::<f64>().sqrt()
    }
}

/// Motion sickness incidence (%) of an MSDV: ISO's of the seat's vertical MSDV, the paper's
/// of its total.
pub(crate) fn msi_pct(msdv_m_s15: f64) -> f64 {
    MSI_PCT_PER_MSDV * msdv_m_s15
}

#[cfg(test)]
mod tests {
    use super::super::measured::sickness_weighted;
    use super::super::weighting::Weighting;
    use super::*;
    use crate::dsp::decimate::Decimation;
    use crate::dsp::filter::digital_response;

    /// A 0.16 Hz sine through Wf (decimated path, as `evaluate` runs it): after the transient,
    /// MSDV² grows at the rate (A·|Wf(0.16 Hz)|)²/2 per second.
    #[test]
    fn msdv_of_a_0_16_hz_sine_through_wf() {
        let (amp, f, fs, t) = (0.8, 0.16, 1000.0, 600.0);
        let settle_s = 100.0;
        let x: Vec<f64> =
            (0..(t * fs) as usize).map(|i| amp * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin()).collect();
        let (y, dt) = sickness_weighted(&x, fs);
        let sum_sq: f64 = y[(settle_s / dt) as usize..].iter().map(|v| v * v).sum();
        let msdv = msdv_from_sum_sq(sum_sq, dt);
        let dec = Decimation::for_rate(fs);
        let wf = Weighting::Wf.digital_sections(dec.output_rate_hz);
        let gain = dec.anti_alias_response(f).norm() * digital_response(&wf, f, dec.output_rate_hz).norm();
        let want = (amp * gain / 2f64.sqrt()) * (t - settle_s).sqrt();
        let analog = (amp * Weighting::Wf.response(f).norm() / 2f64.sqrt()) * (t - settle_s).sqrt();
        eprintln!(
            "MSDV of a 0.16 Hz sine: {msdv:.5} (closed form {want:.5}, relative {:.2e}; analog Wf {analog:.5}, {:.2e})",
            msdv / want - 1.0,
            msdv / analog - 1.0
        );
        // 3× the measured 6.4e-12 and 8.8e-7.
        assert!((msdv / want - 1.0).abs() < 2e-11, "{msdv} vs {want}");
        assert!((msdv / analog - 1.0).abs() < 3e-6, "{msdv} vs {analog}");
    }
}
