//! The frequency-domain solver: exact expected spectra of the linear model on a stationary
//! Gaussian road, from the frequency response H(f) and the wheel-input cross-spectra. The
//! evaluator that turns them into ride metrics is `evaluate::spectral`.
//!
//! For speed v the wheel inputs have the one-sided cross-spectral matrix
//! S_q,ij(f) = X_tt'(n)/v · e^{i2πf(d_i − d_j)}, n = f/v, with X_tt' = G_d(n)·A(n)²·Γ_tt'(n)
//! the spatial cross-spectrum of the tracks t, t' the wheels run on (A the along-track
//! footprint average, Γ the across-track average of the line coherence over the lines of the
//! two footprints, the centre lines for point contact) and d the lead of the front axle,
//! (a + b)/v. Every linear output y has S_y = Σ_tt' G_t X_tt' G_t'* / v with
//! G_t = Σ_{wheels w on t} H_yw e^{i2πf d_w}.
//!
//! Cost: per parameter set one pole–residue decomposition ([`PoleResidue`]), after which H at
//! a frequency is a sum over 36 poles; per layout the coherence tabulated once on a log grid of
//! spatial frequency that every speed shares (f_k = n_k·v), so a new speed only re-maps f;
//! per speed the weightings tabulated once on its grids.
//!
//! The paper's squared angular-rate channels (x = α̇²g, y = β̇²h) are exact from Gaussian
//! statistics: their autocovariance is 2g²R(τ)², so their PSD is 4g²(P⊛P)(f) with P the
//! two-sided PSD of α̇.

mod channels;
mod road_input;
#[cfg(test)]
mod tests;

use std::sync::{Arc, OnceLock};

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use super::layout::*;
use crate::dsp::quadrature::{log_spaced, trapezoid, LogSimpson};
use crate::metrics::axes::AxisReading;
use crate::metrics::comfort::IsoAxis;
use crate::metrics::weighting::Weighting;
use crate::model::assembly::body_corners;
use crate::model::params::is_front_wheel;
use crate::model::poles::PoleResidue;
use crate::model::{LinearModel, Params, N_WHEEL};
use crate::road::surface::SurfaceLayout;
use crate::road::SpatialBand;

type C64 = Complex<f64>;
pub(crate) use channels::*;
pub(crate) use road_input::*;

/// One parameter set's responses to the road tracks: the poles, and per pole the residue
/// factors of the output channels and of the wheel inputs.
pub(crate) struct TrackModel {
    poles: Vec<C64>,
    /// `φ_p[dof]/a_p` of the output DOFs ([`out_dofs`]), `[out dof][pole]`.
    shapes: Vec<Vec<C64>>,
    /// The first wheel's output row.
    first_wheel: usize,
    /// The linear channels' terms ([`channels()`]).
    channels: Vec<Vec<ChannelTerm>>,
    /// Which simulated axes are linear channels; the gains (g, h) of the squared ones
    /// (x = α̇²·g, y = β̇²·h, the paper's) where there are any.
    linear_axes: [bool; N_AXIS],
    squared_gains: Option<[f64; 2]>,
    /// φ_pᵀKq and φ_pᵀCq, `[pole][wheel]`.
    input_stiffness: Vec<[C64; N_WHEEL]>,
    input_damping: Vec<[C64; N_WHEEL]>,
    wheel_track: [usize; N_WHEEL],
    wheelbase_m: f64,
    /// Tyre stiffness and damping, and the (pitch, roll) levers of the body corners.
    tyre: (f64, f64),
    corners: [(f64, f64); N_WHEEL],
}

impl TrackModel {
    pub(crate) fn new(params: &Params, layout: &SurfaceLayout, axes: AxisReading) -> Self {
        let poles = PoleResidue::new(&LinearModel::full(params));
        let (out, first_wheel) = out_dofs(params);
        let channels = channels(params, axes, &out);
        let linear_axes: [bool; N_AXIS] = std::array::from_fn(|i| !channels[i].is_empty());
        let rate_gain = |a: IsoAxis| axes.form(params, a).iter().map(|t| t.rate_squared).sum::<f64>();
        let squared_gains =
            linear_axes.contains(&false).then(|| [rate_gain(IsoAxis::SeatX), rate_gain(IsoAxis::SeatY)]);
        let wheels = |m: &Vec<Vec<C64>>| -> Vec<[C64; N_WHEEL]> {
            m.iter().map(|row| std::array::from_fn(|w| row[w])).collect()
        };
        TrackModel {
            shapes: out.iter().map(|&dof| poles.shapes.iter().map(|s| s[dof]).collect()).collect(),
            first_wheel,
            channels,
            linear_axes,
            squared_gains,
            input_stiffness: wheels(&poles.input_stiffness),
            input_damping: wheels(&poles.input_damping),
            wheel_track: layout.wheel_track,
            wheelbase_m: params.vehicle.wheelbase(),
            tyre: (params.vehicle.tyre_stiffness, params.vehicle.tyre_damping),
            corners: body_corners(&params.vehicle),
            poles: poles.poles,
        }
    }

