//! The WGSL shader against its CPU twin and the GPU path against the CPU reference, on
//! whatever adapter wgpu finds (lavapipe in CI). They need a Vulkan adapter, so they are
//! ignored by default; `cargo test -- --ignored` (as `.ci/run` does) runs them and fails
//! when there is none.

mod common;

use std::path::Path;

use ridesweep::analysis::validate::{compare_backends, pair_by_id};
use ridesweep::evaluate::cpu::run_cpu;
use ridesweep::evaluate::gpu::GpuEvaluator;
use ridesweep::evaluate::Evaluator;
use ridesweep::metrics::organs::OrganTable;
use ridesweep::model::params::SEGMENTS;
use ridesweep::progress::Progress;
use ridesweep::scenario::{ScenarioResult, Scenarios};
use ridesweep::solve::accumulate::{RideStore, RideTotals};
use ridesweep::solve::driver::{CpuIntegrator, Integrator};
use ridesweep::solve::gpu::{
    spectrum_tables, uniform_models, GpuContext, GpuIntegrator, RoadBuffer, MAX_UNIFORM_MODELS,
};
use ridesweep::solve::layout::*;
use ridesweep::solve::plan::Plan;

const NEEDS_GPU: &str = "needs a Vulkan adapter (apt-get install mesa-vulkan-drivers gives lavapipe)";

fn gpu() -> GpuContext {
    GpuContext::new(true).unwrap_or_else(|e| panic!("{NEEDS_GPU}: {e}"))
}

fn gpu_evaluator() -> GpuEvaluator {
    GpuEvaluator::new(true).unwrap_or_else(|e| panic!("{NEEDS_GPU}: {e}"))
}

fn plan(text: &str) -> Plan {
    Plan::from_text(text, "gpu test").unwrap()
}

fn quick() -> Plan {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quick.toml");
    Plan::new(Scenarios::load(Path::new(path)).unwrap(), None, None).unwrap()
}

/// A scenario file of `tests/data/f32/` (the cases `tests/cpu_f32.rs` holds the CPU's f32
/// lanes to, each file saying what it exercises).
fn fixture(name: &str) -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/f32").join(format!("{name}.toml"));
    Plan::new(Scenarios::load(&path).unwrap(), None, None).unwrap()
}

/// A struct's f32 fields by name, and its integer fields by name.
type Fields = (Vec<(&'static str, Vec<f32>)>, Vec<(&'static str, u32)>);

/// Every f32 field of the state, by name, and its integer step.
fn state_fields(s: &ScenarioState<f32>) -> Fields {
    let flat = |v: &[[f32; 2]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    (
        vec![
            ("z", s.z.to_vec()),
            ("v", s.v.to_vec()),
            ("axis_filter", flat(&s.axis_filter)),
            ("slow_filter", flat(&s.slow_filter)),
            ("sickness_filter", flat(&s.sickness_filter)),
            ("running_ms", s.running_ms.to_vec()),
        ],
        vec![("step", s.step)],
    )
}

/// Every f32 field of a chunk's accumulator, by name, and its integer counters.
fn accum_fields(a: &ChunkAccum<f32>) -> Fields {
    (
        vec![
            ("axis.sum_sq", a.axis.iter().map(|d| d.sum_sq).collect()),
            ("axis.sum_q4", a.axis.iter().map(|d| d.sum_q4).collect()),
            ("axis.peak", a.axis.iter().map(|d| d.peak).collect()),
            ("axis.max_running_ms", a.axis.iter().map(|d| d.max_running_ms).collect()),
            ("segment_sum_sq", a.segment_sum_sq.to_vec()),
            ("sickness_sum_sq", a.sickness_sum_sq.to_vec()),
            ("sickness_ckpt_sum_sq", a.sickness_ckpt_sum_sq.to_vec()),
        ],
        vec![
            ("steps", a.steps),
            ("slow_samples", a.slow_samples),
            ("ckpt_hit", a.ckpt_hit),
            ("steps_taken", a.steps_taken),
        ],
    )
}

/// Every total of a ride by name (as f32, the GPU's precision), and its counters.
fn totals_fields(t: &RideTotals) -> Fields {
    let f = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x as f32).collect::<Vec<f32>>();
    (
        vec![
            ("axis.sum_sq", f(&mut t.axis.iter().map(|d| d.sum_sq))),
            ("axis.sum_q4", f(&mut t.axis.iter().map(|d| d.sum_q4))),
            ("axis.peak", f(&mut t.axis.iter().map(|d| d.peak))),
            ("axis.max_running_ms", f(&mut t.axis.iter().map(|d| d.max_running_ms))),
            ("segment_sum_sq", f(&mut t.segment_sum_sq.iter().copied())),
            ("sickness_sum_sq", f(&mut t.sickness_sum_sq.iter().copied())),
            ("checkpoints", f(&mut t.checkpoints.iter().flatten().copied())),
            ("psd_sums", f(&mut t.psd_sums.iter().flatten().copied())),
        ],
        vec![
            ("steps", t.steps as u32),
            ("steps_taken", t.steps_taken as u32),
            ("checkpoints", t.checkpoints.len() as u32),
            ("segments", t.segments as u32),
        ],
    )
}

