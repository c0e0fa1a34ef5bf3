//! How a ride moves along its road, in f64 on the host: the rear axle's position in road
//! samples at every step and the factor that turns a sample difference into the wheel input's
//! rate (road_scale·v/Δx). Each chunk receives it as a [`Cursor`]: the leg at the chunk's
//! first step and, where a speed profile changes its acceleration inside the chunk, the leg
//! from that step on (chunks are never longer than a profile's shortest piece, so there is at
//! most one such knot). On a leg the position is quadratic in the step and the rate linear,
//! so the device needs no per-step input from the host.
//!
//! A constant speed is one leg without end, and its positions are computed exactly as `step ·
//! (v·Δt/Δx)`, so a flat profile (which drives as its constant speed) gives the same bits.

use super::layout::{Cursor, Leg};
use crate::dsp::real::Real;
use crate::scenario::profile::SpeedProfile;

/// One piece of constant acceleration, from step `start_step` (fractional where a profile's
/// knot falls between steps).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    start_step: f64,
    /// Rear-axle position at the piece's start (samples).
    start_samples: f64,
    /// Samples per step at the start, v·Δt/Δx, and the growth per step², ½a·Δt²/Δx.
    step_samples: f64,
    step_growth: f64,
    /// road_scale·v/Δx at the start (1/s) and its growth per step, road_scale·a·Δt/Δx.
    slope_scale: f64,
    slope_growth: f64,
    /// The acceleration a (m/s²).
    accel_m_s2: f64,
}

impl Piece {
    /// From `start_step` at `start_samples`, speed `v_m_s` and acceleration `a_m_s2`.
    fn new(
        start_step: f64,
        start_samples: f64,
        v_m_s: f64,
        a_m_s2: f64,
        dt_s: f64,
        dx_m: f64,
        road_scale: f64,
    ) -> Self {
        Piece {
            start_step,
            start_samples,
            step_samples: v_m_s * dt_s / dx_m,
            step_growth: 0.5 * a_m_s2 * dt_s * dt_s / dx_m,
            slope_scale: road_scale * v_m_s / dx_m,
            slope_growth: road_scale * a_m_s2 * dt_s / dx_m,
            accel_m_s2: a_m_s2,
        }
    }

    /// Position `j` steps into the piece, `before` the samples of the periods before it.
    fn position(&self, j: f64, before: f64) -> f64 {
        before + self.start_samples + j * self.step_samples + j * j * self.step_growth
    }
}

/// A ride's motion: its pieces over one period (a constant speed has one piece and no period).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// On the profile's clock (steps from its t = 0).
    pieces: Vec<Piece>,
    /// Steps and samples of one period of a profile (0 for a constant speed).
    period_steps: f64,
    period_samples: f64,
    /// The ride step of the profile's t = 0.
    clock_start: f64,
    /// Position at the ride's step 0 (samples): positions are counted from there.
    origin: f64,
}

impl Motion {
    /// A constant speed `v_m_s`.
    pub(crate) fn constant(v_m_s: f64, dt_s: f64, dx_m: f64, road_scale: f64) -> Self {
        let piece = Piece::new(0.0, 0.0, v_m_s, 0.0, dt_s, dx_m, road_scale);
        Motion { pieces: vec![piece], period_steps: 0.0, period_samples: 0.0, clock_start: 0.0, origin: 0.0 }
    }

    /// Speed profile `p`, its t = 0 at ride step `n_settle` (measurement starts there;
    /// settling drives the end of the previous period).
    pub(crate) fn profile(p: &SpeedProfile, dt_s: f64, dx_m: f64, road_scale: f64, n_settle: u32) -> Self {
        let pieces = p
            .pieces()
            .map(|piece| {
                let (start_step, start_samples) = (piece.start_s / dt_s, p.distance_m(piece.start_s) / dx_m);
                Piece::new(start_step, start_samples, piece.speed_m_s, piece.accel_m_s2, dt_s, dx_m, road_scale)
            })
            .collect();
        let mut m = Motion {
            pieces,
            period_steps: p.period_s() / dt_s,
            period_samples: p.period_m() / dx_m,
            clock_start: n_settle as f64,
            origin: 0.0,
        };
        m.origin = m.raw_position(0);
        m
    }

    /// The piece ride step `n` lies on, the steps since its start, the samples of the whole
    /// periods before it, and the ride step (fractional) where it ends.
    fn locate(&self, n: u32) -> (&Piece, f64, f64, f64) {
        if self.period_steps == 0.0 {
            return (&self.pieces[0], n as f64, 0.0, f64::INFINITY);
        }
        let m = n as f64 - self.clock_start;
        let periods = (m / self.period_steps).floor();
        let within = m - periods * self.period_steps;
        let i = self.pieces.iter().rposition(|p| p.start_step <= within).unwrap_or(0);
        let next = self.pieces.get(i + 1).map_or(self.period_steps, |p| p.start_step);
        let piece = &self.pieces[i];
        let end = periods * self.period_steps + next + self.clock_start;
        (piece, within - piece.start_step, periods * self.period_samples, end)
    }

    /// The rear axle's position at ride step `n` on the profile's own scale (samples).
    fn raw_position(&self, n: u32) -> f64 {
        let (piece, j, before, _) = self.locate(n);
        piece.position(j, before)
    }

