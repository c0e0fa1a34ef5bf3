//! `evaluate`: ISO 2631-1 metrics of measured accelerations.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use super::{print, print_json};
use crate::error::{Error, Result};
use crate::metrics::comfort::IsoAxis;
use crate::metrics::measured::{evaluate as evaluate_signals, ColumnReport};
use crate::metrics::weighting::Weighting;
use crate::output::signals::read_signals;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    ridesweep evaluate data/examples/seat_vibration.csv --axis seat_z=seat_z_m_s2 --axis back_z=back_z_m_s2 \\\n    \
    --axis feet_z=floor_z_m_s2 --axis seat_x=seat_x_m_s2\n  \
    ridesweep evaluate data/examples/seat_vibration.csv --weighting Wk --json\n\n\
    Columns are accelerations in m/s² (rad/s² for rotational axes); a `t_s` column gives the sampling\n\
    rate when --fs is omitted. Each column's mean (a DC-coupled accelerometer's 1 g) is removed and\n\
    reported; the weightings start from the state the record leaves them in, not at rest. Axes: seat_x seat_y seat_z seat_rx seat_ry seat_rz back_x back_y back_z\n\
    feet_x feet_y feet_z, each weighted as ISO 2631-1 prescribes (Wd, Wk, We, Wc) with its comfort factor.\n\
    MSDV/MSI use Wf on seat_z (ISO's MSI); the paper's total adds back_z and feet_z.")]
pub(crate) struct EvaluateArgs {
    /// CSV file with a header row, or a Parquet file (.parquet); every numeric column is a signal.
    pub(crate) input: PathBuf,
    /// Sampling rate (Hz); may be omitted when the file has a `t_s` column.
    #[arg(long)]
    pub(crate) fs: Option<f64>,
    /// Weight every (unmapped) column by this weighting: Wk, Wd, Wc, We, Wf or Wj.
    #[arg(long)]
    pub(crate) weighting: Option<String>,
    /// Map a column to an ISO axis: AXIS=COLUMN (repeatable).
    #[arg(long = "axis", value_name = "AXIS=COLUMN")]
    pub(crate) axes: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Entry point of `ridesweep evaluate`.
pub(crate) fn evaluate(args: EvaluateArgs) -> Result<i32> {
    let weighting = args.weighting.as_deref().map(str::parse::<Weighting>).transpose()?;
    let axes = args
        .axes
        .iter()
        .map(|spec| {
            let (axis, column) = spec
                .split_once('=')
                .ok_or_else(|| Error::input(format!("--axis {spec}: expected AXIS=COLUMN, e.g. seat_z=az")))?;
            Ok((axis.parse::<IsoAxis>().map_err(|e| e.context(format!("--axis {spec}")))?, column.trim().to_string()))
        })
        .collect::<Result<Vec<_>>>()?;
    let signals = read_signals(&args.input)?;
    let fs = signals.sampling_rate(args.fs)?;
    let report = evaluate_signals(&signals, fs, weighting, &axes)?;
    if args.json {
        print_json(&report)?;
        return Ok(0);
    }
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
    let mut s =
        format!("{}: {} samples at {} Hz ({:.1} s)\n", signals.origin, report.samples, report.fs_hz, report.duration_s);
    writeln!(
        s,
        "{:<20} {:<8} {:<8} {:>9} {:>9} {:>12} {:>9} {:>9} {:>7} {:>9}",
        "column", "axis", "weight", "mean", "rms", "weighted_rms", "vdv", "mtvv", "crest", "msdv"
    )
    .ok();
    for (name, value) in &report.columns {
        let c: ColumnReport = serde_json::from_value(value.clone()).expect("a column report");
        writeln!(
            s,
            "{:<20} {:<8} {:<8} {:>9.4} {:>9.4} {:>12} {:>9} {:>9} {:>7} {:>9}",
            name,
            c.axis.as_deref().unwrap_or("-"),
            c.weighting.as_deref().unwrap_or("-"),
            c.mean,
            c.rms,
            f(c.weighted_rms),
            f(c.vdv),
            f(c.mtvv),
            c.crest_factor.map_or("-".into(), |x| format!("{x:.2}")),
            f(c.msdv)
        )
        .ok();
    }
    for (point, value) in &report.point_vtv {
        writeln!(s, "point vibration total value, {point}: {:.4} m/s²", value.as_f64().unwrap_or(f64::NAN)).ok();
    }
    if let (Some(o), Some(level)) = (report.ovtv, &report.comfort_level) {
        writeln!(s, "OVTV {o:.4} m/s² ({})", level.replace('_', " ")).ok();
    }
    if let (Some(m), Some(msi)) = (report.msdv_z, report.msi_iso_pct) {
        writeln!(s, "MSI {msi:.3} % (ISO 2631-1 Annex D: K_m = 1/3 of the seat's vertical MSDV_z {m:.4} m/s^1.5)").ok();
    }
    if let (Some(m), Some(msi), Some(axes)) = (report.msdv, report.msi_pct, &report.msdv_axes) {
        writeln!(s, "paper's MSI {msi:.3} % (K_m of the root-sum-of-squares MSDV {m:.4} m/s^1.5 of {axes})").ok();
    }
    if let Some(m) = report.msdv_x {
        writeln!(s, "fore-aft MSDV (seat x through Wf, not in the total) {m:.4} m/s^1.5").ok();
    }
    if let Some(d) = report.spinal_dose {
        writeln!(
            s,
            "ISO 2631-5 spinal dose (seat z): D_z {:.3} m/s², 8-hour day D_zd {:.3} m/s², S_d {:.3} MPa",
            d.dz_m_s2, d.dzd_8h_m_s2, d.sd_mpa
        )
        .ok();
        let life = crate::metrics::spine::WorkingLife::default();
        writeln!(
            s,
            "  Annex C: R {:.3}, probability of an adverse health effect {:.1} % (a {} driver, {} h a day, {} days a \
             year for {} years from age {})",
            d.r_factor,
            100.0 * d.injury_probability,
            life.sex.name(),
            life.daily_hours,
            life.days_per_year,
            life.years,
            life.start_age_years
        )
        .ok();
    }
    if axes.is_empty() && weighting.is_none() {
        s.push_str("(unweighted: give --weighting W or --axis AXIS=COLUMN for ISO 2631-1 values)\n");
    }
    print(&s)?;
    Ok(0)
}