/// Largest difference of two groups of f32 values, relative to the larger magnitude in the
/// CPU's group (a group is one field: its entries share a scale).
fn relative_gap(cpu: &[f32], gpu: &[f32]) -> f32 {
    let scale = cpu.iter().fold(0f32, |m, v| m.max(v.abs())).max(f32::MIN_POSITIVE);
    cpu.iter().zip(gpu).map(|(c, g)| (c - g).abs() / scale).fold(0f32, f32::max)
}

/// Same inputs, same f32 arithmetic: chunk after chunk (several dispatches each on a
/// software adapter) the GPU's state, its accumulators and its slow samples equal the CPU
/// twin's within f32 reordering (fused multiply-adds, summation order): every field, every
/// scenario, after every chunk.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn shader_state_accumulators_and_slow_samples_follow_the_cpu_twin_in_f32() {
    let ctx = gpu();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gpu/three_classes_one_road.toml");
    let sweep = Plan::new(Scenarios::load(Path::new(path)).unwrap(), None, None).unwrap();
    let picked: Vec<_> = [0usize, 4, 8].iter().map(|&i| &sweep.expansion.scenarios[i]).collect();
    let keys: Vec<usize> = picked.iter().map(|s| sweep.road_of[s.id as usize]).collect();
    assert!(keys.iter().all(|k| *k == keys[0]));
    let roads = sweep.roads.get(&keys);
    let road: Vec<[f32; 4]> = roads[0].samples.iter().map(|w| w.map(|x| x as f32)).collect();
    let mut host = Vec::new();
    let mut motions = Vec::new();
    let mut states = Vec::new();
    for s in &picked {
        let (scn, motion, st) = sweep.ride_setup(s);
        host.push(scn);
        motions.push(motion);
        states.push(st.cast::<f32>());
    }
    let params: Vec<ScenarioParams<f32>> = host.iter().map(|p| p.cast()).collect();
    let filters = sweep.filters.cast::<f32>();
    let rigid = sweep.models.rigid.all().expect("a rigid seat");
    let models: Vec<ModelCoeffs<f32>> = rigid.iter().map(|m| m.cast()).collect();
    let cap = sweep.slow_capacity();
    let info = sweep.accumulate_info(params.len());
    let store = RideStore::new(info, sweep.psd_bins, &sweep.welch);
    let mut cpu = CpuIntegrator::new(&filters, &models, params.clone(), &road, states.clone(), store);
    let tables = spectrum_tables(&sweep.welch);
    let mut gpu = GpuIntegrator::new(
        &ctx,
        &filters,
        &models,
        &params,
        RoadBuffer::Whole(&road),
        &states,
        info,
        &sweep.psd_bins,
        &tables,
    )
    .unwrap();
    let chunk = ChunkInfo { steps: 1000, slow_capacity: cap, n_scenarios: params.len() as u32, ..Default::default() };
    let mut worst: Vec<(String, f32)> = Vec::new();
    let mut note = |name: String, gap: f32| match worst.iter_mut().find(|(n, _)| *n == name) {
        Some(w) => w.1 = w.1.max(gap),
        None => worst.push((name, gap)),
    };
    for c in 0..12 {
        let cursors: Vec<Cursor<f32>> = motions.iter().map(|m| m.cursor(c * 1000, 1000)).collect();
        cpu.advance(&chunk, &cursors).unwrap();
        let (a_accums, a_slow) = (&cpu.accums, &cpu.slow);
        gpu.advance(&chunk, &cursors).unwrap();
        let (b_accums, b_slow) = gpu.read_chunk().unwrap();
        for (x, y) in a_accums.iter().zip(&b_accums) {
            let ((xf, xi), (yf, yi)) = (accum_fields(x), accum_fields(y));
            assert_eq!(xi, yi, "chunk {c}: accumulator counters");
            for ((name, xs), (_, ys)) in xf.iter().zip(&yf) {
                note(format!("accum.{name}"), relative_gap(xs, ys));
            }
        }
        let per = cap as usize * N_SEG;
        for (i, x) in a_accums.iter().enumerate() {
            let used = i * per..i * per + x.slow_samples as usize * N_SEG;
            note("slow samples".into(), relative_gap(&a_slow[used.clone()], &b_slow[used]));
        }
        let gpu_states = gpu.read_states().unwrap();
        for (x, y) in cpu.states.iter().zip(&gpu_states) {
            let ((xf, xi), (yf, yi)) = (state_fields(x), state_fields(y));
            assert_eq!(xi, yi, "chunk {c}: step");
            for ((name, xs), (_, ys)) in xf.iter().zip(&yf) {
                note(format!("state.{name}"), relative_gap(xs, ys));
            }
        }
    }
    let (a_totals, b_totals) = (cpu.totals().unwrap(), gpu.totals().unwrap());
    for (x, y) in a_totals.iter().zip(&b_totals) {
        let ((xf, xi), (yf, yi)) = (totals_fields(x), totals_fields(y));
        assert_eq!(xi, yi, "ride counters");
        assert!(xi.iter().any(|&(n, v)| n == "segments" && v >= 5), "{xi:?}: several Welch segments");
        for ((name, xs), (_, ys)) in xf.iter().zip(&yf) {
            note(format!("totals.{name}"), relative_gap(xs, ys));
        }
    }
    for (name, gap) in &worst {
        eprintln!("{name:<28} largest CPU-f32 vs GPU gap {gap:.2e} of the field's scale");
    }
    assert_eq!(worst.len(), BOUNDS.len(), "every field compared");
    for (name, gap) in worst {
        let bound = BOUNDS.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("no bound for {name}")).1;
        assert!(gap <= bound, "{name}: CPU-f32 and GPU differ by {gap:.2e} of the field's scale (bound {bound:.0e})");
    }
}

