//! Static equilibrium: where gravity puts the model on a flat road, and the tyre loads and
//! suspension deflections it leaves. The dynamics are written about this state (it drops out
//! of the linear equations), but a tyre that can only push, and a suspension that meets its
//! stops, are judged against it.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::assembly::{
    body_corners, full_inertia, links, Coord, LinearModel, Point, SeatMount, FIRST_WHEEL, N_WHEEL, PITCH, ROLL,
    SPRUNG_Z,
};
use super::params::{Params, SEAT_LINK};

/// Standard acceleration of gravity (m/s²): a defined constant (3rd CGPM, 1901), not a
/// parameter of the car.
pub(crate) const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The static state of one parameter set, wheels in [`super::WHEELS`] order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticEquilibrium {
    /// Total weight of the car and the driver (N).
    pub(crate) total_weight_n: f64,
    /// Static tyre load of each wheel (N, pushing).
    pub tyre_load_n: [f64; N_WHEEL],
    /// Static compression of each suspension, wheel minus body corner (m).
    pub(crate) suspension_compression_m: [f64; N_WHEEL],
    /// Static compression of each tyre (m).
    pub(crate) tyre_compression_m: [f64; N_WHEEL],
    /// Static compression of the driver's cushion, the pelvis–seat link (m); absent in
    /// datasets written before it was recorded.
    #[serde(default)]
    pub(crate) seat_compression_m: f64,
}

/// [min, max] of each figure of [`StaticEquilibrium`] over a design's points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct StaticRange {
    pub(crate) tyre_load_n: [[f64; 2]; N_WHEEL],
    pub(crate) suspension_compression_m: [[f64; 2]; N_WHEEL],
    pub(crate) tyre_compression_m: [[f64; 2]; N_WHEEL],
    pub(crate) seat_compression_m: [f64; 2],
}

impl StaticRange {
    /// The range over `states`; `None` when there are none.
    pub(crate) fn over<'a>(states: impl IntoIterator<Item = &'a StaticEquilibrium>) -> Option<Self> {
        let widen = |r: &mut [f64; 2], x: f64| *r = [r[0].min(x), r[1].max(x)];
        let mut states = states.into_iter();
        let first = states.next()?;
        let point = |x: f64| [x, x];
        let mut range = StaticRange {
            tyre_load_n: first.tyre_load_n.map(point),
            suspension_compression_m: first.suspension_compression_m.map(point),
            tyre_compression_m: first.tyre_compression_m.map(point),
            seat_compression_m: point(first.seat_compression_m),
        };
        for s in states {
            for w in 0..N_WHEEL {
                widen(&mut range.tyre_load_n[w], s.tyre_load_n[w]);
                widen(&mut range.suspension_compression_m[w], s.suspension_compression_m[w]);
                widen(&mut range.tyre_compression_m[w], s.tyre_compression_m[w]);
            }
            widen(&mut range.seat_compression_m, s.seat_compression_m);
        }
        Some(range)
    }
}

impl StaticEquilibrium {
    /// Gravity on every mass (the driver's segments hang on the seat through their links),
    /// solved on the model's own K with the road at rest under every wheel.
    pub fn of(params: &Params) -> Self {
        let model = LinearModel::full(params);
        let inertia = full_inertia(params);
        let mut load = DVector::from_iterator(
            inertia.len(),
            inertia
                .iter()
                .enumerate()
                .map(|(i, m)| if i == PITCH || i == ROLL { 0.0 } else { -m * STANDARD_GRAVITY_M_S2 }),
        );
        // The sprung mass's centre of mass includes the seat: without the suspension seat's
        // frame the body's own lies opposite the mount, so its weight balances the frame's
        // moment and the tyre loads are those of the rigid seat.
        let total_weight_n = -load.sum();
        if let Some(seat) = params.seat.suspension() {
            let frame_weight = seat.mass * STANDARD_GRAVITY_M_S2;
            load[PITCH] = frame_weight * params.seat.g;
            load[ROLL] = -frame_weight * params.seat.h;
        }
        let z = model.stiffness.clone().lu().solve(&load).expect("K is regular: every body is restrained");
        let k_t = params.vehicle.tyre_stiffness;
        let corners = body_corners(&params.vehicle);
        let wheel = |w: usize| z[FIRST_WHEEL + w];
        StaticEquilibrium {
            total_weight_n,
            tyre_load_n: std::array::from_fn(|w| -k_t * wheel(w)),
            suspension_compression_m: std::array::from_fn(|w| {
                let (lever, track) = corners[w];
                wheel(w) - (z[SPRUNG_Z] + lever * z[PITCH] + track * z[ROLL])
            }),
            tyre_compression_m: std::array::from_fn(|w| -wheel(w)),
            seat_compression_m: seat_compression_m(params, &z),
        }
    }
}

