//! `ride`: the time history of one scenario as a Parquet table.

use std::path::PathBuf;

use clap::Args;

use super::print;
use super::run::SweepArgs;
use crate::error::ensure;
use crate::error::{Error, Result};
use crate::metrics::axes::AxisDefinition;
use crate::metrics::ride::metric_name;
use crate::metrics::ride::SIMULATED_AXES;
use crate::model::assembly::dof_name;
use crate::model::WHEELS;
use crate::output::columns as column;
use crate::output::table::{make_durable, write_table, Table, Values};
use crate::solve::record::{record_ride, RideSeries};

#[derive(Args, Debug)]
#[command(after_help = "Example (the source paper's Figure 8: the stomach at 120 km/h on class C):\n  \
                         ridesweep ride scenarios/quick.toml --id 32 --seconds 60 --out out/quick/ride-32.parquet\n  \
                         ridesweep report out/quick --ride out/quick/ride-32.parquet\n\n\
                         Columns: t_s, road_{fr,fl,rr,rl}_m, a_<dof> (m/s², rad/s² for pitch and roll) for every \
                         DOF (a_seat_frame_m_s2 on a suspension seat), a_floor_z_m_s2 (the floor at the seat \
                         mount), aw_<axis>_m_s2 (the comfort-weighted ISO axes), tyre_force_<wheel>_n (each tyre's contact \
                         force, static load included: negative where the linear tyre pulls on the road), \
                         suspension_travel_<wheel>_m (body corner minus wheel, from static, extension \
                         positive), seat_travel_m (a suspension seat's frame minus mount, from static, extension \
                         positive). The ride is the CPU reference \
                         path's, step for step (the same road, cursors and arithmetic as `run`).")]
pub(crate) struct RideArgs {
    #[command(flatten)]
    pub(crate) sweep: SweepArgs,
    /// The scenario_id to record (as in the dataset's scenarios table).
    #[arg(long)]
    pub(crate) id: u32,
    /// Seconds of the measured ride to record, from its start (default: the whole ride).
    #[arg(long, value_name = "S")]
    pub(crate) seconds: Option<f64>,
    /// The Parquet file to write.
    #[arg(long, value_name = "FILE")]
    pub(crate) out: PathBuf,
}

/// Entry point of `ridesweep ride`.
pub(crate) fn ride(args: RideArgs) -> Result<i32> {
    if let Some(s) = args.seconds {
        ensure!(s.is_finite() && s > 0.0, "--seconds {s}: expected a positive duration");
    }
    let plan = args.sweep.load()?;
    let count = plan.expansion.scenarios.len();
    let scenario = plan.expansion.scenarios.get(args.id as usize).ok_or_else(|| {
        Error::input(format!("--id {}: {} has scenarios 0 to {}", args.id, args.sweep.scenario.display(), count - 1))
    })?;
    let series = record_ride(&plan, scenario, args.seconds.unwrap_or(f64::INFINITY));
    let metadata = vec![
        ("ridesweep.scenario_file".into(), args.sweep.scenario.display().to_string()),
        ("ridesweep.scenario_key".into(), scenario.key()),
    ];
    write_table(&args.out, &series_table(&series, plan.file.file.solver.axes), &metadata)?;
    make_durable(std::slice::from_ref(&args.out))?;
    print(&format!(
        "ride {} ({}): {} samples ({:.1} s) -> {}\n",
        args.id,
        scenario.key(),
        series.acceleration.len(),
        series.acceleration.len() as f64 * series.dt_s,
        args.out.display()
    ))?;
    Ok(0)
}

fn series_table(series: &RideSeries, axes: AxisDefinition) -> Table {
    let values = |f: &dyn Fn(usize) -> f64| Values::Float((0..series.acceleration.len()).map(|i| Some(f(i))).collect());
    let mut t = Table::default();
    t.push(column::T_S, values(&|i| i as f64 * series.dt_s));
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("road_{wheel}_m"), values(&|i| series.road_m[i][w]));
    }
    for d in 0..series.acceleration.first().map_or(0, Vec::len) {
        let dof = dof_name(d);
        let unit = if dof == "pitch" || dof == "roll" { "rad_s2" } else { "m_s2" };
        t.push(format!("a_{dof}_{unit}"), values(&|i| series.acceleration[i][d]));
    }
    t.push("a_floor_z_m_s2", values(&|i| series.floor_z_m_s2[i]));
    if !series.seat_travel_m.is_empty() {
        t.push("seat_travel_m", values(&|i| series.seat_travel_m[i]));
    }
    for (a, axis) in SIMULATED_AXES.iter().enumerate() {
        t.push(metric_name::aw(*axis, axes), values(&|i| series.weighted[i][a]));
    }
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("tyre_force_{wheel}_n"), values(&|i| series.tyre_force_n[i][w]));
    }
    for (w, wheel) in WHEELS.iter().enumerate() {
        t.push(format!("suspension_travel_{wheel}_m"), values(&|i| series.suspension_travel_m[i][w]));
    }
    t
}
