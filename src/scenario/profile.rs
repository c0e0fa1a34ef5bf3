//! Speed profiles: a ride's speed against time, linear between knots, repeated from the start
//! when the ride is longer (drive cycles are given that way), so a profile ends at its first
//! speed. A TOML file (`name`, `t_s`, `speed_kmh`) or a CSV with the header `t_s,speed_kmh`
//! (named by its file stem).
//!
//! The profile's clock starts where measurement starts: settling drives the `settle_s`
//! seconds before it, that is the end of the previous period.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Highest speed a profile may reach (km/h), as for `speeds_kmh`.
pub(crate) const MAX_SPEED_KMH: f64 = 400.0;

/// A speed profile, checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedProfile {
    pub(crate) name: String,
    /// Knot times (s), from 0, increasing.
    pub(crate) t_s: Vec<f64>,
    /// Speed at each knot (km/h).
    pub(crate) speed_kmh: Vec<f64>,
}

impl SpeedProfile {
    /// Read and check the profile at `path` (TOML when it ends in `.toml`, CSV otherwise).
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
        let profile = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml")) {
            toml::from_str(&text).map_err(|e| Error::input(format!("{origin}: {e}")))?
        } else {
            let name = path.file_stem().map_or_else(|| origin.clone(), |s| s.to_string_lossy().into_owned());
            from_csv(&text, &origin, name)?
        };
        Self::check(profile, &origin)
    }

    /// Refuses a profile that does not start at t = 0, is not increasing in time, leaves
    /// 0..=[`MAX_SPEED_KMH`], never moves, or does not end at its first speed.
    pub(crate) fn check(p: SpeedProfile, origin: &str) -> Result<Self> {
        let bad = |what: String| Err(Error::input(format!("{origin}: {what}")));
        if p.t_s.len() != p.speed_kmh.len() {
            return bad(format!("{} times but {} speeds: expected one speed per time", p.t_s.len(), p.speed_kmh.len()));
        }
        if p.t_s.len() < 2 {
            return bad("expected at least two knots (t_s, speed_kmh)".into());
        }
        if p.t_s[0] != 0.0 {
            return bad(format!("t_s[0] = {}: a profile starts at t = 0", p.t_s[0]));
        }
        if let Some(i) = p.t_s.windows(2).position(|w| !(w[1] > w[0] && w[1].is_finite())) {
            return bad(format!(
                "t_s[{}] = {} after {}: expected increasing finite times",
                i + 1,
                p.t_s[i + 1],
                p.t_s[i]
            ));
        }
        if let Some((i, v)) = p.speed_kmh.iter().enumerate().find(|(_, v)| !(0.0..=MAX_SPEED_KMH).contains(*v)) {
            return bad(format!("speed_kmh[{i}] = {v}: expected 0 <= speed <= {MAX_SPEED_KMH} km/h"));
        }
        let (first, last) = (p.speed_kmh[0], p.speed_kmh[p.speed_kmh.len() - 1]);
        if first != last {
            return bad(format!(
                "ends at {last} km/h but starts at {first} km/h: a profile repeats, so it must end at its first speed"
            ));
        }
        if p.speed_kmh.iter().all(|&v| v == 0.0) {
            return bad("never moves (every speed is 0)".into());
        }
        if p.name.trim().is_empty() {
            return bad("expected a non-empty `name`".into());
        }
        Ok(p)
    }

    /// One period (s).
    pub(crate) fn period_s(&self) -> f64 {
        self.t_s[self.t_s.len() - 1]
    }

    /// Distance of one period (m).
    pub(crate) fn period_m(&self) -> f64 {
        self.pieces().map(|p| p.distance_m(p.duration_s)).sum()
    }

    /// Mean speed over a period (km/h).
    pub(crate) fn mean_speed_kmh(&self) -> f64 {
        self.period_m() / self.period_s() * 3.6
    }

    /// Whether the speed never changes (then a ride on it is a ride at that constant speed).
    pub(crate) fn is_flat(&self) -> bool {
        self.speed_kmh.iter().all(|&v| v == self.speed_kmh[0])
    }

    /// The linear pieces of one period, in order.
    pub(crate) fn pieces(&self) -> impl Iterator<Item = Piece> + '_ {
        self.t_s.windows(2).zip(self.speed_kmh.windows(2)).map(|(t, v)| Piece {
            start_s: t[0],
            duration_s: t[1] - t[0],
            speed_m_s: v[0] / 3.6,
            accel_m_s2: (v[1] - v[0]) / 3.6 / (t[1] - t[0]),
        })
    }

    /// Distance from t = 0 to `t_s` (m), through repeated periods (negative before 0).
    pub fn distance_m(&self, t_s: f64) -> f64 {
        let periods = (t_s / self.period_s()).floor();
        let within = t_s - periods * self.period_s();
        let mut d = periods * self.period_m();
        for p in self.pieces() {
            if within <= p.start_s {
                break;
            }
            d += p.distance_m((within - p.start_s).min(p.duration_s));
        }
        d
    }

    /// Time from t = 0 to cover `distance_m` (s).
    pub(crate) fn time_to_cover_s(&self, distance_m: f64) -> f64 {
        let periods = (distance_m / self.period_m()).floor();
        let mut left = distance_m - periods * self.period_m();
        let mut t = periods * self.period_s();
        for p in self.pieces() {
            let whole = p.distance_m(p.duration_s);
            if left <= whole {
                return t + p.time_to_cover_s(left);
            }
            left -= whole;
            t += p.duration_s;
        }
        t
    }
}

