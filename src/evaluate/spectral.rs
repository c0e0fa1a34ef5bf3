//! The spectral evaluator: every scenario's expected metrics from the frequency-domain
//! solver (`solve::spectral`), one speed response per (design point, speed); classes, seeds
//! and ride lengths only scale it.

use std::collections::HashMap;

use super::Evaluator;
use crate::dsp::psd::Welch;
use crate::error::Result;
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::DoseValues;
use crate::metrics::organs::organ_exposures;
use crate::metrics::ride::{DosePoint, RideMetrics};
use crate::metrics::weighting::Weighting;
use crate::progress::Progress;
use crate::road::REFERENCE_GD_N0_M3;
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::layout::*;
use crate::solve::plan::Plan;
use crate::solve::spectral::{linear_channel, SpeedResponse, WheelInputSpectrum, CH_FIRST_SEGMENT};

/// The spectral path as a sweep evaluator: every scenario's expected metrics.
pub struct SpectralEvaluator;

impl Evaluator for SpectralEvaluator {
    fn backend(&self) -> &str {
        "cpu"
    }
    fn method(&self) -> &str {
        "spectral"
    }

    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        use rayon::prelude::*;
        let file = &plan.file.file;
        let welch = &plan.welch;
        let max_bin = (plan.organs.max_frequency_hz() / welch.resolution_hz()).ceil() as usize + 1;
        let bins: Vec<f64> = (0..=max_bin.min(welch.n_bins() - 1)).map(|k| welch.frequency(k)).collect();
        // One response per (design point, speed); classes, seeds and ride lengths only scale it.
        let mut keys: Vec<(usize, u64)> = scenarios.iter().map(|s| (s.design_point, s.speed_kmh.to_bits())).collect();
        keys.sort_unstable();
        keys.dedup();
        let responses: HashMap<(usize, u64), SpeedResponse> = keys
            .par_iter()
            .map(|&(point, speed_bits)| {
                let params = &plan.expansion.design_points[point].params;
                let inputs = WheelInputSpectrum::new(
                    params,
                    file.road.lines_per_footprint,
                    file.solver.contact,
                    plan.file.band(),
                );
                ((point, speed_bits), SpeedResponse::new(params, &inputs, f64::from_bits(speed_bits) / 3.6, &bins))
            })
            .collect();
        let mut out = Vec::with_capacity(scenarios.len());
        for s in scenarios {
            let r = &responses[&(s.design_point, s.speed_kmh.to_bits())];
            out.push(ScenarioResult { scenario: (*s).clone(), metrics: expected_metrics(plan, s, r, welch) });
            progress.advance(plan.total_steps(s))?;
        }
        Ok(out)
    }
}

/// Expected ride metrics of scenario `s` from its speed response.
fn expected_metrics(plan: &Plan, s: &Scenario, r: &SpeedResponse, welch: &Welch) -> RideMetrics {
    let scale = s.class.gd_n0_m3() / REFERENCE_GD_N0_M3;
    let t = s.duration_s();
    let gaussian = |variance: f64| DoseValues {
        rms: variance.sqrt(),
        vdv: (3.0 * variance * variance * t).powf(0.25),
        mtvv: f64::NAN,
        crest_factor: f64::NAN,
    };
    let axis = SIMULATED_AXES
        .iter()
        .map(|&a| {
            let w = a.weighting();
            let variance = match (linear_channel(a), a) {
                (Some(ch), _) => scale * r.variance(ch, Some(w)),
                (None, IsoAxis::SeatX | IsoAxis::BackX | IsoAxis::FeetX) => scale * scale * r.squared_variance(0, w),
                (None, _) => scale * scale * r.squared_variance(1, w),
            };
            (a, gaussian(variance))
        })
        .collect();
    let sick_variance: Vec<f64> = SICKNESS_AXES
        .iter()
        .map(|a| scale * r.variance(linear_channel(*a).expect("sickness axes are linear"), Some(Weighting::Wf)))
        .collect();
    let msdv_axis = SICKNESS_AXES.iter().zip(&sick_variance).map(|(a, v)| (*a, (v * t).sqrt())).collect();
    let sick_total: f64 = sick_variance.iter().sum();
    let ckpt = plan.file.file.output.checkpoint_s();
    let mut dose: Vec<DosePoint> = (1..)
        .map(|k| k as f64 * ckpt)
        .take_while(|&tk| tk <= t + 1e-9)
        .map(|tk| DosePoint::new(tk, (sick_total * tk).sqrt()))
        .collect();
    if dose.last().is_none_or(|d| (d.t_s - t).abs() > 1e-9) {
        dose.push(DosePoint::new(t, (sick_total * t).sqrt()));
    }
    let segment_rms: Vec<f64> = (0..N_SEG).map(|j| (scale * r.variance(CH_FIRST_SEGMENT + j, None)).sqrt()).collect();
    let psd: Vec<Vec<f64>> = (0..N_SEG).map(|j| r.organ_bins.iter().map(|b| scale * b[j]).collect()).collect();
    let organs = organ_exposures(&plan.organs, welch, &psd, &segment_rms);
    RideMetrics::from_parts(t, axis, msdv_axis, segment_rms, organs, dose)
}
