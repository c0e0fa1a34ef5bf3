//! Helpers the integration tests share: run the built binary from the repository root.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use arrow_array::RecordBatch;
use ridesweep::output::table::read_parquet;
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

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

/// Run the scenario file `file` on the CPU into `out`.
pub fn run_cpu(file: &Path, out: &Path) {
    let o = ridesweep(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}: {}", file.display(), stderr(&o));
}

/// Run scenarios/quick.toml on the CPU into `dir`/quick and return that path.
pub fn run_quick(dir: &Path) -> PathBuf {
    let out = dir.join("quick");
    run_cpu(Path::new("scenarios/quick.toml"), &out);
    out
}

/// Write `text` to `dir`/`name` and return the path as a command-line argument.
pub fn write_file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// Write `text` to `dir`/`name`.toml, run it on the CPU into `dir`/`name` and return that path.
pub fn run_text(dir: &Path, name: &str, text: &str) -> PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(name);
    run_cpu(&file, &out);
    out
}

/// The response of a linear system to `inputs` (records at spacing `dt_s`), computed in the
/// frequency domain: each input zero-padded to a power of two at least 4× its length (so a
/// transient response dies out before it wraps), output o = Σ_i h(f)[o][i]·X_i(f) on bins
/// 0..=n/2, mirrored as conjugates, transformed back. Returns every output over all n samples.
pub fn response_by_fft(inputs: &[Vec<f64>], dt_s: f64, mut h: impl FnMut(f64) -> Vec<Vec<Complex64>>) -> Vec<Vec<f64>> {
    let len = inputs.iter().map(Vec::len).max().unwrap_or(0);
    let n = (4 * len).next_power_of_two();
    let mut planner = FftPlanner::new();
    let (forward, inverse) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    let spectra: Vec<Vec<Complex64>> = inputs
        .iter()
        .map(|x| {
            let mut s: Vec<Complex64> = (0..n).map(|i| Complex64::new(x.get(i).copied().unwrap_or(0.0), 0.0)).collect();
            forward.process(&mut s);
            s
        })
        .collect();
    let mut outputs: Vec<Vec<Complex64>> = Vec::new();
    for k in 0..=n / 2 {
        let gains = h(k as f64 / (n as f64 * dt_s));
        if k == 0 {
            outputs = vec![vec![Complex64::new(0.0, 0.0); n]; gains.len()];
        }
        for (out, row) in outputs.iter_mut().zip(&gains) {
            out[k] = row.iter().zip(&spectra).map(|(g, x)| g * x[k]).sum();
            if k > 0 && k < n / 2 {
                out[n - k] = out[k].conj();
            }
        }
    }
    outputs
        .into_iter()
        .map(|mut y| {
            inverse.process(&mut y);
            y.iter().map(|c| c.re / n as f64).collect()
        })
        .collect()
}

/// Table `name` of a single-shard dataset: its one part.
pub fn table(dataset: &Path, name: &str) -> Vec<RecordBatch> {
    let part = std::fs::read_dir(dataset.join(name)).unwrap().next().unwrap().unwrap().path();
    read_parquet(&part).unwrap().1
}

/// Check every figure of a report as an engineer reads it: each legend entry has data, and
/// each x–y axis without fixed bounds spans the data it draws with at most 10 % to spare.
/// The report's options with the defaults a user gets, and `ride` drawn if given.
pub fn report_options(ride: Option<PathBuf>) -> ridesweep::report::ReportOptions {
    ridesweep::report::ReportOptions {
        class: None,
        speed_kmh: None,
        ride,
        segment: "abdomen".into(),
        msi: Default::default(),
    }
}

pub fn figures_read_as_drawn(sections: &[ridesweep::report::Section]) {
    use ridesweep::report::figure::{xy_ranges, BarPlot, Plot, XyPlot};
    for f in sections.iter().flat_map(|s| &s.figures) {
        for name in f.plot.legend() {
            let has_data = match &f.plot {
                Plot::Xy(XyPlot { series, .. }) => {
                    series.iter().any(|s| s.name == name && s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()))
                }
                Plot::Bars(BarPlot { groups, values, .. }) => {
                    let g = groups.iter().position(|g| *g == name).unwrap();
                    values.iter().any(|row| row[g].is_finite())
                }
            };
            assert!(has_data, "{}: legend entry {name:?} without data", f.name);
        }
        let Plot::Xy(XyPlot { x, y, series, markers, .. }) = &f.plot else { continue };
        let (x_drawn, y_drawn) = xy_ranges(x, y, series, markers);
        for (axis, drawn, of) in [(x, x_drawn, 0), (y, y_drawn, 1)] {
            if axis.bounds.is_some() {
                continue;
            }
            let unit = |v: f64| if axis.log { v.log10() } else { v };
            let values: Vec<f64> = series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| if of == 0 { p.0 } else { p.1 }))
                .chain(markers.iter().map(|m| if of == 0 { m.x } else { m.y }))
                .filter(|v| v.is_finite() && (!axis.log || *v > 0.0))
                .map(unit)
                .collect();
            let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
            if values.len() < 2 || hi <= lo {
                continue;
            }
            let (d0, d1) = (unit(drawn.0), unit(drawn.1));
            assert!(d0 <= lo && d1 >= hi, "{}: axis {} drawn {drawn:?} misses data", f.name, axis.label);
            assert!(
                (d1 - d0) <= 1.1 * (hi - lo),
                "{}: axis {:?} drawn over {:.4}..{:.4}, the data {:.4}..{:.4}",
                f.name,
                axis.label,
                d0,
                d1,
                lo,
                hi
            );
        }
    }
}
