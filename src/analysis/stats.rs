//! Statistics of the analysis: partial correlation (from the inverse correlation matrix, with
//! a Student-t p-value), linear fits, and threshold crossings.

use nalgebra::DMatrix;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Partial correlation of one response with one factor, controlling for the other factors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartialCorrelation {
    pub response: String,
    pub factor: String,
    pub r: f64,
    /// Rows used (all values finite).
    pub(crate) n: usize,
    /// Two-sided p-value of r = 0 (t-test with n − 2 − (k − 1) degrees of freedom).
    pub(crate) p_value: f64,
    /// The multiple regression's coefficient of the factor: the response's change per unit of
    /// it, the others held (of logs against logs, an elasticity).
    pub(crate) slope: f64,
}

/// Pairs of `factors` whose Pearson |r| over the rows is at least `threshold`: factors a design
/// moves together, whose partial correlations do not separate them.
pub(crate) fn confounded_pairs(factors: &[(String, Vec<f64>)], threshold: f64) -> Vec<(String, String, f64)> {
    let varying: Vec<&(String, Vec<f64>)> = factors.iter().filter(|(_, v)| varies(v)).collect();
    if varying.len() < 2 || varying.iter().any(|(_, v)| v.iter().any(|x| !x.is_finite())) {
        return Vec::new();
    }
    let columns: Vec<&[f64]> = varying.iter().map(|(_, v)| v.as_slice()).collect();
    let corr = pearson_matrix(&columns);
    let mut pairs = Vec::new();
    for i in 0..varying.len() {
        for j in i + 1..varying.len() {
            if corr[(i, j)].abs() >= threshold {
                pairs.push((varying[i].0.clone(), varying[j].0.clone(), corr[(i, j)]));
            }
        }
    }
    pairs
}

/// Whether a column takes more than one value (beyond round-off): a constant factor explains
/// nothing.
pub(crate) fn varies(v: &[f64]) -> bool {
    v.iter().any(|x| (x - v[0]).abs() > 1e-12 * v[0].abs().max(1.0))
}

/// The standard deviation's scale of a column (Σ(x − x̄)²)^½: ratios of two are ratios of SDs.
fn spread(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - mean).powi(2)).sum::<f64>().sqrt()
}

fn pearson_matrix(columns: &[&[f64]]) -> DMatrix<f64> {
    let k = columns.len();
    let n = columns[0].len() as f64;
    let means: Vec<f64> = columns.iter().map(|c| c.iter().sum::<f64>() / n).collect();
    let mut cov = DMatrix::zeros(k, k);
    for i in 0..k {
        for j in 0..=i {
            let c: f64 = columns[i].iter().zip(columns[j]).map(|(a, b)| (a - means[i]) * (b - means[j])).sum();
            cov[(i, j)] = c;
            cov[(j, i)] = c;
        }
    }
    DMatrix::from_fn(k, k, |i, j| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt())
}

/// Partial correlations of `response` with each of `factors` (constant factors are left
/// out: they cannot explain anything). Rows with a non-finite value are dropped.
pub(crate) fn partial_correlations(
    response: (&str, &[f64]),
    factors: &[(String, Vec<f64>)],
) -> Vec<PartialCorrelation> {
    let rows: Vec<usize> = (0..response.1.len())
        .filter(|&i| response.1[i].is_finite() && factors.iter().all(|(_, f)| f[i].is_finite()))
        .collect();
    let pick = |v: &[f64]| rows.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let y = pick(response.1);
    let varying: Vec<(&String, Vec<f64>)> =
        factors.iter().map(|(name, v)| (name, pick(v))).filter(|(_, v)| varies(v)).collect();
    let n = rows.len();
    let k = varying.len();
    let nan = |name: &String| PartialCorrelation {
        response: response.0.to_string(),
        factor: name.clone(),
        r: f64::NAN,
        n,
        p_value: f64::NAN,
        slope: f64::NAN,
    };
    let y_constant = y.iter().all(|v| (v - y.first().copied().unwrap_or(0.0)).abs() == 0.0);
    if k == 0 || n < k + 3 || y_constant {
        return varying.iter().map(|(name, _)| nan(name)).collect();
    }
    let mut columns: Vec<&[f64]> = vec![&y];
    columns.extend(varying.iter().map(|(_, v)| v.as_slice()));
    let corr = pearson_matrix(&columns);
    let Some(precision) = corr.try_inverse() else {
        return varying.iter().map(|(name, _)| nan(name)).collect();
    };
    let df = (n - 2 - (k - 1)) as f64;
    let t_dist = StudentsT::new(0.0, 1.0, df).expect("df > 0");
    let y_spread = spread(&y);
    varying
        .iter()
        .enumerate()
        .map(|(j, (name, _))| {
            let r = (-precision[(0, j + 1)] / (precision[(0, 0)] * precision[(j + 1, j + 1)]).sqrt()).clamp(-1.0, 1.0);
            let t = r * (df / (1.0 - r * r).max(1e-300)).sqrt();
            // The survival function keeps the digits of a tiny p that 1 − cdf would round to 0.
            let p_value = 2.0 * t_dist.sf(t.abs());
            // β_j = −P_yj/P_yy in standard units, scaled back by σ_y/σ_j.
            let slope = -precision[(0, j + 1)] / precision[(0, 0)] * y_spread / spread(&varying[j].1);
            PartialCorrelation { response: response.0.to_string(), factor: (*name).clone(), r, n, p_value, slope }
        })
        .collect()
}

