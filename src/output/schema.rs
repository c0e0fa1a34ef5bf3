//! The dataset's four tables, one row builder each. Units are in the column names.

use std::collections::BTreeMap;

use super::columns as column;
use super::table::{Table, Values};
use crate::metrics::axes::AxisDefinition;
use crate::metrics::comfort::{IsoAxis, MeasurementPoint};
use crate::metrics::exposure::DailyExposure;
use crate::metrics::holding::RoadHolding;
use crate::metrics::ride::RideMetrics;
use crate::metrics::ride::{metric_name, SICKNESS_AXES, SIMULATED_AXES};
use crate::metrics::seat::SeatRide;
use crate::model::params::SEGMENTS;
use crate::model::Nonlinearity;
use crate::road::iri::expected_iri_m_km;
use crate::road::measured::MeasuredProfile;
use crate::road::{RoadBand, RoughnessClass};
use crate::scenario::{Backend, BandShare, DesignPoint, Method, ScenarioResult};

/// What every row of a run shares.
pub(crate) struct RunColumns<'a> {
    pub(crate) dt_s: f64,
    pub(crate) contact: &'a str,
    pub(crate) backend: Backend,
    pub(crate) method: Method,
    pub(crate) factor_paths: &'a [String],
    pub(crate) design_points: &'a [DesignPoint],
    /// How each ride's generated road band is chosen.
    pub(crate) road_band: RoadBand,
    /// The measured road of a `[road] profile` sweep.
    pub(crate) measured: Option<&'a MeasuredProfile>,
    /// The axes' definition (it names the rotations' units).
    pub(crate) axes: AxisDefinition,
}

/// The column name of a design factor: `factor_` + the parameter path with dots as
/// underscores (and a pattern's `*` as `all`).
pub(crate) fn factor_column(path: &str) -> String {
    format!("factor_{}", path.replace('.', "_").replace('*', "all"))
}

fn float(results: &[ScenarioResult], f: impl Fn(&ScenarioResult) -> f64) -> Values {
    Values::Float(results.iter().map(|r| Some(f(r)).filter(|v| v.is_finite())).collect())
}

fn category(results: &[ScenarioResult], f: impl Fn(&ScenarioResult) -> String) -> Values {
    Values::Category(results.iter().map(f).collect())
}

/// `scenarios`: one row per scenario, inputs then metrics.
pub(crate) fn scenarios_table(results: &[ScenarioResult], run: &RunColumns) -> Table {
    let mut t = Table::default();
    push_inputs(&mut t, results, run);
    push_metrics(&mut t, results, run.axes);
    t
}

