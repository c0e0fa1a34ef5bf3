//! The in-process interface another program calls (the Python module under `python/` does):
//! a scenario file from text or a file, a run into a dataset directory, its tables as Arrow
//! batches, `analyze`, the merged parameters and `evaluate` of signals in memory, each with the
//! CLI's own parsing, validation and messages.

use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use serde::Serialize;

use crate::analysis::analyze::{
    analyze as analyze_dataset, open_complete, read_table_with_schema, write_analysis, MsiKind,
};
use crate::error::{ensure, Error, Result};
use crate::evaluate::spectral::SpectralEvaluator;
use crate::evaluate::Evaluator;
use crate::evaluate::{select, Backend, Method};
use crate::metrics::axes::AxisDefinition;
use crate::metrics::comfort::IsoAxis;
use crate::metrics::measured::evaluate as evaluate_signals;
use crate::metrics::ride::{metric_name, SIMULATED_AXES};
use crate::metrics::signals::{refuse_non_finite, Signals};
use crate::metrics::weighting::Weighting;
use crate::model::assembly::dof_name;
use crate::model::modal::{analyze as modal_analysis, ModalAnalysis};
use crate::model::params::{merged_table, read_toml, set_path};
use crate::model::response::{seat_resonance, SeatResonance};
use crate::model::statics::StaticEquilibrium;
use crate::model::WHEELS;
use crate::model::{LinearModel, Params};
use crate::output::columns as column;
use crate::output::schema::DatasetTable;
use crate::output::table::read_parquet;
use crate::output::table::{Table, Values};
use crate::progress::Progress;
use crate::scenario::{Scenario, Scenarios, Shard};
use crate::solve::plan::Plan;
use crate::solve::record::{record_ride, RideSeries};
use crate::sweep::run::{run as run_shard, RunOptions};

/// Where a study's parameters come from, over `data/params.toml`'s defaults.
#[derive(Debug, Clone, Default)]
pub enum ParamsSource {
    /// The scenario file's `params`, if it names one.
    #[default]
    ScenarioFile,
    /// A parameter file (TOML), as `--params` gives it.
    File(PathBuf),
    /// A parameter table (as a parameter file would hold it); `origin` names it in messages.
    Table {
        /// The overrides.
        table: toml::Table,
        /// What the messages call it ("the parameters given").
        origin: String,
    },
}

impl ParamsSource {
    /// What messages call these parameters (outside a scenario file).
    fn origin(&self) -> String {
        match self {
            ParamsSource::Table { origin, .. } => origin.clone(),
            ParamsSource::File(path) => path.display().to_string(),
            ParamsSource::ScenarioFile => "the default parameters".into(),
        }
    }

    /// The overrides and what messages call them (none: the defaults alone).
    fn overrides(&self, file: Option<&Scenarios>) -> Result<Option<(toml::Table, String)>> {
        let path = match self {
            ParamsSource::ScenarioFile => file.and_then(|f| f.params_path.clone()),
            ParamsSource::File(path) => Some(path.clone()),
            ParamsSource::Table { table, origin } => return Ok(Some((table.clone(), origin.clone()))),
        };
        path.map(|p| Ok((read_toml(&p)?, p.display().to_string()))).transpose()
    }
}

/// A TOML table from JSON `text` (an object: what a Python dict dumps to); `origin` names it.
pub fn table_from_json(text: &str, origin: &str) -> Result<toml::Table> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| Error::input(format!("{origin}: not a JSON object: {e}")))?;
    match toml::Value::try_from(value) {
        Ok(toml::Value::Table(table)) => Ok(table),
        Ok(_) => Err(Error::input(format!("{origin}: expected a table of keys"))),
        Err(e) => Err(Error::input(format!("{origin}: not expressible in TOML: {e} (a None, say)"))),
    }
}

/// A scenario file given as a table (a dict: the keys a scenario file holds), as [`parse_scenarios`]
/// reads it.
pub fn scenarios_from_table(table: &toml::Table, origin: &str, base: &Path) -> Result<Scenarios> {
    let text = toml::to_string(table).map_err(|e| Error::input(format!("{origin}: not a scenario file: {e}")))?;
    Scenarios::parse(&text, origin, base)
}

