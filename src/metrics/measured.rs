//! ISO 2631-1 evaluation of measured signals (`ridesweep evaluate`): the same weightings,
//! dose values, OVTV, MSDV and MSI as the sweeps, applied to a user's columns.
//!
//! As a measurement chain takes them (ISO 8041's instruments band-limit their input): each
//! column's mean is removed first, the 1 g of a DC-coupled accelerometer and any offset
//! (reported as `mean`), and every weighting starts from a steady state rather than from rest:
//! it first runs over the record's last settling time (1/f1 of its band-limiting high-pass),
//! whose outputs are dropped ([`primed`]), so the record is evaluated whole, from the state
//! the signal itself leaves the filter in (exact for a record of whole periods).

use serde::{Deserialize, Serialize};

use super::axes::AxisDefinition;
use super::comfort::{ovtv, point_vibration_total_values, ComfortLevel, IsoAxis};
use super::dose::{dose_of, DoseValues};
use super::sickness::{msdv_from_sum_sq, msi_pct, MsdvTotal, FORE_AFT_AXIS};
use super::signals::Signals;
use super::spine::{response_peaks, transfer_sections, SpinalDose, WorkingLife};
use super::weighting::Weighting;
use crate::dsp::decimate::Decimation;
use crate::dsp::filter::SosFilter;
use crate::error::{Error, Result};

/// Per-column results; keys that do not apply are null.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct ColumnReport {
    /// The column's mean, removed before everything else (m/s², rad/s² for rotational axes).
    pub(crate) mean: f64,
    /// Unweighted RMS of the column less its mean (m/s², rad/s² for rotational axes).
    pub(crate) rms: f64,
    pub(crate) weighting: Option<String>,
    pub(crate) axis: Option<String>,
    pub(crate) weighted_rms: Option<f64>,
    pub(crate) vdv: Option<f64>,
    pub(crate) mtvv: Option<f64>,
    pub(crate) crest_factor: Option<f64>,
    /// MSDV (m/s^1.5) through Wf.
    pub(crate) msdv: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub(crate) struct EvaluateReport {
    pub(crate) fs_hz: f64,
    pub(crate) samples: usize,
    pub(crate) duration_s: f64,
    pub(crate) columns: serde_json::Map<String, serde_json::Value>,
    /// Point vibration total values of the mapped points (m/s²).
    pub(crate) point_vtv: serde_json::Map<String, serde_json::Value>,
    pub(crate) ovtv: Option<f64>,
    pub(crate) comfort_level: Option<String>,
    /// MSDV of the column mapped to seat_z through Wf (m/s^1.5).
    pub(crate) msdv_z: Option<f64>,
    /// ISO 2631-1 Annex D's MSI: K_m·MSDV_z (%).
    pub(crate) msi_iso_pct: Option<f64>,
    /// The paper's total over the mapped vertical and rotational Wf channels (m/s^1.5).
    pub(crate) msdv: Option<f64>,
    /// The paper's MSI: K_m times its total (%).
    pub(crate) msi_pct: Option<f64>,
    /// The axes the paper's total sums, comma-separated.
    pub(crate) msdv_axes: Option<String>,
    /// MSDV of the column mapped to seat_x through Wf (fore-aft sickness; not in the total).
    pub(crate) msdv_x: Option<f64>,
    /// ISO 2631-5 spinal dose of the column mapped to seat_z (its mean removed first).
    pub(crate) spinal_dose: Option<SpinalDose>,
}

/// Lowest sampling rate for the spinal dose: twice the top of ISO 2631-5's 80 Hz band.
const SPINE_MIN_FS_HZ: f64 = 160.0;