/// The scenario's inputs: road, speed, ride, design point, and how it was run.
fn push_inputs(t: &mut Table, results: &[ScenarioResult], run: &RunColumns) {
    t.push(column::SCENARIO_ID, Values::Int(results.iter().map(|r| r.scenario.id as i64).collect()));
    t.push("scenario_key", Values::Text(results.iter().map(|r| r.scenario.key()).collect()));
    t.push(column::ROUGHNESS_CLASS, category(results, |r| r.scenario.roughness.to_string()));
    let class = |r: &ScenarioResult| r.scenario.roughness.class();
    t.push(
        column::CLASS_INDEX,
        Values::NullableInt(results.iter().map(|r| class(r).map(|c| c.index() as i64)).collect()),
    );
    // A measured road's own: its fitted G_d(n0) and its IRI.
    let measured = |r: &ScenarioResult| if class(r).is_some() { None } else { run.measured };
    t.push(
        "gd_n0_m3",
        float(results, |r| class(r).map_or_else(|| measured(r).map_or(f64::NAN, |m| m.gd_n0_m3), |c| c.gd_n0_m3())),
    );
    let waviness = |r: &ScenarioResult| run.design_points[r.scenario.design_point].waviness;
    t.push("waviness", float(results, waviness));
    // One integral per (class, waviness), not per row.
    let band = |r: &ScenarioResult| run.road_band.at(r.scenario.top_speed_m_s());
    let iri_key = |r: &ScenarioResult, c: RoughnessClass| (c, waviness(r).to_bits(), band(r).lo_cpm.to_bits());
    let mut iri: BTreeMap<(RoughnessClass, u64, u64), f64> = BTreeMap::new();
    for r in results {
        if let Some(c) = class(r) {
            iri.entry(iri_key(r, c)).or_insert_with(|| expected_iri_m_km(c.gd_n0_m3(), waviness(r), band(r)));
        }
    }
    t.push("expected_iri_m_km", float(results, |r| class(r).map_or(f64::NAN, |c| iri[&iri_key(r, c)])));
    t.push("road_band_lo_cpm", float(results, |r| if class(r).is_some() { band(r).lo_cpm } else { f64::NAN }));
    t.push("measured_iri_m_km", float(results, |r| measured(r).map_or(f64::NAN, |m| m.iri_m_km)));
    t.push(column::SPEED_KMH, float(results, |r| r.scenario.speed_kmh));
    t.push(
        "profile",
        Values::NullableCategory(results.iter().map(|r| r.scenario.profile.as_ref().map(|p| p.name.clone())).collect()),
    );
    t.push(
        "road_events",
        Values::NullableCategory(results.iter().map(|r| r.scenario.events.as_ref().map(|e| e.label.clone())).collect()),
    );
    t.push("mean_speed_kmh", float(results, |r| r.scenario.mean_speed_kmh()));
    t.push(column::RIDE_KIND, category(results, |r| r.scenario.ride.kind().to_string()));
    t.push(column::DURATION_S, float(results, |r| r.scenario.duration_s()));
    t.push(column::DISTANCE_M, float(results, |r| r.scenario.distance_m()));
    t.push(column::SEED, Values::Int(results.iter().map(|r| r.scenario.seed as i64).collect()));
    t.push(column::DESIGN_POINT, Values::Int(results.iter().map(|r| r.scenario.design_point as i64).collect()));
    for (i, path) in run.factor_paths.iter().enumerate() {
        t.push(factor_column(path), float(results, |r| run.design_points[r.scenario.design_point].values[i]));
    }
    // A `sobol` design's rows: sample j of matrix A, B, AB or BA (with the factor swapped in).
    let role = |r: &ScenarioResult| run.design_points[r.scenario.design_point].sobol;
    t.push(
        column::SOBOL_SAMPLE,
        Values::NullableInt(results.iter().map(|r| role(r).map(|s| s.sample as i64)).collect()),
    );
    t.push(
        "sobol_matrix",
        Values::NullableCategory(results.iter().map(|r| role(r).map(|s| s.matrix.name().to_string())).collect()),
    );
    t.push(
        "sobol_factor",
        Values::NullableCategory(
            results
                .iter()
                .map(|r| role(r).and_then(|s| s.matrix.factor()).map(|i| run.factor_paths[i].clone()))
                .collect(),
        ),
    );
    t.push("dt_s", float(results, |_| run.dt_s));
    t.push("contact", category(results, |_| run.contact.to_string()));
    // The spectral path is the linear model whatever its sweep asks of the time paths.
    let forces = |r: &ScenarioResult| {
        let point = &run.design_points[r.scenario.design_point];
        if run.method == Method::Spectral {
            Nonlinearity::LINEAR
        } else {
            point.nonlinearity
        }
    };
    t.push(column::TYRE_CONTACT, category(results, |r| forces(r).tyre_contact.name().to_string()));
    t.push(column::BUMP_STOPS, Values::Bool(results.iter().map(|r| forces(r).bump_stops).collect()));
    t.push(
        column::SEAT_KIND,
        category(results, |r| run.design_points[r.scenario.design_point].params.seat.kind.name().to_string()),
    );
    t.push("backend", category(results, |_| run.backend.name().to_string()));
    t.push("method", category(results, |_| run.method.name().to_string()));
}

