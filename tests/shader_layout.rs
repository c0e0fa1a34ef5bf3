//! The WGSL structs of `shaders/integrate.wgsl` and `shaders/accumulate.wgsl` and the
//! `#[repr(C)]` structs of `src/solve/layout.rs` must agree member by member: same names,
//! same order, same offsets, same size. naga reflects the shaders; `offset_of!` the Rust side.

use std::mem::{offset_of, size_of};

use ridesweep::dsp::filter::StateVariable;
use ridesweep::dsp::{TANH_CLAMP, TANH_DENOMINATOR, TANH_NUMERATOR};
use ridesweep::metrics::dose::DoseSums;
use ridesweep::solve::gpu::{
    integrate_source, model_coeffs_members, uniform_models, ACCUMULATE_WGSL, FILTERS_UNIFORM_BYTES, INTEGRATE_WGSL,
    MAX_SEGMENT_SAMPLES, MODELS_UNIFORM_BYTES,
};
use ridesweep::solve::layout::*;

/// (member name, offset) of each member of a struct, and its size.
type Layout = (Vec<(String, u32)>, u32);

/// The layout of a WGSL struct.
fn wgsl_struct(module: &naga::Module, name: &str) -> Layout {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => {
            (members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect(), *span)
        }
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

macro_rules! rust_struct {
    ($t:ty, [$($field:ident),* $(,)?]) => {
        (vec![$((stringify!($field).to_string(), offset_of!($t, $field) as u32)),*], size_of::<$t>() as u32)
    };
}

fn assert_layouts(source: &str, file: &str, cases: &[(&str, Layout)]) {
    let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{file} does not parse: {e}"));
    for (name, (rust_members, rust_size)) in cases {
        let (wgsl_members, wgsl_size) = wgsl_struct(&module, name);
        assert_eq!(&wgsl_members, rust_members, "{file}: {name}: members (name, offset) differ between WGSL and Rust");
        assert_eq!(wgsl_size, *rust_size, "{file}: {name}: size differs between WGSL and Rust");
    }
}

fn filter_bank() -> Layout {
    rust_struct!(FilterBank<f32>, [axis, anti_alias, sickness, spine, running_alpha, dt, decimation, axis_sections])
}

fn model_coeffs<const D: usize>() -> Layout {
    (model_coeffs_members::<D>(), size_of::<ModelCoeffs<f32, D>>() as u32)
}

fn chunk_accum() -> Layout {
    rust_struct!(
        ChunkAccum<f32>,
        [
            axis,
            segment_sum_sq,
            sickness_sum_sq,
            sickness_ckpt_sum_sq,
            spine_peaks_6,
            tyre_load_sum_sq,
            travel_sum_sq,
            travel_peak,
            lift_off_steps,
            stop_steps,
            seat_travel_sum_sq,
            seat_travel_peak,
            seat_stop_steps,
            steps,
            slow_samples,
            ckpt_hit,
            steps_taken
        ]
    )
}

fn dose_sums() -> Layout {
    rust_struct!(DoseSums<f32>, [sum_sq, sum_q4, peak, max_running_ms])
}

#[test]
fn accumulate_wgsl_structs_match_the_rust_layouts() {
    let cases = [
        ("DoseSums", dose_sums()),
        ("ChunkAccum", chunk_accum()),
        ("Pair", rust_struct!(Pair<f32>, [hi, lo])),
        ("BinRange", rust_struct!(BinRange, [first, count, offset, _pad])),
        ("DoseTotals", rust_struct!(DoseTotals<f32>, [sum_sq, sum_q4, peak, max_running_ms])),
        (
            "RideSums",
            rust_struct!(
                RideSums<f32>,
                [
                    axis,
                    segment_sum_sq,
                    sickness_sum_sq,
                    spine_peaks_6,
                    tyre_load_sum_sq,
                    travel_sum_sq,
                    travel_peak,
                    lift_off_steps,
                    stop_steps,
                    seat_travel_sum_sq,
                    seat_travel_peak,
                    seat_stop_steps,
                    steps,
                    steps_taken,
                    slow_written,
                    segments,
                    checkpoints
                ]
            ),
        ),
        (
            "AccumulateInfo",
            rust_struct!(
                AccumulateInfo,
                [
                    n_scenarios,
                    row_width,
                    slow_capacity,
                    nperseg,
                    half,
                    log2_half,
                    ring_len,
                    bins,
                    ckpt_capacity,
                    _pad0,
                    _pad1,
                    _pad2
                ]
            ),
        ),
    ];
    assert_layouts(ACCUMULATE_WGSL, "accumulate.wgsl", &cases);
}

/// The integrate pass of `D` DOFs against the layouts of `D` DOFs.
fn assert_integrate_layouts<const D: usize>() {
    let cases = [
        ("StateVariable", rust_struct!(StateVariable<f32>, [e, g, b, c0, c1, d])),
        ("DoseSums", dose_sums()),
        ("KcEntry", rust_struct!(KcEntry<f32>, [col, k, c])),
        ("AxisTerm", rust_struct!(AxisTerm<f32>, [dof, accel, displacement, rate_squared])),
        ("SlowTerm", rust_struct!(SlowTerm<f32>, [channel, gain])),
        ("ModelCoeffs", model_coeffs::<D>()),
        (
            "ScenarioParams",
            rust_struct!(
                ScenarioParams<f32>,
                [
                    model,
                    road_offset,
                    road_len,
                    n_settle,
                    n_measure,
                    ckpt_steps,
                    front_offset_index,
                    _pad,
                    road_scale,
                    front_offset_frac
                ]
            ),
        ),
        (
            "Leg",
            rust_struct!(
                Leg<f32>,
                [rear_index, rear_frac, step_samples, step_growth, slope_scale, slope_growth, accel_m_s2]
            ),
        ),
        ("Cursor", rust_struct!(Cursor<f32>, [start, knot, knot_step, _pad])),
        ("FilterBank", filter_bank()),
        (
            "ScenarioState",
            rust_struct!(
                ScenarioState<f32, D>,
                [z, v, axis_filter, slow_filter, sickness_filter, spine_filter, running_ms, spine_peak, step]
            ),
        ),
        ("ChunkAccum", chunk_accum()),
        (
            "ChunkInfo",
            rust_struct!(ChunkInfo, [steps, slow_capacity, n_scenarios, row_width, first_step, _pad0, _pad1, _pad2]),
        ),
    ];
    assert_layouts(&integrate_source::<D>(1), &format!("integrate.wgsl at {D} DOFs"), &cases);
}

#[test]
fn wgsl_structs_match_the_rust_layouts() {
    assert_integrate_layouts::<N_DOF>();
    assert_integrate_layouts::<N_DOF_SEATED>();
}

#[test]
fn the_rigid_seats_pass_is_the_shader_as_written() {
    assert_eq!(integrate_source::<N_DOF>(1), INTEGRATE_WGSL);
    let seated = integrate_source::<N_DOF_SEATED>(1);
    let module = naga::front::wgsl::parse_str(&seated).expect("the seated pass parses");
    assert_eq!(constant(&module, "N_DOF") as usize, N_DOF_SEATED);
    assert_eq!(constant(&module, "SEAT_FRAME_DOF") as usize, N_DOF_SEATED - 1, "the frame is the last DOF");
}

/// A `const NAME: u32` of a shader.
fn constant(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).expect(name);
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn accumulate_constants_match_the_rust_ones() {
    let module = naga::front::wgsl::parse_str(ACCUMULATE_WGSL).expect("accumulate.wgsl parses");
    for (name, value) in [
        ("N_AXIS", N_AXIS),
        ("N_AXIS_CHANNELS", N_AXIS_CHANNELS),
        ("N_SICK", N_SICK),
        ("N_SEG", N_SEG),
        ("N_WHEEL", N_WHEEL),
    ] {
        assert_eq!(constant(&module, name) as usize, value, "constant {name}");
    }
    let (half, workgroup) = (constant(&module, "MAX_HALF"), constant(&module, "WORKGROUP"));
    assert_eq!(2 * half as usize, MAX_SEGMENT_SAMPLES, "MAX_HALF is half the longest segment");
    assert_eq!(constant(&module, "BUTTERFLIES"), half / 2 / workgroup, "butterflies per invocation per stage");
    assert!(half as usize * 8 <= 16384, "the FFT fits the 16 KiB of workgroup memory every adapter offers");
}

#[test]
fn shader_constants_match_the_rust_ones() {
    let module = naga::front::wgsl::parse_str(INTEGRATE_WGSL).expect("integrate.wgsl parses");
    for (name, value) in [
        ("N_DOF", N_DOF),
        ("N_WHEEL", N_WHEEL),
        ("N_AXIS", N_AXIS),
        ("N_AXIS_CHANNELS", N_AXIS_CHANNELS),
        ("N_SICK", N_SICK),
        ("N_SLOW", N_SLOW),
        ("N_SEG", N_SEG),
        ("SECTIONS", SECTIONS),
        ("ROW_NNZ", ROW_NNZ),
        ("SLOW_SPRUNG_Z", SLOW_SPRUNG_Z),
        ("SLOW_PITCH", SLOW_PITCH),
        ("SLOW_ROLL", SLOW_ROLL),
        ("SLOW_SEAT_X", SLOW_SEAT_X),
        ("SLOW_SEAT_FRAME", SLOW_SEAT_FRAME),
        ("SEAT_FRAME_DOF", SEAT_FRAME_DOF),
        ("AXIS_SEAT_X", AXIS_SEAT_X),
        ("AXIS_SEAT_Z", AXIS_SEAT_Z),
        ("SPINE_SECTIONS", SPINE_SECTIONS),
        ("AXIS_BACK_X", AXIS_BACK_X),
        ("AXIS_FEET_X", AXIS_FEET_X),
        ("AXIS_TERMS", AXIS_TERMS),
        ("SPRUNG_Z_DOF", SPRUNG_Z_DOF),
        ("PITCH_DOF", PITCH_DOF),
        ("ROLL_DOF", ROLL_DOF),
        ("FIRST_WHEEL_DOF", FIRST_WHEEL_DOF),
        ("FIRST_SEGMENT_DOF", FIRST_SEGMENT_DOF),
    ] {
        assert_eq!(constant(&module, name) as usize, value, "constant {name}");
    }
}

/// The shader's tanh is the twin's: the same clamp and coefficients, in f32.
#[test]
fn shader_tanh_constants_match_the_rust_ones() {
    let module = naga::front::wgsl::parse_str(INTEGRATE_WGSL).expect("integrate.wgsl parses");
    let float = |name: &str| -> f32 {
        let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).expect(name);
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::F32(v)) => v,
            ref other => panic!("{name}: {other:?}"),
        }
    };
    assert_eq!(float("TANH_CLAMP"), TANH_CLAMP as f32);
    for (prefix, coefficients) in [("TANH_P", &TANH_NUMERATOR[..]), ("TANH_Q", &TANH_DENOMINATOR[..])] {
        for (i, &c) in coefficients.iter().enumerate() {
            assert_eq!(float(&format!("{prefix}{i}")), c as f32, "{prefix}{i}");
        }
    }
}

