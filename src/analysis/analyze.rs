//! `analyze`: read a complete dataset and derive the paper's results from it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use serde::Serialize;

use super::holding::{write_holding, RoadHoldingAnalysis};
use super::nonlinear::LinearModelEffect;
use super::population::Population;
use super::series::RideSeries;
use super::stats::{
    confounded_pairs, linear_fit, partial_correlations, proportional_fit, speed_crossing, varies, PartialCorrelation,
};
use crate::error::{Error, Result};
use crate::metrics::comfort::{ComfortLevel, COMFORT_THRESHOLDS_M_S2};
use crate::metrics::exposure::DailyExposure;
use crate::metrics::seat::SEAT_FACTOR;
use crate::output::columns as column;
use crate::output::dataset::{Dataset, Manifest};
use crate::output::schema::DatasetTable;
use crate::output::table::{column_f64, column_str, make_durable, read_parquet, write_table, Table, Values};
use crate::scenario::file::Design;
use crate::scenario::{Method, Shard, SpeedKey};

/// MSI levels (%) whose riding time is reported: onset (1 %) to the ISO limit (30 %).
pub const MSI_LEVELS_PCT: [f64; 4] = [1.0, 10.0, 20.0, 30.0];

/// The speed at which one class's mean OVTV reaches one ISO 2631-1 Annex C comfort level.
#[derive(Debug, Clone, Serialize)]
pub struct CriticalSpeed {
    pub(crate) roughness_class: String,
    /// The comfort level that starts at this threshold.
    pub(crate) level: String,
    /// The level's lower bound on the OVTV (m/s²).
    pub threshold_m_s2: f64,
    /// Speed (km/h) where the mean OVTV over the class's rides reaches the threshold; None
    /// when it is not reached within the swept speeds (or already exceeded at the lowest).
    pub speed_kmh: Option<f64>,
    pub(crate) note: String,
}

/// Which MSI `analyze` and `report` work with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MsiKind {
    /// ISO 2631-1 Annex D: K_m·MSDV of the seat's vertical axis (`msi_iso_pct`).
    #[default]
    Iso,
    /// The source paper's: K_m times the root-sum-of-squares of its five channels (`msi_pct`).
    Paper,
}

impl MsiKind {
    /// The column of `scenarios` and `dose` that holds it.
    pub(crate) fn column(self) -> &'static str {
        match self {
            MsiKind::Iso => column::MSI_ISO,
            MsiKind::Paper => column::MSI,
        }
    }

    /// The MSDV it is K_m times.
    pub(crate) fn msdv_column(self) -> &'static str {
        match self {
            MsiKind::Iso => "msdv_seat_z_m_s15",
            MsiKind::Paper => column::MSDV,
        }
    }

    /// Its short name on an axis.
    pub(crate) fn label(self) -> &'static str {
        match self {
            MsiKind::Iso => "MSI, ISO 2631-1",
            MsiKind::Paper => "MSI, paper's total",
        }
    }

    /// What it is, for a caption or a heading.
    pub(crate) fn description(self) -> &'static str {
        match self {
            MsiKind::Iso => "ISO 2631-1 Annex D: MSI = MSDV_z/3 of the seat's vertical axis",
            MsiKind::Paper => {
                "the source paper's: MSI = MSDV/3 of the root-sum-of-squares of seat z, back z, feet z, seat rx and ry"
            }
        }
    }
}

/// MSI against riding time for one class and speed: the law of a dose, MSI(t) = c·√t
/// (MSDV² is an integral over time, so on a stationary ride it grows in proportion to t),
/// fitted to the dose checkpoints; and beside it the source paper's straight line with an
/// intercept (its Table 4), which extrapolates wrongly.
#[derive(Debug, Clone, Serialize)]
pub struct MsiTimeFit {
    /// The roughness class of the rides fitted.
    pub roughness_class: String,
    /// Their speed (km/h).
    pub speed_kmh: f64,
    /// c of MSI = c·√t (% per √s).
    pub coefficient_pct_per_sqrt_s: f64,
    /// R² of the √t law (1 − residual over the variance about the mean).
    pub r2: f64,
    pub(crate) n: usize,
    /// Riding time (s) at which the √t law reaches MSI = 1, 10, 20, 30 %.
    pub time_to_msi_s: Vec<(f64, Option<f64>)>,
    /// Slope of the paper's straight line MSI = slope·t + intercept (% per s).
    pub linear_slope_pct_per_s: f64,
    /// Its intercept (%).
    pub linear_intercept_pct: f64,
    /// R² of the straight line.
    pub linear_r2: f64,
    /// Riding time (s) at which the paper's straight line reaches each level.
    pub linear_time_to_msi_s: Vec<(f64, Option<f64>)>,
    /// Longest riding time in the data (s): times beyond it are extrapolations.
    pub(crate) max_time_s: f64,
    /// No ride of the group drives a speed profile or road events. Where one does, the dose
    /// does not grow as √t along the ride: c is the law that best matches its checkpoints,
    /// and times beyond the ride assume it repeats as it was.
    pub stationary: bool,
}

