//! The time path where the linear model stops, against an independent integration of the
//! same 18 (or, on a suspension seat, 19) equations: an adaptive 8th-order Dormand–Prince
//! (DOP853) at tight tolerance over M z̈ = F_road − K z − C ż + f(z, ż, q), with the tyre's
//! contact, the stops, the dampers' asymmetry and the seat's end stops and friction written
//! here again from their definitions (not from the twin's stages). Both integrate the same
//! wheel inputs q(t), given as functions of time.

use ode_solvers::dop_shared::OutputType;
use ode_solvers::{DVector, Dop853, System};

use super::cpu::{dynamics_step, road_holding, Holding, Motion};
use super::layout::*;
use super::prepare::model_coeffs;
use crate::metrics::axes::AxisReading;
use crate::model::assembly::body_corners;
use crate::model::seat::SeatKind;
use crate::model::statics::StaticEquilibrium;
use crate::model::{LinearModel, Nonlinearity, Params, TyreContact, DOF_NAMES};

type State = DVector<f64>;

/// The wheel inputs of a manoeuvre: elevation and rate of each wheel's road at time t.
trait Inputs {
    fn at(&self, t: f64) -> ([f64; N_WHEEL], [f64; N_WHEEL]);
    /// Times where the inputs jump or kink (the adaptive integration restarts there).
    fn breaks(&self) -> Vec<f64>;
}

/// The wheel inputs at time t of a road `profile` (elevation and slope at a distance along
/// it) driven at `speed_m_s`: the front wheels at v·t, the rear a wheelbase behind.
fn axle_inputs(
    t: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
    profile: impl Fn(f64) -> (f64, f64),
) -> ([f64; N_WHEEL], [f64; N_WHEEL]) {
    let front = speed_m_s * t;
    let mut q = [0.0; N_WHEEL];
    let mut qdot = [0.0; N_WHEEL];
    for w in 0..N_WHEEL {
        let (y, slope) = profile(if w < 2 { front } else { front - wheelbase_m });
        q[w] = y;
        qdot[w] = slope * speed_m_s;
    }
    (q, qdot)
}

/// A transverse circular-arc hump of height h and chord ℓ at `start_m`, driven at `speed`
/// (point contact): the front wheels reach it first, the rear a wheelbase later.
struct Hump {
    height_m: f64,
    length_m: f64,
    start_m: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
}

impl Hump {
    fn profile(&self, x: f64) -> (f64, f64) {
        let (h, l) = (self.height_m, self.length_m);
        let u = x - self.start_m;
        if !(0.0..=l).contains(&u) {
            return (0.0, 0.0);
        }
        let radius = (l * l / 4.0 + h * h) / (2.0 * h);
        let from_middle = u - l / 2.0;
        let root = (radius * radius - from_middle * from_middle).sqrt();
        (root - (radius - h), -from_middle / root)
    }
}

impl Inputs for Hump {
    fn at(&self, t: f64) -> ([f64; N_WHEEL], [f64; N_WHEEL]) {
        axle_inputs(t, self.speed_m_s, self.wheelbase_m, |x| self.profile(x))
    }
    fn breaks(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for lag in [0.0, self.wheelbase_m] {
            out.push((self.start_m + lag) / self.speed_m_s);
            out.push((self.start_m + self.length_m + lag) / self.speed_m_s);
        }
        out
    }
}

/// A transverse cosine bump h·(1 − cos 2πu/ℓ)/2 at `start_m` (point contact): its rate is
/// continuous, so sums over the steps converge at the method's order.
struct CosineBump {
    height_m: f64,
    length_m: f64,
    start_m: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
}

impl CosineBump {
    fn profile(&self, x: f64) -> (f64, f64) {
        let u = x - self.start_m;
        if !(0.0..=self.length_m).contains(&u) {
            return (0.0, 0.0);
        }
        let wavenumber = 2.0 * std::f64::consts::PI / self.length_m;
        let phase = wavenumber * u;
        (0.5 * self.height_m * (1.0 - phase.cos()), 0.5 * self.height_m * phase.sin() * wavenumber)
    }
}

