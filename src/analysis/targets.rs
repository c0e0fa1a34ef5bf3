//! The targets file of `ridesweep fit`: which parameters are free (bounds, or one common
//! scale factor on every key a pattern matches), which measured or published values the model
//! should meet, and the solver/road settings the ride targets are evaluated with.

use std::collections::BTreeSet;
use std::path::Path;

use serde::Deserialize;

use crate::error::ensure;
use crate::error::{Error, Result};
use crate::evaluate::Method;
use crate::model::params::{matching_leaves, read_toml, set_path};
use crate::model::Params;
use crate::road::RoughnessClass;
use crate::scenario::{Ride, Scenarios};

/// The default residual scale: this fraction of the target value.
pub(crate) const DEFAULT_RELATIVE_SIGMA: f64 = 0.05;

/// Seeds a time-path fit averages over when the file names none.
pub(crate) const DEFAULT_TIME_SEEDS: [u64; 4] = [1, 2, 3, 4];

/// Starts of the optimiser when the file names none: the base point and a Latin hypercube.
pub(crate) const DEFAULT_STARTS: usize = 4;

/// A checked targets file.
#[derive(Debug, Clone)]
pub struct FitFile {
    pub(crate) origin: String,
    pub(crate) method: Method,
    pub(crate) starts: usize,
    /// Seed of the Latin hypercube of starts.
    pub(crate) design_seed: u64,
    /// The parameters the fit may move, with their bounds.
    pub free: Vec<FreeParameter>,
    pub(crate) targets: Vec<Target>,
    /// The scenario file the ride targets are evaluated on (`None` without ride targets).
    pub(crate) scenarios: Option<Scenarios>,
}

/// One free coordinate of the fit.
#[derive(Debug, Clone)]
pub struct FreeParameter {
    /// As written in `[fit.free]`.
    pub name: String,
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    /// The coordinate's value in the base parameters.
    pub(crate) base: f64,
    pub(crate) kind: FreeKind,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum FreeKind {
    /// The key's value itself.
    Value { path: String },
    /// One factor on the base value of every matching key: (path, base value).
    Scale { keys: Vec<(String, f64)> },
}

impl FreeParameter {
    /// The parameter keys this coordinate sets, with their values at `value`.
    pub(crate) fn keys_at(&self, value: f64) -> Vec<(String, f64)> {
        match &self.kind {
            FreeKind::Value { path } => vec![(path.clone(), value)],
            FreeKind::Scale { keys } => keys.iter().map(|(p, base)| (p.clone(), base * value)).collect(),
        }
    }

    /// "(scale)" for a scale factor, "" for a value.
    pub(crate) fn unit_note(&self) -> &'static str {
        match self.kind {
            FreeKind::Value { .. } => "",
            FreeKind::Scale { .. } => " (scale)",
        }
    }
}

/// How a prediction is held to a target value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Relation {
    Equal,
    AtMost,
    AtLeast,
}

impl Relation {
    pub(crate) fn symbol(self) -> &'static str {
        match self {
            Relation::Equal => "=",
            Relation::AtMost => "<=",
            Relation::AtLeast => ">=",
        }
    }
}

/// One value the model should meet.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    /// A readable name: metric and where it is taken.
    pub(crate) label: String,
    pub(crate) metric: String,
    pub(crate) value: f64,
    pub(crate) relation: Relation,
    pub(crate) sigma: f64,
    pub(crate) kind: TargetKind,
}

impl Target {
    /// The residual in sigmas: signed for `=`, zero while a bound holds.
    pub(crate) fn residual(&self, predicted: f64) -> f64 {
        let r = (predicted - self.value) / self.sigma;
        match self.relation {
            Relation::Equal => r,
            Relation::AtMost => r.max(0.0),
            Relation::AtLeast => r.min(0.0),
        }
    }
}

