//! ISO 2631-5:2018 spinal dose of the seat's vertical acceleration (multiple shocks).
//!
//! - Clause 5.2, Formula 1: the seat-to-spine transfer function, one complex zero over six
//!   complex pole pairs, H(s) = (1 + 2ζ₁s/ω₁ + s²/ω₁²) / Π_k (1 + 2ζ_k s/ω_k + s²/ω_k²), unity
//!   at 0 Hz, its resonance near 5 Hz (ω = 31 rad/s). Formula 2 applies it to the seat's
//!   vertical acceleration; here it runs as six pre-warped bilinear sections at the solver's
//!   rate (checked against Formula 1 and the standard's own 256 Hz realisation, Annex D).
//! - Clause 5.3, Formula 3: the acceleration dose D_z = 1.07·(Σ A_i⁶)^(1/6) over the positive
//!   response peaks A_i (each the maximum between two zero crossings); Formula 4: the daily
//!   dose D_zd = D_z·(t_d/t_m)^(1/6), here for an 8-hour day of the ride.
//! - Annex C, Formulae C.1/C.2: the daily compressive stress S_d = m_z·D_zd with m_z =
//!   0.029 MPa per m/s² (the standard's 82 kg male; 0.025 for its 64 kg female).
//! - Annex C, Formulae C.3–C.5 and Tables C.1/C.2: over a working life of n years from age b,
//!   N days a year ([`WorkingLife`]), the stress variable
//!   R = [Σ_{i<n} (S_d·N^(1/6) / (S_u(b + i) − S_stat))⁶]^(1/6) with the ultimate strength
//!   S_u = 6.75 − S_age·age MPa and the static stress S_stat = m_z·9.81, and the probability of
//!   an adverse health effect (lumbar injury) P = 1 − exp(−(R/α)^β) of the Weibull model.
//!   The standard calls R below its 10 % level low and above its 90 % level very high.
//!
//! The constants are transcribed from the standard as the `phonometry` library states and
//! validates them (J. M. Requena Plens, `vibration/human/multiple_shock.py`, checked there
//! against the Annex C worked example and Annex D, Table D.1).

use serde::{Deserialize, Serialize};

use crate::dsp::filter::AnalogSection;

/// Formula 1's complex zero (ω₁ rad/s, ζ₁).
pub(crate) const TRANSFER_ZERO: (f64, f64) = (34.0, 0.35);
/// Formula 1's complex pole pairs (ω_k rad/s, ζ_k).
pub(crate) const TRANSFER_POLES: [(f64, f64); 6] =
    [(31.0, 0.21), (230.0, 0.88), (260.0, 0.80), (320.0, 0.40), (380.0, 0.75), (420.0, 0.65)];
/// Sections of the transfer function (one per pole pair).
pub const SPINE_SECTIONS: usize = TRANSFER_POLES.len();
/// Formula 3: the spine's amplitude factor and the Palmgren–Miner exponent.
pub const DOSE_FACTOR: f64 = 1.07;
pub(crate) const DOSE_EXPONENT: i32 = 6;
/// Annex C, Formula C.2: stress per acceleration dose of the standard's 82 kg male (MPa per m/s²).
pub(crate) const MZ_MPA_PER_M_S2: f64 = 0.029;
/// The working day the daily dose is scaled to (s).
pub(crate) const WORKING_DAY_S: f64 = 8.0 * 3600.0;
/// Annex C, Formula C.4: the lumbar spine's ultimate strength at age 0 (MPa).
pub(crate) const ULTIMATE_STRENGTH_MPA: f64 = 6.75;
/// Annex C: the gravity the static stress S_stat = m_z·g is taken at (m/s²).
pub(crate) const STATIC_GRAVITY_M_S2: f64 = 9.81;

/// The sex Annex C's constants are of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Sex {
    #[default]
    Male,
    Female,
}

impl Sex {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Sex::Male => "male",
            Sex::Female => "female",
        }
    }

    /// m_z (MPa per m/s², Formula C.2), S_age (MPa a year, Formula C.4), the Weibull α and β
    /// (Table C.1) and the R of 10, 50 and 90 % probability (Table C.2).
    fn constants(self) -> (f64, f64, (f64, f64), [f64; 3]) {
        match self {
            Sex::Male => (MZ_MPA_PER_M_S2, 0.052, (1.613, 2.799), [0.72, 1.42, 2.17]),
            Sex::Female => (0.025, 0.039, (0.959, 3.709), [0.52, 0.87, 1.20]),
        }
    }
}