impl MsiTimeFit {
    /// Fit both laws to the checkpoints (t_s, MSI %); None with fewer than two distinct times.
    pub(crate) fn of(
        roughness_class: String,
        speed_kmh: f64,
        t: &[f64],
        msi: &[f64],
        stationary: bool,
    ) -> Option<Self> {
        let mut distinct = t.to_vec();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup();
        if distinct.len() < 2 {
            return None;
        }
        let root_t: Vec<f64> = t.iter().map(|v| v.sqrt()).collect();
        let law = proportional_fit(&root_t, msi)?;
        let line = linear_fit(t, msi)?;
        let c = law.slope;
        Some(MsiTimeFit {
            roughness_class,
            speed_kmh,
            coefficient_pct_per_sqrt_s: c,
            r2: law.r2,
            n: law.n,
            time_to_msi_s: MSI_LEVELS_PCT.map(|l| (l, (c > 0.0).then(|| (l / c).powi(2)))).to_vec(),
            linear_slope_pct_per_s: line.slope,
            linear_intercept_pct: line.intercept,
            linear_r2: line.r2,
            linear_time_to_msi_s: MSI_LEVELS_PCT
                .map(|l| (l, Some((l - line.intercept) / line.slope).filter(|t| line.slope > 0.0 && *t >= 0.0)))
                .to_vec(),
            max_time_s: distinct.last().copied().unwrap_or(0.0),
            stationary,
        })
    }
}

/// Which road wavelengths carry a metric, per class and speed (spectral datasets).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct WavelengthShare {
    pub(crate) roughness_class: String,
    pub(crate) speed_kmh: f64,
    pub(crate) metric: String,
    /// The band of road spatial frequency with the largest mean share (cycles/m).
    pub(crate) top_band_cpm: [f64; 2],
    pub(crate) top_share: f64,
    /// Mean share below the generated band's lower edge: what a time-domain sweep misses.
    pub(crate) below_band_share: f64,
}

/// A working day on the rides of one class and speed (Directive 2002/44/EC, seated worker),
/// spread evenly over them: A(8)² and VDV⁴ are the means of the rides'.
#[derive(Debug, Clone, Serialize)]
pub struct ExposureDay {
    /// The roughness class of the day's rides.
    pub roughness_class: String,
    /// Their speed (km/h).
    pub speed_kmh: f64,
    pub(crate) rides: usize,
    /// A(8), VDV and the Directive's action and limit values for the day.
    pub exposure: DailyExposure,
}

/// The metrics whose wavelengths `analyze` reports.
pub(crate) const WAVELENGTH_METRICS: [&str; 2] = [column::OVTV, column::MSDV];

/// What `analyze` finds in a dataset: partial correlations, critical speeds, MSI against time,
/// road wavelengths, daily exposure, road holding and the model's linearity.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    pub(crate) rows: usize,
    pub(crate) method: Method,
    /// The MSI of the responses and of `msi_time`.
    pub(crate) msi: MsiKind,
    /// Partial correlation of each response with each factor, the others held out.
    pub partial_correlations: Vec<PartialCorrelation>,
    /// The same of the logs of the (positive) responses against ln speed, ln riding time, the
    /// class index (∝ ln G_d) and the other factors: slopes are elasticities, and a response
    /// that multiplies its factors' effects is linear here.
    pub(crate) log_partial_correlations: Vec<PartialCorrelation>,
    /// Factor pairs the design moves together (|r| ≥ [`CONFOUNDED_R`]), raw or as logs.
    pub(crate) confounded: Vec<(String, String, f64)>,
    /// Whether a design drew the factors at random (lhs, sobol); otherwise they are set by a
    /// grid and p-values only describe.
    pub(crate) sampled_design: bool,
    /// Critical speeds of each class at each ISO 2631-1 comfort level.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// MSI against riding time for each class and speed.
    pub msi_time: Vec<MsiTimeFit>,
    pub(crate) wavelengths: Vec<WavelengthShare>,
    /// Empty for datasets written before the exposure columns.
    pub daily_exposure: Vec<ExposureDay>,
    /// Tyre loads, suspension travel and where the linear model holds (None for datasets
    /// written before the road-holding metrics).
    pub(crate) road_holding: Option<RoadHoldingAnalysis>,
    /// The default forces against the linear model on the same rides, where the dataset holds
    /// both.
    pub(crate) linear_model_effect: Option<LinearModelEffect>,
    /// Percentiles over the design points and, for a `sobol` design, Sobol' indices.
    pub(crate) population: Population,
}

