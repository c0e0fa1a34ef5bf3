//! Measured road profiles: lines read from a file (`[road] profile`), checked, conditioned to
//! the solver's grid, and described by their IRI and fitted G_d(n0).
//!
//! - **Lines.** Either `left_m` and `right_m` (one line per wheel track) or the `line_NN_m`
//!   columns that `ridesweep road` writes: an even number of lines in ascending lateral
//!   position, the first half across the left track's footprint, the second the right's, an odd
//!   number per track so that one runs under the wheel centre. The rear wheels run on the
//!   front tracks (the vehicle's c must equal d).
//! - **Where the ride starts.** [`LEAD_M`] after the record's first `x_m`: the footprint at
//!   the start reads only recorded road. (`ridesweep road` writes its record from x = −LEAD_M,
//!   so x = 0 is where a seed's rides start and the two roads are the same.)
//! - **Conditioning.**
//!   1. De-trended: each line loses its mean, and all lines lose one common slope (the mean
//!      of their least-squares slopes). A grade under all wheels moves the model rigidly (heave
//!      at a constant rate, pitch and roll still), and a ride starts in that steady state
//!      (`initial_state` takes the road's rate), so no acceleration and no angular rate (the
//!      paper's x and y axes are α̇², β̇²) changes; a slope per line would leave a roll rate.
//!      What differs between the lines (cross-fall changing along the road) is the road's own
//!      and stays.
//!   2. Band-limited and resampled where the record's spacing differs from the solver's: the
//!      record, closed into a period by a cubic bridge (values and slopes matched) of
//!      [`BRIDGE_M`], is low-passed in the frequency domain (flat to [`PASS_FRACTION`] of the
//!      lower of the two grids' Nyquist frequencies, cosine² to zero at it), evaluated on a grid
//!      [`FINE_PER_SOLVER_SAMPLE`] times finer than the solver's by zero padding, and read
//!      there by linear interpolation (error below (π·n·Δ)²/8 relative, ≈ 4·10⁻⁴ at the solver's
//!      Nyquist for the default grid). The bridge rings over the record's first and last
//!      metres (≈ 10⁻⁶ of the profile 1 m in).
//!
//!   A record on the solver's grid is not filtered at all: what it holds above the spatial
//!   band's top (texture) is what a tyre meets, and the footprint contact averages it as it
//!   would on the road. (A low-pass there is not free: its end effects reach metres into the
//!   record, and the rates and accelerations amplify them by (2πnv)², so a ride on a
//!   random road written out and read back would no longer match its source.) The long waves
//!   stay too: they are the measured road's own.

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use super::iri::iri_m_per_km;
use super::{fit_gd_n0, SpatialBand};
use crate::error::{Error, Result};

/// Distance from a record's first sample to where its rides' rear axle starts (m).
pub(crate) const LEAD_M: f64 = 1.0;
/// Largest departure of one step of `x_m` from the record's mean step, as a fraction of it.
pub(crate) const SPACING_TOLERANCE: f64 = 0.01;
/// A resampled record's low-pass is flat to this fraction of the lower Nyquist frequency and
/// zero at it.
pub(crate) const PASS_FRACTION: f64 = 0.8;
/// Length of the bridge that closes a record into a period for resampling (m).
const BRIDGE_M: f64 = 4.0;
/// Fine-grid samples per solver sample when a record is resampled.
const FINE_PER_SOLVER_SAMPLE: f64 = 8.0;
/// Relative difference of spacings below which a record is on the solver's grid.
const SAME_GRID: f64 = 1e-9;

/// The columns of a profile file that hold its lines, in ascending lateral position.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProfileColumns {
    pub(crate) x: usize,
    pub(crate) lines: Vec<usize>,
}

/// Which of `names` a measured profile reads; `origin` names the file in errors.
pub(crate) fn profile_columns(names: &[String], origin: &str) -> Result<ProfileColumns> {
    let find = |n: &str| names.iter().position(|c| c == n);
    let x = find("x_m")
        .ok_or_else(|| Error::input(format!("{origin}: no column `x_m` (the distance along the road, m)")))?;
    let mut numbered: Vec<(usize, usize)> = names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            let digits = n.strip_prefix("line_")?.strip_suffix("_m")?;
            digits.parse::<usize>().ok().map(|k| (k, i))
        })
        .collect();
    numbered.sort_unstable();
    let lines: Vec<usize> = match (find("left_m"), find("right_m"), numbered.is_empty()) {
        (Some(l), Some(r), true) => vec![l, r],
        (None, None, false) => {
            if let Some(w) = numbered.windows(2).find(|w| w[1].0 != w[0].0 + 1).or(None) {
                return Err(Error::input(format!(
                    "{origin}: line columns jump from line_{:02}_m to line_{:02}_m: expected consecutive numbers",
                    w[0].0, w[1].0
                )));
            }
            let per_track = numbered.len() / 2;
            if numbered.len() % 2 == 1 || per_track % 2 == 0 {
                return Err(Error::input(format!(
                    "{origin}: {} line_NN_m columns: expected an even number, an odd number per wheel track \
                     (the first half across the left footprint, the second across the right)",
                    numbered.len()
                )));
            }
            numbered.into_iter().map(|(_, i)| i).collect()
        }
        (None, None, true) => {
            return Err(Error::input(format!(
                "{origin}: no profile lines: expected columns `left_m` and `right_m`, or the `line_NN_m` \
                 columns that `ridesweep road` writes"
            )))
        }
        _ => {
            return Err(Error::input(format!(
                "{origin}: expected either both `left_m` and `right_m` or only `line_NN_m` columns"
            )))
        }
    };
    Ok(ProfileColumns { x, lines })
}

