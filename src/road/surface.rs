//! A random road surface: where the parallel profiles of one isotropic Gaussian field lie,
//! which wheel runs on which, and the outputs a road is asked for (lines, or the input a
//! wheel receives: the centre line for point contact, the footprint average otherwise). The
//! profiles themselves are streamed by `road::stream`.

use serde::{Deserialize, Serialize};

use super::spectrum::SpatialBand;
use crate::model::{Params, N_WHEEL};

/// How a tyre reads the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Contact {
    /// The 3D footprint: the road averaged over the 2m × 2n contact patch (paper Eq. 19–20).
    Footprint,
    /// The road under the wheel centre line (the paper's verification case).
    Point,
}

impl Contact {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Contact::Footprint => "footprint",
            Contact::Point => "point",
        }
    }
}

/// One wheel track: the lines across its footprint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct Track {
    /// Lateral position of the track centre (m), positive to the right.
    pub(crate) y_m: f64,
    /// Indices of the lines across the footprint.
    pub(crate) lines: Vec<usize>,
    /// The line under the wheel centre.
    pub(crate) centre_line: usize,
}

/// Where the lines lie and which wheel runs on which track.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct SurfaceLayout {
    /// Lateral position of every generated line (m), ascending.
    pub(crate) lines_y_m: Vec<f64>,
    /// Distinct wheel tracks; the rear wheels share the front tracks when c = d.
    pub(crate) tracks: Vec<Track>,
    /// The track of each wheel, in [`crate::model::WHEELS`] order.
    pub(crate) wheel_track: [usize; N_WHEEL],
    /// Contact patch length 2m (m).
    pub(crate) patch_length_m: f64,
}

impl SurfaceLayout {
    /// The same lines across the road and wheel tracks (a patch length aside).
    pub(crate) fn same_lines(&self, other: &SurfaceLayout) -> bool {
        self.lines_y_m == other.lines_y_m && self.tracks == other.tracks && self.wheel_track == other.wheel_track
    }

    /// `lines_per_footprint` lines (odd, so one runs under the centre) at the centres of equal
    /// strips across the patch width (midpoint rule for the across-track average).
    pub(crate) fn new(params: &Params, lines_per_footprint: usize) -> Self {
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
    /// Number of samples.
    pub(crate) n_samples: usize,
    pub(crate) band: SpatialBand,
    /// ISO 8608 waviness w of the displacement PSD.
    pub(crate) waviness: f64,
}

impl RoadGrid {
    /// Samples covering `length_m`, with the look-ahead sample of the interpolation.
    pub(crate) fn covering(length_m: f64, dx_m: f64, band: SpatialBand, waviness: f64) -> Self {
        RoadGrid { dx_m, n_samples: ((length_m / dx_m).ceil() as usize + 2).max(4), band, waviness }
    }
}

/// What to compute from the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) enum RoadOutput {
    /// One generated line.
    Line(usize),
    /// The input a wheel on this track receives.
    Track { track: usize, contact: Contact },
}

/// Transfer function of the average over a patch of length L along the track: sinc(nL).
pub(crate) fn along_track_average(n_cpm: f64, patch_length_m: f64) -> f64 {
    let x = std::f64::consts::PI * n_cpm * patch_length_m;
    if x.abs() < 1e-12 {
        1.0
    } else {
        x.sin() / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> SurfaceLayout {
        SurfaceLayout::new(&Params::default(), 5)
    }

    #[test]
    fn layout_shares_tracks_when_tracks_are_equal() {
        let l = layout();
        assert_eq!(l.lines_y_m.len(), 10);
        assert_eq!(l.tracks.len(), 2);
        assert_eq!(l.wheel_track, [0, 1, 0, 1]);
        assert!((l.lines_y_m[l.tracks[0].centre_line] - 0.621).abs() < 1e-12);
    }
}
