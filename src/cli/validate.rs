//! `validate`: the GPU path or the f32 CPU lanes against the CPU reference, or the
//! time-domain path against the spectral expectation. Exit code 1 when a metric is out of tolerance.

use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::Args;

use super::run::SweepArgs;
use super::{print, print_json};
use crate::analysis::validate::{validate as run_validation, CANDIDATES};
use crate::error::{Error, Result};

/// `--against`: one value per validation candidate.
fn against_values() -> PossibleValuesParser {
    PossibleValuesParser::new(CANDIDATES.iter().map(|c| PossibleValue::new(c.name).help(c.help)))
}

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  ridesweep validate scenarios/quick.toml                  # GPU vs CPU\n  \
    ridesweep validate scenarios/quick.toml --against cpu-f32  # f32 CPU lanes vs CPU\n  \
    ridesweep validate scenarios/convergence.toml --against spectral\n\n\
    Results are paired by scenario id: a missing, extra or duplicated scenario is an error (exit 2).\n\
    GPU (or cpu-f32) vs CPU prints, per metric, the largest relative difference, the scenario where it\n\
    occurs and the tolerance (with its reason in --json). Time vs spectral compares the mean over seeds with the\n\
    expectation within 4 σ/√seeds + 1 %, and each seed within 4.5 σ + 1 %, σ the scatter of one ride\n\
    that the spectral path predicts. Exit code 1 when any metric fails.")]
pub(crate) struct ValidateArgs {
    #[command(flatten)]
    pub(crate) sweep: SweepArgs,
    /// What to hold the CPU time integration against.
    #[arg(long, default_value = "gpu", value_parser = against_values())]
    pub(crate) against: String,
    /// Spectral comparison: list every metric, not only OVTV, seat-z RMS, MSDV and the
    /// pelvis and abdomen band powers.
    #[arg(long)]
    pub(crate) all: bool,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Entry point of `ridesweep validate`.
pub(crate) fn validate(args: ValidateArgs) -> Result<i32> {
    let plan = args.sweep.load()?;
    let candidate = CANDIDATES.iter().find(|c| c.name == args.against).expect("clap accepts only candidates");
    let validation = run_validation(&plan, candidate, args.quiet)?;
    if args.json {
        print_json(&validation)?;
    } else {
        print(&validation.text(args.all))?;
    }
    if validation.pass() {
        Ok(0)
    } else {
        Err(Error::check("metrics outside their tolerance (see the table above)"))
    }
}