/// A measured road, conditioned to the solver's grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MeasuredProfile {
    /// The file stem: `roughness_class` is `measured:<name>`.
    pub(crate) name: String,
    /// The file, as given (for errors).
    pub(crate) origin: String,
    /// The solver's spacing (m) and the record's.
    pub(crate) dx_m: f64,
    pub(crate) record_dx_m: f64,
    /// Lines across the lane in ascending lateral position, from the record's first x at
    /// `dx_m` (m).
    pub(crate) lines: Vec<Vec<f64>>,
    /// Lines across one wheel track's footprint (odd).
    pub(crate) lines_per_track: usize,
    /// Fitted G_d(n0) (m³) and IRI (m/km) of the two tracks' centre lines, averaged.
    pub(crate) gd_n0_m3: f64,
    pub(crate) iri_m_km: f64,
}

impl MeasuredProfile {
    /// Check a record (`x_m`, and `lines` in ascending lateral position, m) and condition it
    /// to spacing `dx_m` within `band`; `waviness` is the slope of the fitted G_d(n0).
    pub(crate) fn new(
        name: &str,
        origin: &str,
        x_m: &[f64],
        lines: &[Vec<f64>],
        dx_m: f64,
        band: SpatialBand,
        waviness: f64,
    ) -> Result<Self> {
        if x_m.len() < 3 {
            return Err(Error::input(format!("{origin}: {} samples: expected a longer record", x_m.len())));
        }
        for (column, values) in std::iter::once(("x_m".to_string(), x_m))
            .chain(lines.iter().enumerate().map(|(l, v)| (format!("line {l}"), v.as_slice())))
        {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(Error::input(format!("{origin}: {column}, row {i}: expected a finite number")));
            }
        }
        if let Some(i) = x_m.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::input(format!(
                "{origin}: x_m is not increasing: row {} = {} after row {i} = {}",
                i + 1,
                x_m[i + 1],
                x_m[i]
            )));
        }
        let record_dx_m = (x_m[x_m.len() - 1] - x_m[0]) / (x_m.len() - 1) as f64;
        if let Some(i) =
            x_m.windows(2).position(|w| ((w[1] - w[0]) - record_dx_m).abs() > SPACING_TOLERANCE * record_dx_m)
        {
            return Err(Error::input(format!(
                "{origin}: irregular sampling: x_m steps by {} m from row {i}, the record's mean step is {record_dx_m} m \
                 (each step must be within {} % of it)",
                x_m[i + 1] - x_m[i],
                SPACING_TOLERANCE * 100.0
            )));
        }
        if record_dx_m > 0.5 / band.hi_cpm {
            return Err(Error::input(format!(
                "{origin}: sampled every {record_dx_m} m, too coarse for the band's top of {} cycles/m \
                 (needs at most {} m; lower road.band_cpm's upper limit)",
                band.hi_cpm,
                0.5 / band.hi_cpm
            )));
        }
        let lines: Vec<Vec<f64>> = if (record_dx_m / dx_m - 1.0).abs() < SAME_GRID {
            detrend(lines)
        } else {
            detrend(lines).iter().map(|l| resample(l, record_dx_m, dx_m)).collect()
        };
        let lines_per_track = lines.len() / 2;
        let centres = [lines_per_track / 2, lines_per_track + lines_per_track / 2];
        let gd_n0_m3 = centres.iter().map(|&c| fit_gd_n0(&lines[c], dx_m, band, waviness)).sum::<f64>() / 2.0;
        let iri_m_km = centres.iter().map(|&c| iri_m_per_km(&lines[c], dx_m)).sum::<f64>() / 2.0;
        Ok(MeasuredProfile {
            name: name.to_string(),
            origin: origin.to_string(),
            dx_m,
            record_dx_m,
            lines,
            lines_per_track,
            gd_n0_m3,
            iri_m_km,
        })
    }

    /// The sample where the rides' rear axle starts.
    pub(crate) fn lead_samples(&self) -> usize {
        lead_samples(self.dx_m)
    }

    /// Samples from the rides' start to the record's end.
    pub(crate) fn ride_samples(&self) -> usize {
        self.lines[0].len().saturating_sub(self.lead_samples())
    }
}

