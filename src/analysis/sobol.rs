//! Variance-based global sensitivity: Sobol' first-order (S1), total (ST) and second-order
//! (S2) indices from the rows of a Saltelli design, with 95 % bootstrap half-widths; and
//! the percentiles of a response over a design's points.
//!
//! Estimators (Saltelli et al. 2010, Table 2; SALib's): with f centred on the mean of f(A)
//! and f(B) and V their variance, S1_i = mean(f(B)·(f(A_B^i) − f(A)))/V, ST_i (Jansen) =
//! mean((f(A) − f(A_B^i))²)/(2V), S2_ik = mean(f(B_A^i)·f(A_B^k) − f(A)·f(B))/V − S1_i − S1_k.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

/// Bootstrap resamples of the confidence half-widths.
pub(crate) const BOOTSTRAP_RESAMPLES: usize = 200;
/// The confidence level of the half-widths.
pub(crate) const CONFIDENCE: f64 = 0.95;

/// An estimate and its 95 % half-width (z·sd over the bootstrap resamples).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct Estimate {
    pub(crate) value: f64,
    pub(crate) conf: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct SobolIndices {
    /// Per factor.
    pub(crate) first: Vec<Estimate>,
    pub(crate) total: Vec<Estimate>,
    /// (i, k, S2_ik) for i < k, when the B_A^i rows were sampled.
    pub(crate) second: Vec<(usize, usize, Estimate)>,
    /// The samples with every row finite (the others are left out).
    pub(crate) samples: usize,
}

/// The responses of a Saltelli design: per sample j, f(A_j), f(B_j), f(A_B^i)_j for every
/// factor i, and f(B_A^i)_j when sampled.
#[derive(Debug, Clone, Default)]
pub(crate) struct SaltelliResponses {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    /// `[i][j]`
    pub(crate) ab: Vec<Vec<f64>>,
    /// `[i][j]`; empty without second order.
    pub(crate) ba: Vec<Vec<f64>>,
}

impl SaltelliResponses {
    /// The samples whose every row is finite.
    fn complete(&self) -> Vec<usize> {
        (0..self.a.len())
            .filter(|&j| {
                self.a[j].is_finite()
                    && self.b[j].is_finite()
                    && self.ab.iter().chain(&self.ba).all(|column| column[j].is_finite())
            })
            .collect()
    }
}

/// Point estimates on the samples `rows` (indices into the responses, repeats allowed).
struct Point {
    first: Vec<f64>,
    total: Vec<f64>,
    second: Vec<f64>,
}

fn estimate(f: &SaltelliResponses, rows: &[usize], centre: f64) -> Point {
    let n = rows.len() as f64;
    let at = |column: &[f64], j: usize| column[j] - centre;
    let mean_ab = rows.iter().map(|&j| at(&f.a, j) + at(&f.b, j)).sum::<f64>() / (2.0 * n);
    let variance = rows.iter().map(|&j| (at(&f.a, j) - mean_ab).powi(2) + (at(&f.b, j) - mean_ab).powi(2)).sum::<f64>()
        / (2.0 * n);
    let mean = |g: &dyn Fn(usize) -> f64| rows.iter().map(|&j| g(j)).sum::<f64>() / n;
    let first: Vec<f64> = f.ab.iter().map(|ab| mean(&|j| at(&f.b, j) * (at(ab, j) - at(&f.a, j))) / variance).collect();
    let total: Vec<f64> =
        f.ab.iter().map(|ab| mean(&|j| (at(&f.a, j) - at(ab, j)).powi(2)) / (2.0 * variance)).collect();
    let mut second = Vec::new();
    for i in 0..f.ba.len() {
        for k in i + 1..f.ab.len() {
            let v = mean(&|j| at(&f.ba[i], j) * at(&f.ab[k], j) - at(&f.a, j) * at(&f.b, j)) / variance;
            second.push(v - first[i] - first[k]);
        }
    }
    Point { first, total, second }
}

