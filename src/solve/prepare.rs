//! Host-side preparation of the shared structs, in f64 (the f32 instances are their `cast`s).

use nalgebra::{DMatrix, DVector};

use super::layout::*;
use crate::dsp::decimate::Decimation;
use crate::dsp::filter::StateVariable;
use crate::error::{Error, Result};
use crate::metrics::axes::{floor_form, AxisReading, MotionTerm};
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::running_ms_alpha;
use crate::metrics::sickness::FORE_AFT_AXIS;
use crate::metrics::spine::transfer_sections;
use crate::metrics::weighting::Weighting;
use crate::model::assembly::{body_corners, n_dof, seat_mount, Coord, FIRST_WHEEL};
use crate::model::seat::SuspensionSeat;
use crate::model::statics::StaticEquilibrium;
use crate::model::{LinearModel, Nonlinearity, Params, TyreContact};

/// The solver coefficients of `params` with the forces `nonlinear`, reading the axes
/// `axes`, for time step `dt_s` (checked by
/// [`check_time_step`](crate::model::modal::check_time_step) when the scenarios are expanded),
/// for a model of `D` DOFs (the parameters' own count: [`n_dof`]).
pub(crate) fn model_coeffs<const D: usize>(
    params: &Params,
    nonlinear: Nonlinearity,
    axes: AxisReading,
    dt_s: f64,
) -> Result<ModelCoeffs<f64, D>> {
    if n_dof(params) != D {
        return Err(Error::failed(format!("a {D}-DOF solver for a model of {} DOFs", n_dof(params))));
    }
    let model = LinearModel::full(params);
    let lhs =
        DMatrix::from_fn(D, D, |i, j| (if i == j { model.mass[i] } else { 0.0 }) + 0.5 * dt_s * model.damping[(i, j)]);
    let gain = lhs.try_inverse().ok_or_else(|| Error::failed("M + C·Δt/2 is singular"))?;
    let padding = KcEntry { col: D as u32, k: 0.0, c: 0.0 };
    let mut kc = [[padding; ROW_NNZ]; D];
    for (i, row) in kc.iter_mut().enumerate() {
        let nonzeros = (0..D)
            .map(|j| KcEntry { col: j as u32, k: model.stiffness[(i, j)], c: model.damping[(i, j)] })
            .filter(|e| e.k != 0.0 || e.c != 0.0);
        for (used, entry) in nonzeros.enumerate() {
            if used == ROW_NNZ {
                return Err(Error::failed(format!("row {i} of K/C has more than {ROW_NNZ} nonzeros")));
            }
            row[used] = entry;
        }
    }
    for w in 0..N_WHEEL {
        for i in (0..D).filter(|&i| i != FIRST_WHEEL + w) {
            let (k, c) = (model.input_stiffness[(i, w)], model.input_damping[(i, w)]);
            if k != 0.0 || c != 0.0 {
                return Err(Error::failed("the road acts on a DOF other than its wheel: unsupported model"));
            }
        }
    }
    let mut forms: Vec<Vec<MotionTerm>> = SIMULATED_AXES.iter().map(|&a| axes.form(params, a)).collect();
    forms.push(floor_form(params));
    let mut axis_terms = [AxisTerm::default(); N_AXIS_CHANNELS * AXIS_TERMS];
    for (slots, form) in axis_terms.chunks_exact_mut(AXIS_TERMS).zip(&forms) {
        for (slot, t) in slots.iter_mut().zip(form) {
            *slot = AxisTerm {
                dof: t.dof as u32,
                accel: t.accel,
                displacement: t.displacement,
                rate_squared: t.rate_squared,
            };
        }
    }
    let mut sickness_terms = [SlowTerm::default(); N_SICK * AXIS_TERMS];
    for (slots, axis) in sickness_terms.chunks_exact_mut(AXIS_TERMS).zip(SICKNESS_AXES) {
        for (slot, (channel, gain)) in slots.iter_mut().zip(sickness_input(&forms, axis)?) {
            *slot = SlowTerm { channel: channel as u32, gain };
        }
    }
    let corners = body_corners(&params.vehicle);
    let v = &params.vehicle;
    let stops = std::array::from_fn::<_, N_WHEEL, _>(|w| v.stops(w));
    let stops_on = if nonlinear.bump_stops { 1.0 } else { 0.0 };
    let seat = params.seat.suspension();
    let seat_value = |f: fn(&SuspensionSeat) -> f64| seat.map_or(0.0, f);
    Ok(ModelCoeffs {
        gain: std::array::from_fn(|i| std::array::from_fn(|j| gain[(i, j)])),
        kc,
        tyre_k: std::array::from_fn(|w| model.input_stiffness[(FIRST_WHEEL + w, w)]),
        tyre_c: std::array::from_fn(|w| model.input_damping[(FIRST_WHEEL + w, w)]),
        axis_terms,
        sickness_terms,
        axis_term_count: std::array::from_fn(|i| forms[i].len() as u32),
        pitch_load: pitch_load(params),
        static_load: StaticEquilibrium::of(params).tyre_load_n,
        corner_lever: corners.map(|c| c.0),
        corner_track: corners.map(|c| c.1),
        jounce_travel: stops.map(|s| s.jounce_travel_m),
        rebound_travel: stops.map(|s| s.rebound_travel_m),
        jounce_stop_rate: stops.map(|s| stops_on * s.jounce.rate),
        jounce_stop_progression: stops.map(|s| s.jounce.progression),
        rebound_stop_rate: stops.map(|s| stops_on * s.rebound.rate),
        rebound_stop_progression: stops.map(|s| s.rebound.progression),
        damper_asymmetry: std::array::from_fn(|w| {
            let (damping, asymmetry) = v.damper(w);
            damping * asymmetry
        }),
        unilateral_tyre: if nonlinear.tyre_contact == TyreContact::Unilateral { 1.0 } else { 0.0 },
        seat_mount_lever: mount_lever(params, PITCH_DOF),
        seat_mount_track: mount_lever(params, ROLL_DOF),
        seat_stop_travel: seat_value(|s| 0.5 * s.stroke),
        seat_stop_rate: stops_on * seat_value(|s| s.stop_rate),
        seat_stop_progression: seat_value(|s| s.stop_progression),
        seat_friction: seat_value(|s| s.friction),
        seat_friction_slope: seat_value(|s| 1.0 / s.friction_velocity),
    })
}

