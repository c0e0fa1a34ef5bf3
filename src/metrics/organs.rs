//! Vibration risk to organs (paper Section 2.4): the PSD of each segment's vertical
//! acceleration, and per organ the PSD peak inside its natural-frequency band and the band
//! power. The organ table (name, band, segment) is data: `data/organs.toml` by default.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::dsp::psd::Welch;
use crate::error::ensure;
use crate::error::{Error, Result};
use crate::model::params::Segment;

pub(crate) const DEFAULT_ORGANS_TOML: &str = include_str!("../../data/organs.toml");

/// One organ of the paper's Table 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Organ {
    /// Shared with every ride's exposure (one per organ per ride: no copy of the name each).
    pub(crate) name: Arc<str>,
    /// Natural-frequency band [lo, hi] (Hz).
    pub band_hz: [f64; 2],
    /// The model segment whose vertical acceleration stands for the organ.
    pub segment: Segment,
}

/// The organs whose vibration risk is read from PSD peaks, as in `data/organs.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrganTable {
    /// Each organ: its natural-frequency band and the segment that stands for it.
    pub organ: Vec<Organ>,
}

impl Default for OrganTable {
    fn default() -> Self {
        Self::parse(DEFAULT_ORGANS_TOML, "built-in organ table").expect("the shipped data/organs.toml is valid")
    }
}

impl OrganTable {
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
        Self::parse(&text, &path.display().to_string())
    }

    pub(crate) fn parse(text: &str, origin: &str) -> Result<Self> {
        // Deserialised from the text (not the parsed table) so an error has its line.
        let table: OrganTable = toml::from_str(text).map_err(|e: toml::de::Error| {
            let line = e.span().map(|span| text[..span.start].matches('\n').count() + 1);
            let at = line.map_or_else(String::new, |l| format!("line {l}: "));
            Error::input(format!("{origin}: {at}{}", e.message()))
        })?;
        if table.organ.is_empty() {
            return Err(Error::input(format!("{origin}: `organ`: expected at least one [[organ]] entry")));
        }
        for (i, o) in table.organ.iter().enumerate() {
            let key = format!("{origin}: organ[{i}] ({})", o.name);
            let [lo, hi] = o.band_hz;
            ensure!(
                lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo,
                "{key}: band_hz = [{lo}, {hi}]: expected 0 < lo < hi"
            );
        }
        Ok(table)
    }

    /// Highest band edge (Hz): the PSD is kept up to here.
    pub(crate) fn max_frequency_hz(&self) -> f64 {
        self.organ.iter().map(|o| o.band_hz[1]).fold(0.0, f64::max)
    }

    /// The last bin of `welch` a kept spectrum needs: one past the highest band edge, at most
    /// Nyquist.
    pub(crate) fn top_bin(&self, welch: &Welch) -> usize {
        let past_top = (self.max_frequency_hz() / welch.resolution_hz()).ceil() as usize + 1;
        past_top.min(welch.n_bins() - 1)
    }
}

/// One organ's exposure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct OrganExposure {
    pub(crate) organ: Arc<str>,
    pub(crate) segment: Segment,
    pub(crate) band_lo_hz: f64,
    pub(crate) band_hi_hz: f64,
    /// Frequency of the PSD peak inside the band (Hz).
    pub(crate) peak_freq_hz: f64,
    /// The PSD peak inside the band (m²/s⁴/Hz).
    pub(crate) peak_psd_m2_s4_hz: f64,
    /// Whether the peak is the band's first or last bin: the band's edge on a slope, no
    /// resonance inside it.
    pub(crate) peak_at_band_edge: bool,
    /// ∫ PSD over the band (m²/s⁴).
    pub(crate) band_power_m2_s4: f64,
    /// RMS of the segment's vertical acceleration, all frequencies (m/s²).
    pub(crate) rms_m_s2: f64,
}