    /// Track responses of the road-holding outputs at ω from the DOFs' displacement rows:
    /// tyre force (k_t + iωc_t)·(q_w − z_w), with q_w the wheel's own track (led by the
    /// wheelbase at the front), and travel z_r + lever·α + track·β − z_w.
    fn holding_rows(&self, dofs: &[TrackRow], omega: f64, lead: C64) -> [TrackRow; N_HOLDING] {
        let tyre = C64::new(self.tyre.0, omega * self.tyre.1);
        let mut rows = [[C64::new(0.0, 0.0); N_WHEEL]; N_HOLDING];
        for w in 0..N_WHEEL {
            let wheel = &dofs[self.first_wheel + w];
            let (lever, track) = self.corners[w];
            for t in 0..N_WHEEL {
                let own = if t == self.wheel_track[w] {
                    if is_front_wheel(w) {
                        lead
                    } else {
                        C64::new(1.0, 0.0)
                    }
                } else {
                    C64::new(0.0, 0.0)
                };
                rows[HOLDING_TYRE_FORCE + w][t] = tyre * (own - wheel[t]);
                rows[HOLDING_TRAVEL + w][t] =
                    dofs[OUT_SPRUNG_Z][t] + dofs[OUT_PITCH][t] * lever + dofs[OUT_ROLL][t] * track - wheel[t];
            }
        }
        rows
    }

    /// Whether the model has a suspension seat's frame (its row comes before the wheels').
    fn has_seat_frame(&self) -> bool {
        self.first_wheel > OUT_SEAT_FRAME
    }

    /// The variance of a suspension seat's relative velocity, frame minus mount ((m/s)²), on
    /// the unit road at the grid's speed: ∫ω²·S_travel over the log grid (0 on a rigid seat).
    pub(crate) fn seat_rate_variance(&self, inputs: &WheelInputSpectrum, grid: &SpeedGrid) -> f64 {
        if !self.has_seat_frame() {
            return 0.0;
        }
        let floor = &self.channels[CH_FLOOR_Z];
        let (v, nt) = (grid.speed_m_s, inputs.n_tracks());
        let mut rate_psd = vec![0.0; grid.log_hz.len()];
        self.track_responses(&self.shapes[OUT_SPRUNG_Z..OUT_SEAT_FRAME + 1], &grid.log_hz, v, |k, body| {
            let (omega, x) = (2.0 * std::f64::consts::PI * grid.log_hz[k], inputs.matrix(SpatialPoint::Grid(k)));
            rate_psd[k] = omega * omega * quadratic_form(&seat_travel_row(floor, body, OUT_SPRUNG_Z), &x, nt) / v;
        });
        grid.log_rule.integrate(|k| rate_psd[k])
    }

    /// Displacement responses G_t(f) of the channels `shapes` to the tracks at speed v, at
    /// every frequency of `freqs_hz`: `visit(i, rows)` gets `rows[channel][track]` at `freqs_hz[i]`.
    ///
    /// Why blocks: the frequencies of a block are independent lanes of one pole loop, laid
    /// out so that the compiler vectorises the complex multiply–adds across them.
    fn track_responses(
        &self,
        shapes: &[Vec<C64>],
        freqs_hz: &[f64],
        speed_m_s: f64,
        mut visit: impl FnMut(usize, &[TrackRow]),
    ) {
        let nt = self.wheel_track.iter().max().map_or(0, |t| t + 1);
        let rows_out = shapes.len() * nt;
        let mut acc_re = vec![[0.0; BLOCK]; rows_out];
        let mut acc_im = vec![[0.0; BLOCK]; rows_out];
        let mut rows = vec![[C64::new(0.0, 0.0); N_WHEEL]; shapes.len()];
        let delay_s = self.wheelbase_m / speed_m_s;
        for (block, chunk) in freqs_hz.chunks(BLOCK).enumerate() {
            // Lanes past the end repeat the last frequency and are not visited.
            let w: [f64; BLOCK] = std::array::from_fn(|k| 2.0 * std::f64::consts::PI * chunk[k.min(chunk.len() - 1)]);
            let (lead_im, lead_re): ([f64; BLOCK], [f64; BLOCK]) = {
                let sc: [(f64, f64); BLOCK] = std::array::from_fn(|k| (w[k] * delay_s).sin_cos());
                (sc.map(|x| x.0), sc.map(|x| x.1))
            };
            let lanes = Lanes { w, lead_re, lead_im };
            pole_sum(self, shapes, nt, &lanes, &mut acc_re, &mut acc_im);
            for k in 0..chunk.len() {
                for (c, row) in rows.iter_mut().enumerate() {
                    for (t, x) in row.iter_mut().enumerate().take(nt) {
                        *x = C64::new(acc_re[c * nt + t][k], acc_im[c * nt + t][k]);
                    }
                }
                visit(block * BLOCK + k, &rows);
            }
        }
    }
}

/// Frequencies per vectorised block of [`TrackModel::track_responses`].
const BLOCK: usize = 8;

