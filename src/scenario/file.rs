//! The scenario file (TOML): what to sweep, how to solve, what to write.
//!
//! ```toml
//! [sweep]
//! classes = ["A", "B", "C"]
//! speeds_kmh = [40, 80, 120]        # or { from = 40, to = 180, step = 10 }
//! profiles = ["profiles/urban.toml"] # speed profiles beside (or instead of) constant speeds
//! durations_s = [1200]              # riding times; and/or distances_m = [40000]
//! seeds = [1, 2]
//! [road]
//! # profile = "road.parquet"      # a measured road instead of classes and seeds
//! # flat = true                   # or a flat road (no classes, no seeds) with events
//! # events = [{ kind = "bump", height_m = 0.075, length_m = 3.7, every_m = 250 }]
//! [solver]
//! dt_s = 0.001
//! contact = "footprint"             # or "point"
//! tyre_contact = "unilateral"       # or "linear" (the time paths; spectral is linear)
//! bump_stops = true                 # stops at the travel limits (the time paths)
//! [output]
//! checkpoint_s = 60
//! ```
//! A file may hold several sweeps as `[[sweep]]` tables; their scenarios are concatenated.
//! A sweep's own `events` list replaces `[road] events` for its scenarios (`events = []`: none).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::factor::Factor;
use super::levels::refuse_repeats;
pub(crate) use super::levels::{Levels, MAX_SCENARIOS};
use super::profile::{SpeedProfile, MAX_SPEED_KMH};
use super::speed_key::{SpeedKey, SPEED_RESOLUTION_KMH};
use crate::error::ensure;
use crate::error::{Error, Result};
use crate::metrics::axes::{AxisDefinition, AxisReading};
use crate::metrics::sickness::MsdvTotal;
use crate::metrics::spine::WorkingLife;
use crate::metrics::weighting::Weighting;
use crate::model::seat::SeatKind;
use crate::model::{Nonlinearity, TyreContact};
use crate::road::events::{RoadEventSpec, RoadEvents};
use crate::road::spectrum::{validate_waviness, DEFAULT_WAVINESS};
use crate::road::{Contact, RoadBand, RoughnessClass, SpatialBand};

/// Largest `samples` of a `sobol` design: the length of the scrambled sequence.
pub(crate) const MAX_SOBOL_SAMPLES: usize = 1 << 16;
/// Most factors of a `sobol` design: A and B take two dimensions of the sequence's 256 each.
pub(crate) const MAX_SOBOL_FACTORS: usize = 128;

/// How design factors are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Design {
    /// Full factorial: every combination of the factor levels.
    #[default]
    Full,
    /// Latin hypercube: `samples` points, each factor stratified over its distribution.
    Lhs,
    /// Saltelli's scheme for Sobol' indices on a scrambled Sobol' sequence: matrices A, B and
    /// A_B^i (and B_A^i with `second_order`) of `samples` rows, a power of two.
    Sobol,
}

impl Design {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Design::Full => "full",
            Design::Lhs => "lhs",
            Design::Sobol => "sobol",
        }
    }
}

/// One product of lists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepSection {
    /// ISO 8608 classes (absent with a measured `[road] profile`).
    #[serde(default)]
    pub(crate) classes: Vec<String>,
    /// Constant speeds (km/h); with `profiles`, one dimension of speeds.
    #[serde(default)]
    pub(crate) speeds_kmh: Option<Levels>,
    /// Speed profiles (TOML or CSV files, relative to the scenario file).
    #[serde(default)]
    pub(crate) profiles: Vec<String>,
    #[serde(default)]
    pub(crate) durations_s: Option<Levels>,
    #[serde(default)]
    pub(crate) distances_m: Option<Levels>,
    /// Road realisations (absent with a measured `[road] profile`).
    #[serde(default)]
    pub(crate) seeds: Vec<u64>,
    #[serde(default)]
    pub(crate) design: Design,
    /// Sample count of an `lhs` or `sobol` design.
    #[serde(default)]
    pub(crate) samples: Option<usize>,
    /// Seed of an `lhs` design's permutations or a `sobol` design's scrambling.
    #[serde(default)]
    pub(crate) design_seed: Option<u64>,
    /// A `sobol` design's B_A^i matrices too, for the second-order indices.
    #[serde(default)]
    pub(crate) second_order: Option<bool>,
    /// The discrete road events of this sweep's roads, instead of `[road] events`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) events: Option<Vec<RoadEventSpec>>,
    /// This sweep's tyre contact and bump stops, instead of `[solver]`'s (a study beside the
    /// linear model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) tyre_contact: Option<TyreContact>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) bump_stops: Option<bool>,
    /// This sweep's seat, instead of the parameters' `[seat] kind` (a rigid seat beside a
    /// suspension seat); factors that set only `seat.suspension.*` keys do not apply to a
    /// rigid one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) seat: Option<SeatKind>,
}

