//! Where the ISO 2631-1 axes are read on the model, and how: each simulated axis as a linear
//! form in the motion of the model's DOFs, for ISO's definition (the interfaces where the
//! standard places its transducers) or the source paper's Eqs (22)–(28).
//!
//! ISO 2631-1 (§8.2, Figure 1) measures a seated person at the seat pan, the backrest and the
//! floor under the feet, each a point on the body on a rigid seat (a suspension seat's pan and
//! backrest move vertically with its frame; their x, y and rotations stay the body's): a point P at
//! (x, y, z) from the centre of mass (forward, left, up) moves by
//! z + x·α − y·β vertically, −z·α fore-aft and z·β laterally for small pitch α (front up) and
//! roll β (left side down). A seat-mounted accelerometer tilted by α and β also reads gravity's
//! component along its axes, +g·α fore-aft and −g·β laterally (`tilt_gravity`). The seat's
//! rotational axes are α̈ (ry) and β̈ (rx) in rad/s², weighted by We with k in m/rad (§8.2.3).
//! The model has no yaw DOF: seat rz is absent. Every x axis adds the vehicle's longitudinal
//! acceleration (speed profiles).

use std::fmt;

use serde::{Deserialize, Serialize};

use super::comfort::IsoAxis;
use crate::model::assembly::{seat_mount, segment_dof, Coord, PITCH, ROLL, SEAT_FRAME, SPRUNG_Z};
use crate::model::params::Segment;
use crate::model::statics::STANDARD_GRAVITY_M_S2;
use crate::model::Params;

/// Which definition of the axes a run reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisDefinition {
    /// ISO 2631-1: seat pan, backrest and floor as the standard places its transducers.
    #[default]
    Iso,
    /// The source paper's Eqs (22)–(28): seat z the pelvis, back z the thoracic spine, feet z
    /// the sprung mass, x = α̇²·g, y = β̇²·h, rx = β̈·(h + h_s/2), ry = α̈·g (all m/s²).
    Paper,
}

impl AxisDefinition {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Iso => "iso",
            Self::Paper => "paper",
        }
    }

    /// The unit suffix of an axis's columns: rotations are rad/s² by ISO's definition, the
    /// paper's lever-armed rotations m/s².
    pub(crate) fn unit(self, axis: IsoAxis) -> &'static str {
        match (self, axis.point()) {
            (Self::Iso, super::comfort::MeasurementPoint::SeatRotational) => "rad_s2",
            _ => "m_s2",
        }
    }
}

impl fmt::Display for AxisDefinition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The axes a run reads: the definition, and for ISO's whether a tilted accelerometer's
/// gravity component is part of the horizontal axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct AxisReading {
    pub(crate) definition: AxisDefinition,
    pub(crate) tilt_gravity: bool,
}

impl Default for AxisReading {
    fn default() -> Self {
        AxisReading { definition: AxisDefinition::Iso, tilt_gravity: true }
    }
}

/// One DOF's part in an axis: the gains on its acceleration, its displacement and its
/// squared rate (the paper's x and y only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotionTerm {
    pub(crate) dof: usize,
    pub(crate) accel: f64,
    pub(crate) displacement: f64,
    pub(crate) rate_squared: f64,
}

/// Terms per axis at most (a vertical axis reads heave, pitch and roll).
pub(crate) const MAX_AXIS_TERMS: usize = 3;

impl MotionTerm {
    fn accel(dof: usize, gain: f64) -> Self {
        MotionTerm { dof, accel: gain, displacement: 0.0, rate_squared: 0.0 }
    }
}

/// A measurement point on the body from the centre of mass (m): forward, left, up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyPoint {
    pub(crate) x_m: f64,
    pub(crate) y_m: f64,
    pub(crate) z_m: f64,
}

impl AxisReading {
    /// The point an axis is read at by ISO's definition: the seat pan, the backrest or the
    /// floor under the feet (the seat's rotations at the seat pan).
    pub(crate) fn point(params: &Params, axis: IsoAxis) -> BodyPoint {
        use super::comfort::MeasurementPoint as P;
        let s = &params.seat;
        let seat = BodyPoint { x_m: s.g, y_m: s.h, z_m: s.h_s };
        let (dx, dz) = match axis.point() {
            P::Seat | P::SeatRotational => (0.0, 0.0),
            P::Back => (s.backrest_x, s.backrest_z),
            P::Feet => (s.feet_x, s.feet_z),
        };
        BodyPoint { x_m: seat.x_m + dx, z_m: seat.z_m + dz, ..seat }
    }

    /// The linear form of `axis` in the model's motion (at most [`MAX_AXIS_TERMS`] terms;
    /// every x axis also adds the longitudinal acceleration).
    pub(crate) fn form(&self, params: &Params, axis: IsoAxis) -> Vec<MotionTerm> {
        match self.definition {
            AxisDefinition::Iso => self.iso_form(params, axis),
            AxisDefinition::Paper => paper_form(params, axis),
        }
    }