/// Least-squares line y = intercept + slope·x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct LinearFit {
    pub(crate) slope: f64,
    pub(crate) intercept: f64,
    pub(crate) r2: f64,
    pub(crate) n: usize,
}

pub(crate) fn linear_fit(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let n = x.len();
    if n < 2 {
        return None;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n as f64, y.iter().sum::<f64>() / n as f64);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r2 = if syy == 0.0 { 1.0 } else { sxy * sxy / (sxx * syy) };
    Some(LinearFit { slope, intercept: my - slope * mx, r2, n })
}

/// Least-squares y = slope·x through the origin (intercept 0); r2 = 1 − SS_res/SS_tot, the
/// residuals against the variance of y about its mean (as the line's), so a law that fits
/// worse than y's mean has r2 < 0.
pub(crate) fn proportional_fit(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let n = x.len();
    let sxx: f64 = x.iter().map(|v| v * v).sum();
    if n < 2 || sxx == 0.0 {
        return None;
    }
    let slope = x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() / sxx;
    let my = y.iter().sum::<f64>() / n as f64;
    let ss_res: f64 = x.iter().zip(y).map(|(a, b)| (b - slope * a).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let r2 = if ss_tot == 0.0 { f64::NAN } else { 1.0 - ss_res / ss_tot };
    Some(LinearFit { slope, intercept: 0.0, r2, n })
}

/// The x where the piecewise-linear curve through (x, y) (x ascending) first reaches
/// `threshold` from below; `None` if it never does or already starts above.
pub(crate) fn first_crossing(x: &[f64], y: &[f64], threshold: f64) -> Option<f64> {
    if y.first().is_none_or(|&y0| y0 >= threshold) {
        return None;
    }
    (1..x.len()).find(|&i| y[i] >= threshold).map(|i| {
        let (x0, x1, y0, y1) = (x[i - 1], x[i], y[i - 1], y[i]);
        x0 + (threshold - y0) / (y1 - y0) * (x1 - x0)
    })
}

/// [`first_crossing`] of a curve over speed (km/h), with a note of how: "interpolated",
/// "already reached at X km/h" or "not reached up to X km/h".
pub(crate) fn speed_crossing(speeds_kmh: &[f64], y: &[f64], threshold: f64) -> (Option<f64>, String) {
    let speed = first_crossing(speeds_kmh, y, threshold);
    let note = match (speed, y.first()) {
        (Some(_), _) => "interpolated".to_string(),
        (None, Some(&y0)) if y0 >= threshold => format!("already reached at {} km/h", speeds_kmh[0]),
        _ => format!("not reached up to {} km/h", speeds_kmh.last().copied().unwrap_or(f64::NAN)),
    };
    (speed, note)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// y = 2a − b + noise with a, b independent: partial correlations of y with a and b
    /// have the signs and sizes of their standardised coefficients; an unrelated c is ~0.
    #[test]
    fn partial_correlation_recovers_the_generating_model() {
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(11);
        let n = 4000;
        let mut draw = || -> Vec<f64> { (0..n).map(|_| StandardNormal.sample(&mut rng)).collect() };
        let (a, b, c, e) = (draw(), draw(), draw(), draw());
        let y: Vec<f64> = (0..n).map(|i| 2.0 * a[i] - b[i] + 0.5 * e[i]).collect();
        let factors = vec![("a".to_string(), a), ("b".to_string(), b), ("c".to_string(), c)];
        let pc = partial_correlations(("y", &y), &factors);
        // Controlling for the others, r(y, a) = 2/√(4 + 0.25), r(y, b) = −1/√(1 + 0.25).
        assert!((pc[0].r - 2.0 / 4.25f64.sqrt()).abs() < 0.01, "{:?}", pc[0]);
        assert!((pc[1].r + 1.0 / 1.25f64.sqrt()).abs() < 0.01, "{:?}", pc[1]);
        assert!(pc[2].r.abs() < 0.05 && pc[2].p_value > 0.01, "{:?}", pc[2]);
        assert!(pc[0].p_value < 1e-12);
        // The regression's coefficients are the generating ones (standard error 0.5/√n).
        assert!((pc[0].slope - 2.0).abs() < 0.03 && (pc[1].slope + 1.0).abs() < 0.03, "{pc:?}");
        assert!(pc[2].slope.abs() < 0.03, "{:?}", pc[2]);
    }

    /// Rides of one distance at several speeds: ln t = ln d − ln v moves with ln v exactly, a
    /// second factor drawn independently does not.
    #[test]
    fn a_design_that_moves_two_factors_together_is_found() {
        let speeds = [40.0, 60.0, 80.0, 100.0, 120.0, 40.0, 60.0, 80.0, 100.0, 120.0];
        let ln_v: Vec<f64> = speeds.iter().map(|v: &f64| v.ln()).collect();
        let ln_t: Vec<f64> = speeds.iter().map(|v| (40_000.0 / (v / 3.6)).ln()).collect();
        let other: Vec<f64> = (0..10).map(|i| (i % 2) as f64).collect();
        let factors = vec![("ln_v".to_string(), ln_v), ("ln_t".to_string(), ln_t), ("other".to_string(), other)];
        let pairs = confounded_pairs(&factors, 0.9);
        assert_eq!(pairs.len(), 1, "{pairs:?}");
        assert_eq!((pairs[0].0.as_str(), pairs[0].1.as_str()), ("ln_v", "ln_t"));
        assert!((pairs[0].2 + 1.0).abs() < 1e-12, "{pairs:?}");
    }

    #[test]
    fn linear_fit_and_crossing() {
        let fit = linear_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]).unwrap();
        assert!((fit.slope - 2.0).abs() < 1e-12 && (fit.intercept - 1.0).abs() < 1e-12 && (fit.r2 - 1.0).abs() < 1e-12);
        assert_eq!(first_crossing(&[40.0, 80.0], &[0.2, 0.4], 0.3), Some(60.0));
        assert_eq!(first_crossing(&[40.0, 80.0], &[0.5, 0.6], 0.3), None);
    }

    /// y = 3x exactly: slope 3, R² 1; y = 3x + 1 through the origin by hand:
    /// slope = Σxy/Σx² = (3·14 + 6)/14 = 48/14, R² = 1 − SS_res/SS_tot.
    #[test]
    fn proportional_fit_by_hand() {
        let x = [1.0, 2.0, 3.0];
        let exact = proportional_fit(&x, &[3.0, 6.0, 9.0]).unwrap();
        assert!((exact.slope - 3.0).abs() < 1e-15 && (exact.r2 - 1.0).abs() < 1e-15);
        let offset = proportional_fit(&x, &[4.0, 7.0, 10.0]).unwrap();
        let slope = 48.0 / 14.0;
        let ss_res: f64 = x.iter().zip([4.0, 7.0, 10.0]).map(|(a, b)| (b - slope * a).powi(2)).sum();
        assert!((offset.slope - slope).abs() < 1e-14);
        assert!((offset.r2 - (1.0 - ss_res / 18.0)).abs() < 1e-14, "{offset:?}");
    }
}
