//! The prepared plan of a sweep, as plain data for the evaluators: the expanded scenarios
//! and, per design point, the solver coefficients and static gains; the filter bank, the
//! organ table and PSD options; the roads and which one each scenario rides.

use std::path::Path;
use std::sync::Arc;

use nalgebra::DMatrix;

use super::cpu::road_input;
use super::driver::{chunk_steps, slow_capacity, RideFinish};
use super::layout::{AccumulateInfo, BinRange, FilterBank, ScenarioParams, ScenarioState, N_SEG};
use super::models::Models;
use super::motion::Motion;
use super::prepare::{filter_bank, initial_state};
use crate::dsp::decimate::Decimation;
use crate::dsp::psd::Welch;
use crate::error::{Error, Result};
use crate::metrics::organs::OrganTable;
use crate::model::LinearModel;
use crate::output::profile::load_profile;
use crate::output::schema::RunColumns;
use crate::road::cache::{RideEvents, RoadNeed, RoadSet};
use crate::road::Contact;
use crate::scenario::{Backend, Method};
use crate::scenario::{Expansion, Scenario, Scenarios};

/// Extra road beyond the travelled distance (m): the look-ahead sample of the interpolation.
const ROAD_MARGIN_M: f64 = 1.0;

/// The organ table of `file`: `organs_override` (the `--organs` flag), the file's `organs`, or
/// the default one.
fn organ_table(file: &Scenarios, organs_override: Option<&Path>) -> Result<OrganTable> {
    match organs_override.map(Path::to_path_buf).or_else(|| file.organs_path.clone()) {
        Some(path) => OrganTable::load(&path),
        None => Ok(OrganTable::default()),
    }
}

/// Everything the evaluators need to turn scenarios into ride metrics, prepared once per sweep.
pub struct Plan {
    pub(crate) file: Scenarios,
    /// The scenarios, expanded from the file.
    pub expansion: Expansion,
    pub(crate) organs: OrganTable,
    /// The solver's time step (s).
    pub dt_s: f64,
    pub(crate) n_settle: u32,
    pub(crate) ckpt_steps: u32,
    pub(crate) chunk_steps: u32,
    pub(crate) decimation: Decimation,
    /// The Welch estimator of the segment PSDs.
    pub welch: Welch,
    /// MSDV checkpoints of the longest ride.
    pub(crate) max_checkpoints: u32,
    /// The PSD bins each segment channel keeps: its organs' bands, or DC up with `spectra`.
    pub psd_bins: [BinRange; N_SEG],
    /// The filters, designed for `dt_s`.
    pub filters: FilterBank<f64>,
    /// Solver coefficients per design point, by seat kind.
    pub models: Models,
    /// K⁻¹Kq per design point: a ride's initial static equilibrium on its road.
    pub(crate) static_gains: Vec<DMatrix<f64>>,
    /// The roads the scenarios ride.
    pub roads: RoadSet,
    /// Road index of each scenario (by id).
    pub road_of: Vec<usize>,
}

/// Refuse a ride too short for the organ PSD's resolution (`min_ride_s`), shorter than an
/// explicit checkpoint interval, or too long for the step counters at `dt_s`.
fn refuse_unfit_rides(file: &Scenarios, expansion: &Expansion, min_ride_s: f64, dt_s: f64) -> Result<()> {
    for s in &expansion.scenarios {
        if s.duration_s() < min_ride_s {
            return Err(Error::input(format!(
                "{}: scenario {} ({}) rides {:.1} s; the organ PSD at [output] psd_resolution_hz = {} needs \
                 at least {:.1} s (a coarser resolution takes shorter rides)",
                file.origin,
                s.id,
                s.key(),
                s.duration_s(),
                file.file.output.psd_resolution_hz,
                min_ride_s
            )));
        }
        let longer = file.file.output.explicit_checkpoint_s.filter(|&c| c > s.duration_s() + 0.5 * dt_s);
        if let Some(checkpoint_s) = longer {
            return Err(Error::input(format!(
                "{}: output.checkpoint_s = {checkpoint_s} is longer than scenario {} ({}), which rides {:.1} s: \
                 expected at most the shortest ride",
                file.origin,
                s.id,
                s.key(),
                s.duration_s()
            )));
        }
        if s.duration_s() / dt_s > (u32::MAX / 2) as f64 {
            return Err(Error::input(format!("{}: scenario {} is too long for dt_s = {dt_s}", file.origin, s.id)));
        }
    }
    Ok(())
}

