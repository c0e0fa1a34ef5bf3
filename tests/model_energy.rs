//! The full 18-DOF assembly against an independent construction: M, K, C and the road-input
//! matrices as Hessians of the kinetic, potential and dissipation energies, written spring by
//! spring of docs/methods.md ("The model") (not through the model's link list); rigid pitch and roll of car,
//! seat and driver with the road following stretch nothing; the seat point moves by g and −h
//! for unit pitch and roll.

use nalgebra::{DMatrix, DVector};
use ridesweep::model::{LinearModel, Params};

/// Coordinates: the 18 DOFs (z_r, α, β, wheels FR FL RR RL, the 11 segments in docs/methods.md
/// order), then the road under FR, FL, RR, RL.
const N: usize = 18;
const N_ALL: usize = N + 4;
const ZR: usize = 0;
const ALPHA: usize = 1;
const BETA: usize = 2;
const WHEEL: [usize; 4] = [3, 4, 5, 6];
const ROAD: [usize; 4] = [18, 19, 20, 21];
const HEAD: usize = 7;
const NECK: usize = 8;
const LOWER_ARM: usize = 9;
const UPPER_ARM: usize = 10;
const TORSO: usize = 11;
const THORACIC_SPINE: usize = 12;
const THORAX: usize = 13;
const DIAPHRAGM: usize = 14;
const LUMBAR_SPINE: usize = 15;
const ABDOMEN: usize = 16;
const PELVIS: usize = 17;

/// One spring–damper: stiffness, damping and its elongation as a function of the coordinates.
type Spring = (f64, f64, Box<dyn Fn(&[f64]) -> f64>);

/// Every spring of docs/methods.md ("The model"), each elongation written out point by point.
fn springs(p: &Params) -> Vec<Spring> {
    let v = p.vehicle.clone();
    let (g, h) = (p.seat.g, p.seat.h);
    let kh = |name: &str| (p.human.link_stiffness(name), p.human.link_damping(name));
    let mut out: Vec<Spring> = Vec::new();
    // Suspensions: body point above each wheel minus the wheel. Front right z_r + aα + cβ,
    // front left z_r + aα − cβ, rear right z_r − bα + dβ, rear left z_r − bα − dβ.
    let (a, b, c, d) = (v.a, v.b, v.c, v.d);
    let (kf, cf, kr, cr) = (
        v.suspension_stiffness.front,
        v.suspension_damping.front,
        v.suspension_stiffness.rear,
        v.suspension_damping.rear,
    );
    out.push((kf, cf, Box::new(move |x: &[f64]| x[ZR] + a * x[ALPHA] + c * x[BETA] - x[WHEEL[0]])));
    out.push((kf, cf, Box::new(move |x: &[f64]| x[ZR] + a * x[ALPHA] - c * x[BETA] - x[WHEEL[1]])));
    out.push((kr, cr, Box::new(move |x: &[f64]| x[ZR] - b * x[ALPHA] + d * x[BETA] - x[WHEEL[2]])));
    out.push((kr, cr, Box::new(move |x: &[f64]| x[ZR] - b * x[ALPHA] - d * x[BETA] - x[WHEEL[3]])));
    // Tyres: wheel minus the road under it.
    for w in 0..4 {
        out.push((v.tyre_stiffness, v.tyre_damping, Box::new(move |x: &[f64]| x[WHEEL[w]] - x[ROAD[w]])));
    }
    // The driver's links (upper segment minus lower), then pelvis minus the seat point
    // z_r + gα − hβ.
    let pairs = [
        ("head_neck", HEAD, NECK),
        ("neck_thoracic_spine", NECK, THORACIC_SPINE),
        ("lower_arm_upper_arm", LOWER_ARM, UPPER_ARM),
        ("upper_arm_torso", UPPER_ARM, TORSO),
        ("torso_thorax", TORSO, THORAX),
        ("torso_thoracic_spine", TORSO, THORACIC_SPINE),
        ("thoracic_spine_lumbar_spine", THORACIC_SPINE, LUMBAR_SPINE),
        ("thorax_diaphragm", THORAX, DIAPHRAGM),
        ("diaphragm_abdomen", DIAPHRAGM, ABDOMEN),
        ("lumbar_spine_pelvis", LUMBAR_SPINE, PELVIS),
        ("abdomen_pelvis", ABDOMEN, PELVIS),
    ];
    for (name, upper, lower) in pairs {
        let (k, c) = kh(name);
        out.push((k, c, Box::new(move |x: &[f64]| x[upper] - x[lower])));
    }
    let (k, c) = kh("pelvis_seat");
    out.push((k, c, Box::new(move |x: &[f64]| x[PELVIS] - (x[ZR] + g * x[ALPHA] - h * x[BETA]))));
    out
}