/// The lanes of one block: ω and the front axle's lead e^{iωd/v}.
struct Lanes {
    w: [f64; BLOCK],
    lead_re: [f64; BLOCK],
    lead_im: [f64; BLOCK],
}

/// acc[channel·nt + track] = Σ_p shape_p · (Σ_{wheels on track} (φᵀKq + iω φᵀCq)·lead)/(iω − λ_p),
/// compiled for AVX2/FMA as well as the base x86-64 and chosen at run time. No operation
/// is reordered between the versions, so they give the same bits.
#[multiversion::multiversion(targets("x86_64+avx+avx2+fma"))]
fn pole_sum(
    model: &TrackModel,
    shapes: &[Vec<C64>],
    nt: usize,
    lanes: &Lanes,
    acc_re: &mut [[f64; BLOCK]],
    acc_im: &mut [[f64; BLOCK]],
) {
    let w = &lanes.w;
    for row in acc_re.iter_mut().chain(acc_im.iter_mut()) {
        *row = [0.0; BLOCK];
    }
    for (p, pole) in model.poles.iter().enumerate() {
        // g = 1/(iω − λ).
        let mut g_re = [0.0; BLOCK];
        let mut g_im = [0.0; BLOCK];
        for k in 0..BLOCK {
            let (x, y) = (-pole.re, w[k] - pole.im);
            let d = 1.0 / (x * x + y * y);
            g_re[k] = x * d;
            g_im[k] = -y * d;
        }
        // r_t = g·Σ_{w on t} (φᵀKq + iω φᵀCq)·lead_w.
        let mut r_re = [[0.0; BLOCK]; N_WHEEL];
        let mut r_im = [[0.0; BLOCK]; N_WHEEL];
        for wheel in 0..N_WHEEL {
            let (b0, b1) = (model.input_stiffness[p][wheel], model.input_damping[p][wheel]);
            let t = model.wheel_track[wheel];
            for k in 0..BLOCK {
                let (mut x, mut y) = (b0.re - w[k] * b1.im, b0.im + w[k] * b1.re);
                if wheel < 2 {
                    (x, y) = (x * lanes.lead_re[k] - y * lanes.lead_im[k], x * lanes.lead_im[k] + y * lanes.lead_re[k]);
                }
                r_re[t][k] += x;
                r_im[t][k] += y;
            }
        }
        for t in 0..nt {
            for k in 0..BLOCK {
                let (x, y) = (r_re[t][k], r_im[t][k]);
                r_re[t][k] = x * g_re[k] - y * g_im[k];
                r_im[t][k] = x * g_im[k] + y * g_re[k];
            }
        }
        for (c, shape) in shapes.iter().enumerate() {
            let a = shape[p];
            for t in 0..nt {
                let (out_re, out_im) = (&mut acc_re[c * nt + t], &mut acc_im[c * nt + t]);
                for k in 0..BLOCK {
                    out_re[k] += a.re * r_re[t][k] - a.im * r_im[t][k];
                    out_im[k] += a.re * r_im[t][k] + a.im * r_re[t][k];
                }
            }
        }
    }
}

/// G_a X G_bᴴ of two channels' track responses.
fn cross_form(a: &TrackRow, x: &[[f64; N_WHEEL]; N_WHEEL], b: &TrackRow, n_tracks: usize) -> C64 {
    let mut acc = C64::new(0.0, 0.0);
    for t in 0..n_tracks {
        for u in 0..n_tracks {
            acc += a[t] * b[u].conj() * x[t][u];
        }
    }
    acc
}

fn quadratic_form(a: &TrackRow, x: &[[f64; N_WHEEL]; N_WHEEL], n_tracks: usize) -> f64 {
    cross_form(a, x, a, n_tracks).re.max(0.0)
}

/// The frequency grids of one speed over a band, with the weightings tabulated on them.
pub(crate) struct SpeedGrid {
    pub(crate) speed_m_s: f64,
    /// The road band the grids span.
    pub(crate) band: SpatialBand,
    /// f_k = n_k·v: the log grid of [`WheelInputSpectrum::n_cpm`] at this speed.
    pub(crate) log_hz: Vec<f64>,
    /// k·Δf up to the lesser of [`SQUARED_GRID_MAX_HZ`] and twice the band's upper edge: the
    /// square of a rate carries the sums of its frequencies.
    pub(crate) uniform_hz: Vec<f64>,
    /// The grid below the band, [`WheelInputSpectrum::below_n_cpm`]·v.
    pub(crate) below_hz: Vec<f64>,
    /// Simpson weights of the whole log grid ([`LogSimpson`]).
    log_rule: LogSimpson,
    /// Per uniform point, its stencil on the log grid (None outside the band).
    uniform_from_log: Vec<Option<(usize, [f64; 4])>>,
    log_weights: [OnceLock<Vec<f64>>; 6],
    uniform_weights: [OnceLock<Vec<f64>>; 6],
    below_weights: [OnceLock<Vec<f64>>; 6],
    /// FFT of |W|² on the uniform grid, zero-padded to [`convolution_len`].
    weight_spectra: [OnceLock<Vec<C64>>; 6],
}

