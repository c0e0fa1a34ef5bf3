//! Modal analysis: undamped modes from K φ = ω² M φ, damped poles from the state-space
//! matrix, each pole pair assigned to the undamped mode its shape resembles most (MAC).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use super::assembly::LinearModel;
use super::response::C64;
use crate::error::{Error, Result};

/// One undamped normal mode: K φ = ω² M φ.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct NormalMode {
    /// Natural frequency ω/2π (Hz).
    pub(crate) natural_hz: f64,
    /// The DOF that carries most of the mode's kinetic energy.
    pub(crate) dominant_dof: String,
}

/// One mode of the damped model: a conjugate pole pair λ, λ̄ (underdamped) or a pair of real
/// poles (overdamped), each with its own numbers.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct DampedMode {
    /// Natural frequency (Hz): |λ|/2π of an underdamped pair, √(λ1·λ2)/2π of an overdamped one.
    pub(crate) natural_hz: f64,
    /// Damped frequency |Im λ|/2π (Hz); 0 for an overdamped pair.
    pub(crate) damped_hz: f64,
    /// Damping ratio ζ = −Re λ/|λ| (underdamped), −(λ1 + λ2)/(2√(λ1·λ2)) ≥ 1 (overdamped).
    pub(crate) damping_ratio: f64,
    pub(crate) overdamped: bool,
    /// An overdamped pair's real poles as rates |λ|/2π (Hz), slower first; empty otherwise.
    pub(crate) real_poles_hz: Vec<f64>,
    /// The DOF that carries most of the kinetic energy of the pole pair's own shapes.
    pub(crate) dominant_dof: String,
}

/// The model's modes: the undamped normal modes and the damped modes, each list ascending
/// by its own natural frequency (the two lists are not paired: damping couples the normal
/// modes, and a heavily damped mode need not sit near any of them).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct ModalAnalysis {
    pub(crate) normal_modes: Vec<NormalMode>,
    pub(crate) modes: Vec<DampedMode>,
}

