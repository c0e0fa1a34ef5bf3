//! Designs of experiments over the factors: the full factorial of their levels, Latin
//! hypercubes, and Saltelli's scheme on a scrambled Sobol' sequence.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;

use super::factor::Factor;

/// Which matrix of Saltelli's scheme a design point is a row of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum SobolMatrix {
    A,
    B,
    /// A with factor i's column from B.
    AB(usize),
    /// B with factor i's column from A (second order only).
    BA(usize),
}

impl SobolMatrix {
    pub(crate) fn name(self) -> &'static str {
        match self {
            SobolMatrix::A => "A",
            SobolMatrix::B => "B",
            SobolMatrix::AB(_) => "AB",
            SobolMatrix::BA(_) => "BA",
        }
    }

    /// The factor whose column was swapped in.
    pub(crate) fn factor(self) -> Option<usize> {
        match self {
            SobolMatrix::AB(i) | SobolMatrix::BA(i) => Some(i),
            SobolMatrix::A | SobolMatrix::B => None,
        }
    }
}

/// A design point's place in a `sobol` design: row `sample` of `matrix`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SobolRole {
    pub(crate) sample: usize,
    pub(crate) matrix: SobolMatrix,
}

/// A design point's factor values from its coordinates in the unit cube.
pub(super) fn quantiles(factors: &[Factor], unit: &[f64]) -> Vec<f64> {
    factors.iter().zip(unit).map(|(f, u)| f.distribution.quantile(*u)).collect()
}

pub(super) fn full_factorial(factors: &[Factor]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for factor in factors {
        let levels = factor.levels.clone().unwrap_or_default();
        points = points
            .into_iter()
            .flat_map(|p| {
                levels.iter().map(move |&l| {
                    let mut q = p.clone();
                    q.push(l);
                    q
                })
            })
            .collect();
    }
    points
}

/// Saltelli's scheme on an Owen-scrambled Sobol' sequence of 2·`dim` dimensions: per sample j
/// the rows A_j (the first `dim` coordinates), A_B^i (A_j with B_j's coordinate i), with
/// `second_order` B_A^i (B_j with A_j's coordinate i), and B_j (the last `dim`), in that order.
pub(crate) fn saltelli(dim: usize, n: usize, seed: u64, second_order: bool) -> Vec<(Vec<f64>, SobolRole)> {
    // The sequence takes a 32-bit seed; the two halves of the design seed fold into it.
    let scramble = (seed ^ (seed >> 32)) as u32;
    // The crate's f32 carries 23 bits; the midpoint of its cell keeps every coordinate in (0, 1).
    let half_cell = 0.5 / (1u64 << 23) as f64;
    let unit = |j: usize, d: usize| sobol_burley::sample(j as u32, d as u32, scramble) as f64 + half_cell;
    let mut rows = Vec::with_capacity(n * (dim * (1 + second_order as usize) + 2));
    for sample in 0..n {
        let a: Vec<f64> = (0..dim).map(|d| unit(sample, d)).collect();
        let b: Vec<f64> = (0..dim).map(|d| unit(sample, dim + d)).collect();
        let role = |matrix| SobolRole { sample, matrix };
        rows.push((a.clone(), role(SobolMatrix::A)));
        for i in 0..dim {
            let mut ab = a.clone();
            ab[i] = b[i];
            rows.push((ab, role(SobolMatrix::AB(i))));
        }
        if second_order {
            for i in 0..dim {
                let mut ba = b.clone();
                ba[i] = a[i];
                rows.push((ba, role(SobolMatrix::BA(i))));
            }
        }
        rows.push((b, role(SobolMatrix::B)));
    }
    rows
}

/// `n` Latin-hypercube points in the unit cube of `dim` dimensions, reproducible from `seed`.
pub(crate) fn unit_latin_hypercube(dim: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut columns = Vec::new();
    for _ in 0..dim {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        let column: Vec<f64> = strata
            .into_iter()
            .map(|k| {
                let u: f64 = rng.random();
                (k as f64 + u) / n as f64
            })
            .collect();
        columns.push(column);
    }
    (0..n).map(|i| columns.iter().map(|c| c[i]).collect()).collect()
}
