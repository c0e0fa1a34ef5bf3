//! Files in and out: the Parquet dataset (tables, schema, directory layout, manifest) and the
//! measured records read in (the signals `evaluate` reads, road profiles).

pub mod columns;
pub mod dataset;
pub mod profile;
pub mod schema;
pub mod signals;
pub mod table;
pub mod text;
