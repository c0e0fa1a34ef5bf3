//! How a sweep is computed: the method and the backend, chosen on the command line, reported
//! by the evaluator that ran and written into every dataset (manifest and scenarios table) by
//! the names their flags take.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Where the rides are integrated.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The f64 CPU reference path on all cores (rayon).
    Cpu,
    /// The GPU's f32 arithmetic on all CPU cores, eight rides per SIMD register instead of
    /// four: faster, within the GPU's tolerances of the reference (`validate --against cpu-f32`).
    CpuF32,
    /// The WGSL compute shader (f32) on a GPU adapter; a software adapter (lavapipe) is
    /// accepted and reported; no adapter is an error.
    Gpu,
    /// A hardware GPU when there is one, the f32 CPU lanes (`cpu-f32`) otherwise; the
    /// manifest records which ran and why.
    Auto,
}

/// How a ride's metrics are obtained.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Central-difference time integration over generated roads.
    Time,
    /// Expected values from the frequency response of the linear model (stationary ride).
    Spectral,
}

impl Backend {
    /// The flag value (`--backend cpu|cpu-f32|gpu|auto`), as datasets record it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::CpuF32 => "cpu-f32",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }
}

impl Method {
    /// The flag value (`--method time|spectral`), as datasets record it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Method::Time => "time",
            Method::Spectral => "spectral",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use clap::ValueEnum;

    use super::*;

    /// The flag, the dataset's text and the manifest's JSON are one name.
    #[test]
    fn flags_datasets_and_manifests_spell_each_choice_alike() {
        for b in Backend::value_variants() {
            let flag = b.to_possible_value().unwrap();
            assert_eq!(flag.get_name(), b.name());
            assert_eq!(serde_json::to_string(b).unwrap(), format!("\"{}\"", b.name()));
            assert_eq!(serde_json::from_str::<Backend>(&format!("\"{b}\"")).unwrap(), *b);
        }
        for m in Method::value_variants() {
            assert_eq!(m.to_possible_value().unwrap().get_name(), m.name());
            assert_eq!(serde_json::to_string(m).unwrap(), format!("\"{}\"", m.name()));
        }
    }
}