impl SpeedGrid {
    pub(crate) fn new(band: SpatialBand, speed_m_s: f64) -> Self {
        let log_hz: Vec<f64> =
            log_spaced(band.lo_cpm, band.hi_cpm, LOG_GRID_POINTS).iter().map(|n| n * speed_m_s).collect();
        let f_hi = band.hi_cpm * speed_m_s;
        let n_uniform = (SQUARED_GRID_MAX_HZ.min(2.0 * f_hi) / SQUARED_GRID_STEP_HZ).ceil() as usize;
        let uniform_hz: Vec<f64> = (0..=n_uniform).map(|k| k as f64 * SQUARED_GRID_STEP_HZ).collect();
        SpeedGrid {
            speed_m_s,
            band,
            uniform_from_log: uniform_hz.iter().map(|&f| log_grid_stencil(&log_hz, f)).collect(),
            log_rule: LogSimpson::new(&log_hz, 0.0, f64::INFINITY),
            log_hz,
            uniform_hz,
            below_hz: below_band_grid_cpm(band).iter().map(|n| n * speed_m_s).collect(),
            log_weights: Default::default(),
            uniform_weights: Default::default(),
            below_weights: Default::default(),
            weight_spectra: Default::default(),
        }
    }

    fn table<'a>(cell: &'a OnceLock<Vec<f64>>, weighting: Weighting, f: &[f64]) -> &'a [f64] {
        cell.get_or_init(|| weighting.power_response(f))
    }

    /// |W(f_k)|² on the log grid.
    pub(crate) fn log_weight(&self, weighting: Weighting) -> &[f64] {
        Self::table(&self.log_weights[weighting.index()], weighting, &self.log_hz)
    }

    /// |W(f)|² on the uniform grid.
    pub(crate) fn uniform_weight(&self, weighting: Weighting) -> &[f64] {
        Self::table(&self.uniform_weights[weighting.index()], weighting, &self.uniform_hz)
    }

    /// |W(f)|² on the grid below the band.
    pub(crate) fn below_weight(&self, weighting: Weighting) -> &[f64] {
        Self::table(&self.below_weights[weighting.index()], weighting, &self.below_hz)
    }

    /// The FFT of |W|² on the uniform grid (index k = k·Δf), for convolutions with it.
    fn weight_spectrum(&self, weighting: Weighting) -> &[C64] {
        self.weight_spectra[weighting.index()].get_or_init(|| {
            let mut w = vec![C64::new(0.0, 0.0); convolution_len(self.uniform_hz.len())];
            for (x, &p) in w.iter_mut().zip(self.uniform_weight(weighting)) {
                x.re = p;
            }
            transform(&*fft_pair(w.len()).0, &mut w);
            w
        })
    }
}

