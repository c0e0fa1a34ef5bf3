//! Modal analysis: undamped modes from K φ = ω² M φ, damped poles from the state-space
//! matrix, each pole pair assigned to the undamped mode its shape resembles most (MAC).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use super::assembly::LinearModel;
use super::response::C64;
use crate::error::{Error, Result};

/// One mode of the model.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Undamped natural frequency (Hz).
    pub undamped_hz: f64,
    /// Damped natural frequency (Hz); 0 for an overdamped mode.
    pub damped_hz: f64,
    /// Damping ratio ζ of the mode's pole pair (≥ 1 when overdamped).
    pub damping_ratio: f64,
    /// The DOF that carries most of the mode's kinetic energy.
    pub dominant_dof: String,
}

/// The model's modes, ascending by undamped frequency.
#[derive(Debug, Clone, Serialize)]
pub struct ModalAnalysis {
    pub undamped_hz: Vec<f64>,
    pub modes: Vec<Mode>,
}

/// Undamped natural frequencies (Hz, ascending) and mass-normalised mode shapes (columns).
pub fn undamped_modes(model: &LinearModel) -> (Vec<f64>, DMatrix<f64>) {
    let n = model.n_dof();
    let inv_sqrt_m = DVector::from_iterator(n, model.mass.iter().map(|m| 1.0 / m.sqrt()));
    let scaled = DMatrix::from_fn(n, n, |i, j| inv_sqrt_m[i] * model.stiffness[(i, j)] * inv_sqrt_m[j]);
    let eig = SymmetricEigen::new(scaled);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let freqs = order.iter().map(|&i| eig.eigenvalues[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect();
    let shapes = DMatrix::from_fn(n, n, |row, col| inv_sqrt_m[row] * eig.eigenvectors[(row, order[col])]);
    (freqs, shapes)
}

/// Highest undamped natural circular frequency ω_max (rad/s): central differences need
/// ω_max·Δt < 2.
pub fn max_circular_frequency(model: &LinearModel) -> f64 {
    let (freqs, _) = undamped_modes(model);
    2.0 * std::f64::consts::PI * freqs.last().copied().unwrap_or(0.0)
}

/// Refuse a time step the central-difference method cannot integrate: ω_max·Δt ≥ 2.
pub fn check_time_step(model: &LinearModel, dt_s: f64) -> Result<()> {
    let (freqs, shapes) = undamped_modes(model);
    let w_max = 2.0 * std::f64::consts::PI * freqs.last().copied().unwrap_or(0.0);
    if !(dt_s.is_finite() && dt_s > 0.0) || w_max * dt_s >= 2.0 {
        return Err(Error::input(format!(
            "dt_s = {dt_s}: unstable for central differences; the highest natural frequency is {:.2} Hz \
             (ω_max = {w_max:.1} rad/s, mostly {}), so dt_s must be below {:.6} s",
            w_max / (2.0 * std::f64::consts::PI),
            model.dof_names[dominant_dof(model, &shapes, model.n_dof() - 1)],
            2.0 / w_max
        )));
    }
    Ok(())
}

/// The DOF that carries most of the kinetic energy of mode `m` (a column of `shapes`).
fn dominant_dof(model: &LinearModel, shapes: &DMatrix<f64>, m: usize) -> usize {
    let energy = |i: usize| model.mass[i] * shapes[(i, m)].powi(2);
    (0..model.n_dof()).max_by(|&a, &b| energy(a).total_cmp(&energy(b))).unwrap_or(0)
}

/// Full modal analysis of `model`.
pub fn analyze(model: &LinearModel) -> ModalAnalysis {
    let n = model.n_dof();
    let (undamped_hz, shapes) = undamped_modes(model);
    let poles = state_space_poles(model);
    // Displacement shape of each pole: the null vector of λ²M + λC + K.
    let pole_shapes: Vec<DVector<C64>> = poles.iter().map(|&l| quadratic_null_vector(model, l)).collect();
    let mac = |mode: usize, pole: usize| -> f64 {
        let phi = shapes.column(mode);
        let psi = &pole_shapes[pole];
        let mut cross = C64::new(0.0, 0.0);
        let (mut phi_norm, mut psi_norm) = (0.0, 0.0);
        for i in 0..n {
            cross += psi[i] * phi[i] * model.mass[i];
            phi_norm += phi[i] * phi[i] * model.mass[i];
            psi_norm += psi[i].norm_sqr() * model.mass[i];
        }
        cross.norm_sqr() / (phi_norm * psi_norm)
    };
    // Greedy assignment, best match first: each mode takes two poles (a conjugate pair,
    // or two real poles when overdamped).
    let mut candidates: Vec<(f64, usize, usize)> =
        (0..n).flat_map(|m| (0..poles.len()).map(move |p| (m, p))).map(|(m, p)| (mac(m, p), m, p)).collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut assigned: Vec<Vec<C64>> = vec![Vec::new(); n];
    let mut used = vec![false; poles.len()];
    for (_, m, p) in candidates {
        if !used[p] && assigned[m].len() < 2 {
            used[p] = true;
            assigned[m].push(poles[p]);
        }
    }
    let modes = (0..n)
        .map(|m| {
            let (damped_hz, damping_ratio) = pair_damping(&assigned[m]);
            let dominant = dominant_dof(model, &shapes, m);
            Mode {
                undamped_hz: undamped_hz[m],
                damped_hz,
                damping_ratio,
                dominant_dof: model.dof_names[dominant].to_string(),
            }
        })
        .collect();
    ModalAnalysis { undamped_hz, modes }
}

/// Eigenvalues of [[0, I], [−M⁻¹K, −M⁻¹C]].
pub(super) fn state_space_poles(model: &LinearModel) -> Vec<C64> {
    let n = model.n_dof();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -model.stiffness[(i, j)] / model.mass[i];
            a[(n + i, n + j)] = -model.damping[(i, j)] / model.mass[i];
        }
    }
    a.complex_eigenvalues().iter().copied().collect()
}

