//! `run`, `slurm` and `bench`: the sweep itself, its scale-out, and its speed.

use std::path::PathBuf;

use clap::Args;

use super::{print, ParamsFlag};
use crate::error::{Error, Result};
use crate::evaluate::{select, Backend, Method};
use crate::progress::install_signal_handler;
use crate::scenario::{Scenarios, Shard};
use crate::solve::plan::Plan;
use crate::sweep::run::{run as run_shard, RunOptions};
use crate::sweep::slurm::{submit_and_wait, write_scripts, SlurmOptions};

#[derive(Args, Debug, Clone)]
pub(crate) struct SweepArgs {
    /// Scenario file (TOML): see scenarios/quick.toml.
    pub(crate) scenario: PathBuf,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
    /// Organ table (TOML) replacing data/organs.toml.
    #[arg(long, value_name = "FILE")]
    pub(crate) organs: Option<PathBuf>,
    /// Worker threads of the CPU path (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
}

impl SweepArgs {
    pub(crate) fn load(&self) -> Result<Plan> {
        if let Some(n) = self.threads {
            if n == 0 {
                return Err(Error::input("--threads 0: expected at least one thread"));
            }
            // A second build in one process (tests) keeps the first pool.
            let _ = rayon::ThreadPoolBuilder::new().num_threads(n).build_global();
        }
        let file = Scenarios::load(&self.scenario)?;
        Plan::new(file, self.params.params.as_deref(), self.organs.as_deref())
    }
}

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  ridesweep run scenarios/quick.toml --out out/quick\n  \
    ridesweep run scenarios/paper.toml --out out/paper --shard 3/16 --backend gpu\n  \
    ridesweep run scenarios/paper.toml --out out/paper --shard 3/16 --resume   # after a kill\n\n\
    The dataset: OUT/scenarios, OUT/organs, OUT/dose (Parquet parts), OUT/manifest.json.\n\
    Ctrl-C finishes the current part and stops (a second Ctrl-C abandons it); --resume goes on.")]
