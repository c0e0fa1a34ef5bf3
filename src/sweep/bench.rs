//! `ridesweep bench`: scenario-steps per second of the CPU path (one thread, all threads) and
//! of the GPU path as the batch grows, and the spectral path's cost per (design point, speed),
//! through the same code the sweeps run.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::error::ensure;
use crate::error::{Error, Result};
use crate::evaluate::cpu::{run_cpu, run_cpu_f32, run_cpu_scalar};
use crate::evaluate::gpu::GpuEvaluator;
use crate::evaluate::spectral::SpectralEvaluator;
use crate::evaluate::{select, Backend, Evaluator, Method};
use crate::progress::{thread_cpu_s, Progress};
use crate::scenario::{Scenario, ScenarioResult, Scenarios, Shard};
use crate::solve::gpu::DEFAULT_WORKGROUP_SIZE;
use crate::solve::plan::Plan;
use crate::sweep::run::{run, RunOptions};

/// One measurement.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct BenchRow {
    /// "cpu-1-thread", "cpu-N-threads" (four rides per task in SIMD lanes), "cpu-f32-1-thread",
    /// "cpu-f32-N-threads" (eight, in f32), "cpu-scalar-N-thr"
    /// (one ride per task), "gpu", "spectral-1-thread", "spectral-footprint-1-thread" (the
    /// patch length a factor: a footprint layout per point), or "cpu-ride-180kmh" (one ride of
    /// the row's length, its road generated inside the timing).
    pub(crate) path: String,
    pub(crate) scenarios: usize,
    /// Steps integrated (all scenarios, settling included).
    pub(crate) scenario_steps: u64,
    pub(crate) wall_s: f64,
    pub(crate) steps_per_s: f64,
    /// Simulated seconds per wall-clock second, summed over scenarios.
    pub(crate) sim_s_per_s: f64,
    /// GPU only: invocations per workgroup of the integrate pass.
    pub(crate) workgroup_size: Option<u32>,
    /// GPU only: where the time went (s).
    pub(crate) gpu_setup_s: Option<f64>,
    pub(crate) gpu_kernel_s: Option<f64>,
    pub(crate) gpu_transfer_s: Option<f64>,
    pub(crate) host_s: Option<f64>,
    /// GPU only: CPU time of ridesweep's own threads (this one and the rayon pool, summed;
    /// not the driver's) per simulated scenario-second (s/s).
    pub(crate) host_cpu_s_per_sim_s: Option<f64>,
    /// GPU only: the part of `host_cpu_s_per_sim_s` the calling thread spent inside device
    /// waits (a software adapter spins there; a hardware driver sleeps).
    pub(crate) wait_cpu_s_per_sim_s: Option<f64>,
    /// GPU only: bytes read back from the device per simulated scenario-second.
    pub(crate) readback_bytes_per_sim_s: Option<f64>,
    /// GPU only: road bytes written to the device per simulated scenario-second.
    pub(crate) road_upload_bytes_per_sim_s: Option<f64>,
    /// Spectral only: one core's time per (design point, speed) response, metrics included (ms).
    pub(crate) ms_per_response: Option<f64>,
    /// Peak resident memory of the process during this measurement (MB), where Linux reports it.
    pub(crate) peak_rss_mb: Option<f64>,
    /// A whole `ridesweep run` only: where its wall time went.
    pub(crate) phases: Option<RunPhases>,
}

/// The phases of one whole `ridesweep run` (s): what a short sweep pays besides integrating.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct RunPhases {
    /// Starting the process and parsing its arguments (`ridesweep --version`, fastest of three).
    pub(crate) startup_s: f64,
    /// Parsing the scenario file and preparing the plan (models, filters, expansion).
    pub(crate) plan_s: f64,
    /// Designing the road filters.
    pub(crate) road_design_s: f64,
    /// Generating the roads' first blocks.
    pub(crate) first_blocks_s: f64,
    /// Choosing the backend (`auto`: the GPU probe, where one is needed).
    pub(crate) backend_choice_s: f64,
    /// The evaluator: integration (and any later road blocks).
    pub(crate) integrate_s: f64,
    /// Writing, merging and syncing the tables and the manifest.
    pub(crate) write_s: f64,
}

