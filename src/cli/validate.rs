//! `validate`: the GPU path against the CPU reference, or the time-domain path against the
//! spectral expectation. Exit code 1 when a metric is out of tolerance.

use clap::{Args, ValueEnum};
use serde::Serialize;

use super::run::SweepArgs;
use super::{print, print_json};
use crate::analysis::spectral::SpectralEvaluator;
use crate::analysis::validate::{
    compare_backends, compare_spectral, spectral_table, BackendReport, SPECTRAL_HEADLINE_METRICS,
};
use crate::error::{Error, Result};
use crate::solve::gpu::GpuEvaluator;
use crate::sweep::progress::Progress;
use crate::sweep::run::Evaluator;

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    /// GPU (f32 WGSL shader) against the CPU reference (f64), per metric.
    Gpu,
    /// CPU time integration against the spectral expectation, per group of seeds.
    Spectral,
}

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  ridesweep validate scenarios/quick.toml                  # GPU vs CPU\n  \
    ridesweep validate scenarios/convergence.toml --against spectral\n\n\
    GPU vs CPU prints, per metric, the largest relative difference, the scenario where it occurs and the\n\
    tolerance (with its reason in --json). Time vs spectral compares the mean over seeds with the\n\
    expectation, within t(0.995)·SE + 1 %. Exit code 1 when any metric fails.")]
pub struct ValidateArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// What to hold the CPU time integration against.
    #[arg(long, value_enum, default_value = "gpu")]
    pub against: Against,
    /// Spectral comparison: list every metric, not only OVTV, seat-z RMS, MSDV and the
    /// pelvis and abdomen band powers.
    #[arg(long)]
    pub all: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct SpectralReport {
    against: &'static str,
    scenarios: usize,
    pass: bool,
    metrics: Vec<crate::analysis::validate::SpectralDiff>,
}

/// Entry point of `ridesweep validate`.
pub fn validate(args: ValidateArgs) -> Result<i32> {
    let sweep = args.sweep.load()?;
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    let steps: u64 = scenarios.iter().map(|s| sweep.total_steps(s)).sum();
    let reference = {
        let progress = Progress::new(steps, args.quiet, "cpu");
        let r = sweep.run_cpu::<f64>(&scenarios, &progress)?;
        progress.finish();
        r
    };
    let pass = match args.against {
        Against::Gpu => {
            let mut gpu = GpuEvaluator::new(true)?;
            let progress = Progress::new(steps, args.quiet, "gpu");
            let candidate = gpu.evaluate(&sweep, &scenarios, &progress)?;
            progress.finish();
            let metrics = compare_backends(&reference, &candidate, sweep.welch.resolution_hz());
            let pass = metrics.iter().all(|m| m.pass);
            let report = BackendReport {
                reference: "cpu (f64)".into(),
                candidate: "gpu (f32)".into(),
                adapter: gpu.adapter(),
                scenarios: scenarios.len(),
                metrics,
                pass,
            };
            if args.json {
                print_json(&report)?;
            } else {
                print(&report.table())?;
            }
            pass
        }
        Against::Spectral => {
            let spectral = SpectralEvaluator.evaluate(&sweep, &scenarios, &Progress::hidden())?;
            let metrics = compare_spectral(&reference, &spectral);
            let pass = metrics.iter().all(|m| m.pass);
            if args.json {
                print_json(&SpectralReport { against: "spectral", scenarios: scenarios.len(), pass, metrics })?;
            } else {
                let subset = if args.all { None } else { Some(&SPECTRAL_HEADLINE_METRICS[..]) };
                let mut text = spectral_table(&metrics, subset);
                let failed = metrics.iter().filter(|m| !m.pass).count();
                text.push_str(&format!("{failed} of {} comparisons outside their bound\n", metrics.len()));
                print(&text)?;
            }
            pass
        }
    };
    if pass {
        Ok(0)
    } else {
        Err(Error::check("metrics outside their tolerance (see the table above)"))
    }
}
