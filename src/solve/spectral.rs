//! The frequency-domain solver: exact expected spectra of the linear model on a stationary
//! Gaussian road, from the frequency response H(f) and the wheel-input cross-spectra. The
//! evaluator that turns them into ride metrics is `evaluate::spectral`.
//!
//! For speed v the wheel inputs have the one-sided cross-spectral matrix
//! S_q,ij(f) = G_d(n)/v · A(n)² · Γ_ij(n) · e^{i2πf(d_i − d_j)}, n = f/v, with A the
//! along-track footprint average, Γ the across-track average of the coherence z·K1(z) over
//! the lines of the two footprints (the centre lines for point contact), and d the lead of
//! the front axle, (a + b)/v. Every linear output has S_y = h S_q hᴴ; the paper's squared
//! angular-rate channels (x = α̇²g, y = β̇²h) are exact from Gaussian statistics: their
//! autocovariance is 2g²R(τ)², so their PSD is 4g²(P⊛P)(f) with P the two-sided PSD of α̇.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use super::layout::*;
use crate::metrics::comfort::IsoAxis;
use crate::metrics::weighting::Weighting;
use crate::model::{LinearModel, Params, N_DOF, N_WHEEL};
use crate::road::spectrum::{displacement_psd, lateral_coherence};
use crate::road::surface::{along_track_average, SurfaceLayout};
use crate::road::{Contact, SpatialBand, REFERENCE_GD_N0_M3};

type C64 = Complex<f64>;

/// Points of the log-spaced frequency grid for the linear channels.
pub const LOG_GRID_POINTS: usize = 4000;
/// Uniform grid of the squared angular-rate channels: spacing and extent (Hz). Pitch and
/// roll rates carry nothing above the wheel-hop modes (~13 Hz) that matters here.
pub const SQUARED_GRID_STEP_HZ: f64 = 0.005;
pub const SQUARED_GRID_MAX_HZ: f64 = 60.0;

/// The wheel inputs of a road under a vehicle at one speed.
#[derive(Debug, Clone)]
pub struct WheelInputSpectrum {
    pub layout: SurfaceLayout,
    pub contact: Contact,
    pub wheelbase_m: f64,
    pub band: SpatialBand,
}

impl WheelInputSpectrum {
    pub fn new(params: &Params, lines_per_footprint: usize, contact: Contact, band: SpatialBand) -> Self {
        WheelInputSpectrum {
            layout: SurfaceLayout::new(params, lines_per_footprint),
            contact,
            wheelbase_m: params.vehicle.wheelbase(),
            band,
        }
    }

    /// Spatial cross-spectrum of two wheel tracks at unit G_d(n0) = G_ref (m³): A(n)²·Γ(n)·G_d(n).
    pub fn spatial(&self, wheel_i: usize, wheel_j: usize, n_cpm: f64) -> f64 {
        if !self.band.contains(n_cpm) {
            return 0.0;
        }
        let (ti, tj) = (
            &self.layout.tracks[self.layout.wheel_track[wheel_i]],
            &self.layout.tracks[self.layout.wheel_track[wheel_j]],
        );
        let y = &self.layout.lines_y_m;
        let (gamma, along) = match self.contact {
            Contact::Point => (lateral_coherence(n_cpm, y[ti.centre_line] - y[tj.centre_line]), 1.0),
            Contact::Footprint => {
                let mut sum = 0.0;
                for &a in &ti.lines {
                    for &b in &tj.lines {
                        sum += lateral_coherence(n_cpm, y[a] - y[b]);
                    }
                }
                let a = along_track_average(n_cpm, self.layout.patch_length_m);
                (sum / (ti.lines.len() * tj.lines.len()) as f64, a * a)
            }
        };
        displacement_psd(REFERENCE_GD_N0_M3, n_cpm) * along * gamma
    }

    /// One-sided temporal cross-spectral matrix S_q(f) (m²/Hz) at unit roughness for speed v.
    pub fn temporal(&self, speed_m_s: f64, f_hz: f64) -> [[C64; N_WHEEL]; N_WHEEL] {
        let n = f_hz / speed_m_s;
        let lead = |w: usize| if w < 2 { self.wheelbase_m / speed_m_s } else { 0.0 };
        let mut s = [[C64::new(0.0, 0.0); N_WHEEL]; N_WHEEL];
        for (i, row) in s.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                let phase = 2.0 * std::f64::consts::PI * f_hz * (lead(i) - lead(j));
                *v = C64::from_polar(self.spatial(i, j, n) / speed_m_s, phase);
            }
        }
        s
    }
}

