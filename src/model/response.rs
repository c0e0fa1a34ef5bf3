//! Steady-state harmonic response of a [`LinearModel`]: (K − ω²M + iωC) X = (Kq + iωCq) Q.

use nalgebra::{Complex, DMatrix};

use super::assembly::LinearModel;
use super::params::Params;

pub(crate) type C64 = Complex<f64>;

impl LinearModel {
    /// Dynamic stiffness K − ω²M + iωC at `freq_hz`.
    pub(crate) fn dynamic_stiffness(&self, freq_hz: f64) -> DMatrix<C64> {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let n = self.n_dof();
        DMatrix::from_fn(n, n, |i, j| {
            let mass = if i == j { self.mass[i] } else { 0.0 };
            C64::new(self.stiffness[(i, j)] - w * w * mass, w * self.damping[(i, j)])
        })
    }

    /// Input force per unit harmonic input, Kq + iωCq (n × inputs).
    pub(crate) fn input_force(&self, freq_hz: f64) -> DMatrix<C64> {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        DMatrix::from_fn(self.n_dof(), self.input_names.len(), |i, j| {
            C64::new(self.input_stiffness[(i, j)], w * self.input_damping[(i, j)])
        })
    }

    /// Displacement response per unit input displacement, H_z(f) (n × inputs).
    /// Multiply by −ω² for accelerations.
    pub(crate) fn displacement_response(&self, freq_hz: f64) -> DMatrix<C64> {
        self.dynamic_stiffness(freq_hz)
            .lu()
            .solve(&self.input_force(freq_hz))
            .expect("the damped dynamic stiffness is regular at real frequencies")
    }
}

/// The seated driver on a rigid seat driven vertically: the whole-body responses that
/// laboratory tests measure (seat-to-head transmissibility, apparent mass).
pub(crate) struct RigidSeat {
    model: LinearModel,
    head: usize,
    pelvis: usize,
    /// The pelvis–seat link, through which the seat pushes the body.
    seat_stiffness: f64,
    seat_damping: f64,
}

impl RigidSeat {
    pub(crate) fn new(params: &Params) -> Self {
        let model = LinearModel::driver_on_rigid_seat(params);
        RigidSeat {
            head: model.dof("head").expect("the driver model has a head"),
            pelvis: model.dof("pelvis").expect("the driver model has a pelvis"),
            seat_stiffness: params.human.link_stiffness("pelvis_seat"),
            seat_damping: params.human.link_damping("pelvis_seat"),
            model,
        }
    }

    /// |head acceleration / seat acceleration| at `freq_hz`: both scale by −ω², so it is the
    /// head's displacement per unit seat displacement.
    pub(crate) fn seat_to_head_transmissibility(&self, freq_hz: f64) -> f64 {
        self.model.displacement_response(freq_hz)[(self.head, 0)].norm()
    }

    /// |seat force / seat acceleration| (kg) at `freq_hz`: the pelvis–seat link's force per
    /// unit seat displacement over ω².
    pub(crate) fn apparent_mass_kg(&self, freq_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let x = self.model.displacement_response(freq_hz);
        let force = C64::new(self.seat_stiffness, w * self.seat_damping) * (C64::new(1.0, 0.0) - x[(self.pelvis, 0)]);
        force.norm() / (w * w)
    }
}

/// The seat's transmissibility |seat / floor| at `freq_hz`, the seat on a platform with the
/// driver on it: a suspension seat's frame per unit floor displacement (accelerations scale
/// alike), 1 for a rigid seat. In the car it is the seat pan over the floor at the mount, since
/// the frame and the driver hang from the mount alone.
pub(crate) fn seat_transmissibility(params: &Params, freqs_hz: &[f64]) -> Vec<f64> {
    let model = LinearModel::seat_on_platform(params);
    match model.dof(super::assembly::SEAT_FRAME_NAME) {
        Some(frame) => freqs_hz.iter().map(|&f| model.displacement_response(f)[(frame, 0)].norm()).collect(),
        None => vec![1.0; freqs_hz.len()],
    }
}

