//! The seat as a design choice: rigid on the car body (the source paper's model), or a
//! suspension seat whose frame rides on a spring, a damper, friction and end stops between
//! the body's seat mount and the cushion the driver sits on (`[seat] kind`, `[seat.suspension]`).

use serde::{Deserialize, Serialize};

use super::vehicle::Rule;
use crate::dsp::quadrature::trapezoid;
use crate::error::Result;

/// How the seat is carried by the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeatKind {
    /// The cushion sits on the body's seat mount (the source's 18-DOF model).
    #[default]
    Rigid,
    /// The cushion sits on a seat frame, one more DOF, suspended from the mount.
    Suspension,
}

impl SeatKind {
    /// Every kind.
    pub(crate) const ALL: [SeatKind; 2] = [SeatKind::Rigid, SeatKind::Suspension];

    /// The name the parameter file and the dataset use.
    pub fn name(self) -> &'static str {
        match self {
            SeatKind::Rigid => "rigid",
            SeatKind::Suspension => "suspension",
        }
    }
}

/// A suspension seat (`[seat.suspension]` of `data/params.toml`), used when `kind =
/// "suspension"` and kept unused otherwise, so one file can switch kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionSeat {
    /// Mass of the seat frame, seat pan and backrest (kg), taken out of the sprung mass.
    pub mass: f64,
    /// Spring rate between the mount and the frame (N/m).
    pub stiffness: f64,
    /// Viscous damping between the mount and the frame (N·s/m).
    pub damping: f64,
    /// Total stroke (m): the end stops sit at ±stroke/2 from the static position.
    pub stroke: f64,
    /// End-stop rate k of the law k·δ²/(δ + δ0) past a stop by δ (N/m).
    pub stop_rate: f64,
    /// End-stop progression δ0 (m).
    pub stop_progression: f64,
    /// Coulomb friction F of F·tanh(v/v0) on the frame's velocity relative to the mount (N).
    pub friction: f64,
    /// Velocity v0 over which the friction is smoothed (m/s).
    pub friction_velocity: f64,
}

impl SuspensionSeat {
    /// Refuse values that make the seat meaningless, naming the key.
    pub(crate) fn validate(&self) -> Result<()> {
        let key = |name: &str| format!("seat.suspension.{name}");
        for (name, value, rule) in [
            ("mass", self.mass, Rule::Positive),
            ("stiffness", self.stiffness, Rule::Positive),
            ("stroke", self.stroke, Rule::Positive),
            ("friction_velocity", self.friction_velocity, Rule::Positive),
            ("damping", self.damping, Rule::NonNegative),
            ("stop_rate", self.stop_rate, Rule::NonNegative),
            ("stop_progression", self.stop_progression, Rule::NonNegative),
            ("friction", self.friction, Rule::NonNegative),
        ] {
            rule.check(&key(name), value)?;
        }
        Ok(())
    }

    /// The suspension's stiffness with an end stop fully engaged (N/m): the stop law's slope
    /// tends to its rate, so this bounds the frame's stiffest state.
    pub(crate) fn engaged_stiffness(&self) -> f64 {
        self.stiffness + self.stop_rate
    }
}