/// What `ridesweep bench` measured: simulated time, throughput and where the time went.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub(crate) sim_s: f64,
    pub(crate) dt_s: f64,
    pub(crate) threads: usize,
    /// The host CPU and the step's instruction set, for knowing which rows compare: the same
    /// binary measures ×2.7 apart on two 2-core machines of this project (an AVX2 core that
    /// issues 256-bit FMAs whole, and a Zen 1 EPYC that splits them in two).
    pub(crate) cpu: String,
    pub(crate) adapter: Option<String>,
    pub(crate) gpu_error: Option<String>,
    pub(crate) rows: Vec<BenchRow>,
}

/// `n` Latin-hypercube design points of the seat and front suspension at 80 km/h on class C:
/// n spectral responses; with `footprint` the tyre patch length varies too, so every point
/// has its own footprint layout.
fn spectral_sweep(n: usize, sim_s: f64, params: Option<&Path>, footprint: bool) -> Result<Plan> {
    let patch = if footprint { "\"tyre.patch_length\" = [0.08, 0.16]\n" } else { "" };
    let text = format!(
        "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [80]\ndurations_s = [{sim_s}]\nseeds = [1]\ndesign = \"lhs\"\n\
         samples = {n}\ndesign_seed = 1\n[factors]\n\"vehicle.suspension_damping_front\" = [1000, 1800]\n\
         \"human.stiffness.pelvis_seat\" = [60000, 120000]\n{patch}[output]\ncheckpoint_s = {sim_s}\npsd_resolution_hz = 1.0\n"
    );
    Plan::new(Scenarios::parse(&text, "bench", Path::new("."))?, params, None)
}

/// Rides of the whole-run row.
const WHOLE_RUN_RIDES: usize = 16;

/// A sweep of `n` rides of `sim_s` seconds on one class C road, at n distinct speeds.
fn bench_sweep(n: usize, sim_s: f64, params: Option<&Path>) -> Result<Plan> {
    let speeds: Vec<String> = (0..n).map(|i| format!("{:.6}", 60.0 + 60.0 * i as f64 / n.max(1) as f64)).collect();
    let text = format!(
        "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [{}]\ndurations_s = [{sim_s}]\nseeds = [1]\n\
         [solver]\ndt_s = 0.001\nsettle_s = 1.0\n[output]\ncheckpoint_s = {sim_s}\npsd_resolution_hz = 1.0\n",
        speeds.join(", ")
    );
    Plan::new(Scenarios::parse(&text, "bench", Path::new("."))?, params, None)
}

fn row(path: String, plan: &Plan, wall_s: f64) -> BenchRow {
    let steps: u64 = plan.expansion.scenarios.iter().map(|s| plan.total_steps(s)).sum();
    BenchRow {
        path,
        scenarios: plan.expansion.scenarios.len(),
        scenario_steps: steps,
        wall_s,
        steps_per_s: steps as f64 / wall_s,
        sim_s_per_s: steps as f64 * plan.dt_s / wall_s,
        workgroup_size: None,
        gpu_setup_s: None,
        gpu_kernel_s: None,
        gpu_transfer_s: None,
        host_s: None,
        host_cpu_s_per_sim_s: None,
        wait_cpu_s_per_sim_s: None,
        readback_bytes_per_sim_s: None,
        road_upload_bytes_per_sim_s: None,
        ms_per_response: None,
        peak_rss_mb: peak_rss_mb(),
        phases: None,
    }
}

/// The whole job of `ridesweep run` on `n` rides of `sim_s` s (the [`bench_sweep`]) with the
/// default backend into a scratch directory, phase by phase as `run` goes through them; the
/// process start is measured on this binary's `--version`.
fn whole_run(n: usize, sim_s: f64, params: Option<&Path>) -> Result<BenchRow> {
    let startup_s = (0..3)
        .map(|_| {
            let t = Instant::now();
            let exe = std::env::current_exe().map_err(|e| Error::failed(format!("cannot locate ridesweep: {e}")))?;
            let status =
                std::process::Command::new(exe).arg("--version").output().map_err(|e| Error::failed(e.to_string()))?;
            if !status.status.success() {
                return Err(Error::failed("ridesweep --version failed"));
            }
            Ok(t.elapsed().as_secs_f64())
        })
        .collect::<Result<Vec<f64>>>()?
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let t = Instant::now();
    let plan = bench_sweep(n, sim_s, params)?;
    let plan_s = t.elapsed().as_secs_f64();
    let keys: Vec<usize> = plan.expansion.scenarios.iter().map(|s| plan.road_of[s.id as usize]).collect();
    let t = Instant::now();
    plan.roads.design(&keys);
    let road_design_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    plan.roads.prepare(&keys);
    let first_blocks_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut evaluator = select(Backend::Auto, Method::Time, false)?;
    let backend_choice_s = t.elapsed().as_secs_f64();
    let out = std::env::temp_dir().join(format!("ridesweep-bench-run-{}", std::process::id()));
    let opts = RunOptions { out: out.clone(), shard: Shard::WHOLE, resume: false, part_size: None, quiet: true };
    let t = Instant::now();
    let summary = run(&plan, evaluator.as_mut(), &opts);
    let run_s = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    let summary = summary?;
    let phases = RunPhases {
        startup_s,
        plan_s,
        road_design_s,
        first_blocks_s,
        backend_choice_s,
        integrate_s: summary.evaluate_s,
        write_s: summary.write_s,
    };
    let wall_s = startup_s + plan_s + road_design_s + first_blocks_s + backend_choice_s + run_s;
    let mut r = row(format!("run-{n}x{sim_s}s-{}", evaluator.backend()), &plan, wall_s);
    r.phases = Some(phases);
    Ok(r)
}