/// Largest CPU-f32 vs GPU gap per field, relative to the field's scale. On lavapipe the
/// integration pass is bit-identical to the twin (the shader writes each a·b + c in the
/// order of the twin's f32 `mul_add`, and lavapipe does not fuse): every `state` and `accum`
/// field measures 0, the totals the device FFT's and folds' 1–2·10⁻⁷. The bounds are what an
/// adapter that fuses multiply-adds needs: 3× the gaps lavapipe showed where it fused
/// (in brackets; fields at 0 keep a 1e-6 floor). One-ulp differences are amplified by the
/// transposed direct-form sections: their round-off gain grows as 1/(1 − r)² for poles at
/// radius r, about 10⁵ for Wf's poles near 0.08 Hz at 200 Hz, so the f32 Wf output carries
/// per-cent noise on both twins (its effect on the MSDV is the GPU tolerance of `validate`).
const BOUNDS: [(&str, f32); 22] = [
    ("state.z", 1e-6),                     // [0]
    ("state.v", 1e-6),                     // [0]
    ("accum.segment_sum_sq", 1e-6),        // [0]
    ("slow samples", 4e-6),                // [1.1e-6]
    ("state.slow_filter", 4e-6),           // [1.2e-6]
    ("accum.axis.sum_sq", 1.3e-3),         // [4.3e-4]
    ("accum.axis.sum_q4", 4.2e-3),         // [1.4e-3]
    ("accum.axis.peak", 1.9e-3),           // [6.1e-4]
    ("accum.axis.max_running_ms", 1.2e-3), // [3.8e-4]
    ("state.running_ms", 1.2e-3),          // [3.8e-4]
    ("state.axis_filter", 1e-2),           // [3.2e-3]
    ("state.sickness_filter", 6.3e-2),     // [2.1e-2]
    ("accum.sickness_sum_sq", 0.22),       // [7.2e-2]
    ("accum.sickness_ckpt_sum_sq", 0.22),  // [7.2e-2, 1.2e-1]
    // The rides' totals after 12 chunks: the chunk sums folded on the device, the Welch
    // segments transformed there (f32 Stockham) against the twin's f64 rustfft.
    ("totals.axis.sum_sq", 2.3e-4),         // [7.4e-5]
    ("totals.axis.sum_q4", 1.4e-3),         // [4.6e-4]
    ("totals.axis.peak", 6.7e-4),           // [2.2e-4]
    ("totals.axis.max_running_ms", 5.5e-4), // [1.8e-4]
    ("totals.segment_sum_sq", 1e-6),        // [1.2e-7]
    ("totals.sickness_sum_sq", 3.4e-2),     // [1.1e-2]
    ("totals.checkpoints", 3.4e-2),         // [1.1e-2]
    ("totals.psd_sums", 1e-6),              // [2.2e-7]
];