/// ISO 2631-5 spinal dose of a seat's vertical acceleration sampled at `fs_hz` (its mean
/// removed: the standard's conditioned input): Formula 1's sections at that rate, its
/// positive peaks, Formulae 3 and 4.
fn spinal_dose(signal: &[f64], fs_hz: f64, column: &str) -> Result<SpinalDose> {
    if fs_hz < SPINE_MIN_FS_HZ {
        return Err(Error::input(format!(
            "column `{column}`: the ISO 2631-5 spinal dose needs a sampling rate of at least {SPINE_MIN_FS_HZ} Hz \
             (its band reaches 80 Hz); got {fs_hz} Hz"
        )));
    }
    let mut filter = SosFilter::new(transfer_sections().iter().map(|s| s.digital(fs_hz)).collect());
    let response: Vec<f64> = signal.iter().map(|&x| filter.step(x)).collect();
    let sum_6: f64 = response_peaks(&response).iter().map(|p| p.powi(6)).sum();
    Ok(SpinalDose::of(sum_6, signal.len() as f64 / fs_hz, &WorkingLife::default()))
}

/// Time a weighting needs to settle from rest (s): 1/f1 of its band-limiting high-pass.
pub(crate) fn settling_time_s(w: Weighting) -> f64 {
    1.0 / w.params().f1
}

/// Wf through the decimated path the sweeps use: anti-alias, keep every R-th sample, Wf at
/// the decimated rate. Returns the weighted samples and their spacing (s). The filters start
/// at rest: [`evaluate`] primes them ([`primed`]).
pub(crate) fn sickness_weighted(signal: &[f64], fs_hz: f64) -> (Vec<f64>, f64) {
    let dec = Decimation::for_rate(fs_hz);
    let mut anti_alias = SosFilter::new(dec.anti_alias.to_vec());
    let mut wf = SosFilter::new(Weighting::Wf.digital_sections(dec.output_rate_hz));
    let mut out = Vec::with_capacity(signal.len() / dec.factor as usize + 1);
    for (i, &x) in signal.iter().enumerate() {
        let y = anti_alias.step(x);
        if (i + 1) % dec.factor as usize == 0 {
            out.push(wf.step(y));
        }
    }
    (out, 1.0 / dec.output_rate_hz)
}

/// `signal` with its last `settle_s` (at most all of it, a whole number of `multiple`
/// samples) in front of it, ramped to join its first sample: a filter run over it, its first
/// n outputs dropped, meets the signal in the state the signal itself leaves it in instead
/// of at rest. For a record of whole periods that is the steady state (from rest, the
/// build-up costs a 0.16 Hz wave 1.5 % of its MSDV over 125 s); for another the join leaves a
/// transient of about that size. Returns the padded signal and n.
pub(crate) fn primed(signal: &[f64], fs_hz: f64, settle_s: f64, multiple: usize) -> (Vec<f64>, usize) {
    let wanted = (settle_s * fs_hz).ceil() as usize;
    let n = (wanted.min(signal.len()) / multiple) * multiple;
    let (tail, first) = (&signal[signal.len() - n..], signal.first().copied().unwrap_or(0.0));
    let jump = first - tail.last().copied().unwrap_or(first);
    let mut out: Vec<f64> = tail.iter().enumerate().map(|(k, x)| x + jump * (k + 1) as f64 / n as f64).collect();
    out.extend_from_slice(signal);
    (out, n)
}

/// The dose values of `signal` (its mean removed) weighted by `w`, the filters primed
/// ([`primed`]); with Wf also its MSDV.
fn weighted(signal: &[f64], fs_hz: f64, w: Weighting) -> (DoseValues, Option<f64>) {
    let settle_s = settling_time_s(w);
    if w == Weighting::Wf {
        let factor = Decimation::for_rate(fs_hz).factor as usize;
        let (padded, n) = primed(signal, fs_hz, settle_s, factor);
        let (y, dt) = sickness_weighted(&padded, fs_hz);
        let y = &y[n / factor..];
        let sum_sq: f64 = y.iter().map(|v| v * v).sum();
        (dose_of(y, dt), Some(msdv_from_sum_sq(sum_sq, dt)))
    } else {
        let (padded, n) = primed(signal, fs_hz, settle_s, 1);
        let mut f = SosFilter::new(w.digital_sections(fs_hz));
        let y: Vec<f64> = padded.iter().map(|&x| f.step(x)).collect();
        (dose_of(&y[n..], 1.0 / fs_hz), None)
    }
}

