//! The WGSL shader against its CPU twin, on whatever adapter wgpu finds (lavapipe in CI).
//! Without an adapter these tests say so and pass, unless RIDESWEEP_REQUIRE_GPU=1 (set by
//! `.ci/run`), where they fail.

use std::path::Path;

use ridesweep::analysis::validate::compare_backends;
use ridesweep::evaluate::cpu::run_cpu;
use ridesweep::evaluate::gpu::GpuEvaluator;
use ridesweep::evaluate::Evaluator;
use ridesweep::progress::Progress;
use ridesweep::scenario::Scenarios;
use ridesweep::solve::driver::{cursor_at, CpuIntegrator, Integrator};
use ridesweep::solve::gpu::{GpuContext, GpuIntegrator};
use ridesweep::solve::layout::*;
use ridesweep::solve::plan::Plan;

fn gpu() -> Option<GpuContext> {
    match GpuContext::new(true) {
        Ok(ctx) => Some(ctx),
        Err(e) if std::env::var("RIDESWEEP_REQUIRE_GPU").as_deref() == Ok("1") => {
            panic!("RIDESWEEP_REQUIRE_GPU=1 but no GPU adapter: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED: no GPU adapter ({e}); install mesa-vulkan-drivers for lavapipe");
            None
        }
    }
}

fn quick() -> Plan {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quick.toml");
    Plan::new(Scenarios::load(Path::new(path)).unwrap(), None, None).unwrap()
}

/// Same inputs, same f32 arithmetic: after chunks of 1000 steps (several dispatches on a
/// software adapter) the GPU's state equals the CPU twin's run in f32.
#[test]
fn shader_state_follows_the_cpu_twin_in_f32() {
    let Some(ctx) = gpu() else { return };
    let sweep = quick();
    // Three classes, three speeds, one road (seed 1): the road buffer is shared at offset 0.
    let picked: Vec<_> = [0usize, 16, 34].iter().map(|&i| &sweep.expansion.scenarios[i]).collect();
    let keys: Vec<usize> = picked.iter().map(|s| sweep.road_of[s.id as usize]).collect();
    assert!(keys.iter().all(|k| *k == keys[0]));
    let roads = sweep.roads.get(&keys);
    let road: Vec<[f32; 4]> = roads[0].samples.iter().map(|w| w.map(|x| x as f32)).collect();
    let mut host = Vec::new();
    let mut states = Vec::new();
    for (s, r) in picked.iter().zip(&roads) {
        let (scn, st) = sweep.ride_setup(s, r);
        host.push(scn);
        states.push(st.cast::<f32>());
    }
    let params: Vec<ScenarioParams<f32>> = host.iter().map(|p| p.cast()).collect();
    let filters = sweep.filters.cast::<f32>();
    let models: Vec<ModelCoeffs<f32>> = sweep.models.iter().map(|m| m.cast()).collect();
    let cap = sweep.slow_capacity();
    let mut cpu = CpuIntegrator::new(&filters, &models, params.clone(), &road, states.clone(), cap);
    let mut gpu = GpuIntegrator::new(&ctx, &filters, &models, &params, &road, &states, cap).unwrap();
    let chunk = ChunkInfo { steps: 1000, slow_capacity: cap, n_scenarios: params.len() as u32, ..Default::default() };
    for c in 0..3 {
        let cursors: Vec<Cursor<f32>> = host.iter().map(|s| cursor_at(s, c * 1000)).collect();
        let a = cpu.advance(&chunk, &cursors).unwrap().accums.to_vec();
        let b = gpu.advance(&chunk, &cursors).unwrap().accums.to_vec();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.steps_taken, y.steps_taken);
        }
    }
    let gpu_states = gpu.read_states().unwrap();
    for (c, g) in cpu.states.iter().zip(&gpu_states) {
        assert_eq!(c.step, g.step);
        for i in 0..N_DOF {
            let scale = c.z.iter().fold(0f32, |m, v| m.max(v.abs()));
            assert!((c.z[i] - g.z[i]).abs() <= 1e-4 * scale, "z[{i}]: cpu {} gpu {}", c.z[i], g.z[i]);
        }
    }
}

/// Every metric of the CPU reference (f64) and the GPU path (f32) on part of quick.toml,
/// within the tolerances `validate` documents.
#[test]
fn gpu_metrics_match_the_cpu_reference_within_tolerance() {
    if gpu().is_none() {
        return;
    }
    let sweep = quick();
    let picked: Vec<_> = sweep.expansion.scenarios.iter().filter(|s| s.id % 6 == 0).collect();
    let cpu = run_cpu::<f64>(&sweep, &picked, &Progress::hidden()).unwrap();
    let mut gpu = GpuEvaluator::new(true).unwrap();
    let gpu_results = gpu.evaluate(&sweep, &picked, &Progress::hidden()).unwrap();
    for m in compare_backends(&cpu, &gpu_results, sweep.welch.resolution_hz()) {
        eprintln!("{:<44} {:.3e} (tolerance {:.1e})", m.metric, m.max_rel_diff, m.tolerance);
        assert!(m.pass, "{}: {:.3e} > {:.1e} at scenario {}", m.metric, m.max_rel_diff, m.tolerance, m.scenario_id);
    }
}

/// `--backend gpu` with no adapter at all is an error (exit 2), never a silent fallback;
/// `--backend auto` then runs on the CPU.
#[test]
fn gpu_backend_without_an_adapter_is_refused_and_auto_falls_back_to_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("one.toml");
    std::fs::write(
        &scenario,
        "[sweep]\nclasses = [\"A\"]\nspeeds_kmh = [60]\ndurations_s = [25]\nseeds = [1]\n[solver]\nsettle_s = 1\n",
    )
    .unwrap();
    let no_adapter = |backend: &str, out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_ridesweep"))
            .arg("run")
            .arg(&scenario)
            .arg("--out")
            .arg(out)
            .args(["--backend", backend, "--quiet"])
            .env("WGPU_BACKEND", "vulkan")
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .output()
            .unwrap()
    };
    let out = dir.path().join("gpu");
    let o = no_adapter("gpu", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(!out.exists());
    let out = dir.path().join("auto");
    let o = no_adapter("auto", &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("on cpu"));
}