/// What each scenario needs of its road: seed, design, band, length (its settling and
/// measured distance, the wheelbase and a margin) and its events, placed from where its front
/// axle starts measuring; one at a time, as the road set takes them.
fn road_needs<'a>(file: &'a Scenarios, expansion: &'a Expansion, n_settle: u32) -> impl Iterator<Item = RoadNeed> + 'a {
    let solver = &file.file.solver;
    let dt_s = solver.dt_s;
    let road_band = file.road_band();
    expansion.scenarios.iter().map(move |s| {
        let point = &expansion.design_points[s.design_point];
        let travelled = match s.varying_profile() {
            Some(p) => p.distance_m(s.duration_s()) - p.distance_m(-solver.settle_s),
            None => (solver.settle_s + s.duration_s()) * s.speed_m_s(),
        };
        let wheelbase = point.params.vehicle.wheelbase();
        // Events count from the front axle where measurement starts.
        let settle_s = n_settle as f64 * dt_s;
        let settled_m = match s.varying_profile() {
            Some(p) => p.distance_m(0.0) - p.distance_m(-settle_s),
            None => settle_s * s.speed_m_s(),
        };
        let events = s.events.as_ref().map(|events| RideEvents {
            events: events.clone(),
            road_scale: s.roughness.road_scale(),
            origin_m: settled_m + wheelbase,
        });
        RoadNeed {
            seed: s.seed,
            params: point.params.clone(),
            waviness: point.waviness,
            band: road_band.at(s.top_speed_m_s()),
            length_m: travelled + wheelbase + ROAD_MARGIN_M,
            events,
        }
    })
}

impl Plan {
    /// The plan of a scenario file given as text, named `origin` in errors, its paths
    /// relative to the current directory, with the default parameters and organs.
    pub fn from_text(text: &str, origin: &str) -> Result<Self> {
        Plan::new(Scenarios::parse(text, origin, Path::new("."))?, None, None)
    }

    /// Prepare `file`; `params_override` and `organs_override` are the `--params`/`--organs` flags.
    pub fn new(file: Scenarios, params_override: Option<&Path>, organs_override: Option<&Path>) -> Result<Self> {
        let expansion = Expansion::new(&file, params_override)?;
        let organs = organ_table(&file, organs_override)?;
        Self::from_expansion(file, expansion, organs)
    }

    /// Prepare `file` over the defaults with `overrides` (a parameter table and what messages
    /// call it) in place of the file's `params`.
    pub fn over(file: Scenarios, overrides: Option<(&toml::Table, &str)>) -> Result<Self> {
        let expansion = Expansion::over(&file, overrides)?;
        let organs = organ_table(&file, None)?;
        Self::from_expansion(file, expansion, organs)
    }

    /// Prepare the scenarios of `expansion` (expanded from `file`) with the organ table `organs`.
    pub(crate) fn from_expansion(file: Scenarios, expansion: Expansion, organs: OrganTable) -> Result<Self> {
        let solver = &file.file.solver;
        let dt_s = solver.dt_s;
        let n_settle = (solver.settle_s / dt_s).round() as u32;
        let ckpt_steps = ((file.file.output.checkpoint_s() / dt_s).round() as u32).max(1);
        let decimation = Decimation::for_rate(1.0 / dt_s);
        let welch = Welch::new(
            Welch::nperseg_for(decimation.output_rate_hz, file.file.output.psd_resolution_hz),
            decimation.output_rate_hz,
        );
        let min_ride_s = welch.nperseg() as f64 / decimation.output_rate_hz;
        refuse_unfit_rides(&file, &expansion, min_ride_s, dt_s)?;
        let points = &expansion.design_points;
        let axes = solver.axis_reading();
        let models = Models::of(points, axes, dt_s)?;
        let static_gains = expansion.design_points.iter().map(|p| LinearModel::full(&p.params).static_gain()).collect();
        let road = &file.file.road;
        let needs = road_needs(&file, &expansion, n_settle);
        let measured = match &file.profile_path {
            Some(path) => Some(Arc::new(load_profile(path, road.dx_m, file.reference_band(), road.waviness)?)),
            None => None,
        };
        let (roads, road_of) = RoadSet::plan(needs, solver.contact, road.lines_per_footprint, road.dx_m, measured)?;
        let max_measure_steps =
            expansion.scenarios.iter().map(|s| (s.duration_s() / dt_s).round() as u32).max().unwrap_or(0);
        let psd_bins = psd_bins(&organs, &welch, file.file.output.spectra);
        Ok(Plan {
            max_checkpoints: max_measure_steps / ckpt_steps,
            psd_bins,
            filters: filter_bank(dt_s),
            chunk_steps: chunk_steps(dt_s, ckpt_steps).min(shortest_piece_steps(&expansion, dt_s)),
            file,
            expansion,
            organs,
            dt_s,
            n_settle,
            ckpt_steps,
            decimation,
            welch,
            models,
            static_gains,
            roads,
            road_of,
        })
    }