impl SweepSection {
    /// The forces of this sweep's time paths: its own, else `solver`'s.
    pub(crate) fn nonlinearity(&self, solver: &SolverSection) -> Nonlinearity {
        Nonlinearity {
            tyre_contact: self.tyre_contact.unwrap_or(solver.tyre_contact),
            bump_stops: self.bump_stops.unwrap_or(solver.bump_stops),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SolverSection {
    /// Time step (s).
    #[serde(default = "default_dt")]
    pub(crate) dt_s: f64,
    #[serde(default = "default_contact")]
    pub(crate) contact: Contact,
    /// Simulated time before measurement starts (s): settles the start transient and filters.
    #[serde(default = "default_settle")]
    pub(crate) settle_s: f64,
    /// Where the ISO axes are read: "iso" (the seat pan, backrest and floor, as the standard
    /// places its transducers) or "paper" (the source's Eqs (22)–(28)).
    #[serde(default)]
    pub(crate) axes: AxisDefinition,
    /// ISO's horizontal axes include the gravity component a tilted seat-mounted
    /// accelerometer reads (g·α fore-aft, −g·β lateral).
    #[serde(default = "default_tilt_gravity")]
    pub(crate) tilt_gravity: bool,
    /// The time paths' tyres: "unilateral" (they leave the road) or "linear".
    #[serde(default)]
    pub(crate) tyre_contact: TyreContact,
    /// Bump stops at the travel limits in the time paths.
    #[serde(default = "default_bump_stops")]
    pub(crate) bump_stops: bool,
}

impl SolverSection {
    /// The axes the solver reads.
    pub(crate) fn axis_reading(&self) -> AxisReading {
        AxisReading { definition: self.axes, tilt_gravity: self.tilt_gravity }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RoadSection {
    /// Spatial band [lo, hi] of the generated roads (cycles/m), one for every ride (the
    /// paper's is [0.011, 10]); by default each ride's band follows its metrics
    /// ([`SpatialBand::following_metrics`] at its top speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) band_cpm: Option<[f64; 2]>,
    /// Road sample spacing (m).
    #[serde(default = "default_dx")]
    pub(crate) dx_m: f64,
    /// Lines across each tyre footprint (odd).
    #[serde(default = "default_lines")]
    pub(crate) lines_per_footprint: usize,
    /// ISO 8608 waviness w of the PSD G_d(n0)·(n/n0)^(−w); also a design factor,
    /// `"road.waviness"`.
    #[serde(default = "default_waviness")]
    pub(crate) waviness: f64,
    /// A measured road profile (Parquet or CSV, relative to the scenario file) driven instead
    /// of random roads: the sweeps then give no `classes` and no `seeds`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) profile: Option<String>,
    /// A flat road under the events: the sweeps then give no `classes` and no `seeds`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub(crate) flat: bool,
    /// Discrete events (bumps, potholes) on every sweep's roads, unless a sweep gives its own.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) events: Vec<RoadEventSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OutputSection {
    /// MSDV/MSI checkpoint interval along each ride (s); [`OutputSection::checkpoint_s`]
    /// gives the default. An explicit interval longer than a ride is refused; the default is not
    /// (such a ride records its end only).
    #[serde(default, rename = "checkpoint_s", skip_serializing_if = "Option::is_none")]
    pub(crate) explicit_checkpoint_s: Option<f64>,
    /// Organ PSD resolution, at most this (Hz).
    #[serde(default = "default_resolution")]
    pub(crate) psd_resolution_hz: f64,
    /// Parameter file, relative to the scenario file (also accepted at the top level).
    #[serde(default)]
    pub(crate) params: Option<String>,
    /// Organ table, relative to the scenario file.
    #[serde(default)]
    pub(crate) organs: Option<String>,
    /// Keep every segment's acceleration PSD (0 to the top organ band) in the `spectra` table.
    #[serde(default)]
    pub(crate) spectra: bool,
    /// Count the seat's fore-aft Wf channel (`msdv_x_m_s15`) in `msdv_m_s15` and `msi_pct`;
    /// off, the total is the paper's five channels.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub(crate) msdv_fore_aft: bool,
}

fn default_dt() -> f64 {
    0.001
}
fn default_contact() -> Contact {
    Contact::Footprint
}
fn default_settle() -> f64 {
    20.0
}
fn default_tilt_gravity() -> bool {
    true
}
fn default_bump_stops() -> bool {
    true
}
fn default_dx() -> f64 {
    0.01
}
fn default_lines() -> usize {
    5
}
fn default_waviness() -> f64 {
    DEFAULT_WAVINESS
}
fn default_resolution() -> f64 {
    0.05
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            dt_s: default_dt(),
            contact: default_contact(),
            settle_s: default_settle(),
            axes: AxisDefinition::default(),
            tilt_gravity: default_tilt_gravity(),
            tyre_contact: TyreContact::default(),
            bump_stops: default_bump_stops(),
        }
    }
}
impl Default for RoadSection {
    fn default() -> Self {
        RoadSection {
            band_cpm: None,
            dx_m: default_dx(),
            lines_per_footprint: default_lines(),
            waviness: default_waviness(),
            profile: None,
            flat: false,
            events: Vec::new(),
        }
    }
}
/// The checkpoint interval of a file that gives none (s).
pub(crate) const DEFAULT_CHECKPOINT_S: f64 = 60.0;

impl OutputSection {
    /// The checkpoint interval (s): the file's, or [`DEFAULT_CHECKPOINT_S`].
    pub(crate) fn checkpoint_s(&self) -> f64 {
        self.explicit_checkpoint_s.unwrap_or(DEFAULT_CHECKPOINT_S)
    }
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            explicit_checkpoint_s: None,
            psd_resolution_hz: default_resolution(),
            params: None,
            organs: None,
            spectra: false,
            msdv_fore_aft: false,
        }
    }
}

/// The default road band: each ride's reaches down to the slowest weighting's band-limiting
/// high pass (Wf's 0.08 Hz) at the ride's top speed.
pub(crate) fn metrics_road_band() -> RoadBand {
    let lowest_hz = Weighting::ALL.iter().map(|w| w.params().f1).fold(f64::INFINITY, f64::min);
    RoadBand::FollowsMetrics { lowest_hz }
}

/// The whole file; `S` is one `[sweep]` table or a list of `[[sweep]]` tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioFileOf<S> {
    pub(crate) sweep: S,
    /// Design factors: parameter path → levels.
    #[serde(default)]
    pub(crate) factors: toml::Table,
    #[serde(default)]
    pub(crate) solver: SolverSection,
    #[serde(default)]
    pub(crate) road: RoadSection,
    #[serde(default)]
    pub(crate) output: OutputSection,
    /// The working life ISO 2631-5's risk of the spinal dose is read over.
    #[serde(default)]
    pub(crate) exposure: WorkingLife,
    #[serde(default)]
    pub(crate) params: Option<String>,
}

