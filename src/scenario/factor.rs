//! Design factors: a parameter path (or a pattern under `scale`) and what it takes, levels for
//! a full factorial or a distribution that `lhs` and `sobol` designs sample by its inverse
//! CDF.
//!
//! ```toml
//! [factors]
//! "vehicle.suspension_damping_front" = [1000, 1800]                       # uniform on [min, max]
//! "vehicle.tyre_stiffness" = { dist = "normal", mean = 180000, sd = 15000 }
//! "seat.g" = { dist = "truncnormal", mean = 0, sd = 0.2, min = -0.5, max = 0.3 }
//! "vehicle.tyre_patch_length" = { dist = "lognormal", median = 0.16, gsd = 1.15 }
//! "human.mass.*" = { scale = { dist = "normal", mean = 1, sd = 0.1 } }   # one factor, every mass
//! ```

use statrs::distribution::{ContinuousCDF, Normal};

use super::levels::Levels;
use crate::error::{Error, Result};

/// What a factor's coordinate follows in `lhs` and `sobol` designs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Distribution {
    Uniform {
        min: f64,
        max: f64,
    },
    Normal {
        mean: f64,
        sd: f64,
    },
    /// ln x normal with mean ln(median) and sd ln(gsd).
    LogNormal {
        median: f64,
        gsd: f64,
    },
    /// A normal restricted to [min, max].
    TruncNormal {
        mean: f64,
        sd: f64,
        min: f64,
        max: f64,
    },
}

/// The probability below which a tail counts as never sampled when a distribution is checked
/// against the parameter's valid range: at most 10⁻³ over the largest design a file may hold.
pub(crate) const NEGLIGIBLE_TAIL: f64 = 1e-10;

fn standard_normal() -> Normal {
    Normal::standard()
}

impl Distribution {
    /// The value at cumulative probability `u` in [0, 1] (an unbounded tail at u = 0 or 1
    /// is taken half a double's step inside, where a design lands with probability 2⁻⁵³).
    pub(crate) fn quantile(&self, u: f64) -> f64 {
        let z = |p: f64| standard_normal().inverse_cdf(p.clamp(f64::EPSILON / 2.0, 1.0 - f64::EPSILON / 2.0));
        match *self {
            Distribution::Uniform { min, max } => min + u * (max - min),
            Distribution::Normal { mean, sd } => mean + sd * z(u),
            Distribution::LogNormal { median, gsd } => median * (gsd.ln() * z(u)).exp(),
            Distribution::TruncNormal { mean, sd, min, max } => {
                let (lo, hi) = (self.standard_cdf((min - mean) / sd), self.standard_cdf((max - mean) / sd));
                (mean + sd * z(lo + u * (hi - lo))).clamp(min, max)
            }
        }
    }

    fn standard_cdf(&self, z: f64) -> f64 {
        standard_normal().cdf(z)
    }

    /// P(X ≤ x).
    pub(crate) fn cdf(&self, x: f64) -> f64 {
        match *self {
            Distribution::Uniform { min, max } if max > min => ((x - min) / (max - min)).clamp(0.0, 1.0),
            Distribution::Uniform { min, .. } => (x >= min) as u8 as f64,
            Distribution::Normal { mean, sd } => self.standard_cdf((x - mean) / sd),
            Distribution::LogNormal { median, gsd } if x > 0.0 => self.standard_cdf((x / median).ln() / gsd.ln()),
            Distribution::LogNormal { .. } => 0.0,
            Distribution::TruncNormal { mean, sd, min, max } => {
                let (lo, hi) = (self.standard_cdf((min - mean) / sd), self.standard_cdf((max - mean) / sd));
                ((self.standard_cdf((x.clamp(min, max) - mean) / sd) - lo) / (hi - lo)).clamp(0.0, 1.0)
            }
        }
    }

    /// The values a design can reach: the support, or for an unbounded tail the quantile at
    /// [`NEGLIGIBLE_TAIL`].
    pub(crate) fn reach(&self) -> (f64, f64) {
        match *self {
            Distribution::Uniform { min, max } | Distribution::TruncNormal { min, max, .. } => (min, max),
            _ => (self.quantile(NEGLIGIBLE_TAIL), self.quantile(1.0 - NEGLIGIBLE_TAIL)),
        }
    }

    /// Whether its support is bounded on both sides (a value outside can never be drawn).
    pub(crate) fn is_bounded(&self) -> bool {
        matches!(self, Distribution::Uniform { .. } | Distribution::TruncNormal { .. })
    }