    fn iso_form(&self, params: &Params, axis: IsoAxis) -> Vec<MotionTerm> {
        let p = Self::point(params, axis);
        let gravity = if self.tilt_gravity { STANDARD_GRAVITY_M_S2 } else { 0.0 };
        use IsoAxis as A;
        match axis {
            A::SeatX | A::BackX | A::FeetX => {
                vec![MotionTerm { dof: PITCH, accel: -p.z_m, displacement: gravity, rate_squared: 0.0 }]
            }
            A::SeatY | A::BackY | A::FeetY => {
                vec![MotionTerm { dof: ROLL, accel: p.z_m, displacement: -gravity, rate_squared: 0.0 }]
            }
            // A suspension seat's pan and backrest ride on its frame, which moves vertically on
            // the body: a point x ahead of the pan moves as the frame plus x·α. The feet stay on
            // the floor.
            A::SeatZ | A::BackZ if params.seat.suspension().is_some() => {
                let x_m = p.x_m - params.seat.g;
                vec![MotionTerm::accel(SEAT_FRAME, 1.0), MotionTerm::accel(PITCH, x_m)]
            }
            A::SeatZ | A::BackZ | A::FeetZ => vertical_form(p),
            A::SeatRx => vec![MotionTerm::accel(ROLL, 1.0)],
            A::SeatRy => vec![MotionTerm::accel(PITCH, 1.0)],
            A::SeatRz => unreachable!("no yaw DOF: seat rz is not simulated"),
        }
    }
}

/// The vertical motion of a body point: z_r + x·α − y·β.
fn vertical_form(p: BodyPoint) -> Vec<MotionTerm> {
    vec![MotionTerm::accel(SPRUNG_Z, 1.0), MotionTerm::accel(PITCH, p.x_m), MotionTerm::accel(ROLL, -p.y_m)]
}

/// The floor at the seat mount, vertical (the body under the seat, for either seat kind and
/// either definition of the axes): the denominator of ISO 10326-1's SEAT value.
pub(crate) fn floor_form(params: &Params) -> Vec<MotionTerm> {
    let on_dof = |(coord, gain): (Coord, f64)| match coord {
        Coord::Dof(dof) => MotionTerm::accel(dof, gain),
        other => panic!("the seat mount is a point of the body, not {other:?}"),
    };
    seat_mount(params).into_iter().map(on_dof).collect()
}

fn paper_form(params: &Params, axis: IsoAxis) -> Vec<MotionTerm> {
    let s = &params.seat;
    let rate_squared = |dof: usize, gain: f64| MotionTerm { dof, accel: 0.0, displacement: 0.0, rate_squared: gain };
    use IsoAxis as A;
    vec![match axis {
        A::SeatX | A::BackX | A::FeetX => rate_squared(PITCH, s.g),
        A::SeatY | A::BackY | A::FeetY => rate_squared(ROLL, s.h),
        A::SeatZ => MotionTerm::accel(segment_dof(Segment::PELVIS), 1.0),
        A::BackZ => MotionTerm::accel(segment_dof(Segment::THORACIC_SPINE), 1.0),
        A::FeetZ => MotionTerm::accel(SPRUNG_Z, 1.0),
        A::SeatRx => MotionTerm::accel(ROLL, s.h + 0.5 * s.h_s),
        A::SeatRy => MotionTerm::accel(PITCH, s.g),
        A::SeatRz => unreachable!("no yaw DOF: seat rz is not simulated"),
    }]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_fits_its_slots() {
        let params = Params::default();
        for definition in [AxisDefinition::Iso, AxisDefinition::Paper] {
            let reading = AxisReading { definition, tilt_gravity: true };
            for axis in IsoAxis::ALL.into_iter().filter(|&a| a != IsoAxis::SeatRz) {
                let form = reading.form(&params, axis);
                assert!(!form.is_empty() && form.len() <= MAX_AXIS_TERMS, "{definition}: {form:?}");
            }
        }
    }

    /// A pure pitch about the centre of mass moves the seat pan, h_s above it, backwards by
    /// h_s·α: the form's fore-aft gain is −h_s, its vertical gain on pitch the lever g.
    #[test]
    fn iso_seat_pan_follows_the_rigid_body() {
        let params = Params::default();
        let reading = AxisReading { definition: AxisDefinition::Iso, tilt_gravity: false };
        let x = reading.form(&params, IsoAxis::SeatX);
        assert_eq!((x[0].dof, x[0].accel, x[0].displacement), (PITCH, -params.seat.h_s, 0.0));
        let z = reading.form(&params, IsoAxis::FeetZ);
        let pitch = z.iter().find(|t| t.dof == PITCH).unwrap();
        assert_eq!(pitch.accel, params.seat.g + params.seat.feet_x);
    }
}