/// The road-holding responses of the partial correlations.
pub(super) const HOLDING_RESPONSES: [&str; 4] = [
    "tyre_load_rms_ratio_front",
    "tyre_load_rms_ratio_rear",
    "suspension_travel_rms_front_m",
    "suspension_travel_rms_rear_m",
];

/// Read one table of a dataset: all its parts, in shard order.
pub(crate) fn read_table(dataset: &Dataset, table: DatasetTable, shards: u32) -> Result<Vec<RecordBatch>> {
    Ok(read_table_with_schema(dataset, table, shards)?.1)
}

/// [`read_table`] with the table's schema (that of its first part: a table with no rows has one).
pub(crate) fn read_table_with_schema(
    dataset: &Dataset,
    table: DatasetTable,
    shards: u32,
) -> Result<(SchemaRef, Vec<RecordBatch>)> {
    let mut schema = None;
    let mut out = Vec::new();
    for index in 0..shards {
        let (part_schema, batches) = read_parquet(&dataset.part_path(table, Shard { index, count: shards }))?;
        schema.get_or_insert(part_schema);
        out.extend(batches);
    }
    Ok((schema.ok_or_else(|| Error::input("a dataset with no shard"))?, out))
}

/// Check completeness (naming missing shards) and gather the shard records into the manifest
/// read (in memory: nothing is written to the dataset, which may be read-only).
pub(crate) fn open_complete(dir: &Path) -> Result<(Dataset, Manifest)> {
    let dataset = Dataset::new(dir);
    let mut manifest = dataset.read_manifest()?;
    let missing = dataset.incomplete_shards(manifest.shard_count);
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(|(s, why)| format!("{s} ({why})")).collect();
        return Err(Error::input(format!(
            "{}: incomplete dataset, {} of {} shard(s) missing: {}; run them (`ridesweep run … --shard I/N`) and analyze again",
            dir.display(),
            missing.len(),
            manifest.shard_count,
            list.join(", ")
        )));
    }
    for index in 0..manifest.shard_count {
        let shard = Shard { index, count: manifest.shard_count };
        manifest.shards.insert(shard.to_string(), dataset.read_record(shard)?);
    }
    Ok((dataset, manifest))
}

/// The tables `analyze` reads (not the segment spectra).
pub(crate) const ANALYZED_TABLES: [DatasetTable; 4] =
    [DatasetTable::Scenarios, DatasetTable::Organs, DatasetTable::Dose, DatasetTable::Sensitivity];

/// Every table of `names`, each with all its parts.
pub(crate) fn read_tables(
    dataset: &Dataset,
    manifest: &Manifest,
    names: &[DatasetTable],
) -> Result<BTreeMap<DatasetTable, Vec<RecordBatch>>> {
    names.iter().map(|&t| Ok((t, read_table(dataset, t, manifest.shard_count)?))).collect()
}

/// The dose checkpoints of one class and speed's duration rides.
#[derive(Default)]
struct DoseSeries {
    t_s: Vec<f64>,
    msi_pct: Vec<f64>,
    /// No ride of them drives a speed profile or road events.
    stationary: bool,
}

/// Analyse the dataset in `dir` (read only: [`write_analysis`] writes the tables).
pub fn analyze(dir: &Path, msi: MsiKind) -> Result<Analysis> {
    let (dataset, manifest) = open_complete(dir)?;
    let tables = read_tables(&dataset, &manifest, &ANALYZED_TABLES)?;
    analyze_tables(&dataset, &manifest, &tables, msi)
}

