//! The chunk loop both backends share: the host places each scenario's road cursor in f64,
//! an [`Integrator`] advances the batch by one chunk and folds it into the rides' totals
//! where the rides live (`solve::accumulate`), and at the end the totals become metrics.

use super::accumulate::{RideStore, RideTotals};
use super::cpu::integrate_main;
use super::layout::*;
use super::motion::Motion;
use crate::dsp::psd::Welch;
use crate::dsp::real::Real;
use crate::error::{Error, Result};
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::DoseValues;
use crate::metrics::holding::RoadHolding;
use crate::metrics::organs::{organ_exposures, OrganTable};
use crate::metrics::ride::{DosePoint, RideMetrics, SegmentSpectra};
use crate::metrics::seat::SeatRide;
use crate::metrics::sickness::{msdv_from_sum_sq, MsdvTotal};
use crate::metrics::spine::{SpinalDose, WorkingLife};

/// Steps per chunk: about one simulated second, and never more than a checkpoint interval
/// (the shader records at most one checkpoint per chunk).
pub(crate) fn chunk_steps(dt_s: f64, ckpt_steps: u32) -> u32 {
    ((1.0 / dt_s).round() as u32).clamp(1, ckpt_steps.max(1))
}

/// Slow samples one chunk can produce per scenario.
pub(crate) fn slow_capacity(chunk_steps: u32, decimation: u32) -> u32 {
    chunk_steps.div_ceil(decimation) + 1
}

/// Advances a batch of scenarios chunk by chunk, keeping their state and their ride totals
/// between chunks (on the device, for the GPU), and reads the totals back once at the end.
pub trait Integrator<R: Real> {
    /// Integrate one chunk and fold it into the rides' totals (the accumulate pass).
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<R>]) -> Result<()>;
    /// Every ride's totals, in scenario order.
    fn totals(&mut self) -> Result<Vec<RideTotals>>;
}

/// Run a batch to the end of its longest ride and return its rides' totals. `host` holds
/// the f64 scenario parameters and `motions` their motions along their roads; `progress`
/// receives the scenario-steps of each chunk.
pub(crate) fn drive<R: Real, I: Integrator<R>>(
    integrator: &mut I,
    host: &[ScenarioParams<f64>],
    motions: &[Motion],
    chunk_steps: u32,
    slow_capacity: u32,
    progress: &mut dyn FnMut(u64) -> Result<()>,
) -> Result<Vec<RideTotals>> {
    let total = |s: &ScenarioParams<f64>| s.n_settle + s.n_measure;
    let longest = host.iter().map(total).max().unwrap_or(0);
    let n_chunks = longest.div_ceil(chunk_steps);
    // The dispatch geometry (row_width) is the GPU integrator's to set.
    let info = ChunkInfo { steps: chunk_steps, slow_capacity, n_scenarios: host.len() as u32, ..Default::default() };
    // One buffer for every chunk's cursors: no allocation per chunk.
    let mut cursors: Vec<Cursor<R>> = Vec::with_capacity(host.len());
    for c in 0..n_chunks {
        let start = c * chunk_steps;
        cursors.clear();
        cursors.extend(host.iter().zip(motions).map(|(s, m)| m.cursor(start.min(total(s)), chunk_steps)));
        integrator.advance(&info, &cursors)?;
        progress(host.iter().map(|s| total(s).saturating_sub(start).min(chunk_steps) as u64).sum())?;
    }
    let totals = integrator.totals()?;
    for (i, (t, s)) in totals.iter().zip(host).enumerate() {
        if t.steps_taken != total(s) as u64 {
            return Err(Error::failed(format!(
                "scenario {i} of the batch advanced {} steps instead of {}: the device stopped a dispatch early",
                t.steps_taken,
                total(s)
            )));
        }
    }
    Ok(totals)
}

/// The CPU path: [`integrate_main`] and the accumulate pass over host memory, for models of
/// `D` DOFs.
pub struct CpuIntegrator<'a, R: Real, const D: usize = N_DOF> {
    pub(crate) filters: &'a FilterBank<R>,
    pub(crate) models: &'a [ModelCoeffs<R, D>],
    pub(crate) scenarios: Vec<ScenarioParams<R>>,
    pub(crate) road: &'a [[R; 4]],
    /// Each scenario's state after the last chunk.
    pub states: Vec<ScenarioState<R, D>>,
    /// The last chunk's sums and slow samples (tests compare them with the GPU's).
    pub accums: Vec<ChunkAccum<R>>,
    /// The last chunk's slow samples of the segment channels, `[scenario][sample][segment]`.
    pub slow: Vec<R>,
    pub(crate) store: RideStore<R>,
}

