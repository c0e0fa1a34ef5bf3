//! The spectral path's outputs: the DOFs it responds at, the holding outputs, and the ISO
//! channels it weights.

use rustfft::num_complex::Complex;

use crate::metrics::comfort::IsoAxis;
use crate::model::{Params, N_WHEEL};
use crate::solve::layout::*;

type C64 = Complex<f64>;

/// The model DOFs the channels read: the segments, then sprung-mass bounce, pitch and roll,
/// then the wheels (for the tyre forces and suspension travels only).
pub(super) const OUT_SEGMENTS: usize = 0;
pub(super) const OUT_SPRUNG_Z: usize = N_SEG;
pub(super) const OUT_PITCH: usize = N_SEG + 1;
pub(super) const OUT_ROLL: usize = N_SEG + 2;
pub(super) const OUT_FIRST_WHEEL: usize = N_SEG + 3;
pub(super) const OUT_DOFS: [usize; OUT_FIRST_WHEEL + N_WHEEL] = {
    let mut d = [0; OUT_FIRST_WHEEL + N_WHEEL];
    let mut j = 0;
    while j < N_SEG {
        d[j] = FIRST_SEGMENT_DOF + j;
        j += 1;
    }
    d[OUT_SPRUNG_Z] = SPRUNG_Z_DOF;
    d[OUT_PITCH] = PITCH_DOF;
    d[OUT_ROLL] = ROLL_DOF;
    let mut w = 0;
    while w < N_WHEEL {
        d[OUT_FIRST_WHEEL + w] = FIRST_WHEEL_DOF + w;
        w += 1;
    }
    d
};

/// The road-holding outputs, displacements and forces rather than accelerations: the dynamic
/// force of each tyre (N), then the travel of each suspension (m).
pub const N_HOLDING: usize = 2 * N_WHEEL;
pub const HOLDING_TYRE_FORCE: usize = 0;
pub const HOLDING_TRAVEL: usize = N_WHEEL;

/// Linear output channels: (index into [`OUT_DOFS`], gain) of the DOF accelerations.
pub(super) fn channels(params: &Params) -> [(usize, f64); N_CHANNELS] {
    let mut rows = [(0, 1.0); N_CHANNELS];
    rows[CH_SEAT_Z] = (OUT_SEGMENTS + PELVIS_SEG, 1.0);
    rows[CH_BACK_Z] = (OUT_SEGMENTS + THORACIC_SPINE_SEG, 1.0);
    rows[CH_FEET_Z] = (OUT_SPRUNG_Z, 1.0);
    rows[CH_RX] = (OUT_ROLL, params.seat.h + 0.5 * params.seat.h_s);
    rows[CH_RY] = (OUT_PITCH, params.seat.g);
    for j in 0..N_SEG {
        rows[CH_FIRST_SEGMENT + j] = (OUT_SEGMENTS + j, 1.0);
    }
    rows
}

pub(super) const CH_SEAT_Z: usize = 0;
pub(super) const CH_BACK_Z: usize = 1;
pub(super) const CH_FEET_Z: usize = 2;
pub(super) const CH_RX: usize = 3;
pub(super) const CH_RY: usize = 4;
/// The linear channel of segment j is `CH_FIRST_SEGMENT + j`.
pub const CH_FIRST_SEGMENT: usize = 5;
/// Number of linear channels.
pub const N_CHANNELS: usize = CH_FIRST_SEGMENT + N_SEG;

/// The linear channel of a weighted axis; None for the squared angular-rate axes (x, y).
pub fn linear_channel(axis: IsoAxis) -> Option<usize> {
    match axis {
        IsoAxis::SeatZ => Some(CH_SEAT_Z),
        IsoAxis::BackZ => Some(CH_BACK_Z),
        IsoAxis::FeetZ => Some(CH_FEET_Z),
        IsoAxis::SeatRx => Some(CH_RX),
        IsoAxis::SeatRy => Some(CH_RY),
        _ => None,
    }
}

/// The weighted linear channels (seat z, back z, feet z, rx, ry) whose cross-spectra are kept.
pub(super) const N_WEIGHTED: usize = CH_FIRST_SEGMENT;
/// Pairs a < b of the weighted channels.
pub(super) const N_PAIRS: usize = N_WEIGHTED * (N_WEIGHTED - 1) / 2;

pub(super) fn pair_index(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    a * (2 * N_WEIGHTED - a - 1) / 2 + (b - a - 1)
}

/// Track responses of one channel: G_t, t < the layout's track count.
pub(super) type TrackRow = [C64; N_WHEEL];