fn check_weighting(w: Weighting, fs_hz: f64, duration_s: f64, column: &str) -> Result<()> {
    let f2 = w.params().f2;
    if w != Weighting::Wf && fs_hz <= 2.2 * f2 {
        return Err(Error::input(format!(
            "column `{column}`: {w} needs a sampling rate above {:.0} Hz (its band limit is {f2} Hz); got {fs_hz} Hz",
            2.2 * f2
        )));
    }
    let settle = settling_time_s(w);
    if duration_s < settle {
        return Err(Error::input(format!(
            "column `{column}`: {duration_s:.2} s of signal is shorter than the {w} settling time ({settle} s = 1/f1)"
        )));
    }
    Ok(())
}

/// Evaluate `signals` at `fs_hz`: every column by `weighting` if given, mapped columns by
/// their axis's ISO weighting, with OVTV, comfort level, MSDV and MSI over the mapped axes.
pub(crate) fn evaluate(
    signals: &Signals,
    fs_hz: f64,
    weighting: Option<Weighting>,
    axes: &[(IsoAxis, String)],
) -> Result<EvaluateReport> {
    let samples = signals.samples();
    let duration_s = samples as f64 / fs_hz;
    for (i, (axis, column)) in axes.iter().enumerate() {
        if !signals.columns.iter().any(|(n, _)| n == column) {
            let names: Vec<&str> = signals.columns.iter().map(|(n, _)| n.as_str()).collect();
            return Err(Error::input(format!(
                "--axis {axis}={column}: {} has no numeric column `{column}` (columns: {})",
                signals.origin,
                names.join(", ")
            )));
        }
        if axes[..i].iter().any(|(a, _)| a == axis) {
            return Err(Error::input(format!("--axis {axis}: mapped twice")));
        }
    }
    let mut columns = serde_json::Map::new();
    let mut spinal = None;
    let mut comfort = Vec::new();
    let mut sickness = Vec::new();
    for (name, raw) in &signals.columns {
        let mean = raw.iter().sum::<f64>() / samples.max(1) as f64;
        let values: &[f64] = &raw.iter().map(|x| x - mean).collect::<Vec<f64>>();
        let rms = (values.iter().map(|v| v * v).sum::<f64>() / samples.max(1) as f64).sqrt();
        let mapped: Vec<IsoAxis> = axes.iter().filter(|(_, c)| c == name).map(|(a, _)| *a).collect();
        let mut report = ColumnReport {
            mean,
            rms,
            weighting: None,
            axis: None,
            weighted_rms: None,
            vdv: None,
            mtvv: None,
            crest_factor: None,
            msdv: None,
        };
        let w = mapped.first().map(|a| a.weighting()).or(weighting);
        if let Some(w) = w {
            check_weighting(w, fs_hz, duration_s, name)?;
            let (dose, msdv) = weighted(values, fs_hz, w);
            report.weighting = Some(w.to_string());
            report.weighted_rms = Some(dose.rms);
            report.vdv = Some(dose.vdv);
            report.mtvv = Some(dose.mtvv);
            report.crest_factor = Some(dose.crest_factor).filter(|c| c.is_finite());
            report.msdv = msdv;
            for axis in &mapped {
                let rms =
                    if axis.weighting() == w { dose.rms } else { weighted(values, fs_hz, axis.weighting()).0.rms };
                comfort.push((*axis, rms));
            }
        }
        if let Some(axis) = mapped.iter().find(|a| a.in_motion_sickness() || **a == FORE_AFT_AXIS) {
            check_weighting(Weighting::Wf, fs_hz, duration_s, name)?;
            let (_, msdv) = weighted(values, fs_hz, Weighting::Wf);
            report.msdv = msdv;
            sickness.push((*axis, msdv.expect("Wf gives an MSDV")));
        }
        if mapped.contains(&IsoAxis::SeatZ) {
            spinal = Some(spinal_dose(values, fs_hz, name)?);
        }
        report.axis = (!mapped.is_empty()).then(|| mapped.iter().map(|a| a.name()).collect::<Vec<_>>().join(","));
        columns.insert(name.clone(), serde_json::to_value(&report).expect("a report serialises"));
    }
    let ovtv_value = (!comfort.is_empty()).then(|| ovtv(&comfort));
    let paper = MsdvTotal { fore_aft: false, axes: AxisDefinition::Iso };
    let msdv = sickness.iter().any(|(a, _)| paper.includes(*a)).then(|| paper.of(sickness.iter().copied()));
    let msdv_x = sickness.iter().find(|(a, _)| *a == FORE_AFT_AXIS).map(|(_, m)| *m);
    let msdv_z = sickness.iter().find(|(a, _)| *a == IsoAxis::SeatZ).map(|(_, m)| *m);
    let summed: Vec<&str> = sickness.iter().filter(|(a, _)| paper.includes(*a)).map(|(a, _)| a.name()).collect();
    Ok(EvaluateReport {
        fs_hz,
        samples,
        duration_s,
        columns,
        point_vtv: point_vibration_total_values(&comfort)
            .into_iter()
            .map(|(p, v)| (p.name().to_string(), v.into()))
            .collect(),
        ovtv: ovtv_value,
        comfort_level: ovtv_value.map(|v| ComfortLevel::of(v).name().to_string()),
        msdv_z,
        msi_iso_pct: msdv_z.map(msi_pct),
        msdv,
        msi_pct: msdv.map(msi_pct),
        msdv_axes: msdv.map(|_| summed.join(", ")),
        msdv_x,
        spinal_dose: spinal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(amp: f64, f: f64, fs: f64, seconds: f64) -> Vec<f64> {
        (0..(fs * seconds) as usize).map(|i| amp * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin()).collect()
    }

    #[test]
    fn seat_z_sine_gives_the_weighted_rms_and_ovtv_of_its_weighting() {
        let fs = 1000.0;
        let signals = Signals {
            origin: "test".into(),
            columns: vec![("a".into(), sine(1.0, 5.0, fs, 60.0)), ("b".into(), sine(0.5, 0.2, fs, 60.0))],
            time_s: None,
        };
        let axes = vec![(IsoAxis::SeatZ, "a".to_string()), (IsoAxis::BackZ, "b".to_string())];
        let r = evaluate(&signals, fs, None, &axes).unwrap();
        let a: ColumnReport = serde_json::from_value(r.columns["a"].clone()).unwrap();
        // A 5 Hz sine through Wk: rms = |Wk(5)|/√2 (the start transient is a small share of 60 s).
        let want = Weighting::Wk.response(5.0).norm() / 2f64.sqrt();
        eprintln!(
            "evaluate: seat z weighted RMS {:.2e}, OVTV {:.2e} relative to the closed forms",
            a.weighted_rms.unwrap() / want - 1.0,
            r.ovtv.unwrap()
                / ((want.powi(2) + (0.4 * Weighting::Wd.response(0.2).norm() * 0.5 / 2f64.sqrt()).powi(2)).sqrt())
                - 1.0
        );
        // 3× the measured 4.7e-4 (the start transient of the weighting).
        assert!((a.weighted_rms.unwrap() / want - 1.0).abs() < 1.5e-3, "{a:?}");
        let b_rms = Weighting::Wd.response(0.2).norm() * 0.5 / 2f64.sqrt();
        let want_ovtv = (want.powi(2) + (0.4 * b_rms).powi(2)).sqrt();
        assert!((r.ovtv.unwrap() / want_ovtv - 1.0).abs() < 1.5e-3, "{:?} vs {want_ovtv}", r.ovtv);
        assert!(r.msdv.unwrap() > 0.0 && r.msi_pct.unwrap() > 0.0);
        // Seat z at 5 Hz, near the spine's resonance: one peak per cycle of |H(5 Hz)|, 300 of
        // them in 60 s; the bilinear sections' gain at 5 Hz and the sampled crests of the
        // cycles put it 7.7e-4 below.
        let dose = r.spinal_dose.unwrap();
        let h5 = crate::dsp::filter::analog_response(&transfer_sections(), 5.0).norm();
        let want = super::super::spine::DOSE_FACTOR * h5 * 300f64.powf(1.0 / 6.0);
        assert!((dose.dz_m_s2 / want - 1.0).abs() < 2e-3, "D_z {} against {want}", dose.dz_m_s2);
    }

    /// A DC-coupled accelerometer's 1 g does not change a thing: a 5 Hz, 1 m/s² sine on a
    /// 9.81 m/s² offset gives the sine's VDV, MTVV, crest factor and MSDV (to 1 %; measured
    /// below 10⁻¹¹). And the weightings start steady: the MSDV of 20 whole periods of a
    /// 0.16 Hz wave of any phase (a cosine starts at its crest) is that of the steady response,
    /// A·|Wf|/√2·√T with the digital chain's gain (measured within 1.6·10⁻⁴), not that less
    /// Wf's build-up from rest (−1.5 %).
    #[test]
    fn a_gravity_offset_and_the_filters_start_up_change_nothing() {
        let column = |x: Vec<f64>, fs: f64| -> ColumnReport {
            let signals = Signals { origin: "test".into(), columns: vec![("a".into(), x)], time_s: None };
            let r = evaluate(&signals, fs, None, &[(IsoAxis::SeatZ, "a".to_string())]).unwrap();
            serde_json::from_value(r.columns["a"].clone()).unwrap()
        };
        let fs = 1000.0;
        let sine = sine(1.0, 5.0, fs, 60.0);
        let offset: Vec<f64> = sine.iter().map(|x| x + 9.81).collect();
        let (plain, lifted) = (column(sine, fs), column(offset, fs));
        assert!((lifted.mean - 9.81).abs() < 1e-3, "the offset is reported: {}", lifted.mean);
        let pairs = [
            ("VDV", plain.vdv, lifted.vdv),
            ("MTVV", plain.mtvv, lifted.mtvv),
            ("crest factor", plain.crest_factor, lifted.crest_factor),
            ("MSDV", plain.msdv, lifted.msdv),
        ];
        for (name, a, b) in pairs {
            let (a, b) = (a.unwrap(), b.unwrap());
            eprintln!("{name}: sine {a:.6}, on 9.81 m/s² {b:.6} ({:+.1e})", b / a - 1.0);
            assert!((b / a - 1.0).abs() < 0.01, "{name}: {a} against {b} on the offset");
        }
        let (f, fs, t): (f64, f64, f64) = (0.16, 250.0, 125.0);
        let dec = Decimation::for_rate(fs);
        let wf = Weighting::Wf.digital_sections(dec.output_rate_hz);
        let gain =
            dec.anti_alias_response(f).norm() * crate::dsp::filter::digital_response(&wf, f, dec.output_rate_hz).norm();
        let steady = gain / 2f64.sqrt() * t.sqrt();
        for (name, phase) in [("cosine", std::f64::consts::FRAC_PI_2), ("sine", 0.0), ("phase 1 rad", 1.0)] {
            let wave = (0..(t * fs) as usize).map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / fs + phase).sin());
            let msdv = column(wave.collect(), fs).msdv.unwrap();
            eprintln!("MSDV of a 0.16 Hz {name}: {msdv:.6}, steady {steady:.6} ({:+.1e})", msdv / steady - 1.0);
            assert!((msdv / steady - 1.0).abs() < 0.01, "{name}: MSDV {msdv} against the steady {steady}");
        }
    }

    #[test]
    fn too_short_or_too_slow_signals_are_refused() {
        let short =
            Signals { origin: "t".into(), columns: vec![("a".into(), sine(1.0, 5.0, 1000.0, 1.0))], time_s: None };
        let err = evaluate(&short, 1000.0, Some(Weighting::Wk), &[]).unwrap_err();
        assert!(err.message.contains("settling time"), "{}", err.message);
        let slow =
            Signals { origin: "t".into(), columns: vec![("a".into(), sine(1.0, 5.0, 100.0, 60.0))], time_s: None };
        let err = evaluate(&slow, 100.0, Some(Weighting::Wk), &[]).unwrap_err();
        assert!(err.message.contains("sampling rate"), "{}", err.message);
    }
}