/// Linear output channels: coefficient rows over the DOF accelerations.
struct Channels {
    rows: Vec<[f64; N_DOF]>,
}

const CH_SEAT_Z: usize = 0;
const CH_BACK_Z: usize = 1;
const CH_FEET_Z: usize = 2;
const CH_RX: usize = 3;
const CH_RY: usize = 4;
/// The linear channel of segment j is `CH_FIRST_SEGMENT + j`.
pub const CH_FIRST_SEGMENT: usize = 5;

/// The linear channel of a weighted axis; None for the squared angular-rate axes (x, y).
pub fn linear_channel(axis: IsoAxis) -> Option<usize> {
    match axis {
        IsoAxis::SeatZ => Some(CH_SEAT_Z),
        IsoAxis::BackZ => Some(CH_BACK_Z),
        IsoAxis::FeetZ => Some(CH_FEET_Z),
        IsoAxis::SeatRx => Some(CH_RX),
        IsoAxis::SeatRy => Some(CH_RY),
        _ => None,
    }
}

impl Channels {
    fn new(params: &Params) -> Self {
        let unit = |dof: usize, gain: f64| {
            let mut r = [0.0; N_DOF];
            r[dof] = gain;
            r
        };
        let mut rows = vec![
            unit(FIRST_SEGMENT_DOF + PELVIS_SEG, 1.0),
            unit(FIRST_SEGMENT_DOF + THORACIC_SPINE_SEG, 1.0),
            unit(SPRUNG_Z_DOF, 1.0),
            unit(ROLL_DOF, params.seat.h + 0.5 * params.seat.h_s),
            unit(PITCH_DOF, params.seat.g),
        ];
        rows.extend((0..N_SEG).map(|j| unit(FIRST_SEGMENT_DOF + j, 1.0)));
        Channels { rows }
    }
}

/// h S hᴴ for a response row h (1 × wheels).
fn quadratic_form(h: &[C64; N_WHEEL], s: &[[C64; N_WHEEL]; N_WHEEL]) -> f64 {
    cross_form(h, s, h).re.max(0.0)
}

/// The cross-spectrum h_a S h_bᴴ of two response rows.
fn cross_form(a: &[C64; N_WHEEL], s: &[[C64; N_WHEEL]; N_WHEEL], b: &[C64; N_WHEEL]) -> C64 {
    let mut acc = C64::new(0.0, 0.0);
    for i in 0..N_WHEEL {
        for j in 0..N_WHEEL {
            acc += a[i] * s[i][j] * b[j].conj();
        }
    }
    acc
}

/// The weighted linear channels (seat z, back z, feet z, rx, ry) whose cross-spectra are kept.
const N_WEIGHTED: usize = CH_FIRST_SEGMENT;
/// Pairs a < b of the weighted channels.
const N_PAIRS: usize = N_WEIGHTED * (N_WEIGHTED - 1) / 2;

fn pair_index(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    a * (2 * N_WEIGHTED - a - 1) / 2 + (b - a - 1)
}

/// One point of the log grid: PSD of every linear channel and |cross-spectrum|² of every pair
/// of weighted channels.
struct GridPoint {
    f: f64,
    psd: Vec<f64>,
    cross_sq: [f64; N_PAIRS],
}

impl GridPoint {
    /// |S_ab(f)|² of two linear channels (a = b, or both weighted channels).
    fn cross_sq(&self, a: usize, b: usize) -> f64 {
        if a == b {
            self.psd[a] * self.psd[a]
        } else {
            assert!(a.max(b) < N_WEIGHTED, "cross-spectra are kept for the weighted channels only");
            self.cross_sq[pair_index(a, b)]
        }
    }
}

/// Expected spectra of one parameter set at one speed, at unit roughness (scale by
/// G_d(n0)/G_ref for a class).
pub struct SpeedResponse {
    /// PSD per linear channel and the weighted channels' cross-spectra on the log grid.
    log_grid: Vec<GridPoint>,
    /// PSD of x = α̇²·g and y = β̇²·h (per (G_d/G_ref)², they are quadratic) on the uniform grid.
    squared: Vec<(f64, [f64; 2])>,
    /// Segment PSDs at the organ Welch bins, [bin][segment].
    pub organ_bins: Vec<Vec<f64>>,
}