/// Compression of the link the driver sits on, from the static displacements `z`.
fn seat_compression_m(params: &Params, z: &DVector<f64>) -> f64 {
    let link = links(params, SeatMount::SprungMass)
        .into_iter()
        .find(|l| l.name == SEAT_LINK.name)
        .expect("a link of the model");
    let at = |p: &Point| -> f64 { p.iter().map(|&(c, k)| if let Coord::Dof(i) = c { k * z[i] } else { 0.0 }).sum() };
    at(&link.lower) - at(&link.upper)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::SEGMENTS;

    /// The tyre loads carry the weight and balance its moments: each mass's weight acts at
    /// its own place (the body at the centre of mass, each wheel at its corner, the driver at
    /// the seat), independent of the stiffness solve that gave the loads.
    #[test]
    fn tyre_loads_carry_the_weight_and_balance_its_moments() {
        for text in ["", "[seat]\ng = 0.35\nh = -0.4\n[vehicle]\nunsprung_mass_rear = 80.0\n"] {
            let mut table = crate::model::params::default_table();
            let over = crate::model::params::parse_toml(text, "test").unwrap();
            crate::model::params::merge_overrides(&mut table, &over, "", "test").unwrap();
            let p = Params::from_table(table, "test").unwrap();
            let s = StaticEquilibrium::of(&p);
            let g = STANDARD_GRAVITY_M_S2;
            let v = &p.vehicle;
            let driver: f64 = SEGMENTS.iter().map(|seg| p.human.segment_mass(seg)).sum();
            let unsprung: [f64; N_WHEEL] = std::array::from_fn(|w| v.unsprung_mass.of_wheel(w));
            let weight = g * (v.sprung_mass + driver + unsprung.iter().sum::<f64>());
            let corners = body_corners(v);
            let sum: f64 = s.tyre_load_n.iter().sum();
            assert!((sum - weight).abs() <= 1e-12 * weight, "{sum} vs {weight}");
            assert!((s.total_weight_n - weight).abs() <= 1e-12 * weight);
            // Pitch (about the lateral axis through the centre of mass) and roll moments.
            let pitch_tyres: f64 = (0..N_WHEEL).map(|w| s.tyre_load_n[w] * corners[w].0).sum();
            let pitch_weights = g * (driver * p.seat.g + (0..N_WHEEL).map(|w| unsprung[w] * corners[w].0).sum::<f64>());
            let roll_tyres: f64 = (0..N_WHEEL).map(|w| s.tyre_load_n[w] * corners[w].1).sum();
            let roll_weights = g * (-driver * p.seat.h + (0..N_WHEEL).map(|w| unsprung[w] * corners[w].1).sum::<f64>());
            let moment_scale = weight * v.wheelbase();
            assert!((pitch_tyres - pitch_weights).abs() <= 1e-12 * moment_scale, "{pitch_tyres} vs {pitch_weights}");
            assert!((roll_tyres - roll_weights).abs() <= 1e-12 * moment_scale, "{roll_tyres} vs {roll_weights}");
            // Each suspension carries its tyre's load less its wheel's weight.
            for (w, m_u) in unsprung.iter().enumerate() {
                let k_s = v.suspension_stiffness.of_wheel(w);
                let spring = k_s * s.suspension_compression_m[w];
                let expected = s.tyre_load_n[w] - g * m_u;
                assert!((spring - expected).abs() <= 1e-9 * weight, "wheel {w}: {spring} vs {expected}");
            }
        }
    }
}