impl Inputs for CosineBump {
    fn at(&self, t: f64) -> ([f64; N_WHEEL], [f64; N_WHEEL]) {
        axle_inputs(t, self.speed_m_s, self.wheelbase_m, |x| self.profile(x))
    }
    fn breaks(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// A flat-bottomed pothole of depth d and opening ℓ in both tracks, seen through a footprint
/// of length `patch_m`: the mean of a vertical edge over the patch is a ramp one patch long.
struct Pothole {
    depth_m: f64,
    length_m: f64,
    patch_m: f64,
    start_m: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
}

impl Pothole {
    /// The footprint's mean elevation and its rate of change along x (per m).
    fn profile(&self, x: f64) -> (f64, f64) {
        let p = self.patch_m;
        // Fraction of the patch [x − p/2, x + p/2] over the hole [start, start + ℓ].
        let (lo, hi) = (self.start_m, self.start_m + self.length_m);
        let overlap = ((x + p / 2.0).min(hi) - (x - p / 2.0).max(lo)).max(0.0);
        let mut slope = 0.0;
        if x + p / 2.0 > lo && x + p / 2.0 < hi && x - p / 2.0 < lo {
            slope += 1.0;
        }
        if x - p / 2.0 > lo && x - p / 2.0 < hi && x + p / 2.0 > hi {
            slope -= 1.0;
        }
        (-self.depth_m * overlap / p, -self.depth_m * slope / p)
    }
}

impl Inputs for Pothole {
    fn at(&self, t: f64) -> ([f64; N_WHEEL], [f64; N_WHEEL]) {
        axle_inputs(t, self.speed_m_s, self.wheelbase_m, |x| self.profile(x))
    }
    fn breaks(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for lag in [0.0, self.wheelbase_m] {
            for edge in [self.start_m, self.start_m + self.length_m] {
                for side in [-0.5, 0.5] {
                    out.push((edge + side * self.patch_m + lag) / self.speed_m_s);
                }
            }
        }
        out
    }
}

/// The same equations as the solver's, written from their definitions.
struct Reference<'a, I: ?Sized> {
    model: LinearModel,
    params: &'a Params,
    static_load_n: [f64; N_WHEEL],
    unilateral: bool,
    inputs: &'a I,
}

impl<I: Inputs + ?Sized> Reference<'_, I> {
    /// The wheels' contact forces (N), the seat's travel (m, frame minus mount; 0 on a rigid
    /// seat) and the generalized forces beyond the linear model's.
    fn forces(&self, t: f64, z: &[f64], v: &[f64]) -> ([f64; N_WHEEL], f64, Vec<f64>) {
        let (q, qdot) = self.inputs.at(t);
        let vehicle = &self.params.vehicle;
        let mut contact = [0.0; N_WHEEL];
        let mut extra = vec![0.0; z.len()];
        let law = |k: f64, d0: f64, depth: f64| if depth > 0.0 { k * depth * depth / (depth + d0) } else { 0.0 };
        for (w, (lever, track)) in body_corners(vehicle).into_iter().enumerate() {
            let wheel = FIRST_WHEEL_DOF + w;
            let linear = self.static_load_n[w]
                + vehicle.tyre_stiffness * (q[w] - z[wheel])
                + vehicle.tyre_damping * (qdot[w] - v[wheel]);
            contact[w] = if self.unilateral { linear.max(0.0) } else { linear };
            // The linear model's K already holds the linear tyre; what a unilateral tyre does
            // not pull comes off it.
            extra[wheel] += contact[w] - linear;
            let travel = z[SPRUNG_Z_DOF] + lever * z[PITCH_DOF] + track * z[ROLL_DOF] - z[wheel];
            let rate = v[SPRUNG_Z_DOF] + lever * v[PITCH_DOF] + track * v[ROLL_DOF] - v[wheel];
            let stops = vehicle.stops(w);
            let push = law(stops.jounce.rate, stops.jounce.progression, -travel - stops.jounce_travel_m)
                - law(stops.rebound.rate, stops.rebound.progression, travel - stops.rebound_travel_m);
            let (c, asymmetry) = vehicle.damper(w);
            // The damper gives c(1 + a) extending and c(1 − a) compressing; C holds c.
            let damper = if rate > 0.0 { -c * asymmetry * rate } else { c * asymmetry * rate };
            let f = push + damper;
            extra[SPRUNG_Z_DOF] += f;
            extra[PITCH_DOF] += lever * f;
            extra[ROLL_DOF] += track * f;
            extra[wheel] -= f;
        }
        let Some(seat) = self.params.seat.suspension() else { return (contact, 0.0, extra) };
        // The mount z_r + g·α − h·β; the frame the last DOF; the spring and damper are in K, C.
        let (g, h) = (self.params.seat.g, self.params.seat.h);
        let frame = z.len() - 1;
        let travel = z[frame] - (z[SPRUNG_Z_DOF] + g * z[PITCH_DOF] - h * z[ROLL_DOF]);
        let rate = v[frame] - (v[SPRUNG_Z_DOF] + g * v[PITCH_DOF] - h * v[ROLL_DOF]);
        let half = 0.5 * seat.stroke;
        let push = law(seat.stop_rate, seat.stop_progression, -travel - half)
            - law(seat.stop_rate, seat.stop_progression, travel - half);
        let f = push - seat.friction * (rate / seat.friction_velocity).tanh();
        extra[frame] += f;
        extra[SPRUNG_Z_DOF] -= f;
        extra[PITCH_DOF] -= g * f;
        extra[ROLL_DOF] += h * f;
        (contact, travel, extra)
    }

