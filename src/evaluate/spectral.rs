//! The spectral evaluator: every scenario's expected metrics from the frequency-domain
//! solver (`solve::spectral`), one speed response per (design point, speed); classes, seeds
//! and ride lengths only scale it.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use rayon::prelude::*;

use super::{Backend, Evaluator, Method};
use crate::dsp::psd::Welch;
use crate::error::{Error, Result};
use crate::metrics::axes::AxisDefinition;
use crate::metrics::axes::AxisReading;
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::DoseValues;
use crate::metrics::holding::{RoadHolding, AXLES};
use crate::metrics::organs::organ_exposures;
use crate::metrics::ride::{metric_name, DosePoint, RideMetrics, SegmentSpectra};
use crate::metrics::seat::{SeatRide, AW_FLOOR_Z};
use crate::metrics::sickness::{msi_pct, MsdvTotal};
use crate::metrics::weighting::Weighting;
use crate::model::seat::equivalent_damping;
use crate::model::Params;
use crate::progress::Progress;
use crate::road::REFERENCE_GD_N0_M3;
use crate::road::{SpatialBand, SurfaceLayout};
use crate::scenario::{BandShare, Scenario, ScenarioResult};
use crate::solve::layout::*;
use crate::solve::plan::Plan;
use crate::solve::spectral::{
    sensitivity_bands, SpeedGrid, SpeedResponse, TrackCoherence, TrackModel, WheelInputSpectrum, CH_FIRST_SEGMENT,
    CH_FLOOR_Z, HOLDING_TRAVEL, HOLDING_TYRE_FORCE, N_HOLDING,
};

/// The spectral path as a sweep evaluator: every scenario's expected metrics.
pub struct SpectralEvaluator;

impl Evaluator for SpectralEvaluator {
    fn backend(&self) -> Backend {
        Backend::Cpu
    }
    fn method(&self) -> Method {
        Method::Spectral
    }

    fn accepts(&self, plan: &Plan) -> Result<()> {
        if let Some(m) = plan.roads.measured() {
            return Err(Error::input(format!(
                "{}: --method spectral needs ISO 8608 random roads; the measured road {} runs on the time path",
                plan.file.origin, m.origin
            )));
        }
        if let Some(s) = plan.expansion.scenarios.iter().find(|s| s.events.is_some() || s.roughness.class().is_none()) {
            let events = s.events.as_ref().map_or("a flat road", |e| e.label.as_str());
            return Err(Error::input(format!(
                "{}: --method spectral needs a stationary random road; the road events ({events}) of scenario {} are \
                 transient and run on the time path",
                plan.file.origin, s.id
            )));
        }
        match plan.expansion.scenarios.iter().find_map(|s| s.varying_profile()) {
            Some(p) => Err(Error::input(format!(
                "{}: --method spectral needs a constant speed (a stationary input); the speed profile `{}` runs on \
                 the time path",
                plan.file.origin, p.name
            ))),
            None => Ok(()),
        }
    }

    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        self.accepts(plan)?;
        let welch = &plan.welch;
        per_response(
            plan,
            scenarios,
            |r| {
                let bands = sensitivity_bands(r.band());
                let powers = BandPowers::new(r, &bands, plan.file.file.msdv_total());
                (bands, powers)
            },
            |s, r, (bands, powers)| {
                let metrics = expected_metrics(plan, s, r, welch);
                let sensitivity = powers.shares(s, bands, r.band(), plan.file.file.solver.axes);
                progress.advance(plan.total_steps(s))?;
                Ok(ScenarioResult { scenario: s.clone(), metrics, sensitivity })
            },
        )
        .into_iter()
        .collect()
    }
}

/// Every scenario's expected metrics without the band shares: what a fit evaluates.
pub(crate) fn expected_rides(plan: &Plan, scenarios: &[&Scenario]) -> Vec<RideMetrics> {
    per_response(plan, scenarios, |_| (), |s, r, _| expected_metrics(plan, s, r, &plan.welch))
}