/// [`analyze`] of tables already read (at least [`ANALYZED_TABLES`]).
pub(crate) fn analyze_tables(
    dataset: &Dataset,
    manifest: &Manifest,
    tables: &BTreeMap<DatasetTable, Vec<RecordBatch>>,
    msi: MsiKind,
) -> Result<Analysis> {
    let sc = &tables[&DatasetTable::Scenarios];
    let has_column = |name: &str| sc.first().is_some_and(|b| b.column_by_name(name).is_some());
    if msi == MsiKind::Iso && !has_column(msi.column()) {
        return Err(Error::input(format!(
            "{}: no column {} (a dataset written before ISO's MSI): analyze it with --msi paper, or run it again",
            dataset.root.display(),
            msi.column()
        )));
    }
    let ids = column_f64(sc, column::SCENARIO_ID)?;
    // A speed profile and a set of road events are factors of their own beside the speed (a
    // profile's mean), and each its own series.
    let RideSeries { label: classes, profiles, events, forces } = RideSeries::read(sc)?;
    let speeds = column_f64(sc, column::SPEED_KMH)?;
    let factors = factor_columns(sc, manifest, &speeds, &profiles, &events)?;
    let row_of: BTreeMap<i64, usize> = ids.iter().enumerate().map(|(i, id)| (*id as i64, i)).collect();
    // Road holding beside comfort (datasets written before it lack its columns).
    let holding = has_column("tyre_load_rms_ratio_front");
    let responses = response_columns(sc, &tables[&DatasetTable::Organs], &row_of, msi, holding, &has_column)?;
    let mut partial = Vec::new();
    for (name, values) in &responses {
        partial.extend(partial_correlations((name, values), &factors));
    }
    let log_factors = logarithmic(&factors);
    let mut log_partial = Vec::new();
    for (name, values) in &responses {
        if values.iter().filter(|v| v.is_finite()).all(|&v| v > 0.0) {
            let ln: Vec<f64> = values.iter().map(|v| v.ln()).collect();
            log_partial.extend(partial_correlations((&format!("ln_{name}"), &ln), &log_factors));
        }
    }
    let mut confounded = confounded_pairs(&factors, CONFOUNDED_R);
    confounded.extend(
        confounded_pairs(&log_factors, CONFOUNDED_R)
            .into_iter()
            .filter(|p| p.0.starts_with("ln_") || p.1.starts_with("ln_")),
    );
    let population = Population::of(sc, &classes, &speeds, &manifest.factor_paths, &responses)?;
    let critical = critical_speeds(&classes, &speeds, &column_f64(sc, column::OVTV)?);
    let series =
        SeriesColumns { row_of: &row_of, classes: &classes, speeds: &speeds, profiles: &profiles, events: &events };
    let msi_time = msi_time_fits(&tables[&DatasetTable::Dose], &series, &column_str(sc, column::RIDE_KIND)?, msi)?;
    let wavelengths =
        wavelength_shares(&tables[&DatasetTable::Sensitivity], &row_of, &classes, &speeds, manifest.road_band_cpm[0])?;
    let same_ride = same_ride_keys(sc, &speeds, manifest)?;
    let daily_exposure = match has_column(column::A8) {
        true => exposure_days(&classes, &speeds, &column_f64(sc, column::A8)?, &column_f64(sc, column::VDV_8H)?),
        false => Vec::new(),
    };
    let analysis = Analysis {
        rows: ids.len(),
        method: manifest.method,
        msi,
        partial_correlations: partial,
        log_partial_correlations: log_partial,
        confounded,
        sampled_design: sampled_design(&manifest.scenario_toml),
        critical_speeds: critical,
        msi_time,
        wavelengths,
        daily_exposure,
        road_holding: holding.then(|| RoadHoldingAnalysis::of(sc, &classes, &speeds, manifest.method)).transpose()?,
        linear_model_effect: LinearModelEffect::of(sc, &classes, &forces, &same_ride)?,
        population,
    };
    Ok(analysis)
}

/// The factors of the partial correlations: roughness as class index, speed, riding time,
/// every design factor, and one indicator per speed profile and per set of road events.
/// |Pearson r| from which two factors count as confounded by their design.
pub(crate) const CONFOUNDED_R: f64 = 0.9;

/// The factors with speed and riding time as their logarithms (the class index is already
/// the base-4 logarithm of G_d).
fn logarithmic(factors: &[(String, Vec<f64>)]) -> Vec<(String, Vec<f64>)> {
    factors
        .iter()
        .map(|(name, v)| match name.as_str() {
            "speed_kmh" | "riding_time_s" => (format!("ln_{name}"), v.iter().map(|x| x.ln()).collect()),
            _ => (name.clone(), v.clone()),
        })
        .collect()
}

/// Whether any sweep of the scenario text draws its design points at random.
fn sampled_design(scenario_toml: &str) -> bool {
    let Ok(table) = scenario_toml.parse::<toml::Table>() else { return false };
    let sampled = |s: &toml::Value| {
        let design = s.get("design").and_then(|d| d.clone().try_into::<Design>().ok());
        matches!(design, Some(Design::Lhs | Design::Sobol))
    };
    match table.get("sweep") {
        Some(toml::Value::Array(sweeps)) => sweeps.iter().any(sampled),
        Some(one) => sampled(one),
        None => false,
    }
}