    fn acceleration(&self, t: f64, z: &[f64], v: &[f64]) -> Vec<f64> {
        let (q, qdot) = self.inputs.at(t);
        let (_, _, extra) = self.forces(t, z, v);
        let n = z.len();
        let mut a = vec![0.0; n];
        for i in 0..n {
            let mut f = extra[i];
            for w in 0..N_WHEEL {
                f += self.model.input_stiffness[(i, w)] * q[w] + self.model.input_damping[(i, w)] * qdot[w];
            }
            for j in 0..n {
                f -= self.model.stiffness[(i, j)] * z[j] + self.model.damping[(i, j)] * v[j];
            }
            a[i] = f / self.model.mass[i];
        }
        a
    }
}

impl<I: Inputs + ?Sized> System<f64, State> for &Reference<'_, I> {
    fn system(&self, t: f64, y: &State, dy: &mut State) {
        let n = y.len() / 2;
        let (z, v) = (&y.as_slice()[..n], &y.as_slice()[n..]);
        let a = self.acceleration(t, z, v);
        for i in 0..n {
            dy[i] = v[i];
            dy[n + i] = a[i];
        }
    }
}

/// One integration's record at a fixed sampling step.
struct Record {
    dt_s: f64,
    acceleration: Vec<Vec<f64>>,
    contact_n: Vec<[f64; N_WHEEL]>,
    /// The seat's travel (m, frame minus mount; 0 on a rigid seat).
    seat_travel_m: Vec<f64>,
    /// Steps with a suspension past a stop (the central-difference records).
    stop_steps: usize,
}

impl Record {
    fn peak(&self, dof: usize) -> f64 {
        self.acceleration.iter().map(|a| a[dof].abs()).fold(0.0, f64::max)
    }
    fn flight_s(&self, w: usize) -> f64 {
        self.contact_n.iter().filter(|c| c[w] <= 0.0).count() as f64 * self.dt_s
    }
    fn lowest_contact_n(&self, w: usize) -> f64 {
        self.contact_n.iter().map(|c| c[w]).fold(f64::INFINITY, f64::min)
    }
    fn seat_travel_peak_m(&self) -> f64 {
        self.seat_travel_m.iter().map(|s| s.abs()).fold(0.0, f64::max)
    }
    /// Time with the seat's travel beyond ±`half_stroke_m` (s).
    fn seat_stop_s(&self, half_stroke_m: f64) -> f64 {
        self.seat_travel_m.iter().filter(|s| s.abs() > half_stroke_m).count() as f64 * self.dt_s
    }
}

