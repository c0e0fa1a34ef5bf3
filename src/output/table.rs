//! A small columnar table builder over arrow, and atomic Parquet files.
//!
//! Strings that repeat (classes, comfort levels, organ names) are dictionary-encoded;
//! integers are signed (Spark reads unsigned 64-bit integers as decimals).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::StringDictionaryBuilder;
use arrow_array::types::Int32Type;
use arrow_array::{Array, ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use crate::error::{Error, Result};

/// Values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Integers.
    Int(Vec<i64>),
    /// Integers with nulls where a row has none.
    NullableInt(Vec<Option<i64>>),
    /// Nullable floats (null where a path cannot give the value).
    Float(Vec<Option<f64>>),
    /// Dictionary-encoded strings.
    Category(Vec<String>),
    /// Dictionary-encoded strings with nulls where a row has none.
    NullableCategory(Vec<Option<String>>),
    /// Strings stored plain.
    Text(Vec<String>),
    /// Booleans.
    Bool(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Int(v) => v.len(),
            Values::NullableInt(v) => v.len(),
            Values::Float(v) => v.len(),
            Values::Category(v) | Values::Text(v) => v.len(),
            Values::NullableCategory(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }

    fn data_type(&self) -> DataType {
        match self {
            Values::Int(_) | Values::NullableInt(_) => DataType::Int64,
            Values::Float(_) => DataType::Float64,
            Values::Category(_) | Values::NullableCategory(_) => {
                DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
            }
            Values::Text(_) => DataType::Utf8,
            Values::Bool(_) => DataType::Boolean,
        }
    }

    fn to_array(&self) -> ArrayRef {
        match self {
            Values::Int(v) => Arc::new(Int64Array::from(v.clone())),
            Values::NullableInt(v) => Arc::new(Int64Array::from(v.clone())),
            Values::Float(v) => Arc::new(Float64Array::from(v.clone())),
            Values::Text(v) => Arc::new(StringArray::from(v.clone())),
            Values::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
            Values::Category(v) => {
                let mut b = StringDictionaryBuilder::<Int32Type>::new();
                for s in v {
                    b.append_value(s);
                }
                Arc::new(b.finish())
            }
            Values::NullableCategory(v) => {
                let mut b = StringDictionaryBuilder::<Int32Type>::new();
                for s in v {
                    b.append_option(s.as_deref());
                }
                Arc::new(b.finish())
            }
        }
    }
}

/// Named columns of equal length, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub(crate) columns: Vec<(String, Values)>,
}

impl Table {
    /// Appends the column `name`.
    pub fn push(&mut self, name: impl Into<String>, values: Values) {
        self.columns.push((name.into(), values));
    }

    /// Row `i` as a JSON object by column name (null where a value is absent).
    pub(crate) fn row_json(&self, i: usize) -> serde_json::Map<String, serde_json::Value> {
        use serde_json::Value as J;
        let number = |x: f64| serde_json::Number::from_f64(x).map_or(J::Null, J::Number);
        self.columns
            .iter()
            .map(|(name, values)| {
                let value = match values {
                    Values::Int(v) => J::from(v[i]),
                    Values::NullableInt(v) => v[i].map_or(J::Null, J::from),
                    Values::Float(v) => v[i].map_or(J::Null, number),
                    Values::Category(v) | Values::Text(v) => J::from(v[i].clone()),
                    Values::NullableCategory(v) => v[i].clone().map_or(J::Null, J::from),
                    Values::Bool(v) => J::from(v[i]),
                };
                (name.clone(), value)
            })
            .collect()
    }

    /// Rows of the table.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, v)| v.len())
    }

    pub(crate) fn schema(&self) -> Arc<Schema> {
        let fields: Vec<Field> = self
            .columns
            .iter()
            .map(|(name, v)| {
                Field::new(
                    name,
                    v.data_type(),
                    matches!(v, Values::Float(_) | Values::NullableInt(_) | Values::NullableCategory(_)),
                )
            })
            .collect();
        Arc::new(Schema::new(fields))
    }

    /// The table as one Arrow record batch.
    pub fn to_batch(&self) -> Result<RecordBatch> {
        let rows = self.rows();
        if let Some((name, _)) = self.columns.iter().find(|(_, v)| v.len() != rows) {
            return Err(Error::failed(format!("column {name} has a different length")));
        }
        let arrays: Vec<ArrayRef> = self.columns.iter().map(|(_, v)| v.to_array()).collect();
        Ok(RecordBatch::try_new(self.schema(), arrays)?)
    }
}

/// Provenance written into every Parquet file's key-value metadata.
pub(crate) type Metadata = Vec<(String, String)>;

/// The temporary name a file is written under before its rename: it does not end in
/// `.parquet`, so globs such as `scenarios/*.parquet` never see a half-written file.
pub(crate) fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write `batches` (one schema) to `path` atomically: a temporary file renamed into place, so
/// no reader ever sees a half-written file under the final name. Not made durable here: a
/// command makes everything it wrote durable at once with [`make_durable`].
pub(crate) fn write_parquet(
    path: &Path,
    schema: Arc<Schema>,
    batches: &[RecordBatch],
    metadata: &Metadata,
) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "create directory", e))?;
    }
    let tmp = temporary_path(path);
    let result = (|| -> Result<()> {
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, "create", e))?;
        let kv = metadata.iter().map(|(k, v)| KeyValue::new(k.clone(), v.clone())).collect();
        // Measured floats rarely repeat: a dictionary page for each float column doubled the
        // time to write a wide table and made its file larger.
        let props = schema
            .fields()
            .iter()
            .filter(|f| f.data_type() == &DataType::Float64)
            .fold(WriterProperties::builder(), |b, f| {
                b.set_column_dictionary_enabled(ColumnPath::from(f.name().as_str()), false)
            })
            .set_compression(Compression::ZSTD(ZstdLevel::default()))
            .set_key_value_metadata(Some(kv))
            .build();
        let mut writer = ArrowWriter::try_new(file, schema, Some(props))?;
        for b in batches {
            writer.write(b)?;
        }
        writer.into_inner()?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "rename into place", e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Make `files` (each already renamed into place) and the directories holding them survive a