/// One response per (design point, speed), and per class where a suspension seat's friction
/// makes the linearised model depend on the road's amplitude (the class scale's bits, else 0);
/// seeds and ride lengths only scale it.
type ResponseKey = (usize, u64, u64);

fn response_key(plan: &Plan, s: &Scenario) -> ResponseKey {
    let friction = plan.expansion.design_points[s.design_point].params.seat.friction_suspension().is_some();
    (s.design_point, s.speed_kmh.to_bits(), if friction { class_scale(s).to_bits() } else { 0 })
}

/// `eval` of every scenario with its speed response and what `prepare` derived from that
/// response once, in scenario order. Responses are built in parallel, one per (design point,
/// speed), and dropped once their scenarios are done;
/// the road-input tables are shared by design points of one layout, the frequency grids and
/// weightings by all design points at one speed.
pub(crate) fn per_response<P, T: Send>(
    plan: &Plan,
    scenarios: &[&Scenario],
    prepare: impl Fn(&SpeedResponse) -> P + Sync,
    eval: impl Fn(&Scenario, &SpeedResponse, &P) -> T + Sync,
) -> Vec<T> {
    let file = &plan.file.file;
    let road_band = plan.file.road_band();
    let band_of_speed = |v: u64| road_band.at(f64::from_bits(v) / 3.6);
    let points = &plan.expansion.design_points;
    let welch = &plan.welch;
    let bins: Vec<f64> = (0..=plan.organs.top_bin(welch)).map(|k| welch.frequency(k)).collect();
    let mut groups: BTreeMap<ResponseKey, Vec<usize>> = BTreeMap::new();
    for (i, s) in scenarios.iter().enumerate() {
        groups.entry(response_key(plan, s)).or_default().push(i);
    }
    let mut used: Vec<(usize, SpatialBand)> = groups.keys().map(|&(p, v, _)| (p, band_of_speed(v))).collect();
    used.dedup();
    // One input table per distinct (layout, waviness, band), built from its first design point.
    let mut tables: Vec<(SurfaceLayout, f64, SpatialBand)> = Vec::new();
    let mut table_of: HashMap<(usize, u64), usize> = HashMap::new();
    for &(p, band) in &used {
        let layout = SurfaceLayout::new(&points[p].params, file.road.lines_per_footprint);
        let same =
            |(l, w, b): &(SurfaceLayout, f64, SpatialBand)| *l == layout && *w == points[p].waviness && *b == band;
        let i = tables.iter().position(same).unwrap_or_else(|| {
            tables.push((layout, points[p].waviness, band));
            tables.len() - 1
        });
        table_of.insert((p, band.lo_cpm.to_bits()), i);
    }
    // The coherence across the road, per distinct set of lines, waviness and band: a patch
    // length changes only the along-track factor.
    let mut lateral: Vec<(&SurfaceLayout, f64, SpatialBand)> = Vec::new();
    let lateral_of: Vec<usize> = tables
        .iter()
        .map(|(layout, w, band)| {
            lateral.iter().position(|(l, lw, lb)| l.same_lines(layout) && lw == w && lb == band).unwrap_or_else(|| {
                lateral.push((layout, *w, *band));
                lateral.len() - 1
            })
        })
        .collect();
    let coherence: Vec<Arc<TrackCoherence>> = lateral
        .par_iter()
        .map(|&(layout, w, band)| Arc::new(TrackCoherence::new(layout, file.solver.contact, band, w)))
        .collect();
    let inputs: Vec<WheelInputSpectrum> = tables
        .par_iter()
        .zip(&lateral_of)
        .map(|((layout, _, _), &c)| WheelInputSpectrum::with_coherence(layout.clone(), coherence[c].clone()))
        .collect();
    let input_of = |p: usize, v: u64| &inputs[table_of[&(p, band_of_speed(v).lo_cpm.to_bits())]];
    let mut speeds: Vec<u64> = groups.keys().map(|k| k.1).collect();
    speeds.sort_unstable();
    speeds.dedup();
    let grids: HashMap<u64, Arc<SpeedGrid>> =
        speeds.par_iter().map(|&v| (v, Arc::new(SpeedGrid::new(band_of_speed(v), f64::from_bits(v) / 3.6)))).collect();
    let axes = file.solver.axis_reading();
    // The design points whose model is the same on every road (all but friction seats').
    let mut modelled: Vec<usize> = groups.keys().filter(|k| k.2 == 0).map(|k| k.0).collect();
    modelled.dedup();
    let models: HashMap<usize, TrackModel> = modelled
        .par_iter()
        .map(|&p| {
            let layout = SurfaceLayout::new(&points[p].params, file.road.lines_per_footprint);
            (p, TrackModel::new(&points[p].params, &layout, axes))
        })
        .collect();
    let groups: Vec<(ResponseKey, Vec<usize>)> = groups.into_iter().collect();
    let mut out: Vec<(usize, T)> = groups
        .par_iter()
        .flat_map_iter(|&((p, speed, amplitude), ref members)| {
            let linearised;
            let model = match models.get(&p) {
                Some(model) => model,
                None => {
                    let layout = SurfaceLayout::new(&points[p].params, file.road.lines_per_footprint);
                    let (input, grid) = (input_of(p, speed), &grids[&speed]);
                    linearised =
                        linearised_seat(&points[p].params, &layout, axes, input, grid, f64::from_bits(amplitude));
                    &linearised
                }
            };
            let response = SpeedResponse::new(model, input_of(p, speed), grids[&speed].clone(), &bins);
            let prepared = prepare(&response);
            members.iter().map(|&i| (i, eval(scenarios[i], &response, &prepared))).collect::<Vec<_>>()
        })
        .collect();
    out.sort_unstable_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, t)| t).collect()
}