/// The state `y` at `from` carried to `to` (no step where the interval is round-off).
fn advance<I: Inputs + ?Sized>(r: &Reference<'_, I>, from: f64, to: f64, y: State) -> State {
    if to - from < 1e-12 {
        return y;
    }
    // No stiffness test: DOP853's heuristic trips over the kinks of the contact and the stops.
    let (h_max, n_max, n_stiff) = (to - from, 1_000_000, u32::MAX);
    let mut solver = Dop853::from_param(
        r,
        from,
        to,
        to - from,
        y,
        1e-11,
        1e-13,
        0.9,
        0.0,
        0.333,
        6.0,
        h_max,
        0.0,
        n_max,
        n_stiff,
        OutputType::Sparse,
    );
    solver.integrate().expect("DOP853 integrates");
    solver.y_out().last().unwrap().clone()
}

/// DOP853 from rest at static equilibrium to `end_s`, restarting at every break of the
/// inputs, sampled every `sample_s`.
fn reference<I: Inputs + ?Sized>(params: &Params, inputs: &I, unilateral: bool, end_s: f64, sample_s: f64) -> Record {
    let r = Reference {
        model: LinearModel::full(params),
        params,
        static_load_n: StaticEquilibrium::of(params).tyre_load_n,
        unilateral,
        inputs,
    };
    let mut breaks: Vec<f64> = inputs.breaks().into_iter().filter(|&t| t > 0.0 && t < end_s).collect();
    breaks.sort_by(f64::total_cmp);
    breaks.push(end_s);
    let samples = (end_s / sample_s).round() as usize;
    let mut record = Record {
        dt_s: sample_s,
        acceleration: Vec::new(),
        contact_n: Vec::new(),
        seat_travel_m: Vec::new(),
        stop_steps: 0,
    };
    let n = r.model.n_dof();
    let mut y = State::zeros(2 * n);
    let mut t0 = 0.0;
    let mut next = 0usize;
    for t1 in breaks {
        // Sample times inside [t0, t1): integrate to each in turn (dense output would cross
        // the break).
        let mut from = t0;
        while next < samples && (next as f64 * sample_s) < t1 {
            let t = next as f64 * sample_s;
            y = advance(&r, from, t, y);
            from = from.max(t);
            let (z, v) = (&y.as_slice()[..n], &y.as_slice()[n..]);
            record.acceleration.push(r.acceleration(t, z, v));
            let (contact, seat_travel, _) = r.forces(t, z, v);
            record.contact_n.push(contact);
            record.seat_travel_m.push(seat_travel);
            next += 1;
        }
        y = advance(&r, from, t1, y);
        t0 = t1;
    }
    record
}

/// The twin's stages from rest at static equilibrium, step by step at `dt_s`, on a model of
/// `D` DOFs.
fn central_difference<I: Inputs + ?Sized, const D: usize>(
    params: &Params,
    inputs: &I,
    nonlinear: Nonlinearity,
    end_s: f64,
    dt_s: f64,
) -> Record {
    let coeffs = model_coeffs::<D>(params, nonlinear, AxisReading::default(), dt_s).unwrap();
    let mut st = ScenarioState::<f64, D>::zeroed();
    let (mut holding, mut motion) = (Holding::new(), Motion::new());
    let steps = (end_s / dt_s).round() as usize;
    let mut record =
        Record { dt_s, acceleration: Vec::new(), contact_n: Vec::new(), seat_travel_m: Vec::new(), stop_steps: 0 };
    for n in 0..steps {
        let (q, qdot) = inputs.at(n as f64 * dt_s);
        road_holding(&coeffs, &st, &q, &qdot, &mut holding);
        dynamics_step(&coeffs, &mut st, &q, &qdot, &holding, 0.0, dt_s, &mut motion);
        record.acceleration.push(motion.a.to_vec());
        record.contact_n.push(holding.contact_force);
        record.seat_travel_m.push(holding.seat_travel);
        record.stop_steps += holding.stop_depth.iter().any(|&d| d > 0.0) as usize;
    }
    record
}

