//! Command-line interface: one clap subcommand per job, each with its entry point in a
//! module of its own. Exit codes: 0 success, 1 a check failed, 2 bad input or a failed run,
//! 130 interrupted.

mod analyze;
mod evaluate;
mod fit;
mod inspect;
mod report;
mod ride;
pub(crate) mod run;
mod validate;

use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::error::{Error, ErrorKind, Result};

/// ridesweep: how road roughness, speed and riding time shake a seated driver.
///
/// An 18-DOF driver–vehicle model (7-DOF full car, 11-DOF seated driver) on ISO 8608 random
/// roads with a 3D tyre-footprint contact, solved by central differences on the CPU or on a
/// GPU; evaluated by ISO 2631-1 (comfort OVTV, motion sickness MSDV/MSI) and by organ
/// resonance bands; results as a Parquet dataset.
///
/// Start with `ridesweep run scenarios/quick.toml --out out/quick`, `ridesweep analyze
/// out/quick` and `ridesweep report out/quick` (open out/quick/report/index.html).
#[derive(Parser, Debug)]
#[command(name = "ridesweep", version, about, long_about, max_term_width = 100)]
pub(crate) struct Cli {
    /// Say what the automatic choices found (e.g. which backend `--backend auto` runs, and why).
    #[arg(short, long, global = true)]
    pub(crate) verbose: bool,
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// `--msi`: which MSI `analyze` and `report` work with.
#[derive(clap::Args, Debug, Clone, Copy)]
pub(crate) struct MsiFlag {
    /// The MSI of the correlations, the riding times to MSI levels and the figures: `iso`
    /// (ISO 2631-1 Annex D, MSDV_z/3 of the seat's vertical axis, `msi_iso_pct`) or `paper`
    /// (the source paper's MSDV/3 of its five-channel total, `msi_pct`).
    #[arg(long, value_enum, default_value = "iso", value_name = "KIND")]
    pub(crate) msi: MsiArg,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub(crate) enum MsiArg {
    Iso,
    Paper,
}

impl From<MsiFlag> for crate::analysis::analyze::MsiKind {
    fn from(f: MsiFlag) -> Self {
        match f.msi {
            MsiArg::Iso => Self::Iso,
            MsiArg::Paper => Self::Paper,
        }
    }
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Show or check the physical parameters (defaults merged with --params FILE).
    Params(inspect::ParamsArgs),
    /// Natural frequencies, damping ratios and dominant DOFs of the model (18 DOFs; 19 on a suspension seat).
    Modal(inspect::ModalArgs),
    /// Generate an ISO 8608 road and write its lines and wheel inputs as Parquet.
    Road(inspect::RoadArgs),
    /// Run a sweep of scenarios and write the Parquet dataset.
    Run(run::RunArgs),
    /// Analyse a finished dataset: partial correlations, critical speeds, MSI vs time.
    Analyze(analyze::AnalyzeArgs),
    /// Record the time history of one scenario (wheel inputs, every DOF, the weighted axes).
    Ride(ride::RideArgs),
    /// Draw a dataset's figures and tables as a self-contained HTML page (plus SVG and PNG).
    Report(report::ReportArgs),
    /// Evaluate measured accelerations (CSV or Parquet) by ISO 2631-1.
    Evaluate(evaluate::EvaluateArgs),
    /// Run scenarios on two paths (CPU vs GPU, or time vs spectral) and compare the metrics.
    Validate(validate::ValidateArgs),
    /// Calibrate parameters to measured or published targets; write them as a --params file.
    Fit(fit::FitArgs),
    /// Write (and optionally submit) a Slurm job array that runs a sweep in shards.
    Slurm(run::SlurmArgs),
    /// Measure the solver's speed: scenario-steps per second on the CPU and GPU paths.
    Bench(run::BenchArgs),
}

/// Common option: a parameter file merged over the defaults.
#[derive(clap::Args, Debug, Clone, Default)]
pub(crate) struct ParamsFlag {
    /// Parameter file (TOML) overriding any subset of the defaults (`ridesweep params --dump`).
    #[arg(long, value_name = "FILE")]
    pub(crate) params: Option<PathBuf>,
}

/// Parse, run, map errors to exit codes.
pub fn main() -> i32 {
    quiet_vulkan_device_select();
    let cli = Cli::parse();
    match try_main(cli) {
        Ok(code) => code,
        Err(e) => {
            let prefix = match e.kind {
                ErrorKind::Check => "ridesweep: check failed",
                ErrorKind::Interrupted => "ridesweep",
                _ => "ridesweep: error",
            };
            eprintln!("{prefix}: {e}");
            e.exit_code()
        }
    }
}

/// Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` looks for a Wayland display
/// while adapters are enumerated and prints "XDG_RUNTIME_DIR is invalid or not set" when
/// there is none. ridesweep ranks the adapters itself, so without a usable XDG_RUNTIME_DIR
/// the layer is switched off (its documented `NODEVICE_SELECT=1`), unless the user set it.
/// Called first in `main`, before any thread exists.
fn quiet_vulkan_device_select() {
    let runtime_dir_usable = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    if !runtime_dir_usable && std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

fn try_main(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Params(a) => inspect::params(a),
        Command::Modal(a) => inspect::modal(a),
        Command::Road(a) => inspect::road(a),
        Command::Run(a) => run::run(a, cli.verbose),
        Command::Analyze(a) => analyze::analyze(a),
        Command::Ride(a) => ride::ride(a),
        Command::Report(a) => report::report(a),
        Command::Evaluate(a) => evaluate::evaluate(a),
        Command::Validate(a) => validate::validate(a),
        Command::Fit(a) => fit::fit(a),
        Command::Slurm(a) => run::slurm(a),
        Command::Bench(a) => run::bench(a),
    }
}

/// Print to stdout; a closed pipe (`ridesweep … | head`) is a normal end.
pub(crate) fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::failed(format!("stdout: {e}"))),
    }
}

/// Print a value as pretty JSON.
pub(crate) fn print_json(value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::failed(format!("JSON: {e}")))?;
    print(&(text + "\n"))
}