/// Where a target's prediction comes from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TargetKind {
    /// A metric of a ride (a column of the scenarios table or an organ value), named as
    /// [`crate::metrics::ride::RideMetrics::named_values`] names it.
    Ride { class: RoughnessClass, speed_kmh: f64, ride: Ride },
    /// A mode of the 18-DOF model (1-based): `undamped_hz` of the normal modes ascending by
    /// frequency, `damped_hz` and `damping_ratio` of the damped modes ascending by theirs.
    Mode { mode: usize, quantity: ModeQuantity },
    /// The driver on a rigid seat at one frequency.
    RigidSeat { frequency_hz: f64, quantity: SeatQuantity },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ModeQuantity {
    UndampedHz,
    DampedHz,
    DampingRatio,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SeatQuantity {
    Transmissibility,
    ApparentMassKg,
}

/// Modal metric names and what they read.
const MODE_METRICS: [(&str, ModeQuantity); 3] = [
    ("undamped_hz", ModeQuantity::UndampedHz),
    ("damped_hz", ModeQuantity::DampedHz),
    ("damping_ratio", ModeQuantity::DampingRatio),
];

/// Rigid-seat metric names and what they read.
const SEAT_METRICS: [(&str, SeatQuantity); 2] = [
    ("seat_to_head_transmissibility", SeatQuantity::Transmissibility),
    ("apparent_mass_kg", SeatQuantity::ApparentMassKg),
];

/// Organ metrics written with `organ = NAME` instead of the organ inside the column name.
const ORGAN_METRICS: [&str; 3] = ["organ_peak_freq_hz", "organ_peak_psd_m2_s4_hz", "organ_band_power_m2_s4"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    fit: RawFit,
    #[serde(default)]
    target: Vec<RawTarget>,
    solver: Option<toml::Table>,
    road: Option<toml::Table>,
    output: Option<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFit {
    #[serde(default = "default_method")]
    method: String,
    #[serde(default)]
    free: toml::Table,
    seeds: Option<Vec<u64>>,
    starts: Option<usize>,
    #[serde(default)]
    design_seed: u64,
}

fn default_method() -> String {
    "spectral".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    metric: String,
    value: Option<f64>,
    at_most: Option<f64>,
    at_least: Option<f64>,
    sigma: Option<f64>,
    class: Option<String>,
    speed_kmh: Option<f64>,
    duration_s: Option<f64>,
    distance_m: Option<f64>,
    mode: Option<usize>,
    frequency_hz: Option<f64>,
    organ: Option<String>,
}

/// A free parameter written as `[lower, upper]` or `{ scale = [lower, upper] }`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawFree {
    Bounds([f64; 2]),
    Scale { scale: [f64; 2] },
}

impl FitFile {
    /// Read `path`; free parameters resolve against the merged parameter table `base`.
    pub fn load(path: &Path, base: &toml::Table) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
        let folder = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, &path.display().to_string(), folder, base)
    }

    /// Parse and check; relative paths of the `[output]` section resolve against `folder`.
    pub fn parse(text: &str, origin: &str, folder: &Path, base: &toml::Table) -> Result<Self> {
        let raw: RawFile = toml::from_str(text).map_err(|e| Error::input(format!("{origin}: {e}")))?;
        let method = match raw.fit.method.as_str() {
            "spectral" => Method::Spectral,
            "time" => Method::Time,
            other => {
                return Err(Error::input(format!(
                    "{origin}: fit.method = \"{other}\": expected \"spectral\" or \"time\""
                )))
            }
        };
        let seeds = match (method, raw.fit.seeds.clone()) {
            (_, Some(s)) if s.is_empty() => {
                return Err(Error::input(format!("{origin}: fit.seeds: expected at least one seed")))
            }
            (Method::Time, None) => DEFAULT_TIME_SEEDS.to_vec(),
            (Method::Spectral, _) => vec![DEFAULT_TIME_SEEDS[0]],
            (Method::Time, Some(s)) => s,
        };
        let starts = raw.fit.starts.unwrap_or(DEFAULT_STARTS);
        if starts == 0 {
            return Err(Error::input(format!("{origin}: fit.starts = 0: expected at least 1")));
        }
        let free = free_parameters(&raw.fit.free, base, origin)?;
        if raw.target.is_empty() {
            return Err(Error::input(format!("{origin}: expected at least one [[target]]")));
        }
        let targets = raw.target.iter().enumerate().map(|(i, t)| target(t, i, origin)).collect::<Result<Vec<_>>>()?;
        let scenarios = ride_scenarios(&raw, &targets, &seeds, origin, folder)?;
        Ok(FitFile {
            origin: origin.to_string(),
            method,
            starts,
            design_seed: raw.fit.design_seed,
            free,
            targets,
            scenarios,
        })
    }
}