fn factor_columns(
    sc: &[RecordBatch],
    manifest: &Manifest,
    speeds: &[f64],
    profiles: &[Option<String>],
    events: &[Option<String>],
) -> Result<Vec<(String, Vec<f64>)>> {
    let mut factors = vec![
        ("roughness_class_index".to_string(), column_f64(sc, column::CLASS_INDEX)?),
        ("speed_kmh".to_string(), speeds.to_vec()),
        ("riding_time_s".to_string(), column_f64(sc, column::DURATION_S)?),
    ];
    for path in &manifest.factor_paths {
        let col = crate::output::schema::factor_column(path);
        factors.push((col.clone(), column_f64(sc, &col)?));
    }
    for (prefix, values) in [("profile", profiles), ("events", events)] {
        let mut names: Vec<&String> = values.iter().flatten().collect();
        names.sort();
        names.dedup();
        for name in names {
            let indicator = values.iter().map(|p| (p.as_ref() == Some(name)) as u8 as f64).collect();
            factors.push((format!("{prefix}_{name}"), indicator));
        }
    }
    // A measured road has no class index: roughness is then not a factor.
    factors.retain(|(_, v)| v.iter().any(|x| x.is_finite()));
    Ok(factors)
}

/// The responses correlated: comfort, sickness and the seat axis, the fore-aft MSDV where the
/// dataset has it, road holding with `holding`, the SEAT value where it varies, and each
/// organ's band peak (pivoted from `organs`).
fn response_columns(
    sc: &[RecordBatch],
    org: &[RecordBatch],
    row_of: &BTreeMap<i64, usize>,
    msi: MsiKind,
    holding: bool,
    has_column: &dyn Fn(&str) -> bool,
) -> Result<Vec<(String, Vec<f64>)>> {
    // The fore-aft MSDV is what a speed profile moves (datasets written before it lack it).
    let fore_aft = has_column(column::MSDV_X).then_some(column::MSDV_X);
    let holding_responses = HOLDING_RESPONSES.into_iter().filter(|_| holding);
    let mut responses: Vec<(String, Vec<f64>)> = [column::OVTV, msi.column(), msi.msdv_column(), column::AW_SEAT_Z]
        .into_iter()
        .chain(fore_aft)
        .chain(holding_responses)
        .map(|r| Ok((r.to_string(), column_f64(sc, r)?)))
        .collect::<Result<_>>()?;
    // SEAT where a path gives it (the spectral path, for now) and varies (not on a rigid seat).
    let seat = has_column(SEAT_FACTOR).then(|| column_f64(sc, SEAT_FACTOR)).transpose()?;
    responses
        .extend(seat.filter(|v| v.iter().all(|x| x.is_finite()) && varies(v)).map(|v| (SEAT_FACTOR.to_string(), v)));
    let (org_ids, org_names, org_peaks) =
        (column_f64(org, column::SCENARIO_ID)?, column_str(org, column::ORGAN)?, column_f64(org, column::PEAK_PSD)?);
    let mut organ_names: Vec<String> = org_names.clone();
    let mut seen = std::collections::BTreeSet::new();
    organ_names.retain(|o| seen.insert(o.clone()));
    for organ in &organ_names {
        let mut col = vec![f64::NAN; row_of.len()];
        for i in 0..org_ids.len() {
            if &org_names[i] == organ {
                if let Some(&r) = row_of.get(&(org_ids[i] as i64)) {
                    col[r] = org_peaks[i];
                }
            }
        }
        responses.push((format!("organ_peak_psd_{organ}"), col));
    }
    Ok(responses)
}

/// Comfort critical speeds: per class, where the mean OVTV per speed reaches each threshold.
fn critical_speeds(classes: &[String], speeds: &[f64], ovtv: &[f64]) -> Vec<CriticalSpeed> {
    let mut class_names: Vec<String> = classes.to_vec();
    class_names.sort();
    class_names.dedup();
    let mut critical = Vec::new();
    for class in &class_names {
        let mut by_speed: BTreeMap<SpeedKey, (f64, usize)> = BTreeMap::new();
        for i in 0..classes.len() {
            if &classes[i] == class && ovtv[i].is_finite() {
                let e = by_speed.entry(SpeedKey::of(speeds[i])).or_insert((0.0, 0));
                e.0 += ovtv[i];
                e.1 += 1;
            }
        }
        let xs: Vec<f64> = by_speed.keys().map(|k| k.speed_kmh()).collect();
        let ys: Vec<f64> = by_speed.values().map(|(s, c)| s / *c as f64).collect();
        for (t, threshold) in COMFORT_THRESHOLDS_M_S2.iter().enumerate() {
            let level = ComfortLevel::ALL[t + 1].name().to_string();
            let (speed, note) = speed_crossing(&xs, &ys, *threshold);
            critical.push(CriticalSpeed {
                roughness_class: class.clone(),
                level,
                threshold_m_s2: *threshold,
                speed_kmh: speed,
                note,
            });
        }
    }
    critical
}