    /// What the dataset's columns take from the run beside each ride's result.
    pub(crate) fn run_columns(&self, backend: Backend, method: Method) -> RunColumns<'_> {
        RunColumns {
            dt_s: self.dt_s,
            contact: self.contact().name(),
            backend,
            method,
            factor_paths: &self.expansion.factor_paths,
            design_points: &self.expansion.design_points,
            road_band: self.file.road_band(),
            measured: self.roads.measured(),
            axes: self.file.file.solver.axes,
        }
    }

    pub(crate) fn contact(&self) -> Contact {
        self.file.file.solver.contact
    }

    /// Slow samples per scenario a chunk's organ output holds.
    pub fn slow_capacity(&self) -> u32 {
        slow_capacity(self.chunk_steps, self.decimation.factor)
    }

    /// Steps a scenario takes, settling included.
    pub(crate) fn total_steps(&self, s: &Scenario) -> u64 {
        self.n_settle as u64 + (s.duration_s() / self.dt_s).round() as u64
    }

    /// The scenario's solver parameters on its whole road (placed at offset 0) and its
    /// initial state.
    pub fn ride_setup<const D: usize>(&self, s: &Scenario) -> (ScenarioParams<f64>, Motion, ScenarioState<f64, D>) {
        let (scn, motion) = self.ride_motion(s);
        let state = self.ride_start(s, &scn, &motion);
        (scn, motion, state)
    }

    /// The scenario's initial state: static equilibrium on its road under its parameters
    /// `scn` (from [`Plan::ride_motion`]) at the start of `motion`.
    pub(crate) fn ride_start<const D: usize>(
        &self,
        s: &Scenario,
        scn: &ScenarioParams<f64>,
        motion: &Motion,
    ) -> ScenarioState<f64, D> {
        let key = self.road_of[s.id as usize];
        let mut start = Vec::new();
        self.roads.wheel_samples(key, 0, scn.front_offset_index as usize + 2, &mut start);
        let window = ScenarioParams { road_len: start.len() as u32, ..*scn };
        let (q, qdot, _) = road_input(&window, &motion.cursor::<f64>(0, 1), &start, 0);
        initial_state(&self.static_gains[s.design_point], &q, &qdot)
    }

    /// The scenario's solver parameters on its whole road (placed at offset 0) and its motion
    /// along it (no road is read).
    pub(crate) fn ride_motion(&self, s: &Scenario) -> (ScenarioParams<f64>, Motion) {
        let params = &self.expansion.design_points[s.design_point].params;
        let key = self.road_of[s.id as usize];
        let grid = self.roads.grids[key];
        let dx = grid.dx_m;
        let v = s.speed_m_s();
        let road_scale = self.roads.solver_scale(key, s.roughness.road_scale());
        let front_offset = params.vehicle.wheelbase() / dx;
        let scn = ScenarioParams {
            model: s.design_point as u32,
            road_offset: 0,
            road_len: grid.n_samples as u32,
            n_settle: self.n_settle,
            n_measure: (s.duration_s() / self.dt_s).round() as u32,
            ckpt_steps: self.ckpt_steps,
            front_offset_index: front_offset.floor() as u32,
            _pad: 0,
            road_scale,
            front_offset_frac: front_offset - front_offset.floor(),
        };
        let motion = match s.varying_profile() {
            Some(p) => Motion::profile(p, self.dt_s, dx, road_scale, self.n_settle),
            None => Motion::constant(v, self.dt_s, dx, road_scale),
        };
        (scn, motion)
    }

    /// The accumulate pass's constants for a batch of `n_scenarios`: one checkpoint slot per
    /// checkpoint of the longest ride.
    pub fn accumulate_info(&self, n_scenarios: usize) -> AccumulateInfo {
        AccumulateInfo::new(
            n_scenarios,
            self.slow_capacity(),
            self.welch.nperseg(),
            &self.psd_bins,
            self.max_checkpoints,
        )
    }

    pub(crate) fn finish(&self) -> RideFinish<'_> {
        RideFinish {
            dt_s: self.dt_s,
            slow_dt_s: self.dt_s * self.decimation.factor as f64,
            ckpt_steps: self.ckpt_steps,
            welch: &self.welch,
            keep_spectra: self.file.file.output.spectra,
            msdv_total: self.file.file.msdv_total(),
            working_life: self.file.file.exposure,
        }
    }
}

/// The PSD bins each segment channel keeps: those inside its organs' bands, from the lowest
/// band's first bin to the highest band's last (the same bins `organ_exposures` reads); with
/// `spectra`, every channel from DC to one bin past the bands' top, for the spectra output.
fn psd_bins(organs: &OrganTable, welch: &Welch, spectra: bool) -> [BinRange; N_SEG] {
    if spectra {
        return BinRange::layout([Some((0, organs.top_bin(welch) as u32)); N_SEG]);
    }
    BinRange::layout(std::array::from_fn(|seg| {
        let in_band = |k: &u32| {
            let f = welch.frequency(*k as usize);
            organs.organ.iter().any(|o| o.segment.index() == seg && (o.band_hz[0]..=o.band_hz[1]).contains(&f))
        };
        let mut bins = (0..welch.n_bins() as u32).filter(in_band);
        let first = bins.next()?;
        Some((first, bins.next_back().unwrap_or(first)))
    }))
}

/// Steps of the shortest piece of any speed profile the scenarios drive (`u32::MAX` where
/// none does): a chunk no longer than that holds at most one change of acceleration, which
/// its [`Cursor`](super::layout::Cursor) carries.
fn shortest_piece_steps(expansion: &Expansion, dt_s: f64) -> u32 {
    expansion
        .scenarios
        .iter()
        .filter_map(|s| s.varying_profile())
        .flat_map(|p| p.pieces().map(|piece| ((piece.duration_s / dt_s).floor() as u32).max(1)))
        .min()
        .unwrap_or(u32::MAX)
}