/// The ride's metrics: comfort, sickness, doses, spinal dose, daily exposure, road holding.
fn push_metrics(t: &mut Table, results: &[ScenarioResult], axes: AxisDefinition) {
    for point in MeasurementPoint::ALL {
        t.push(
            format!("pvtv_{}_m_s2", point.name()),
            float(results, |r| {
                r.metrics.point_vtv_m_s2.iter().find(|(p, _)| *p == point).map_or(f64::NAN, |(_, v)| *v)
            }),
        );
    }
    t.push(column::OVTV, float(results, |r| r.metrics.ovtv_m_s2));
    t.push("comfort_level", category(results, |r| r.metrics.comfort_level.name().to_string()));
    t.push(column::MSDV, float(results, |r| r.metrics.msdv_m_s15));
    t.push(column::MSI, float(results, |r| r.metrics.msi_pct));
    t.push(column::MSI_ISO, float(results, |r| r.metrics.msi_iso_pct));
    for axis in SIMULATED_AXES {
        t.push(metric_name::aw(axis, axes), float(results, |r| axis_value(&r.metrics, axis, |d| d.rms)));
    }
    let seat_z = IsoAxis::SeatZ;
    t.push("vdv_seat_z_m_s175", float(results, |r| axis_value(&r.metrics, seat_z, |d| d.vdv)));
    t.push("mtvv_seat_z_m_s2", float(results, |r| axis_value(&r.metrics, seat_z, |d| d.mtvv)));
    t.push("crest_factor_seat_z", float(results, |r| axis_value(&r.metrics, seat_z, |d| d.crest_factor)));
    for axis in [IsoAxis::SeatX, IsoAxis::SeatY] {
        t.push(format!("vdv_{}_m_s175", axis.name()), float(results, |r| axis_value(&r.metrics, axis, |d| d.vdv)));
    }
    t.push("dz_m_s2", float(results, |r| r.metrics.spinal.dz_m_s2));
    t.push("dzd_8h_m_s2", float(results, |r| r.metrics.spinal.dzd_8h_m_s2));
    t.push("sd_mpa", float(results, |r| r.metrics.spinal.sd_mpa));
    t.push("spine_r_factor", float(results, |r| r.metrics.spinal.r_factor));
    t.push("spine_injury_probability", float(results, |r| r.metrics.spinal.injury_probability));
    let exposure = |f: fn(&DailyExposure) -> f64| float(results, move |r| f(&r.metrics.daily_exposure()));
    t.push(column::A8, exposure(|e| e.a8_m_s2));
    t.push("hours_to_eav_h", exposure(|e| e.hours_to_eav_h));
    t.push("hours_to_elv_h", exposure(|e| e.hours_to_elv_h));
    t.push(column::VDV_8H, exposure(|e| e.vdv_8h_m_s175));
    t.push("hours_to_vdv_eav_h", exposure(|e| e.hours_to_vdv_eav_h));
    t.push("hours_to_vdv_elv_h", exposure(|e| e.hours_to_vdv_elv_h));
    for (i, axis) in SICKNESS_AXES.iter().enumerate() {
        t.push(metric_name::msdv(*axis, axes), float(results, |r| r.metrics.msdv_axis[i].1));
    }
    push_named(t, RoadHolding::names(), results.iter().map(|r| RoadHolding::named(r.metrics.holding.as_ref())));
    push_named(t, SeatRide::names(), results.iter().map(|r| SeatRide::named(r.metrics.seat.as_ref())));
}

/// One float column per name of `names` from each result's named values (`rows`, in the
/// names' order), null where a value is not finite.
fn push_named(t: &mut Table, names: Vec<String>, rows: impl Iterator<Item = Vec<(String, f64)>>) {
    let rows: Vec<Vec<(String, f64)>> = rows.collect();
    for (i, name) in names.into_iter().enumerate() {
        t.push(name, Values::Float(rows.iter().map(|row| Some(row[i].1).filter(|v| v.is_finite())).collect()));
    }
}

fn axis_value(m: &RideMetrics, axis: IsoAxis, f: impl Fn(&crate::metrics::dose::DoseValues) -> f64) -> f64 {
    m.axis_dose(axis).map_or(f64::NAN, f)
}

/// `organs`: one row per scenario × organ.
pub(crate) fn organs_table(results: &[ScenarioResult]) -> Table {
    let rows: Vec<(i64, &crate::metrics::organs::OrganExposure)> =
        results.iter().flat_map(|r| r.metrics.organs.iter().map(move |o| (r.scenario.id as i64, o))).collect();
    let f = |g: &dyn Fn(&crate::metrics::organs::OrganExposure) -> f64| {
        Values::Float(rows.iter().map(|(_, o)| Some(g(o)).filter(|v| v.is_finite())).collect())
    };
    let mut t = Table::default();
    t.push(column::SCENARIO_ID, Values::Int(rows.iter().map(|(id, _)| *id).collect()));
    t.push(column::ORGAN, Values::Category(rows.iter().map(|(_, o)| o.organ.to_string()).collect()));
    t.push(column::SEGMENT, Values::Category(rows.iter().map(|(_, o)| o.segment.to_string()).collect()));
    t.push(column::BAND_LO_HZ, f(&|o| o.band_lo_hz));
    t.push(column::BAND_HI_HZ, f(&|o| o.band_hi_hz));
    t.push(column::PEAK_FREQ_HZ, f(&|o| o.peak_freq_hz));
    t.push(column::PEAK_PSD, f(&|o| o.peak_psd_m2_s4_hz));
    t.push(column::PEAK_AT_BAND_EDGE, Values::Bool(rows.iter().map(|(_, o)| o.peak_at_band_edge).collect()));
    t.push("band_power_m2_s4", f(&|o| o.band_power_m2_s4));
    t.push("rms_m_s2", f(&|o| o.rms_m_s2));
    t
}

