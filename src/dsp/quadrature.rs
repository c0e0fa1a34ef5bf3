//! Quadrature on sampled integrands: the trapezoid rule, and Simpson's rule on the log-spaced
//! grids the spectral integrals use.

/// ∫ y dx by the trapezoid rule over points (x, y) in ascending x.
pub(crate) fn trapezoid(points: impl Iterator<Item = (f64, f64)>) -> f64 {
    let mut total = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for (x, y) in points {
        if let Some((x0, y0)) = prev {
            total += 0.5 * (y + y0) * (x - x0);
        }
        prev = Some((x, y));
    }
    total
}

/// `points` values from `lo` to `hi` in equal ratios: lo·r^k, r = (hi/lo)^(1/(points − 1)).
pub(crate) fn log_spaced(lo: f64, hi: f64, points: usize) -> Vec<f64> {
    let ratio = (hi / lo).powf(1.0 / (points - 1) as f64);
    (0..points).map(|k| lo * ratio.powi(k as i32)).collect()
}

/// The weights of ∫ y dx over [a, b] on a log-spaced grid (an odd number of points): Simpson's
/// rule in u = ln x on the integrand y·x, whose panels (pairs of steps) are cut at a and b by
/// integrating their quadratic interpolant over the part inside. The parts of adjoining
/// intervals add up to the whole, and over the whole grid the weights are Simpson's
/// h/3·(1, 4, 2, …, 4, 1)·x.
///
/// Why Simpson in ln x: the spectra are smooth in ln f (resonances a few per cent wide, the
/// road a power law), so the error falls as h⁴ instead of the trapezoid's h².
#[derive(Debug, Clone)]
pub(crate) struct LogSimpson {
    /// The first grid point with a weight.
    first: usize,
    /// The weights from there on.
    weights: Vec<f64>,
}

impl LogSimpson {
    /// The rule of ∫ over [a, b] (clipped to the grid) on the grid `x`.
    pub(crate) fn new(x: &[f64], a: f64, b: f64) -> Self {
        assert!(x.len() >= 3 && x.len() % 2 == 1, "Simpson's rule needs an odd number of points, got {}", x.len());
        let last = x.len() - 1;
        let h = (x[last] / x[0]).ln() / last as f64;
        // Position in steps from x[0], clipped to the grid.
        let at = |v: f64| ((v / x[0]).ln() / h).clamp(0.0, last as f64);
        let (sa, sb) = (at(a), at(b));
        if sa.is_nan() || sb.is_nan() || sb <= sa {
            return LogSimpson { first: 0, weights: Vec::new() };
        }
        // ∫₀ˢ of the Lagrange basis on the nodes 0, 1, 2.
        let basis = |s: f64| {
            let (s2, s3) = (s * s, s * s * s);
            [(s3 / 3.0 - 1.5 * s2 + 2.0 * s) / 2.0, -(s3 / 3.0 - s2), (s3 / 3.0 - s2 / 2.0) / 2.0]
        };
        let first_panel = ((sa / 2.0).floor() as usize).min(last / 2 - 1);
        let end_panel = ((sb / 2.0).ceil() as usize).clamp(first_panel + 1, last / 2);
        let first = 2 * first_panel;
        let mut w = vec![0.0; 2 * (end_panel - first_panel) + 1];
        for panel in first_panel..end_panel {
            let base = 2 * panel;
            let lo = (sa - base as f64).clamp(0.0, 2.0);
            let hi = (sb - base as f64).clamp(0.0, 2.0);
            if hi <= lo {
                continue;
            }
            let (l, r) = (basis(lo), basis(hi));
            for i in 0..3 {
                w[base - first + i] += (r[i] - l[i]) * h * x[base + i];
            }
        }
        LogSimpson { first, weights: w }
    }

    /// ∫ y dx from y at each grid point (`y(k)` is called only where there is a weight).
    pub(crate) fn integrate(&self, y: impl Fn(usize) -> f64) -> f64 {
        self.weights.iter().enumerate().map(|(i, w)| w * y(self.first + i)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_is_exact_for_a_line_on_a_log_grid() {
        let x = log_spaced(0.5, 8.0, 5);
        assert_eq!(x.len(), 5);
        assert!((x[1] - 1.0).abs() < 1e-15 && (x[4] - 8.0).abs() < 1e-12);
        // ∫ (2x + 1) dx from 0.5 to 8 = 64 − 0.25 + 7.5.
        let integral = trapezoid(x.iter().map(|&x| (x, 2.0 * x + 1.0)));
        assert!((integral - 71.25).abs() < 1e-12, "{integral}");
    }

    #[test]
    fn log_simpson_is_exact_for_quadratics_in_ln_x_and_its_parts_add_up() {
        // y = (ln x)²/x makes y·x = u², which the panels' quadratics carry exactly.
        let x = log_spaced(0.01, 100.0, 41);
        let whole = LogSimpson::new(&x, 0.0, f64::INFINITY);
        let quadratic_in_u = whole.integrate(|k| x[k].ln().powi(2) / x[k]);
        let exact = (100f64.ln().powi(3) - 0.01f64.ln().powi(3)) / 3.0;
        assert!((quadratic_in_u - exact).abs() < 1e-12 * exact.abs(), "{quadratic_in_u} vs {exact}");
        // Cut inside panels: still exact for the quadratic, and the parts add up.
        let (a, b) = (0.0337, 2.71);
        let part = |lo: f64, hi: f64| LogSimpson::new(&x, lo, hi).integrate(|k| x[k].ln().powi(2) / x[k]);
        let cube = |v: f64| v.ln().powi(3) / 3.0;
        assert!((part(a, b) - (cube(b) - cube(a))).abs() < 1e-12, "{} vs {}", part(a, b), cube(b) - cube(a));
        let sum = part(0.0, a) + part(a, b) + part(b, 1e9);
        assert!((sum - quadratic_in_u).abs() < 1e-12 * exact.abs());
    }

    #[test]
    fn log_simpson_error_falls_as_the_fourth_power_of_the_step() {
        // ∫ dx/(1 + x²) from 0.01 to 100: a resonance-like bump in ln x.
        let exact = 100f64.atan() - 0.01f64.atan();
        let error = |n: usize| {
            let x = log_spaced(0.01, 100.0, n);
            (LogSimpson::new(&x, 0.0, f64::INFINITY).integrate(|k| 1.0 / (1.0 + x[k] * x[k])) - exact).abs()
        };
        let (coarse, fine) = (error(41), error(81));
        assert!(coarse / fine > 12.0 && coarse / fine < 20.0, "{coarse:e} → {fine:e}");
        let trapezoid_error = |n: usize| {
            let x = log_spaced(0.01, 100.0, n);
            (trapezoid(x.iter().map(|&x| (x, 1.0 / (1.0 + x * x)))) - exact).abs()
        };
        assert!(fine < trapezoid_error(81) / 100.0, "{fine:e} vs {:e}", trapezoid_error(81));
    }
}