/// The scenario columns that put a ride in its series: row by id, class, speed, profile, events.
struct SeriesColumns<'a> {
    row_of: &'a BTreeMap<i64, usize>,
    classes: &'a [String],
    speeds: &'a [f64],
    profiles: &'a [Option<String>],
    events: &'a [Option<String>],
}

/// MSI against riding time: the dose checkpoints of duration rides, fitted per class and speed.
fn msi_time_fits(
    dose: &[RecordBatch],
    s: &SeriesColumns,
    ride_kind: &[String],
    msi: MsiKind,
) -> Result<Vec<MsiTimeFit>> {
    let (dose_ids, dose_t, dose_msi) =
        (column_f64(dose, column::SCENARIO_ID)?, column_f64(dose, column::T_S)?, column_f64(dose, msi.column())?);
    let mut groups: BTreeMap<(String, SpeedKey), DoseSeries> = BTreeMap::new();
    for i in 0..dose_ids.len() {
        let Some(&r) = s.row_of.get(&(dose_ids[i] as i64)) else { continue };
        if ride_kind[r] != "duration" || !dose_msi[i].is_finite() {
            continue;
        }
        let g = groups
            .entry((s.classes[r].clone(), SpeedKey::of(s.speeds[r])))
            .or_insert_with(|| DoseSeries { stationary: true, ..Default::default() });
        g.t_s.push(dose_t[i]);
        g.msi_pct.push(dose_msi[i]);
        let varies = |v: &[Option<String>]| v.get(r).is_some_and(Option::is_some);
        g.stationary &= !varies(s.profiles) && !varies(s.events);
    }
    Ok(groups
        .into_iter()
        .filter_map(|((class, speed), g)| MsiTimeFit::of(class, speed.speed_kmh(), &g.t_s, &g.msi_pct, g.stationary))
        .collect())
}

/// What makes two rides the same apart from their series: speed, length, seed, factors.
fn same_ride_keys(sc: &[RecordBatch], speeds: &[f64], manifest: &Manifest) -> Result<Vec<Vec<f64>>> {
    let mut key_columns =
        vec![speeds.to_vec(), column_f64(sc, column::DURATION_S)?, column_f64(sc, column::DISTANCE_M)?];
    key_columns.push(column_f64(sc, column::SEED)?);
    for path in &manifest.factor_paths {
        key_columns.push(column_f64(sc, &crate::output::schema::factor_column(path))?);
    }
    Ok((0..speeds.len()).map(|i| key_columns.iter().map(|c| c[i]).collect()).collect())
}

/// Per class and speed, the day spread over its rides: A(8) the root of the mean A(8)², the
/// VDV the fourth root of the mean VDV⁴ (both per eight-hour day), and the hours from them.
fn exposure_days(classes: &[String], speeds: &[f64], a8: &[f64], vdv_8h: &[f64]) -> Vec<ExposureDay> {
    let mut groups: BTreeMap<(String, SpeedKey), (f64, f64, usize)> = BTreeMap::new();
    for i in (0..classes.len()).filter(|&i| a8[i].is_finite() && vdv_8h[i].is_finite()) {
        let g = groups.entry((classes[i].clone(), SpeedKey::of(speeds[i]))).or_insert((0.0, 0.0, 0));
        g.0 += a8[i] * a8[i];
        g.1 += vdv_8h[i].powi(4);
        g.2 += 1;
    }
    groups
        .into_iter()
        .map(|((class, speed), (a2, v4, n))| ExposureDay {
            roughness_class: class,
            speed_kmh: speed.speed_kmh(),
            rides: n,
            exposure: DailyExposure::of_day((a2 / n as f64).sqrt(), (v4 / n as f64).powf(0.25)),
        })
        .collect()
}

/// The band shares of one metric over the scenarios of one class and speed.
#[derive(Default)]
struct GroupShares {
    /// Band (by its edges in 10⁻⁹ cycles/m) → (lower edge, upper edge, summed share).
    bands: BTreeMap<(i64, i64), (f64, f64, f64)>,
    scenarios: std::collections::BTreeSet<usize>,
}