/// Variance factor of the squared angular-rate axes (x = α̇²g, y = β̇²h) over the Gaussian
/// formula: the time average of the square of a filtered χ² process varies more than that of
/// a Gaussian with its spectrum. The factor is the ratio for the unfiltered square of a
/// Gaussian, (κ − 1)/2 with κ = 15 its kurtosis: an upper estimate, since filtering moves the
/// process towards Gaussian.
pub(crate) const SQUARED_AXIS_VARIANCE_FACTOR: f64 = 7.0;

/// Variance factor of a Welch band power (Hann window, 50 % overlap) over the mean square of
/// the band-passed signal: the summed squared windows weight time by 1 − ½·sin²(2πt/N), whose
/// mean square over its squared mean is 0.59375/0.5625.
pub(crate) const WELCH_HANN_VARIANCE_FACTOR: f64 = 0.59375 / 0.5625;

/// The predicted standard deviation over road realisations (seeds) of each metric of each
/// scenario's ride, by metric name, from the output spectra of the linear model: what one
/// time-domain ride scatters about the expectation of [`SpectralEvaluator`]. Mean squares of
/// the linear channels are exact for a Gaussian road (see
/// [`SpeedResponse::mean_square_variance`]); the squared axes carry
/// [`SQUARED_AXIS_VARIANCE_FACTOR`], band powers [`WELCH_HANN_VARIANCE_FACTOR`]. A root of a
/// mean square m with variance V has standard deviation √V/(2√m).
pub fn predicted_spread(plan: &Plan, scenarios: &[&Scenario]) -> Vec<Vec<(String, f64)>> {
    per_response(plan, scenarios, |_| (), |s, r, _| ride_spread(plan, s, r))
}

/// A scenario's road PSD over the stored unit-roughness road's (NaN for a measured road,
/// which [`SpectralEvaluator`] refuses).
fn class_scale(s: &Scenario) -> f64 {
    s.roughness.class().map_or(f64::NAN, |c| c.gd_n0_m3() / REFERENCE_GD_N0_M3)
}

/// The expected mean square of axis `a` weighted by `w` on a road `scale` times the unit one.
fn axis_mean_square(r: &SpeedResponse, a: IsoAxis, w: Weighting, scale: f64) -> f64 {
    match r.linear_channel(a) {
        Some(ch) => scale * r.variance(ch, Some(w)),
        None => scale * scale * r.squared_variance(squared_channel(a), w),
    }
}

