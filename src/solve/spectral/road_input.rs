//! The spectral path's inputs: the road's coherence across the tracks and each wheel's input
//! spectrum on the frequency grids.

use std::sync::Arc;

use crate::dsp::quadrature::log_spaced;
use crate::model::N_WHEEL;
use crate::road::spectrum::{displacement_psd, lateral_coherence};
use crate::road::surface::{along_track_average, SurfaceLayout};
use crate::road::{Contact, SpatialBand, REFERENCE_GD_N0_M3};

/// Points of the log-spaced frequency grid for the linear channels (odd: Simpson panels,
/// [`LogSimpson`](crate::dsp::quadrature::LogSimpson); a step of 0.69 % in f).
pub(crate) const LOG_GRID_POINTS: usize = 1001;
/// Uniform grid of the squared angular-rate channels: spacing and extent (Hz). Pitch and
/// roll rates carry nothing above the wheel-hop modes (~13 Hz) that matters here.
pub(crate) const SQUARED_GRID_STEP_HZ: f64 = 0.005;
pub(crate) const SQUARED_GRID_MAX_HZ: f64 = 60.0;

/// How far below the band's lower edge the sensitivity looks for the energy a sweep leaves
/// out: 5 octaves. Below the sprung-mass modes the weighted accelerations fall as f² (the car
/// follows the road: ω⁴ against the n⁻² of the road) and Wf cuts off below 0.08 Hz.
pub(crate) const BELOW_BAND_FACTOR: f64 = 32.0;
/// Points of the log grid below the band (odd, 67 per decade: the integrand is smooth there).
pub(crate) const BELOW_GRID_POINTS: usize = 101;

/// The log grid below `band` (cycles/m), from lo/[`BELOW_BAND_FACTOR`] to lo.
pub(super) fn below_band_grid_cpm(band: SpatialBand) -> Vec<f64> {
    log_spaced(band.lo_cpm / BELOW_BAND_FACTOR, band.lo_cpm, BELOW_GRID_POINTS)
}

/// Per track pair, the lateral offsets of the line pairs that average into Γ, with weights.
pub(super) type LineOffsets = Vec<(f64, f64)>;

/// The across-track part of the wheel inputs, which a patch length does not change: per track
/// pair the lateral offsets of the line pairs and Γ tabulated on the log grids.
#[derive(Debug)]
pub(crate) struct TrackCoherence {
    contact: Contact,
    band: SpatialBand,
    waviness: f64,
    /// `[t][t′]`: offsets and weights of the line pairs of tracks t and t′.
    offsets: Vec<Vec<LineOffsets>>,
    /// `[t][t′][k]`: Γ_tt′ on the band's log grid and on the grid below it.
    inside: Vec<Vec<Vec<f64>>>,
    below: Vec<Vec<Vec<f64>>>,
}

impl TrackCoherence {
    pub(crate) fn new(layout: &SurfaceLayout, contact: Contact, band: SpatialBand, waviness: f64) -> Self {
        let nt = layout.tracks.len();
        let y = &layout.lines_y_m;
        let offsets: Vec<Vec<LineOffsets>> = (0..nt)
            .map(|t| {
                (0..nt)
                    .map(|u| {
                        let (a, b) = (&layout.tracks[t], &layout.tracks[u]);
                        match contact {
                            Contact::Point => vec![((y[a.centre_line] - y[b.centre_line]).abs(), 1.0)],
                            Contact::Footprint => {
                                let weight = 1.0 / (a.lines.len() * b.lines.len()) as f64;
                                let mut d: Vec<f64> = a
                                    .lines
                                    .iter()
                                    .flat_map(|&i| b.lines.iter().map(move |&j| (y[i] - y[j]).abs()))
                                    .collect();
                                d.sort_by(f64::total_cmp);
                                // Equal offsets share one coherence evaluation.
                                let mut merged: LineOffsets = Vec::new();
                                for x in d {
                                    match merged.last_mut() {
                                        Some((last, w)) if (x - *last).abs() < 1e-12 => *w += weight,
                                        _ => merged.push((x, weight)),
                                    }
                                }
                                merged
                            }
                        }
                    })
                    .collect()
            })
            .collect();
        let mut coherence = TrackCoherence { contact, band, waviness, offsets, inside: Vec::new(), below: Vec::new() };
        let table = |c: &TrackCoherence, grid: &[f64]| -> Vec<Vec<Vec<f64>>> {
            (0..nt).map(|t| (0..nt).map(|u| grid.iter().map(|&n| c.at(t, u, n)).collect()).collect()).collect()
        };
        coherence.inside = table(&coherence, &log_spaced(band.lo_cpm, band.hi_cpm, LOG_GRID_POINTS));
        coherence.below = table(&coherence, &below_band_grid_cpm(band));
        coherence
    }

    /// Γ_tt′(n): the line coherence averaged over the footprints (computed, not tabulated).
    fn at(&self, t: usize, u: usize, n_cpm: f64) -> f64 {
        self.offsets[t][u].iter().map(|&(rho, w)| w * lateral_coherence(n_cpm, rho, self.waviness)).sum()
    }
}