impl SpeedResponse {
    pub fn new(params: &Params, inputs: &WheelInputSpectrum, speed_m_s: f64, organ_bin_hz: &[f64]) -> Self {
        let model = LinearModel::full(params);
        let channels = Channels::new(params);
        let two_pi = 2.0 * std::f64::consts::PI;
        let row_response = |h: &nalgebra::DMatrix<C64>, coef: &[f64; N_DOF], scale: C64| -> [C64; N_WHEEL] {
            std::array::from_fn(|w| (0..N_DOF).map(|d| h[(d, w)] * coef[d]).sum::<C64>() * scale)
        };
        let accelerations = |f: f64| -> (nalgebra::DMatrix<C64>, [[C64; N_WHEEL]; N_WHEEL]) {
            (model.displacement_response(f), inputs.temporal(speed_m_s, f))
        };
        let (f_lo, f_hi) = (inputs.band.lo_cpm * speed_m_s, inputs.band.hi_cpm * speed_m_s);
        let ratio = (f_hi / f_lo).powf(1.0 / (LOG_GRID_POINTS - 1) as f64);
        let log_grid = (0..LOG_GRID_POINTS)
            .map(|k| {
                let f = f_lo * ratio.powi(k as i32);
                let (h, s) = accelerations(f);
                let w = two_pi * f;
                let rows: Vec<[C64; N_WHEEL]> =
                    channels.rows.iter().map(|c| row_response(&h, c, C64::new(-w * w, 0.0))).collect();
                let psd = rows.iter().map(|r| quadratic_form(r, &s)).collect();
                let mut cross_sq = [0.0; N_PAIRS];
                for a in 0..N_WEIGHTED {
                    for b in a + 1..N_WEIGHTED {
                        cross_sq[pair_index(a, b)] = cross_form(&rows[a], &s, &rows[b]).norm_sqr();
                    }
                }
                GridPoint { f, psd, cross_sq }
            })
            .collect();
        let organ_bins = organ_bin_hz
            .iter()
            .map(|&f| {
                if f <= 0.0 {
                    return vec![0.0; N_SEG];
                }
                let (h, s) = accelerations(f);
                let w = two_pi * f;
                channels.rows[CH_FIRST_SEGMENT..]
                    .iter()
                    .map(|c| quadratic_form(&row_response(&h, c, C64::new(-w * w, 0.0)), &s))
                    .collect()
            })
            .collect();
        // Angular-rate PSDs on a uniform grid, then the squared channels by convolution.
        let n_uniform = (SQUARED_GRID_MAX_HZ.min(f_hi) / SQUARED_GRID_STEP_HZ).ceil() as usize;
        // Pitch and roll rate PSDs, [k][channel], at k·Δf.
        let rate_psd: Vec<[f64; 2]> = (0..=n_uniform)
            .map(|k| {
                let f = k as f64 * SQUARED_GRID_STEP_HZ;
                if k == 0 || f < f_lo {
                    return [0.0; 2];
                }
                let (h, s) = accelerations(f);
                let iw = C64::new(0.0, two_pi * f);
                [PITCH_DOF, ROLL_DOF].map(|dof| {
                    let mut coef = [0.0; N_DOF];
                    coef[dof] = 1.0;
                    quadratic_form(&row_response(&h, &coef, iw), &s)
                })
            })
            .collect();
        let gains = [params.seat.g, params.seat.h];
        let squared_c: Vec<Vec<f64>> = (0..2)
            .map(|c| {
                let channel: Vec<f64> = rate_psd.iter().map(|p| p[c]).collect();
                squared_channel_psd(&channel, SQUARED_GRID_STEP_HZ, gains[c])
            })
            .collect();
        let squared =
            (0..=n_uniform).map(|k| (k as f64 * SQUARED_GRID_STEP_HZ, [squared_c[0][k], squared_c[1][k]])).collect();
        SpeedResponse { log_grid, squared, organ_bins }
    }