pub(super) fn quadratic_null_vector(model: &LinearModel, lambda: C64) -> DVector<C64> {
    let n = model.n_dof();
    let q = DMatrix::from_fn(n, n, |i, j| {
        let mass = if i == j { model.mass[i] } else { 0.0 };
        lambda * lambda * mass + lambda * model.damping[(i, j)] + C64::new(model.stiffness[(i, j)], 0.0)
    });
    let svd = q.svd(false, true);
    let v_t = svd.v_t.expect("requested V");
    let smallest = (0..n).min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b])).unwrap_or(0);
    v_t.row(smallest).adjoint()
}

/// (damped frequency Hz, damping ratio) of a pole pair λ1, λ2 of λ² + 2ζωλ + ω² = 0.
fn pair_damping(poles: &[C64]) -> (f64, f64) {
    let two_pi = 2.0 * std::f64::consts::PI;
    match poles {
        [a, b] => {
            let omega = (a * b).norm().sqrt();
            let zeta = -(a.re + b.re) / (2.0 * omega);
            (a.im.abs().max(b.im.abs()) / two_pi, zeta)
        }
        [a] => (a.im.abs() / two_pi, -a.re / a.norm()),
        _ => (f64::NAN, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::super::params::Params;
    use super::*;

    #[test]
    fn vehicle_alone_gives_its_five_quoted_frequencies() {
        let (freqs, _) = undamped_modes(&LinearModel::vehicle_only(&Params::default()));
        eprintln!("vehicle alone: {freqs:.3?} Hz");
        // Bounce 1.52, roll 1.77, pitch 2.09; the two wheel-hop frequencies appear twice
        // (left and right), 10.45 (rear) and 13.31 Hz (front).
        let quoted = [1.52, 1.77, 2.09, 10.45, 10.45, 13.31, 13.31];
        for (got, want) in freqs.iter().zip(quoted) {
            assert!((got - want).abs() / want < 0.01, "got {freqs:?}, want {quoted:?}");
        }
    }

    /// Regression values (produced by this code when the set was fitted; they catch drift,
    /// they are not independent truth).
    #[test]
    fn driver_on_rigid_seat_keeps_its_regression_mode_range() {
        let (freqs, _) = undamped_modes(&LinearModel::driver_on_rigid_seat(&Params::default()));
        assert!((freqs[0] - 4.87).abs() < 0.01, "lowest {}", freqs[0]);
        assert!((freqs[10] - 127.0).abs() < 1.0, "highest {}", freqs[10]);
    }

    #[test]
    fn damped_poles_match_a_single_oscillator() {
        // One mass on a spring–damper to ground: ζ = c / (2√(km)).
        let params = Params::default();
        let mut model = LinearModel::driver_on_rigid_seat(&params);
        let (m, k, c) = (2.0, 8000.0, 40.0);
        model.dof_names.truncate(1);
        model.mass = DVector::from_element(1, m);
        model.stiffness = DMatrix::from_element(1, 1, k);
        model.damping = DMatrix::from_element(1, 1, c);
        let modal = analyze(&model);
        let wn = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let mode = &modal.modes[0];
        assert!((mode.undamped_hz - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!((mode.damping_ratio - zeta).abs() < 1e-9);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        assert!((mode.damped_hz - wd / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
    }

    #[test]
    fn every_mode_of_the_full_model_gets_a_pole_pair() {
        let modal = analyze(&LinearModel::full(&Params::default()));
        assert_eq!(modal.modes.len(), 18);
        for mode in &modal.modes {
            assert!(mode.damping_ratio.is_finite() && mode.damping_ratio > 0.0, "{mode:?}");
        }
    }
}
