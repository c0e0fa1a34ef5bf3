//! Maps over every scalar field of the shared structs, each written once as an exhaustive
//! struct literal, so a new field is a compile error here until it is mapped. The f64 → f32
//! casts, the packing of N rides into lanes and the reading of one lane back are these maps.

use super::layout::*;
use crate::metrics::dose::DoseSums;

/// Element `i` of each of N arrays, mapped by `f`.
fn each<A: Copy, B, const K: usize, const N: usize>(arrays: [&[A; K]; N], f: &impl Fn([A; N]) -> B) -> [B; K] {
    std::array::from_fn(|i| f(arrays.map(|a| a[i])))
}

/// [`each`] over arrays of filter-state pairs.
fn each_pair<A: Copy, B, const K: usize, const N: usize>(
    arrays: [&[[A; 2]; K]; N],
    f: &impl Fn([A; N]) -> B,
) -> [[B; 2]; K] {
    std::array::from_fn(|i| [0, 1].map(|j| f(arrays.map(|a| a[i][j]))))
}

impl<R: Copy, const D: usize> ModelCoeffs<R, D> {
    /// One set of coefficients from N: each scalar field `f` of the N values, each index field
    /// (K and C columns, axis DOFs, slow channels, term counts) the first's, so the N must
    /// share one sparsity pattern.
    pub(crate) fn zip_map<S, const N: usize>(sets: [&Self; N], f: impl Fn([R; N]) -> S) -> ModelCoeffs<S, D> {
        let f = &f;
        let first = sets[0];
        ModelCoeffs {
            gain: std::array::from_fn(|i| each(sets.map(|m| &m.gain[i]), f)),
            kc: std::array::from_fn(|i| {
                std::array::from_fn(|j| KcEntry {
                    col: first.kc[i][j].col,
                    k: f(sets.map(|m| m.kc[i][j].k)),
                    c: f(sets.map(|m| m.kc[i][j].c)),
                })
            }),
            tyre_k: each(sets.map(|m| &m.tyre_k), f),
            tyre_c: each(sets.map(|m| &m.tyre_c), f),
            axis_terms: std::array::from_fn(|i| AxisTerm {
                dof: first.axis_terms[i].dof,
                accel: f(sets.map(|m| m.axis_terms[i].accel)),
                displacement: f(sets.map(|m| m.axis_terms[i].displacement)),
                rate_squared: f(sets.map(|m| m.axis_terms[i].rate_squared)),
            }),
            sickness_terms: std::array::from_fn(|i| SlowTerm {
                channel: first.sickness_terms[i].channel,
                gain: f(sets.map(|m| m.sickness_terms[i].gain)),
            }),
            axis_term_count: first.axis_term_count,
            pitch_load: f(sets.map(|m| m.pitch_load)),
            static_load: each(sets.map(|m| &m.static_load), f),
            corner_lever: each(sets.map(|m| &m.corner_lever), f),
            corner_track: each(sets.map(|m| &m.corner_track), f),
            jounce_travel: each(sets.map(|m| &m.jounce_travel), f),
            rebound_travel: each(sets.map(|m| &m.rebound_travel), f),
            jounce_stop_rate: each(sets.map(|m| &m.jounce_stop_rate), f),
            jounce_stop_progression: each(sets.map(|m| &m.jounce_stop_progression), f),
            rebound_stop_rate: each(sets.map(|m| &m.rebound_stop_rate), f),
            rebound_stop_progression: each(sets.map(|m| &m.rebound_stop_progression), f),
            damper_asymmetry: each(sets.map(|m| &m.damper_asymmetry), f),
            unilateral_tyre: f(sets.map(|m| m.unilateral_tyre)),
            seat_mount_lever: f(sets.map(|m| m.seat_mount_lever)),
            seat_mount_track: f(sets.map(|m| m.seat_mount_track)),
            seat_stop_travel: f(sets.map(|m| m.seat_stop_travel)),
            seat_stop_rate: f(sets.map(|m| m.seat_stop_rate)),
            seat_stop_progression: f(sets.map(|m| m.seat_stop_progression)),
            seat_friction: f(sets.map(|m| m.seat_friction)),
            seat_friction_slope: f(sets.map(|m| m.seat_friction_slope)),
        }
    }
}

impl<R: Copy, const D: usize> ScenarioState<R, D> {
    /// One state from N: each scalar field `f` of the N values, the step counter the first's
    /// (the N are at one step).
    pub(crate) fn zip_map<S, const N: usize>(states: [&Self; N], f: impl Fn([R; N]) -> S) -> ScenarioState<S, D> {
        let f = &f;
        ScenarioState {
            z: each(states.map(|s| &s.z), f),
            v: each(states.map(|s| &s.v), f),
            axis_filter: each_pair(states.map(|s| &s.axis_filter), f),
            slow_filter: each_pair(states.map(|s| &s.slow_filter), f),
            sickness_filter: each_pair(states.map(|s| &s.sickness_filter), f),
            spine_filter: each_pair(states.map(|s| &s.spine_filter), f),
            running_ms: each(states.map(|s| &s.running_ms), f),
            spine_peak: f(states.map(|s| s.spine_peak)),
            step: states[0].step,
        }
    }
}

