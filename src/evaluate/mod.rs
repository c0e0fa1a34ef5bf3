//! One interface, three evaluators side by side: the CPU time integration (the f64
//! reference, or the GPU's f32 arithmetic in twice the lanes), the GPU time integration (the
//! WGSL shader, f32) and the spectral expectation.
//! Each reads a prepared [`Plan`] and returns one [`ScenarioResult`] per scenario; [`select`]
//! is the one place a backend and method choice becomes an evaluator.

pub mod cpu;
pub mod gpu;
pub(crate) mod ring;
pub mod spectral;

use crate::error::{Error, Result};
use crate::progress::Progress;
pub(crate) use crate::scenario::{Backend, Method};
use crate::scenario::{Scenario, ScenarioResult};
use crate::solve::plan::Plan;

/// Something that turns scenarios into results: the CPU or GPU time integration, or the
/// spectral path.
pub trait Evaluator {
    /// The backend that runs (never [`Backend::Auto`]).
    fn backend(&self) -> Backend;
    /// The method it runs: time integration or the spectral path.
    fn method(&self) -> Method;
    /// The GPU adapter, if any.
    fn adapter(&self) -> Option<String> {
        None
    }
    /// Worker threads it uses on the host.
    fn threads(&self) -> usize {
        rayon::current_num_threads()
    }
    /// Refuses a plan this evaluator cannot run, before anything is written (the time paths
    /// run every plan; the spectral path has its refusals).
    fn accepts(&self, _plan: &Plan) -> Result<()> {
        Ok(())
    }
    /// Results in the order of `scenarios`.
    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>>;
    /// Why `--backend auto` chose this evaluator (None where the backend was named).
    fn chosen_because(&self) -> Option<String> {
        None
    }
}

/// An evaluator `--backend auto` chose, with the reason (recorded in the manifest).
struct Chosen {
    inner: Box<dyn Evaluator>,
    because: String,
}

impl Evaluator for Chosen {
    fn backend(&self) -> Backend {
        self.inner.backend()
    }
    fn method(&self) -> Method {
        self.inner.method()
    }
    fn adapter(&self) -> Option<String> {
        self.inner.adapter()
    }
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    fn accepts(&self, plan: &Plan) -> Result<()> {
        self.inner.accepts(plan)
    }
    fn evaluate(&mut self, plan: &Plan, scenarios: &[&Scenario], progress: &Progress) -> Result<Vec<ScenarioResult>> {
        self.inner.evaluate(plan, scenarios, progress)
    }
    fn chosen_because(&self) -> Option<String> {
        Some(self.because.clone())
    }
}

/// Refuses a backend that cannot run `method`: the spectral path is the CPU's, in f64.
pub(crate) fn check_pair(backend: Backend, method: Method) -> Result<()> {
    if method == Method::Spectral && matches!(backend, Backend::Gpu | Backend::CpuF32) {
        return Err(Error::input("--method spectral runs on the CPU in f64: use --backend cpu or auto"));
    }
    Ok(())
}

/// The evaluator of a backend and method choice; refuses the pairs [`check_pair`] refuses.
/// `auto` takes a hardware GPU, else the f32 CPU lanes (within 10⁻³ of the f64 reference,
/// and the fastest CPU path); `verbose` says which and why (the probe is silent otherwise).
pub(crate) fn select(backend: Backend, method: Method, verbose: bool) -> Result<Box<dyn Evaluator>> {
    check_pair(backend, method)?;
    let evaluator: Box<dyn Evaluator> = match (method, backend) {
        (Method::Spectral, _) => return Ok(Box::new(spectral::SpectralEvaluator)),
        (Method::Time, Backend::Cpu) => return Ok(Box::new(cpu::CpuEvaluator::Reference)),
        (Method::Time, Backend::CpuF32) => return Ok(Box::new(cpu::CpuEvaluator::F32)),
        (Method::Time, Backend::Gpu) => return Ok(Box::new(gpu::GpuEvaluator::new(true)?)),
        (Method::Time, Backend::Auto) => match gpu::GpuEvaluator::new(false) {
            Ok(gpu) => {
                let because = format!("a hardware GPU adapter: {}", gpu.adapter().unwrap_or_default());
                Box::new(Chosen { inner: Box::new(gpu), because })
            }
            Err(e) => Box::new(Chosen {
                inner: Box::new(cpu::CpuEvaluator::F32),
                because: format!(
                    "{e}; the f32 CPU lanes instead (within 1e-3 of the f64 reference, `validate --against \
                     cpu-f32`; `--backend cpu` runs the reference)"
                ),
            }),
        },
    };
    if verbose {
        eprintln!(
            "ridesweep: --backend auto runs {}: {}",
            evaluator.backend(),
            evaluator.chosen_because().unwrap_or_default()
        );
    }
    Ok(evaluator)
}
