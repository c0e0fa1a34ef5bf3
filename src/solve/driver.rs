//! The chunk loop both backends share: the host places each scenario's road cursor in f64,
//! an [`Integrator`] advances the batch by one chunk, and each ride's partial sums are folded
//! into f64 totals, its slow samples into streaming Welch PSDs.

use super::cpu::integrate_main;
use super::layout::*;
use crate::dsp::psd::{Welch, WelchStream};
use crate::dsp::real::Real;
use crate::error::{Error, Result};
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::DoseSums;
use crate::metrics::organs::{organ_exposures, OrganTable};
use crate::metrics::ride::{DosePoint, RideMetrics, SegmentSpectra};
use crate::metrics::sickness::{msdv_from_sum_sq, total_msdv};

/// Steps per chunk: about one simulated second, and never more than a checkpoint interval
/// (the shader records at most one checkpoint per chunk).
pub fn chunk_steps(dt_s: f64, ckpt_steps: u32) -> u32 {
    ((1.0 / dt_s).round() as u32).clamp(1, ckpt_steps.max(1))
}

/// Slow samples one chunk can produce per scenario.
pub fn slow_capacity(chunk_steps: u32, decimation: u32) -> u32 {
    chunk_steps.div_ceil(decimation) + 1
}

/// One chunk's results for a batch, in scenario order.
pub struct ChunkOutput<'a, R> {
    pub accums: &'a [ChunkAccum<R>],
    /// `slow_capacity × N_SEG` values per scenario.
    pub slow: &'a [R],
}

/// Advances a batch of scenarios chunk by chunk, keeping their state between chunks.
pub trait Integrator<R: Real> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<R>]) -> Result<ChunkOutput<'_, R>>;
}

/// The rear axle's road position at `step`, computed in f64 and split into index + fraction.
pub fn cursor_at<R: Real>(scn: &ScenarioParams<f64>, step: u32) -> Cursor<R> {
    let pos = step as f64 * scn.step_samples;
    let whole = pos.floor();
    Cursor { rear_index: whole as u32, rear_frac: R::from_f64(pos - whole) }
}

/// Run a batch to the end of its longest ride. `host` holds the f64 scenario parameters,
/// `rides` one accumulator per scenario; `progress` receives the scenario-steps of each chunk.
pub fn drive<R: Real, I: Integrator<R>>(
    integrator: &mut I,
    host: &[ScenarioParams<f64>],
    chunk_steps: u32,
    slow_capacity: u32,
    rides: &mut [RideAccumulator],
    progress: &mut dyn FnMut(u64) -> Result<()>,
) -> Result<()> {
    let total = |s: &ScenarioParams<f64>| s.n_settle + s.n_measure;
    let longest = host.iter().map(total).max().unwrap_or(0);
    let n_chunks = longest.div_ceil(chunk_steps);
    // The dispatch geometry (row_width) is the GPU integrator's to set.
    let info = ChunkInfo { steps: chunk_steps, slow_capacity, n_scenarios: host.len() as u32, ..Default::default() };
    for c in 0..n_chunks {
        let start = c * chunk_steps;
        let cursors: Vec<Cursor<R>> = host.iter().map(|s| cursor_at(s, start.min(total(s)))).collect();
        let out = integrator.advance(&info, &cursors)?;
        let per = slow_capacity as usize * N_SEG;
        let mut steps = 0u64;
        for (i, ride) in rides.iter_mut().enumerate() {
            let remaining = total(&host[i]).saturating_sub(start).min(chunk_steps);
            if out.accums[i].steps_taken != remaining {
                return Err(Error::failed(format!(
                    "scenario {i} of the batch advanced {} steps instead of {remaining} in chunk {c}: \
                     the device stopped the dispatch early",
                    out.accums[i].steps_taken
                )));
            }
            steps += remaining as u64;
            ride.absorb(&out.accums[i], &out.slow[i * per..(i + 1) * per]);
        }
        progress(steps)?;
    }
    Ok(())
}

/// The CPU path: [`integrate_main`] over host memory.
pub struct CpuIntegrator<'a, R: Real> {
    pub filters: &'a FilterBank<R>,
    pub models: &'a [ModelCoeffs<R>],
    pub scenarios: Vec<ScenarioParams<R>>,
    pub road: &'a [[R; 4]],
    pub states: Vec<ScenarioState<R>>,
    accums: Vec<ChunkAccum<R>>,
    slow: Vec<R>,
}

impl<'a, R: Real> CpuIntegrator<'a, R> {
    pub fn new(
        filters: &'a FilterBank<R>,
        models: &'a [ModelCoeffs<R>],
        scenarios: Vec<ScenarioParams<R>>,
        road: &'a [[R; 4]],
        states: Vec<ScenarioState<R>>,
        slow_capacity: u32,
    ) -> Self {
        let n = scenarios.len();
        CpuIntegrator {
            filters,
            models,
            scenarios,
            road,
            states,
            accums: vec![ChunkAccum::zeroed(); n],
            slow: vec![R::ZERO; n * slow_capacity as usize * N_SEG],
        }
    }
}