fn free_parameters(free: &toml::Table, base: &toml::Table, origin: &str) -> Result<Vec<FreeParameter>> {
    if free.is_empty() {
        return Err(Error::input(format!("{origin}: fit.free: expected at least one free parameter")));
    }
    let mut claimed: BTreeSet<String> = BTreeSet::new();
    let mut out = Vec::new();
    for (name, value) in free {
        let at = format!("{origin}: fit.free.\"{name}\"");
        let raw: RawFree = value.clone().try_into().map_err(|_| {
            Error::input(format!("{at}: expected [lower, upper] or {{ scale = [lower, upper] }}, found {value}"))
        })?;
        let matches = matching_leaves(base, name);
        if matches.is_empty() {
            return Err(Error::input(format!(
                "{at}: no parameter has this path (see `ridesweep params --dump`; `*` matches any part of a key)"
            )));
        }
        let ([lower, upper], kind, base_value) = match raw {
            RawFree::Bounds(bounds) => {
                if matches.len() > 1 || matches[0].0 != *name {
                    return Err(Error::input(format!(
                        "{at}: a pattern sets {} keys; give it {{ scale = [lower, upper] }} (one factor on each)",
                        matches.len()
                    )));
                }
                (bounds, FreeKind::Value { path: name.clone() }, matches[0].1)
            }
            RawFree::Scale { scale } => {
                if scale[0] <= 0.0 {
                    return Err(Error::input(format!("{at}: scale = {scale:?}: expected a positive lower factor")));
                }
                (scale, FreeKind::Scale { keys: matches.clone() }, 1.0)
            }
        };
        ensure!(
            lower.is_finite() && upper.is_finite() && lower < upper,
            "{at}: bounds [{lower}, {upper}]: expected finite lower < upper"
        );
        for (path, _) in &matches {
            if !claimed.insert(path.clone()) {
                return Err(Error::input(format!("{at}: `{path}` is already free under another entry")));
            }
        }
        let parameter = FreeParameter { name: name.clone(), lower, upper, base: base_value, kind };
        for (bound, value) in [("lower", lower), ("upper", upper)] {
            let mut table = base.clone();
            for (path, v) in parameter.keys_at(value) {
                set_path(&mut table, &path, v, &at)?;
            }
            Params::from_table(table, &format!("{at}: at its {bound} bound {value}"))?;
        }
        out.push(parameter);
    }
    Ok(out)
}

fn target(t: &RawTarget, index: usize, origin: &str) -> Result<Target> {
    let at = format!("{origin}: target[{index}] (metric = \"{}\")", t.metric);
    let (value, relation) = match (t.value, t.at_most, t.at_least) {
        (Some(v), None, None) => (v, Relation::Equal),
        (None, Some(v), None) => (v, Relation::AtMost),
        (None, None, Some(v)) => (v, Relation::AtLeast),
        _ => return Err(Error::input(format!("{at}: expected exactly one of `value`, `at_most`, `at_least`"))),
    };
    if !value.is_finite() {
        return Err(Error::input(format!("{at}: value {value}: expected a finite number")));
    }
    let sigma = t.sigma.unwrap_or(DEFAULT_RELATIVE_SIGMA * value.abs());
    ensure!(
        sigma.is_finite() && sigma > 0.0,
        "{at}: sigma = {sigma}: expected a positive number (give `sigma` for a zero value)"
    );
    let refuse = |key: &str, present: bool| -> Result<()> {
        if present {
            Err(Error::input(format!("{at}: `{key}` does not apply to this metric")))
        } else {
            Ok(())
        }
    };
    let ride_keys = t.class.is_some()
        || t.speed_kmh.is_some()
        || t.duration_s.is_some()
        || t.distance_m.is_some()
        || t.organ.is_some();
    let (kind, metric, label) = if let Some(&(_, quantity)) = MODE_METRICS.iter().find(|(n, _)| *n == t.metric) {
        refuse("class/speed_kmh/duration_s/distance_m/organ", ride_keys)?;
        refuse("frequency_hz", t.frequency_hz.is_some())?;
        let mode = t.mode.ok_or_else(|| Error::input(format!("{at}: expected `mode` (1 = the lowest)")))?;
        if mode == 0 || mode > crate::model::N_DOF {
            return Err(Error::input(format!("{at}: mode = {mode}: expected 1–{}", crate::model::N_DOF)));
        }
        (TargetKind::Mode { mode, quantity }, t.metric.clone(), format!("{} mode {mode}", t.metric))
    } else if let Some(&(_, quantity)) = SEAT_METRICS.iter().find(|(n, _)| *n == t.metric) {
        refuse("class/speed_kmh/duration_s/distance_m/organ", ride_keys)?;
        refuse("mode", t.mode.is_some())?;
        let f = t.frequency_hz.ok_or_else(|| Error::input(format!("{at}: expected `frequency_hz`")))?;
        ensure!(f.is_finite() && f > 0.0, "{at}: frequency_hz = {f}: expected a positive frequency");
        (TargetKind::RigidSeat { frequency_hz: f, quantity }, t.metric.clone(), format!("{} at {f} Hz", t.metric))
    } else {
        refuse("mode", t.mode.is_some())?;
        refuse("frequency_hz", t.frequency_hz.is_some())?;
        let metric = match (&t.organ, ORGAN_METRICS.contains(&t.metric.as_str())) {
            (Some(organ), true) => t.metric.replacen("organ_", &format!("organ_{organ}_"), 1),
            (None, true) => return Err(Error::input(format!("{at}: expected `organ` (a name of the organ table)"))),
            (Some(_), false) => {
                return Err(Error::input(format!("{at}: `organ` applies to {}", ORGAN_METRICS.join(", "))))
            }
            (None, false) => t.metric.clone(),
        };
        let class: RoughnessClass = t
            .class
            .as_deref()
            .ok_or_else(|| Error::input(format!("{at}: expected `class` (A–H) for a ride metric")))?
            .parse()
            .map_err(|e: Error| e.context(&at))?;
        let speed_kmh = t.speed_kmh.ok_or_else(|| Error::input(format!("{at}: expected `speed_kmh`")))?;
        ensure!(speed_kmh.is_finite() && speed_kmh > 0.0, "{at}: speed_kmh = {speed_kmh}: expected a positive speed");
        let ride = match (t.duration_s, t.distance_m) {
            (Some(d), None) if d.is_finite() && d > 0.0 => Ride::Duration(d),
            (None, Some(m)) if m.is_finite() && m > 0.0 => Ride::Distance(m),
            _ => return Err(Error::input(format!("{at}: expected one positive `duration_s` or `distance_m`"))),
        };
        let length = match ride {
            Ride::Duration(d) => format!("{d} s"),
            Ride::Distance(m) => format!("{} km", m / 1000.0),
        };
        let label = format!("{metric} {class} {speed_kmh} km/h {length}");
        (TargetKind::Ride { class, speed_kmh, ride }, metric, label)
    };
    Ok(Target { label, metric, value, relation, sigma, kind })
}