pub(crate) type ScenarioFile = ScenarioFileOf<Vec<SweepSection>>;

impl<S> ScenarioFileOf<S> {
    /// The channels `msdv_m_s15` sums: the paper's (its rotations only with its own axes, in
    /// m/s²) and, asked for, the fore-aft one.
    pub(crate) fn msdv_total(&self) -> MsdvTotal {
        MsdvTotal { fore_aft: self.output.msdv_fore_aft, axes: self.solver.axes }
    }
}

/// A parsed, checked scenario file.
#[derive(Debug, Clone)]
pub struct Scenarios {
    pub(crate) origin: String,
    /// The file's text (kept in the manifest for provenance).
    pub(crate) text: String,
    pub(crate) file: ScenarioFile,
    pub(crate) sweeps: Vec<SweepSection>,
    /// Design factors in file order.
    pub(crate) factors: Vec<Factor>,
    /// The parameter file to use, resolved against the scenario file's folder.
    pub(crate) params_path: Option<PathBuf>,
    pub(crate) organs_path: Option<PathBuf>,
    /// The measured road profile, resolved against the scenario file's folder.
    pub(crate) profile_path: Option<PathBuf>,
    /// Each sweep's speed profiles, read and checked.
    pub(crate) speed_profiles: Vec<Vec<Arc<SpeedProfile>>>,
    /// Each sweep's road events, checked (None: none).
    pub(crate) road_events: Vec<Option<Arc<RoadEvents>>>,
}

