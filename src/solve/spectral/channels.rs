//! The spectral path's outputs: the DOFs it responds at, the holding outputs, and the ISO
//! channels it weights.

use rustfft::num_complex::Complex;

use crate::metrics::axes::AxisReading;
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
pub(crate) const N_HOLDING: usize = 2 * N_WHEEL;
pub(crate) const HOLDING_TYRE_FORCE: usize = 0;
pub(crate) const HOLDING_TRAVEL: usize = N_WHEEL;

/// One term of a linear channel: (index into [`OUT_DOFS`], gain on the DOF's acceleration,
/// gain on its displacement).
pub(super) type ChannelTerm = (usize, f64, f64);

/// The linear output channels: every simulated axis (channel [`simulated_index`]; an axis
/// that is not linear in the motion, the paper's x and y, has no terms), then every segment's
/// acceleration. The axes are read as `axes` defines them.
pub(super) fn channels(params: &Params, axes: AxisReading) -> Vec<Vec<ChannelTerm>> {
    let out_of = |dof: usize| OUT_DOFS.iter().position(|&d| d == dof).expect("a DOF the channels read");
    let axis_rows = SIMULATED_AXES.iter().map(|&a| {
        let form = axes.form(params, a);
        if form.iter().any(|t| t.rate_squared != 0.0) {
            return Vec::new();
        }
        form.iter().map(|t| (out_of(t.dof), t.accel, t.displacement)).collect()
    });
    let segments = (0..N_SEG).map(|j| vec![(OUT_SEGMENTS + j, 1.0, 0.0)]);
    axis_rows.chain(segments).collect()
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
/// Number of linear channels.
pub(crate) const N_CHANNELS: usize = CH_FIRST_SEGMENT + N_SEG;

/// The weighted channels (the axes) whose cross-spectra are kept.
pub(super) const N_WEIGHTED: usize = CH_FIRST_SEGMENT;
/// Pairs a < b of the weighted channels.
pub(super) const N_PAIRS: usize = N_WEIGHTED * (N_WEIGHTED - 1) / 2;

pub(super) fn pair_index(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b), a.max(b));
    a * (2 * N_WEIGHTED - a - 1) / 2 + (b - a - 1)
}

/// Track responses of one channel: G_t, t < the layout's track count.
pub(super) type TrackRow = [C64; N_WHEEL];
