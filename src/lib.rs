//! ridesweep: how road roughness, speed and riding time shake a seated driver.
//!
//! Layers, each importing only from those before it: [`error`] and [`progress`] →
//! [`dsp`] (scalar trait, second-order sections, decimation, Welch) → [`model`] → [`road`] → [`metrics`]
//! → [`scenario`] → [`output`] (Parquet tables, dataset, measured signals) → [`solve`]
//! (the shader's CPU twin, the GPU host, the spectral solver, the prepared plan) →
//! [`evaluate`] (the CPU, GPU and spectral evaluators behind one interface) → [`sweep`]
//! (shards, resume, Slurm, bench) → [`analysis`] (statistics, analyze, validation, the
//! targets file and the fit) →
//! [`cli`].

pub mod analysis;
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