/// [`axis_mean_square`], that mean square's variance over a ride of `t_s`, and for a linear
/// axis its channel (whose cross-spectra give the joint variance of sums).
fn axis_moments(r: &SpeedResponse, a: IsoAxis, w: Weighting, scale: f64, t_s: f64) -> (f64, f64, Option<usize>) {
    let ms = axis_mean_square(r, a, w, scale);
    match r.linear_channel(a) {
        Some(ch) => (ms, scale * scale * r.mean_square_variance(&[(ch, Some(w), 1.0)], t_s, None), Some(ch)),
        None => {
            let var = SQUARED_AXIS_VARIANCE_FACTOR * r.squared_mean_square_variance(squared_channel(a), w, t_s);
            (ms, scale.powi(4) * var, None)
        }
    }
}

fn ride_spread(plan: &Plan, s: &Scenario, r: &SpeedResponse) -> Vec<(String, f64)> {
    let scale = class_scale(s);
    let t = s.duration_s();
    let root_sd = |ms: f64, var: f64| var.sqrt() / (2.0 * ms.sqrt());
    let mut out = Vec::new();
    // Comfort: every axis, and OVTV² = Σ k²·ms over the axes. The squared axes are ~10⁻³ of
    // the vertical ones: taken as independent in OVTV.
    let (mut ovtv_ms, mut ovtv_var) = (0.0, 0.0);
    let mut linear_terms = Vec::new();
    for &a in &SIMULATED_AXES {
        let w = a.weighting();
        let k2 = a.comfort_factor().powi(2);
        let (ms, var, channel) = axis_moments(r, a, w, scale, t);
        match channel {
            Some(ch) => linear_terms.push((ch, Some(w), k2)),
            None => ovtv_var += k2 * k2 * var,
        }
        ovtv_ms += k2 * ms;
        out.push((metric_name::aw(a, plan.file.file.solver.axes), root_sd(ms, var)));
    }
    ovtv_var += scale * scale * r.mean_square_variance(&linear_terms, t, None);
    out.push((metric_name::OVTV.to_string(), root_sd(ovtv_ms, ovtv_var)));
    // Motion sickness: MSDV² = T·ms per channel and T·Σ ms over the channels of the total
    // (the fore-aft one, a squared axis, independent of the rest as in OVTV).
    let total = plan.file.file.msdv_total();
    let (mut total_ms, mut total_var) = (0.0, 0.0);
    let mut linear_sick = Vec::new();
    let mut seat_z_sd = f64::NAN;
    for &a in &SICKNESS_AXES {
        let (ms, var, channel) = axis_moments(r, a, Weighting::Wf, scale, t);
        if total.includes(a) {
            total_ms += ms;
            match channel {
                Some(ch) => linear_sick.push((ch, Some(Weighting::Wf), 1.0)),
                None => total_var += var,
            }
        }
        let sd = t * root_sd(t * ms, var);
        if a == IsoAxis::SeatZ {
            seat_z_sd = sd;
        }
        out.push((metric_name::msdv(a, total.axes), sd));
    }
    total_var += scale * scale * r.mean_square_variance(&linear_sick, t, None);
    let total_sd = t * root_sd(t * total_ms, total_var);
    out.push((metric_name::MSDV.to_string(), total_sd));
    out.push((metric_name::MSI.to_string(), msi_pct(total_sd)));
    out.push((metric_name::MSI_ISO.to_string(), msi_pct(seat_z_sd)));
    // Segments and organ bands (the Welch bins of a band reach half a bin beyond its edges).
    for j in 0..N_SEG {
        let ch = (CH_FIRST_SEGMENT + j, None, 1.0);
        let ms = scale * r.variance(ch.0, None);
        out.push((metric_name::segment_rms(j), root_sd(ms, scale * scale * r.mean_square_variance(&[ch], t, None))));
    }
    let half_bin = 0.5 * plan.welch.resolution_hz();
    for o in &plan.organs.organ {
        let j = o.segment.index();
        let band = (o.band_hz[0] - half_bin, o.band_hz[1] + half_bin);
        let var = r.mean_square_variance(&[(CH_FIRST_SEGMENT + j, None, 1.0)], t, Some(band));
        out.push((metric_name::organ_band_power(&o.name), (WELCH_HANN_VARIANCE_FACTOR * scale * scale * var).sqrt()));
    }
    let floor = (CH_FLOOR_Z, Some(Weighting::Wk), 1.0);
    let floor_ms = scale * r.variance(floor.0, floor.1);
    out.push((AW_FLOOR_Z.into(), root_sd(floor_ms, scale * scale * r.mean_square_variance(&[floor], t, None))));
    out.extend(holding_spread(plan, s, r, scale));
    out
}