/// The wheel-track inputs of a road under one vehicle layout at unit roughness G_ref, with
/// their cross-spectra tabulated on the log grid of spatial frequency.
#[derive(Debug, Clone)]
pub(crate) struct WheelInputSpectrum {
    pub(crate) layout: SurfaceLayout,
    pub(crate) contact: Contact,
    pub(crate) band: SpatialBand,
    /// ISO 8608 waviness w.
    pub(crate) waviness: f64,
    /// The log grid n_k (cycles/m), from the band's lower to its upper edge.
    pub(crate) n_cpm: Vec<f64>,
    coherence: Arc<TrackCoherence>,
    /// `[t][t′][k]`: X_tt′(n_k) (m³).
    spatial: Vec<Vec<Vec<f64>>>,
    /// The log grid below the band, from lo/[`BELOW_BAND_FACTOR`] to lo (cycles/m): where
    /// the ISO 8608 line goes on but no road is generated.
    pub(crate) below_n_cpm: Vec<f64>,
    /// `[t][t′][k]`: X_tt′ on the grid below the band.
    below_spatial: Vec<Vec<Vec<f64>>>,
}

impl WheelInputSpectrum {
    #[cfg(test)]
    pub(crate) fn new(
        params: &crate::model::Params,
        lines_per_footprint: usize,
        contact: Contact,
        band: SpatialBand,
        waviness: f64,
    ) -> Self {
        let layout = SurfaceLayout::new(params, lines_per_footprint);
        let coherence = Arc::new(TrackCoherence::new(&layout, contact, band, waviness));
        Self::with_coherence(layout, coherence)
    }

    /// The inputs of `layout` from the coherence of its lines across the road (with the
    /// contact, band and waviness it was built for), shared by every patch length.
    pub(crate) fn with_coherence(layout: SurfaceLayout, coherence: Arc<TrackCoherence>) -> Self {
        let nt = layout.tracks.len();
        let band = coherence.band;
        let mut input = WheelInputSpectrum {
            layout,
            contact: coherence.contact,
            band,
            waviness: coherence.waviness,
            n_cpm: log_spaced(band.lo_cpm, band.hi_cpm, LOG_GRID_POINTS),
            coherence,
            spatial: Vec::new(),
            below_n_cpm: below_band_grid_cpm(band),
            below_spatial: Vec::new(),
        };
        let spatial = |grid: &[f64], gamma: &[Vec<Vec<f64>>]| -> Vec<Vec<Vec<f64>>> {
            let scale: Vec<f64> = grid.iter().map(|&n| input.scale(n)).collect();
            (0..nt)
                .map(|t| (0..nt).map(|u| scale.iter().zip(&gamma[t][u]).map(|(s, g)| s * g).collect()).collect())
                .collect()
        };
        let inside = spatial(&input.n_cpm, &input.coherence.inside);
        let below = spatial(&input.below_n_cpm, &input.coherence.below);
        (input.spatial, input.below_spatial) = (inside, below);
        input
    }

    pub(crate) fn n_tracks(&self) -> usize {
        self.layout.tracks.len()
    }

    /// G_d(n)·A(n)², the factor of every track pair.
    fn scale(&self, n_cpm: f64) -> f64 {
        let along = match self.contact {
            Contact::Point => 1.0,
            Contact::Footprint => along_track_average(n_cpm, self.layout.patch_length_m).powi(2),
        };
        displacement_psd(REFERENCE_GD_N0_M3, n_cpm, self.waviness) * along
    }

    /// The spatial cross-spectral matrix of the tracks at grid point k (tabulated) or, off the
    /// grid, at n (computed).
    pub(super) fn matrix(&self, at: SpatialPoint) -> [[f64; N_WHEEL]; N_WHEEL] {
        let nt = self.n_tracks();
        let mut x = [[0.0; N_WHEEL]; N_WHEEL];
        let n_cpm = match at {
            SpatialPoint::Grid(k) | SpatialPoint::Below(k) => {
                let table = if matches!(at, SpatialPoint::Grid(_)) { &self.spatial } else { &self.below_spatial };
                for (t, row) in x.iter_mut().enumerate().take(nt) {
                    for (u, v) in row.iter_mut().enumerate().take(nt) {
                        *v = table[t][u][k];
                    }
                }
                return x;
            }
            SpatialPoint::Exact(n) => n,
        };
        if !self.band.contains(n_cpm) {
            return x;
        }
        let scale = self.scale(n_cpm);
        // Γ is symmetric in the two tracks: each pair once.
        let pairs = (0..nt).flat_map(|t| (t..nt).map(move |u| (t, u)));
        for (t, u) in pairs {
            x[t][u] = scale * self.coherence.at(t, u, n_cpm);
            x[u][t] = x[t][u];
        }
        x
    }
}

/// Where a spatial cross-spectrum is wanted.
#[derive(Debug, Clone, Copy)]
pub(super) enum SpatialPoint {
    Grid(usize),
    /// Point k of the grid below the band.
    Below(usize),
    Exact(f64),
}
