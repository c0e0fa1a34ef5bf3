//! Pole–residue form of the harmonic response: one eigen-decomposition per parameter set,
//! after which the response at any frequency is a sum over the poles, not a linear solve.
//!
//! M, C and K are symmetric (see `assembly`), so the left and right eigenvectors of the
//! quadratic pencil Q(s) = s²M + sC + K coincide (transposed, not conjugated) and, for 2n
//! simple poles λ_p with shapes φ_p,
//!   Q(s)⁻¹ = Σ_p φ_p φ_pᵀ / (a_p (s − λ_p)),  a_p = φ_pᵀ Q′(λ_p) φ_p = φ_pᵀ(2λ_p M + C)φ_p,
//! so H(s) = Q(s)⁻¹(Kq + sCq) = Σ_p (φ_p / a_p)(φ_pᵀKq + s φ_pᵀCq) / (s − λ_p).

use nalgebra::DMatrix;

use super::assembly::LinearModel;
use super::modal::{quadratic_null_vector, state_space_poles};
use super::response::C64;

/// The poles and residue factors of a [`LinearModel`].
#[derive(Debug, Clone)]
pub struct PoleResidue {
    /// λ_p, 2n of them.
    pub(crate) poles: Vec<C64>,
    /// φ_p / a_p, `[pole][dof]`.
    pub(crate) shapes: Vec<Vec<C64>>,
    /// φ_pᵀKq, `[pole][input]`.
    pub(crate) input_stiffness: Vec<Vec<C64>>,
    /// φ_pᵀCq, `[pole][input]`.
    pub(crate) input_damping: Vec<Vec<C64>>,
}

impl PoleResidue {
    /// The poles and residues of `model`, from its state-space eigenproblem.
    pub fn new(model: &LinearModel) -> Self {
        let n = model.n_dof();
        let ni = model.input_names.len();
        let bilinear = |phi: &[C64], m: &dyn Fn(usize, usize) -> f64| -> C64 {
            let mut acc = C64::new(0.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let mij = m(i, j);
                    if mij != 0.0 {
                        acc += phi[i] * phi[j] * mij;
                    }
                }
            }
            acc
        };
        let mass = |i: usize, j: usize| if i == j { model.mass[i] } else { 0.0 };
        let damping = |i: usize, j: usize| model.damping[(i, j)];
        let stiffness = |i: usize, j: usize| model.stiffness[(i, j)];
        let mut out = PoleResidue {
            poles: Vec::new(),
            shapes: Vec::new(),
            input_stiffness: Vec::new(),
            input_damping: Vec::new(),
        };
        // The model is real: complex poles come in exact conjugate pairs from the real Schur
        // form, and λ̄'s shape and projections are the conjugates of λ's, so each pair costs one
        // null vector.
        let all = state_space_poles(model);
        let paired = all.iter().filter(|l| l.im > 0.0).count() == all.iter().filter(|l| l.im < 0.0).count();
        for lambda in all {
            if paired && lambda.im < 0.0 {
                continue;
            }
            let phi: Vec<C64> = quadratic_null_vector(model, lambda).iter().copied().collect();
            let (m, c, k) = (bilinear(&phi, &mass), bilinear(&phi, &damping), bilinear(&phi, &stiffness));
            // The root of φᵀQ(λ)φ = 0 nearest the Schur eigenvalue: second-order accurate in φ.
            let root = (c * c - m * k * 4.0).sqrt();
            let refined = [(-c + root) / (m * 2.0), (-c - root) / (m * 2.0)]
                .into_iter()
                .min_by(|a, b| (a - lambda).norm().total_cmp(&(b - lambda).norm()))
                .expect("two roots");
            let a = m * refined * 2.0 + c;
            let project = |matrix: &DMatrix<f64>| -> Vec<C64> {
                (0..ni).map(|w| (0..n).map(|i| phi[i] * matrix[(i, w)]).sum()).collect()
            };
            let shape: Vec<C64> = phi.iter().map(|p| p / a).collect();
            let (stiffness, damping) = (project(&model.input_stiffness), project(&model.input_damping));
            if paired && lambda.im > 0.0 {
                let conj = |v: &[C64]| v.iter().map(|z| z.conj()).collect::<Vec<_>>();
                out.poles.push(refined.conj());
                out.shapes.push(conj(&shape));
                out.input_stiffness.push(conj(&stiffness));
                out.input_damping.push(conj(&damping));
            }
            out.poles.push(refined);
            out.shapes.push(shape);
            out.input_stiffness.push(stiffness);
            out.input_damping.push(damping);
        }
        out
    }

    /// Displacement response per unit input displacement at `freq_hz` (n × inputs), the
    /// pole-sum twin of [`LinearModel::displacement_response`].
    pub fn displacement_response(&self, freq_hz: f64) -> DMatrix<C64> {
        let s = C64::new(0.0, 2.0 * std::f64::consts::PI * freq_hz);
        let (n, ni) = (self.shapes[0].len(), self.input_stiffness[0].len());
        let mut h = DMatrix::from_element(n, ni, C64::new(0.0, 0.0));
        for p in 0..self.poles.len() {
            let g = C64::new(1.0, 0.0) / (s - self.poles[p]);
            for w in 0..ni {
                let r = g * (self.input_stiffness[p][w] + s * self.input_damping[p][w]);
                for d in 0..n {
                    h[(d, w)] += self.shapes[p][d] * r;
                }
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::super::params::Params;
    use super::*;

    /// Against the direct solve of (K − ω²M + iωC)X = (Kq + iωCq) from 0.01 to 500 Hz, for
    /// the full model and the driver on a rigid seat.
    #[test]
    fn pole_sum_matches_the_direct_solve() {
        let params = Params::default();
        for model in [LinearModel::full(&params), LinearModel::driver_on_rigid_seat(&params)] {
            let poles = PoleResidue::new(&model);
            assert_eq!(poles.poles.len(), 2 * model.n_dof());
            let mut worst: f64 = 0.0;
            let mut f = 0.01;
            while f < 500.0 {
                let direct = model.displacement_response(f);
                let summed = poles.displacement_response(f);
                // Relative to the largest entry: entries far below it carry round-off of it.
                let scale = direct.iter().map(|x| x.norm()).fold(0.0, f64::max);
                let err = (&summed - &direct).iter().map(|x| x.norm()).fold(0.0, f64::max) / scale;
                worst = worst.max(err);
                f *= 1.013;
            }
            eprintln!("{} DOF: worst pole-sum error {worst:.2e} of the largest entry", model.n_dof());
            assert!(worst < 1e-9, "{worst}");
        }
    }
}