/// The frequencies (Hz) the seat's resonance is looked for between, and the scan's points
/// (log-spaced) that bracket its peak before Brent's method refines it: a seat with a driver
/// on it resonates within them.
const RESONANCE_SCAN_HZ: (f64, f64, usize) = (0.1, 100.0, 600);

/// A suspension seat's resonance on a platform with the driver on it: where its
/// transmissibility |seat / floor| peaks, and the peak.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub(crate) struct SeatResonance {
    pub(crate) frequency_hz: f64,
    pub(crate) transmissibility: f64,
}

/// The seat's resonance ([`SeatResonance`]); `None` for a rigid seat (whose transmissibility
/// is 1 at every frequency).
pub(crate) fn seat_resonance(params: &Params) -> Option<SeatResonance> {
    let model = LinearModel::seat_on_platform(params);
    let frame = model.dof(super::assembly::SEAT_FRAME_NAME)?;
    let transmissibility = |f: f64| model.displacement_response(f)[(frame, 0)].norm();
    let (low, high, points) = RESONANCE_SCAN_HZ;
    let at = |i: usize| low * (high / low).powf(i as f64 / (points - 1) as f64);
    let scan: Vec<f64> = (0..points).map(|i| transmissibility(at(i))).collect();
    let peak = (0..points).max_by(|&a, &b| scan[a].total_cmp(&scan[b]))?;
    let (left, right) = (at(peak.saturating_sub(1)), at((peak + 1).min(points - 1)));
    struct Negative<F>(F);
    impl<F: Fn(f64) -> f64> argmin::core::CostFunction for Negative<F> {
        type Param = f64;
        type Output = f64;
        fn cost(&self, f: &f64) -> Result<f64, argmin::core::Error> {
            Ok(-(self.0)(*f))
        }
    }
    let solver = argmin::solver::brent::BrentOpt::new(left, right).set_tolerance(f64::EPSILON.sqrt(), 1e-9);
    let result = argmin::core::Executor::new(Negative(&transmissibility), solver)
        .configure(|state| state.max_iters(200))
        .run()
        .ok()?;
    let frequency_hz = *argmin::core::State::get_best_param(result.state())?;
    Some(SeatResonance { frequency_hz, transmissibility: transmissibility(frequency_hz) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seat-to-head transmissibility and apparent mass of the driver on a rigid seat. Two
    /// kinds of check: the literature bands the parameter set was fitted to, which are
    /// independent of this code (peak seat-to-head transmissibility 1.3–1.7 between 4 and 5 Hz,
    /// Paddan & Griffin 1998, J. Sound Vib. 215(4); normalised apparent-mass peak 1.4–1.8 ×
    /// the static mass between 4 and 6 Hz, Fairley & Griffin 1989, J. Biomech. 22(2)); and
    /// regression values this code produced when the set was fitted (1.54 at 4.39 Hz; 90.0 kg
    /// at 4.68 Hz), which only catch drift.
    #[test]
    fn driver_on_rigid_seat_lies_in_the_literature_bands_and_keeps_its_regression_values() {
        let params = Params::default();
        let seat = RigidSeat::new(&params);
        let (mut stht_peak, mut stht_f, mut am_peak, mut am_f) = (0.0, 0.0, 0.0, 0.0);
        for step in 1..=4000 {
            let f = step as f64 * 0.005;
            let stht = seat.seat_to_head_transmissibility(f);
            let apparent_mass = seat.apparent_mass_kg(f);
            if stht > stht_peak {
                (stht_peak, stht_f) = (stht, f);
            }
            if apparent_mass > am_peak {
                (am_peak, am_f) = (apparent_mass, f);
            }
        }
        let static_mass = params.human.total_mass();
        eprintln!(
            "rigid seat: STHT peak {stht_peak:.4} at {stht_f:.3} Hz; apparent mass peak {am_peak:.2} kg \
             ({:.3} × static) at {am_f:.3} Hz",
            am_peak / static_mass
        );
        // Literature bands.
        assert!((1.3..=1.7).contains(&stht_peak), "STHT peak {stht_peak} outside 1.3–1.7");
        assert!((4.0..=5.0).contains(&stht_f), "STHT peak at {stht_f} Hz, outside 4–5 Hz");
        assert!(
            (1.4..=1.8).contains(&(am_peak / static_mass)),
            "apparent-mass peak {} × static",
            am_peak / static_mass
        );
        assert!((4.0..=6.0).contains(&am_f), "apparent-mass peak at {am_f} Hz, outside 4–6 Hz");
        // Regression values (produced by this code, not independent truth).
        assert!((stht_peak - 1.54).abs() < 0.01, "STHT peak {stht_peak}");
        assert!((stht_f - 4.39).abs() < 0.02, "STHT peak frequency {stht_f}");
        assert!((am_peak - 90.0).abs() < 0.1, "apparent mass peak {am_peak}");
        assert!((am_f - 4.68).abs() < 0.02, "apparent mass peak frequency {am_f}");
    }

    /// A suspension seat under a rigid driver is one mass M = m_frame + m_driver on the seat's
    /// spring k and damper c: |T| = |k + iωc| / |k − ω²M + iωc|.
    #[test]
    fn seat_transmissibility_is_the_one_mass_formula_under_a_rigid_driver() {
        let mut p = Params::default();
        p.seat.kind = crate::model::seat::SeatKind::Suspension;
        p.human.stiffness.values_mut().for_each(|k| *k = 1e12);
        let freqs = [0.5, 1.0, 1.5, 2.0, 4.0, 10.0];
        let got = seat_transmissibility(&p, &freqs);
        let s = &p.seat.suspension;
        let mass = s.mass + p.human.total_mass();
        for (f, t) in freqs.iter().zip(got) {
            let w = 2.0 * std::f64::consts::PI * f;
            let expected = C64::new(s.stiffness, w * s.damping).norm()
                / C64::new(s.stiffness - w * w * mass, w * s.damping).norm();
            assert!((t / expected - 1.0).abs() < 1e-5, "{f} Hz: {t} vs {expected}");
        }
        assert_eq!(seat_transmissibility(&Params::default(), &freqs), vec![1.0; freqs.len()]);
    }

    /// Under a rigid driver the seat is one mass on a spring and damper, whose transmissibility
    /// peaks at r² = (√(1 + 8ζ²) − 1)/(4ζ²), r = ω/ω_n, ζ = c/(2√(kM)).
    #[test]
    fn seat_resonance_is_the_one_mass_peak_under_a_rigid_driver() {
        let mut p = Params::default();
        assert_eq!(seat_resonance(&p), None, "a rigid seat has none");
        p.seat.kind = crate::model::seat::SeatKind::Suspension;
        p.human.stiffness.values_mut().for_each(|k| *k = 1e12);
        let s = &p.seat.suspension;
        let mass = s.mass + p.human.total_mass();
        let zeta = s.damping / (2.0 * (s.stiffness * mass).sqrt());
        let ratio = (((1.0 + 8.0 * zeta * zeta).sqrt() - 1.0) / (4.0 * zeta * zeta)).sqrt();
        let natural_hz = (s.stiffness / mass).sqrt() / (2.0 * std::f64::consts::PI);
        let expected_hz = ratio * natural_hz;
        let w = 2.0 * std::f64::consts::PI * expected_hz;
        let expected =
            C64::new(s.stiffness, w * s.damping).norm() / C64::new(s.stiffness - w * w * mass, w * s.damping).norm();
        let got = seat_resonance(&p).expect("a suspension seat resonates");
        assert!((got.frequency_hz / expected_hz - 1.0).abs() < 1e-6, "{got:?} against {expected_hz} Hz");
        assert!((got.transmissibility / expected - 1.0).abs() < 1e-5, "{got:?} against {expected}");
    }
}