/// Who is exposed, and for how long: the assumptions Annex C's assessment rests on
/// (`[exposure]` in a scenario file). The defaults are typical of a professional driver, not
/// the standard's (its worked example: age 20, 20 years, 120 days a year).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkingLife {
    /// Hours a day spent on the ride.
    pub(crate) daily_hours: f64,
    /// Age when the exposure starts (years).
    pub(crate) start_age_years: f64,
    /// Years of exposure.
    pub(crate) years: u32,
    /// Days of exposure a year.
    pub(crate) days_per_year: f64,
    pub(crate) sex: Sex,
}

impl Default for WorkingLife {
    fn default() -> Self {
        WorkingLife { daily_hours: 8.0, start_age_years: 20.0, years: 20, days_per_year: 240.0, sex: Sex::Male }
    }
}

impl WorkingLife {
    /// Refuses a working life the standard's model cannot take (`origin` names the table).
    pub(crate) fn validate(&self, origin: &str) -> Result<(), String> {
        let oldest = self.start_age_years + self.years.saturating_sub(1) as f64;
        if !(self.daily_hours > 0.0 && self.daily_hours <= 24.0) {
            return Err(format!("{origin}.daily_hours = {}: expected 0 < hours <= 24", self.daily_hours));
        }
        if !(self.days_per_year > 0.0 && self.days_per_year <= 366.0) {
            return Err(format!("{origin}.days_per_year = {}: expected 0 < days <= 366", self.days_per_year));
        }
        if self.years == 0 || self.start_age_years.is_nan() || self.start_age_years < 0.0 {
            return Err(format!("{origin}: expected years >= 1 and start_age_years >= 0"));
        }
        if self.strength_above_static_mpa(oldest) <= 0.0 {
            return Err(format!(
                "{origin}: at age {oldest} the spine's ultimate strength of ISO 2631-5 Formula C.4 is below its static stress"
            ));
        }
        Ok(())
    }

    /// S_u − S_stat at `age_years` (MPa): Formula C.4's ultimate strength less the static stress.
    fn strength_above_static_mpa(&self, age_years: f64) -> f64 {
        let (mz, s_age, _, _) = self.sex.constants();
        ULTIMATE_STRENGTH_MPA - s_age * age_years - mz * STATIC_GRAVITY_M_S2
    }

    /// R of Formula C.3 and P of Formula C.5 for the daily dose of `dz_m_s2` measured over
    /// `measured_s`, a day being `daily_hours` of the same.
    pub(crate) fn risk(&self, dz_m_s2: f64, measured_s: f64) -> (f64, f64) {
        let (mz, _, (alpha, beta), _) = self.sex.constants();
        let daily_dose = dz_m_s2 * (self.daily_hours * 3600.0 / measured_s).powf(1.0 / DOSE_EXPONENT as f64);
        let numerator = mz * daily_dose * self.days_per_year.powf(1.0 / DOSE_EXPONENT as f64);
        let sum: f64 = (0..self.years)
            .map(|i| (numerator / self.strength_above_static_mpa(self.start_age_years + i as f64)).powi(DOSE_EXPONENT))
            .sum();
        let r = sum.powf(1.0 / DOSE_EXPONENT as f64);
        (r, 1.0 - (-(r / alpha).powf(beta)).exp())
    }
}

/// Formula 1 as analog sections: the zero with the first (lowest) pole pair, then the other
/// pole pairs, each pre-warped at its pole's frequency.
pub fn transfer_sections() -> [AnalogSection; SPINE_SECTIONS] {
    let quadratic = |(w, zeta): (f64, f64)| [1.0, 2.0 * zeta / w, 1.0 / (w * w)];
    std::array::from_fn(|k| AnalogSection {
        num: if k == 0 { quadratic(TRANSFER_ZERO) } else { [1.0, 0.0, 0.0] },
        den: quadratic(TRANSFER_POLES[k]),
        warp_hz: TRANSFER_POLES[k].0 / (2.0 * std::f64::consts::PI),
    })
}

