//! Where the time paths leave the linear model: a tyre that can only push, and bump stops at
//! the ends of the suspension travel. The spectral path is the linear model by construction.

use serde::{Deserialize, Serialize};

use super::params::Params;

/// How a tyre meets the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub(crate) enum TyreContact {
    /// The contact force is the static load plus the dynamic force, never below zero: the
    /// wheel leaves the road and lands again.
    #[default]
    Unilateral,
    /// The linear tyre of the source paper and of the spectral path: it pulls the wheel
    /// down where the road falls away faster than the wheel can follow.
    Linear,
}

impl TyreContact {
    pub(crate) fn name(self) -> &'static str {
        match self {
            TyreContact::Unilateral => "unilateral",
            TyreContact::Linear => "linear",
        }
    }
}

/// The forces beyond the linear model's that a time path includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub(crate) struct Nonlinearity {
    pub(crate) tyre_contact: TyreContact,
    /// Bump stops at the travel limits (`vehicle.*_stop_*`); without them the travel is
    /// unlimited and only counted where it passes a limit.
    pub(crate) bump_stops: bool,
}

impl Nonlinearity {
    /// The linear model: linear tyres, no stops.
    pub(crate) const LINEAR: Nonlinearity = Nonlinearity { tyre_contact: TyreContact::Linear, bump_stops: false };
}

impl Default for Nonlinearity {
    fn default() -> Self {
        Nonlinearity { tyre_contact: TyreContact::Unilateral, bump_stops: true }
    }
}

/// The parameters with each suspension at its stiffest: its spring with the stiffer of its
/// stops at their deep rate in parallel. A time step stable for this model is stable with
/// the stops engaged (the stop law's stiffness never exceeds its deep rate).
pub(crate) fn with_stops_engaged(params: &Params) -> Params {
    let mut out = params.clone();
    let v = &mut out.vehicle;
    let (front, rear) = (params.vehicle.stops(0), params.vehicle.stops(2));
    v.suspension_stiffness.front += front.jounce.rate.max(front.rebound.rate);
    v.suspension_stiffness.rear += rear.jounce.rate.max(rear.rebound.rate);
    out
}

/// The parameters with a suspension seat at its stiffest, an end stop at its deep rate in
/// parallel with its spring; None for a rigid seat.
pub(crate) fn with_seat_stops_engaged(params: &Params) -> Option<Params> {
    let engaged = params.seat.suspension()?.engaged_stiffness();
    let mut out = params.clone();
    out.seat.suspension.stiffness = engaged;
    Some(out)
}