/// Which road wavelengths carry each metric at one (design point, speed), at unit roughness:
/// per band of [`sensitivity_bands`], each weighted axis's part of its mean square and MSDV²'s
/// (the Wf channels), on the ISO road continued below the generated band
/// ([`SpeedResponse::band_powers`]; the squared axes inside it only).
struct BandPowers {
    /// Per axis of [`SIMULATED_AXES`]: band parts, and whether it is a squared axis (∝ G_d²).
    axes: Vec<(Vec<f64>, bool)>,
    /// MSDV²'s parts: of its linear channels (∝ G_d), and of its squared one (∝ G_d²) where
    /// the total includes the fore-aft channel.
    msdv: (Vec<f64>, Option<Vec<f64>>),
}

impl BandPowers {
    fn new(r: &SpeedResponse, bands: &[(f64, f64)], total: MsdvTotal) -> Self {
        let squared_sick: Vec<(usize, Weighting)> = SICKNESS_AXES
            .iter()
            .filter(|a| total.includes(**a) && r.linear_channel(**a).is_none())
            .map(|a| (squared_channel(*a), Weighting::Wf))
            .collect();
        let squared: Vec<(usize, Weighting)> = SIMULATED_AXES
            .iter()
            .filter(|a| r.linear_channel(**a).is_none())
            .map(|a| (squared_channel(*a), a.weighting()))
            .chain(squared_sick.iter().copied())
            .collect();
        let mut squared_powers = r.squared_band_powers(&squared, bands).into_iter();
        let linear_sick: Vec<(usize, Option<Weighting>, f64)> = SICKNESS_AXES
            .iter()
            .filter(|a| total.includes(**a))
            .filter_map(|a| r.linear_channel(*a).map(|ch| (ch, Some(Weighting::Wf), 1.0)))
            .collect();
        // Every linear axis and the linear part of MSDV² in one pass, the MSDV last.
        let linear_axes: Vec<[(usize, Option<Weighting>, f64); 1]> = SIMULATED_AXES
            .iter()
            .filter_map(|&a| r.linear_channel(a).map(|ch| [(ch, Some(a.weighting()), 1.0)]))
            .collect();
        let sums: Vec<&[(usize, Option<Weighting>, f64)]> =
            linear_axes.iter().map(|t| t.as_slice()).chain([linear_sick.as_slice()]).collect();
        let mut linear_powers = r.band_powers(&sums, bands);
        let msdv_linear = linear_powers.pop().expect("the MSDV sum");
        let mut linear_powers = linear_powers.into_iter();
        let axes = SIMULATED_AXES
            .iter()
            .map(|&a| match r.linear_channel(a) {
                Some(_) => (linear_powers.next().expect("one per linear axis"), false),
                None => (squared_powers.next().expect("one per squared axis"), true),
            })
            .collect();
        let squared_msdv = squared_powers.reduce(|a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect());
        BandPowers { axes, msdv: (msdv_linear, squared_msdv) }
    }