/// Per class, speed and metric of [`WAVELENGTH_METRICS`]: the band with the largest mean
/// share and the mean share below `generated_lo_cpm`, from the `sensitivity` table.
fn wavelength_shares(
    sens: &[RecordBatch],
    row_of: &BTreeMap<i64, usize>,
    classes: &[String],
    speeds: &[f64],
    generated_lo_cpm: f64,
) -> Result<Vec<WavelengthShare>> {
    let (ids, metric, lo, hi, share) = (
        column_f64(sens, column::SCENARIO_ID)?,
        column_str(sens, column::METRIC)?,
        column_f64(sens, column::BAND_LO_CPM)?,
        column_f64(sens, column::BAND_HI_CPM)?,
        column_f64(sens, column::SHARE)?,
    );
    let mut groups: BTreeMap<(String, SpeedKey, String), GroupShares> = BTreeMap::new();
    for i in 0..ids.len() {
        let Some(&r) = row_of.get(&(ids[i] as i64)) else { continue };
        if !WAVELENGTH_METRICS.contains(&metric[i].as_str()) {
            continue;
        }
        let group = groups.entry((classes[r].clone(), SpeedKey::of(speeds[r]), metric[i].clone())).or_default();
        group.scenarios.insert(r);
        let key = ((lo[i] * 1e9).round() as i64, (hi[i] * 1e9).round() as i64);
        group.bands.entry(key).or_insert((lo[i], hi[i], 0.0)).2 += share[i];
    }
    Ok(groups
        .into_iter()
        .filter_map(|((class, speed, metric), group)| {
            let mean = |total: f64| total / group.scenarios.len() as f64;
            let top = group.bands.values().max_by(|a, b| a.2.total_cmp(&b.2))?;
            let below = group.bands.values().filter(|b| b.1 <= generated_lo_cpm * (1.0 + 1e-9)).map(|b| mean(b.2));
            Some(WavelengthShare {
                roughness_class: class,
                speed_kmh: speed.speed_kmh(),
                metric,
                top_band_cpm: [top.0, top.1],
                top_share: mean(top.2),
                below_band_share: below.sum(),
            })
        })
        .collect())
}

