//! One interface, three evaluators side by side: the CPU time integration (the f64
//! reference), the GPU time integration (the WGSL shader, f32) and the spectral expectation.
//! Each reads a prepared [`Plan`] and returns one [`ScenarioResult`] per scenario; [`select`]
//! is the one place a backend and method choice becomes an evaluator.

pub mod cpu;
pub mod gpu;
pub mod ring;
pub mod spectral;

use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::plan::Plan;

/// Something that turns scenarios into results: the CPU or GPU time integration, or the
/// spectral path.
pub trait Evaluator {
    /// "cpu" or "gpu".
    fn backend(&self) -> &str;
    /// "time" or "spectral".
    fn method(&self) -> &str;
    /// The GPU adapter, if any.
    fn adapter(&self) -> Option<String> {
        None
    }
    fn threads(&self) -> usize {
        rayon::current_num_threads()
    }
    /// Refuses a plan this evaluator cannot run, before anything is written.
    fn accepts(&self, _plan: &Plan) -> Result<()> {
        Ok(())
    }
    /// Results in the order of `scenarios`.
    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>>;
}

/// Where the rides are integrated.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The f64 CPU reference path on all cores (rayon).
    Cpu,
    /// The WGSL compute shader (f32) on a GPU adapter; a software adapter (lavapipe) is
    /// accepted and reported; no adapter is an error.
    Gpu,
    /// A hardware GPU when there is one, the CPU path otherwise.
    Auto,
}

/// How a ride's metrics are obtained.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Central-difference time integration over generated roads.
    Time,
    /// Expected values from the frequency response of the linear model (stationary ride).
    Spectral,
}

impl Backend {
    /// The flag value (`--backend cpu|gpu|auto`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }
}

impl Method {
    /// The flag value (`--method time|spectral`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Time => "time",
            Method::Spectral => "spectral",
        }
    }
}

/// The evaluator of a backend and method choice; refuses the spectral method on a GPU.
/// `verbose` says why `auto` fell back to the CPU (the probe is silent otherwise).
pub fn select(backend: Backend, method: Method, verbose: bool) -> Result<Box<dyn Evaluator>> {
    match (method, backend) {
        (Method::Spectral, Backend::Gpu) => {
            Err(Error::input("--method spectral runs on the CPU: use --backend cpu or auto"))
        }
        (Method::Spectral, _) => Ok(Box::new(spectral::SpectralEvaluator)),
        (Method::Time, Backend::Cpu) => Ok(Box::new(cpu::CpuEvaluator)),
        (Method::Time, Backend::Gpu) => Ok(Box::new(gpu::GpuEvaluator::new(true)?)),
        (Method::Time, Backend::Auto) => match gpu::GpuEvaluator::new(false) {
            Ok(gpu) => Ok(Box::new(gpu)),
            Err(e) => {
                if verbose {
                    eprintln!("ridesweep: --backend auto: {e}; running on the CPU");
                }
                Ok(Box::new(cpu::CpuEvaluator))
            }
        },
    }
}