/// Forget the process's peak resident memory so far: hand freed heap back to the system
/// (glibc keeps it resident otherwise), then reset the kernel's high-water mark (Linux
/// `clear_refs`; elsewhere the peak of the whole process is what is reported).
fn reset_peak_rss() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free memory of the allocator; no pointer is touched.
    unsafe {
        libc::malloc_trim(0);
    }
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory since the last reset (MB), from `VmHWM` of /proc/self/status.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// CPU time (s) of this thread and of every rayon pool thread so far: the host's own work,
/// without the threads of the GPU driver (lavapipe's are the software device itself).
fn own_threads_cpu_s() -> Option<f64> {
    let pool: Option<Vec<f64>> = rayon::broadcast(|_| thread_cpu_s()).into_iter().collect();
    Some(thread_cpu_s()? + pool?.iter().sum::<f64>())
}

/// "model name (family F, model M), step AVX2+FMA" from /proc/cpuinfo and the features the
/// multiversioned step dispatches on ("base x86-64" without them; "unknown CPU" where Linux
/// does not say).
fn cpu_description() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines().filter_map(|l| l.split_once(':')).find(|(k, _)| k.trim() == key).map(|(_, v)| v.trim().to_string())
    };
    let name = field("model name").unwrap_or_else(|| "unknown CPU".into());
    let family = match (field("cpu family"), field("model")) {
        (Some(f), Some(m)) => format!(" (family {f}, model {m})"),
        _ => String::new(),
    };
    #[cfg(target_arch = "x86_64")]
    let step =
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") { "AVX2+FMA" } else { "base x86-64" };
    #[cfg(not(target_arch = "x86_64"))]
    let step = "portable";
    format!("{name}{family}, step {step}")
}

/// One ride of `sim_s` seconds at 180 km/h on class C: the road grows with the ride.
fn length_sweep(sim_s: f64, params: Option<&Path>) -> Result<Plan> {
    let text = format!(
        "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [180]\ndurations_s = [{sim_s}]\nseeds = [1]\n\
         [solver]\ndt_s = 0.001\nsettle_s = 1.0\n[output]\ncheckpoint_s = {sim_s}\npsd_resolution_hz = 1.0\n"
    );
    Plan::new(Scenarios::parse(&text, "bench", Path::new("."))?, params, None)
}

/// A CPU lane path (`run_cpu`, `run_cpu_f32`).
type LanePath = fn(&Plan, &[&Scenario], &Progress) -> Result<Vec<ScenarioResult>>;

/// The CPU rows of one batch: f64 and f32 lanes on one thread and on all, and f64 one ride
/// per task.
fn cpu_rows(plan: &Plan, scenarios: &[&Scenario], one: &rayon::ThreadPool, threads: usize) -> Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    // The f64 reference in four lanes, then the GPU's f32 arithmetic in eight.
    let lane_paths: [(&str, LanePath); 2] = [("cpu", run_cpu), ("cpu-f32", run_cpu_f32)];
    for (name, run) in lane_paths {
        reset_peak_rss();
        let t = Instant::now();
        one.install(|| run(plan, scenarios, &Progress::hidden()))?;
        rows.push(row(format!("{name}-1-thread"), plan, t.elapsed().as_secs_f64()));
        if threads > 1 {
            reset_peak_rss();
            let t = Instant::now();
            run(plan, scenarios, &Progress::hidden())?;
            rows.push(row(format!("{name}-{threads}-threads"), plan, t.elapsed().as_secs_f64()));
        }
    }
    // The same rides one per task in f64, without lanes: the ratio to the cpu rows.
    reset_peak_rss();
    let t = Instant::now();
    run_cpu_scalar::<f64>(plan, scenarios, &Progress::hidden())?;
    rows.push(row(format!("cpu-scalar-{threads}-thr"), plan, t.elapsed().as_secs_f64()));
    Ok(rows)
}

