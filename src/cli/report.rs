//! `report`: draw a dataset's figures and tables into DIR/report/ (or --out).

use std::path::PathBuf;

use clap::Args;

use super::print;
use crate::error::Result;
use crate::report::{write_report, ReportOptions};

#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  ridesweep run scenarios/quick.toml --out out/quick && ridesweep report out/quick\n  \
                         ridesweep report out/paper --class C --speed-kmh 120\n  \
                         ridesweep ride scenarios/quick.toml --id 32 --out out/quick/ride-32.parquet && \
                         ridesweep report out/quick --ride out/quick/ride-32.parquet\n\n\
                         Open DIR/report/index.html in a browser: it is self-contained (figures inline as SVG); \
                         every figure is also written as DIR/report/NAME.svg and NAME.png."
)]
pub(crate) struct ReportArgs {
    /// A complete dataset folder (what `ridesweep run --out` wrote).
    pub(crate) dir: PathBuf,
    /// Roughness class of the segment spectra (default: the roughest in the dataset).
    #[arg(long, value_name = "CLASS")]
    pub(crate) class: Option<String>,
    /// Speed of the segment spectra (default: the class's highest) and of the model's frequency
    /// responses (default: the dataset's median speed).
    #[arg(long, value_name = "KMH")]
    pub(crate) speed_kmh: Option<f64>,
    /// A time history written by `ridesweep ride`: its segment acceleration and PSD are drawn.
    #[arg(long, value_name = "FILE")]
    pub(crate) ride: Option<PathBuf>,
    /// Directory of the report (default: DIR/report); a read-only dataset is reported elsewhere.
    #[arg(long, value_name = "REPORT_DIR")]
    pub(crate) out: Option<PathBuf>,
    /// The driver segment drawn from --ride.
    #[arg(long, default_value = "abdomen")]
    pub(crate) segment: String,
    #[command(flatten)]
    pub(crate) msi: super::MsiFlag,
}

/// Entry point of `ridesweep report`.
pub(crate) fn report(args: ReportArgs) -> Result<i32> {
    let options = ReportOptions {
        class: args.class,
        speed_kmh: args.speed_kmh,
        ride: args.ride,
        segment: args.segment,
        msi: args.msi.into(),
    };
    let out = args.out.unwrap_or_else(|| args.dir.join("report"));
    let summary = write_report(&args.dir, &out, &options)?;
    let mut text = format!("report: {} figures -> {}\n", summary.figures, summary.index.display());
    for line in &summary.absent {
        text += &format!("  not drawn: {line}\n");
    }
    print(&text)?;
    Ok(0)
}
