//! A random road surface: parallel profiles of one isotropic Gaussian field, generated in the
//! frequency domain (rustfft), and the wheel inputs derived from them.
//!
//! Per spatial-frequency bin the lines' spectral coefficients are the Cholesky factor of
//! their coherence matrix z·K1(z) times complex white noise. Wheel inputs are linear
//! combinations of those coefficients: the footprint average (the mean of the lines across
//! the patch width, times the along-track average sin(πnL)/(πnL) over the patch length L),
//! or the centre line for point contact. Only the requested outputs are transformed back.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

use super::spectrum::{displacement_psd, lateral_coherence, SpatialBand, REFERENCE_GD_N0_M3};
use crate::model::{Params, N_WHEEL};

type C64 = Complex<f64>;

/// How a tyre reads the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Contact {
    /// The 3D footprint: the road averaged over the 2m × 2n contact patch (paper Eq. 19–20).
    Footprint,
    /// The road under the wheel centre line (the paper's verification case).
    Point,
}

impl Contact {
    pub fn name(self) -> &'static str {
        match self {
            Contact::Footprint => "footprint",
            Contact::Point => "point",
        }
    }
}

/// One wheel track: the lines across its footprint.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Lateral position of the track centre (m), positive to the right.
    pub y_m: f64,
    /// Indices of the lines across the footprint.
    pub lines: Vec<usize>,
    /// The line under the wheel centre.
    pub centre_line: usize,
}

/// Where the lines lie and which wheel runs on which track.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceLayout {
    /// Lateral position of every generated line (m), ascending.
    pub lines_y_m: Vec<f64>,
    /// Distinct wheel tracks; the rear wheels share the front tracks when c = d.
    pub tracks: Vec<Track>,
    /// The track of each wheel, in [`crate::model::WHEELS`] order.
    pub wheel_track: [usize; N_WHEEL],
    /// Contact patch length 2m (m).
    pub patch_length_m: f64,
}

impl SurfaceLayout {
    /// `lines_per_footprint` lines (odd, so one runs under the centre) at the centres of equal
    /// strips across the patch width (midpoint rule for the across-track average).
    pub fn new(params: &Params, lines_per_footprint: usize) -> Self {
        assert!(lines_per_footprint % 2 == 1, "an odd number of lines puts one under the wheel centre");
        let v = &params.vehicle;
        let wheel_y = [v.c, -v.c, v.d, -v.d];
        let mut track_y: Vec<f64> = Vec::new();
        let mut wheel_track = [0; N_WHEEL];
        for (w, &y) in wheel_y.iter().enumerate() {
            wheel_track[w] = match track_y.iter().position(|&t| (t - y).abs() < 1e-9) {
                Some(t) => t,
                None => {
                    track_y.push(y);
                    track_y.len() - 1
                }
            };
        }
        let width = params.tyre.patch_width;
        let strip = width / lines_per_footprint as f64;
        let mut lines_y_m = Vec::new();
        for &y in &track_y {
            for l in 0..lines_per_footprint {
                lines_y_m.push(y - width / 2.0 + (l as f64 + 0.5) * strip);
            }
        }
        lines_y_m.sort_by(f64::total_cmp);
        let tracks = track_y
            .iter()
            .map(|&y| {
                let lines: Vec<usize> =
                    (0..lines_y_m.len()).filter(|&i| (lines_y_m[i] - y).abs() < width / 2.0).collect();
                let centre_line = lines[lines.len() / 2];
                Track { y_m: y, lines, centre_line }
            })
            .collect();
        SurfaceLayout { lines_y_m, tracks, wheel_track, patch_length_m: params.tyre.patch_length }
    }
}

/// The sampling and spectrum of a generated road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadGrid {
    /// Sample spacing (m).
    pub dx_m: f64,
    /// Number of samples; the road is periodic with length n_samples·dx_m.
    pub n_samples: usize,
    pub band: SpatialBand,
    /// ISO 8608 waviness w of the displacement PSD.
    pub waviness: f64,
}