    /// The shares of scenario `s`: every axis, OVTV² (Σ k²·aw², the linear axes ∝ G_d, the
    /// squared ones ∝ G_d²), MSDV².
    fn shares(&self, s: &Scenario, bands: &[(f64, f64)], road: SpatialBand, axes: AxisDefinition) -> Vec<BandShare> {
        let scale = class_scale(s);
        let mut out = Vec::new();
        let mut push = |metric: String, powers: &[f64]| {
            let total: f64 = powers.iter().sum();
            out.extend(bands.iter().zip(powers).map(|(&(lo, hi), p)| BandShare {
                metric: metric.clone(),
                band_lo_cpm: lo,
                band_hi_cpm: hi,
                in_road_band: lo >= road.lo_cpm,
                share: p / total,
            }));
        };
        let mut ovtv = vec![0.0; bands.len()];
        for (&a, (powers, squared)) in SIMULATED_AXES.iter().zip(&self.axes) {
            let weight = a.comfort_factor().powi(2) * if *squared { scale * scale } else { scale };
            ovtv.iter_mut().zip(powers).for_each(|(o, p)| *o += weight * p);
            push(metric_name::aw(a, axes), powers);
        }
        push(metric_name::OVTV.to_string(), &ovtv);
        let (linear, squared) = &self.msdv;
        let msdv: Vec<f64> = match squared {
            Some(sq) => linear.iter().zip(sq).map(|(l, q)| scale * l + scale * scale * q).collect(),
            None => linear.clone(),
        };
        push(metric_name::MSDV.to_string(), &msdv);
        out
    }
}

/// The squared channel of an x or y axis (0: x = α̇²g, 1: y = β̇²h).
fn squared_channel(axis: IsoAxis) -> usize {
    match axis {
        IsoAxis::SeatX | IsoAxis::BackX | IsoAxis::FeetX => 0,
        _ => 1,
    }
}

/// Expected ride metrics of scenario `s` from its speed response.
fn expected_metrics(plan: &Plan, s: &Scenario, r: &SpeedResponse, welch: &Welch) -> RideMetrics {
    let scale = class_scale(s);
    let t = s.duration_s();
    // VDV⁴ = 3σ⁴T holds for a Gaussian axis; the squared axes are not Gaussian: no VDV.
    let dose = |a: IsoAxis, variance: f64| DoseValues {
        rms: variance.sqrt(),
        vdv: if r.linear_channel(a).is_some() { (3.0 * variance * variance * t).powf(0.25) } else { f64::NAN },
        mtvv: f64::NAN,
        crest_factor: f64::NAN,
    };
    let axis = SIMULATED_AXES.iter().map(|&a| (a, dose(a, axis_mean_square(r, a, a.weighting(), scale)))).collect();
    let total = plan.file.file.msdv_total();
    let sick_variance: Vec<(IsoAxis, f64)> =
        SICKNESS_AXES.iter().map(|&a| (a, axis_mean_square(r, a, Weighting::Wf, scale))).collect();
    let msdv_axis = sick_variance.iter().map(|&(a, v)| (a, (v * t).sqrt())).collect();
    let sick_total: f64 = sick_variance.iter().filter(|(a, _)| total.includes(*a)).map(|(_, v)| v).sum();
    let sick_seat_z = sick_variance.iter().find(|(a, _)| *a == IsoAxis::SeatZ).map_or(f64::NAN, |(_, v)| *v);
    let dose_at = |tk: f64| DosePoint::new(tk, (sick_total * tk).sqrt(), (sick_seat_z * tk).sqrt());
    let ckpt = plan.file.file.output.checkpoint_s();
    let mut dose: Vec<DosePoint> =
        (1..).map(|k| k as f64 * ckpt).take_while(|&tk| tk <= t + 1e-9).map(dose_at).collect();
    if dose.last().is_none_or(|d| (d.t_s - t).abs() > 1e-9) {
        dose.push(dose_at(t));
    }
    let segment_rms: Vec<f64> = (0..N_SEG).map(|j| (scale * r.variance(CH_FIRST_SEGMENT + j, None)).sqrt()).collect();
    let psd: Vec<Vec<f64>> = (0..N_SEG).map(|j| r.organ_bins.iter().map(|b| scale * b[j]).collect()).collect();
    let organs = organ_exposures(&plan.organs, welch, &psd, &segment_rms);
    let spectra = plan
        .file
        .file
        .output
        .spectra
        .then(|| SegmentSpectra { resolution_hz: welch.resolution_hz(), psd_m2_s4_hz: psd });
    RideMetrics {
        spectra,
        holding: Some(expected_holding(plan, s, r, scale)),
        seat: Some(expected_seat(plan, s, r, scale)),
        ..RideMetrics::from_parts(t, axis, msdv_axis, total, segment_rms, organs, dose)
    }
}

