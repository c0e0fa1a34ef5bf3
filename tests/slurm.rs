//! Scale-out on a real Slurm: `tests/slurm/slurm_test.sh` starts munged, slurmctld and slurmd
//! on loopback inside a private network and PID namespace (`unshare`), runs a 4-shard job
//! array with one shard made to fail, checks that `analyze` names it, re-runs it alone and
//! compares the dataset with a single-machine run. Needs root, Slurm and RIDESWEEP_PYTHON;
//! required (not skipped) when RIDESWEEP_SLURM=1, as `.ci/run` sets.

use std::process::Command;

fn available(cmd: &str) -> bool {
    Command::new("sh").arg("-c").arg(format!("command -v {cmd}")).output().is_ok_and(|o| o.status.success())
}

#[test]
fn job_array_with_a_failed_shard_recovers_to_the_single_machine_dataset() {
    let required = std::env::var("RIDESWEEP_SLURM").as_deref() == Ok("1");
    let python = std::env::var("RIDESWEEP_PYTHON").ok();
    let missing: Vec<&str> =
        ["slurmctld", "slurmd", "sbatch", "munged", "unshare", "ip"].into_iter().filter(|c| !available(c)).collect();
    if !missing.is_empty() || python.is_none() {
        let why = format!("missing {missing:?}, RIDESWEEP_PYTHON {}", if python.is_some() { "set" } else { "unset" });
        assert!(!required, "RIDESWEEP_SLURM=1 but {why}");
        eprintln!("SKIPPED: Slurm test ({why}); .ci/run installs slurmctld slurmd slurm-client munge");
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/slurm/slurm_test.sh");
    let out = Command::new("unshare")
        .args(["--net", "--pid", "--fork", "--mount-proc", "bash", script, env!("CARGO_BIN_EXE_ridesweep")])
        .arg(python.unwrap())
        .output()
        .expect("unshare runs");
    let text = format!("{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    assert!(text.contains("slurm test passed"), "{text}");
}
