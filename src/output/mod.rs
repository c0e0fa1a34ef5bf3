//! Files in and out: the Parquet dataset (tables, schema, directory layout, manifest) and the
//! measured signals `evaluate` reads.

pub mod dataset;
pub mod schema;
pub mod signals;
pub mod table;