/// The scenario file that holds every ride target's ride: one sweep over the distinct classes,
/// speeds and ride lengths (the spectral path's cost is one response per speed), with the
/// targets file's `[solver]`, `[road]` and `[output]` sections.
fn ride_scenarios(
    raw: &RawFile,
    targets: &[Target],
    seeds: &[u64],
    origin: &str,
    folder: &Path,
) -> Result<Option<Scenarios>> {
    let mut classes: Vec<String> = Vec::new();
    let (mut speeds, mut durations, mut distances): (Vec<f64>, Vec<f64>, Vec<f64>) = Default::default();
    for t in targets {
        if let TargetKind::Ride { class, speed_kmh, ride } = &t.kind {
            push_new(&mut classes, class.to_string());
            push_new(&mut speeds, *speed_kmh);
            match ride {
                Ride::Duration(d) => push_new(&mut durations, *d),
                Ride::Distance(m) => push_new(&mut distances, *m),
            }
        }
    }
    if classes.is_empty() {
        return Ok(None);
    }
    let mut sweep = toml::Table::new();
    sweep.insert("classes".into(), classes.into());
    sweep.insert("speeds_kmh".into(), speeds.into());
    if !durations.is_empty() {
        sweep.insert("durations_s".into(), durations.into());
    }
    if !distances.is_empty() {
        sweep.insert("distances_m".into(), distances.into());
    }
    sweep.insert("seeds".into(), seeds.iter().map(|&s| s as i64).collect::<Vec<_>>().into());
    let mut file = toml::Table::new();
    file.insert("sweep".into(), sweep.into());
    for (key, section) in [("solver", &raw.solver), ("road", &raw.road), ("output", &raw.output)] {
        if let Some(section) = section {
            file.insert(key.into(), section.clone().into());
        }
    }
    let text = toml::to_string(&file).map_err(|e| Error::failed(format!("TOML: {e}")))?;
    Scenarios::parse(&text, origin, folder).map(Some)
}

fn push_new<T: PartialEq>(list: &mut Vec<T>, value: T) {
    if !list.contains(&value) {
        list.push(value);
    }
}

/// Read a `--params` file's own keys (what `fit` writes back beside the fitted ones).
pub(crate) fn base_overrides(path: Option<&Path>) -> Result<toml::Table> {
    path.map_or_else(|| Ok(toml::Table::new()), read_toml)
}
