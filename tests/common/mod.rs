//! Helpers the integration tests share: run the built binary from the repository root.
#![allow(dead_code)]

use std::process::{Command, Output};

/// `ridesweep` as a command, from the repository root, with a private XDG_RUNTIME_DIR.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ridesweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR")).env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// Run `ridesweep ARGS` to completion.
pub fn ridesweep(args: &[&str]) -> Output {
    command().args(args).output().expect("ridesweep runs")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert exit code 2 with a message on stderr that contains every one of `needles`.
pub fn refused(o: &Output, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stdout: {}\nstderr: {}", stdout(o), stderr(o));
    for n in needles {
        assert!(stderr(o).contains(n), "stderr lacks `{n}`: {}", stderr(o));
    }
}

/// Run scenarios/quick.toml on the CPU into `dir`/quick and return that path.
pub fn run_quick(dir: &std::path::Path) -> std::path::PathBuf {
    let out = dir.join("quick");
    let o = ridesweep(&["run", "scenarios/quick.toml", "--out", out.to_str().unwrap(), "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}