/// The seat of scenario `s` on a road `scale` times the unit one: SEAT from the Wk-weighted
/// seat and floor, and a Gaussian travel against the end stops.
fn expected_seat(plan: &Plan, s: &Scenario, r: &SpeedResponse, scale: f64) -> SeatRide {
    let seat = &plan.expansion.design_points[s.design_point].params.seat;
    SeatRide::from_variances(
        axis_mean_square(r, IsoAxis::SeatZ, Weighting::Wk, scale),
        scale * r.variance(CH_FLOOR_Z, Some(Weighting::Wk)),
        scale * r.seat_travel_variance(),
        seat.suspension().map(|s| 0.5 * s.stroke),
    )
}

/// The unit-road variance of every road-holding output of a speed response ([`N_HOLDING`]).
fn holding_variances(r: &SpeedResponse) -> [f64; N_HOLDING] {
    std::array::from_fn(|i| r.holding_variance(i))
}

/// The road holding of scenario `s` on a road `scale` times the unit one: Gaussian tyre loads
/// and travels about the static state of its design point.
fn expected_holding(plan: &Plan, s: &Scenario, r: &SpeedResponse, scale: f64) -> RoadHolding {
    let vehicle = &plan.expansion.design_points[s.design_point].params.vehicle;
    let var = holding_variances(r);
    RoadHolding::from_variances(
        &std::array::from_fn(|w| scale * var[HOLDING_TYRE_FORCE + w]),
        &std::array::from_fn(|w| scale * var[HOLDING_TRAVEL + w]),
        &plan.expansion.design_points[s.design_point].statics.tyre_load_n,
        &std::array::from_fn(|w| vehicle.travel_limits_m(w)),
    )
}

/// The predicted spread of the road-holding RMS values: each axle's by the wheel whose mean
/// square is the larger (the two wheels of an axle differ little on an isotropic road).
fn holding_spread(plan: &Plan, s: &Scenario, r: &SpeedResponse, scale: f64) -> Vec<(String, f64)> {
    let t = s.duration_s();
    let static_load = &plan.expansion.design_points[s.design_point].statics.tyre_load_n;
    let var = holding_variances(r);
    let root_sd = |which: usize| {
        (scale * scale * r.holding_mean_square_variance(which, t)).sqrt() / (2.0 * (scale * var[which]).sqrt())
    };
    let mut out = Vec::new();
    for (a, axle) in AXLES.iter().enumerate() {
        // The axle's larger wheel of the outputs from `first` on.
        let larger = |first: usize| {
            let w = 2 * a + (var[first + 2 * a + 1] > var[first + 2 * a]) as usize;
            (first + w, w)
        };
        let (force, w) = larger(HOLDING_TYRE_FORCE);
        out.push((format!("tyre_load_rms_ratio_{axle}"), root_sd(force) / static_load[w]));
        out.push((format!("suspension_travel_rms_{axle}_m"), root_sd(larger(HOLDING_TRAVEL).0)));
    }
    out
}

/// Bisection stops when the bracket of c_eq is this fraction of its upper bound F/v0.
const EQUIVALENT_DAMPING_TOLERANCE: f64 = 1e-9;