/// Every metric (ride values, per-axis and per-channel doses, every checkpoint, organ peaks,
/// band powers and peak bins) of the GPU path (f32) against the CPU reference (f64), each
/// scenario paired by id, within the tolerances `validate` documents.
fn assert_gpu_matches_cpu(sweep: &Plan, gpu: &[ScenarioResult]) {
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    let cpu = run_cpu(sweep, &scenarios, &Progress::hidden()).unwrap();
    let pairs = pair_by_id(&cpu, gpu).unwrap();
    assert_eq!(pairs.len(), scenarios.len());
    for m in compare_backends(&pairs, sweep.welch.resolution_hz()).unwrap() {
        eprintln!("{:<44} {:.3e} (tolerance {:.1e})", m.metric, m.max_rel_diff, m.tolerance);
        assert!(m.pass, "{}: {:.3e} > {:.1e} at scenario {}", m.metric, m.max_rel_diff, m.tolerance, m.scenario_id);
    }
}

/// Every scenario of `sweep` on the GPU, held to the CPU reference ([`assert_gpu_matches_cpu`]);
/// the GPU's results.
fn gpu_matches_cpu(sweep: &Plan) -> Vec<ScenarioResult> {
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    let gpu = gpu_evaluator().evaluate(sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_gpu_matches_cpu(sweep, &gpu);
    gpu
}

/// All 36 scenarios of quick.toml (both seeds, 40–120 km/h, duration and distance rides).
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_metrics_match_the_cpu_reference_on_every_scenario_of_quick() {
    let sweep = quick();
    assert_eq!(sweep.expansion.scenarios.len(), 36);
    gpu_matches_cpu(&sweep);
}

/// Three design points in one batch, point contact, distance rides; and the same sweep cut
/// into batches of two gives the same results to the last bit.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_on_a_factor_design_with_point_contact_and_distance_rides_in_any_batching() {
    let sweep = fixture("point_distance");
    assert_eq!(sweep.expansion.design_points.len(), 3);
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    assert_eq!(scenarios.len(), 12);
    let mut whole = gpu_evaluator();
    let one_batch = whole.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(whole.batches, 1, "all 12 rides, three design points, in one batch");
    assert_gpu_matches_cpu(&sweep, &one_batch);
    let mut cut = gpu_evaluator();
    cut.max_batch = 2;
    let batched = cut.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(cut.batches, 6);
    assert_eq!(batched, one_batch, "results depend on how the sweep is batched");
}