/// E[sech²(X)] for X ~ N(0, s²): the trapezoid rule over ±8 s (or ±40, where sech² is below
/// 10⁻³⁴), fine enough for both the Gaussian and sech², is exponentially accurate for this
/// smooth, fast-decaying integrand.
fn expected_sech_squared(s: f64) -> f64 {
    if s == 0.0 {
        return 1.0;
    }
    let half_width = (8.0 * s).min(40.0);
    let n = 4000;
    let density = |x: f64| (-0.5 * (x / s).powi(2)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
    trapezoid((0..=n).map(|i| {
        let x = half_width * (2.0 * i as f64 / n as f64 - 1.0);
        (x, density(x) / x.cosh().powi(2))
    }))
}

/// The equivalent viscous damping (N·s/m) of the friction F·tanh(v/v0) for a Gaussian relative
/// velocity of standard deviation `velocity_sd_m_s`.
pub(crate) fn equivalent_damping(friction_n: f64, friction_velocity_m_s: f64, velocity_sd_m_s: f64) -> f64 {
    friction_n / friction_velocity_m_s * expected_sech_squared(velocity_sd_m_s / friction_velocity_m_s)
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::model::assembly::{segment_dof, LinearModel, N_DOF, PITCH, ROLL, SEAT_FRAME, SPRUNG_Z};
    use crate::model::params::{Segment, SEAT_LINK};
    use crate::model::statics::StaticEquilibrium;
    use crate::model::Params;

    fn suspension_params() -> Params {
        let mut p = Params::default();
        p.seat.kind = SeatKind::Suspension;
        p
    }

    /// The suspension seat's model written out by hand from the rigid one: the cushion
    /// (pelvis to mount) moved to pelvis–frame, the seat's spring and damper between frame and
    /// mount, the frame's mass out of the body's. Independent of the link list that builds it.
    #[test]
    fn suspension_seat_model_is_the_rigid_one_with_the_cushion_on_a_frame() {
        let p = suspension_params();
        let rigid = LinearModel::full(&Params::default());
        let model = LinearModel::full(&p);
        let n = N_DOF + 1;
        assert_eq!(model.n_dof(), n);
        let mut mount = DVector::zeros(n);
        (mount[SPRUNG_Z], mount[PITCH], mount[ROLL]) = (1.0, p.seat.g, -p.seat.h);
        let unit = |i: usize| DVector::from_fn(n, |j, _| if i == j { 1.0 } else { 0.0 });
        let pelvis = unit(segment_dof(Segment::PELVIS));
        let frame = unit(SEAT_FRAME);
        let seat = &p.seat.suspension;
        let link = |a: &DVector<f64>, b: &DVector<f64>| (a - b) * (a - b).transpose();
        let grow = |m: &DMatrix<f64>| m.clone().resize(n, n, 0.0);
        let (k_c, c_c) = (p.human.link_stiffness(SEAT_LINK.name), p.human.link_damping(SEAT_LINK.name));
        let stiffness = grow(&rigid.stiffness) - link(&pelvis, &mount) * k_c
            + link(&pelvis, &frame) * k_c
            + link(&frame, &mount) * seat.stiffness;
        let damping = grow(&rigid.damping) - link(&pelvis, &mount) * c_c
            + link(&pelvis, &frame) * c_c
            + link(&frame, &mount) * seat.damping;
        let scale = rigid.stiffness.abs().max();
        assert!((&model.stiffness - &stiffness).abs().max() <= 1e-12 * scale);
        assert!((&model.damping - &damping).abs().max() <= 1e-12 * rigid.damping.abs().max());
        assert_eq!(model.mass[SPRUNG_Z], p.vehicle.sprung_mass - seat.mass);
        assert_eq!(model.mass[SEAT_FRAME], seat.mass);
        assert_eq!(model.input_stiffness.rows(n - 1, 1).abs().max(), 0.0, "the road does not touch the frame");
    }

    /// The frame's mass comes out of the sprung mass whose centre of mass includes it: the
    /// car's weight and its tyre loads are the rigid seat's.
    #[test]
    fn static_tyre_loads_do_not_depend_on_the_seat_kind() {
        let rigid = StaticEquilibrium::of(&Params::default());
        let suspended = StaticEquilibrium::of(&suspension_params());
        for w in 0..4 {
            let (a, b) = (rigid.tyre_load_n[w], suspended.tyre_load_n[w]);
            assert!((a - b).abs() <= 1e-9 * a, "wheel {w}: {a} vs {b}");
        }
        assert!((rigid.total_weight_n - suspended.total_weight_n).abs() <= 1e-9 * rigid.total_weight_n);
    }

    #[test]
    fn bad_seat_values_are_refused_by_key() {
        for (key, value, expected) in [
            ("mass", 0.0, "seat.suspension.mass = 0"),
            ("stiffness", -1.0, "seat.suspension.stiffness = -1"),
            ("stroke", 0.0, "seat.suspension.stroke = 0"),
            ("friction_velocity", 0.0, "seat.suspension.friction_velocity = 0"),
            ("damping", -1.0, "seat.suspension.damping = -1"),
            ("friction", -1.0, "seat.suspension.friction = -1"),
            ("stop_rate", -1.0, "seat.suspension.stop_rate = -1"),
            ("stop_progression", f64::NAN, "seat.suspension.stop_progression = NaN"),
        ] {
            let mut p = Params::default();
            let seat = &mut p.seat.suspension;
            *match key {
                "mass" => &mut seat.mass,
                "stiffness" => &mut seat.stiffness,
                "stroke" => &mut seat.stroke,
                "friction_velocity" => &mut seat.friction_velocity,
                "damping" => &mut seat.damping,
                "friction" => &mut seat.friction,
                "stop_rate" => &mut seat.stop_rate,
                _ => &mut seat.stop_progression,
            } = value;
            let message = p.validate().unwrap_err().message;
            assert!(message.starts_with(expected), "{key}: {message}");
        }
        let mut heavy = suspension_params();
        heavy.seat.suspension.mass = heavy.vehicle.sprung_mass;
        assert!(heavy.validate().unwrap_err().message.contains("part of vehicle.sprung_mass"));
    }

    /// Limits of E[sech²(X)]: 1 − s² + O(s⁴) for a narrow X (sech² = 1 − x² + …), and
    /// 2φ(0)/s·(1 − π²/(24 s²) + …) for a wide one (∫sech² = 2, ∫x²sech² = π²/6).
    #[test]
    fn expected_sech_squared_has_its_limits() {
        let narrow = expected_sech_squared(1e-3);
        assert!((narrow - (1.0 - 1e-6)).abs() < 1e-11, "{narrow}");
        let s = 1e3;
        let wide = expected_sech_squared(s) * s / (2.0 / (2.0 * std::f64::consts::PI).sqrt());
        assert!((wide - 1.0).abs() < 1e-5, "{wide}");
        assert_eq!(equivalent_damping(30.0, 0.01, 0.0), 3000.0);
    }
}