/// The dose of a ride from its Σ A_i⁶ over `measured_s` of riding.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpinalDose {
    /// D_z (m/s²), Formula 3.
    pub dz_m_s2: f64,
    /// D_zd of an 8-hour day of the ride (m/s²), Formula 4.
    pub(crate) dzd_8h_m_s2: f64,
    /// S_d of that day (MPa), Formula C.1.
    pub sd_mpa: f64,
    /// Annex C's R over the working life (Formula C.3), and its probability of an adverse
    /// health effect, P (0–1, Formula C.5).
    pub(crate) r_factor: f64,
    pub(crate) injury_probability: f64,
}

impl SpinalDose {
    /// Of Σ A⁶ over `measured_s`, and its risk over the working life `life`.
    pub fn of(peaks_sum_6: f64, measured_s: f64, life: &WorkingLife) -> Self {
        let dz_m_s2 = DOSE_FACTOR * peaks_sum_6.powf(1.0 / DOSE_EXPONENT as f64);
        let dzd_8h_m_s2 = dz_m_s2 * (WORKING_DAY_S / measured_s).powf(1.0 / DOSE_EXPONENT as f64);
        let (r_factor, injury_probability) = life.risk(dz_m_s2, measured_s);
        SpinalDose { dz_m_s2, dzd_8h_m_s2, sd_mpa: MZ_MPA_PER_M_S2 * dzd_8h_m_s2, r_factor, injury_probability }
    }

    /// None of it (the spectral path: peaks are not a function of the spectrum alone).
    pub(crate) const NONE: SpinalDose = SpinalDose {
        dz_m_s2: f64::NAN,
        dzd_8h_m_s2: f64::NAN,
        sd_mpa: f64::NAN,
        r_factor: f64::NAN,
        injury_probability: f64::NAN,
    };
}

