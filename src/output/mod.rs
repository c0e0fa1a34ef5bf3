//! Files in and out: the Parquet dataset (tables, schema, directory layout, manifest) and the
//! measured records read in (the signals `evaluate` reads, road profiles).

pub mod columns;
pub(crate) mod dataset;
pub(crate) mod profile;
pub mod schema;
pub(crate) mod signals;
pub mod table;
pub(crate) mod text;