/// The 4-point Lagrange stencil in ln f on the log grid `log_hz` at `f`: the first point and
/// the weights (fourth order in the grid step, a fraction of the few per cent that the PSD's
/// peaks are wide); None outside the grid.
fn log_grid_stencil(log_hz: &[f64], f: f64) -> Option<(usize, [f64; 4])> {
    let (first, last) = (log_hz[0], log_hz[log_hz.len() - 1]);
    if !(f >= first && f <= last) {
        return None;
    }
    let step = (last / first).ln() / (log_hz.len() - 1) as f64;
    let at = (f / first).ln() / step;
    let i = (at.floor() as usize).clamp(1, log_hz.len() - 3);
    let s = at - i as f64;
    let w = [
        -s * (s - 1.0) * (s - 2.0) / 6.0,
        (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
        -(s + 1.0) * s * (s - 2.0) / 2.0,
        (s + 1.0) * s * (s - 1.0) / 6.0,
    ];
    Some((i - 1, w))
}

/// One point of the log grid: PSD of every linear channel and |cross-spectrum|² of every pair
/// of weighted channels.
struct GridPoint {
    psd: [f64; N_CHANNELS],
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
pub(crate) struct SpeedResponse {
    grid: Arc<SpeedGrid>,
    /// PSD per linear channel and the weighted channels' cross-spectra on the log grid.
    log_grid: Vec<GridPoint>,
    /// PSD of each road-holding output ([`N_HOLDING`]) on the log grid.
    holding: Vec<[f64; N_HOLDING]>,
    /// PSD of a suspension seat's travel on the log grid (m²/Hz; empty on a rigid seat).
    seat_travel: Vec<f64>,
    /// PSD of x = α̇²·g and y = β̇²·h (per (G_d/G_ref)², they are quadratic) on the uniform grid.
    squared: Vec<[f64; 2]>,
    /// Segment PSDs at the organ Welch bins, `[bin][segment]`.
    pub(crate) organ_bins: Vec<Vec<f64>>,
    /// PSD per linear channel on the grid below the band (the ISO line continued).
    below: Vec<[f64; N_CHANNELS]>,
    /// One-sided PSDs of pitch and roll rate on the uniform grid, and the gains g, h that
    /// make the squared channels of them.
    rates: [Vec<f64>; 2],
    /// Their two-sided spectra's FFTs ([`two_sided_spectra`]), for the convolutions.
    rate_spectra: [Vec<C64>; 2],
    rate_gains: [f64; 2],
    linear_axes: [bool; N_AXIS],
}

impl SpeedResponse {
    /// The road band of its speed.
    pub(crate) fn band(&self) -> SpatialBand {
        self.grid.band
    }

    pub(crate) fn new(
        model: &TrackModel,
        inputs: &WheelInputSpectrum,
        grid: Arc<SpeedGrid>,
        organ_bin_hz: &[f64],
    ) -> Self {
        let v = grid.speed_m_s;
        let nt = inputs.n_tracks();
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut log_grid = Vec::with_capacity(grid.log_hz.len());
        let mut rows = [[C64::new(0.0, 0.0); N_WHEEL]; N_CHANNELS];
        let mut holding = Vec::with_capacity(grid.log_hz.len());
        let mut seat_travel = Vec::new();
        let mut log_rates = Vec::with_capacity(grid.log_hz.len());
        let delay_s = model.wheelbase_m / v;
        model.track_responses(&model.shapes, &grid.log_hz, v, |k, dofs| {
            let x = inputs.matrix(SpatialPoint::Grid(k));
            let omega = two_pi * grid.log_hz[k];
            for (row, terms) in rows.iter_mut().zip(&model.channels) {
                *row = channel_row(terms, dofs, omega);
            }
            let (lead_im, lead_re) = (omega * delay_s).sin_cos();
            let held = model.holding_rows(dofs, omega, C64::new(lead_re, lead_im));
            holding.push(held.map(|row| quadratic_form(&row, &x, nt) / v));
            if model.has_seat_frame() {
                seat_travel.push(quadratic_form(&seat_travel_row(&model.channels[CH_FLOOR_Z], dofs, 0), &x, nt) / v);
            }
            log_rates.push([OUT_PITCH, OUT_ROLL].map(|dof| omega * omega / v * quadratic_form(&dofs[dof], &x, nt)));
            // Accelerations: (ω²)² on the PSD, and 1/v from spatial to temporal.
            let w4 = (two_pi * grid.log_hz[k]).powi(4) / v;
            let psd = std::array::from_fn(|c| w4 * quadratic_form(&rows[c], &x, nt));
            let mut cross_sq = [0.0; N_PAIRS];
            for a in 0..N_WEIGHTED {
                for b in a + 1..N_WEIGHTED {
                    cross_sq[pair_index(a, b)] = (cross_form(&rows[a], &x, &rows[b], nt) * w4).norm_sqr();
                }
            }
            log_grid.push(GridPoint { psd, cross_sq });
        });
        let organ_hz: Vec<f64> = organ_bin_hz.iter().copied().filter(|&f| f > 0.0).collect();
        let mut organ_bins = vec![vec![0.0; N_SEG]; organ_bin_hz.len() - organ_hz.len()];
        let segments = &model.shapes[OUT_SEGMENTS..OUT_SEGMENTS + N_SEG];
        model.track_responses(segments, &organ_hz, v, |k, rows| {
            let f = organ_hz[k];
            let x = inputs.matrix(SpatialPoint::Exact(f / v));
            let w4 = (two_pi * f).powi(4) / v;
            organ_bins.push(rows.iter().map(|r| w4 * quadratic_form(r, &x, nt)).collect());
        });
        // Angular-rate PSDs on the uniform grid, interpolated from the log grid (nothing below
        // or above the band; f = 0, the mean, drops out), then the squared channels by
        // convolution.
        // (Only where an axis is a squared one: the paper's.)
        let (rates, rate_spectra, squared, gains) = match model.squared_gains {
            Some(gains) => {
                let rates: [Vec<f64>; 2] = [0, 1].map(|r| {
                    let at = |&(first, w): &(usize, [f64; 4])| (0..4).map(|j| w[j] * log_rates[first + j][r]).sum();
                    grid.uniform_from_log.iter().map(|stencil| stencil.as_ref().map_or(0.0, at)).collect()
                });
                let rate_spectra = two_sided_spectra([&rates[0], &rates[1]]);
                let squared_c = squared_channel_psds(&rate_spectra, rates[0].len(), SQUARED_GRID_STEP_HZ, gains);
                let squared = (0..grid.uniform_hz.len()).map(|k| [squared_c[0][k], squared_c[1][k]]).collect();
                (rates, rate_spectra, squared, gains)
            }
            None => (Default::default(), Default::default(), Vec::new(), [0.0; 2]),
        };
        let mut below = Vec::with_capacity(grid.below_hz.len());
        model.track_responses(&model.shapes[..model.first_wheel], &grid.below_hz, v, |k, dofs| {
            let x = inputs.matrix(SpatialPoint::Below(k));
            let omega = two_pi * grid.below_hz[k];
            let w4 = omega.powi(4) / v;
            below.push(std::array::from_fn(|c| {
                w4 * quadratic_form(&channel_row(&model.channels[c], dofs, omega), &x, nt)
            }));
        });
        SpeedResponse {
            grid,
            log_grid,
            holding,
            seat_travel,
            squared,
            organ_bins,
            below,
            rates,
            rate_spectra,
            rate_gains: gains,
            linear_axes: model.linear_axes,
        }
    }

    /// The linear channel of a simulated axis; None for a squared axis (the paper's x, y).
    pub(crate) fn linear_channel(&self, axis: IsoAxis) -> Option<usize> {
        let channel = simulated_index(axis);
        self.linear_axes[channel].then_some(channel)
    }

    /// For each sum of `sums`, the part of ∫ |W|²·Σ c·S over the road below the band and in it
    /// that falls in each band of `bands` (spatial frequency, cycles/m, ascending and
    /// adjoining): each grid's Simpson panels are cut at the band edges
    /// ([`LogSimpson`]), so the parts add up to the whole and, inside the generated
    /// band, to [`Self::variance`]. Terms are (channel, weighting, c).
    pub(crate) fn band_powers(
        &self,
        sums: &[&[(usize, Option<Weighting>, f64)]],
        bands: &[(f64, f64)],
    ) -> Vec<Vec<f64>> {
        let v = self.grid.speed_m_s;
        let mut powers = vec![vec![0.0; bands.len()]; sums.len()];
        for below in [true, false] {
            let grid_hz = if below { &self.grid.below_hz } else { &self.grid.log_hz };
            let psd = |k: usize| if below { &self.below[k] } else { &self.log_grid[k].psd };
            let weight = |w: Option<Weighting>, k: usize| {
                w.map_or(1.0, |w| if below { self.grid.below_weight(w)[k] } else { self.grid.log_weight(w)[k] })
            };
            for (b, &(lo, hi)) in bands.iter().enumerate() {
                let rule = LogSimpson::new(grid_hz, lo * v, hi * v);
                for (p, terms) in powers.iter_mut().zip(sums) {
                    p[b] += rule.integrate(|k| terms.iter().map(|&(ch, w, c)| c * weight(w, k) * psd(k)[ch]).sum());
                }
            }
        }
        powers
    }

    /// The part of [`Self::squared_variance`] of each (channel, weighting) of `requests` that
    /// each band of `bands` carries: of the pairs of rate components whose products make the
    /// squared channel, each road band takes half of those it is part of, which gives band b
    /// the share 4g²∫_{f′ in b} P(f′)·Q(f′)df′ with Q(f′) = ∫₀^∞ |W(f)|² P(f − f′) df (P the
    /// two-sided rate PSD, even, so Q = |W|² ⊛ P: one FFT convolution). Inside the generated
    /// band only: the rates are not computed below it.
    pub(crate) fn squared_band_powers(&self, requests: &[(usize, Weighting)], bands: &[(f64, f64)]) -> Vec<Vec<f64>> {
        let n = self.grid.uniform_hz.len();
        let len = convolution_len(n);
        let ifft = fft_pair(len).1;
        // Two-sided P at index m + (n − 1), |W|² at index k: the convolution's index j + n − 1
        // is Q at f′ = j·Δf.
        let rate_spectra = &self.rate_spectra;
        let df = SQUARED_GRID_STEP_HZ;
        let v = self.grid.speed_m_s;
        // The band of each rate frequency m·Δf (None at 0 and below the first band).
        let mut band = 0;
        let band_of: Vec<Option<usize>> = (0..n)
            .map(|m| {
                let n_cpm = m as f64 * df / v;
                while band + 1 < bands.len() && bands[band].1 < n_cpm {
                    band += 1;
                }
                (m > 0 && n_cpm >= bands[0].0).then_some(band)
            })
            .collect();
        // Q is read at ±m·Δf: both carry the rate frequency m·Δf and its band.
        let scale = 4.0 * 0.5 * df * df / len as f64;
        // Axes that share a channel and weighting (seat and backrest y) share their parts.
        let mut unique: Vec<(usize, Weighting)> = Vec::with_capacity(requests.len());
        for r in requests {
            if !unique.contains(r) {
                unique.push(*r);
            }
        }
        // Two requests per inverse transform: each Q is real, so Q_a + iQ_b comes back whole.
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(unique.len());
        for pair in unique.chunks(2) {
            let mut q = vec![C64::new(0.0, 0.0); len];
            for (i, &(which, weighting)) in pair.iter().enumerate() {
                let unit = if i == 0 { C64::new(1.0, 0.0) } else { C64::new(0.0, 1.0) };
                let w = self.grid.weight_spectrum(weighting);
                for ((x, w), p) in q.iter_mut().zip(w).zip(&rate_spectra[which]) {
                    *x += unit * w * p;
                }
            }
            transform(&*ifft, &mut q);
            let (first, second) = (pair[0].0, pair.get(1).map_or(pair[0].0, |r| r.0));
            let mut powers = [vec![0.0; bands.len()], vec![0.0; bands.len()]];
            for (m, band) in band_of.iter().enumerate() {
                let Some(b) = *band else { continue };
                let both = q[n - 1 + m] + q[n - 1 - m];
                powers[0][b] += self.rates[first][m] * both.re;
                powers[1][b] += self.rates[second][m] * both.im;
            }
            for (powers, which) in powers.into_iter().zip([first, second]).take(pair.len()) {
                let g = self.rate_gains[which];
                out.push(powers.into_iter().map(|p| p * g * g * scale).collect());
            }
        }
        requests
            .iter()
            .map(|r| out[unique.iter().position(|u| u == r).expect("every request is unique once")].clone())
            .collect()
    }

    fn log_weight(&self, weighting: Option<Weighting>) -> Option<&[f64]> {
        weighting.map(|w| self.grid.log_weight(w))
    }

    /// ∫ |W(f)|^2 S_c(f) df over the log grid; `weighting` None = unweighted.
    pub(crate) fn variance(&self, channel: usize, weighting: Option<Weighting>) -> f64 {
        let w = self.log_weight(weighting);
        self.grid.log_rule.integrate(|k| self.log_grid[k].psd[channel] * w.map_or(1.0, |w| w[k]))
    }

    /// Variance of the mean square over a ride of `duration_s` of Σ c·y² for linear channels
    /// y given as (channel, weighting, c), optionally band-limited to [lo, hi] Hz: for jointly
    /// Gaussian stationary y_a, Cov(ms_a, ms_b) = (1/T) ∫₀^∞ |S_ab(f)|² df (S one-sided), once T
    /// is long against their correlation times. Scale by (G_d(n0)/G_ref)² for a class.
    pub(crate) fn mean_square_variance(
        &self,
        terms: &[(usize, Option<Weighting>, f64)],
        duration_s: f64,
        band_hz: Option<(f64, f64)>,
    ) -> f64 {
        let weights: Vec<Option<&[f64]>> = terms.iter().map(|t| self.log_weight(t.1)).collect();
        let weight = |i: usize, k: usize| weights[i].map_or(1.0, |w| w[k]);
        let value = |k: usize| {
            let p = &self.log_grid[k];
            let mut sum = 0.0;
            for (i, &(a, _, ca)) in terms.iter().enumerate() {
                for (j, &(b, _, cb)) in terms.iter().enumerate() {
                    sum += ca * cb * weight(i, k) * weight(j, k) * p.cross_sq(a, b);
                }
            }
            sum
        };
        match band_hz {
            Some((lo, hi)) => LogSimpson::new(&self.grid.log_hz, lo, hi).integrate(value) / duration_s,
            None => self.grid.log_rule.integrate(value) / duration_s,
        }
    }

    /// The variance of road-holding output `which` ([`N_HOLDING`]; N² or m²) over the log grid.
    pub(crate) fn holding_variance(&self, which: usize) -> f64 {
        self.grid.log_rule.integrate(|k| self.holding[k][which])
    }

    /// The variance of a suspension seat's travel (m²) over the log grid; 0 on a rigid seat.
    pub(crate) fn seat_travel_variance(&self) -> f64 {
        match self.seat_travel.is_empty() {
            true => 0.0,
            false => self.grid.log_rule.integrate(|k| self.seat_travel[k]),
        }
    }

    /// The variance of the mean square of road-holding output `which` over a ride of
    /// `duration_s`, (1/T)∫S² df (see [`Self::mean_square_variance`]).
    pub(crate) fn holding_mean_square_variance(&self, which: usize, duration_s: f64) -> f64 {
        self.grid.log_rule.integrate(|k| self.holding[k][which].powi(2)) / duration_s
    }

    /// [`Self::mean_square_variance`] of one squared channel as if it were Gaussian with its
    /// PSD (it is not: see the caller's factor). Scale by (G_d(n0)/G_ref)⁴.
    pub(crate) fn squared_mean_square_variance(&self, which: usize, weighting: Weighting, duration_s: f64) -> f64 {
        let w = self.grid.uniform_weight(weighting);
        let points = self.grid.uniform_hz.iter().zip(&self.squared).zip(w);
        trapezoid(points.map(|((&f, s), w)| (f, (s[which] * w).powi(2)))) / duration_s
    }

    /// ∫ |W(f)|^2 S(f) df of the squared channel `which` (0: x = α̇²g, 1: y = β̇²h).
    pub(crate) fn squared_variance(&self, which: usize, weighting: Weighting) -> f64 {
        let w = self.grid.uniform_weight(weighting);
        let points = self.grid.uniform_hz.iter().zip(&self.squared).zip(w);
        trapezoid(points.map(|((&f, s), w)| (f, s[which] * w)))
    }
}

/// Length of the circular convolutions over a uniform grid of n points: long enough that the
/// two-sided spectra (2n − 1 points) do not wrap onto the part that is read.
fn convolution_len(n: usize) -> usize {
    // Every index read must not wrap: P⊛P is read at 2(n−1)..3(n−1) of its 4n − 3, and
    // |W|²⊛P at 0..2(n−1) of its 3n − 2, so 3n − 2 points suffice; the least length with
    // radices 2, 3 and 5 only keeps the transform fast.
    let smooth = |mut l: usize| {
        for p in [2, 3, 5] {
            while l % p == 0 {
                l /= p;
            }
        }
        l == 1
    };
    (3 * n - 2..).find(|&l| smooth(l)).expect("a 5-smooth number follows every n")
}

/// Forward and inverse FFT plans of length `len`, from one planner per thread (it keeps the
/// plans of the few lengths a sweep uses).
fn fft_pair(len: usize) -> (Arc<dyn rustfft::Fft<f64>>, Arc<dyn rustfft::Fft<f64>>) {
    thread_local!(static PLANNER: std::cell::RefCell<FftPlanner<f64>> = std::cell::RefCell::new(FftPlanner::new()));
    PLANNER.with_borrow_mut(|p| (p.plan_fft_forward(len), p.plan_fft_inverse(len)))
}

/// `fft` applied to `data` in place with this thread's scratch (`process` would allocate and
/// zero a fresh one every call).
fn transform(fft: &dyn rustfft::Fft<f64>, data: &mut [C64]) {
    thread_local!(static SCRATCH: std::cell::RefCell<Vec<C64>> = const { std::cell::RefCell::new(Vec::new()) });
    SCRATCH.with_borrow_mut(|scratch| {
        scratch.resize(fft.get_inplace_scratch_len(), C64::new(0.0, 0.0));
        fft.process_with_scratch(data, scratch);
    })
}

/// Base-ten third-octave bands of road spatial frequency (edges 10^((m ± ½)/10) cycles/m)
/// from [`BELOW_BAND_FACTOR`] below `band` to its upper edge, cut at its lower edge so that
/// each lies wholly inside the generated band or below it.
pub(crate) fn sensitivity_bands(band: SpatialBand) -> Vec<(f64, f64)> {
    let lo = band.lo_cpm / BELOW_BAND_FACTOR;
    let mut edges = vec![lo, band.lo_cpm, band.hi_cpm];
    let first = (10.0 * lo.log10() - 0.5).ceil() as i32;
    let last = (10.0 * band.hi_cpm.log10() - 0.5).floor() as i32;
    edges.extend((first..=last).map(|m| 10f64.powf((m as f64 + 0.5) / 10.0)).filter(|&e| e > lo && e < band.hi_cpm));
    edges.sort_by(f64::total_cmp);
    edges.dedup_by(|a, b| (*a / *b - 1.0).abs() < 1e-9);
    edges.windows(2).map(|w| (w[0], w[1])).collect()
}

/// One-sided PSDs of g·u² for two zero-mean Gaussian u with one-sided PSDs on the uniform grid
/// k·Δf of n points, given as their [`two_sided_spectra`]: 4g²(P⊛P)(f), P the two-sided PSD
/// (the mean drops out).
///
/// Why one transform for two: both P are real and even, so one complex FFT of P₀ + iP₁
/// carries both spectra (split by conjugate symmetry), and one inverse of F₀² + iF₁² gives
/// both real convolutions.
pub(crate) fn squared_channel_psds(spectra: &[Vec<C64>; 2], n: usize, df: f64, gain: [f64; 2]) -> [Vec<f64>; 2] {
    let [a, b] = spectra;
    let len = a.len();
    let mut p: Vec<C64> = a.iter().zip(b).map(|(a, b)| a * a + b * b * C64::new(0.0, 1.0)).collect();
    transform(&*fft_pair(len).1, &mut p);
    // Full convolution index of frequency k·Δf is 2(n−1) + k.
    let scale = |g: f64| 4.0 * g * g / len as f64 * df;
    let [s0, s1] = [scale(gain[0]), scale(gain[1])];
    let (c0, c1) = (0..n).map(|k| (s0 * p[2 * (n - 1) + k].re, s1 * p[2 * (n - 1) + k].im)).unzip();
    [c0, c1]
}

/// FFTs of the two-sided P = s/2 of two one-sided PSDs on a uniform grid of n points, P on
/// −(n−1)..(n−1) placed at index m + (n − 1) of a [`convolution_len`] array (so convolution
/// index shifts are plain): one transform of P₀ + iP₁, split by the conjugate symmetry of the
/// transforms of real sequences.
pub(crate) fn two_sided_spectra(s_u: [&[f64]; 2]) -> [Vec<C64>; 2] {
    let n = s_u[0].len();
    assert_eq!(n, s_u[1].len(), "two channels on one grid");
    let len = convolution_len(n);
    let mut p = vec![C64::new(0.0, 0.0); len];
    for k in 0..n {
        let v = C64::new(0.5 * s_u[0][k], 0.5 * s_u[1][k]);
        p[n - 1 + k] = v;
        p[n - 1 - k] = v;
    }
    transform(&*fft_pair(len).0, &mut p);
    let mirror = |k: usize| p[(len - k) % len].conj();
    [
        (0..len).map(|k| (p[k] + mirror(k)) * 0.5).collect(),
        (0..len).map(|k| (p[k] - mirror(k)) * C64::new(0.0, -0.5)).collect(),
    ]
}