/// How far a central-difference record is from the reference: the worst relative peak error
/// of the checked DOFs, the worst flight-time error (s) and the worst contact-force error at
/// the common sample times over the static load.
fn misfit(cd: &Record, exact: &Record, static_load_n: &[f64; N_WHEEL]) -> (f64, f64, f64, String) {
    let checked = ["sprung_z", "pelvis", "head", "wheel_fr", "wheel_fl", "wheel_rr", "wheel_rl"];
    let mut peak = (0.0, String::new());
    for name in checked {
        let d = DOF_NAMES.iter().position(|n| *n == name).unwrap();
        let err = (cd.peak(d) / exact.peak(d) - 1.0).abs();
        if err > peak.0 {
            peak = (err, format!("{name}: {:.2} against {:.2} m/s²", cd.peak(d), exact.peak(d)));
        }
    }
    let flight = (0..N_WHEEL).map(|w| (cd.flight_s(w) - exact.flight_s(w)).abs()).fold(0.0, f64::max);
    let every = (cd.dt_s / exact.dt_s).round() as usize;
    let mut force: f64 = 0.0;
    for (n, c) in cd.contact_n.iter().enumerate() {
        if let Some(e) = exact.contact_n.get(n * every) {
            for w in 0..N_WHEEL {
                force = force.max((c[w] - e[w]).abs() / static_load_n[w]);
            }
        }
    }
    (peak.0, flight, force, peak.1)
}

fn hump(params: &Params, height_m: f64, speed_kmh: f64) -> Hump {
    Hump { height_m, length_m: 3.7, start_m: 2.0, speed_m_s: speed_kmh / 3.6, wheelbase_m: params.vehicle.wheelbase() }
}

fn pothole(params: &Params, speed_kmh: f64) -> Pothole {
    Pothole {
        depth_m: 0.05,
        length_m: 0.6,
        patch_m: params.tyre.patch_length,
        start_m: 2.0,
        speed_m_s: speed_kmh / 3.6,
        wheelbase_m: params.vehicle.wheelbase(),
    }
}

/// On the 100 mm hump at 40 km/h (the rear wheels fly about 0.1 s), the 150 mm hump at
/// 30 km/h (the front wheels fly, the suspensions are in their stops for about 0.1 s) and the
/// 50 mm pothole at 20 km/h (the wheels drop in and strike its far edge), Δt = 1 ms: peak accelerations of body, pelvis, head and wheels within 2 %, flight
/// within 2 ms, the contact force within 2 % of the static load at every step. The linear
/// tyre, integrated the same way, misses the unilateral reference by far: the check tells.
#[test]
fn flight_and_stops_follow_an_adaptive_high_order_integration() {
    let params = Params::default();
    let static_load = StaticEquilibrium::of(&params).tyre_load_n;
    let dt = 1e-3;
    let cases: [(&str, Box<dyn Inputs>); 3] = [
        ("100 mm hump at 40 km/h", Box::new(hump(&params, 0.1, 40.0))),
        ("150 mm hump at 30 km/h", Box::new(hump(&params, 0.15, 30.0))),
        ("50 mm pothole at 20 km/h", Box::new(pothole(&params, 20.0))),
    ];
    let linear_tyre = Nonlinearity { tyre_contact: TyreContact::Linear, bump_stops: true };
    for (name, inputs) in cases {
        let end = 1.2;
        let exact = reference(&params, inputs.as_ref(), true, end, 2e-4);
        let cd = central_difference::<_, N_DOF>(&params, inputs.as_ref(), Nonlinearity::default(), end, dt);
        let linear = central_difference::<_, N_DOF>(&params, inputs.as_ref(), linear_tyre, end, dt);
        let flights: Vec<String> = (0..N_WHEEL).map(|w| format!("{:.1}", 1e3 * exact.flight_s(w))).collect();
        let longest = (0..N_WHEEL).map(|w| exact.flight_s(w)).fold(0.0, f64::max);
        assert!(longest > 0.02, "{name}: a wheel flies ({} ms)", flights.join(", "));
        let (peak, flight, force, worst) = misfit(&cd, &exact, &static_load);
        eprintln!(
            "{name}: flight {} ms, {} steps past a stop; peaks within {:.3} % (worst {worst}), flight within {:.1} ms, \
             contact force within {:.3} % of static",
            flights.join(", "),
            cd.stop_steps,
            100.0 * peak,
            1e3 * flight,
            100.0 * force
        );
        assert!(peak <= 0.02, "{name}: peak {:.2} % off ({worst})", 100.0 * peak);
        assert!(flight <= 0.002, "{name}: flight {:.1} ms off", 1e3 * flight);
        assert!(force <= 0.02, "{name}: contact force {:.2} % of static off", 100.0 * force);
        if name.contains("hump") {
            assert!(cd.stop_steps > 0, "{name}: a suspension reaches its stops");
        }
        let (_, linear_flight, linear_force, _) = misfit(&linear, &exact, &static_load);
        assert!(linear_flight > 0.002 && linear_force > 0.02, "{name}: the linear tyre is told apart");
        assert!((0..N_WHEEL).any(|w| linear.lowest_contact_n(w) < 0.0), "{name}: the linear tyre pulls");
    }
}