/// A Latin-hypercube design of 24 points, one ride each, listed point by point after a second
/// seed's rides of the same points: more design points than the model uniform holds, so one
/// batch reads its models from storage; cut into batches of 12 points each, the uniform serves.
/// Both agree with the CPU reference, with each other to the last bit, and keep the input order.
const LHS_24: &str = r#"[sweep]
classes = ["C"]
speeds_kmh = [80]
durations_s = [20]
seeds = [1, 2]
design = "lhs"
samples = 24
design_seed = 7
[factors]
"vehicle.suspension_stiffness_front" = [24000, 36000]
"seat.g" = [-0.5, 0.3]
[solver]
settle_s = 2
[output]
checkpoint_s = 10
psd_resolution_hz = 1
"#;

#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_reads_models_from_a_uniform_or_from_storage_with_the_same_bits() {
    let sweep = plan(LHS_24);
    let points = sweep.expansion.design_points.len();
    assert!(points > MAX_UNIFORM_MODELS, "{points} design points, more than the uniform's {MAX_UNIFORM_MODELS}");
    // Seeds interleaved with points, so the GPU path reorders them design point by design point.
    let mut scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    scenarios.sort_by_key(|s| (s.seed, s.design_point));
    scenarios.reverse();
    let mut whole = gpu_evaluator();
    let from_storage = whole.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(whole.batches, 1);
    let ids = |r: &[ScenarioResult]| r.iter().map(|r| r.scenario.id).collect::<Vec<_>>();
    assert_eq!(ids(&from_storage), scenarios.iter().map(|s| s.id).collect::<Vec<_>>(), "results in input order");
    assert_gpu_matches_cpu(&sweep, &from_storage);
    let mut cut = gpu_evaluator();
    cut.max_batch = scenarios.len() / 4;
    let from_uniform = cut.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(cut.batches, 4, "batches of 12 rides, design point by design point: 6 points each");
    assert_eq!(from_uniform, from_storage, "the model uniform and the model storage give other bits");
}

/// A measured road (a class-B road written by `ridesweep road` and read back as a profile)
/// on the GPU, footprint contact, against the CPU reference on the same profile.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_on_a_measured_road() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("road.parquet");
    let o = common::ridesweep(&[
        "road",
        "--class",
        "B",
        "--seed",
        "2",
        "--length-m",
        "900",
        "--out",
        road.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = r#"[sweep]
speeds_kmh = [60, 110]
distances_m = [700]
[road]
profile = "road.parquet"
[solver]
contact = "footprint"
settle_s = 2
[output]
checkpoint_s = 10
"#;
    let sweep = Plan::new(Scenarios::parse(text, "measured gpu test", dir.path()).unwrap(), None, None).unwrap();
    gpu_matches_cpu(&sweep);
}

/// Speed profiles on the GPU (the chunk cursors' knot legs) against the CPU reference: the
/// urban stop-and-go cycle, the motorway slow-down and a 36 ± 20 km/h sine of period 10 s
/// (its fore-aft acceleration at 0.1 Hz, where Wd and Wf sit closest to z = 1) beside a constant
/// speed.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_on_speed_profiles() {
    let sweep = fixture("profiles");
    gpu_matches_cpu(&sweep);
}