/// The GPU row of one batch at `workgroup`, with the device's and the host's shares.
fn gpu_row(g: &mut GpuEvaluator, plan: &Plan, scenarios: &[&Scenario], workgroup: u32) -> Result<BenchRow> {
    reset_peak_rss();
    g.timings = Default::default();
    g.host_s = 0.0;
    let cpu = own_threads_cpu_s();
    let t = Instant::now();
    g.evaluate(plan, scenarios, &Progress::hidden())?;
    let mut r = row("gpu".into(), plan, t.elapsed().as_secs_f64());
    r.workgroup_size = Some(workgroup);
    let sim_s = r.scenario_steps as f64 * plan.dt_s;
    r.host_cpu_s_per_sim_s = own_threads_cpu_s().zip(cpu).map(|(after, before)| (after - before) / sim_s);
    r.wait_cpu_s_per_sim_s = Some(g.timings.wait_cpu_s / sim_s);
    r.readback_bytes_per_sim_s = Some(g.timings.readback_bytes as f64 / sim_s);
    r.road_upload_bytes_per_sim_s = Some(g.timings.road_upload_bytes as f64 / sim_s);
    r.gpu_setup_s = Some(g.timings.setup_s);
    r.gpu_kernel_s = Some(g.timings.kernel_s);
    r.gpu_transfer_s = Some(g.timings.transfer_s);
    r.host_s = Some(g.host_s);
    Ok(r)
}

/// Measure every batch size in `sizes` (the CPU path only up to `cpu_max`; the GPU path with
/// each integrate workgroup size in `workgroups`, or the default), then one ride of each
/// length in `lengths_s` on the CPU path, road generation included.
#[allow(clippy::too_many_arguments)]
pub fn bench(
    sizes: &[usize],
    sim_s: f64,
    lengths_s: &[f64],
    whole_run_s: f64,
    cpu_only: bool,
    cpu_max: usize,
    workgroups: &[u32],
    params: Option<&Path>,
) -> Result<BenchReport> {
    if !(sim_s.is_finite() && sim_s >= 2.0) || sizes.is_empty() || sizes.contains(&0) {
        return Err(Error::input("bench: expected --sim-s >= 2 and batch sizes >= 1"));
    }
    ensure!(
        whole_run_s == 0.0 || (whole_run_s.is_finite() && whole_run_s >= 2.0),
        "bench: expected --whole-run-s 0 (skip) or >= 2"
    );
    if lengths_s.iter().any(|&l| !(l.is_finite() && l >= 2.0)) {
        return Err(Error::input("bench: expected every --lengths-s value >= 2"));
    }
    let threads = rayon::current_num_threads();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| Error::failed(e.to_string()))?;
    let mut gpu = if cpu_only { Err(Error::input("--cpu-only")) } else { GpuEvaluator::new(true) };
    let mut report = BenchReport {
        sim_s,
        dt_s: 0.001,
        threads,
        cpu: cpu_description(),
        adapter: gpu.as_ref().ok().map(|g| g.ctx.describe()),
        gpu_error: gpu.as_ref().err().filter(|_| !cpu_only).map(|e| e.message.clone()),
        rows: Vec::new(),
    };
    // The workgroup size whose pipeline has run once (each new pipeline is compiled then).
    let mut warm: Option<u32> = None;
    for &n in sizes {
        let plan = bench_sweep(n, sim_s, params)?;
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
        // Generate the road outside the timings (it stays cached: every ride shares it).
        plan.roads.get(&[0]);
        if n <= cpu_max {
            report.rows.extend(cpu_rows(&plan, &scenarios, &one, threads)?);
        }
        let sizes_wg = if workgroups.is_empty() { &[DEFAULT_WORKGROUP_SIZE][..] } else { workgroups };
        for &workgroup in sizes_wg {
            let Ok(g) = gpu.as_mut() else { break };
            if g.ctx.workgroup_size() != workgroup {
                g.ctx.set_workgroup_size(workgroup)?;
                warm = None;
            }
            if warm != Some(workgroup) {
                // Outside the timings: a software adapter compiles a pipeline on its first use.
                let one_ride = bench_sweep(1, sim_s, params)?;
                g.evaluate(&one_ride, &one_ride.expansion.scenarios.iter().collect::<Vec<_>>(), &Progress::hidden())?;
                warm = Some(workgroup);
            }
            let r = gpu_row(g, &plan, &scenarios, workgroup)?;
            report.rows.push(r);
        }
        for (footprint, name) in [(false, "spectral-1-thread"), (true, "spectral-footprint-1-thread")] {
            if n > cpu_max {
                break;
            }
            let plan = spectral_sweep(n, sim_s, params, footprint)?;
            let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
            let t = Instant::now();
            one.install(|| SpectralEvaluator.evaluate(&plan, &scenarios, &Progress::hidden()))?;
            let mut r = row(name.into(), &plan, t.elapsed().as_secs_f64());
            r.ms_per_response = Some(1e3 * r.wall_s / n as f64);
            report.rows.push(r);
        }
    }
    if whole_run_s > 0.0 {
        report.rows.push(whole_run(WHOLE_RUN_RIDES, whole_run_s, params)?);
    }
    for &length_s in lengths_s {
        let plan = length_sweep(length_s, params)?;
        let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
        reset_peak_rss();
        let t = Instant::now();
        run_cpu(&plan, &scenarios, &Progress::hidden())?;
        report.rows.push(row("cpu-ride-180kmh".into(), &plan, t.elapsed().as_secs_f64()));
    }
    Ok(report)
}