/// The integrate pass reads the filter bank and the models from uniforms as 32-bit words (the
/// uniform address space wants 16-byte array strides): its word offsets must be the structs'.
#[test]
fn uniform_word_offsets_are_the_struct_offsets() {
    assert_uniform_word_offsets::<N_DOF>();
    assert_uniform_word_offsets::<N_DOF_SEATED>();
}

fn assert_uniform_word_offsets<const D: usize>() {
    let module = naga::front::wgsl::parse_str(&integrate_source::<D>(1)).expect("integrate.wgsl parses");
    let word = |name: &str| 4 * constant(&module, name);
    let (filters, filters_size) = filter_bank();
    let (model, model_size) = model_coeffs::<D>();
    for (members, prefix) in [(&filters, "FILTERS_"), (&model, "MODEL_")] {
        for (member, offset) in members {
            let name = format!("{prefix}{}", member.to_uppercase());
            assert_eq!(word(&name), *offset, "{name}: the word offset of {member}");
        }
    }
    assert_eq!(
        word("STATE_VARIABLE_WORDS") as usize,
        size_of::<StateVariable<f32>>(),
        "words per state-variable section"
    );
    assert_eq!(word("KC_WORDS") as usize, size_of::<KcEntry<f32>>(), "words per K/C entry");
    assert_eq!(word("AXIS_TERM_WORDS") as usize, size_of::<AxisTerm<f32>>(), "words per axis term");
    assert_eq!(word("SLOW_TERM_WORDS") as usize, size_of::<SlowTerm<f32>>(), "words per sickness term");
    assert_eq!(word("MODEL_WORDS"), model_size, "words per model");
    assert_eq!(4 * word("FILTERS_VEC4S") as usize, FILTERS_UNIFORM_BYTES, "the filter uniform's size");
    assert!(FILTERS_UNIFORM_BYTES >= filters_size as usize, "the filter bank fits its uniform");
    assert_eq!(4 * word("MODELS_VEC4S") as usize, MODELS_UNIFORM_BYTES, "the model uniform's size");
    let webgpu_least = wgpu::Limits::default().max_uniform_buffer_binding_size;
    assert!(MODELS_UNIFORM_BYTES as u64 <= webgpu_least, "within WebGPU's least uniform binding");
    assert_eq!(uniform_models::<D>(), MODELS_UNIFORM_BYTES / model_size as usize, "models per uniform");
}