    pub(crate) fn describe(&self) -> String {
        match *self {
            Distribution::Uniform { min, max } => format!("uniform on [{min}, {max}]"),
            Distribution::Normal { mean, sd } => format!("normal (mean {mean}, sd {sd})"),
            Distribution::LogNormal { median, gsd } => format!("lognormal (median {median}, gsd {gsd})"),
            Distribution::TruncNormal { mean, sd, min, max } => {
                format!("truncated normal (mean {mean}, sd {sd}, on [{min}, {max}])")
            }
        }
    }
}

/// One design factor as written.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Factor {
    /// The parameter path, or a pattern (`*` matches any part of a key) under `scale`.
    pub(crate) name: String,
    /// One factor on the base value of every key the name matches.
    pub(crate) scale: bool,
    /// The levels as written; none for a distribution (which a full factorial cannot take).
    pub(crate) levels: Option<Vec<f64>>,
    /// What `lhs` and `sobol` sample: uniform on [min, max] of the levels, or as given.
    pub(crate) distribution: Distribution,
}

impl Factor {
    /// Parse `factors."name" = value`; `at` names it in errors.
    pub(crate) fn parse(name: &str, value: &toml::Value, at: &str) -> Result<Self> {
        let (value, scale, at) = match value.as_table().and_then(|t| t.get("scale")) {
            Some(inner) => {
                if value.as_table().is_some_and(|t| t.len() > 1) {
                    return Err(Error::input(format!("{at}: a scale factor is {{ scale = … }} alone")));
                }
                (inner, true, format!("{at}.scale"))
            }
            None => (value, false, at.to_string()),
        };
        let dist = value.as_table().and_then(|t| t.get("dist"));
        let (levels, distribution) = match (value.as_table(), dist) {
            (Some(table), Some(_)) => (None, parse_distribution(table, &at)?),
            _ => {
                let levels: Levels = value
                    .clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| Error::input(format!("{at}: {}", e.message())))?;
                let values = levels.values(&at)?;
                let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (Some(values), Distribution::Uniform { min, max })
            }
        };
        if name.contains('*') && !scale {
            return Err(Error::input(format!(
                "{at}: a pattern sets several keys; give it {{ scale = … }} (one factor on each)"
            )));
        }
        Ok(Factor { name: name.to_string(), scale, levels, distribution })
    }
}

