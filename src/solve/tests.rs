//! The solver against independent truth: closed-form free vibration and the steady-state
//! harmonic response of the linear model.

use nalgebra::Complex;

use super::cpu::{dynamics_step, road_holding, road_input, Holding, Motion};
use super::layout::*;
use super::prepare::{initial_state, model_coeffs};
use crate::metrics::axes::AxisReading;
use crate::model::{LinearModel, Nonlinearity, Params};

/// One step of the twin's stages: the forces of the state, then the dynamics.
fn step(
    model: &ModelCoeffs<f64>,
    st: &mut ScenarioState<f64>,
    q: &[f64; N_WHEEL],
    qdot: &[f64; N_WHEEL],
    accel: f64,
    dt: f64,
) -> Motion<f64, N_DOF> {
    let (mut holding, mut motion) = (Holding::new(), Motion::new());
    road_holding(model, st, q, qdot, &mut holding);
    dynamics_step(model, st, q, qdot, &holding, accel, dt, &mut motion);
    motion
}

#[test]
fn one_dof_oscillator_follows_its_closed_form() {
    let (m, k, c, dt) = (2.0, 800.0, 6.0, 1e-3);
    let mut model: ModelCoeffs<f64> = bytemuck::Zeroable::zeroed();
    model.gain[0][0] = 1.0 / (m + 0.5 * c * dt);
    model.kc[0][0] = KcEntry { col: 0, k, c };
    // Stops that never engage (their law divides by δ + δ0).
    model.jounce_travel = [1.0; N_WHEEL];
    model.rebound_travel = [1.0; N_WHEEL];
    model.jounce_stop_progression = [1.0; N_WHEEL];
    model.rebound_stop_progression = [1.0; N_WHEEL];
    let mut st = ScenarioState::<f64>::zeroed();
    let x0 = 0.01;
    st.z[0] = x0;
    // The method's starting value z_{-1} = z_0 − Δt·ż_0 + Δt²/2·z̈_0, as a backward velocity.
    let a0 = -k * x0 / m;
    st.v[0] = -0.5 * dt * a0;
    let (wn, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut worst: f64 = 0.0;
    for n in 0..10_000 {
        let t = n as f64 * dt;
        let exact = (-zeta * wn * t).exp() * (x0 * (wd * t).cos() + zeta * wn * x0 / wd * (wd * t).sin());
        worst = worst.max((st.z[0] - exact).abs());
        step(&model, &mut st, &[0.0; 4], &[0.0; 4], 0.0, dt);
    }
    eprintln!("1-DOF oscillator: largest displacement error {:.3e} of amplitude {x0}", worst);
    // 3× the measured 8.8e-7 m.
    assert!(worst < 2.6e-4 * x0, "largest error {worst}");
}

/// A road made of sinusoids (right track sin, left track 0.7·cos) read through the same
/// lookup the sweeps use; the steady-state acceleration amplitudes of the time integration
/// match ω²|H(ω)Q| from (K − ω²M + iωC)X = (Kq + iωCq)Q within 0.35 % (3× the measured
/// 0.114 %) at Δt = 1 ms, and so do ISO's axes, the body read at the seat pan, backrest and
/// floor by the seat geometry (z + x·α − y·β, −z·α̈ + g·α, z·β̈ − g·β, β̈, α̈).
#[test]
fn harmonic_road_response_matches_the_frequency_response() {
    let params = Params::default();
    let model = LinearModel::full(&params);
    let dt = 1e-3;
    let coeffs = [model_coeffs(&params, Nonlinearity::LINEAR, AxisReading::default(), dt).unwrap()];
    let wheelbase = params.vehicle.wheelbase();
    let checked = ["sprung_z", "pitch", "roll", "wheel_fr", "wheel_rl", "head", "thoracic_spine", "pelvis", "abdomen"];
    let mut worst: (f64, f64, &str) = (0.0, 0.0, "");
    let mut worst_axis: (f64, f64, &str) = (0.0, 0.0, "");
    for f in [0.8, 1.5, 3.0, 4.7, 8.0, 11.0, 13.3, 20.0] {
        let speed = 15.0;
        let wavelength = speed / f;
        let samples = 2000u32;
        let dx = wavelength / samples as f64;
        let phase = |i: u32| 2.0 * std::f64::consts::PI * i as f64 / samples as f64;
        let road: Vec<[f64; 4]> = (0..samples)
            .map(|i| {
                let (r, l) = (phase(i).sin(), 0.7 * phase(i).cos());
                [r, l, r, l]
            })
            .collect();
        let front_offset = wheelbase / dx;
        let scn = ScenarioParams::<f64> {
            road_len: samples,
            n_measure: u32::MAX,
            ckpt_steps: 1,
            front_offset_index: front_offset.floor() as u32,
            road_scale: 0.002,
            front_offset_frac: front_offset.fract(),
            ..Default::default()
        };
        let amplitude = 0.002;
        let w = 2.0 * std::f64::consts::PI * f;
        let delay = 2.0 * std::f64::consts::PI * wheelbase / wavelength;
        // Complex amplitudes for q = Im(Q e^{iωt}).
        let q = [
            Complex::from_polar(amplitude, delay),
            Complex::from_polar(0.7 * amplitude, delay + std::f64::consts::FRAC_PI_2),
            Complex::from_polar(amplitude, 0.0),
            Complex::from_polar(0.7 * amplitude, std::f64::consts::FRAC_PI_2),
        ];
        let h = model.displacement_response(f);
        let motion = super::motion::Motion::constant(speed, dt, dx, 0.002);
        let start = motion.cursor::<f64>(0, 1000);
        let (q0, qd0, _) = road_input(&scn, &start, &road, 0);
        let mut st = initial_state(&model.static_gain(), &q0, &qd0);
        let settle = (20.0 / dt) as u32;
        let periods = (10.0 * f).ceil();
        let measure = (periods / f / dt).round() as u32;
        let mut sin_sum = [0.0; N_DOF + N_AXIS_CHANNELS];
        let mut cos_sum = [0.0; N_DOF + N_AXIS_CHANNELS];
        for n in 0..settle + measure {
            // The cursor moves on every step so the lookup is exercised across chunks.
            let cursor = motion.cursor::<f64>(n - n % 1000, 1000);
            let (qq, qd, accel) = road_input(&scn, &cursor, &road, n % 1000);
            let response = step(&coeffs[0], &mut st, &qq, &qd, accel, dt);
            let axes = super::cpu::iso_axes(&coeffs[0], &response, accel);
            let a = response.a;
            if n >= settle {
                let t = n as f64 * dt;
                for (d, x) in a.iter().chain(&axes).enumerate() {
                    sin_sum[d] += x * (w * t).sin();
                    cos_sum[d] += x * (w * t).cos();
                }
            }
        }
        let amplitude_of = |d: usize| 2.0 / measure as f64 * (sin_sum[d].powi(2) + cos_sum[d].powi(2)).sqrt();
        let iso = iso_axes_of_the_body(&params, &model, &h, &q, w);
        for (name, expected) in iso {
            let axis = SIMULATED_AXES.iter().position(|a| a.name() == name).unwrap();
            let err = (amplitude_of(N_DOF + axis) / expected.norm() - 1.0).abs();
            if err > worst_axis.0 {
                worst_axis = (err, f, name);
            }
            assert!(
                err <= 0.0035,
                "{name} at {f} Hz: {} vs {} ({:.3} %)",
                amplitude_of(N_DOF + axis),
                expected.norm(),
                100.0 * err
            );
        }
        for name in checked {
            let d = model.dof(name).unwrap();
            let x: Complex<f64> = (0..4).map(|i| h[(d, i)] * q[i]).sum();
            let expected = w * w * x.norm();
            let measured = amplitude_of(d);
            let err = (measured / expected - 1.0).abs();
            if err > worst.0 {
                worst = (err, f, name);
            }
            assert!(err <= 0.0035, "{name} at {f} Hz: {measured} vs {expected} ({:.3} %)", 100.0 * err);
        }
    }
    eprintln!("harmonic road: worst amplitude error {:.4} % ({} Hz, {})", 100.0 * worst.0, worst.1, worst.2);
    eprintln!("harmonic road, ISO axes: worst {:.4} % ({} Hz, {})", 100.0 * worst_axis.0, worst_axis.1, worst_axis.2);
}

/// ISO's axes of the rigid body from its displacement response `h` to the wheel inputs `q`
/// at ω = `w`: the complex acceleration amplitudes at the seat pan, backrest and floor by the
/// seat geometry, with gravity's part along the tilted axes.
fn iso_axes_of_the_body(
    params: &Params,
    model: &LinearModel,
    h: &nalgebra::DMatrix<Complex<f64>>,
    q: &[Complex<f64>; 4],
    w: f64,
) -> [(&'static str, Complex<f64>); 5] {
    let x_of = |name: &str| -> Complex<f64> {
        let d = model.dof(name).unwrap();
        (0..4).map(|i| h[(d, i)] * q[i]).sum()
    };
    let (x_z, x_pitch, x_roll) = (x_of("sprung_z"), x_of("pitch"), x_of("roll"));
    let seat = &params.seat;
    let g0 = crate::model::statics::STANDARD_GRAVITY_M_S2;
    let w2 = w * w;
    [
        ("seat_z", w2 * (x_z + seat.g * x_pitch - seat.h * x_roll)),
        ("back_x", (w2 * (seat.h_s + seat.backrest_z) + g0) * x_pitch),
        ("feet_y", (-w2 * (seat.h_s + seat.feet_z) - g0) * x_roll),
        ("seat_rx", w2 * x_roll),
        ("seat_ry", w2 * x_pitch),
    ]
}

#[test]
fn unstable_time_step_is_refused_naming_the_highest_frequency() {
    let err = crate::model::modal::check_time_step(&LinearModel::full(&Params::default()), 0.003).unwrap_err();
    assert_eq!(err.kind, crate::error::ErrorKind::Input);
    assert!(err.message.contains("highest natural frequency"), "{}", err.message);
    assert!(err.message.contains("Hz"), "{}", err.message);
}

/// Under a constant longitudinal acceleration the car settles at the static pitch and axle
/// loads of the closed form: the moment M = Σ m·height·a_x on a heave–pitch pair of axle
/// springs (suspension and tyre in series, two wheels each) gives α = M(k_F + k_R)/(k_F k_R L²)
/// and moves M/L from the rear axle to the front (the driver's chain carries no static load).
/// The solver, integrated from rest at −4 m/s², ends there, and its seat x axis reads a_x.
#[test]
fn constant_braking_settles_at_the_closed_form_pitch_and_axle_loads() {
    let params = Params::default();
    let v = &params.vehicle;
    let accel = -4.0;
    let moment = super::prepare::pitch_load(&params) * accel;
    let series = |k_s: f64| 2.0 * k_s * v.tyre_stiffness / (k_s + v.tyre_stiffness);
    let (k_f, k_r, l) = (series(v.suspension_stiffness.front), series(v.suspension_stiffness.rear), v.wheelbase());
    let pitch = moment * (k_f + k_r) / (k_f * k_r * l * l);
    let transfer = -moment / l;
    assert!(pitch < 0.0 && transfer > 0.0, "braking dips the nose and loads the front axle");
    // The static solution of the full model: K z = F.
    let model = LinearModel::full(&params);
    let mut force = nalgebra::DVector::zeros(N_DOF);
    force[PITCH_DOF] = moment;
    let z = model.stiffness.clone().lu().solve(&force).unwrap();
    let tyre_load = |w: usize| -v.tyre_stiffness * z[FIRST_WHEEL_DOF + w];
    assert!((z[PITCH_DOF] / pitch - 1.0).abs() < 1e-9, "K⁻¹F pitch {} against {pitch}", z[PITCH_DOF]);
    assert!(((tyre_load(0) + tyre_load(1)) / transfer - 1.0).abs() < 1e-9);
    assert!(((tyre_load(2) + tyre_load(3)) / -transfer - 1.0).abs() < 1e-9);
    // The solver from rest, 20 s at the constant deceleration on a flat road.
    let dt = 1e-3;
    let coeffs = model_coeffs(&params, Nonlinearity::LINEAR, AxisReading::default(), dt).unwrap();
    let mut st = ScenarioState::<f64>::zeroed();
    let mut last = Motion::new();
    for _ in 0..20_000 {
        last = step(&coeffs, &mut st, &[0.0; 4], &[0.0; 4], accel, dt);
    }
    assert!((st.z[PITCH_DOF] / pitch - 1.0).abs() < 1e-6, "solver pitch {} against {pitch}", st.z[PITCH_DOF]);
    // Settled, a seat accelerometer reads the deceleration and gravity's part along the
    // pitched seat (ISO's axes with the tilt's gravity component).
    let axes = super::cpu::iso_axes(&coeffs, &last, accel);
    let tilted = accel + crate::model::statics::STANDARD_GRAVITY_M_S2 * pitch;
    assert!((axes[0] / tilted - 1.0).abs() < 1e-6, "seat x {} once settled, a_x + g·α {tilted}", axes[0]);
}