/// A scenario file read from `path` (TOML), refused as the CLI refuses it.
pub fn load_scenarios(path: &Path) -> Result<Scenarios> {
    Scenarios::load(path)
}

/// A scenario file given as TOML `text`: `origin` names it in messages, `base` is the folder
/// its relative paths (parameter files, profiles, measured roads) start from.
pub fn parse_scenarios(text: &str, origin: &str, base: &Path) -> Result<Scenarios> {
    Scenarios::parse(text, origin, base)
}

/// The prepared plan of `file` over `params`.
pub fn plan(file: Scenarios, params: &ParamsSource) -> Result<Plan> {
    let overrides = params.overrides(Some(&file))?;
    Plan::over(file, overrides.as_ref().map(|(t, origin)| (t, origin.as_str())))
}

/// The method named as the CLI's `--method` flag names it ("time", "spectral").
pub fn method_named(name: &str) -> Result<Method> {
    <Method as clap::ValueEnum>::from_str(name, false)
        .map_err(|_| Error::input(format!("method = {name:?}: expected \"time\" or \"spectral\"")))
}

/// The backend named as the CLI's `--backend` flag names it ("auto", "cpu", "cpu-f32", "gpu").
pub fn backend_named(name: &str) -> Result<Backend> {
    <Backend as clap::ValueEnum>::from_str(name, false)
        .map_err(|_| Error::input(format!("backend = {name:?}: expected \"auto\", \"cpu\", \"cpu-f32\" or \"gpu\"")))
}

/// What [`run`] is asked to do.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// Time integration or the spectral path.
    pub method: Method,
    /// Which evaluator integrates the rides (`Auto`: as the CLI chooses).
    pub backend: Backend,
    /// The dataset directory written (as `ridesweep run --out`).
    pub out: PathBuf,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

/// What a run did: its scenarios, wall time and the evaluator that ran.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunOutcome {
    /// Scenarios written.
    pub scenarios: usize,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// The backend that ran ("cpu", "cpu-f32", "gpu", …).
    pub backend: String,
    /// The method that ran ("time" or "spectral").
    pub method: String,
}

/// Run every scenario of `plan` into `request.out`, the dataset `ridesweep run` writes.
pub fn run(plan: &Plan, request: &RunRequest) -> Result<RunOutcome> {
    let mut evaluator = select(request.backend, request.method, false)?;
    let opts = RunOptions {
        out: request.out.clone(),
        shard: Shard { index: 0, count: 1 },
        resume: false,
        part_size: None,
        quiet: !request.progress,
    };
    let summary = run_shard(plan, evaluator.as_mut(), &opts)?;
    let r = summary.record;
    Ok(RunOutcome {
        scenarios: r.scenarios,
        wall_s: r.wall_s,
        backend: r.backend.to_string(),
        method: request.method.name().to_string(),
    })
}

/// Table `name` of the complete dataset in `dir`: its schema and every part's batches in order.
pub fn read_dataset_table(dir: &Path, name: &str) -> Result<(SchemaRef, Vec<RecordBatch>)> {
    let table = DatasetTable::ALL.into_iter().find(|t| t.name() == name).ok_or_else(|| {
        let names: Vec<&str> = DatasetTable::ALL.iter().map(|t| t.name()).collect();
        Error::input(format!("table `{name}`: expected one of {}", names.join(", ")))
    })?;
    let (dataset, manifest) = open_complete(dir)?;
    read_table_with_schema(&dataset, table, manifest.shard_count)
}

/// A Parquet file's schema and batches (an analysis table, a recorded ride).
pub fn read_parquet_file(path: &Path) -> Result<(SchemaRef, Vec<RecordBatch>)> {
    read_parquet(path)
}

/// `ridesweep analyze DIR`: writes the analysis tables into `DIR/analysis` (the folder
/// returned) and returns the summary text the CLI prints.
pub fn analyze(dir: &Path) -> Result<(String, PathBuf)> {
    let analysis = analyze_dataset(dir, MsiKind::default())?;
    let out = dir.join("analysis");
    write_analysis(&out, &analysis)?;
    Ok((analysis.summary(), out))
}

/// The merged parameters (`ridesweep params --dump`) of `source` over the defaults.
pub fn merged_params(source: &ParamsSource) -> Result<toml::Table> {
    let overrides = source.overrides(None)?;
    merged_table(overrides.as_ref().map(|(t, origin)| (t, origin.as_str())))
}