pub(crate) struct RunArgs {
    #[command(flatten)]
    pub(crate) sweep: SweepArgs,
    /// Output dataset directory.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Which path integrates the rides: auto takes a hardware GPU, else cpu-f32 (within 1e-3 of the
    /// f64 reference `cpu`); the manifest records which ran and why.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) backend: Backend,
    /// Time integration or the spectral (frequency-domain) expectation.
    #[arg(long, value_enum, default_value = "time")]
    pub(crate) method: Method,
    /// Run only shard I of N (scenarios with id ≡ I mod N); N is always explicit.
    #[arg(long, default_value = "0/1")]
    pub(crate) shard: String,
    /// Keep the parts an interrupted run of this shard finished and compute only the rest.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Scenarios per resumable part (default: 4096 on a GPU; on the CPU about 5·10⁷
    /// scenario-steps of work, from 64 long rides to 4096 short ones; 64 spectral responses).
    #[arg(long)]
    pub(crate) part_size: Option<usize>,
    /// No progress bar and no summary line: nothing on success (errors still go to stderr).
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// Entry point of `ridesweep run`.
pub(crate) fn run(args: RunArgs, verbose: bool) -> Result<i32> {
    let shard: Shard = args.shard.parse()?;
    let plan = args.sweep.load()?;
    let mut evaluator = select(args.backend, args.method, verbose)?;
    install_signal_handler();
    let part_size = args.part_size;
    if part_size == Some(0) {
        return Err(Error::input("--part-size 0: expected at least one scenario per part"));
    }
    let opts = RunOptions { out: args.out.clone(), shard, resume: args.resume, part_size, quiet: args.quiet };
    let summary = run_shard(&plan, evaluator.as_mut(), &opts)?;
    let r = &summary.record;
    let how = match &r.adapter {
        Some(a) => format!("{} ({a})", r.backend),
        None => format!("{} ({} threads)", r.backend, r.threads),
    };
    // A run that is not sharded is the whole dataset: no shard to name.
    let done = if shard.count > 1 { format!("shard {shard}: ") } else { String::new() };
    let text = if summary.already_complete {
        format!("{} was already complete in {} (nothing to do)\n", shard.name(), args.out.display())
    } else {
        format!(
            "{done}{} scenarios in {:.1} s on {how}{} → {}\n",
            r.scenarios,
            r.wall_s,
            if r.resumed_parts > 0 { format!(", {} parts resumed", r.resumed_parts) } else { String::new() },
            args.out.display()
        )
    };
    if !args.quiet {
        eprint!("{text}");
    }
    Ok(0)
}

#[derive(Args, Debug)]
#[command(after_help = "Example:\n  ridesweep slurm scenarios/paper.toml --out /scratch/paper --shards 32 \
    --sbatch-arg=--time=02:00:00 --submit\n\n\
    Writes OUT/slurm/sweep.sbatch (a job array of N tasks, each `ridesweep run --shard $SLURM_ARRAY_TASK_ID/N`)\n\
    and OUT/slurm/analyze.sbatch. With --submit: submits the array, waits, then runs analyze.\n\
    Re-run one failed task with: sbatch --array=K OUT/slurm/sweep.sbatch")]
pub(crate) struct SlurmArgs {
    #[command(flatten)]
    pub(crate) sweep: SweepArgs,
    /// Output dataset directory (shared by all tasks).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Number of shards (array tasks).
    #[arg(long)]
    pub(crate) shards: u32,
    /// Backend of every task.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) backend: Backend,
    /// Method of every task.
    #[arg(long, value_enum, default_value = "time")]
    pub(crate) method: Method,
    /// Extra `#SBATCH` option, repeatable (e.g. --sbatch-arg=--partition=gpu).
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub(crate) sbatch_args: Vec<String>,
    /// Submit with sbatch, wait for the array, then run analyze.
    #[arg(long)]
    pub(crate) submit: bool,
}

/// Entry point of `ridesweep slurm`: check the sweep, write the scripts, optionally submit,
/// wait and analyse.
pub(crate) fn slurm(args: SlurmArgs) -> Result<i32> {
    // Everything a task would refuse is refused here, before anything is written or submitted.
    let plan = args.sweep.load()?;
    let opts = SlurmOptions {
        scenario: args.sweep.scenario.clone(),
        out: args.out.clone(),
        shards: args.shards,
        backend: args.backend,
        method: args.method,
        params: args.sweep.params.params.clone(),
        organs: args.sweep.organs.clone(),
        threads: args.sweep.threads,
        sbatch_args: args.sbatch_args.clone(),
    };
    let exe = std::env::current_exe().map_err(|e| Error::failed(format!("cannot locate ridesweep itself: {e}")))?;
    let scripts = write_scripts(&exe, &opts)?;
    eprintln!(
        "ridesweep: {} scenarios in {} shards: wrote {} and {}",
        plan.expansion.scenarios.len(),
        args.shards,
        scripts.sweep.display(),
        scripts.analyze.display()
    );
    if !args.submit {
        eprintln!(
            "submit with: sbatch {}  (then: sbatch --dependency=afterok:<job id> {})",
            scripts.sweep.display(),
            scripts.analyze.display()
        );
        return Ok(0);
    }
    submit_and_wait(&scripts)?;
    let analysis = crate::analysis::analyze::analyze(&scripts.out, Default::default()).map_err(|e| {
        e.context(format!(
            "after the job array (re-run a failed task K with: sbatch --array=K {})",
            scripts.sweep.display()
        ))
    })?;
    crate::analysis::analyze::write_analysis(&scripts.out.join("analysis"), &analysis)?;
    print(&analysis.summary())?;
    Ok(0)
}

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  ridesweep bench --scenarios 1,64,1024,8192 --sim-s 2\n  \
    ridesweep bench --cpu-only --scenarios 16 --lengths-s 60,600,3600,10800\n\n\
    Reports scenario-steps per second of the CPU path (one thread and all threads, four f64 rides per\n\
    task in SIMD lanes; cpu-f32: eight, in the GPU's arithmetic; cpu-scalar: one ride per task) and of\n\
    the GPU path, with the GPU time split into waiting for the device (kernel_s), reading the rides\n\
    back (xfer_s) and the host's own time (host_s) and, per simulated scenario-second, the host's CPU\n\
    time (host_us/sim-s: this thread and the rayon pool, not the driver's; wait_us/sim-s: its part\n\
    inside device waits) and the bytes read back (rb_B/sim-s) and road bytes written to the device\n\
    (up_B/sim-s); one core's time per (design point, speed) of the spectral path (ms/resp), each\n\
    measurement's peak memory (peak_MB), and a whole run of 16 rides phase by phase (run-16x60s).")]
pub(crate) struct BenchArgs {
    /// Batch sizes to measure (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,64,1024,8192")]
    pub(crate) scenarios: Vec<usize>,
    /// Simulated seconds per scenario (after a 1 s settle).
    #[arg(long = "sim-s", default_value_t = 2.0)]
    pub(crate) sim_s: f64,
    /// Then one 180 km/h ride of each of these lengths (s, comma-separated), its road generated
    /// in the timing: time against ride length, and peak memory (flat). E.g. 60,600,3600,10800.
    #[arg(long = "lengths-s", value_delimiter = ',')]
    pub(crate) lengths_s: Vec<f64>,
    /// Then one whole `ridesweep run` of 16 rides of this many seconds (after a 1 s settle) on
    /// the default backend, from the scenario file to the synced dataset, with its fixed costs
    /// itemised; 0 skips it.
    #[arg(long = "whole-run-s", default_value_t = 60.0)]
    pub(crate) whole_run_s: f64,
    /// Skip the GPU path.
    #[arg(long)]
    pub(crate) cpu_only: bool,
    /// Workgroup sizes of the GPU path's integrate pass to time it with (comma-separated, e.g.
    /// 32,64,128,256; default: the one runs use, 64). The table shows each as gpu/wgN.
    #[arg(long, value_delimiter = ',')]
    pub(crate) workgroups: Vec<u32>,
    /// Largest batch the CPU path is timed on (it is linear beyond a few per core).
    #[arg(long, default_value_t = 1024)]
    pub(crate) cpu_max: usize,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
}

/// Entry point of `ridesweep bench`.
pub(crate) fn bench(args: BenchArgs) -> Result<i32> {
    let report = crate::sweep::bench::bench(
        &args.scenarios,
        args.sim_s,
        &args.lengths_s,
        args.whole_run_s,
        args.cpu_only,
        args.cpu_max,
        &args.workgroups,
        args.params.params.as_deref(),
    )?;
    if args.json {
        super::print_json(&report)?;
    } else {
        print(&report.table())?;
    }
    Ok(0)
}
