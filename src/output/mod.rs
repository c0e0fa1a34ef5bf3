//! The Parquet dataset: tables, schema, directory layout and manifest.

pub mod dataset;
pub mod schema;
pub mod table;
