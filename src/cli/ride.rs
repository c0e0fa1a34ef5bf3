//! `ride`: the time history of one scenario as a Parquet table.

use std::path::PathBuf;

use clap::Args;

use super::print;
use super::run::SweepArgs;
use crate::api;
use crate::error::Result;
use crate::output::table::{make_durable, write_table};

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
    let plan = args.sweep.load()?;
    let ride = api::ride(&plan, args.id, args.seconds, &api::RideArguments { id: "--id", seconds: "--seconds" })?;
    let metadata = vec![
        ("ridesweep.scenario_file".into(), args.sweep.scenario.display().to_string()),
        ("ridesweep.scenario_key".into(), ride.key.clone()),
    ];
    write_table(&args.out, &ride.table, &metadata)?;
    make_durable(std::slice::from_ref(&args.out))?;
    print(&format!(
        "ride {} ({}): {} samples ({:.1} s) -> {}\n",
        args.id,
        ride.key,
        ride.table.rows(),
        ride.table.rows() as f64 * plan.dt_s,
        args.out.display()
    ))?;
    Ok(0)
}