/// The order of accuracy through landings and stop contacts: halving Δt from 2 ms to
/// 0.25 ms divides the worst contact-force error by about 4 (second order, as on a smooth
/// force; 3.3 to 4.9 per halving), and the flight time (counted in steps) is within a step throughout.
#[test]
#[ignore = "a convergence study, 20 s; CI runs it"]
fn landing_stays_second_order_in_the_contact_force() {
    let params = Params::default();
    let static_load = StaticEquilibrium::of(&params).tyre_load_n;
    let h = hump(&params, 0.1, 40.0);
    let p = pothole(&params, 20.0);
    let cases: [(&str, &dyn Inputs); 2] = [("100 mm hump at 40 km/h", &h), ("50 mm pothole at 20 km/h", &p)];
    for (name, inputs) in cases {
        let exact = reference(&params, inputs, true, 1.2, 5e-5);
        let errors: Vec<(f64, f64)> = [2e-3, 1e-3, 5e-4, 2.5e-4]
            .into_iter()
            .map(|dt| {
                let (_, flight, force, _) = misfit(
                    &central_difference::<_, N_DOF>(&params, inputs, Nonlinearity::default(), 1.2, dt),
                    &exact,
                    &static_load,
                );
                assert!(flight <= dt, "{name}, Δt = {dt}: flight {:.2} ms off", 1e3 * flight);
                (dt, force)
            })
            .collect();
        for pair in errors.windows(2) {
            let order = (pair[0].1 / pair[1].1).log2();
            eprintln!(
                "{name}: Δt {} → {} ms, contact-force error {:.4} → {:.4} % of static, order {order:.2}",
                1e3 * pair[0].0,
                1e3 * pair[1].0,
                100.0 * pair[0].1,
                100.0 * pair[1].1
            );
            // The worst error of a kinked solution moves about from one Δt to the next.
            assert!(order > 1.5, "{name}: order {order:.2} from Δt = {} s", pair[0].0);
        }
        let (first, last) = (errors[0], errors[errors.len() - 1]);
        let order = (first.1 / last.1).log2() / (first.0 / last.0).log2();
        eprintln!("{name}: order {order:.2} from Δt = 2 ms to 0.25 ms");
        assert!(order > 1.8, "{name}: order {order:.2} over the range");
    }
}

