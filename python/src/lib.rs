//! The native half of the `ridesweep` Python package: thin bindings of `ridesweep::api`, each
//! releasing the GIL while Rust works; `ridesweep/__init__.py` gives them their Python shape.

use std::path::PathBuf;

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3_arrow::PyTable;
use ridesweep::api::{self, ParamsSource, RunRequest};

create_exception!(_ridesweep, InputError, PyValueError, "Bad input: the message names the file, key or value.");

/// A ridesweep error as the Python exception a caller branches on: bad input as
/// [`InputError`] (a `ValueError`), a stop request as `KeyboardInterrupt`, the rest as
/// `RuntimeError`.
fn py_err(e: ridesweep::error::Error) -> PyErr {
    if e.is_input() {
        InputError::new_err(e.to_string())
    } else if e.is_interrupted() {
        PyKeyboardInterrupt::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A parsed scenario file (its expansion is checked when it runs).
#[pyclass(module = "ridesweep._ridesweep", frozen)]
struct Scenario {
    file: ridesweep::scenario::Scenarios,
}

#[pymethods]
impl Scenario {
    /// What messages call it: the file's path, or the origin given with its text.
    #[getter]
    fn origin(&self) -> String {
        self.file.origin().to_string()
    }

    /// The scenario file's TOML text.
    #[getter]
    fn toml(&self) -> String {
        self.file.text().to_string()
    }
}

/// The scenario file at `path`.
#[pyfunction]
fn load_scenario(path: PathBuf) -> PyResult<Scenario> {
    api::load_scenarios(&path).map(|file| Scenario { file }).map_err(py_err)
}

/// A scenario file from TOML `text`; `origin` names it, `base` starts its relative paths.
#[pyfunction]
fn parse_scenario(text: &str, origin: &str, base: PathBuf) -> PyResult<Scenario> {
    api::parse_scenarios(text, origin, &base).map(|file| Scenario { file }).map_err(py_err)
}

/// A scenario file from a JSON object (a dict dumped by `json.dumps`).
#[pyfunction]
fn scenario_from_json(json: &str, origin: &str, base: PathBuf) -> PyResult<Scenario> {
    let table = api::table_from_json(json, origin).map_err(py_err)?;
    api::scenarios_from_table(&table, origin, &base).map(|file| Scenario { file }).map_err(py_err)
}

/// Where parameters come from: a file, a JSON object of overrides, or the scenario file's.
fn params_source(path: Option<PathBuf>, json: Option<&str>) -> PyResult<ParamsSource> {
    Ok(match (path, json) {
        (Some(path), _) => ParamsSource::File(path),
        (None, Some(json)) => {
            let origin = "params".to_string();
            ParamsSource::Table { table: api::table_from_json(json, &origin).map_err(py_err)?, origin }
        }
        (None, None) => ParamsSource::ScenarioFile,
    })
}

/// `work` on `threads` worker threads (all cores where `None`), without the GIL.
fn detached<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T, ridesweep::error::Error> + Send,
) -> PyResult<T> {
    py.detach(|| match threads {
        None => work().map_err(py_err),
        Some(0) => Err(InputError::new_err("threads = 0: expected at least one thread")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}")))?;
            pool.install(work).map_err(py_err)
        }
    })
}

/// Run `scenario` into the dataset directory `out`; returns what ran as JSON.
#[pyfunction]
#[pyo3(signature = (scenario, out, method, backend, params_path=None, params_json=None, threads=None, progress=false))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scenario: &Scenario,
    out: PathBuf,
    method: &str,
    backend: &str,
    params_path: Option<PathBuf>,
    params_json: Option<&str>,
    threads: Option<usize>,
    progress: bool,
) -> PyResult<String> {
    let request = RunRequest {
        method: api::method_named(method).map_err(py_err)?,
        backend: api::backend_named(backend).map_err(py_err)?,
        out,
        progress,
    };
    let params = params_source(params_path, params_json)?;
    let file = scenario.file.clone();
    let outcome = detached(py, threads, move || {
        let plan = api::plan(file, &params)?;
        api::run(&plan, &request)
    })?;
    Ok(serde_json::to_string(&outcome).expect("the outcome serialises"))
}

/// Table `name` of the dataset in `dir`, as an Arrow table (the PyCapsule stream interface).
#[pyfunction]
fn read_table(py: Python<'_>, dir: PathBuf, name: String) -> PyResult<PyTable> {
    let (schema, batches) = detached(py, None, move || api::read_dataset_table(&dir, &name))?;
    PyTable::try_new(batches, schema)
}

