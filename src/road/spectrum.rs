//! ISO 8608 road roughness: classes, the displacement PSD and the lateral coherence of an
//! isotropic surface of any waviness.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::ensure;
use crate::error::Error;

/// Reference spatial frequency n0 of ISO 8608 (cycles/m).
pub(crate) const N0_CPM: f64 = 0.1;
/// ISO 8608 §5 waviness w of the displacement PSD G_d(n) = G_d(n0)·(n/n0)^(−w): the default
/// of `[road] waviness`.
pub(crate) const DEFAULT_WAVINESS: f64 = 2.0;
/// Waviness values a scenario may ask for (ISO 8608 reports measured roads within 1.5–3.5;
/// the coherence below needs w > 0, the road's variance a finite low band edge).
pub(crate) const WAVINESS_RANGE: [f64; 2] = [1.0, 4.0];
/// Roughness at which roads are generated and stored (m³); scenarios scale from it.
pub(crate) const REFERENCE_GD_N0_M3: f64 = 1e-6;

/// An ISO 8608 roughness class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum RoughnessClass {
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

impl RoughnessClass {
    pub(crate) const ALL: [RoughnessClass; 8] =
        [Self::A, Self::B, Self::C, Self::D, Self::E, Self::F, Self::G, Self::H];

    /// 1 for A, 2 for B, … (the roughness factor of the partial correlations).
    pub(crate) fn index(self) -> u32 {
        self as u32 + 1
    }

    /// The class's geometric-mean G_d(n0) (m³): 16·10⁻⁶ for A, ×4 per class.
    pub(crate) fn gd_n0_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }
}

impl fmt::Display for RoughnessClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

impl FromStr for RoughnessClass {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        Self::ALL.into_iter().find(|c| c.to_string().eq_ignore_ascii_case(s.trim())).ok_or_else(|| {
            Error::input(format!("unknown roughness class `{s}` (expected one of A, B, C, D, E, F, G, H)"))
        })
    }
}

/// The road a scenario drives on: a random road of an ISO 8608 class, a measured profile
/// (named by its file stem), or a flat road (that only discrete events excite).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Roughness {
    Class(RoughnessClass),
    Measured(String),
    Flat,
}

impl Roughness {
    pub(crate) fn class(&self) -> Option<RoughnessClass> {
        match self {
            Roughness::Class(c) => Some(*c),
            Roughness::Measured(_) | Roughness::Flat => None,
        }
    }

    /// What the stored road is multiplied by: random roads are stored at
    /// [`REFERENCE_GD_N0_M3`], measured ones in metres; a flat road has none.
    pub fn road_scale(&self) -> f64 {
        match self {
            Roughness::Class(c) => (c.gd_n0_m3() / REFERENCE_GD_N0_M3).sqrt(),
            Roughness::Measured(_) => 1.0,
            Roughness::Flat => 0.0,
        }
    }
}

impl fmt::Display for Roughness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Roughness::Class(c) => write!(f, "{c}"),
            Roughness::Measured(name) => write!(f, "measured:{name}"),
            Roughness::Flat => write!(f, "flat"),
        }
    }
}