/// Hessian of the quadratic form ½ Σ w·e(x)² over all coordinates, by polarisation:
/// H_ij = E(u_i + u_j) − E(u_i) − E(u_j) for unit vectors u (exact for a quadratic form).
fn hessian(springs: &[Spring], weight: impl Fn(&Spring) -> f64) -> DMatrix<f64> {
    let energy = |x: &[f64]| springs.iter().map(|s| 0.5 * weight(s) * s.2(x).powi(2)).sum::<f64>();
    let unit = |i: usize| {
        let mut x = [0.0; N_ALL];
        x[i] = 1.0;
        x
    };
    DMatrix::from_fn(N_ALL, N_ALL, |i, j| {
        let mut both = unit(i);
        both[j] += 1.0;
        if i == j {
            energy(&unit(i)) * 2.0
        } else {
            energy(&both) - energy(&unit(i)) - energy(&unit(j))
        }
    })
}

fn assert_equal(name: &str, got: &DMatrix<f64>, want: &DMatrix<f64>) {
    assert_eq!(got.shape(), want.shape(), "{name}");
    let scale = want.abs().max();
    let gap = (got - want).abs().max();
    eprintln!("{name}: largest difference {gap:.2e} of {scale:.3e}");
    assert!(gap <= 1e-12 * scale, "{name}: the assembly differs from the energy construction by {gap:e}");
}

/// The defaults, and a set where every symmetry of the defaults is broken (front and rear
/// tracks differ, tyres damp, the seat sits ahead and on the right), so a swapped lever or
/// sign cannot hide.
fn parameter_sets() -> Vec<Params> {
    let mut skewed = Params::default();
    skewed.vehicle.c = 0.74;
    skewed.vehicle.d = 0.58;
    skewed.vehicle.tyre_damping = 150.0;
    skewed.seat.g = 0.35;
    skewed.seat.h = -0.41;
    vec![Params::default(), skewed]
}

#[test]
fn assembly_equals_the_hessians_of_kinetic_potential_and_dissipation_energy() {
    for params in parameter_sets() {
        assembly_matches_energies(&params);
    }
}

fn assembly_matches_energies(params: &Params) {
    let model = LinearModel::full(params);
    let s = springs(params);
    let hk = hessian(&s, |sp| sp.0);
    let hc = hessian(&s, |sp| sp.1);
    // Force on the DOFs: −∂V/∂z = −K z + Kq q, so K = H_zz and Kq = −H_zq (C, Cq alike).
    assert_equal("K", &model.stiffness, &hk.view((0, 0), (N, N)).into_owned());
    assert_equal("C", &model.damping, &hc.view((0, 0), (N, N)).into_owned());
    assert_equal("Kq", &model.input_stiffness, &(-hk.view((0, N), (N, 4)).into_owned()));
    assert_equal("Cq", &model.input_damping, &(-hc.view((0, N), (N, 4)).into_owned()));
    // Kinetic energy ½ Σ m ż²: M is the diagonal of the inertias, in DOF order.
    let v = &params.vehicle;
    let h = &params.human;
    let inertia = [
        v.sprung_mass,
        v.pitch_inertia,
        v.roll_inertia,
        v.unsprung_mass.front,
        v.unsprung_mass.front,
        v.unsprung_mass.rear,
        v.unsprung_mass.rear,
        h.segment_mass("head"),
        h.segment_mass("neck"),
        h.segment_mass("lower_arm"),
        h.segment_mass("upper_arm"),
        h.segment_mass("torso"),
        h.segment_mass("thoracic_spine"),
        h.segment_mass("thorax"),
        h.segment_mass("diaphragm"),
        h.segment_mass("lumbar_spine"),
        h.segment_mass("abdomen"),
        h.segment_mass("pelvis"),
    ];
    assert_eq!(model.mass, DVector::from_row_slice(&inertia));
}