/// One linear piece of a profile: constant acceleration from `speed_m_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    pub(crate) start_s: f64,
    pub(crate) duration_s: f64,
    pub(crate) speed_m_s: f64,
    pub(crate) accel_m_s2: f64,
}

impl Piece {
    /// Distance `t` seconds into the piece (m).
    pub(crate) fn distance_m(&self, t: f64) -> f64 {
        self.speed_m_s * t + 0.5 * self.accel_m_s2 * t * t
    }

    /// Time into the piece to cover `d` metres of it (s).
    fn time_to_cover_s(&self, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        if self.accel_m_s2 == 0.0 {
            return d / self.speed_m_s;
        }
        // The root of ½a t² + v t − d = 0 that lies in the piece, in the cancellation-free form.
        let disc = (self.speed_m_s * self.speed_m_s + 2.0 * self.accel_m_s2 * d).max(0.0).sqrt();
        2.0 * d / (self.speed_m_s + disc)
    }
}

fn from_csv(text: &str, origin: &str, name: String) -> Result<SpeedProfile> {
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers =
        reader.headers().map_err(|e| Error::input(format!("{origin}: cannot read the header row: {e}")))?.clone();
    if headers.iter().collect::<Vec<_>>() != ["t_s", "speed_kmh"] {
        return Err(Error::input(format!(
            "{origin}: header `{}`: expected `t_s,speed_kmh`",
            headers.iter().collect::<Vec<_>>().join(",")
        )));
    }
    let (mut t_s, mut speed_kmh) = (Vec::new(), Vec::new());
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| Error::input(format!("{origin}: line {line}: {e}")))?;
        for (column, out) in [(0, &mut t_s), (1, &mut speed_kmh)] {
            let field = &record[column];
            out.push(field.parse::<f64>().map_err(|_| {
                Error::input(format!("{origin}: line {line}, column `{}`: `{field}` is not a number", &headers[column]))
            })?);
        }
    }
    Ok(SpeedProfile { name, t_s, speed_kmh })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urban() -> SpeedProfile {
        // Stand 2 s, 0 → 36 km/h in 5 s, hold 10 s, 36 → 0 in 5 s.
        SpeedProfile::check(
            SpeedProfile {
                name: "u".into(),
                t_s: vec![0.0, 2.0, 7.0, 17.0, 22.0],
                speed_kmh: vec![0.0, 0.0, 36.0, 36.0, 0.0],
            },
            "u",
        )
        .unwrap()
    }

    #[test]
    fn distance_and_time_invert_each_other_across_periods() {
        let p = urban();
        // By hand: 25 m accelerating, 100 m at 10 m/s, 25 m braking.
        assert!((p.period_m() - 150.0).abs() < 1e-12);
        assert!((p.mean_speed_kmh() - 150.0 / 22.0 * 3.6).abs() < 1e-12);
        assert!((p.distance_m(4.5) - 0.5 * 2.0 * 2.5 * 2.5).abs() < 1e-12);
        assert!((p.distance_m(22.0 + 12.0) - (150.0 + 25.0 + 50.0)).abs() < 1e-9);
        assert!((p.distance_m(-5.0) - (-25.0)).abs() < 1e-9, "the last 5 s of the previous period");
        for d in [1.0, 25.0, 80.0, 149.0, 151.0, 1000.0] {
            assert!((p.distance_m(p.time_to_cover_s(d)) - d).abs() < 1e-9, "{d} m");
        }
    }

    #[test]
    fn bad_profiles_are_refused_naming_the_knot() {
        let with = |t: Vec<f64>, v: Vec<f64>| {
            SpeedProfile::check(SpeedProfile { name: "p".into(), t_s: t, speed_kmh: v }, "p.toml")
        };
        let e = with(vec![0.0, 5.0, 5.0], vec![10.0, 20.0, 10.0]).unwrap_err();
        assert!(e.message.contains("t_s[2] = 5"), "{}", e.message);
        let e = with(vec![0.0, 5.0, 9.0], vec![10.0, 20.0, 30.0]).unwrap_err();
        assert!(e.message.contains("must end at its first speed"), "{}", e.message);
        let e = with(vec![1.0, 5.0], vec![10.0, 10.0]).unwrap_err();
        assert!(e.message.contains("t_s[0] = 1"), "{}", e.message);
        let e = with(vec![0.0, 5.0, 9.0], vec![10.0, -20.0, 10.0]).unwrap_err();
        assert!(e.message.contains("speed_kmh[1] = -20"), "{}", e.message);
        assert!(with(vec![0.0, 5.0], vec![0.0, 0.0]).unwrap_err().message.contains("never moves"));
        let csv = from_csv("t_s,speed_kmh\n0,10\n5,x\n", "p.csv", "p".into()).unwrap_err();
        assert!(csv.message.contains("line 3") && csv.message.contains("`x`"), "{}", csv.message);
    }
}
