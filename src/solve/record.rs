//! The time history of one ride: the CPU path's stages step by step, chunked as the
//! integrator chunks (the same cursors, so the same arithmetic as `run`), recording the wheel
//! inputs, every DOF's acceleration, the weighted ISO axes, the tyre forces and the
//! suspension travels of the measured part.

use super::cpu::{dynamics_step, iso_axes, road_holding, road_input, weight_axes, Holding, Motion};
use super::layout::{ModelCoeffs, CHANNEL_FLOOR_Z, N_AXIS_CHANNELS, N_WHEEL, SEAT_FRAME_DOF};
use super::plan::Plan;
use crate::scenario::Scenario;

/// One ride's samples at the solver's time step, from the start of measurement.
#[derive(Debug, Clone)]
pub struct RideSeries {
    /// Time step between samples (s).
    pub dt_s: f64,
    /// Road elevation under each wheel [FR, FL, RR, RL] (m), per step.
    pub road_m: Vec<[f64; N_WHEEL]>,
    /// Acceleration of every DOF of the model (m/s², rad/s² for pitch and roll), per step.
    pub acceleration: Vec<Vec<f64>>,
    /// Vertical acceleration of the floor at the seat mount (m/s²), per step.
    pub floor_z_m_s2: Vec<f64>,
    /// A suspension seat's travel from static, frame minus mount (m, extension positive), per
    /// step; empty on a rigid seat.
    pub seat_travel_m: Vec<f64>,
    /// The ISO axes after their comfort weightings, per step (SIMULATED_AXES order).
    pub(crate) weighted: Vec<[f64; N_AXIS_CHANNELS]>,
    /// Each tyre's contact force, static load included (N; 0 where a unilateral tyre has
    /// left the road, negative where a linear one would pull on it), per step.
    pub tyre_force_n: Vec<[f64; N_WHEEL]>,
    /// Each suspension's travel from static, body corner minus wheel (m), per step.
    pub suspension_travel_m: Vec<[f64; N_WHEEL]>,
}

/// Record scenario `s` of `plan` for `seconds` of its measured ride (at most all of it).
pub fn record_ride(plan: &Plan, s: &Scenario, seconds: f64) -> RideSeries {
    let (models, p) = (&plan.models, s.design_point);
    match models.seated.holds(p) {
        true => record_ride_of(plan, models.seated.of(p), s, seconds),
        false => record_ride_of(plan, models.rigid.of(p), s, seconds),
    }
}

/// [`record_ride`] on the ride's `model` of `D` DOFs.
fn record_ride_of<const D: usize>(plan: &Plan, model: &ModelCoeffs<f64, D>, s: &Scenario, seconds: f64) -> RideSeries {
    let road = plan.roads.get(&[plan.road_of[s.id as usize]]).remove(0);
    let (scn, motion, mut state) = plan.ride_setup::<D>(s);
    let filters = &plan.filters;
    let recorded = ((seconds / plan.dt_s).round() as u32).min(scn.n_measure);
    let end = scn.n_settle + recorded;
    let mut series = RideSeries {
        dt_s: plan.dt_s,
        road_m: Vec::with_capacity(recorded as usize),
        acceleration: Vec::with_capacity(recorded as usize),
        floor_z_m_s2: Vec::with_capacity(recorded as usize),
        seat_travel_m: Vec::new(),
        weighted: Vec::with_capacity(recorded as usize),
        tyre_force_n: Vec::with_capacity(recorded as usize),
        suspension_travel_m: Vec::with_capacity(recorded as usize),
    };
    let (mut holding, mut response) = (Holding::new(), Motion::new());
    let mut start = 0;
    while start < end {
        let cursor = motion.cursor::<f64>(start, plan.chunk_steps);
        for k in 0..plan.chunk_steps.min(end - start) {
            let (q, qdot, accel) = road_input(&scn, &cursor, &road.samples, k);
            road_holding(model, &state, &q, &qdot, &mut holding);
            dynamics_step(model, &mut state, &q, &qdot, &holding, accel, filters.dt, &mut response);
            let channels = iso_axes(model, &response, accel);
            let weighted = weight_axes(filters, &mut state, &channels);
            if state.step >= scn.n_settle {
                series.road_m.push(q);
                series.acceleration.push(response.a.to_vec());
                series.floor_z_m_s2.push(channels[CHANNEL_FLOOR_Z]);
                if D > SEAT_FRAME_DOF {
                    series.seat_travel_m.push(holding.seat_travel);
                }
                series.weighted.push(weighted);
                series.tyre_force_n.push(holding.contact_force);
                series.suspension_travel_m.push(holding.travel);
            }
            state.step += 1;
        }
        start += plan.chunk_steps;
    }
    series
}