/// The energy balance of a ride with flight, stops and asymmetric dampers (the 100 mm hump
/// at 40 km/h, dampers 3:1 rebound to compression): the change of the car's energy (kinetic,
/// springs, the tyres' and the stops' potentials, the tyre's a weight that a flying wheel
/// lifts) equals the work of the road less what the dampers dissipate, to the method's
/// order: the residual falls about 4× per halving of Δt. The ride runs on until the car is
/// at rest again, so that the energy's definition at an instant (central velocities, O(Δt)
/// apart from the scheme's own) drops out.
#[test]
fn a_ride_with_flight_balances_its_energy_to_the_step_order() {
    let mut params = Params::default();
    params.vehicle.damper_asymmetry.front = 0.5;
    params.vehicle.damper_asymmetry.rear = 0.5;
    let h = CosineBump {
        height_m: 0.12,
        length_m: 3.0,
        start_m: 2.0,
        speed_m_s: 40.0 / 3.6,
        wheelbase_m: params.vehicle.wheelbase(),
    };
    let model = LinearModel::full(&params);
    let v = &params.vehicle;
    let static_load = StaticEquilibrium::of(&params).tyre_load_n;
    let k_t = v.tyre_stiffness;
    let mut springs = model.stiffness.clone();
    for w in 0..N_WHEEL {
        springs[(FIRST_WHEEL_DOF + w, FIRST_WHEEL_DOF + w)] -= k_t;
    }
    // The tyre's potential in its compression d from static: ½k_t·d² in contact, and the
    // static load's lift past the point where it leaves the road.
    let tyre = |d: f64, load: f64| {
        let d_s = load / k_t;
        if d >= -d_s {
            0.5 * k_t * d * d
        } else {
            0.5 * k_t * d_s * d_s - load * (d + d_s)
        }
    };
    let stop = |k: f64, d0: f64, depth: f64| {
        if depth > 0.0 {
            k * (0.5 * depth * depth - d0 * depth + d0 * d0 * (1.0 + depth / d0).ln())
        } else {
            0.0
        }
    };
    let corners = body_corners(v);
    let balance = |dt: f64| -> (f64, usize, usize) {
        let coeffs = model_coeffs(&params, Nonlinearity::default(), AxisReading::default(), dt).unwrap();
        let mut st = ScenarioState::<f64>::zeroed();
        let (mut holding, mut motion) = (Holding::new(), Motion::new());
        let steps = (4.0 / dt).round() as usize;
        let (mut energy, mut work, mut dissipated, mut gross) = (Vec::new(), 0.0, 0.0, 0.0);
        let (mut last_net, mut flight, mut stopped) = (0.0, 0, 0);
        for n in 0..steps {
            let before = work - dissipated;
            let (q, qdot) = h.at(n as f64 * dt);
            let z = st.z;
            road_holding(&coeffs, &st, &q, &qdot, &mut holding);
            dynamics_step(&coeffs, &mut st, &q, &qdot, &holding, 0.0, dt, &mut motion);
            let vel = motion.vel;
            flight += holding.contact_force.iter().any(|&f| f <= 0.0) as usize;
            stopped += holding.stop_depth.iter().any(|&d| d > 0.0) as usize;
            let mut e = 0.0;
            for i in 0..N_DOF {
                e += 0.5 * model.mass[i] * vel[i] * vel[i];
                for j in 0..N_DOF {
                    e += 0.5 * z[i] * springs[(i, j)] * z[j];
                    dissipated += vel[i] * model.damping[(i, j)] * vel[j] * dt;
                }
            }
            for (w, (lever, track)) in corners.into_iter().enumerate() {
                let wheel = FIRST_WHEEL_DOF + w;
                e += tyre(q[w] - z[wheel], static_load[w]);
                let s = z[SPRUNG_Z_DOF] + lever * z[PITCH_DOF] + track * z[ROLL_DOF] - z[wheel];
                let stops = v.stops(w);
                e += stop(stops.jounce.rate, stops.jounce.progression, -s - stops.jounce_travel_m);
                e += stop(stops.rebound.rate, stops.rebound.progression, s - stops.rebound_travel_m);
                let rate = vel[SPRUNG_Z_DOF] + lever * vel[PITCH_DOF] + track * vel[ROLL_DOF] - vel[wheel];
                let (c, asymmetry) = v.damper(w);
                dissipated += c * asymmetry * rate.abs() * rate * dt;
                let power = holding.tyre_force[w] * qdot[w];
                work += power * dt;
                gross += power.abs() * dt;
            }
            energy.push(e);
            last_net = (work - dissipated) - before;
        }
        // The sums are the rectangle rule over [t_0, t_N]; the energies run to t_{N−1}: the
        // trapezoid rule over the same interval takes half the last step off.
        let change = energy[energy.len() - 1] - energy[0];
        ((change - (work - dissipated - 0.5 * last_net)).abs() / gross, flight, stopped)
    };
    let (_, flight, stopped) = balance(1e-3);
    assert!(flight > 20 && stopped > 0, "{flight} steps with a wheel off the road, {stopped} in a stop");
    let runs: Vec<(f64, f64)> = [1e-3, 5e-4, 2.5e-4, 1.25e-4].into_iter().map(|dt| (dt, balance(dt).0)).collect();
    for pair in runs.windows(2) {
        let order = (pair[0].1 / pair[1].1).log2();
        eprintln!(
            "energy balance: Δt {} → {} ms, residual {:.3e} → {:.3e} of the road's gross work, order {order:.2}",
            1e3 * pair[0].0,
            1e3 * pair[1].0,
            pair[0].1,
            pair[1].1
        );
        assert!(order > 1.5, "order {order:.2} from Δt = {} s", pair[0].0);
    }
    assert!(runs[0].1 < 1e-2, "residual {:.2e} of the road's work at Δt = 1 ms", runs[0].1);
}