impl<R: Real> Integrator<R> for CpuIntegrator<'_, R> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<R>]) -> Result<ChunkOutput<'_, R>> {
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
        Ok(ChunkOutput { accums: &self.accums, slow: &self.slow })
    }
}

/// One ride's running totals, in f64.
pub struct RideAccumulator {
    axis: [DoseSums<f64>; N_AXIS],
    segment_sum_sq: [f64; N_SEG],
    sickness_sum_sq: [f64; N_SICK],
    steps: u64,
    dose: Vec<DosePoint>,
    psd: Vec<WelchStream>,
    dt_s: f64,
    slow_dt_s: f64,
    ckpt_steps: u64,
    keep_spectra: bool,
}

impl RideAccumulator {
    /// `welch` sets the organ PSD segments; bins above `max_frequency_hz` are not kept; the
    /// segment PSDs are returned with the metrics when `keep_spectra`.
    pub fn new(
        dt_s: f64,
        decimation: u32,
        ckpt_steps: u32,
        welch: &Welch,
        max_frequency_hz: f64,
        keep_spectra: bool,
    ) -> Self {
        let max_bin = (max_frequency_hz / welch.resolution_hz()).ceil() as usize + 1;
        RideAccumulator {
            axis: [DoseSums::default(); N_AXIS],
            segment_sum_sq: [0.0; N_SEG],
            sickness_sum_sq: [0.0; N_SICK],
            steps: 0,
            dose: Vec::new(),
            psd: (0..N_SEG).map(|_| WelchStream::new(welch.clone(), max_bin)).collect(),
            dt_s,
            slow_dt_s: dt_s * decimation as f64,
            ckpt_steps: ckpt_steps as u64,
            keep_spectra,
        }
    }

    fn msdv_total(&self, sums: impl Iterator<Item = f64>) -> f64 {
        let per_axis: Vec<f64> = sums.map(|s| msdv_from_sum_sq(s, self.slow_dt_s)).collect();
        total_msdv(&per_axis)
    }

    pub fn absorb<R: Real>(&mut self, acc: &ChunkAccum<R>, slow: &[R]) {
        if acc.ckpt_hit != 0 {
            let at = self.sickness_sum_sq.iter().zip(&acc.sickness_ckpt_sum_sq).map(|(t, c)| t + c.to_f64());
            let msdv = self.msdv_total(at);
            let ckpt_step = (self.steps + acc.steps as u64) / self.ckpt_steps * self.ckpt_steps;
            self.dose.push(DosePoint::new(ckpt_step as f64 * self.dt_s, msdv));
        }
        for (total, chunk) in self.axis.iter_mut().zip(&acc.axis) {
            total.absorb(chunk);
        }
        for (t, c) in self.segment_sum_sq.iter_mut().zip(&acc.segment_sum_sq) {
            *t += c.to_f64();
        }
        for (t, c) in self.sickness_sum_sq.iter_mut().zip(&acc.sickness_sum_sq) {
            *t += c.to_f64();
        }
        self.steps += acc.steps as u64;
        let mut channel = vec![0.0; acc.slow_samples as usize];
        for (seg, psd) in self.psd.iter_mut().enumerate() {
            for (i, x) in channel.iter_mut().enumerate() {
                *x = slow[i * N_SEG + seg].to_f64();
            }
            psd.push(&channel);
        }
    }

    /// The ride's metrics.
    pub fn finish(mut self, organs: &OrganTable) -> RideMetrics {
        let measured_s = self.steps as f64 * self.dt_s;
        if self.dose.last().is_none_or(|d| (d.t_s - measured_s).abs() > 0.5 * self.dt_s) {
            let msdv = self.msdv_total(self.sickness_sum_sq.iter().copied());
            self.dose.push(DosePoint::new(measured_s, msdv));
        }
        let axis = SIMULATED_AXES.iter().zip(&self.axis).map(|(a, s)| (*a, s.values(self.steps, self.dt_s))).collect();
        let msdv_axis: Vec<(IsoAxis, f64)> = SICKNESS_AXES
            .iter()
            .zip(&self.sickness_sum_sq)
            .map(|(a, s)| (*a, msdv_from_sum_sq(*s, self.slow_dt_s)))
            .collect();
        let segment_rms: Vec<f64> = self.segment_sum_sq.iter().map(|s| (s / self.steps.max(1) as f64).sqrt()).collect();
        let psd: Vec<Vec<f64>> = self.psd.iter().map(|p| p.psd()).collect();
        let welch = self.psd[0].welch();
        let exposures = organ_exposures(organs, welch, &psd, &segment_rms);
        let spectra =
            self.keep_spectra.then(|| SegmentSpectra { resolution_hz: welch.resolution_hz(), psd_m2_s4_hz: psd });
        RideMetrics {
            spectra,
            ..RideMetrics::from_parts(measured_s, axis, msdv_axis, segment_rms, exposures, self.dose)
        }
    }
}
