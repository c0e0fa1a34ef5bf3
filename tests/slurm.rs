//! Scale-out on a real Slurm: `tests/slurm/slurm_test.sh` starts munged, slurmctld and slurmd
//! on loopback inside a private network and PID namespace (`unshare`), runs a 4-shard job
//! array with one shard made to fail, checks that `analyze` names it, re-runs it alone and
//! compares the dataset with a single-machine run. Needs root, Slurm and RIDESWEEP_PYTHON, so
//! it is ignored by default; `cargo test -- --ignored` (as `.ci/run` does) runs it and fails
//! when a prerequisite is missing.

use std::process::Command;

fn available(cmd: &str) -> bool {
    Command::new("sh").arg("-c").arg(format!("command -v {cmd}")).output().is_ok_and(|o| o.status.success())
}

#[test]
#[ignore = "needs root, Slurm, munge (.ci/run installs them) and RIDESWEEP_PYTHON"]
fn job_array_with_a_failed_shard_recovers_to_the_single_machine_dataset() {
    let python = std::env::var("RIDESWEEP_PYTHON").ok();
    let missing: Vec<&str> =
        ["slurmctld", "slurmd", "sbatch", "munged", "unshare", "ip"].into_iter().filter(|c| !available(c)).collect();
    assert!(
        missing.is_empty() && python.is_some(),
        "the Slurm test needs {missing:?} (apt-get install slurmctld slurmd slurm-client munge) and RIDESWEEP_PYTHON ({})",
        if python.is_some() { "set" } else { "unset" }
    );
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