/// The seat mount's gain on the body's DOF `dof` (the mount's one definition, [`seat_mount`]).
fn mount_lever(params: &Params, dof: usize) -> f64 {
    seat_mount(params).iter().filter(|(c, _)| *c == Coord::Dof(dof)).map(|(_, gain)| gain).sum()
}

/// A sickness channel's input as (slow channel, gain) terms: the fore-aft axis is a slow
/// channel of its own; every other is its axis's form, which must read accelerations only
/// (the slow channels carry DOF accelerations).
fn sickness_input(forms: &[Vec<MotionTerm>], axis: IsoAxis) -> Result<Vec<(usize, f64)>> {
    if axis == FORE_AFT_AXIS {
        return Ok(vec![(SLOW_SEAT_X, 1.0)]);
    }
    let form = &forms[simulated_index(axis)];
    form.iter()
        .map(|t| {
            let channel = match t.dof {
                SPRUNG_Z_DOF => SLOW_SPRUNG_Z,
                PITCH_DOF => SLOW_PITCH,
                ROLL_DOF => SLOW_ROLL,
                d if (FIRST_SEGMENT_DOF..FIRST_SEGMENT_DOF + N_SEG).contains(&d) => d - FIRST_SEGMENT_DOF,
                SEAT_FRAME_DOF => SLOW_SEAT_FRAME,
                d => {
                    return Err(Error::failed(format!(
                        "sickness axis {axis} reads DOF {d}, which no slow channel carries"
                    )))
                }
            };
            if t.displacement != 0.0 || t.rate_squared != 0.0 {
                return Err(Error::failed(format!("sickness axis {axis} reads more than accelerations")));
            }
            Ok((channel, t.accel))
        })
        .collect()
}

/// The weighting of each weighted channel: the simulated axes', then the floor's (Wk, as
/// ISO 10326-1 weights the vertical floor and seat for SEAT).
fn channel_weightings() -> [Weighting; N_AXIS_CHANNELS] {
    std::array::from_fn(|i| SIMULATED_AXES.get(i).map_or(Weighting::Wk, |axis| axis.weighting()))
}

/// The filter bank for time step `dt_s`: each weighted channel's comfort weighting at 1/Δt,
/// the anti-alias filter and Wf at the decimated rate.
pub(crate) fn filter_bank(dt_s: f64) -> FilterBank<f64> {
    let fs = 1.0 / dt_s;
    let decimation = Decimation::for_rate(fs);
    let axis_weightings = channel_weightings().map(|w| padded_sections(w, fs));
    FilterBank {
        axis: std::array::from_fn(|n| axis_weightings[n / SECTIONS][n % SECTIONS]),
        anti_alias: decimation.anti_alias,
        sickness: padded_sections(Weighting::Wf, decimation.output_rate_hz),
        spine: transfer_sections().map(|s| s.digital(fs)),
        running_alpha: running_ms_alpha(dt_s),
        dt: dt_s,
        decimation: decimation.factor,
        axis_sections: channel_weightings().map(|w| w.analog_sections().len() as u32),
    }
}

fn padded_sections(weighting: Weighting, fs: f64) -> [StateVariable<f64>; SECTIONS] {
    let mut out = [StateVariable::identity(); SECTIONS];
    for (slot, s) in out.iter_mut().zip(weighting.digital_sections(fs)) {
        *slot = s;
    }
    out
}

/// The pitch moment of a longitudinal acceleration a_x per unit a_x (kg·m): the sprung mass
/// at its centre's height and the seated driver's segments at the seat's (h_s above it),
/// their inertia reacted by the tyres at the road, so the moment about the centre of mass is
/// Σ m·height·a_x (α > 0 lifts the front: braking, a_x < 0, dips it).
pub(crate) fn pitch_load(params: &Params) -> f64 {
    let height = params.vehicle.cg_height;
    let driver: f64 = params.human.mass.values().sum();
    params.vehicle.sprung_mass * height + driver * (height + params.seat.h_s)
}

/// Static equilibrium on the road under the wheels at the start: z = K⁻¹Kq q, and its rate
/// ż = K⁻¹Kq q̇, so the ride starts without a step transient. `static_gain` is
/// [`LinearModel::static_gain`] of the scenario's parameters.
pub(crate) fn initial_state<const D: usize>(
    static_gain: &DMatrix<f64>,
    q: &[f64; N_WHEEL],
    qdot: &[f64; N_WHEEL],
) -> ScenarioState<f64, D> {
    let z = static_gain * DVector::from_row_slice(q);
    let v = static_gain * DVector::from_row_slice(qdot);
    ScenarioState { z: std::array::from_fn(|i| z[i]), v: std::array::from_fn(|i| v[i]), ..ScenarioState::zeroed() }
}