impl RoadGrid {
    /// The shortest fast FFT length (a product of 2, 3 and 5) covering `length_m`.
    pub fn covering(length_m: f64, dx_m: f64, band: SpatialBand, waviness: f64) -> Self {
        let is_smooth = |mut k: usize| {
            for p in [2, 3, 5] {
                while k % p == 0 {
                    k /= p;
                }
            }
            k == 1
        };
        let min = (length_m / dx_m).ceil() as usize + 2;
        let n = (min..).find(|&k| is_smooth(k)).expect("5-smooth numbers are unbounded");
        RoadGrid { dx_m, n_samples: n.max(4), band, waviness }
    }

    pub fn length_m(&self) -> f64 {
        self.n_samples as f64 * self.dx_m
    }

    /// Spatial frequency of bin j (cycles/m).
    pub fn frequency(&self, bin: usize) -> f64 {
        bin as f64 / self.length_m()
    }
}

/// What to compute from the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadOutput {
    /// One generated line.
    Line(usize),
    /// The input a wheel on this track receives.
    Track { track: usize, contact: Contact },
}

/// Generate the requested outputs of road realisation `seed` at the reference roughness
/// [`REFERENCE_GD_N0_M3`]; scale by sqrt(G_d(n0)/G_ref) for a class. Each output has
/// `grid.n_samples` samples, x = i·dx.
pub fn generate(layout: &SurfaceLayout, grid: &RoadGrid, seed: u64, outputs: &[RoadOutput]) -> Vec<Vec<f64>> {
    let n_lines = layout.lines_y_m.len();
    let n_bins = grid.n_samples / 2;
    let mut spectra = vec![vec![C64::new(0.0, 0.0); n_bins]; outputs.len()];
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut coherence = vec![0.0; n_lines * n_lines];
    let mut noise = vec![C64::new(0.0, 0.0); n_lines];
    let mut lines = vec![C64::new(0.0, 0.0); n_lines];
    let dn = 1.0 / grid.length_m();
    for bin in 1..n_bins {
        let n = grid.frequency(bin);
        if !grid.band.contains(n) {
            continue;
        }
        for i in 0..n_lines {
            for j in 0..=i {
                let g = lateral_coherence(n, layout.lines_y_m[i] - layout.lines_y_m[j], grid.waviness);
                coherence[i * n_lines + j] = g;
                coherence[j * n_lines + i] = g;
            }
        }
        semidefinite_cholesky(&mut coherence, n_lines);
        for w in noise.iter_mut() {
            *w = C64::new(StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
        }
        // E|X|² = G·Δn/2 per bin gives variance G·Δn after the Hermitian inverse transform.
        let amplitude = (displacement_psd(REFERENCE_GD_N0_M3, n, grid.waviness) * dn / 4.0).sqrt();
        for i in 0..n_lines {
            let mut acc = C64::new(0.0, 0.0);
            for j in 0..=i {
                acc += noise[j] * coherence[i * n_lines + j];
            }
            lines[i] = acc * amplitude;
        }
        for (out, spectrum) in outputs.iter().zip(spectra.iter_mut()) {
            spectrum[bin] = match *out {
                RoadOutput::Line(i) => lines[i],
                RoadOutput::Track { track, contact: Contact::Point } => lines[layout.tracks[track].centre_line],
                RoadOutput::Track { track, contact: Contact::Footprint } => {
                    let t = &layout.tracks[track];
                    let mean = t.lines.iter().map(|&l| lines[l]).sum::<C64>() / t.lines.len() as f64;
                    mean * along_track_average(n, layout.patch_length_m)
                }
            };
        }
    }
    inverse_transform_pairs(&spectra, grid.n_samples)
}

/// Transfer function of the average over a patch of length L along the track: sinc(nL).
pub fn along_track_average(n_cpm: f64, patch_length_m: f64) -> f64 {
    let x = std::f64::consts::PI * n_cpm * patch_length_m;
    if x.abs() < 1e-12 {
        1.0
    } else {
        x.sin() / x
    }
}

/// Lower Cholesky factor of a positive semidefinite matrix, in place (row-major, lower part).
/// Pivots that vanish (lines fully coherent with earlier ones at long wavelengths) give a
/// zero column instead of a failure.
fn semidefinite_cholesky(a: &mut [f64], n: usize) {
    const RELATIVE_PIVOT_FLOOR: f64 = 1e-12;
    for j in 0..n {
        let diag = a[j * n + j];
        let mut d = diag;
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= RELATIVE_PIVOT_FLOOR * diag {
            for i in j..n {
                a[i * n + j] = 0.0;
            }
            continue;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / l;
        }
    }
}

/// Hermitian inverse FFTs, two real outputs per complex transform.
fn inverse_transform_pairs(spectra: &[Vec<C64>], n: usize) -> Vec<Vec<f64>> {
    let ifft = FftPlanner::new().plan_fft_inverse(n);
    let mut out = Vec::with_capacity(spectra.len());
    let i = C64::new(0.0, 1.0);
    for pair in spectra.chunks(2) {
        let mut buf = vec![C64::new(0.0, 0.0); n];
        for (bin, &u) in pair[0].iter().enumerate().skip(1) {
            let w = pair.get(1).map_or(C64::new(0.0, 0.0), |s| s[bin]);
            buf[bin] = u + i * w;
            buf[n - bin] = u.conj() + i * w.conj();
        }
        ifft.process(&mut buf);
        out.push(buf.iter().map(|c| c.re).collect());
        if pair.len() == 2 {
            out.push(buf.iter().map(|c| c.im).collect());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::psd::Welch;
    use crate::road::spectrum::DEFAULT_WAVINESS;

    fn layout() -> SurfaceLayout {
        SurfaceLayout::new(&Params::default(), 5)
    }

    #[test]
    fn fft_length_is_smooth_and_covers_the_road() {
        let grid = RoadGrid::covering(2000.0, 0.01, SpatialBand::default(), DEFAULT_WAVINESS);
        assert!(grid.length_m() >= 2000.0);
        let mut n = grid.n_samples;
        for p in [2, 3, 5] {
            while n % p == 0 {
                n /= p;
            }
        }
        assert_eq!(n, 1);
        assert!(grid.n_samples < 200_010 * 9 / 8);
    }

    #[test]
    fn layout_shares_tracks_when_tracks_are_equal() {
        let l = layout();
        assert_eq!(l.lines_y_m.len(), 10);
        assert_eq!(l.tracks.len(), 2);
        assert_eq!(l.wheel_track, [0, 1, 0, 1]);
        assert!((l.lines_y_m[l.tracks[0].centre_line] - 0.621).abs() < 1e-12);
    }

    #[test]
    fn same_seed_same_road_and_outputs_do_not_change_the_draw() {
        let l = layout();
        let grid = RoadGrid::covering(200.0, 0.02, SpatialBand::default(), DEFAULT_WAVINESS);
        let a = generate(&l, &grid, 7, &[RoadOutput::Line(3)]);
        assert_eq!(a, generate(&l, &grid, 7, &[RoadOutput::Line(3)]));
        // Transformed in a pair instead of alone: equal up to FFT round-off.
        let b = generate(&l, &grid, 7, &[RoadOutput::Line(0), RoadOutput::Line(3)]);
        let scale = a[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(a[0].iter().zip(&b[1]).all(|(x, y)| (x - y).abs() <= 1e-12 * scale));
        let c = generate(&l, &grid, 8, &[RoadOutput::Line(3)]);
        assert_ne!(a[0], c[0]);
    }

    /// Band averages (1/3 octave) of the Welch PSD over several realisations of waviness w,
    /// against the class line, and of the measured coherence against γ_w(z), for the two wheel
    /// tracks (ρ = 2c) and two neighbouring lines of one footprint. Returns the worst errors
    /// (error, band centre cycles/m) of the PSD and of the coherence.
    fn worst_psd_and_coherence_errors(waviness: f64) -> ((f64, f64), (f64, f64)) {
        let l = layout();
        // 32 km records, 327 m segments: about 1500 segments over the realisations, so the
        // scatter of the lowest band (two bins) is about 2.5 %, well inside the 10 % bound.
        let grid = RoadGrid::covering(32_000.0, 0.04, SpatialBand::default(), waviness);
        let welch = Welch::new(8192, 1.0 / grid.dx_m);
        let picked = [l.tracks[0].centre_line, l.tracks[1].centre_line, l.tracks[0].centre_line + 1];
        let nb = welch.n_bins();
        let mut auto = [vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]];
        let mut cross = [vec![0.0; nb], vec![0.0; nb]];
        let realisations = 8;
        for seed in 0..realisations {
            let outputs: Vec<RoadOutput> = picked.iter().map(|&i| RoadOutput::Line(i)).collect();
            let r = generate(&l, &grid, seed, &outputs);
            for (acc, x) in auto.iter_mut().zip(&r) {
                acc.iter_mut().zip(welch.auto(x)).for_each(|(a, p)| *a += p);
            }
            for (acc, other) in cross.iter_mut().zip([&r[1], &r[2]]) {
                acc.iter_mut().zip(welch.cross(&r[0], other)).for_each(|(a, p)| *a += p.re);
            }
        }
        let rho = [picked[1], picked[2]].map(|i| l.lines_y_m[i] - l.lines_y_m[picked[0]]);
        let (mut worst_psd, mut worst_coh) = ((0.0f64, 0.0), (0.0f64, 0.0));
        let mut centre: f64 = 0.025;
        while centre < 8.5 {
            let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
            let bins: Vec<usize> = (1..nb).filter(|&k| (lo..hi).contains(&welch.frequency(k))).collect();
            let band_sum = |v: &Vec<f64>| bins.iter().map(|&k| v[k]).sum::<f64>();
            let expected: f64 =
                bins.iter().map(|&k| displacement_psd(REFERENCE_GD_N0_M3, welch.frequency(k), waviness)).sum();
            let measured = (band_sum(&auto[0]) + band_sum(&auto[1])) / (2.0 * realisations as f64);
            let error = (measured / expected - 1.0).abs();
            if error > worst_psd.0 {
                worst_psd = (error, centre);
            }
            for (pair, other) in [(0, 1), (1, 2)] {
                let measured = band_sum(&cross[pair]) / (band_sum(&auto[0]) * band_sum(&auto[other])).sqrt();
                let want =
                    bins.iter().map(|&k| lateral_coherence(welch.frequency(k), rho[pair], waviness)).sum::<f64>()
                        / bins.len() as f64;
                if (measured - want).abs() > worst_coh.0 {
                    worst_coh = ((measured - want).abs(), centre);
                }
            }
            centre *= 2f64.powf(1.0 / 3.0);
        }
        eprintln!(
            "w = {waviness}: road PSD: worst 1/3-octave band error {worst_psd:?}; coherence: worst error {worst_coh:?}"
        );
        (worst_psd, worst_coh)
    }

    #[test]
    fn welch_psd_follows_the_class_line_and_coherence_follows_z_k1() {
        let (psd, coh) = worst_psd_and_coherence_errors(DEFAULT_WAVINESS);
        // 3× the measured 0.031 and 0.0092 (fixed seeds: the estimates are deterministic).
        assert!(psd.0 < 0.095, "worst PSD band error {psd:?} (error, band centre cycles/m)");
        assert!(coh.0 < 0.028, "worst coherence error {coh:?} (error, band centre cycles/m)");
    }

    #[test]
    fn roads_of_waviness_3_follow_their_line_and_coherence() {
        let (psd, coh) = worst_psd_and_coherence_errors(3.0);
        // 3× the measured 0.041 (the lowest band: the steeper slope bends the Welch
        // estimate more) and 0.012.
        assert!(psd.0 < 0.125, "worst PSD band error {psd:?} (error, band centre cycles/m)");
        assert!(coh.0 < 0.037, "worst coherence error {coh:?} (error, band centre cycles/m)");
    }
}