/// Write the analysis's tables into `dir` (`analyze`'s default: the dataset's `analysis/`).
pub(crate) fn write_analysis(dir: &Path, a: &Analysis) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create directory", e))?;
    let meta = vec![("ridesweep.version".to_string(), env!("CARGO_PKG_VERSION").to_string())];
    let opt = |v: Option<f64>| v.filter(|x| x.is_finite());
    let mut t = Table::default();
    let pc: Vec<(&str, &PartialCorrelation)> = a
        .partial_correlations
        .iter()
        .map(|p| ("raw", p))
        .chain(a.log_partial_correlations.iter().map(|p| ("log", p)))
        .collect();
    t.push("response", Values::Category(pc.iter().map(|p| p.1.response.clone()).collect()));
    t.push("factor", Values::Category(pc.iter().map(|p| p.1.factor.clone()).collect()));
    t.push("scale", Values::Category(pc.iter().map(|p| p.0.to_string()).collect()));
    t.push("partial_r", Values::Float(pc.iter().map(|p| opt(Some(p.1.r))).collect()));
    t.push("slope", Values::Float(pc.iter().map(|p| opt(Some(p.1.slope))).collect()));
    t.push("n", Values::Int(pc.iter().map(|p| p.1.n as i64).collect()));
    t.push("p_value", Values::Float(pc.iter().map(|p| opt(Some(p.1.p_value))).collect()));
    write_table(&dir.join("partial_correlations.parquet"), &t, &meta)?;
    let cs = &a.critical_speeds;
    let mut t = Table::default();
    t.push(column::ROUGHNESS_CLASS, Values::Category(cs.iter().map(|c| c.roughness_class.clone()).collect()));
    t.push("comfort_level", Values::Category(cs.iter().map(|c| c.level.clone()).collect()));
    t.push("threshold_m_s2", Values::Float(cs.iter().map(|c| Some(c.threshold_m_s2)).collect()));
    t.push("critical_speed_kmh", Values::Float(cs.iter().map(|c| c.speed_kmh).collect()));
    t.push("note", Values::Text(cs.iter().map(|c| c.note.clone()).collect()));
    write_table(&dir.join("critical_speeds.parquet"), &t, &meta)?;
    let ms = &a.msi_time;
    let mut t = Table::default();
    t.push(column::ROUGHNESS_CLASS, Values::Category(ms.iter().map(|m| m.roughness_class.clone()).collect()));
    t.push(column::SPEED_KMH, Values::Float(ms.iter().map(|m| Some(m.speed_kmh)).collect()));
    t.push("msi", Values::Category(ms.iter().map(|_| a.msi.column().to_string()).collect()));
    t.push("stationary", Values::Bool(ms.iter().map(|m| m.stationary).collect()));
    let f = |g: fn(&MsiTimeFit) -> f64| Values::Float(ms.iter().map(|m| opt(Some(g(m)))).collect());
    t.push("coefficient_pct_per_sqrt_s", f(|m| m.coefficient_pct_per_sqrt_s));
    t.push("r2", f(|m| m.r2));
    t.push("n", Values::Int(ms.iter().map(|m| m.n as i64).collect()));
    for (i, level) in MSI_LEVELS_PCT.iter().enumerate() {
        t.push(
            format!("time_to_msi_{}pct_s", *level as u32),
            Values::Float(ms.iter().map(|m| m.time_to_msi_s[i].1).collect()),
        );
    }
    t.push("linear_slope_pct_per_s", f(|m| m.linear_slope_pct_per_s));
    t.push("linear_intercept_pct", f(|m| m.linear_intercept_pct));
    t.push("linear_r2", f(|m| m.linear_r2));
    for (i, level) in MSI_LEVELS_PCT.iter().enumerate() {
        t.push(
            format!("linear_time_to_msi_{}pct_s", *level as u32),
            Values::Float(ms.iter().map(|m| m.linear_time_to_msi_s[i].1).collect()),
        );
    }
    t.push("max_time_s", f(|m| m.max_time_s));
    write_table(&dir.join("msi_time.parquet"), &t, &meta)?;
    let w = &a.wavelengths;
    let mut t = Table::default();
    t.push(column::ROUGHNESS_CLASS, Values::Category(w.iter().map(|x| x.roughness_class.clone()).collect()));
    t.push(column::SPEED_KMH, Values::Float(w.iter().map(|x| Some(x.speed_kmh)).collect()));
    t.push(column::METRIC, Values::Category(w.iter().map(|x| x.metric.clone()).collect()));
    t.push("top_band_lo_cpm", Values::Float(w.iter().map(|x| Some(x.top_band_cpm[0])).collect()));
    t.push("top_band_hi_cpm", Values::Float(w.iter().map(|x| Some(x.top_band_cpm[1])).collect()));
    t.push("top_share", Values::Float(w.iter().map(|x| Some(x.top_share)).collect()));
    t.push("below_band_share", Values::Float(w.iter().map(|x| Some(x.below_band_share)).collect()));
    write_table(&dir.join("wavelengths.parquet"), &t, &meta)?;
    let d = &a.daily_exposure;
    let mut t = Table::default();
    t.push(column::ROUGHNESS_CLASS, Values::Category(d.iter().map(|x| x.roughness_class.clone()).collect()));
    t.push(column::SPEED_KMH, Values::Float(d.iter().map(|x| Some(x.speed_kmh)).collect()));
    t.push("rides", Values::Int(d.iter().map(|x| x.rides as i64).collect()));
    let e = |f: fn(&DailyExposure) -> f64| Values::Float(d.iter().map(|x| opt(Some(f(&x.exposure)))).collect());
    t.push(column::A8, e(|x| x.a8_m_s2));
    t.push("hours_to_eav_h", e(|x| x.hours_to_eav_h));
    t.push("hours_to_elv_h", e(|x| x.hours_to_elv_h));
    t.push(column::VDV_8H, e(|x| x.vdv_8h_m_s175));
    t.push("hours_to_vdv_eav_h", e(|x| x.hours_to_vdv_eav_h));
    t.push("hours_to_vdv_elv_h", e(|x| x.hours_to_vdv_elv_h));
    write_table(&dir.join("daily_exposure.parquet"), &t, &meta)?;
    if let Some(e) = &a.linear_model_effect {
        write_table(&dir.join("linear_model_effect.parquet"), &e.table(), &meta)?;
    }
    if !a.population.sobol.is_empty() {
        write_table(&dir.join("sobol.parquet"), &a.population.sobol_table(), &meta)?;
    }
    if !a.population.quantiles.is_empty() {
        write_table(&dir.join("quantiles.parquet"), &a.population.quantile_table(), &meta)?;
    }
    if let Some(h) = &a.road_holding {
        write_holding(dir, h, &meta)?;
    }
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, "list", e))?;
    let written: Vec<PathBuf> =
        entries.flatten().map(|e| e.path()).filter(|p| p.extension() == Some("parquet".as_ref())).collect();
    make_durable(&written)
}

#[cfg(test)]
mod tests {
    use super::sampled_design;

    #[test]
    fn a_design_is_sampled_where_a_sweep_draws_lhs_or_sobol() {
        assert!(sampled_design("[sweep]\ndesign = \"lhs\"\nsamples = 8\n"));
        assert!(sampled_design("[[sweep]]\nclasses = [\"A\"]\n[[sweep]]\ndesign = \"sobol\"\n"));
        assert!(!sampled_design("[sweep]\ndesign = \"full\"\n"));
        assert!(!sampled_design("[sweep]\nclasses = [\"A\"]\n"));
    }
}