/// `dose`: one row per scenario × checkpoint.
pub(crate) fn dose_table(results: &[ScenarioResult]) -> Table {
    let rows: Vec<(i64, &crate::metrics::ride::DosePoint)> =
        results.iter().flat_map(|r| r.metrics.dose.iter().map(move |d| (r.scenario.id as i64, d))).collect();
    let mut t = Table::default();
    t.push(column::SCENARIO_ID, Values::Int(rows.iter().map(|(id, _)| *id).collect()));
    t.push(column::T_S, Values::Float(rows.iter().map(|(_, d)| Some(d.t_s)).collect()));
    t.push(column::MSDV, Values::Float(rows.iter().map(|(_, d)| Some(d.msdv_m_s15)).collect()));
    t.push(column::MSI, Values::Float(rows.iter().map(|(_, d)| Some(d.msi_pct)).collect()));
    t.push("msdv_seat_z_m_s15", Values::Float(rows.iter().map(|(_, d)| Some(d.msdv_seat_z_m_s15)).collect()));
    t.push(column::MSI_ISO, Values::Float(rows.iter().map(|(_, d)| Some(d.msi_iso_pct)).collect()));
    t
}

/// `sensitivity`: one row per scenario × metric × band of road spatial frequency (the
/// spectral path; no rows from the time path).
pub(crate) fn sensitivity_table(results: &[ScenarioResult]) -> Table {
    let rows: Vec<(i64, &BandShare)> =
        results.iter().flat_map(|r| r.sensitivity.iter().map(move |b| (r.scenario.id as i64, b))).collect();
    let f = |g: &dyn Fn(&BandShare) -> f64| Values::Float(rows.iter().map(|(_, b)| Some(g(b))).collect());
    let mut t = Table::default();
    t.push(column::SCENARIO_ID, Values::Int(rows.iter().map(|(id, _)| *id).collect()));
    t.push(column::METRIC, Values::Category(rows.iter().map(|(_, b)| b.metric.clone()).collect()));
    t.push(column::BAND_LO_CPM, f(&|b| b.band_lo_cpm));
    t.push(column::BAND_HI_CPM, f(&|b| b.band_hi_cpm));
    t.push(column::IN_ROAD_BAND, Values::Bool(rows.iter().map(|(_, b)| b.in_road_band).collect()));
    t.push(column::SHARE, f(&|b| b.share));
    t
}

/// `spectra`: one row per scenario × segment × PSD bin, when `[output] spectra = true`
/// (no rows otherwise).
pub(crate) fn spectra_table(results: &[ScenarioResult]) -> Table {
    let mut ids = Vec::new();
    let mut segments = Vec::new();
    let mut freq = Vec::new();
    let mut psd = Vec::new();
    for r in results {
        let Some(s) = &r.metrics.spectra else { continue };
        for (segment, bins) in SEGMENTS.iter().zip(&s.psd_m2_s4_hz) {
            for (k, &p) in bins.iter().enumerate() {
                ids.push(r.scenario.id as i64);
                segments.push(segment.to_string());
                freq.push(Some(k as f64 * s.resolution_hz));
                psd.push(Some(p));
            }
        }
    }
    let mut t = Table::default();
    t.push(column::SCENARIO_ID, Values::Int(ids));
    t.push(column::SEGMENT, Values::Category(segments));
    t.push(column::FREQ_HZ, Values::Float(freq));
    t.push(column::PSD, Values::Float(psd));
    t
}

/// The dataset's tables, each a folder of Parquet parts named after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DatasetTable {
    /// One row per ride: its inputs and its metrics.
    Scenarios,
    /// One row per ride and organ: PSD peaks in the organ's band.
    Organs,
    /// One row per ride and checkpoint: MSDV and MSI against riding time.
    Dose,
    /// One row per ride, metric and road band: the band's share of the metric.
    Sensitivity,
    /// Segment PSDs, where a scenario file keeps them.
    Spectra,
}

impl DatasetTable {
    /// Every table, in the order the dataset lists them.
    pub const ALL: [DatasetTable; 5] = [Self::Scenarios, Self::Organs, Self::Dose, Self::Sensitivity, Self::Spectra];

    /// The table's folder and file-name prefix.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scenarios => "scenarios",
            Self::Organs => "organs",
            Self::Dose => "dose",
            Self::Sensitivity => "sensitivity",
            Self::Spectra => "spectra",
        }
    }

    /// This table of a part's results (with no results: its empty table, full schema).
    pub(crate) fn of(self, results: &[ScenarioResult], run: &RunColumns) -> Table {
        match self {
            Self::Scenarios => scenarios_table(results, run),
            Self::Organs => organs_table(results),
            Self::Dose => dose_table(results),
            Self::Sensitivity => sensitivity_table(results),
            Self::Spectra => spectra_table(results),
        }
    }
}

impl std::fmt::Display for DatasetTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
