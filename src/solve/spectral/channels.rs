//! The spectral path's outputs: the DOFs it responds at, the holding outputs, and the ISO
//! channels it weights.

use rustfft::num_complex::Complex;

use crate::metrics::axes::{floor_form, AxisReading, MotionTerm};
use crate::model::assembly::SEAT_FRAME;
use crate::model::{Params, N_WHEEL};
use crate::solve::layout::*;

type C64 = Complex<f64>;

/// The model DOFs the channels read: the segments, then sprung-mass bounce, pitch and roll,
/// then a suspension seat's frame where there is one, then the wheels (for the tyre forces and
/// suspension travels only).
pub(super) const OUT_SEGMENTS: usize = 0;
pub(super) const OUT_SPRUNG_Z: usize = N_SEG;
pub(super) const OUT_PITCH: usize = N_SEG + 1;
pub(super) const OUT_ROLL: usize = N_SEG + 2;
/// The seat frame's row, when the model has one (the wheels' then follow it).
pub(super) const OUT_SEAT_FRAME: usize = N_SEG + 3;

/// The model DOFs of the output rows, in row order, and the first wheel's row.
pub(super) fn out_dofs(params: &Params) -> (Vec<usize>, usize) {
    let mut d: Vec<usize> = (0..N_SEG).map(|j| FIRST_SEGMENT_DOF + j).collect();
    d.extend([SPRUNG_Z_DOF, PITCH_DOF, ROLL_DOF]);
    if params.seat.suspension().is_some() {
        d.push(SEAT_FRAME);
    }
    let first_wheel = d.len();
    d.extend((0..N_WHEEL).map(|w| FIRST_WHEEL_DOF + w));
    (d, first_wheel)
}

/// The road-holding outputs, displacements and forces rather than accelerations: the dynamic
/// force of each tyre (N), then the travel of each suspension (m).
pub(crate) const N_HOLDING: usize = 2 * N_WHEEL;
pub(crate) const HOLDING_TYRE_FORCE: usize = 0;
pub(crate) const HOLDING_TRAVEL: usize = N_WHEEL;

/// One term of a linear channel: (index into the output rows of [`out_dofs`], gain on the
/// DOF's acceleration, gain on its displacement).
pub(super) type ChannelTerm = (usize, f64, f64);

/// The linear output channels: every simulated axis (channel [`simulated_index`]; an axis
/// that is not linear in the motion, the paper's x and y, has no terms), then every segment's
/// acceleration, then the floor at the seat mount. The axes are read as `axes` defines them;
/// `out_dofs` are the output rows' DOFs.
pub(super) fn channels(params: &Params, axes: AxisReading, out_dofs: &[usize]) -> Vec<Vec<ChannelTerm>> {
    let out_of = |dof: usize| out_dofs.iter().position(|&d| d == dof).expect("a DOF the channels read");
    let linear = |form: Vec<MotionTerm>| -> Vec<ChannelTerm> {
        if form.iter().any(|t| t.rate_squared != 0.0) {
            return Vec::new();
        }
        form.iter().map(|t| (out_of(t.dof), t.accel, t.displacement)).collect()
    };
    let axis_rows = SIMULATED_AXES.iter().map(|&a| linear(axes.form(params, a)));
    let segments = (0..N_SEG).map(|j| vec![(OUT_SEGMENTS + j, 1.0, 0.0)]);
    axis_rows.chain(segments).chain([linear(floor_form(params))]).collect()
}

/// A channel's displacement-response row at ω from the DOFs' rows: Σ (accel − displacement/ω²)·G,
/// so that ω⁴·|row|² is the channel's acceleration PSD.
pub(super) fn channel_row(terms: &[ChannelTerm], dofs: &[TrackRow], omega: f64) -> TrackRow {
    let mut row = [C64::new(0.0, 0.0); N_WHEEL];
    for &(dof, accel, displacement) in terms {
        let gain = accel - displacement / (omega * omega);
        row.iter_mut().zip(&dofs[dof]).for_each(|(r, g)| *r += g * gain);
    }
    row
}

/// The linear channel of segment j is `CH_FIRST_SEGMENT + j`.
pub(crate) const CH_FIRST_SEGMENT: usize = N_AXIS;
/// The linear channel of the floor's vertical acceleration at the seat mount.
pub(crate) const CH_FLOOR_Z: usize = CH_FIRST_SEGMENT + N_SEG;
/// Number of linear channels.
pub(crate) const N_CHANNELS: usize = CH_FLOOR_Z + 1;

/// The weighted channels (the axes) whose cross-spectra are kept.
pub(super) const N_WEIGHTED: usize = CH_FIRST_SEGMENT;
/// Pairs a < b of the weighted channels.
pub(super) const N_PAIRS: usize = N_WEIGHTED * (N_WEIGHTED - 1) / 2;

pub(super) fn pair_index(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    a * (2 * N_WEIGHTED - a - 1) / 2 + (b - a - 1)
}

/// A suspension seat's travel row, the frame's minus the floor's at the mount (`floor`: the
/// floor channel's terms, on accelerations only), from the output rows from `first` on (the
/// floor's and the frame's rows among them).
pub(super) fn seat_travel_row(floor: &[ChannelTerm], rows: &[TrackRow], first: usize) -> TrackRow {
    let mut mount = [C64::new(0.0, 0.0); N_WHEEL];
    for &(dof, accel, _) in floor {
        mount.iter_mut().zip(&rows[dof - first]).for_each(|(m, g)| *m += g * accel);
    }
    std::array::from_fn(|t| rows[OUT_SEAT_FRAME - first][t] - mount[t])
}

/// Track responses of one channel: G_t, t < the layout's track count.
pub(super) type TrackRow = [C64; N_WHEEL];