/// S1, ST (and S2) with their half-widths from [`BOOTSTRAP_RESAMPLES`] resamples of the
/// samples, reproducible from `seed`. A response that does not vary gives NaN indices.
pub(crate) fn sobol_indices(f: &SaltelliResponses, seed: u64) -> SobolIndices {
    let rows = f.complete();
    let dim = f.ab.len();
    let pairs: Vec<(usize, usize)> = match f.ba.is_empty() {
        true => Vec::new(),
        false => (0..dim).flat_map(|i| (i + 1..dim).map(move |k| (i, k))).collect(),
    };
    if rows.len() < 2 {
        let none = Estimate { value: f64::NAN, conf: f64::NAN };
        return SobolIndices {
            first: vec![none; dim],
            total: vec![none; dim],
            second: pairs.into_iter().map(|(i, k)| (i, k, none)).collect(),
            samples: rows.len(),
        };
    }
    let centre = rows.iter().map(|&j| f.a[j] + f.b[j]).sum::<f64>() / (2 * rows.len()) as f64;
    let point = estimate(f, &rows, centre);
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut draws: Vec<Point> = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    let mut resample = vec![0; rows.len()];
    for _ in 0..BOOTSTRAP_RESAMPLES {
        for slot in resample.iter_mut() {
            *slot = rows[rng.random_range(0..rows.len())];
        }
        draws.push(estimate(f, &resample, centre));
    }
    let z = Normal::standard().inverse_cdf(0.5 + CONFIDENCE / 2.0);
    let half_width = |pick: &dyn Fn(&Point) -> f64| {
        let values: Vec<f64> = draws.iter().map(pick).filter(|v| v.is_finite()).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() as f64 - 1.0);
        z * var.sqrt()
    };
    let estimates = |values: &[f64], pick: &dyn Fn(&Point, usize) -> f64| -> Vec<Estimate> {
        values.iter().enumerate().map(|(i, &value)| Estimate { value, conf: half_width(&|p| pick(p, i)) }).collect()
    };
    let first = estimates(&point.first, &|p, i| p.first[i]);
    let total = estimates(&point.total, &|p, i| p.total[i]);
    let second = estimates(&point.second, &|p, i| p.second[i]);
    SobolIndices {
        first,
        total,
        second: pairs.into_iter().zip(second).map(|((i, k), e)| (i, k, e)).collect(),
        samples: rows.len(),
    }
}

/// The spread of a response over a design's points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct Spread {
    pub(crate) p05: f64,
    pub(crate) p50: f64,
    pub(crate) p95: f64,
    pub(crate) mean: f64,
    /// The sample standard deviation.
    pub(crate) sd: f64,
    pub(crate) points: usize,
}