/// A Parquet file as an Arrow table.
#[pyfunction]
fn read_parquet(py: Python<'_>, path: PathBuf) -> PyResult<PyTable> {
    let (schema, batches) = detached(py, None, move || api::read_parquet_file(&path))?;
    PyTable::try_new(batches, schema)
}

/// `ridesweep analyze DIR`: the summary text and the folder of its tables.
#[pyfunction]
fn analyze(py: Python<'_>, dir: PathBuf) -> PyResult<(String, PathBuf)> {
    detached(py, None, move || api::analyze(&dir))
}

/// The merged parameters as JSON.
#[pyfunction]
#[pyo3(signature = (params_path=None, params_json=None))]
fn params(params_path: Option<PathBuf>, params_json: Option<&str>) -> PyResult<String> {
    let table = api::merged_params(&params_source(params_path, params_json)?).map_err(py_err)?;
    Ok(serde_json::to_string(&table).expect("a parameter table serialises"))
}

/// `ridesweep evaluate --json` of named signals in memory.
#[pyfunction]
#[pyo3(signature = (columns, fs_hz=None, weighting=None, axes=Vec::new(), origin="signals"))]
fn evaluate(
    py: Python<'_>,
    columns: Vec<(String, Vec<f64>)>,
    fs_hz: Option<f64>,
    weighting: Option<String>,
    axes: Vec<(String, String)>,
    origin: &str,
) -> PyResult<String> {
    let origin = origin.to_string();
    let report = detached(py, None, move || api::evaluate(&origin, columns, fs_hz, weighting.as_deref(), &axes))?;
    Ok(report.to_string())
}

/// The model of the merged parameters as `ridesweep modal --json`'s JSON.
#[pyfunction]
#[pyo3(signature = (params_path=None, params_json=None))]
fn model_json(py: Python<'_>, params_path: Option<PathBuf>, params_json: Option<&str>) -> PyResult<String> {
    let source = params_source(params_path, params_json)?;
    let json = detached(py, None, move || api::params_of(&source).map(|p| api::model_json(&p)))?;
    Ok(json.to_string())
}

/// `ridesweep ride`: scenario `id` of `scenario`, recorded for `seconds` (all of it where None).
#[pyfunction]
#[pyo3(signature = (scenario, id, seconds=None, params_path=None, params_json=None))]
fn ride(
    py: Python<'_>,
    scenario: &Scenario,
    id: u32,
    seconds: Option<f64>,
    params_path: Option<PathBuf>,
    params_json: Option<&str>,
) -> PyResult<PyTable> {
    let params = params_source(params_path, params_json)?;
    let file = scenario.file.clone();
    let batch = detached(py, None, move || {
        let plan = api::plan(file, &params)?;
        let names = api::RideArguments { id: "scenario_id", seconds: "seconds =" };
        api::ride(&plan, id, seconds, &names)?.table.to_batch()
    })?;
    let schema = batch.schema();
    PyTable::try_new(vec![batch], schema)
}

/// One design point at a time through the exact spectral path (`Model.spectral`).
#[pyclass(module = "ridesweep._ridesweep", frozen)]
struct SpectralModel {
    model: api::SpectralModel,
}

#[pymethods]
impl SpectralModel {
    #[new]
    #[pyo3(signature = (params_path=None, params_json=None))]
    fn new(params_path: Option<PathBuf>, params_json: Option<&str>) -> PyResult<Self> {
        let source = params_source(params_path, params_json)?;
        Ok(SpectralModel { model: api::SpectralModel::new(&source).map_err(py_err)? })
    }

    /// The spectral scenarios row as JSON, `overrides` dotted parameter paths and values.
    fn evaluate(
        &self,
        py: Python<'_>,
        class: String,
        speed_kmh: f64,
        duration_s: f64,
        overrides: Vec<(String, f64)>,
    ) -> PyResult<String> {
        let model = &self.model;
        let row = detached(py, None, move || model.evaluate(&class, speed_kmh, duration_s, &overrides))?;
        Ok(serde_json::Value::Object(row).to_string())
    }
}

#[pymodule]
fn _ridesweep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scenario>()?;
    m.add_class::<SpectralModel>()?;
    for f in [
        wrap_pyfunction!(load_scenario, m)?,
        wrap_pyfunction!(parse_scenario, m)?,
        wrap_pyfunction!(scenario_from_json, m)?,
        wrap_pyfunction!(run, m)?,
        wrap_pyfunction!(read_table, m)?,
        wrap_pyfunction!(read_parquet, m)?,
        wrap_pyfunction!(analyze, m)?,
        wrap_pyfunction!(params, m)?,
        wrap_pyfunction!(evaluate, m)?,
        wrap_pyfunction!(model_json, m)?,
        wrap_pyfunction!(ride, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