/// [`LEAD_M`] in samples of spacing `dx_m`.
pub(crate) fn lead_samples(dx_m: f64) -> usize {
    (LEAD_M / dx_m).round() as usize
}

/// The lines less their means and their common least-squares slope (see the module doc).
fn detrend(lines: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = lines[0].len();
    let centre = (n - 1) as f64 / 2.0;
    let sxx: f64 = (0..n).map(|i| (i as f64 - centre).powi(2)).sum();
    let means: Vec<f64> = lines.iter().map(|l| l.iter().sum::<f64>() / n as f64).collect();
    let slope = lines
        .iter()
        .zip(&means)
        .map(|(l, m)| l.iter().enumerate().map(|(i, v)| (i as f64 - centre) * (v - m)).sum::<f64>() / sxx)
        .sum::<f64>()
        / lines.len() as f64;
    lines
        .iter()
        .zip(&means)
        .map(|(l, m)| l.iter().enumerate().map(|(i, v)| v - m - slope * (i as f64 - centre)).collect())
        .collect()
}

/// One line from spacing `record_dx_m` to `dx_m`, band-limited to both grids (module doc).
fn resample(values: &[f64], record_dx_m: f64, dx_m: f64) -> Vec<f64> {
    let n = values.len();
    let nyquist = 0.5 / record_dx_m.max(dx_m);
    let (pass, stop) = (PASS_FRACTION * nyquist, nyquist);
    let period = fast_length(n + (BRIDGE_M / record_dx_m).ceil() as usize);
    // A cubic Hermite bridge from the record's end back to its start, matching values and
    // slopes: the period's only roughness is a jump in curvature.
    let mut padded = values.to_vec();
    let (last, first) = (values[n - 1], values[0]);
    let span = (period - n + 1) as f64;
    let (slope_last, slope_first) = ((values[n - 1] - values[n - 2]) * span, (values[1] - values[0]) * span);
    padded.extend((1..=period - n).map(|k| {
        let t = k as f64 / span;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * last
            + (t3 - 2.0 * t2 + t) * slope_last
            + (-2.0 * t3 + 3.0 * t2) * first
            + (t3 - t2) * slope_first
    }));
    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(period);
    let mut spectrum = forward.make_output_vec();
    forward.process(&mut padded, &mut spectrum).expect("sizes from the plan");
    let df = 1.0 / (period as f64 * record_dx_m);
    for (k, bin) in spectrum.iter_mut().enumerate() {
        let f = k as f64 * df;
        let gain = if f <= pass {
            1.0
        } else if f >= stop {
            0.0
        } else {
            (0.5 * std::f64::consts::PI * (f - pass) / (stop - pass)).cos().powi(2)
        };
        *bin *= gain / period as f64;
    }
    let fine = (FINE_PER_SOLVER_SAMPLE * record_dx_m / dx_m).ceil() as usize;
    let fine_len = period * fine;
    spectrum.resize(fine_len / 2 + 1, Complex::new(0.0, 0.0));
    spectrum[0].im = 0.0;
    spectrum[fine_len / 2].im = 0.0;
    let inverse = planner.plan_fft_inverse(fine_len);
    let mut out = inverse.make_output_vec();
    inverse.process(&mut spectrum, &mut out).expect("sizes from the plan");
    let fine_dx = record_dx_m / fine as f64;
    let samples = ((n - 1) as f64 * record_dx_m / dx_m + 1e-9).floor() as usize + 1;
    (0..samples)
        .map(|j| {
            let at = j as f64 * dx_m / fine_dx;
            let i = (at.floor() as usize).min(fine_len - 2);
            let t = at - i as f64;
            out[i] + t * (out[i + 1] - out[i])
        })
        .collect()
}

/// The least length ≥ `n` whose only prime factors are 2, 3 and 5 (fast FFTs).
fn fast_length(n: usize) -> usize {
    (n..)
        .find(|&m| {
            let mut r = m;
            for p in [2, 3, 5] {
                while r % p == 0 {
                    r /= p;
                }
            }
            r == 1
        })
        .expect("one exists")
}

#[cfg(test)]
mod tests {
    use super::*;

    const BAND: SpatialBand = SpatialBand { lo_cpm: 0.011, hi_cpm: 10.0 };