impl<'a, R: Real, const D: usize> CpuIntegrator<'a, R, D> {
    /// A CPU integrator of `scenarios` from `states` on `models`, `filters` and `road`, folding
    /// each chunk into `store`.
    pub fn new(
        filters: &'a FilterBank<R>,
        models: &'a [ModelCoeffs<R, D>],
        scenarios: Vec<ScenarioParams<R>>,
        road: &'a [[R; 4]],
        states: Vec<ScenarioState<R, D>>,
        store: RideStore<R>,
    ) -> Self {
        let n = scenarios.len();
        let slow_len = n * store.info.slow_capacity as usize * N_SEG;
        CpuIntegrator {
            filters,
            models,
            scenarios,
            road,
            states,
            accums: vec![ChunkAccum::zeroed(); n],
            slow: vec![R::ZERO; slow_len],
            store,
        }
    }
}

impl<R: Real, const D: usize> Integrator<R> for CpuIntegrator<'_, R, D> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<R>]) -> Result<()> {
        integrate_main(
            chunk,
            self.filters,
            self.models,
            &self.scenarios,
            cursors,
            self.road,
            &mut self.states,
            &mut self.accums,
            &mut self.slow,
        );
        self.store.accumulate(&self.accums, &self.slow);
        Ok(())
    }

    fn totals(&mut self) -> Result<Vec<RideTotals>> {
        Ok(self.store.totals())
    }
}

/// What turns a ride's totals into its metrics: the time steps, the checkpoint interval
/// and the Welch estimator of the organ PSDs.
pub(crate) struct RideFinish<'a> {
    pub(crate) dt_s: f64,
    pub(crate) slow_dt_s: f64,
    pub(crate) ckpt_steps: u32,
    pub(crate) welch: &'a Welch,
    /// Return the segment PSDs with the metrics.
    pub(crate) keep_spectra: bool,
    pub(crate) msdv_total: MsdvTotal,
    /// The working life the spinal dose's risk is read over.
    pub(crate) working_life: WorkingLife,
}

impl RideFinish<'_> {
    fn msdv_axis(&self, sums: &[f64; N_SICK]) -> Vec<(IsoAxis, f64)> {
        SICKNESS_AXES.iter().zip(sums).map(|(a, s)| (*a, msdv_from_sum_sq(*s, self.slow_dt_s))).collect()
    }

    /// The dose point after `t_s` of the channels' sums.
    fn dose_point(&self, t_s: f64, sums: &[f64; N_SICK]) -> DosePoint {
        let seat_z = SICKNESS_AXES.iter().position(|a| *a == IsoAxis::SeatZ).expect("seat z is a Wf channel");
        DosePoint::new(t_s, self.msdv_total.of(self.msdv_axis(sums)), msdv_from_sum_sq(sums[seat_z], self.slow_dt_s))
    }

    /// The ride's metrics; `static_load` its design point's static tyre loads (N).
    pub(crate) fn metrics(&self, totals: RideTotals, organs: &OrganTable, static_load: &[f64; N_WHEEL]) -> RideMetrics {
        let measured_s = totals.steps as f64 * self.dt_s;
        let ckpt_s = self.ckpt_steps as f64 * self.dt_s;
        let mut dose: Vec<DosePoint> = totals
            .checkpoints
            .iter()
            .enumerate()
            .map(|(j, sums)| self.dose_point((j + 1) as f64 * ckpt_s, sums))
            .collect();
        if dose.last().is_none_or(|d| (d.t_s - measured_s).abs() > 0.5 * self.dt_s) {
            dose.push(self.dose_point(measured_s, &totals.sickness_sum_sq));
        }
        let axis: Vec<(IsoAxis, DoseValues)> =
            SIMULATED_AXES.iter().zip(&totals.axis).map(|(a, s)| (*a, s.values(totals.steps, self.dt_s))).collect();
        let seat = SeatRide::from_time(
            axis[simulated_index(IsoAxis::SeatZ)].1.rms,
            totals.axis[CHANNEL_FLOOR_Z].values(totals.steps, self.dt_s).rms,
            totals.seat_travel_sum_sq,
            totals.seat_travel_peak,
            totals.seat_stop_steps,
            totals.steps,
        );
        let msdv_axis = self.msdv_axis(&totals.sickness_sum_sq);
        let segment_rms: Vec<f64> =
            totals.segment_sum_sq.iter().map(|s| (s / totals.steps.max(1) as f64).sqrt()).collect();
        let psd: Vec<Vec<f64>> = totals.psd_sums.into_iter().map(|p| self.welch.density(p, totals.segments)).collect();
        let exposures = organ_exposures(organs, self.welch, &psd, &segment_rms);
        let spectra =
            self.keep_spectra.then(|| SegmentSpectra { resolution_hz: self.welch.resolution_hz(), psd_m2_s4_hz: psd });
        RideMetrics {
            spectra,
            spinal: SpinalDose::of(totals.spine_peaks_6, measured_s, &self.working_life),
            holding: Some(RoadHolding::from_time(
                &totals.tyre_load_sum_sq,
                &totals.travel_sum_sq,
                &totals.travel_peak,
                &totals.lift_off_steps,
                &totals.stop_steps,
                totals.steps,
                static_load,
            )),
            seat: Some(seat),
            ..RideMetrics::from_parts(measured_s, axis, msdv_axis, self.msdv_total, segment_rms, exposures, dose)
        }
    }
}