fn parse_distribution(table: &toml::Table, at: &str) -> Result<Distribution> {
    let kind = table.get("dist").and_then(|d| d.as_str()).unwrap_or("");
    let keys: &[&str] = match kind {
        "uniform" => &["min", "max"],
        "normal" => &["mean", "sd"],
        "lognormal" => &["median", "gsd"],
        "truncnormal" => &["mean", "sd", "min", "max"],
        _ => {
            return Err(Error::input(format!(
                "{at}.dist = {}: expected \"uniform\", \"normal\", \"lognormal\" or \"truncnormal\"",
                table["dist"]
            )))
        }
    };
    if let Some(other) = table.keys().find(|k| *k != "dist" && !keys.contains(&k.as_str())) {
        return Err(Error::input(format!(
            "{at}.{other}: dist = \"{kind}\" takes {}",
            keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
        )));
    }
    let number = |key: &str| -> Result<f64> {
        let v = table.get(key).ok_or_else(|| {
            Error::input(format!("{at}: dist = \"{kind}\" needs `{key}` (it takes {})", keys.join(", ")))
        })?;
        let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        match x {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(Error::input(format!("{at}.{key} = {v}: expected a finite number"))),
        }
    };
    let positive = |key: &str, x: f64, what: &str| -> Result<f64> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(Error::input(format!("{at}.{key} = {x}: expected {what}")))
        }
    };
    let ordered = |min: f64, max: f64| -> Result<()> {
        if min < max {
            Ok(())
        } else {
            Err(Error::input(format!("{at}: min = {min}, max = {max}: expected min < max")))
        }
    };
    Ok(match kind {
        "uniform" => {
            let (min, max) = (number("min")?, number("max")?);
            ordered(min, max)?;
            Distribution::Uniform { min, max }
        }
        "normal" => Distribution::Normal { mean: number("mean")?, sd: positive("sd", number("sd")?, "sd > 0")? },
        "lognormal" => {
            let median = positive("median", number("median")?, "median > 0")?;
            let gsd = number("gsd")?;
            if gsd <= 1.0 {
                return Err(Error::input(format!("{at}.gsd = {gsd}: expected a geometric standard deviation > 1")));
            }
            Distribution::LogNormal { median, gsd }
        }
        _ => {
            let (mean, sd) = (number("mean")?, positive("sd", number("sd")?, "sd > 0")?);
            let (min, max) = (number("min")?, number("max")?);
            ordered(min, max)?;
            let mass = standard_normal().cdf((max - mean) / sd) - standard_normal().cdf((min - mean) / sd);
            if mass < 1e-12 {
                return Err(Error::input(format!(
                    "{at}: [{min}, {max}] holds no probability of a normal with mean {mean} and sd {sd}"
                )));
            }
            Distribution::TruncNormal { mean, sd, min, max }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Factor> {
        let value: toml::Table = format!("f = {text}").parse().unwrap();
        Factor::parse("vehicle.tyre_stiffness", &value["f"], "test.toml: factors.\"vehicle.tyre_stiffness\"")
    }

    #[test]
    fn every_form_parses() {
        let f = parse("[1, 3, 2]").unwrap();
        assert_eq!(f.levels, Some(vec![1.0, 3.0, 2.0]));
        assert_eq!(f.distribution, Distribution::Uniform { min: 1.0, max: 3.0 });
        let f = parse("{ dist = \"normal\", mean = 5, sd = 0.5 }").unwrap();
        assert_eq!((f.levels, f.scale), (None, false));
        assert_eq!(f.distribution, Distribution::Normal { mean: 5.0, sd: 0.5 });
        let f = parse("{ scale = { dist = \"lognormal\", median = 1, gsd = 1.1 } }").unwrap();
        assert!(f.scale);
        assert_eq!(f.distribution, Distribution::LogNormal { median: 1.0, gsd: 1.1 });
        let f = parse("{ scale = [0.8, 1.2] }").unwrap();
        assert_eq!(f.distribution, Distribution::Uniform { min: 0.8, max: 1.2 });
    }

    #[test]
    fn bad_distributions_name_the_key() {
        for (text, key) in [
            ("{ dist = \"weibull\", mean = 1 }", "dist = \"weibull\""),
            ("{ dist = \"normal\", mean = 1, sd = 0 }", "sd = 0"),
            ("{ dist = \"normal\", mean = 1, sd = -2 }", "sd = -2"),
            ("{ dist = \"normal\", mean = 1 }", "needs `sd`"),
            ("{ dist = \"normal\", mean = 1, sd = 1, max = 3 }", ".max: dist = \"normal\" takes"),
            ("{ dist = \"lognormal\", median = 1, gsd = 0.9 }", "gsd = 0.9"),
            ("{ dist = \"truncnormal\", mean = 0, sd = 1, min = 2, max = 1 }", "expected min < max"),
            ("{ dist = \"truncnormal\", mean = 0, sd = 1, min = 40, max = 41 }", "holds no probability"),
            ("{ dist = \"normal\", mean = \"a\", sd = 1 }", "mean = \"a\""),
            ("{ scale = [1, 2], dist = \"normal\" }", "alone"),
        ] {
            let err = parse(text).unwrap_err();
            assert!(err.message.contains(key), "{text}: {}", err.message);
            assert!(err.message.contains("factors.\"vehicle.tyre_stiffness\""), "{}", err.message);
        }
    }

    /// The quantile inverts the CDF, and known quantiles of the standard normal come out.
    #[test]
    fn quantiles_invert_the_cdf() {
        let dists = [
            Distribution::Uniform { min: -1.0, max: 3.0 },
            Distribution::Normal { mean: 2.0, sd: 0.5 },
            Distribution::LogNormal { median: 3.0, gsd: 1.5 },
            Distribution::TruncNormal { mean: 0.0, sd: 1.0, min: -0.5, max: 2.0 },
        ];
        for d in dists {
            for u in [1e-6, 0.05, 0.3, 0.5, 0.8, 0.999] {
                assert!((d.cdf(d.quantile(u)) - u).abs() < 1e-9, "{d:?} at {u}");
            }
        }
        // Φ⁻¹(0.975) = 1.959964 (tables).
        let n = Distribution::Normal { mean: 10.0, sd: 2.0 };
        assert!((n.quantile(0.975) - (10.0 + 2.0 * 1.959964)).abs() < 1e-5);
        // The lognormal's median and its gsd one sd up.
        let l = Distribution::LogNormal { median: 3.0, gsd: 1.5 };
        assert!((l.quantile(0.5) - 3.0).abs() < 1e-12);
        assert!((l.quantile(0.841344746) - 4.5).abs() < 1e-6);
    }
}
