//! One road as `ridesweep road` records it: every generated line and each wheel's input from
//! x = −lead (so that, read as a measured profile, it is the road a ride of this class and
//! seed drives from x = 0), with each wheel track's fitted G_d(n0) and IRI.

use super::iri::{expected_iri_m_km, iri_m_per_km};
use super::measured::lead_samples;
use super::spectrum::validate_waviness;
use super::stream::generate;
use super::surface::{RoadGrid, RoadOutput, SurfaceLayout};
use super::{fit_gd_n0, Contact, RoughnessClass, SpatialBand, REFERENCE_GD_N0_M3};
use crate::error::ensure;
use crate::error::{Error, Result};
use crate::model::{Params, WHEELS};

/// Most samples one record may hold (a typo guard: 2·10⁸ samples is 1.6 GB per line).
pub(crate) const MAX_RECORD_SAMPLES: f64 = 2e8;

/// What road to record.
pub(crate) struct RoadSpec {
    pub(crate) class: RoughnessClass,
    pub(crate) seed: u64,
    pub(crate) length_m: f64,
    pub(crate) dx_m: f64,
    pub(crate) band: SpatialBand,
    pub(crate) waviness: f64,
    /// The wheel inputs' contact (the lines are those of the footprint road either way).
    pub(crate) contact: Contact,
    pub(crate) lines_per_footprint: usize,
}

/// One generated line, at its lateral position.
pub(crate) struct LineRecord {
    pub(crate) y_m: f64,
    pub(crate) samples_m: Vec<f64>,
}

/// One wheel's input, with what its track's centre line measures.
pub(crate) struct WheelRecord {
    pub(crate) wheel: &'static str,
    pub(crate) track_y_m: f64,
    pub(crate) gd_n0_m3: f64,
    pub(crate) iri_m_km: f64,
    pub(crate) samples_m: Vec<f64>,
}

/// A recorded road: positions, lines and wheel inputs, at the class's roughness.
pub(crate) struct RoadRecord {
    pub(crate) x_m: Vec<f64>,
    pub(crate) lines: Vec<LineRecord>,
    pub(crate) wheels: Vec<WheelRecord>,
    /// The IRI a Gaussian road of this class, waviness and band has on average (m/km).
    pub(crate) expected_iri_m_km: f64,
}

impl RoadSpec {
    /// Refuse what cannot be generated; `key` names an input in the messages (`--dx-m`).
    pub(crate) fn check(&self, key: impl Fn(&str) -> String) -> Result<()> {
        ensure!(
            self.length_m.is_finite() && self.length_m > 0.0,
            "{} = {}: expected a positive length",
            key("length_m"),
            self.length_m
        );
        self.band.validate(&key("band_cpm"))?;
        validate_waviness(self.waviness, &key("waviness"))?;
        self.band.validate_spacing(self.dx_m, &key("dx_m"))?;
        if self.length_m / self.dx_m > MAX_RECORD_SAMPLES {
            return Err(Error::input(format!(
                "{} = {}: more than {MAX_RECORD_SAMPLES:e} samples at dx {}",
                key("length_m"),
                self.length_m,
                self.dx_m
            )));
        }
        if self.lines_per_footprint % 2 == 0 {
            return Err(Error::input(format!("{}: expected an odd number", key("lines_per_footprint"))));
        }
        Ok(())
    }

    /// The road of this class and seed with the vehicle of `params`.
    pub(crate) fn record(&self, params: &Params) -> RoadRecord {
        let layout = SurfaceLayout::new(params, self.lines_per_footprint);
        let lead = lead_samples(self.dx_m);
        let grid = RoadGrid::covering(self.length_m + lead as f64 * self.dx_m, self.dx_m, self.band, self.waviness);
        // The footprint tracks lead, as in a ride's road (each output's realisation depends on
        // the outputs before it only), so the lines are those whose footprint averages a ride of
        // this seed reads, whichever contact is written; a point contact's tracks are centre lines.
        let tracks = |contact: Contact| (0..layout.tracks.len()).map(move |track| RoadOutput::Track { track, contact });
        let mut outputs: Vec<RoadOutput> = tracks(Contact::Footprint).collect();
        outputs.extend((0..layout.lines_y_m.len()).map(RoadOutput::Line));
        let wheel_outputs = match self.contact {
            Contact::Footprint => 0,
            Contact::Point => {
                outputs.extend(tracks(Contact::Point));
                layout.tracks.len() + layout.lines_y_m.len()
            }
        };
        let line_outputs = layout.tracks.len();
        let generated = generate(&layout, &grid, self.seed, &outputs, -(lead as i64));
        let scale = (self.class.gd_n0_m3() / REFERENCE_GD_N0_M3).sqrt();
        let n = (lead + (self.length_m / self.dx_m).floor() as usize + 1).min(grid.n_samples);
        let scaled = |k: usize| -> Vec<f64> { generated[k][..n].iter().map(|x| x * scale).collect() };
        let lines = layout
            .lines_y_m
            .iter()
            .enumerate()
            .map(|(i, &y_m)| LineRecord { y_m, samples_m: scaled(line_outputs + i) })
            .collect();
        let wheels = WHEELS
            .iter()
            .enumerate()
            .map(|(w, wheel)| {
                let track = layout.wheel_track[w];
                let centre = scaled(line_outputs + layout.tracks[track].centre_line);
                WheelRecord {
                    wheel,
                    track_y_m: layout.tracks[track].y_m,
                    gd_n0_m3: fit_gd_n0(&centre, self.dx_m, self.band, self.waviness),
                    iri_m_km: iri_m_per_km(&centre, self.dx_m),
                    samples_m: scaled(wheel_outputs + track),
                }
            })
            .collect();
        RoadRecord {
            x_m: (0..n).map(|i| (i as f64 - lead as f64) * self.dx_m).collect(),
            lines,
            wheels,
            expected_iri_m_km: expected_iri_m_km(self.class.gd_n0_m3(), self.waviness, self.band),
        }
    }
}
