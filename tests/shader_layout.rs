//! The WGSL structs of `shaders/integrate.wgsl` and the `#[repr(C)]` structs of
//! `src/solve/layout.rs` must agree member by member: same names, same order, same offsets,
//! same size. naga reflects the shader; `offset_of!` the Rust side.

use std::mem::{offset_of, size_of};

use ridesweep::dsp::filter::Biquad;
use ridesweep::metrics::dose::DoseSums;
use ridesweep::solve::gpu::SHADER_WGSL;
use ridesweep::solve::layout::*;

/// (member name, offset) of a WGSL struct, and its size.
fn wgsl_struct(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in integrate.wgsl"))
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

#[test]
fn wgsl_structs_match_the_rust_layouts() {
    let module = naga::front::wgsl::parse_str(SHADER_WGSL).expect("integrate.wgsl parses");
    let cases = [
        ("Biquad", rust_struct!(Biquad<f32>, [b0, b1, b2, a1, a2])),
        ("DoseSums", rust_struct!(DoseSums<f32>, [sum_sq, sum_q4, peak, max_running_ms])),
        ("KcEntry", rust_struct!(KcEntry<f32>, [col, k, c])),
        ("ModelCoeffs", rust_struct!(ModelCoeffs<f32>, [gain, kc, tyre_k, tyre_c, axis_gain])),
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
                    step_samples,
                    slope_scale,
                    front_offset_frac
                ]
            ),
        ),
        ("Cursor", rust_struct!(Cursor<f32>, [rear_index, rear_frac])),
        (
            "FilterBank",
            rust_struct!(FilterBank<f32>, [axis, anti_alias, sickness, running_alpha, dt, decimation, axis_sections]),
        ),
        (
            "ScenarioState",
            rust_struct!(ScenarioState<f32>, [z, v, axis_filter, slow_filter, sickness_filter, running_ms, step]),
        ),
        (
            "ChunkAccum",
            rust_struct!(
                ChunkAccum<f32>,
                [
                    axis,
                    segment_sum_sq,
                    sickness_sum_sq,
                    sickness_ckpt_sum_sq,
                    steps,
                    slow_samples,
                    ckpt_hit,
                    steps_taken
                ]
            ),
        ),
        (
            "ChunkInfo",
            rust_struct!(ChunkInfo, [steps, slow_capacity, n_scenarios, row_width, first_step, _pad0, _pad1, _pad2]),
        ),
    ];
    for (name, (rust_members, rust_size)) in cases {
        let (wgsl_members, wgsl_size) = wgsl_struct(&module, name);
        assert_eq!(wgsl_members, rust_members, "{name}: members (name, offset) differ between WGSL and Rust");
        assert_eq!(wgsl_size, rust_size, "{name}: size differs between WGSL and Rust");
    }
}

#[test]
fn shader_constants_match_the_rust_ones() {
    let module = naga::front::wgsl::parse_str(SHADER_WGSL).expect("integrate.wgsl parses");
    let constant = |name: &str| -> u32 {
        let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).expect(name);
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref other => panic!("{name}: {other:?}"),
        }
    };
    for (name, value) in [
        ("N_DOF", N_DOF),
        ("N_WHEEL", N_WHEEL),
        ("N_AXIS", N_AXIS),
        ("N_SICK", N_SICK),
        ("N_SLOW", N_SLOW),
        ("N_SEG", N_SEG),
        ("SECTIONS", SECTIONS),
        ("ROW_NNZ", ROW_NNZ),
        ("SLOW_SPRUNG_Z", SLOW_SPRUNG_Z),
        ("SLOW_PITCH", SLOW_PITCH),
        ("SLOW_ROLL", SLOW_ROLL),
        ("GAIN_X", GAIN_X),
        ("GAIN_Y", GAIN_Y),
        ("GAIN_RX", GAIN_RX),
        ("GAIN_RY", GAIN_RY),
        ("SPRUNG_Z_DOF", SPRUNG_Z_DOF),
        ("PITCH_DOF", PITCH_DOF),
        ("ROLL_DOF", ROLL_DOF),
        ("FIRST_WHEEL_DOF", FIRST_WHEEL_DOF),
        ("FIRST_SEGMENT_DOF", FIRST_SEGMENT_DOF),
        ("THORACIC_SPINE_SEG", THORACIC_SPINE_SEG),
        ("PELVIS_SEG", PELVIS_SEG),
    ] {
        assert_eq!(constant(name) as usize, value, "constant {name}");
    }
}