/// Organ exposures from per-segment PSDs (indexed like [`SEGMENTS`](crate::model::params::SEGMENTS), bins of `welch`) and
/// per-segment RMS values.
pub(crate) fn organ_exposures(
    table: &OrganTable,
    welch: &Welch,
    psd: &[Vec<f64>],
    rms_m_s2: &[f64],
) -> Vec<OrganExposure> {
    table
        .organ
        .iter()
        .map(|o| {
            let seg = o.segment.index();
            let [lo, hi] = o.band_hz;
            let spectrum = &psd[seg];
            // One pass over the band: its highest bin (the last of equals), and its power.
            let in_band = || (0..spectrum.len()).filter(|&k| (lo..=hi).contains(&welch.frequency(k)));
            let edges = (in_band().next(), in_band().next_back());
            let (peak, sum) = in_band().fold((None::<usize>, 0.0), |(peak, sum), k| {
                let higher = peak.is_none_or(|p| spectrum[k].total_cmp(&spectrum[p]).is_ge());
                (if higher { Some(k) } else { peak }, sum + spectrum[k])
            });
            let band_power = sum * welch.resolution_hz();
            OrganExposure {
                organ: o.name.clone(),
                segment: o.segment,
                band_lo_hz: lo,
                band_hi_hz: hi,
                peak_freq_hz: peak.map_or(f64::NAN, |k| welch.frequency(k)),
                peak_psd_m2_s4_hz: peak.map_or(f64::NAN, |k| spectrum[k]),
                peak_at_band_edge: peak.is_some() && (peak == edges.0 || peak == edges.1),
                band_power_m2_s4: band_power,
                rms_m_s2: rms_m_s2[seg],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::SEGMENTS;

    #[test]
    fn known_sines_land_in_their_organ_bands_with_their_power() {
        let table = OrganTable::default();
        let fs = 200.0;
        let welch = Welch::new(Welch::nperseg_for(fs, 0.05), fs);
        let t: Vec<f64> = (0..(fs as usize * 600)).map(|i| i as f64 / fs).collect();
        // Pelvis: 7 Hz (pelvis band 5–9) and 14 Hz (urinary bladder 10–18);
        // abdomen: 2.5 Hz (stomach 2–3).
        let sine = |a: f64, f: f64, t: f64| a * (2.0 * std::f64::consts::PI * f * t).sin();
        let mut psd = vec![vec![0.0; welch.n_bins()]; SEGMENTS.len()];
        let pelvis = Segment::PELVIS.index();
        let abdomen = Segment::ABDOMEN.index();
        psd[pelvis] = welch.auto(&t.iter().map(|&t| sine(0.6, 7.0, t) + sine(0.3, 14.0, t)).collect::<Vec<_>>());
        psd[abdomen] = welch.auto(&t.iter().map(|&t| sine(0.2, 2.5, t)).collect::<Vec<_>>());
        let rms = vec![0.0; SEGMENTS.len()];
        let out = organ_exposures(&table, &welch, &psd, &rms);
        let find = |name: &str| out.iter().find(|o| &*o.organ == name).unwrap();
        for (organ, f, amp) in [("pelvis", 7.0, 0.6), ("urinary_bladder", 14.0, 0.3), ("stomach", 2.5, 0.2)] {
            let o = find(organ);
            assert!((o.peak_freq_hz - f).abs() <= welch.resolution_hz(), "{organ}: peak at {}", o.peak_freq_hz);
            let power = amp * amp / 2.0;
            assert!((o.band_power_m2_s4 / power - 1.0).abs() < 0.01, "{organ}: {} vs {power}", o.band_power_m2_s4);
        }
        assert!(find("kidneys").band_power_m2_s4 < 1e-6);
    }

    #[test]
    fn bad_organ_tables_are_refused() {
        let bad_segment = "[[organ]]\nname = \"x\"\nband_hz = [1.0, 2.0]\nsegment = \"hand\"\n";
        assert!(OrganTable::parse(bad_segment, "t").unwrap_err().message.contains("hand"));
        let bad_band = "[[organ]]\nname = \"x\"\nband_hz = [3.0, 2.0]\nsegment = \"head\"\n";
        assert!(OrganTable::parse(bad_band, "t").unwrap_err().message.contains("band_hz"));
    }
}
