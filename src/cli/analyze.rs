//! `analyze`: the paper's results from a finished dataset.

use std::path::PathBuf;

use clap::Args;

use super::{print, print_json};
use crate::analysis::analyze::write_analysis;
use crate::error::Result;

#[derive(Args, Debug)]
#[command(
    after_help = "Writes OUT/{partial_correlations,critical_speeds,msi_time,wavelengths,daily_exposure,road_holding,\n    holding_critical_speeds}.parquet (OUT: --out, default DIR/analysis) and prints a summary.\n\
    Reads the dataset and writes nothing else into it, so a read-only dataset (an archive, a shared\n    volume) is analysed with --out elsewhere. Refuses a dataset with missing shards and names them."
)]
pub(crate) struct AnalyzeArgs {
    /// Dataset directory written by `ridesweep run`.
    pub(crate) dir: PathBuf,
    /// Directory of the analysis tables (default: DIR/analysis).
    #[arg(long, value_name = "ANALYSIS_DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) msi: super::MsiFlag,
}

/// Entry point of `ridesweep analyze`.
pub(crate) fn analyze(args: AnalyzeArgs) -> Result<i32> {
    let analysis = crate::analysis::analyze::analyze(&args.dir, args.msi.into())?;
    write_analysis(&args.out.unwrap_or_else(|| args.dir.join("analysis")), &analysis)?;
    if args.json {
        print_json(&analysis)?;
    } else {
        print(&analysis.summary())?;
    }
    Ok(0)
}
