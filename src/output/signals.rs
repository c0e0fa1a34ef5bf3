//! Measured signals from files, for `evaluate`, and the numeric columns of any measured record
//! (signals, road profiles): those of a CSV (with a header row) or a Parquet file, refused
//! when a sample is not finite.

use std::path::Path;

use arrow_array::Array;

use super::table::read_parquet;
use crate::error::{Error, Result};
use crate::metrics::signals::{refuse_non_finite, Signals};

/// Read `path`: Parquet when it ends in `.parquet`/`.pq`, CSV otherwise.
pub(crate) fn read_signals(path: &Path) -> Result<Signals> {
    Signals::from_columns(path.display().to_string(), read_columns(path)?)
}

/// The numeric columns of `path` (Parquet when it ends in `.parquet`/`.pq`, CSV otherwise),
/// every sample finite.
pub(crate) fn read_columns(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let columns = if ext == "parquet" || ext == "pq" { read_parquet_columns(path)? } else { read_csv(path)? };
    refuse_non_finite(&path.display().to_string(), &columns)?;
    Ok(columns)
}

fn read_csv(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let origin = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "open", e))?;
    let mut reader = csv::ReaderBuilder::new().has_headers(true).trim(csv::Trim::All).from_reader(file);
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| Error::input(format!("{origin}: cannot read the header row: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if headers.is_empty() {
        return Err(Error::input(format!("{origin}: empty file (expected a header row)")));
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
    // A column is numeric when its first value parses; later non-numbers are errors.
    let mut numeric: Option<Vec<bool>> = None;
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| Error::input(format!("{origin}: line {line}: {e}")))?;
        let is_numeric = numeric.get_or_insert_with(|| record.iter().map(|f| f.parse::<f64>().is_ok()).collect());
        for (c, field) in record.iter().enumerate() {
            if !is_numeric[c] {
                continue;
            }
            let v: f64 = field.parse().map_err(|_| {
                Error::input(format!("{origin}: line {line}, column `{}`: `{field}` is not a number", headers[c]))
            })?;
            values[c].push(v);
        }
    }
    let numeric = numeric.unwrap_or_default();
    Ok(headers.into_iter().zip(values).zip(numeric).filter(|(_, n)| *n).map(|(c, _)| c).collect())
}

fn read_parquet_columns(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let (schema, batches) = read_parquet(path)?;
    let mut out = Vec::new();
    for field in schema.fields() {
        if field.data_type().is_numeric() {
            let mut values = Vec::new();
            for b in &batches {
                let col = b.column_by_name(field.name()).expect("schema column");
                if let Some(i) = (0..col.len()).find(|&i| col.is_null(i)) {
                    return Err(Error::input(format!(
                        "{}: column `{}`, sample {}: the cell is empty (null)",
                        path.display(),
                        field.name(),
                        values.len() + i
                    )));
                }
                let cast = arrow_cast_f64(col.as_ref()).ok_or_else(|| {
                    Error::input(format!(
                        "{}: column `{}`: unsupported numeric type {}",
                        path.display(),
                        field.name(),
                        field.data_type()
                    ))
                })?;
                values.extend(cast);
            }
            out.push((field.name().clone(), values));
        }
    }
    Ok(out)
}

/// Numeric arrow arrays as f64 (nulls are refused before).
fn arrow_cast_f64(array: &dyn arrow_array::Array) -> Option<Vec<f64>> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::*;
    use arrow_schema::DataType as D;
    macro_rules! prim {
        ($t:ty) => {{
            let a = array.as_primitive::<$t>();
            Some((0..a.len()).map(|i| a.value(i) as f64).collect())
        }};
    }
    match array.data_type() {
        D::Float64 => prim!(Float64Type),
        D::Float32 => prim!(Float32Type),
        D::Int64 => prim!(Int64Type),
        D::Int32 => prim!(Int32Type),
        D::Int16 => prim!(Int16Type),
        D::Int8 => prim!(Int8Type),
        D::UInt64 => prim!(UInt64Type),
        D::UInt32 => prim!(UInt32Type),
        D::UInt16 => prim!(UInt16Type),
        D::UInt8 => prim!(UInt8Type),
        _ => None,
    }
}