/// `ridesweep evaluate` of signals in memory: `columns` named accelerations (m/s², rad/s² for
/// rotational axes), sampled at `fs_hz` or by a `t_s` column; every column weighted by
/// `weighting` if given, `axes` (ISO axis name, column) mapped to their ISO weighting. The
/// result is what `evaluate --json` prints. `origin` names the signals in messages.
pub fn evaluate(
    origin: &str,
    columns: Vec<(String, Vec<f64>)>,
    fs_hz: Option<f64>,
    weighting: Option<&str>,
    axes: &[(String, String)],
) -> Result<serde_json::Value> {
    refuse_non_finite(origin, &columns)?;
    let signals = Signals::from_columns(origin.to_string(), columns)?;
    let weighting = weighting.map(str::parse::<Weighting>).transpose()?;
    let axes = axes
        .iter()
        .map(|(axis, column)| {
            Ok((axis.parse::<IsoAxis>().map_err(|e| e.context(format!("axis {axis}")))?, column.clone()))
        })
        .collect::<Result<Vec<_>>>()?;
    let fs = signals.sampling_rate(fs_hz)?;
    let report = evaluate_signals(&signals, fs, weighting, &axes)?;
    Ok(serde_json::to_value(&report).expect("the report serialises"))
}

/// One scenario's recorded ride: the table `ridesweep ride --out` writes, and the scenario's key.
pub struct Ride {
    /// The scenario's key (its class, speed, length, seed and design point).
    pub key: String,
    /// The time history: t_s, the wheel inputs, every DOF's acceleration, the weighted ISO axes,
    /// the tyre forces and suspension travels (the CLI's `ride` columns).
    pub table: Table,
}

/// What a caller calls [`ride`]'s arguments in its messages (the CLI's flags, Python's names).
pub struct RideArguments {
    /// The scenario id's name ("--id").
    pub id: &'static str,
    /// The seconds' name ("--seconds").
    pub seconds: &'static str,
}

/// `ridesweep ride`: scenario `id` of `plan` recorded for `seconds` of its measured ride (all of
/// it where `None`), step for step the CPU reference path's ride; refusals name the arguments
/// as `names` gives them.
pub fn ride(plan: &Plan, id: u32, seconds: Option<f64>, names: &RideArguments) -> Result<Ride> {
    if let Some(s) = seconds {
        ensure!(s.is_finite() && s > 0.0, "{} {s}: expected a positive duration", names.seconds);
    }
    let scenarios = &plan.expansion.scenarios;
    let scenario = scenarios.get(id as usize).ok_or_else(|| {
        let last = scenarios.len() - 1;
        Error::input(format!("{} {id}: {} has scenarios 0 to {last}", names.id, plan.file.origin()))
    })?;
    let series = record_ride(plan, scenario, seconds.unwrap_or(f64::INFINITY));
    Ok(Ride { key: scenario.key(), table: series_table(&series, plan.file.file.solver.axes) })
}

fn series_table(series: &RideSeries, axes: AxisDefinition) -> Table {
    let values = |f: &dyn Fn(usize) -> f64| Values::Float((0..series.acceleration.len()).map(|i| Some(f(i))).collect());
    let mut t = Table::default();
    t.push(column::T_S, values(&|i| i as f64 * series.dt_s));
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("road_{wheel}_m"), values(&|i| series.road_m[i][w]));
    }
    for d in 0..series.acceleration.first().map_or(0, Vec::len) {
        let dof = dof_name(d);
        let unit = if dof == "pitch" || dof == "roll" { "rad_s2" } else { "m_s2" };
        t.push(format!("a_{dof}_{unit}"), values(&|i| series.acceleration[i][d]));
    }
    t.push("a_floor_z_m_s2", values(&|i| series.floor_z_m_s2[i]));
    if !series.seat_travel_m.is_empty() {
        t.push("seat_travel_m", values(&|i| series.seat_travel_m[i]));
    }
    for (a, axis) in SIMULATED_AXES.iter().enumerate() {
        t.push(metric_name::aw(*axis, axes), values(&|i| series.weighted[i][a]));
    }
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("tyre_force_{wheel}_n"), values(&|i| series.tyre_force_n[i][w]));
    }
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("suspension_travel_{wheel}_m"), values(&|i| series.suspension_travel_m[i][w]));
    }
    t
}