/// Undamped natural frequencies (Hz, ascending) and mass-normalised mode shapes (columns).
pub(crate) fn undamped_modes(model: &LinearModel) -> (Vec<f64>, DMatrix<f64>) {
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
pub(crate) fn max_circular_frequency(model: &LinearModel) -> f64 {
    let (freqs, _) = undamped_modes(model);
    2.0 * std::f64::consts::PI * freqs.last().copied().unwrap_or(0.0)
}

/// Refuse a time step the central-difference method cannot integrate: ω_max·Δt ≥ 2.
pub(crate) fn check_time_step(model: &LinearModel, dt_s: f64) -> Result<()> {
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
pub(crate) fn analyze(model: &LinearModel) -> ModalAnalysis {
    let n = model.n_dof();
    let (undamped_hz, shapes) = undamped_modes(model);
    let normal_modes = (0..n)
        .map(|m| NormalMode {
            natural_hz: undamped_hz[m],
            dominant_dof: model.dof_names[dominant_dof(model, &shapes, m)].to_string(),
        })
        .collect();
    let poles = state_space_poles(model);
    let is_real = |l: &C64| l.im.abs() <= 1e-9 * l.norm();
    let energy = |shape: &DVector<C64>| -> Vec<f64> {
        let e: Vec<f64> = (0..n).map(|i| model.mass[i] * shape[i].norm_sqr()).collect();
        let total: f64 = e.iter().sum();
        e.iter().map(|v| v / total).collect()
    };
    let dominant = |energies: &[f64]| {
        let i = (0..n).max_by(|&a, &b| energies[a].total_cmp(&energies[b])).unwrap_or(0);
        model.dof_names[i].to_string()
    };
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut modes: Vec<DampedMode> = poles
        .iter()
        .filter(|l| !is_real(l) && l.im > 0.0)
        .map(|&l| DampedMode {
            natural_hz: l.norm() / two_pi,
            damped_hz: l.im / two_pi,
            damping_ratio: -l.re / l.norm(),
            overdamped: false,
            real_poles_hz: Vec::new(),
            dominant_dof: dominant(&energy(&quadratic_null_vector(model, l))),
        })
        .collect();
    // Real poles pair up by shape (MAC), best match first: the two decays of one overdamped mode.
    let real: Vec<(f64, Vec<f64>, DVector<C64>)> = poles
        .iter()
        .filter(|l| is_real(l))
        .map(|&l| {
            let shape = quadratic_null_vector(model, l);
            (l.re, energy(&shape), shape)
        })
        .collect();
    let mac = |a: &DVector<C64>, b: &DVector<C64>| {
        let (mut cross, mut na, mut nb) = (C64::new(0.0, 0.0), 0.0, 0.0);
        for i in 0..n {
            cross += a[i].conj() * b[i] * model.mass[i];
            na += a[i].norm_sqr() * model.mass[i];
            nb += b[i].norm_sqr() * model.mass[i];
        }
        cross.norm_sqr() / (na * nb)
    };
    let mut candidates: Vec<(f64, usize, usize)> = (0..real.len())
        .flat_map(|a| (a + 1..real.len()).map(move |b| (a, b)))
        .map(|(a, b)| (mac(&real[a].2, &real[b].2), a, b))
        .collect();
    candidates.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut used = vec![false; real.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (_, a, b) in candidates {
        if !used[a] && !used[b] {
            used[a] = true;
            used[b] = true;
            groups.push(vec![a, b]);
        }
    }
    groups.extend((0..real.len()).filter(|&i| !used[i]).map(|i| vec![i]));
    for group in groups {
        let rates: Vec<f64> = group.iter().map(|&i| -real[i].0).collect();
        let omega = rates.iter().product::<f64>().powf(1.0 / rates.len() as f64);
        let energies: Vec<f64> = (0..n).map(|d| group.iter().map(|&i| real[i].1[d]).sum()).collect();
        let mut real_poles_hz: Vec<f64> = rates.iter().map(|r| r / two_pi).collect();
        real_poles_hz.sort_by(f64::total_cmp);
        modes.push(DampedMode {
            natural_hz: omega / two_pi,
            damped_hz: 0.0,
            damping_ratio: match rates.as_slice() {
                [a, b] => (a + b) / (2.0 * omega),
                _ => f64::NAN,
            },
            overdamped: true,
            real_poles_hz,
            dominant_dof: dominant(&energies),
        });
    }
    modes.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    ModalAnalysis { normal_modes, modes }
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

/// The null vector of Q(λ) = λ²M + λC + K at a pole λ, by inverse iteration: Q(λ) is
/// singular to round-off, so two solves with its LU factors leave the null direction alone
/// (the SVD's right singular vector, for far less work). Where the factors break
/// down (an exactly zero pivot) the SVD answers.
pub(super) fn quadratic_null_vector(model: &LinearModel, lambda: C64) -> DVector<C64> {
    let n = model.n_dof();
    let q = DMatrix::from_fn(n, n, |i, j| {
        let mass = if i == j { model.mass[i] } else { 0.0 };
        lambda * lambda * mass + lambda * model.damping[(i, j)] + C64::new(model.stiffness[(i, j)], 0.0)
    });
    let lu = q.clone().lu();
    // A start with a part along every direction: unequal weights, so no symmetry of the
    // model hides the null vector from it.
    let mut x = DVector::from_fn(n, |i, _| C64::new(1.0 + i as f64 / n as f64, 0.0));
    for _ in 0..INVERSE_ITERATIONS {
        match lu.solve(&x) {
            Some(y) if y.iter().all(|z| z.is_finite()) => {
                let norm = y.norm();
                x = y.unscale(norm);
            }
            _ => return smallest_singular_vector(q),
        }
    }
    x
}

/// Solves of [`quadratic_null_vector`]'s inverse iteration: the first leaves the other
/// directions at round-off against ‖Q‖ times the null one, the second at its square.
const INVERSE_ITERATIONS: usize = 2;

fn smallest_singular_vector(q: DMatrix<C64>) -> DVector<C64> {
    let n = q.nrows();
    let svd = q.svd(false, true);
    let v_t = svd.v_t.expect("requested V");
    let smallest = (0..n).min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b])).unwrap_or(0);
    v_t.row(smallest).adjoint()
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

    /// Every pole's null vector leaves a residual ‖Q(λ)φ‖ of round-off against ‖Q(λ)‖.
    #[test]
    fn null_vectors_annihilate_the_pencil() {
        let model = LinearModel::full(&Params::default());
        for lambda in state_space_poles(&model) {
            let n = model.n_dof();
            let q = DMatrix::from_fn(n, n, |i, j| {
                let mass = if i == j { model.mass[i] } else { 0.0 };
                lambda * lambda * mass + lambda * model.damping[(i, j)] + C64::new(model.stiffness[(i, j)], 0.0)
            });
            let phi = quadratic_null_vector(&model, lambda);
            let residual = (&q * &phi).norm() / (q.norm() * phi.norm());
            assert!(residual < 1e-12, "λ = {lambda}: residual {residual:e}");
        }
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
        assert!((modal.normal_modes[0].natural_hz - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!((mode.natural_hz - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!((mode.damping_ratio - zeta).abs() < 1e-9);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        assert!((mode.damped_hz - wd / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
    }

    /// Every pole of the state matrix belongs to one mode: 2n poles, n modes.
    #[test]
    fn every_mode_of_the_full_model_gets_a_pole_pair() {
        let modal = analyze(&LinearModel::full(&Params::default()));
        assert_eq!(modal.normal_modes.len(), 18);
        let poles: usize = modal.modes.iter().map(|m| if m.overdamped { m.real_poles_hz.len() } else { 2 }).sum();
        assert_eq!(poles, 36, "{:#?}", modal.modes);
        for mode in &modal.modes {
            assert!(mode.damping_ratio.is_finite() && mode.damping_ratio > 0.0, "{mode:?}");
            assert_eq!(mode.overdamped, mode.damping_ratio >= 1.0, "{mode:?}");
        }
    }

    /// Each damped mode's numbers belong to one pole: damped = natural·√(1 − ζ²) for every
    /// underdamped mode, an overdamped pair's rates multiply to its natural frequency squared,
    /// and every natural frequency is |λ| of an eigenvalue of the other companion form of the
    /// equations, [[−M⁻¹C, −M⁻¹K], [I, 0]] (a matrix the analysis never builds).
    #[test]
    fn each_damped_mode_adds_up() {
        let model = LinearModel::full(&Params::default());
        let modal = analyze(&model);
        let n = model.n_dof();
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(n + i, i)] = 1.0;
            for j in 0..n {
                a[(i, j)] = -model.damping[(i, j)] / model.mass[i];
                a[(i, n + j)] = -model.stiffness[(i, j)] / model.mass[i];
            }
        }
        let moduli: Vec<f64> =
            a.complex_eigenvalues().iter().map(|l| l.norm() / (2.0 * std::f64::consts::PI)).collect();
        for mode in &modal.modes {
            if mode.overdamped {
                let product: f64 = mode.real_poles_hz.iter().product();
                assert!((product.sqrt() / mode.natural_hz - 1.0).abs() < 1e-12, "{mode:?}");
                for rate in &mode.real_poles_hz {
                    assert!(moduli.iter().any(|m| (m / rate - 1.0).abs() < 1e-9), "{mode:?}: {moduli:?}");
                }
            } else {
                let zeta = mode.damping_ratio;
                assert!(
                    (mode.damped_hz / (mode.natural_hz * (1.0 - zeta * zeta).sqrt()) - 1.0).abs() < 1e-12,
                    "{mode:?}"
                );
                assert!(moduli.iter().any(|m| (m / mode.natural_hz - 1.0).abs() < 1e-9), "{mode:?}: {moduli:?}");
            }
        }
    }
}