    /// ∫ |W(f)|^2 S_c(f) df over the log grid (trapezoid); `weighting` None = unweighted.
    pub fn variance(&self, channel: usize, weighting: Option<Weighting>) -> f64 {
        let value = |p: &GridPoint| p.psd[channel] * weighting.map_or(1.0, |w| w.response(p.f).norm_sqr());
        trapezoid(self.log_grid.iter().map(|p| (p.f, value(p))))
    }

    /// Variance of the mean square over a ride of `duration_s` of Σ c·y² for linear channels
    /// y given as (channel, weighting, c), optionally band-limited to [lo, hi] Hz: for jointly
    /// Gaussian stationary y_a, Cov(ms_a, ms_b) = (1/T) ∫₀^∞ |S_ab(f)|² df (S one-sided), once T
    /// is long against their correlation times. Scale by (G_d(n0)/G_ref)² for a class.
    pub fn mean_square_variance(
        &self,
        terms: &[(usize, Option<Weighting>, f64)],
        duration_s: f64,
        band_hz: Option<(f64, f64)>,
    ) -> f64 {
        let (lo, hi) = band_hz.unwrap_or((0.0, f64::INFINITY));
        let weight = |w: Option<Weighting>, f: f64| w.map_or(1.0, |w| w.response(f).norm_sqr());
        let value = |p: &GridPoint| {
            let mut sum = 0.0;
            for &(a, wa, ca) in terms {
                for &(b, wb, cb) in terms {
                    sum += ca * cb * weight(wa, p.f) * weight(wb, p.f) * p.cross_sq(a, b);
                }
            }
            sum
        };
        trapezoid(self.log_grid.iter().filter(|p| (lo..=hi).contains(&p.f)).map(|p| (p.f, value(p)))) / duration_s
    }

    /// [`Self::mean_square_variance`] of one squared channel as if it were Gaussian with its
    /// PSD (it is not: see the caller's factor). Scale by (G_d(n0)/G_ref)⁴.
    pub fn squared_mean_square_variance(&self, which: usize, weighting: Weighting, duration_s: f64) -> f64 {
        let value = |(f, s): &(f64, [f64; 2])| (s[which] * weighting.response(*f).norm_sqr()).powi(2);
        trapezoid(self.squared.iter().map(|p| (p.0, value(p)))) / duration_s
    }

    /// ∫ |W(f)|^2 S(f) df of the squared channel `which` (0: x = α̇²g, 1: y = β̇²h).
    pub fn squared_variance(&self, which: usize, weighting: Weighting) -> f64 {
        trapezoid(self.squared.iter().map(|(f, s)| (*f, s[which] * weighting.response(*f).norm_sqr())))
    }
}

fn trapezoid(points: impl Iterator<Item = (f64, f64)>) -> f64 {
    let mut total = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for (x, y) in points {
        if let Some((x0, y0)) = prev {
            total += 0.5 * (y + y0) * (x - x0);
        }
        prev = Some((x, y));
    }
    total
}