/// Percentiles (linear between order statistics, as NumPy's default), mean and sd of the
/// finite `values`; None when there are none.
pub(crate) fn spread(values: &[f64]) -> Option<Spread> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let percentile = |p: f64| {
        let h = (n - 1) as f64 * p;
        let (lo, frac) = (h.floor() as usize, h - h.floor());
        sorted[lo] + frac * (sorted[(lo + 1).min(n - 1)] - sorted[lo])
    };
    let mean = sorted.iter().sum::<f64>() / n as f64;
    let sd = match n {
        1 => 0.0,
        _ => (sorted.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt(),
    };
    Some(Spread { p05: percentile(0.05), p50: percentile(0.5), p95: percentile(0.95), mean, sd, points: n })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::doe::{saltelli, SobolMatrix};
    use std::f64::consts::PI;

    const A: f64 = 7.0;
    const B: f64 = 0.1;

    fn ishigami(x: &[f64]) -> f64 {
        x[0].sin() + A * x[1].sin().powi(2) + B * x[2].powi(4) * x[0].sin()
    }

    /// The analytic indices of the Ishigami function on [−π, π]³ (Sobol' & Levitan 1999):
    /// V1 = (1 + bπ⁴/5)²/2, V2 = a²/8, V13 = b²π⁸(1/18 − 1/50), V = V1 + V2 + V13.
    fn analytic() -> ([f64; 3], [f64; 3], f64) {
        let v1 = 0.5 * (1.0 + B * PI.powi(4) / 5.0).powi(2);
        let v2 = A * A / 8.0;
        let v13 = B * B * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
        let v = v1 + v2 + v13;
        ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v], v13 / v)
    }

    fn responses(n: usize, seed: u64, second_order: bool) -> SaltelliResponses {
        let mut f = SaltelliResponses { ab: vec![vec![0.0; n]; 3], ..Default::default() };
        if second_order {
            f.ba = vec![vec![0.0; n]; 3];
        }
        f.a = vec![0.0; n];
        f.b = vec![0.0; n];
        for (u, role) in saltelli(3, n, seed, second_order) {
            let x: Vec<f64> = u.iter().map(|u| -PI + 2.0 * PI * u).collect();
            let y = ishigami(&x);
            let j = role.sample;
            match role.matrix {
                SobolMatrix::A => f.a[j] = y,
                SobolMatrix::B => f.b[j] = y,
                SobolMatrix::AB(i) => f.ab[i][j] = y,
                SobolMatrix::BA(i) => f.ba[i][j] = y,
            }
        }
        f
    }

    /// Every estimate within its own 95 % half-width of the analytic value (N = 2¹³); the
    /// second-order S13 too, and S12, S23 (zero) within theirs.
    #[test]
    fn the_ishigami_indices_come_out() {
        let (s1, st, s13) = analytic();
        let indices = sobol_indices(&responses(1 << 13, 11, true), 5);
        for i in 0..3 {
            let (f, t) = (indices.first[i], indices.total[i]);
            assert!((f.value - s1[i]).abs() <= f.conf, "S1[{i}] {} ± {} vs {}", f.value, f.conf, s1[i]);
            assert!((t.value - st[i]).abs() <= t.conf, "ST[{i}] {} ± {} vs {}", t.value, t.conf, st[i]);
            assert!(f.conf < 0.05 && t.conf < 0.05, "{f:?} {t:?}");
        }
        for &(i, k, e) in &indices.second {
            let truth = if (i, k) == (0, 2) { s13 } else { 0.0 };
            assert!((e.value - truth).abs() <= e.conf, "S2[{i}{k}] {} ± {} vs {truth}", e.value, e.conf);
        }
    }

    /// Over 100 design seeds at N = 256, the intervals hold the analytic value in at least
    /// 90 % of the seeds for every index (nominally 95 %; the bootstrap treats the scrambled
    /// points as independent, which errs wide).
    #[test]
    fn the_intervals_cover_the_truth() {
        let (s1, st, _) = analytic();
        let seeds = 100;
        let mut covered = [[0usize; 3]; 2];
        for seed in 0..seeds {
            let indices = sobol_indices(&responses(256, 1000 + seed, false), seed);
            for i in 0..3 {
                covered[0][i] += ((indices.first[i].value - s1[i]).abs() <= indices.first[i].conf) as usize;
                covered[1][i] += ((indices.total[i].value - st[i]).abs() <= indices.total[i].conf) as usize;
            }
        }
        for (what, counts) in ["S1", "ST"].iter().zip(covered) {
            for (i, c) in counts.iter().enumerate() {
                assert!(*c as f64 >= 0.9 * seeds as f64, "{what}[{i}] covered in {c} of {seeds} seeds");
            }
        }
    }

    #[test]
    fn a_constant_response_has_no_indices_and_incomplete_samples_are_left_out() {
        let mut f = responses(64, 3, false);
        f.ab[1][7] = f64::NAN;
        assert_eq!(sobol_indices(&f, 1).samples, 63);
        let flat = SaltelliResponses { a: vec![2.0; 8], b: vec![2.0; 8], ab: vec![vec![2.0; 8]], ba: Vec::new() };
        assert!(sobol_indices(&flat, 1).first[0].value.is_nan());
    }

    /// NumPy's percentiles of 1..=10: p05 1.45, p50 5.5, p95 9.55.
    #[test]
    fn percentiles_match_numpy() {
        let values: Vec<f64> = (1..=10).map(f64::from).chain([f64::NAN]).collect();
        let s = spread(&values).unwrap();
        assert!((s.p05 - 1.45).abs() < 1e-12 && (s.p50 - 5.5).abs() < 1e-12 && (s.p95 - 9.55).abs() < 1e-12);
        assert!((s.mean - 5.5).abs() < 1e-12 && (s.sd - 3.0276503540974917).abs() < 1e-12);
        assert_eq!(s.points, 10);
    }
}