/// The static and damping forces of a displacement z with road q.
fn forces(model: &LinearModel, z: &[f64; N], q: &[f64; 4]) -> (DVector<f64>, DVector<f64>) {
    let (z, q) = (DVector::from_row_slice(z), DVector::from_row_slice(q));
    (&model.stiffness * &z - &model.input_stiffness * &q, &model.damping * &z - &model.input_damping * &q)
}

/// A rigid rotation of car, seat and driver, the road following under the wheels.
fn rigid(params: &Params, pitch: f64, roll: f64) -> ([f64; N], [f64; 4]) {
    let v = &params.vehicle;
    let mut z = [0.0; N];
    z[ALPHA] = pitch;
    z[BETA] = roll;
    let wheels =
        [v.a * pitch + v.c * roll, v.a * pitch - v.c * roll, -v.b * pitch + v.d * roll, -v.b * pitch - v.d * roll];
    for w in 0..4 {
        z[WHEEL[w]] = wheels[w];
    }
    z[HEAD..=PELVIS].fill(params.seat.g * pitch - params.seat.h * roll);
    (z, wheels)
}

#[test]
fn rigid_pitch_and_roll_with_the_road_following_produce_no_force() {
    for params in parameter_sets() {
        let model = LinearModel::full(&params);
        let scale = model.stiffness.abs().max();
        for (pitch, roll) in [(1.0, 0.0), (0.0, 1.0), (0.3, -0.7)] {
            let (z, q) = rigid(&params, pitch, roll);
            let (spring, damper) = forces(&model, &z, &q);
            assert!(spring.abs().max() <= 1e-12 * scale, "pitch {pitch}, roll {roll}: spring forces {spring}");
            assert!(damper.abs().max() <= 1e-12 * scale, "pitch {pitch}, roll {roll}: damper forces {damper}");
        }
    }
}

/// With the body pitched (or rolled) by one radian and everything else held, only the
/// pelvis–seat link of the driver is stretched, by the seat point's motion: g for pitch, −h
/// for roll; its force on the pelvis is k_p times that.
#[test]
fn the_seat_point_moves_by_g_for_unit_pitch_and_by_minus_h_for_unit_roll() {
    for params in parameter_sets() {
        seat_point_moves_by_g_and_minus_h(&params);
    }
}

fn seat_point_moves_by_g_and_minus_h(params: &Params) {
    let model = LinearModel::full(params);
    let (k_p, c_p) = (params.human.link_stiffness("pelvis_seat"), params.human.link_damping("pelvis_seat"));
    for (dof, seat_motion) in [(ALPHA, params.seat.g), (BETA, -params.seat.h)] {
        let mut z = [0.0; N];
        z[dof] = 1.0;
        let (spring, damper) = forces(&model, &z, &[0.0; 4]);
        // Force on the pelvis −k_p·(0 − seat motion) appears as K z = −k_p·seat motion.
        assert!((spring[PELVIS] + k_p * seat_motion).abs() <= 1e-12 * k_p, "{}", spring[PELVIS]);
        assert!((damper[PELVIS] + c_p * seat_motion).abs() <= 1e-12 * c_p, "{}", damper[PELVIS]);
        for seg in HEAD..PELVIS {
            assert_eq!(spring[seg], 0.0, "segment {seg} feels the pitch or roll directly");
        }
    }
}