/// GPU against CPU on road events: bumps every 60 m and a right-hand pothole at 20 and
/// 40 km/h, and bumps alone at 40 km/h, on a class B road and on a flat one (point contact,
/// where the inputs are sharpest).
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_on_road_events() {
    for name in ["events", "events_flat"] {
        let sweep = fixture(name);
        assert!(sweep.expansion.scenarios.iter().all(|s| s.events.is_some()));
        gpu_matches_cpu(&sweep);
    }
}

/// GPU against CPU where the linear model stops: 150 mm humps every 40 m on a flat road with
/// point contact at 20–50 km/h, where the wheels fly and the suspensions reach their stops,
/// with asymmetric dampers, beside the same rides on the linear model.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_where_wheels_fly_and_stops_engage() {
    let sweep = fixture("flight");
    let results = gpu_matches_cpu(&sweep);
    let worst = |f: fn(&ridesweep::metrics::holding::RoadHolding) -> Option<[f64; 2]>| {
        results.iter().filter_map(|r| r.metrics.holding.as_ref().and_then(f)).flatten().fold(0.0, f64::max)
    };
    assert!(worst(|h| h.lift_off_fraction) > 0.01 && worst(|h| h.bump_stop_fraction) > 0.01, "flight and stops");
}

/// A suspension seat (19 DOFs: the seated pipeline) on 16 designs of its damping and stroke,
/// more than the seated model uniform holds, at speeds where the frame strikes its end stops:
/// against the CPU reference with the models in storage, and cut into batches (the uniform) to
/// the same bits.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_matches_the_cpu_on_a_suspension_seat_in_its_stops() {
    let params = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/seat_params.toml");
    let sweep = plan(&format!(
        "params = {params:?}\n[sweep]\nclasses = [\"D\"]\nspeeds_kmh = [90]\ndurations_s = [10]\nseeds = [1]\n\
         design = \"lhs\"\nsamples = 16\ndesign_seed = 3\n[factors]\n\"seat.suspension.damping\" = [200, 900]\n\
         \"seat.suspension.stroke\" = [0.04, 0.1]\n[solver]\nsettle_s = 1\n[output]\ncheckpoint_s = 5\npsd_resolution_hz = 1\n"
    ));
    assert!(sweep.models.seated.all().is_some());
    assert!(sweep.expansion.design_points.len() > uniform_models::<N_DOF_SEATED>());
    let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
    let mut whole = gpu_evaluator();
    let from_storage = whole.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(whole.batches, 1);
    assert_gpu_matches_cpu(&sweep, &from_storage);
    let stopped = from_storage.iter().filter_map(|r| r.metrics.seat.and_then(|s| s.seat_end_stop_fraction));
    assert!(stopped.fold(0.0, f64::max) > 0.01, "the frame strikes its end stops");
    let mut cut = gpu_evaluator();
    cut.max_batch = 8;
    let from_uniform = cut.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
    assert_eq!(from_uniform, from_storage, "the seated model uniform and storage give other bits");
}

/// A study of both seat kinds on the GPU: each kind's rides in the shader of its DOF count, to
/// the bits of the same rides in studies of one kind, and within the GPU's tolerances of the CPU.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_runs_a_study_of_both_seat_kinds() {
    let params = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/seat_params.toml");
    let rides = "classes = [\"D\"]\nspeeds_kmh = [90]\ndurations_s = [10]\nseeds = [1, 2]\n";
    let design =
        "design = \"lhs\"\nsamples = 3\ndesign_seed = 3\n[factors]\n\"seat.suspension.damping\" = [200, 900]\n";
    let rest = "[solver]\nsettle_s = 1\n[output]\ncheckpoint_s = 5\npsd_resolution_hz = 1\n";
    let both =
        plan(&format!("params = {params:?}\n[[sweep]]\nseat = \"rigid\"\n{rides}[[sweep]]\n{rides}{design}{rest}"));
    let alone = [
        plan(&format!("[sweep]\n{rides}{rest}")),
        plan(&format!("params = {params:?}\n[sweep]\n{rides}{design}{rest}")),
    ];
    let run = |p: &Plan| {
        let scenarios: Vec<_> = p.expansion.scenarios.iter().collect();
        gpu_evaluator().evaluate(p, &scenarios, &Progress::hidden()).unwrap()
    };
    let mixed = run(&both);
    assert_gpu_matches_cpu(&both, &mixed);
    let separate: Vec<_> = alone.iter().flat_map(run).collect();
    assert_eq!(mixed.len(), separate.len());
    for (a, b) in mixed.iter().zip(&separate) {
        assert!(a.metrics == b.metrics, "{}: the mixed study's ride differs from its kind's alone", a.scenario.key());
    }
}