impl<R: Copy> ChunkAccum<R> {
    /// One chunk's sums from N: each scalar field `f` of the N values, the step and sample
    /// counters the first's (the N advance together).
    pub(crate) fn zip_map<S, const N: usize>(sums: [&Self; N], f: impl Fn([R; N]) -> S) -> ChunkAccum<S> {
        let f = &f;
        ChunkAccum {
            axis: std::array::from_fn(|i| DoseSums {
                sum_sq: f(sums.map(|a| a.axis[i].sum_sq)),
                sum_q4: f(sums.map(|a| a.axis[i].sum_q4)),
                peak: f(sums.map(|a| a.axis[i].peak)),
                max_running_ms: f(sums.map(|a| a.axis[i].max_running_ms)),
            }),
            segment_sum_sq: each(sums.map(|a| &a.segment_sum_sq), f),
            sickness_sum_sq: each(sums.map(|a| &a.sickness_sum_sq), f),
            sickness_ckpt_sum_sq: each(sums.map(|a| &a.sickness_ckpt_sum_sq), f),
            spine_peaks_6: f(sums.map(|a| a.spine_peaks_6)),
            tyre_load_sum_sq: each(sums.map(|a| &a.tyre_load_sum_sq), f),
            travel_sum_sq: each(sums.map(|a| &a.travel_sum_sq), f),
            travel_peak: each(sums.map(|a| &a.travel_peak), f),
            lift_off_steps: each(sums.map(|a| &a.lift_off_steps), f),
            stop_steps: each(sums.map(|a| &a.stop_steps), f),
            seat_travel_sum_sq: f(sums.map(|a| a.seat_travel_sum_sq)),
            seat_travel_peak: f(sums.map(|a| a.seat_travel_peak)),
            seat_stop_steps: f(sums.map(|a| a.seat_stop_steps)),
            steps: sums[0].steps,
            slow_samples: sums[0].slow_samples,
            ckpt_hit: sums[0].ckpt_hit,
            steps_taken: sums[0].steps_taken,
        }
    }
}

#[cfg(test)]
mod tests {
    use bytemuck::{bytes_of, bytes_of_mut, cast_slice_mut, Pod};

    use super::*;
    use crate::dsp::lanes::Lanes;
    use crate::solve::lanes::{pack_models, LaneModel};

    /// An f32 instance whose every 4-byte word holds its own value (integer fields too: a
    /// float's bits, distinct all the same).
    fn distinct<T: Pod>(offset: f32) -> T {
        let mut x = T::zeroed();
        for (i, w) in cast_slice_mut::<u8, u32>(bytes_of_mut(&mut x)).iter_mut().enumerate() {
            *w = (offset + i as f32 + 1.0).to_bits();
        }
        x
    }

    #[test]
    fn identity_maps_keep_every_word_in_its_place() {
        let m: ModelCoeffs<f32> = distinct(0.0);
        assert_eq!(bytes_of(&ModelCoeffs::zip_map([&m], |[x]| x)), bytes_of(&m));
        let s: ScenarioState<f32> = distinct(0.0);
        assert_eq!(bytes_of(&ScenarioState::zip_map([&s], |[x]| x)), bytes_of(&s));
        let a: ChunkAccum<f32> = distinct(0.0);
        assert_eq!(bytes_of(&ChunkAccum::zip_map([&a], |[x]| x)), bytes_of(&a));
        let m: ModelCoeffs<f32, N_DOF_SEATED> = distinct(0.0);
        assert_eq!(bytes_of(&ModelCoeffs::zip_map([&m], |[x]| x)), bytes_of(&m));
        let s: ScenarioState<f32, N_DOF_SEATED> = distinct(0.0);
        assert_eq!(bytes_of(&ScenarioState::zip_map([&s], |[x]| x)), bytes_of(&s));
    }

    #[test]
    fn casts_round_trip_every_word() {
        let m: ModelCoeffs<f32> = distinct(0.0);
        assert_eq!(bytes_of(&ModelCoeffs::zip_map([&m], |[x]| x as f64).cast::<f32>()), bytes_of(&m));
        let s: ScenarioState<f32> = distinct(0.0);
        assert_eq!(bytes_of(&ScenarioState::zip_map([&s], |[x]| x as f64).cast::<f32>()), bytes_of(&s));
    }

    #[test]
    fn lanes_pack_and_unpack_every_field_of_every_ride() {
        let base: ModelCoeffs<f32> = distinct(0.0);
        // Four rides of one pattern: the same index fields, every scalar its own per ride.
        let rides: [ModelCoeffs<f64>; 4] =
            std::array::from_fn(|l| ModelCoeffs::zip_map([&base], |[x]| x as f64 + 1e5 * l as f64));
        let Some(LaneModel::PerLane(packed)) = pack_models::<f32, 4, N_DOF>(&rides.each_ref()) else {
            panic!("four distinct rides of one pattern pack lane by lane");
        };
        for (l, ride) in rides.iter().enumerate() {
            let lane = ModelCoeffs::zip_map([&*packed], |[x]: [Lanes<f32, 4>; 1]| x.lane(l));
            assert_eq!(bytes_of(&lane), bytes_of(&ride.cast::<f32>()), "lane {l}");
        }
    }
}