impl Scenarios {
    /// What messages call the file: its path, or the origin given with its text.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The file's TOML text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Reads and checks the scenario file at `path` (with the files it names, relative to it).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, &path.display().to_string(), base)
    }

    /// Parse and check; relative paths resolve against `base`.
    pub fn parse(text: &str, origin: &str, base: &Path) -> Result<Self> {
        // Parse the typed file straight from the text, so errors carry line and column.
        let bad = |e: toml::de::Error| Error::input(format!("{origin}: {e}"));
        let raw: toml::Table = text.parse().map_err(bad)?;
        let file: ScenarioFile = match raw.get("sweep") {
            Some(toml::Value::Table(_)) => {
                let one: ScenarioFileOf<SweepSection> = toml::from_str(text).map_err(bad)?;
                ScenarioFileOf {
                    sweep: vec![one.sweep],
                    factors: one.factors,
                    solver: one.solver,
                    road: one.road,
                    output: one.output,
                    exposure: one.exposure,
                    params: one.params,
                }
            }
            _ => toml::from_str(text).map_err(bad)?,
        };
        let sweeps = file.sweep.clone();
        if sweeps.is_empty() {
            return Err(Error::input(format!("{origin}: expected at least one [sweep]")));
        }
        let mut factors = Vec::new();
        for (path, value) in &file.factors {
            factors.push(Factor::parse(path, value, &format!("{origin}: factors.\"{path}\""))?);
        }
        let params = match (&file.params, &file.output.params) {
            (Some(_), Some(_)) => {
                return Err(Error::input(format!("{origin}: `params` is given twice (top level and [output])")))
            }
            (Some(p), None) | (None, Some(p)) => Some(base.join(p)),
            (None, None) => None,
        };
        let organs_path = file.output.organs.as_ref().map(|p| base.join(p));
        let profile_path = file.road.profile.as_ref().map(|p| base.join(p));
        let mut speed_profiles = Vec::new();
        for (i, sw) in sweeps.iter().enumerate() {
            let at = if sweeps.len() == 1 { "sweep".to_string() } else { format!("sweep[{i}]") };
            let mut loaded: Vec<Arc<SpeedProfile>> = Vec::new();
            for (j, p) in sw.profiles.iter().enumerate() {
                let profile = SpeedProfile::load(&base.join(p))
                    .map_err(|e| e.context(format!("{origin}: {at}.profiles[{j}]")))?;
                if let Some(same) = loaded.iter().find(|q| q.name == profile.name) {
                    return Err(Error::input(format!(
                        "{origin}: {at}.profiles[{j}]: a second profile named `{}` (profiles are told apart by name)",
                        same.name
                    )));
                }
                loaded.push(Arc::new(profile));
            }
            speed_profiles.push(loaded);
        }
        let mut road_events = Vec::new();
        for (i, sw) in sweeps.iter().enumerate() {
            let at = if sweeps.len() == 1 { "sweep".to_string() } else { format!("sweep[{i}]") };
            road_events.push(match &sw.events {
                Some(own) => RoadEvents::check(own, &format!("{origin}: {at}.events"))?,
                None => RoadEvents::check(&file.road.events, &format!("{origin}: road.events"))?,
            });
        }
        let scenarios = Scenarios {
            origin: origin.to_string(),
            text: text.to_string(),
            file,
            sweeps,
            factors,
            params_path: params,
            organs_path,
            profile_path,
            speed_profiles,
            road_events,
        };
        scenarios.validate()?;
        Ok(scenarios)
    }

    fn validate(&self) -> Result<()> {
        let o = &self.origin;
        let s = &self.file.solver;
        ensure!(
            s.dt_s.is_finite() && s.dt_s > 0.0 && s.dt_s <= 0.0025,
            "{o}: solver.dt_s = {}: expected 0 < dt_s <= 0.0025 s (the comfort weightings need at least 400 Hz)",
            s.dt_s
        );
        ensure!(
            s.settle_s.is_finite() && s.settle_s >= 0.0,
            "{o}: solver.settle_s = {}: expected a finite number >= 0",
            s.settle_s
        );
        self.file.exposure.validate(&format!("{o}: exposure")).map_err(Error::input)?;
        if s.axes == AxisDefinition::Paper && !s.tilt_gravity {
            return Err(Error::input(format!(
                "{o}: solver.tilt_gravity = false: the gravity component belongs to axes = \"iso\" (the paper's axes have none)"
            )));
        }
        let r = &self.file.road;
        let band = self.reference_band();
        band.validate(&format!("{o}: road.band_cpm"))?;
        band.validate_spacing(r.dx_m, &format!("{o}: road.dx_m"))?;
        validate_waviness(r.waviness, &format!("{o}: road.waviness"))?;
        if r.lines_per_footprint % 2 == 0 || r.lines_per_footprint > 15 {
            return Err(Error::input(format!(
                "{o}: road.lines_per_footprint = {}: expected an odd number from 1 to 15",
                r.lines_per_footprint
            )));
        }
        let out = &self.file.output;
        ensure!(
            out.checkpoint_s().is_finite() && out.checkpoint_s() >= s.dt_s,
            "{o}: output.checkpoint_s = {}: expected a finite interval of at least dt_s",
            out.checkpoint_s()
        );
        ensure!(
            out.psd_resolution_hz.is_finite() && out.psd_resolution_hz > 0.0 && out.psd_resolution_hz <= 1.0,
            "{o}: output.psd_resolution_hz = {}: expected 0 < resolution <= 1 Hz",
            out.psd_resolution_hz
        );
        for (i, sw) in self.sweeps.iter().enumerate() {
            self.check_sweep(i, sw)?;
        }
        Ok(())
    }

    /// One sweep's lists against the road, each other and their limits.
    fn check_sweep(&self, i: usize, sw: &SweepSection) -> Result<()> {
        let (o, r) = (&self.origin, &self.file.road);
        let at = if self.sweeps.len() == 1 { format!("{o}: sweep") } else { format!("{o}: sweep[{i}]") };
        if r.flat && r.profile.is_some() {
            return Err(Error::input(format!(
                "{o}: road.flat = true and road.profile: a road is measured or flat, not both"
            )));
        }
        if r.flat && self.road_events[i].is_none() {
            return Err(Error::input(format!(
                "{at}: road.flat = true with no road events: nothing would excite the vehicle (give [road] events \
                 or the sweep's `events`)"
            )));
        }
        let flat = r.flat.then(|| "road.flat = true".to_string());
        match (
            r.profile.as_ref().map(|p| format!("road.profile = \"{p}\"")).or(flat),
            sw.classes.is_empty(),
            sw.seeds.is_empty(),
        ) {
            (Some(p), false, _) => {
                return Err(Error::input(format!("{at}.classes: {p} is the road; give no roughness classes with it")))
            }
            (Some(p), _, false) => {
                return Err(Error::input(format!("{at}.seeds: {p} is one road; give no seeds with it")))
            }
            (None, true, _) => {
                return Err(Error::input(format!(
                    "{at}.classes: expected at least one roughness class (or a measured road.profile, or road.flat)"
                )))
            }
            (None, _, true) => {
                return Err(Error::input(format!("{at}.seeds: expected at least one seed")));
            }
            _ => {}
        }
        let classes = sw
            .classes
            .iter()
            .enumerate()
            .map(|(j, c)| c.parse::<RoughnessClass>().map_err(|e| e.context(format!("{at}.classes[{j}]"))))
            .collect::<Result<Vec<_>>>()?;
        refuse_repeats(&classes, &format!("{at}.classes"))?;
        refuse_repeats(&sw.seeds, &format!("{at}.seeds"))?;
        match &sw.speeds_kmh {
            Some(levels) => {
                let speeds = levels.values(&format!("{at}.speeds_kmh"))?;
                for (j, v) in speeds.iter().enumerate() {
                    if *v <= 0.0 || *v > MAX_SPEED_KMH {
                        return Err(Error::input(format!(
                            "{at}.speeds_kmh[{j}] = {v}: expected 0 < speed <= {MAX_SPEED_KMH} km/h"
                        )));
                    }
                    if let Some(i) = speeds[..j].iter().position(|u| SpeedKey::of(*u) == SpeedKey::of(*v)) {
                        return Err(Error::input(format!(
                            "{at}.speeds_kmh[{j}] = {v} is item [{i}] ({}) to within {SPEED_RESOLUTION_KMH} km/h, \
                             the resolution rides are grouped at: give speeds further apart",
                            speeds[i]
                        )));
                    }
                }
            }
            None if sw.profiles.is_empty() => {
                return Err(Error::input(format!("{at}: give speeds_kmh and/or profiles")));
            }
            None => {}
        }
        if sw.durations_s.is_none() && sw.distances_m.is_none() {
            return Err(Error::input(format!("{at}: give durations_s and/or distances_m")));
        }
        for (key, levels) in [("durations_s", &sw.durations_s), ("distances_m", &sw.distances_m)] {
            if let Some(l) = levels {
                for (j, v) in l.values(&format!("{at}.{key}"))?.iter().enumerate() {
                    if *v <= 0.0 {
                        return Err(Error::input(format!("{at}.{key}[{j}] = {v}: expected a positive value")));
                    }
                }
            }
        }
        self.check_design(sw, &at)
    }

    /// A sweep's design against its keys and the factors.
    fn check_design(&self, sw: &SweepSection, at: &str) -> Result<()> {
        let design = sw.design.name();
        if sw.design == Design::Full {
            if let Some(key) = [
                ("samples", sw.samples.is_some()),
                ("design_seed", sw.design_seed.is_some()),
                ("second_order", sw.second_order.is_some()),
            ]
            .into_iter()
            .find_map(|(key, given)| given.then_some(key))
            {
                return Err(Error::input(format!("{at}.{key}: applies to design = \"lhs\" or \"sobol\" only")));
            }
            if let Some(f) = self.factors.iter().find(|f| f.levels.is_none()) {
                return Err(Error::input(format!(
                    "{}: factors.\"{}\": a distribution needs design = \"lhs\" or \"sobol\" ({at} is a full factorial, which takes levels)",
                    self.origin, f.name
                )));
            }
            return Ok(());
        }
        if self.factors.is_empty() {
            return Err(Error::input(format!("{at}.design = \"{design}\": needs a [factors] table")));
        }
        let n = match sw.samples {
            Some(n) if (1..=MAX_SCENARIOS).contains(&n) => n,
            other => {
                let given = other.map_or("absent".to_string(), |n| n.to_string());
                return Err(Error::input(format!(
                    "{at}.samples = {given}: design = \"{design}\" needs 1 <= samples <= {MAX_SCENARIOS}"
                )));
            }
        };
        if sw.design == Design::Lhs {
            if sw.second_order.is_some() {
                return Err(Error::input(format!("{at}.second_order: applies to design = \"sobol\" only")));
            }
            return Ok(());
        }
        if !n.is_power_of_two() || n < 2 {
            let below = (n.next_power_of_two() / 2).max(2);
            let above = n.next_power_of_two().max(4);
            return Err(Error::input(format!(
                "{at}.samples = {n}: design = \"sobol\" needs a power of two of at least 2 (the Sobol' sequence's \
                 balance holds for those only): {below} or {above}"
            )));
        }
        if n > MAX_SOBOL_SAMPLES {
            return Err(Error::input(format!(
                "{at}.samples = {n}: design = \"sobol\" takes at most {MAX_SOBOL_SAMPLES} samples"
            )));
        }
        if self.factors.len() > MAX_SOBOL_FACTORS {
            return Err(Error::input(format!(
                "{at}.design = \"sobol\": {} factors, more than the {MAX_SOBOL_FACTORS} the sequence holds",
                self.factors.len()
            )));
        }
        Ok(())
    }

    /// How the rides get their road band: `[road] band_cpm`, or following the metrics down
    /// to the slowest weighting's band-limiting high pass. A measured road's rides read it
    /// through [`Self::reference_band`].
    pub(crate) fn road_band(&self) -> RoadBand {
        if self.file.road.band_cpm.is_some() || self.profile_path.is_some() {
            return RoadBand::Fixed(self.reference_band());
        }
        metrics_road_band()
    }

    /// `[road] band_cpm`, or the paper's band: what a measured road's fit and resampling read.
    pub(crate) fn reference_band(&self) -> SpatialBand {
        self.file.road.band_cpm.map_or(SpatialBand::PAPER, |[lo_cpm, hi_cpm]| SpatialBand { lo_cpm, hi_cpm })
    }
}
