//! Host-side preparation of the shared structs, in f64, rounded once to the solver's scalar.

use nalgebra::{DMatrix, DVector};

use super::layout::*;
use crate::dsp::decimate::Decimation;
use crate::dsp::filter::StateVariable;
use crate::dsp::real::Real;
use crate::error::{Error, Result};
use crate::metrics::axes::{AxisReading, MotionTerm};
use crate::metrics::comfort::IsoAxis;
use crate::metrics::dose::running_ms_alpha;
use crate::metrics::sickness::FORE_AFT_AXIS;
use crate::metrics::spine::transfer_sections;
use crate::metrics::weighting::Weighting;
use crate::model::assembly::{body_corners, FIRST_WHEEL};
use crate::model::statics::StaticEquilibrium;
use crate::model::{LinearModel, Nonlinearity, Params, TyreContact};

/// The solver coefficients of `params` with the forces `nonlinear`, reading the axes
/// `axes`, for time step `dt_s` (checked by
/// [`check_time_step`](crate::model::modal::check_time_step) when the scenarios are expanded).
pub fn model_coeffs<R: Real>(
    params: &Params,
    nonlinear: Nonlinearity,
    axes: AxisReading,
    dt_s: f64,
) -> Result<ModelCoeffs<R>> {
    let model = LinearModel::full(params);
    let lhs = DMatrix::from_fn(N_DOF, N_DOF, |i, j| {
        (if i == j { model.mass[i] } else { 0.0 }) + 0.5 * dt_s * model.damping[(i, j)]
    });
    let gain = lhs.try_inverse().ok_or_else(|| Error::failed("M + C·Δt/2 is singular"))?;
    let mut coeffs: ModelCoeffs<R> = bytemuck::Zeroable::zeroed();
    for i in 0..N_DOF {
        let mut used = 0;
        for j in 0..N_DOF {
            coeffs.gain[i * N_DOF + j] = R::from_f64(gain[(i, j)]);
            let (k, c) = (model.stiffness[(i, j)], model.damping[(i, j)]);
            if k != 0.0 || c != 0.0 {
                if used == ROW_NNZ {
                    return Err(Error::failed(format!("row {i} of K/C has more than {ROW_NNZ} nonzeros")));
                }
                coeffs.kc[i * ROW_NNZ + used] = KcEntry { col: j as u32, k: R::from_f64(k), c: R::from_f64(c) };
                used += 1;
            }
        }
        for e in &mut coeffs.kc[i * ROW_NNZ + used..(i + 1) * ROW_NNZ] {
            e.col = N_DOF as u32;
        }
    }
    for w in 0..N_WHEEL {
        for i in 0..N_DOF {
            let expected = i == FIRST_WHEEL + w;
            let (k, c) = (model.input_stiffness[(i, w)], model.input_damping[(i, w)]);
            if !expected && (k != 0.0 || c != 0.0) {
                return Err(Error::failed("the road acts on a DOF other than its wheel: unsupported model"));
            }
        }
        coeffs.tyre_k[w] = R::from_f64(model.input_stiffness[(FIRST_WHEEL + w, w)]);
        coeffs.tyre_c[w] = R::from_f64(model.input_damping[(FIRST_WHEEL + w, w)]);
    }
    let forms: Vec<Vec<MotionTerm>> = SIMULATED_AXES.iter().map(|&a| axes.form(params, a)).collect();
    coeffs.axis_term_count = std::array::from_fn(|i| forms[i].len() as u32);
    for (slots, form) in coeffs.axis_terms.chunks_exact_mut(AXIS_TERMS).zip(&forms) {
        for (slot, t) in slots.iter_mut().zip(form) {
            *slot = AxisTerm {
                dof: t.dof as u32,
                accel: R::from_f64(t.accel),
                displacement: R::from_f64(t.displacement),
                rate_squared: R::from_f64(t.rate_squared),
            };
        }
    }
    for (slots, axis) in coeffs.sickness_terms.chunks_exact_mut(AXIS_TERMS).zip(SICKNESS_AXES) {
        for (slot, (channel, gain)) in slots.iter_mut().zip(sickness_input(&forms, axis)?) {
            *slot = SlowTerm { channel: channel as u32, gain: R::from_f64(gain) };
        }
    }
    coeffs.pitch_load = R::from_f64(pitch_load(params));
    coeffs.static_load = StaticEquilibrium::of(params).tyre_load_n.map(R::from_f64);
    let corners = body_corners(&params.vehicle);
    coeffs.corner_lever = corners.map(|c| R::from_f64(c.0));
    coeffs.corner_track = corners.map(|c| R::from_f64(c.1));
    let v = &params.vehicle;
    let stops_on = if nonlinear.bump_stops { 1.0 } else { 0.0 };
    for w in 0..N_WHEEL {
        let stops = v.stops(w);
        coeffs.jounce_travel[w] = R::from_f64(stops.jounce_travel_m);
        coeffs.rebound_travel[w] = R::from_f64(stops.rebound_travel_m);
        coeffs.jounce_stop_rate[w] = R::from_f64(stops_on * stops.jounce.rate);
        coeffs.jounce_stop_progression[w] = R::from_f64(stops.jounce.progression);
        coeffs.rebound_stop_rate[w] = R::from_f64(stops_on * stops.rebound.rate);
        coeffs.rebound_stop_progression[w] = R::from_f64(stops.rebound.progression);
        let (damping, asymmetry) = v.damper(w);
        coeffs.damper_asymmetry[w] = R::from_f64(damping * asymmetry);
    }
    coeffs.unilateral_tyre = R::from_f64(if nonlinear.tyre_contact == TyreContact::Unilateral { 1.0 } else { 0.0 });
    Ok(coeffs)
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

/// The filter bank for time step `dt_s`: each simulated axis's comfort weighting at 1/Δt,
/// the anti-alias filter and Wf at the decimated rate.
pub fn filter_bank<R: Real>(dt_s: f64) -> FilterBank<R> {
    let fs = 1.0 / dt_s;
    let mut bank: FilterBank<R> = bytemuck::Zeroable::zeroed();
    for (i, axis) in SIMULATED_AXES.iter().enumerate() {
        let sections = padded_sections(axis.weighting(), fs);
        bank.axis[i * SECTIONS..(i + 1) * SECTIONS].copy_from_slice(&sections);
        bank.axis_sections[i] = axis.weighting().analog_sections().len() as u32;
    }
    let decimation = Decimation::for_rate(fs);
    bank.anti_alias = decimation.anti_alias.map(|s| s.cast());
    bank.sickness = padded_sections(Weighting::Wf, decimation.output_rate_hz);
    bank.spine = transfer_sections().map(|s| s.digital(fs).cast());
    bank.running_alpha = R::from_f64(running_ms_alpha(dt_s));
    bank.dt = R::from_f64(dt_s);
    bank.decimation = decimation.factor;
    bank
}

fn padded_sections<R: Real>(weighting: Weighting, fs: f64) -> [StateVariable<R>; SECTIONS] {
    let mut out = [StateVariable::identity(); SECTIONS];
    for (slot, s) in out.iter_mut().zip(weighting.digital_sections(fs)) {
        *slot = s.cast();
    }
    out
}

/// The pitch moment of a longitudinal acceleration a_x per unit a_x (kg·m): the sprung mass
/// at its centre's height and the seated driver's segments at the seat's (h_s above it),
/// their inertia reacted by the tyres at the road, so the moment about the centre of mass is
/// Σ m·height·a_x (α > 0 lifts the front: braking, a_x < 0, dips it).
pub fn pitch_load(params: &Params) -> f64 {
    let height = params.vehicle.cg_height;
    let driver: f64 = params.human.mass.values().sum();
    params.vehicle.sprung_mass * height + driver * (height + params.seat.h_s)
}

/// Static equilibrium on the road under the wheels at the start: z = K⁻¹Kq q, and its rate
/// ż = K⁻¹Kq q̇, so the ride starts without a step transient. `static_gain` is
/// [`LinearModel::static_gain`] of the scenario's parameters.
pub fn initial_state<R: Real>(
    static_gain: &DMatrix<f64>,
    q: &[f64; N_WHEEL],
    qdot: &[f64; N_WHEEL],
) -> ScenarioState<R> {
    let z = static_gain * DVector::from_row_slice(q);
    let v = static_gain * DVector::from_row_slice(qdot);
    let mut st = ScenarioState::<R>::zeroed();
    for i in 0..N_DOF {
        st.z[i] = R::from_f64(z[i]);
        st.v[i] = R::from_f64(v[i]);
    }
    st
}
