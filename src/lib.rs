//! ridesweep: how road roughness, speed and riding time shake a seated driver.
//!
//! Layers, each importing only from those before it: [`error`] and [`progress`] →
//! [`dsp`] (scalar trait, second-order sections, decimation, Welch) → [`model`] → [`road`] → [`metrics`]
//! → [`scenario`] → [`output`] (Parquet tables, dataset, measured signals) → [`solve`]
//! (the shader's CPU twin, the GPU host, the spectral solver, the prepared plan) →
//! [`evaluate`] (the CPU, GPU and spectral evaluators behind one interface) → [`sweep`]
//! (shards, resume, Slurm, bench) → [`analysis`] (statistics, analyze, validation, the
//! targets file and the fit) → [`report`] (the HTML report and its figures) → [`api`] (the
//! in-process interface the Python module calls) → [`cli`].
//! `tests/layers.rs` holds every `use crate::…` to [`LAYERS`].

#![warn(missing_docs)]
// The internals are documented too (`cargo doc --document-private-items`), so a public item
// may link to a crate-private one.
#![allow(rustdoc::private_intra_doc_links)]

pub mod analysis;
pub mod api;
pub mod cli;
pub mod dsp;
pub mod error;
pub mod evaluate;
pub mod metrics;
pub mod model;
pub mod output;
pub mod progress;
pub mod report;
pub mod road;
pub mod scenario;
pub mod solve;
pub mod sweep;

/// The layer order, lowest first: a module may import from those before it, never after.
pub const LAYERS: &[&str] = &[
    "error", "progress", "dsp", "model", "road", "metrics", "scenario", "output", "solve", "evaluate", "sweep",
    "analysis", "report", "api", "cli",
];
