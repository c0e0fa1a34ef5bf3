//! `ridesweep slurm`: scale a sweep out as a Slurm job array. Each array task runs
//! `ridesweep run --shard $SLURM_ARRAY_TASK_ID/N --resume` (N written into the script:
//! SLURM_ARRAY_TASK_COUNT is wrong when single tasks are re-run); `analyze` follows.
//! This module writes and submits the scripts; the command line fills [`SlurmOptions`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};
use crate::evaluate::{check_pair, Backend, Method};
use crate::output::dataset::write_atomic;

/// What every array task runs: the sweep, where it writes, and the options of `run`.
#[derive(Debug, Clone)]
pub(crate) struct SlurmOptions {
    pub(crate) scenario: PathBuf,
    pub(crate) out: PathBuf,
    /// Number of shards (array tasks).
    pub(crate) shards: u32,
    pub(crate) backend: Backend,
    pub(crate) method: Method,
    pub(crate) params: Option<PathBuf>,
    pub(crate) organs: Option<PathBuf>,
    pub(crate) threads: Option<usize>,
    /// Extra `#SBATCH` options.
    pub(crate) sbatch_args: Vec<String>,
}

/// The written scripts.
#[derive(Debug, Clone)]
pub(crate) struct SlurmScripts {
    /// The dataset directory, absolute.
    pub(crate) out: PathBuf,
    /// The job array.
    pub(crate) sweep: PathBuf,
    /// The follow-up `analyze`.
    pub(crate) analyze: PathBuf,
}

fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path).map_err(|e| Error::io(path, "resolve", e))
}

/// Quote for a POSIX shell.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The job-array script.
pub(crate) fn sweep_script(exe: &Path, opts: &SlurmOptions, scenario: &Path, out: &Path) -> Result<String> {
    let n = opts.shards;
    let mut s = String::from("#!/bin/bash\n");
    writeln!(s, "#SBATCH --job-name=ridesweep").ok();
    writeln!(s, "#SBATCH --array=0-{}", n - 1).ok();
    writeln!(s, "#SBATCH --output={}/slurm/logs/%A_%a.out", out.display()).ok();
    for extra in &opts.sbatch_args {
        writeln!(s, "#SBATCH {extra}").ok();
    }
    s.push_str("# Written by `ridesweep slurm`. Re-run a failed task K alone with: sbatch --array=K <this file>\n");
    s.push_str("set -euo pipefail\n");
    let mut cmd = format!(
        "exec {} run {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --resume --quiet --backend {} --method {}",
        sh(&exe.display().to_string()),
        sh(&scenario.display().to_string()),
        sh(&out.display().to_string()),
        opts.backend.name(),
        opts.method.name(),
    );
    if let Some(p) = &opts.params {
        write!(cmd, " --params {}", sh(&absolute(p)?.display().to_string())).ok();
    }
    if let Some(p) = &opts.organs {
        write!(cmd, " --organs {}", sh(&absolute(p)?.display().to_string())).ok();
    }
    if let Some(t) = opts.threads {
        write!(cmd, " --threads {t}").ok();
    }
    writeln!(s, "{cmd}").ok();
    Ok(s)
}

/// The follow-up script: analyze once every task is done (submitted with a dependency).
pub(crate) fn analyze_script(exe: &Path, out: &Path) -> String {
    format!(
        "#!/bin/bash\n#SBATCH --job-name=ridesweep-analyze\n#SBATCH --output={}/slurm/logs/analyze_%j.out\n\
         set -euo pipefail\nexec {} analyze {}\n",
        out.display(),
        sh(&exe.display().to_string()),
        sh(&out.display().to_string())
    )
}

/// Write `OUT/slurm/sweep.sbatch` and `OUT/slurm/analyze.sbatch` for `opts`; `exe` is the
/// ridesweep binary every task runs.
pub(crate) fn write_scripts(exe: &Path, opts: &SlurmOptions) -> Result<SlurmScripts> {
    if opts.shards == 0 {
        return Err(Error::input("--shards 0: expected at least one shard"));
    }
    check_pair(opts.backend, opts.method)?;
    let scenario = absolute(&opts.scenario)?;
    let out = absolute(&opts.out)?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| Error::io(&dir, "create directory", e))?;
    let scripts = SlurmScripts { sweep: dir.join("sweep.sbatch"), analyze: dir.join("analyze.sbatch"), out };
    write_atomic(&scripts.sweep, sweep_script(exe, opts, &scenario, &scripts.out)?.as_bytes())?;
    write_atomic(&scripts.analyze, analyze_script(exe, &scripts.out).as_bytes())?;
    Ok(scripts)
}

/// Submit the job array and wait for every task (`sbatch --wait`). A failed task is reported
/// here and named by the dataset check that follows (`analyze`).
pub(crate) fn submit_and_wait(scripts: &SlurmScripts) -> Result<()> {
    // `sbatch --wait` returns when every task has ended, with the highest task exit code.
    let status = Command::new("sbatch")
        .arg("--wait")
        .arg(&scripts.sweep)
        .status()
        .map_err(|e| Error::failed(format!("cannot run sbatch: {e} (is Slurm installed and SLURM_CONF set?)")))?;
    if !status.success() {
        eprintln!("ridesweep: some array tasks failed (sbatch exit {:?}); checking the dataset", status.code());
    }
    Ok(())
}