/// power loss: fsyncs issued side by side, one thread each, so the filesystem's journal
/// commits them together (one commit's wait instead of one per file; `syncfs` would also
/// flush every other program's writes on that filesystem).
pub(crate) fn make_durable(files: &[PathBuf]) -> Result<()> {
    let mut dirs: Vec<PathBuf> = files.iter().filter_map(|f| f.parent().map(Path::to_path_buf)).collect();
    dirs.sort();
    dirs.dedup();
    let sync = |path: &PathBuf| -> Result<()> {
        File::open(path).and_then(|f| f.sync_all()).map_err(|e| Error::io(path, "sync", e))
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = files.iter().map(|f| scope.spawn(move || sync(f))).collect();
        handles.into_iter().try_for_each(|h| h.join().expect("an fsync thread panicked"))
    })?;
    dirs.iter().try_for_each(sync)
}

/// Write one table atomically.
pub fn write_table(path: &Path, table: &Table, metadata: &Metadata) -> Result<()> {
    write_parquet(path, table.schema(), &[table.to_batch()?], metadata)
}

/// Read a whole Parquet file; a missing, truncated or corrupt file is named in the error.
pub fn read_parquet(path: &Path) -> Result<(Arc<Schema>, Vec<RecordBatch>)> {
    let file = File::open(path).map_err(|e| Error::io(path, "open", e))?;
    let bad = |e: &dyn std::fmt::Display| Error::input(format!("{}: not a readable Parquet file: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| bad(&e))?;
    let schema = builder.schema().clone();
    let reader = builder.build().map_err(|e| bad(&e))?;
    let batches = reader.collect::<std::result::Result<Vec<_>, _>>().map_err(|e| bad(&e))?;
    Ok((schema, batches))
}

/// The key-value metadata of a Parquet file.
pub(crate) fn read_metadata(path: &Path) -> Result<Metadata> {
    let file = File::open(path).map_err(|e| Error::io(path, "open", e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| Error::input(format!("{}: not a readable Parquet file: {e}", path.display())))?;
    let kv = builder.metadata().file_metadata().key_value_metadata().cloned().unwrap_or_default();
    Ok(kv.into_iter().map(|k| (k.key, k.value.unwrap_or_default())).collect())
}

/// A column of a read-back table by name, as f64 (nulls as NaN; integers converted).
pub fn column_f64(batches: &[RecordBatch], name: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for b in batches {
        let col = b.column_by_name(name).ok_or_else(|| Error::input(format!("missing column `{name}`")))?;
        if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
            out.extend((0..a.len()).map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) }));
        } else if let Some(a) = col.as_any().downcast_ref::<Int64Array>() {
            out.extend((0..a.len()).map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) as f64 }));
        } else {
            return Err(Error::input(format!("column `{name}`: expected a number column")));
        }
    }
    Ok(out)
}

/// A boolean column by name (a null reads as false).
pub(crate) fn column_bool(batches: &[RecordBatch], name: &str) -> Result<Vec<bool>> {
    let mut out = Vec::new();
    for b in batches {
        let col = b.column_by_name(name).ok_or_else(|| Error::input(format!("missing column `{name}`")))?;
        let a = col
            .as_any()
            .downcast_ref::<BooleanArray>()
            .ok_or_else(|| Error::input(format!("column `{name}`: expected a boolean column")))?;
        out.extend((0..a.len()).map(|i| a.is_valid(i) && a.value(i)));
    }
    Ok(out)
}

/// A string column (dictionary-encoded or plain) by name; a null reads as an empty string.
pub fn column_str(batches: &[RecordBatch], name: &str) -> Result<Vec<String>> {
    Ok(column_opt_str(batches, name)?.into_iter().map(Option::unwrap_or_default).collect())
}

/// A nullable string column (dictionary-encoded or plain) by name.
pub fn column_opt_str(batches: &[RecordBatch], name: &str) -> Result<Vec<Option<String>>> {
    let mut out = Vec::new();
    for b in batches {
        let col = b.column_by_name(name).ok_or_else(|| Error::input(format!("missing column `{name}`")))?;
        if let Some(d) = col.as_any().downcast_ref::<DictionaryArray<Int32Type>>() {
            let values = d
                .values()
                .as_any()
                .downcast_ref::<StringArray>()
                .ok_or_else(|| Error::input(format!("column `{name}`: expected string dictionary values")))?;
            let keys = d.keys();
            out.extend(
                (0..keys.len()).map(|i| keys.is_valid(i).then(|| values.value(keys.value(i) as usize).to_string())),
            );
        } else if let Some(s) = col.as_any().downcast_ref::<StringArray>() {
            out.extend((0..s.len()).map(|i| s.is_valid(i).then(|| s.value(i).to_string())));
        } else {
            return Err(Error::input(format!("column `{name}`: expected a string column")));
        }
    }
    Ok(out)
}
