//! Measured signals for `evaluate`: named numeric columns and their sampling rate (given, or
//! from a `t_s` column). Reading them from CSV or Parquet is `output::signals`.

use crate::error::ensure;
use crate::error::{Error, Result};

/// The time column name, used for the sampling rate and never evaluated as a signal.
pub(crate) const TIME_COLUMN: &str = "t_s";

/// Named numeric columns of equal length.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Signals {
    pub(crate) origin: String,
    pub(crate) columns: Vec<(String, Vec<f64>)>,
    /// The `t_s` column, if the file has one.
    pub(crate) time_s: Option<Vec<f64>>,
}

/// Refuse a sample that is not a finite number, naming `origin`, the column and the sample.
pub(crate) fn refuse_non_finite(origin: &str, columns: &[(String, Vec<f64>)]) -> Result<()> {
    for (name, values) in columns {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::input(format!(
                "{origin}: column `{name}`, sample {i}: {} is not a finite number",
                values[i]
            )));
        }
    }
    Ok(())
}

impl Signals {
    /// Signals from named columns of one length (a `t_s` column is the time base), at least
    /// one besides it; `origin` names them in messages.
    pub(crate) fn from_columns(origin: String, mut columns: Vec<(String, Vec<f64>)>) -> Result<Self> {
        if let Some((_, first)) = columns.first() {
            if let Some((name, v)) = columns.iter().find(|(_, v)| v.len() != first.len()) {
                return Err(Error::input(format!(
                    "{origin}: column `{name}` has {} samples, the first {}: expected columns of one length",
                    v.len(),
                    first.len()
                )));
            }
        }
        let time_s = columns.iter().position(|(n, _)| n == TIME_COLUMN).map(|i| columns.remove(i).1);
        if columns.is_empty() {
            return Err(Error::input(format!("{origin}: no numeric column to evaluate")));
        }
        Ok(Signals { origin, columns, time_s })
    }

    pub(crate) fn samples(&self) -> usize {
        self.columns.first().map_or(0, |(_, v)| v.len())
    }

    /// The sampling rate: `fs_hz` if given, else from a uniformly spaced `t_s` column.
    pub(crate) fn sampling_rate(&self, fs_hz: Option<f64>) -> Result<f64> {
        if let Some(fs) = fs_hz {
            ensure!(fs.is_finite() && fs > 0.0, "--fs {fs}: expected a positive sampling rate (Hz)");
            return Ok(fs);
        }
        let Some(t) = &self.time_s else {
            return Err(Error::input(format!("{}: give --fs HZ, or a `{TIME_COLUMN}` column", self.origin)));
        };
        if t.len() < 2 {
            return Err(Error::input(format!("{}: `{TIME_COLUMN}` needs at least two samples", self.origin)));
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        let uneven = t.windows(2).map(|w| w[1] - w[0]).find(|d| (d - dt).abs() > 0.01 * dt.abs());
        if dt.is_nan() || dt <= 0.0 || uneven.is_some() {
            return Err(Error::input(format!(
                "{}: `{TIME_COLUMN}` is not uniformly increasing (mean step {dt} s); resample or give --fs",
                self.origin
            )));
        }
        Ok(1.0 / dt)
    }
}