/// A suspension seat over a 90 mm cosine bump at 30 km/h, its stroke cut to 50 mm so that the
/// frame strikes its end stops: the seat's travel peak within 2 %, its time past the stops
/// within 2 ms, the pelvis's and the frame's peak accelerations within 2 % of the adaptive
/// integration (Δt = 1 ms). The same seat without its friction in the solver misses the
/// reference by far: the check tells.
#[test]
fn a_suspension_seat_in_its_stops_follows_an_adaptive_integration() {
    let mut params = Params::default();
    params.seat.kind = SeatKind::Suspension;
    params.seat.suspension.stroke = 0.05;
    let half_stroke = 0.5 * params.seat.suspension.stroke;
    let bump = CosineBump {
        height_m: 0.09,
        length_m: 2.5,
        start_m: 2.0,
        speed_m_s: 30.0 / 3.6,
        wheelbase_m: params.vehicle.wheelbase(),
    };
    let end = 2.5;
    let exact = reference(&params, &bump, true, end, 2e-4);
    let cd = central_difference::<_, N_DOF_SEATED>(&params, &bump, Nonlinearity::default(), end, 1e-3);
    let mut frictionless = params.clone();
    frictionless.seat.suspension.friction = 0.0;
    let no_friction = central_difference::<_, N_DOF_SEATED>(&frictionless, &bump, Nonlinearity::default(), end, 1e-3);
    let pelvis = DOF_NAMES.iter().position(|n| *n == "pelvis").unwrap();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let travel = rel(cd.seat_travel_peak_m(), exact.seat_travel_peak_m());
    let stop_s = (cd.seat_stop_s(half_stroke) - exact.seat_stop_s(half_stroke)).abs();
    let pelvis_peak = rel(cd.peak(pelvis), exact.peak(pelvis));
    let frame_peak = rel(cd.peak(SEAT_FRAME_DOF), exact.peak(SEAT_FRAME_DOF));
    eprintln!(
        "seat travel peak {:.2} mm (reference {:.2}), {:.1} ms past the stops (reference {:.1}); pelvis peak \
         {:.3} m/s² ({:.3} %), frame peak {:.3} m/s² ({:.3} %); without friction the travel peaks at {:.2} mm",
        1e3 * cd.seat_travel_peak_m(),
        1e3 * exact.seat_travel_peak_m(),
        1e3 * cd.seat_stop_s(half_stroke),
        1e3 * exact.seat_stop_s(half_stroke),
        cd.peak(pelvis),
        100.0 * pelvis_peak,
        cd.peak(SEAT_FRAME_DOF),
        100.0 * frame_peak,
        1e3 * no_friction.seat_travel_peak_m()
    );
    assert!(exact.seat_stop_s(half_stroke) > 0.01, "the frame strikes its stops in the reference");
    assert!(travel <= 0.02, "seat travel peak {:.2} % off", 100.0 * travel);
    assert!(stop_s <= 0.002, "time past the seat's stops {:.1} ms off", 1e3 * stop_s);
    assert!(pelvis_peak <= 0.02, "pelvis peak {:.2} % off", 100.0 * pelvis_peak);
    assert!(frame_peak <= 0.02, "frame peak {:.2} % off", 100.0 * frame_peak);
    let unfit = rel(no_friction.seat_travel_peak_m(), exact.seat_travel_peak_m());
    assert!(unfit > 0.02, "the solver without the seat's friction is told apart ({:.2} %)", 100.0 * unfit);
}
