//! The dataset's tables read once for every section, the scenario columns they share, and
//! the groupings they draw by.

use std::collections::BTreeMap;
use std::path::PathBuf;

use arrow_array::RecordBatch;

use crate::analysis::analyze::{Analysis, MsiKind};
use crate::analysis::series::RideSeries;
use crate::error::{Error, Result};
use crate::model::Params;
use crate::output::columns as column;
use crate::output::dataset::Manifest;
use crate::output::table::{column_f64, column_str};
use crate::scenario::SpeedKey;

/// What to draw where the dataset offers a choice.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The roughness class of the segment spectra (default: the roughest in the dataset).
    pub class: Option<String>,
    /// The speed of the segment spectra (default: the class's highest) and of the model's
    /// frequency responses (default: the dataset's median speed), km/h.
    pub speed_kmh: Option<f64>,
    /// A time history written by `ridesweep ride`, drawn for `segment`.
    pub ride: Option<PathBuf>,
    /// The segment whose time history and spectra are drawn.
    pub segment: String,
    /// The MSI drawn and correlated.
    pub msi: MsiKind,
}

/// The dataset's tables, read once.
pub(super) struct Data {
    pub(super) manifest: Manifest,
    pub(super) analysis: Analysis,
    pub(super) scenarios: Vec<RecordBatch>,
    pub(super) organs: Vec<RecordBatch>,
    pub(super) dose: Vec<RecordBatch>,
    pub(super) sensitivity: Vec<RecordBatch>,
    pub(super) spectra: Vec<RecordBatch>,
}

impl Data {
    /// The base parameters the dataset was run with (its manifest's).
    pub(super) fn params(&self) -> Result<Params> {
        let table: toml::Table =
            self.manifest.params_toml.parse().map_err(|e| Error::input(format!("manifest.json: params_toml: {e}")))?;
        Params::from_table(table, "the dataset's parameters")
    }
}

/// The scenario columns every section uses.
pub(super) struct Rides {
    pub(super) id: Vec<i64>,
    pub(super) class: Vec<String>,
    /// Any ride drives a speed profile.
    pub(super) has_profiles: bool,
    pub(super) speed_kmh: Vec<f64>,
    pub(super) kind: Vec<String>,
    pub(super) duration_s: Vec<f64>,
    pub(super) distance_m: Vec<f64>,
}

impl Rides {
    pub(super) fn read(batches: &[RecordBatch]) -> Result<Self> {
        // A speed-profile ride is drawn at its mean speed.
        let series = RideSeries::read(batches)?;
        Ok(Rides {
            id: column_f64(batches, column::SCENARIO_ID)?.iter().map(|&v| v as i64).collect(),
            has_profiles: series.has_profiles(),
            class: series.label,
            speed_kmh: column_f64(batches, column::SPEED_KMH)?,
            kind: column_str(batches, column::RIDE_KIND)?,
            duration_s: column_f64(batches, column::DURATION_S)?,
            distance_m: column_f64(batches, column::DISTANCE_M)?,
        })
    }

    pub(super) fn classes(&self) -> Vec<String> {
        distinct(self.class.iter().cloned())
    }

    pub(super) fn row_of(&self) -> BTreeMap<i64, usize> {
        self.id.iter().enumerate().map(|(i, &id)| (id, i)).collect()
    }
}

pub(super) fn distinct<T: PartialOrd + Clone>(values: impl Iterator<Item = T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for v in values {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    out
}

/// The distinct speeds among `speeds_kmh` (one per [`SpeedKey`]), ascending.
pub(super) fn distinct_speeds(speeds_kmh: impl Iterator<Item = f64>) -> Vec<f64> {
    let keys: std::collections::BTreeSet<SpeedKey> = speeds_kmh.filter(|v| v.is_finite()).map(SpeedKey::of).collect();
    keys.into_iter().map(SpeedKey::speed_kmh).collect()
}

/// Mean of `y` per speed (one [`SpeedKey`]) among the rows `keep` selects, ascending in speed.
pub(super) fn mean_by_speed(speed_kmh: &[f64], y: &[f64], keep: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    mean_by(speed_kmh, SpeedKey::of, y, keep)
}

/// Mean of `y` per group of `x` (rows whose `x` has one `key`) among the rows `keep` selects,
/// ascending in x.
pub(super) fn mean_by<K: Ord>(
    x: &[f64],
    key: impl Fn(f64) -> K,
    y: &[f64],
    keep: impl Fn(usize) -> bool,
) -> Vec<(f64, f64)> {
    let mut groups: BTreeMap<K, (f64, f64, usize)> = BTreeMap::new();
    for i in (0..x.len()).filter(|&i| keep(i) && y[i].is_finite()) {
        let g = groups.entry(key(x[i])).or_insert((x[i], 0.0, 0));
        g.1 += y[i];
        g.2 += 1;
    }
    let mut out: Vec<(f64, f64)> = groups.values().map(|&(x, s, n)| (x, s / n as f64)).collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// A figure's file name from a label that may hold a series name ("B · bump 0.075x3.7 m …"):
/// letters, digits, `.` and `-` kept, every other run of characters one `_`.
pub(super) fn file_stem(label: &str) -> String {
    let mut stem = String::new();
    for c in label.chars() {
        match c.is_ascii_alphanumeric() || c == '.' || c == '-' {
            true => stem.push(c),
            false if !stem.ends_with('_') => stem.push('_'),
            false => {}
        }
    }
    stem
}