    /// The leg from integer ride step `n` on (its step 0 at `n`), and the ride step
    /// (fractional) where its piece ends.
    fn leg<R: Real>(&self, n: u32) -> (Leg<R>, f64) {
        let (piece, j, before, end) = self.locate(n);
        // Where the ride stands at its start, round-off may put it a hair behind it.
        let pos = (piece.position(j, before) - self.origin).max(0.0);
        let whole = pos.floor();
        let leg = Leg {
            rear_index: whole as u32,
            rear_frac: R::from_f64(pos - whole),
            step_samples: R::from_f64(piece.step_samples + 2.0 * piece.step_growth * j),
            step_growth: R::from_f64(piece.step_growth),
            slope_scale: R::from_f64(piece.slope_scale + j * piece.slope_growth),
            slope_growth: R::from_f64(piece.slope_growth),
            accel_m_s2: R::from_f64(piece.accel_m_s2),
        };
        (leg, end)
    }

    /// The fewest and the most samples the axle advances in one step: the speeds at the
    /// pieces' ends (it is linear in between).
    pub(crate) fn step_samples_range(&self) -> (f64, f64) {
        let ends = self.pieces.iter().enumerate().flat_map(|(i, p)| {
            let next = self.pieces.get(i + 1).map_or(self.period_steps, |q| q.start_step);
            let length = if self.period_steps == 0.0 { 0.0 } else { next - p.start_step };
            [p.step_samples, p.step_samples + 2.0 * p.step_growth * length]
        });
        ends.fold((f64::INFINITY, 0.0), |(lo, hi), v| (lo.min(v), hi.max(v)))
    }

    /// The chunk of `steps` steps from ride step `start`: the leg at its start and, where its
    /// piece ends inside the chunk, the next one from the first step after that.
    pub fn cursor<R: Real>(&self, start: u32, steps: u32) -> Cursor<R> {
        let (first, end) = self.leg::<R>(start);
        let knot = end.ceil();
        if knot < start as f64 + steps as f64 {
            let (second, _) = self.leg::<R>(knot as u32);
            Cursor { start: first, knot: second, knot_step: knot as u32 - start, _pad: 0 }
        } else {
            Cursor { start: first, knot: first, knot_step: u32::MAX, _pad: 0 }
        }
    }
}

impl<R: Real> Cursor<R> {
    /// Samples from the start leg's `rear_index` to the rear axle's position after `steps`
    /// steps of the chunk.
    pub(crate) fn reach(&self, steps: u32) -> f64 {
        let (leg, j) =
            if steps >= self.knot_step { (&self.knot, steps - self.knot_step) } else { (&self.start, steps) };
        let j = j as f64;
        (leg.rear_index - self.start.rear_index) as f64
            + leg.rear_frac.to_f64()
            + j * leg.step_samples.to_f64()
            + j * j * leg.step_growth.to_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the device computes at step k of a chunk from its cursor: (position in samples
    /// from the ride's start, rate factor), in f64.
    fn device(c: &Cursor<f64>, k: u32) -> (f64, f64) {
        let (leg, j) = if k >= c.knot_step { (&c.knot, k - c.knot_step) } else { (&c.start, k) };
        let j = j as f64;
        let pos = leg.rear_index as f64 + leg.rear_frac + j * leg.step_samples + j * j * leg.step_growth;
        (pos, leg.slope_scale + j * leg.slope_growth)
    }

    /// Chunk by chunk, every step's position is ∫v dt of the profile (knots between steps
    /// included) and its rate factor road_scale·v(t)/Δx, v linear between the knots; a constant
    /// speed is `step · v·Δt/Δx` to the bit.
    #[test]
    fn cursors_follow_the_profile_step_by_step() {
        let (dt, dx, scale, settle) = (0.001, 0.01, 2.0, 1500);
        let p = SpeedProfile::check(
            SpeedProfile {
                name: "p".into(),
                t_s: vec![0.0, 0.7503, 2.0004, 2.5, 3.9],
                speed_kmh: vec![30.0, 50.0, 50.0, 10.0, 30.0],
            },
            "p",
        )
        .unwrap();
        let m = Motion::profile(&p, dt, dx, scale, settle);
        let speed_m_s = |t: f64| {
            let t = t.rem_euclid(p.period_s());
            let i = p.t_s.iter().rposition(|&k| k <= t).unwrap();
            let f = (t - p.t_s[i]) / (p.t_s[i + 1] - p.t_s[i]);
            (p.speed_kmh[i] + f * (p.speed_kmh[i + 1] - p.speed_kmh[i])) / 3.6
        };
        let chunk = 400;
        let mut knots = 0;
        for start in (0..12_000).step_by(chunk as usize) {
            let c = m.cursor::<f64>(start, chunk);
            knots += (c.knot_step != u32::MAX) as u32;
            for k in 0..chunk {
                let t = (start + k) as f64 * dt - settle as f64 * dt;
                let (pos, rate) = device(&c, k);
                let expected = (p.distance_m(t) - p.distance_m(-(settle as f64) * dt)) / dx;
                assert!((pos - expected).abs() < 1e-9, "step {}: {pos} samples, ∫v dt gives {expected}", start + k);
                let want = scale * speed_m_s(t) / dx;
                assert!((rate - want).abs() < 1e-9 * want.max(1.0), "step {}: rate {rate}, v gives {want}", start + k);
            }
        }
        assert!(knots >= 8, "the chunks met {knots} knots");
        let constant = Motion::constant(25.0, dt, dx, scale);
        for n in [0u32, 1, 999, 123_457] {
            let c = constant.cursor::<f64>(n, chunk);
            assert_eq!(c.start.rear_index as f64 + c.start.rear_frac, n as f64 * (25.0 * dt / dx));
            assert_eq!(c.knot_step, u32::MAX);
        }
    }
}