impl Serialize for Roughness {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Refuses a waviness outside [`WAVINESS_RANGE`]; `origin` names the key.
pub(crate) fn validate_waviness(waviness: f64, origin: &str) -> crate::error::Result<()> {
    let [lo, hi] = WAVINESS_RANGE;
    if !(lo..=hi).contains(&waviness) {
        return Err(Error::input(format!(
            "{origin} = {waviness}: expected a waviness w from {lo} to {hi} (ISO 8608: 2)"
        )));
    }
    Ok(())
}

/// One-sided displacement PSD G_d(n) (m³) at spatial frequency `n_cpm` (cycles/m).
pub(crate) fn displacement_psd(gd_n0_m3: f64, n_cpm: f64, waviness: f64) -> f64 {
    gd_n0_m3 * (n_cpm / N0_CPM).powf(-waviness)
}

/// Coherence of two parallel profiles `rho_m` apart on an isotropic surface whose profiles
/// have the PSD n^(−w): γ(z) = 2^(1−ν)/Γ(ν) · z^ν K_ν(z), ν = w/2, z = 2πnρ (1 at ρ = 0).
///
/// Why: a profile's PSD G(n) ∝ n^(−w) is the line integral ∫ S₂(√(n² + m²)) dm of the
/// isotropic 2-D spectrum, so S₂(κ) ∝ κ^(−w−1); the cross-spectrum of two profiles ρ apart is
/// the same integral weighted by cos(2πmρ), and ∫₀^∞ cos(bm)(m² + n²)^(−ν−½) dm
/// = √π/Γ(ν+½)·(b/2n)^ν K_ν(nb) over its value at b = 0, √π Γ(ν)/(2Γ(ν+½)) n^(−2ν), gives γ.
/// For w = 2 this is z·K1(z).
pub(crate) fn lateral_coherence(n_cpm: f64, rho_m: f64, waviness: f64) -> f64 {
    let z = 2.0 * std::f64::consts::PI * n_cpm * rho_m.abs();
    let nu = 0.5 * waviness;
    if z < 1e-12 {
        1.0
    } else if z > 700.0 {
        0.0
    } else if nu == 1.0 {
        z * puruspe::Kn(1, z)
    } else {
        2f64.powf(1.0 - nu) / puruspe::gamma(nu) * z.powf(nu) * puruspe::Inu_Knu(nu, z).1
    }
}

/// The spatial band a road is generated over (cycles/m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpatialBand {
    /// Lowest spatial frequency (cycles/m). Wf peaks at 0.1–0.5 Hz: at 40 km/h those are
    /// wavelengths of 22–110 m, so a higher limit removes motion-sickness input.
    pub(crate) lo_cpm: f64,
    /// Highest spatial frequency (cycles/m).
    pub(crate) hi_cpm: f64,
}

impl Default for SpatialBand {
    fn default() -> Self {
        Self::PAPER
    }
}

/// Steps per octave of the lower edges a band that follows the metrics takes: speeds whose
/// edges round down to one step share one road filter and one road.
const EDGE_STEPS_PER_OCTAVE: f64 = 2.0;

impl SpatialBand {
    /// The source paper's band (cycles/m): wavelengths of 0.1–91 m.
    pub(crate) const PAPER: SpatialBand = SpatialBand { lo_cpm: 0.011, hi_cpm: 10.0 };

    /// The band a ride whose top speed is `speed_m_s` needs so that the road holds every
    /// frequency from `lowest_hz` up (the slowest weighting's band-limiting high pass): the
    /// lower edge at `lowest_hz / v`, or the paper's where that is lower, rounded down to a
    /// half-octave below the paper's edge; the upper edge the paper's. The ISO 8608 line goes on
    /// down to it.
    pub(crate) fn following_metrics(speed_m_s: f64, lowest_hz: f64) -> SpatialBand {
        let needed = lowest_hz / speed_m_s;
        if needed.is_nan() || needed >= Self::PAPER.lo_cpm {
            return Self::PAPER;
        }
        let steps = (EDGE_STEPS_PER_OCTAVE * (Self::PAPER.lo_cpm / needed).log2()).ceil();
        SpatialBand { lo_cpm: Self::PAPER.lo_cpm * 2f64.powf(-steps / EDGE_STEPS_PER_OCTAVE), ..Self::PAPER }
    }
    pub(crate) fn contains(&self, n_cpm: f64) -> bool {
        n_cpm >= self.lo_cpm && n_cpm <= self.hi_cpm
    }

    /// Refuse a sample spacing that cannot carry the band's top: 0 < dx ≤ 1/(2·hi_cpm).
    pub(crate) fn validate_spacing(&self, dx_m: f64, origin: &str) -> crate::error::Result<()> {
        ensure!(
            dx_m.is_finite() && dx_m > 0.0 && dx_m <= 0.5 / self.hi_cpm,
            "{origin} = {dx_m}: expected 0 < dx_m <= 1/(2·hi_cpm) = {} m",
            0.5 / self.hi_cpm
        );
        Ok(())
    }

    pub(crate) fn validate(&self, origin: &str) -> crate::error::Result<()> {
        ensure!(
            self.lo_cpm.is_finite() && self.hi_cpm.is_finite() && self.lo_cpm > 0.0 && self.hi_cpm > self.lo_cpm,
            "{origin}: road band [{}, {}] cycles/m: expected 0 < lo_cpm < hi_cpm",
            self.lo_cpm,
            self.hi_cpm
        );
        Ok(())
    }
}

/// How a sweep's rides get their road band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RoadBand {
    /// `[road] band_cpm`: one band for every ride.
    Fixed(SpatialBand),
    /// The default: [`SpatialBand::following_metrics`] at each ride's top speed.
    FollowsMetrics { lowest_hz: f64 },
}