    fn sine(n_cpm: f64, dx: f64, len: usize) -> Vec<f64> {
        (0..len).map(|i| (2.0 * std::f64::consts::PI * n_cpm * i as f64 * dx).sin()).collect()
    }

    /// One grade under every line goes, and so do the means; a difference of slope between
    /// the lines (a cross-fall changing along the road) stays.
    #[test]
    fn detrending_takes_the_common_grade_only() {
        let (dx, len) = (0.01, 10_000);
        let wanted = sine(2.0, dx, len);
        let x = |i: usize| i as f64 * dx;
        let left: Vec<f64> = (0..len).map(|i| wanted[i] + 0.3 + 0.02 * x(i) - 1e-3 * x(i)).collect();
        let right: Vec<f64> = (0..len).map(|i| wanted[i] - 0.1 + 0.02 * x(i) + 1e-3 * x(i)).collect();
        let out = detrend(&[left, right]);
        let centre = (len - 1) as f64 * dx / 2.0;
        // The sine's own least-squares slope goes with the grade: compare against a fit by hand.
        let mean = wanted.iter().sum::<f64>() / len as f64;
        let own = (0..len).map(|i| (x(i) - centre) * (wanted[i] - mean)).sum::<f64>()
            / (0..len).map(|i| (x(i) - centre).powi(2)).sum::<f64>();
        for (line, cross) in out.iter().zip([-1e-3, 1e-3]) {
            let worst = (0..len)
                .map(|i| (line[i] - (wanted[i] - mean - own * (x(i) - centre) + cross * (x(i) - centre))).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-12, "off by {worst}");
        }
    }

    /// A coarser record reads back on the solver's grid within the interpolation bound, and a
    /// finer one loses what the solver's grid cannot hold.
    #[test]
    fn resampling_keeps_what_both_grids_hold() {
        let dx = 0.01;
        let (record_dx, n_cpm, len) = (0.025, 5.0, 8_000);
        let out = resample(&sine(n_cpm, record_dx, len), record_dx, dx);
        assert_eq!(out.len(), ((len - 1) as f64 * record_dx / dx).floor() as usize + 1);
        let truth = sine(n_cpm, dx, out.len());
        let bound = (std::f64::consts::PI * n_cpm * record_dx / 8.0).powi(2) / 2.0 + 1e-6;
        let worst = (1_000..out.len() - 1_000).map(|j| (out[j] - truth[j]).abs()).fold(0.0, f64::max);
        assert!(worst < bound, "resampled sine off by {worst} (bound {bound})");
        // 5 mm record: 2 cycles/m stays, 80 cycles/m (above the 10 mm grid's 50) goes.
        let record_dx = 0.005;
        let (keep, drop) = (sine(2.0, record_dx, 40_000), sine(80.0, record_dx, 40_000));
        let mixed: Vec<f64> = keep.iter().zip(&drop).map(|(a, b)| a + b).collect();
        let out = resample(&mixed, record_dx, dx);
        let truth = sine(2.0, dx, out.len());
        let worst = (500..out.len() - 500).map(|j| (out[j] - truth[j]).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-4, "texture above the solver's Nyquist left {worst}");
    }

    #[test]
    fn bad_records_are_refused_with_the_row() {
        let line = vec![0.0; 5];
        let at = |x: &[f64]| MeasuredProfile::new("r", "r.csv", x, &[line.clone(), line.clone()], 0.01, BAND, 2.0);
        let e = at(&[0.0, 0.01, 0.01, 0.03, 0.04]).unwrap_err();
        assert!(e.message.contains("not increasing") && e.message.contains("row 2"), "{}", e.message);
        let e = at(&[0.0, 0.01, 0.02, 0.0305, 0.04]).unwrap_err();
        assert!(e.message.contains("irregular") && e.message.contains("row 2"), "{}", e.message);
        let e = at(&[0.0, 0.1, 0.2, 0.3, 0.4]).unwrap_err();
        assert!(e.message.contains("too coarse"), "{}", e.message);
    }

    #[test]
    fn columns_are_found_by_name() {
        let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let c = profile_columns(&names(&["x_m", "right_m", "left_m"]), "f").unwrap();
        assert_eq!(c, ProfileColumns { x: 0, lines: vec![2, 1] });
        let c = profile_columns(&names(&["x_m", "line_01_m", "line_00_m", "wheel_fr_m"]), "f").unwrap();
        assert_eq!(c.lines, vec![2, 1]);
        assert!(profile_columns(&names(&["x_m", "line_00_m", "line_01_m", "line_02_m", "line_03_m"]), "f").is_err());
        assert!(profile_columns(&names(&["x_m", "left_m"]), "f").is_err());
        assert!(profile_columns(&names(&["left_m", "right_m"]), "f").unwrap_err().message.contains("x_m"));
    }
}
