//! `ridesweep slurm`: scale a sweep out as a Slurm job array. Each array task runs
//! `ridesweep run --shard $SLURM_ARRAY_TASK_ID/N --resume` (N written into the script:
//! SLURM_ARRAY_TASK_COUNT is wrong when single tasks are re-run); `analyze` follows.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cli::run::{BackendArg, MethodArg};
use crate::cli::SlurmArgs;
use crate::error::{Error, Result};
use crate::output::dataset::write_atomic;

fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path).map_err(|e| Error::io(path, "resolve", e))
}

/// Quote for a POSIX shell.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn value_name<T: clap::ValueEnum>(v: T) -> String {
    v.to_possible_value().map(|p| p.get_name().to_string()).unwrap_or_default()
}

/// The job-array script.
pub fn sweep_script(exe: &Path, args: &SlurmArgs, scenario: &Path, out: &Path) -> Result<String> {
    let n = args.shards;
    let mut s = String::from("#!/bin/bash\n");
    writeln!(s, "#SBATCH --job-name=ridesweep").ok();
    writeln!(s, "#SBATCH --array=0-{}", n - 1).ok();
    writeln!(s, "#SBATCH --output={}/slurm/logs/%A_%a.out", out.display()).ok();
    for extra in &args.sbatch_args {
        writeln!(s, "#SBATCH {extra}").ok();
    }
    s.push_str("# Written by `ridesweep slurm`. Re-run a failed task K alone with: sbatch --array=K <this file>\n");
    s.push_str("set -euo pipefail\n");
    let mut cmd = format!(
        "exec {} run {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --resume --quiet --backend {} --method {}",
        sh(&exe.display().to_string()),
        sh(&scenario.display().to_string()),
        sh(&out.display().to_string()),
        value_name(args.backend),
        value_name(args.method),
    );
    if let Some(p) = &args.sweep.params.params {
        write!(cmd, " --params {}", sh(&absolute(p)?.display().to_string())).ok();
    }
    if let Some(p) = &args.sweep.organs {
        write!(cmd, " --organs {}", sh(&absolute(p)?.display().to_string())).ok();
    }
    if let Some(t) = args.sweep.threads {
        write!(cmd, " --threads {t}").ok();
    }
    writeln!(s, "{cmd}").ok();
    Ok(s)
}

/// The follow-up script: analyze once every task is done (submitted with a dependency).
pub fn analyze_script(exe: &Path, out: &Path) -> String {
    format!(
        "#!/bin/bash\n#SBATCH --job-name=ridesweep-analyze\n#SBATCH --output={}/slurm/logs/analyze_%j.out\n\
         set -euo pipefail\nexec {} analyze {}\n",
        out.display(),
        sh(&exe.display().to_string()),
        sh(&out.display().to_string())
    )
}

/// Entry point of `ridesweep slurm`: check the sweep, write the scripts, optionally submit.
pub fn slurm(args: SlurmArgs) -> Result<i32> {
    if args.shards == 0 {
        return Err(Error::input("--shards 0: expected at least one shard"));
    }
    // Everything a task would refuse is refused here, before anything is submitted.
    let sweep = args.sweep.load()?;
    if args.method == MethodArg::Spectral && args.backend == BackendArg::Gpu {
        return Err(Error::input("--method spectral runs on the CPU: use --backend cpu or auto"));
    }
    let exe = std::env::current_exe().map_err(|e| Error::failed(format!("cannot locate ridesweep itself: {e}")))?;
    let scenario = absolute(&args.sweep.scenario)?;
    let out = absolute(&args.out)?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| Error::io(&dir, "create directory", e))?;
    let sweep_path = dir.join("sweep.sbatch");
    let analyze_path = dir.join("analyze.sbatch");
    write_atomic(&sweep_path, sweep_script(&exe, &args, &scenario, &out)?.as_bytes())?;
    write_atomic(&analyze_path, analyze_script(&exe, &out).as_bytes())?;
    eprintln!(
        "ridesweep: {} scenarios in {} shards: wrote {} and {}",
        sweep.expansion.scenarios.len(),
        args.shards,
        sweep_path.display(),
        analyze_path.display()
    );
    if !args.submit {
        eprintln!(
            "submit with: sbatch {}  (then: sbatch --dependency=afterok:<job id> {})",
            sweep_path.display(),
            analyze_path.display()
        );
        return Ok(0);
    }
    // `sbatch --wait` returns when every task has ended, with the highest task exit code.
    let status = Command::new("sbatch")
        .arg("--wait")
        .arg(&sweep_path)
        .status()
        .map_err(|e| Error::failed(format!("cannot run sbatch: {e} (is Slurm installed and SLURM_CONF set?)")))?;
    if !status.success() {
        eprintln!("ridesweep: some array tasks failed (sbatch exit {:?}); checking the dataset", status.code());
    }
    let analysis = crate::analysis::report::analyze(&out).map_err(|e| {
        e.context(format!(
            "after the job array (re-run a failed task K with: sbatch --array=K {})",
            sweep_path.display()
        ))
    })?;
    crate::cli::print(&analysis.summary())?;
    Ok(0)
}