impl RoadBand {
    /// The band of a ride whose top speed is `top_speed_m_s`.
    pub(crate) fn at(&self, top_speed_m_s: f64) -> SpatialBand {
        match *self {
            RoadBand::Fixed(band) => band,
            RoadBand::FollowsMetrics { lowest_hz } => SpatialBand::following_metrics(top_speed_m_s, lowest_hz),
        }
    }

    /// The rule in words, as the manifest records it.
    pub(crate) fn rule(&self) -> &'static str {
        match self {
            RoadBand::Fixed(_) => "fixed",
            RoadBand::FollowsMetrics { .. } => "follows the metrics",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_values_follow_iso_8608() {
        assert_eq!(RoughnessClass::A.gd_n0_m3(), 16e-6);
        assert!((RoughnessClass::C.gd_n0_m3() - 256e-6).abs() < 1e-18);
        assert!((RoughnessClass::H.gd_n0_m3() - 262144e-6).abs() < 1e-12);
        assert_eq!("c".parse::<RoughnessClass>().unwrap(), RoughnessClass::C);
        assert!("X".parse::<RoughnessClass>().is_err());
    }

    /// Wf's 0.08 Hz at 180 km/h is n = 0.0016 cycles/m (625 m): the edge rounds down to the
    /// half-octave step 0.011·2^(−3) = 0.001375 (0.00194 = 0.011·2^(−2.5) is too high); at 20 km/h the paper's
    /// 0.011 already reaches 0.061 Hz.
    #[test]
    fn a_band_that_follows_the_metrics_reaches_the_slowest_weighting() {
        for v_kmh in [30.0f64, 40.0, 80.0, 120.0, 180.0, 400.0] {
            let band = SpatialBand::following_metrics(v_kmh / 3.6, 0.08);
            let needed = 0.08 / (v_kmh / 3.6);
            assert!(band.lo_cpm <= needed && band.lo_cpm > needed / 2f64.sqrt(), "{v_kmh} km/h: {band:?}");
            assert_eq!(band.hi_cpm, 10.0);
        }
        assert!((SpatialBand::following_metrics(50.0, 0.08).lo_cpm - 0.011 * 2f64.powf(-3.0)).abs() < 1e-15);
        assert_eq!(SpatialBand::following_metrics(20.0 / 3.6, 0.08), SpatialBand::PAPER);
        assert_eq!(RoadBand::Fixed(SpatialBand::PAPER).at(50.0), SpatialBand::PAPER);
    }

    #[test]
    fn coherence_limits() {
        assert_eq!(lateral_coherence(1.0, 0.0, 2.0), 1.0);
        // z K1(z) → 1 as z → 0 and decays like sqrt(πz/2)·e^(−z).
        assert!((lateral_coherence(1e-6, 1.0, 2.0) - 1.0).abs() < 1e-9);
        let z: f64 = 5.0;
        let asymptotic = (std::f64::consts::PI * z / 2.0).sqrt() * (-z).exp() * (1.0 + 3.0 / (8.0 * z));
        let got = lateral_coherence(z / (2.0 * std::f64::consts::PI), 1.0, 2.0);
        assert!((got - asymptotic).abs() / got < 0.01, "{got} vs {asymptotic}");
    }

    /// Closed forms of the half-integer orders: K_½(z) = √(π/2z)·e^(−z) gives γ = e^(−z) for
    /// w = 1, and K_{3/2}(z) = √(π/2z)·e^(−z)(1 + 1/z) gives γ = (1 + z)·e^(−z) for w = 3.
    /// The general branch at w = 2 ± 10⁻⁹ against z·K1(z).
    #[test]
    fn coherence_has_the_closed_forms_of_half_integer_orders() {
        for z in [0.01f64, 0.3, 1.0, 2.5, 7.0] {
            let n = z / (2.0 * std::f64::consts::PI);
            let w1 = lateral_coherence(n, 1.0, 1.0);
            let w3 = lateral_coherence(n, 1.0, 3.0);
            assert!((w1 - (-z).exp()).abs() < 1e-12, "w = 1, z = {z}: {w1}");
            assert!((w3 - (1.0 + z) * (-z).exp()).abs() < 1e-12, "w = 3, z = {z}: {w3}");
            let near = lateral_coherence(n, 1.0, 2.0 + 1e-9);
            assert!((near - lateral_coherence(n, 1.0, 2.0)).abs() < 1e-8, "z = {z}: {near}");
        }
    }
}