/// One-sided PSD of g·u² for a zero-mean Gaussian u with one-sided PSD `s_u` on the uniform
/// grid k·Δf: 4g²(P⊛P)(f), P = s_u/2 the two-sided PSD (the mean drops out).
pub fn squared_channel_psd(s_u: &[f64], df: f64, gain: f64) -> Vec<f64> {
    let n = s_u.len();
    // Two-sided P on −(n−1)..(n−1), placed so the convolution index shifts are plain.
    let len = (4 * n).next_power_of_two();
    let mut p = vec![C64::new(0.0, 0.0); len];
    for k in 0..n {
        p[n - 1 + k].re = 0.5 * s_u[k];
        p[n - 1 - k].re = 0.5 * s_u[k];
    }
    let mut planner = FftPlanner::new();
    let fft = planner.plan_fft_forward(len);
    let ifft = planner.plan_fft_inverse(len);
    fft.process(&mut p);
    for v in p.iter_mut() {
        *v = *v * *v;
    }
    ifft.process(&mut p);
    // Full convolution index of frequency k·Δf is 2(n−1) + k.
    (0..n).map(|k| 4.0 * gain * gain * p[2 * (n - 1) + k].re / len as f64 * df).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::psd::Welch;
    use crate::road::surface::{generate, RoadGrid, RoadOutput};

    /// The footprint inputs' spatial cross-spectra against Welch estimates of generated roads:
    /// the auto spectrum of a footprint-averaged track, and the FR–FL coherence.
    #[test]
    fn wheel_input_spectra_match_generated_footprint_inputs() {
        let params = Params::default();
        let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, SpatialBand::default());
        // Long segments (0.003 cycles/m bins): the Welch smoothing bias of the steep n⁻² slope
        // grows as (Δn/n)², about 4 % at 0.05 cycles/m with 0.012 cycles/m bins.
        let grid = RoadGrid::covering(32_000.0, 0.02, SpatialBand::default());
        let welch = Welch::new(16384, 1.0 / grid.dx_m);
        let nb = welch.n_bins();
        let (mut auto, mut cross) = (vec![0.0; nb], vec![0.0; nb]);
        let mut auto_left = vec![0.0; nb];
        let realisations = 8;
        for seed in 0..realisations {
            let tracks = generate(
                &inputs.layout,
                &grid,
                seed,
                &[0, 1].map(|track| RoadOutput::Track { track, contact: Contact::Footprint }),
            );
            auto.iter_mut().zip(welch.auto(&tracks[0])).for_each(|(a, p)| *a += p);
            auto_left.iter_mut().zip(welch.auto(&tracks[1])).for_each(|(a, p)| *a += p);
            cross.iter_mut().zip(welch.cross(&tracks[0], &tracks[1])).for_each(|(a, p)| *a += p.re);
        }
        let (mut worst_psd, mut worst_coh): (f64, f64) = (0.0, 0.0);
        let mut centre: f64 = 0.05;
        while centre < 6.0 {
            let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
            let bins: Vec<usize> = (1..nb).filter(|&k| (lo..hi).contains(&welch.frequency(k))).collect();
            let sum = |v: &Vec<f64>| bins.iter().map(|&k| v[k]).sum::<f64>();
            let expected: f64 = bins.iter().map(|&k| inputs.spatial(0, 0, welch.frequency(k))).sum();
            let expected_cross: f64 = bins.iter().map(|&k| inputs.spatial(0, 1, welch.frequency(k))).sum();
            worst_psd = worst_psd.max((sum(&auto) / realisations as f64 / expected - 1.0).abs());
            let coherence = sum(&cross) / (sum(&auto) * sum(&auto_left)).sqrt();
            worst_coh = worst_coh.max((coherence - expected_cross / expected).abs());
            centre *= 2f64.powf(1.0 / 3.0);
        }
        eprintln!("footprint input: worst PSD band error {worst_psd:.4}, worst FR–FL coherence error {worst_coh:.4}");
        // 3× the measured 0.021 and 0.0099 (fixed seeds).
        assert!(worst_psd < 0.062, "{worst_psd}");
        assert!(worst_coh < 0.03, "{worst_coh}");
    }

    #[test]
    fn front_leads_rear_by_the_wheelbase() {
        let params = Params::default();
        let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, SpatialBand::default());
        let (v, f) = (20.0, 1.3);
        let s = inputs.temporal(v, f);
        // FR and RR run on one track: equal magnitude, phase 2πf·wheelbase/v.
        let phase = 2.0 * std::f64::consts::PI * f * params.vehicle.wheelbase() / v;
        assert!((s[0][2].norm() - s[0][0].norm()).abs() < 1e-18);
        let got = s[0][2].arg();
        let want = (phase + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    /// A narrow-band u with PSD at f0 gives g·u² a line at 2f0 of power g²σ⁴/2 and the same
    /// spread as u; total power of g·u² minus its mean is 2g²σ⁴.
    #[test]
    fn squared_gaussian_channel_has_variance_2_g2_sigma4() {
        let df = 0.01;
        let n = 4000;
        let s_u: Vec<f64> = (0..n)
            .map(|k| {
                let f = k as f64 * df;
                (-((f - 5.0) / 0.5).powi(2)).exp()
            })
            .collect();
        let sigma2: f64 = s_u.iter().sum::<f64>() * df;
        let sx = squared_channel_psd(&s_u, df, 0.3);
        let var: f64 = sx.iter().sum::<f64>() * df;
        let want = 2.0 * 0.09 * sigma2 * sigma2;
        assert!((var / want - 1.0).abs() < 0.01, "{var} vs {want}");
    }
}
