//! `analyze`: the paper's results from a finished dataset.

use std::path::PathBuf;

use clap::Args;

use super::{print, print_json};
use crate::error::Result;

#[derive(Args, Debug)]
#[command(
    after_help = "Writes DIR/analysis/{partial_correlations,critical_speeds,msi_time,wavelengths,daily_exposure,road_holding,\n    holding_critical_speeds}.parquet and\n    prints a summary.\n\
    Refuses a dataset with missing shards and names them."
)]
pub struct AnalyzeArgs {
    /// Dataset directory written by `ridesweep run`.
    pub dir: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub msi: super::MsiFlag,
}

/// Entry point of `ridesweep analyze`.
pub fn analyze(args: AnalyzeArgs) -> Result<i32> {
    let analysis = crate::analysis::analyze::analyze(&args.dir, args.msi.into())?;
    if args.json {
        print_json(&analysis)?;
    } else {
        print(&analysis.summary())?;
    }
    Ok(0)
}
