//! ISO 8608 random roads: spectra, the multi-line surface, the streamed generator, wheel
//! inputs, IRI, measured profiles, and the block cache that shares a road among the
//! scenarios of a seed.

pub(crate) mod cache;
pub(crate) mod events;
pub(crate) mod iri;
pub(crate) mod measured;
pub(crate) mod record;
pub mod shipped;
pub(crate) mod spectrum;
pub(crate) mod stream;
pub(crate) mod surface;

pub(crate) use spectrum::{RoadBand, Roughness, RoughnessClass, SpatialBand, REFERENCE_GD_N0_M3};
pub(crate) use surface::{Contact, SurfaceLayout};

use crate::dsp::psd::Welch;

/// Least-squares fit of G_d(n0) (m³) to a profile with the ISO 8608 slope `waviness` held
/// fixed: the geometric mean over 1/3-octave bands inside `band` of the band-mean PSD·(n/n0)^w.
pub(crate) fn fit_gd_n0(profile_m: &[f64], dx_m: f64, band: SpatialBand, waviness: f64) -> f64 {
    let fs = 1.0 / dx_m;
    // Segments long enough to resolve the lowest band, capped at the record length.
    let wanted = Welch::nperseg_for(fs, band.lo_cpm / 4.0);
    let mut nperseg = wanted;
    while nperseg > profile_m.len() && nperseg > 64 {
        nperseg /= 2;
    }
    let welch = Welch::new(nperseg, fs);
    let psd = welch.auto(profile_m);
    let mut log_sum = 0.0;
    let mut count = 0;
    let mut centre = band.lo_cpm.max(2.0 * welch.resolution_hz()) * 2f64.powf(1.0 / 6.0);
    while centre * 2f64.powf(1.0 / 6.0) <= band.hi_cpm {
        let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
        let normalised: Vec<f64> = (1..welch.n_bins())
            .filter(|&k| (lo..hi).contains(&welch.frequency(k)))
            .map(|k| psd[k] * (welch.frequency(k) / spectrum::N0_CPM).powf(waviness))
            .collect();
        if !normalised.is_empty() {
            log_sum += (normalised.iter().sum::<f64>() / normalised.len() as f64).ln();
            count += 1;
        }
        centre *= 2f64.powf(1.0 / 3.0);
    }
    (log_sum / count.max(1) as f64).exp()
}