/// The merged parameters of `source` as a checked parameter set.
pub fn params_of(source: &ParamsSource) -> Result<Params> {
    Params::from_table(merged_params(source)?, &source.origin())
}

/// The model of `params`, as `ridesweep modal --json` prints it: the damped modes
/// (`modes`), the undamped normal modes, the seat's resonance on a platform (null for a rigid
/// seat), the static equilibrium and the linear model M z̈ + C ż + K z = Kq q + Cq q̇ (SI units,
/// matrices as lists of rows).
pub fn model_json(params: &Params) -> serde_json::Value {
    #[derive(Serialize)]
    struct LinearModelJson<'a> {
        dof_names: &'a [&'static str],
        input_names: &'a [String],
        mass: Vec<f64>,
        stiffness: Vec<Vec<f64>>,
        damping: Vec<Vec<f64>>,
        input_stiffness: Vec<Vec<f64>>,
        input_damping: Vec<Vec<f64>>,
    }
    #[derive(Serialize)]
    struct ModalJson<'a> {
        #[serde(flatten)]
        modal: &'a ModalAnalysis,
        seat_resonance: Option<SeatResonance>,
        static_equilibrium: &'a StaticEquilibrium,
        linear_model: LinearModelJson<'a>,
    }
    let model = LinearModel::full(params);
    let modal = modal_analysis(&model);
    let rows = |m: &nalgebra::DMatrix<f64>| m.row_iter().map(|r| r.iter().copied().collect()).collect();
    let linear_model = LinearModelJson {
        dof_names: &model.dof_names,
        input_names: &model.input_names,
        mass: model.mass.iter().copied().collect(),
        stiffness: rows(&model.stiffness),
        damping: rows(&model.damping),
        input_stiffness: rows(&model.input_stiffness),
        input_damping: rows(&model.input_damping),
    };
    let json = ModalJson {
        modal: &modal,
        seat_resonance: seat_resonance(params),
        static_equilibrium: &StaticEquilibrium::of(params),
        linear_model,
    };
    serde_json::to_value(&json).expect("the model serialises")
}

/// One design point at a time through the exact spectral path, as an optimiser asks for it: the
/// base parameters are merged and checked once; each call sets its parameters on them and
/// evaluates one ride, every refusal of `run` included.
pub struct SpectralModel {
    base: toml::Table,
    origin: String,
}

impl SpectralModel {
    /// The model over the merged parameters of `params`.
    pub fn new(params: &ParamsSource) -> Result<Self> {
        Ok(SpectralModel { base: merged_params(params)?, origin: params.origin() })
    }

    /// The spectral `scenarios` row (column name → value) of a ride on class `class` at
    /// `speed_kmh` for `duration_s`, with `overrides` (dotted parameter paths, as factors name
    /// them, and their values) set on the base parameters.
    pub fn evaluate(
        &self,
        class: &str,
        speed_kmh: f64,
        duration_s: f64,
        overrides: &[(String, f64)],
    ) -> Result<serde_json::Map<String, serde_json::Value>> {
        let mut params = self.base.clone();
        for (path, value) in overrides {
            set_path(&mut params, path, *value, "params")?;
        }
        let mut sweep = toml::Table::new();
        sweep.insert("classes".into(), toml::Value::Array(vec![class.into()]));
        sweep.insert("speeds_kmh".into(), toml::Value::Array(vec![speed_kmh.into()]));
        sweep.insert("durations_s".into(), toml::Value::Array(vec![duration_s.into()]));
        sweep.insert("seeds".into(), toml::Value::Array(vec![1.into()]));
        let mut file = toml::Table::new();
        file.insert("sweep".into(), toml::Value::Table(sweep));
        let scenarios = scenarios_from_table(&file, "spectral", Path::new("."))?;
        let plan = Plan::over(scenarios, Some((&params, &self.origin)))?;
        let mut evaluator = SpectralEvaluator;
        evaluator.accepts(&plan)?;
        let rides: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        let results = evaluator.evaluate(&plan, &rides, &Progress::hidden())?;
        let columns = plan.run_columns(evaluator.backend(), evaluator.method());
        Ok(DatasetTable::Scenarios.of(&results, &columns).row_json(0))
    }
}
