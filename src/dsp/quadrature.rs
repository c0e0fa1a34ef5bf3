//! Quadrature on sampled integrands: the trapezoid rule and the log-spaced grids the spectral
//! integrals use.

/// ∫ y dx by the trapezoid rule over points (x, y) in ascending x.
pub fn trapezoid(points: impl Iterator<Item = (f64, f64)>) -> f64 {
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
pub fn log_spaced(lo: f64, hi: f64, points: usize) -> Vec<f64> {
    let ratio = (hi / lo).powf(1.0 / (points - 1) as f64);
    (0..points).map(|k| lo * ratio.powi(k as i32)).collect()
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
}