/// The GPU path reads each ride back once, whatever its length (`bench` reports the bytes
/// per simulated second): its totals, its checkpoint slots and the `hi` of the PSD bins its
/// organ bands cover, per segment channel from the lowest band's first bin to the highest's
/// last (256-sample segments at 200 Hz: bins 0.78 Hz apart). Each chunk is one submission.
#[test]
#[ignore = "needs a Vulkan adapter (mesa-vulkan-drivers gives lavapipe)"]
fn gpu_reads_each_ride_back_once_and_submits_each_chunk_once() {
    let read_back = |durations_s: u32| {
        let sweep = plan(&format!(
            r#"[sweep]
classes = ["C"]
speeds_kmh = [50, 70, 90]
durations_s = [{durations_s}]
seeds = [1]
[solver]
settle_s = 1
[output]
checkpoint_s = 3
psd_resolution_hz = 1.0
"#
        ));
        let scenarios: Vec<_> = sweep.expansion.scenarios.iter().collect();
        let mut g = gpu_evaluator();
        g.evaluate(&sweep, &scenarios, &Progress::hidden()).unwrap();
        let checkpoints = durations_s as usize / 3;
        let resolution_hz = 200.0 / 256.0;
        let organs = OrganTable::default();
        let bins: usize = SEGMENTS
            .iter()
            .filter_map(|seg| {
                let bands: Vec<[f64; 2]> =
                    organs.organ.iter().filter(|o| o.segment.name() == *seg).map(|o| o.band_hz).collect();
                let lo = bands.iter().map(|b| (b[0] / resolution_hz).ceil()).reduce(f64::min)?;
                let hi = bands.iter().map(|b| (b[1] / resolution_hz).floor()).reduce(f64::max)?;
                Some((hi - lo) as usize + 1)
            })
            .sum();
        let per_ride = std::mem::size_of::<RideSums<f32>>() + checkpoints * N_SICK * 8 + bins * 4;
        assert_eq!(g.timings.readback_bytes, (scenarios.len() * per_ride) as u64, "{durations_s} s rides");
        // One submission per chunk of 1 s (settling included), though a software adapter
        // cuts each chunk into dispatch slices (lavapipe: four).
        assert_eq!(g.timings.chunk_submissions, 1 + durations_s as u64, "{durations_s} s rides");
    };
    read_back(3);
    read_back(9);
}

/// `--backend gpu` with no adapter at all is an error (exit 2), never a silent fallback;
/// `--backend auto` then runs on the f32 CPU lanes and records why in the manifest.
#[test]
fn gpu_backend_without_an_adapter_is_refused_and_auto_falls_back_to_the_f32_lanes() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("one.toml");
    std::fs::write(
        &scenario,
        r#"[sweep]
classes = ["A"]
speeds_kmh = [60]
durations_s = [25]
seeds = [1]
[solver]
settle_s = 1
"#,
    )
    .unwrap();
    // Not --quiet: the summary line names the backend that ran.
    let no_adapter = |backend: &str, out: &Path| {
        common::command()
            .arg("run")
            .arg(&scenario)
            .arg("--out")
            .arg(out)
            .args(["--backend", backend])
            .env("WGPU_BACKEND", "vulkan")
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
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
    assert!(String::from_utf8_lossy(&o.stderr).contains("on cpu-f32"), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("f32 CPU lanes"), "{manifest}");
}