/// A batch of more design points than the model uniform holds compiles the integrate pass with
/// the same model words in read-only storage; the shader is otherwise the same and validates.
#[test]
fn many_models_are_read_from_storage() {
    assert_many_models_are_read_from_storage::<N_DOF>();
    assert_many_models_are_read_from_storage::<N_DOF_SEATED>();
}

fn assert_many_models_are_read_from_storage<const D: usize>() {
    let space = |models: usize| {
        let source = integrate_source::<D>(models);
        let module = naga::front::wgsl::parse_str(&source).expect("parses");
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .expect("validates");
        let (_, models) = module.global_variables.iter().find(|(_, v)| v.name.as_deref() == Some("models")).unwrap();
        models.space
    };
    let most = uniform_models::<D>();
    assert_eq!(space(most), naga::AddressSpace::Uniform);
    assert_eq!(space(most + 1), naga::AddressSpace::Storage { access: naga::StorageAccess::LOAD });
}

/// Bytes of function-local variables (`var`) per function of a shader, counted with naga's
/// layouter: a lower bound of what an invocation keeps in registers or, beyond the register
/// file, spills (`let` values live across a loop come on top).
fn private_bytes(source: &str) -> Vec<(String, u32)> {
    let module = naga::front::wgsl::parse_str(source).expect("parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let bytes = |f: &naga::Function| f.local_variables.iter().map(|(_, v)| layouter[v.ty].size).sum::<u32>();
    let mut out: Vec<(String, u32)> =
        module.functions.iter().map(|(_, f)| (f.name.clone().unwrap_or_default(), bytes(f))).collect();
    out.extend(module.entry_points.iter().map(|e| (e.name.clone(), bytes(&e.function))));
    out
}

/// The per-invocation private footprint `docs/gpu-roofline.md` quotes: the integrate pass keeps
/// a scenario's whole state and chunk sums in private memory (loaded once, stored once per
/// dispatch), more than a GPU's register file holds per thread (NVIDIA: 255 × 4 B).
#[test]
fn private_footprint_per_invocation_is_what_the_roofline_says() {
    let integrate = private_bytes(INTEGRATE_WGSL);
    let accumulate = private_bytes(ACCUMULATE_WGSL);
    for (name, b) in integrate.iter().chain(&accumulate) {
        eprintln!("{name:<22} {b:>5} B of local variables");
    }
    let of = |list: &[(String, u32)], name: &str| list.iter().find(|(n, _)| n == name).expect(name).1;
    let counters = 32; // a few u32 loop counters
    let state = (size_of::<ScenarioState<f32>>() + size_of::<ChunkAccum<f32>>()) as u32;
    let scenario = of(&integrate, "integrate_scenario");
    assert!(
        (state..=state + counters).contains(&scenario),
        "integrate_scenario: {scenario} B, state and sums {state} B"
    );
    let step = of(&integrate, "dynamics_step");
    assert!(
        (300..=300 + counters).contains(&step),
        "dynamics_step: residual and Motion (a, vel, z), 4 × 18 f32, and the body's 3 sums of suspension forces: {step} B"
    );
    let ride = size_of::<RideSums<f32>>() as u32;
    let fold = of(&accumulate, "fold_chunk");
    assert!((ride..=ride + counters).contains(&fold), "fold_chunk: {fold} B, one ride's sums {ride} B");
    let butterflies = of(&accumulate, "accumulate_spectra");
    assert!((256..=256 + counters).contains(&butterflies), "two halves of 16 butterflies: {butterflies} B");
}

/// The twin's stages (`src/solve/cpu.rs`, `pub fn`) are the shader's (`fn`), in the shader's
/// order; the entry point and the per-scenario driver that call them (`integrate_main`,
/// `integrate_scenario`) are in both, the twin's first, the shader's last.
#[test]
fn the_cpu_twin_has_the_shaders_stages_in_its_order() {
    const DRIVERS: [&str; 2] = ["integrate_main", "integrate_scenario"];
    // A function's name at the top level, whatever its visibility.
    let names = |source: &str| -> Vec<String> {
        source
            .lines()
            .filter_map(|l| ["fn ", "pub fn ", "pub(crate) fn "].iter().find_map(|p| l.strip_prefix(p)))
            .map(|r| r.split(['(', '<']).next().unwrap().to_string())
            .collect()
    };
    let shader = names(INTEGRATE_WGSL);
    let twin = names(include_str!("../src/solve/cpu.rs"));
    let in_both = |of: &[String], other: &[String]| -> Vec<String> {
        of.iter().filter(|s| other.contains(s) && !DRIVERS.contains(&s.as_str())).cloned().collect()
    };
    let stages = in_both(&shader, &twin);
    assert_eq!(stages, in_both(&twin, &shader), "the twin's stages are in another order than the shader's");
    for stage in ["road_input", "road_holding", "accumulate_holding", "dynamics_step", "iso_axes", "weight_axes"] {
        assert!(stages.iter().any(|s| s == stage), "stage `{stage}` is not in both: shader {shader:?}, twin {twin:?}");
    }
    for driver in DRIVERS {
        assert_eq!(shader.iter().chain(&twin).filter(|s| *s == driver).count(), 2, "`{driver}` is not in both");
    }
}