/// The positive peaks of `response`: the maximum of each run of positive samples (a run
/// still open at the end counts, as the standard's record ends its last half-cycle).
pub fn response_peaks(response: &[f64]) -> Vec<f64> {
    let mut peaks = Vec::new();
    let mut peak = 0.0f64;
    for &y in response {
        if y > 0.0 {
            peak = peak.max(y);
        } else if peak > 0.0 {
            peaks.push(peak);
            peak = 0.0;
        }
    }
    if peak > 0.0 {
        peaks.push(peak);
    }
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::filter::{analog_response, digital_response};
    use crate::model::response::C64;

    /// Annex D, Table D.1: the standard's own digital realisation of Formula 1 at 256 Hz
    /// (12 numerator and 12 denominator coefficients), as `phonometry` transcribes it.
    const ANNEX_D_FS_HZ: f64 = 256.0;
    const ANNEX_D_B: [f64; 12] = [
        -0.000005710,
        0.000020010,
        0.001373900,
        0.014541920,
        0.025152310,
        -0.014242050,
        -0.044262840,
        -0.008888510,
        0.017715720,
        0.010216420,
        0.002030740,
        0.000055980,
    ];
    const ANNEX_D_A: [f64; 12] = [
        1.0,
        -3.323217600,
        4.256126150,
        -1.980417270,
        -1.488735470,
        3.329511290,
        -2.949072140,
        1.653403410,
        -0.635677800,
        0.167519420,
        -0.028076980,
        0.002348730,
    ];

    fn annex_d(f_hz: f64) -> f64 {
        let z1 = C64::from_polar(1.0, -2.0 * std::f64::consts::PI * f_hz / ANNEX_D_FS_HZ);
        let poly = |c: &[f64]| c.iter().rev().fold(C64::new(0.0, 0.0), |acc, &k| acc * z1 + k);
        (poly(&ANNEX_D_B) / poly(&ANNEX_D_A)).norm()
    }

    /// Formula 1 is unity at 0 Hz and resonates near 5 Hz; it and its bilinear sections at
    /// 1 kHz and 400 Hz (the solver's rates) agree with the standard's Annex D filter within
    /// the clause's magnitude tolerance (±0.04 up to 40 Hz, ±0.08 up to 80 Hz).
    #[test]
    fn the_transfer_function_is_the_standards() {
        let sections = transfer_sections();
        assert!((analog_response(&sections, 0.0).norm() - 1.0).abs() < 1e-12);
        let peak_hz = (1..2000)
            .map(|i| i as f64 * 0.01)
            .max_by(|a, b| analog_response(&sections, *a).norm().total_cmp(&analog_response(&sections, *b).norm()));
        let peak_hz = peak_hz.unwrap();
        assert!((4.5..5.5).contains(&peak_hz), "resonance at {peak_hz} Hz");
        let digital: Vec<_> = [1000.0, 400.0].map(|fs| (fs, sections.map(|s| s.digital(fs)))).into();
        for f in [0.5, 1.0, 2.0, 5.0, 8.0, 10.0, 20.0, 30.0, 40.0, 60.0, 80.0] {
            let bound = if f <= 40.0 { 0.04 } else { 0.08 };
            let analog = analog_response(&sections, f).norm();
            assert!((analog - annex_d(f)).abs() <= bound, "{f} Hz: Formula 1 {analog}, Annex D {}", annex_d(f));
            for (fs, d) in &digital {
                if f < 0.45 * fs {
                    let got = digital_response(d, f, *fs).norm();
                    assert!((got - annex_d(f)).abs() <= bound, "{f} Hz at {fs} Hz: {got}, Annex D {}", annex_d(f));
                    assert!((got - analog).abs() < 0.01, "{f} Hz at {fs} Hz: {got} against Formula 1 {analog}");
                }
            }
        }
    }

    /// Annex C's worked example: five response peaks of 40 m/s² a day give D_zd = 55.97 m/s²,
    /// and S_d = 0.029·D_zd for the male (1.62 MPa; the female's 0.025 gives the 1.40 MPa of
    /// its NOTE 5). Formula 4 scales by the sixth root of the time ratio.
    #[test]
    fn the_dose_follows_annex_c() {
        let peaks_sum_6 = 5.0 * 40f64.powi(6);
        let day = SpinalDose::of(peaks_sum_6, WORKING_DAY_S, &WorkingLife::default());
        assert!((day.dz_m_s2 - 55.97).abs() < 0.005, "{}", day.dz_m_s2);
        assert_eq!(day.dzd_8h_m_s2, day.dz_m_s2);
        assert!((day.sd_mpa - 0.029 * 55.97).abs() < 2e-4);
        assert!((0.025 * day.dzd_8h_m_s2 - 1.40).abs() < 0.005);
        let hour = SpinalDose::of(peaks_sum_6, 3600.0, &WorkingLife::default());
        assert!((hour.dzd_8h_m_s2 / hour.dz_m_s2 - 8f64.powf(1.0 / 6.0)).abs() < 1e-12);
        assert_eq!(response_peaks(&[0.0, 1.0, 3.0, 2.0, -1.0, -4.0, 5.0, 1.0]), [3.0, 5.0]);
    }

    /// Annex C's worked example goes on: the 82 kg male exposed from age 20 for 20 years at
    /// 120 days a year to that day has R = 1.22 and a probability of lumbar injury of 37 %
    /// (the standard's two digits, as `phonometry` quotes them). And the Weibull models of
    /// Table C.1 give Table C.2's R at 10, 50 and 90 % to its two decimals, for both sexes.
    #[test]
    fn the_risk_follows_annex_c() {
        let example =
            WorkingLife { daily_hours: 8.0, start_age_years: 20.0, years: 20, days_per_year: 120.0, sex: Sex::Male };
        let day = SpinalDose::of(5.0 * 40f64.powi(6), WORKING_DAY_S, &example);
        eprintln!("Annex C example: R {:.4}, P {:.4}", day.r_factor, day.injury_probability);
        assert!((day.r_factor - 1.22).abs() < 0.005, "R {}", day.r_factor);
        assert!((day.injury_probability - 0.37).abs() < 0.005, "P {}", day.injury_probability);
        for sex in [Sex::Male, Sex::Female] {
            let (_, _, (alpha, beta), levels) = sex.constants();
            for (r, p) in levels.iter().zip([0.1, 0.5, 0.9]) {
                let at_level = alpha * (-(1.0f64 - p).ln()).powf(1.0 / beta);
                assert!((at_level - r).abs() < 0.005 + 1e-12, "{sex:?}: R of {p}: {at_level} against Table C.2's {r}");
            }
        }
        assert!(WorkingLife { start_age_years: 120.0, ..example }.validate("exposure").is_err());
        assert!(example.validate("exposure").is_ok());
    }
}