impl BenchReport {
    /// The report as an aligned text table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "ridesweep bench: {} s rides after 1 s settle, dt {} s, class C; {} CPU threads on {}; GPU: {}\n",
            self.sim_s,
            self.dt_s,
            self.threads,
            self.cpu,
            self.adapter.clone().or_else(|| self.gpu_error.clone()).unwrap_or_else(|| "not measured".into())
        );
        writeln!(
            s,
            "{:<27} {:>9} {:>14} {:>9} {:>14} {:>12} {:>9} {:>9} {:>9} {:>9} {:>13} {:>13} {:>10} {:>10} {:>9} {:>8}",
            "path",
            "scenarios",
            "scenario-steps",
            "wall_s",
            "steps/s",
            "sim-s/s",
            "setup_s",
            "kernel_s",
            "xfer_s",
            "host_s",
            "host_us/sim-s",
            "wait_us/sim-s",
            "rb_B/sim-s",
            "up_B/sim-s",
            "ms/resp",
            "peak_MB"
        )
        .ok();
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
        for r in &self.rows {
            writeln!(
                s,
                "{:<27} {:>9} {:>14} {:>9.3} {:>14.3e} {:>12.1} {:>9} {:>9} {:>9} {:>9} {:>13} {:>13} {:>10} {:>10} {:>9} {:>8}",
                r.workgroup_size.map_or(r.path.clone(), |w| format!("{}/wg{w}", r.path)),
                r.scenarios,
                r.scenario_steps,
                r.wall_s,
                r.steps_per_s,
                r.sim_s_per_s,
                opt(r.gpu_setup_s),
                opt(r.gpu_kernel_s),
                opt(r.gpu_transfer_s),
                opt(r.host_s),
                r.host_cpu_s_per_sim_s.map_or("-".to_string(), |x| format!("{:.2}", 1e6 * x)),
                r.wait_cpu_s_per_sim_s.map_or("-".to_string(), |x| format!("{:.2}", 1e6 * x)),
                r.readback_bytes_per_sim_s.map_or("-".to_string(), |x| format!("{x:.0}")),
                r.road_upload_bytes_per_sim_s.map_or("-".to_string(), |x| format!("{x:.0}")),
                opt(r.ms_per_response),
                r.peak_rss_mb.map_or("-".to_string(), |m| format!("{m:.0}"))
            )
            .ok();
        }
        for r in &self.rows {
            if let Some(p) = &r.phases {
                let ms = |x: f64| format!("{:.1}", 1e3 * x);
                writeln!(
                    s,
                    "{}: {} ms = start-up {} + plan {} + road design {} + first road blocks {} + backend choice {} + \
                     integration {} + tables {} (ms)",
                    r.path,
                    ms(r.wall_s),
                    ms(p.startup_s),
                    ms(p.plan_s),
                    ms(p.road_design_s),
                    ms(p.first_blocks_s),
                    ms(p.backend_choice_s),
                    ms(p.integrate_s),
                    ms(p.write_s)
                )
                .ok();
            }
        }
        s
    }
}