/// The spectral model of design point `params` on a road `scale` times the unit one at the
/// grid's speed. A suspension seat's friction F·tanh(v/v0) on the relative velocity v is
/// replaced by the damper with the same expected force gradient for the Gaussian v the
/// linearised model itself gives, c_eq = E[∂F/∂v] (statistical linearisation: Roberts &
/// Spanos, Random Vibration and Statistical Linearization, 1990, ch. 5): a fixed point found by
/// bisection on [0, F/v0] (c_eq cannot exceed the slope at v = 0). The friction's effect
/// depends on the road's amplitude, so each roughness class has its own model.
pub(crate) fn linearised_seat(
    params: &Params,
    layout: &SurfaceLayout,
    axes: AxisReading,
    inputs: &WheelInputSpectrum,
    grid: &SpeedGrid,
    scale: f64,
) -> TrackModel {
    let Some(seat) = params.seat.friction_suspension() else {
        return TrackModel::new(params, layout, axes);
    };
    let with = |c_eq: f64| {
        let mut p = params.clone();
        p.seat.suspension.damping += c_eq;
        TrackModel::new(&p, layout, axes)
    };
    // The gap c − c_eq(σ(c)) is negative at 0 and not negative at F/v0.
    let gap = |c: f64| {
        let sd = (scale * with(c).seat_rate_variance(inputs, grid)).sqrt();
        c - equivalent_damping(seat.friction, seat.friction_velocity, sd)
    };
    let (mut lo, mut hi) = (0.0, seat.friction / seat.friction_velocity);
    let tolerance = EQUIVALENT_DAMPING_TOLERANCE * hi;
    while hi - lo > tolerance {
        let mid = 0.5 * (lo + hi);
        if gap(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    with(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every metric of a short spectral sweep with the parameter overrides `params_toml`.
    fn spectral_metrics(params_toml: &str) -> Vec<Vec<(String, f64)>> {
        let dir = tempfile::tempdir().unwrap();
        let dir = dir.path();
        std::fs::write(dir.join("params.toml"), params_toml).unwrap();
        let text = "params = \"params.toml\"\n[sweep]\nclasses = [\"B\", \"D\"]\nspeeds_kmh = [30, 90]\n\
                    durations_s = [60]\nseeds = [1]\n[solver]\ndt_s = 1e-7\ncontact = \"footprint\"\n";
        let file = crate::scenario::Scenarios::parse(text, "seat test", dir).unwrap();
        let plan = Plan::new(file, None, None).unwrap();
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
        expected_rides(&plan, &scenarios).iter().map(|r| r.named_values()).collect()
    }

    /// A suspension seat made stiff and light, without friction, tends to the rigid seat:
    /// the worst relative difference over every metric but the seat's travel (and Gaussian tail
    /// probabilities below 10⁻¹²) falls as the seat stiffens, from the cushion's series
    /// compliance k_cushion/k_seat ≈ 10⁻² at 10⁷ N/m to 1.6·10⁻⁴ at 10⁹ N/m and 0.01 kg. Stiffer
    /// or lighter seats do not get closer: the pole–residue form loses digits once the frame's
    /// pole is 10⁵ times the body's (ω² = k/m ≈ 10¹¹ s⁻²).
    #[test]
    fn stiff_light_suspension_seat_tends_to_the_rigid_seat() {
        let rigid = spectral_metrics("");
        let worst_against_rigid = |mass: f64, stiffness: f64| {
            let params = format!(
                "[seat]\nkind = \"suspension\"\n[seat.suspension]\nmass = {mass:e}\nstiffness = {stiffness:e}\n\
                 damping = 0.0\nfriction = 0.0\n"
            );
            let stiff = spectral_metrics(&params);
            let mut worst = (0.0, String::new());
            for ((name, a), (other, b)) in rigid.iter().flatten().zip(stiff.iter().flatten()) {
                assert_eq!(name, other);
                if name.starts_with("seat_travel")
                    || name.starts_with("seat_end_stop")
                    || a.is_nan()
                    || a.abs() <= 1e-12
                {
                    continue;
                }
                let err = (a - b).abs() / a.abs();
                if err > worst.0 {
                    worst = (err, name.clone());
                }
            }
            eprintln!("seat of {mass} kg, {stiffness:e} N/m against the rigid seat: worst {worst:?}");
            worst.0
        };
        let (soft, stiff) = (worst_against_rigid(1e-2, 1e7), worst_against_rigid(1e-2, 1e9));
        assert!(stiff < 3e-4, "{stiff}");
        assert!(soft > 30.0 * stiff, "{soft} vs {stiff}: no convergence");
    }
}
