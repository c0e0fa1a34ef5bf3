//! One meaning of "the same speed": rides grouped by speed (`analyze`, the report) and a sweep's
//! speeds told apart (the scenario file) at one resolution.

/// Keys per km/h: speeds are told apart to the metre per hour.
const KEYS_PER_KMH: f64 = 1000.0;

/// Speeds closer than this are one speed (km/h).
pub(crate) const SPEED_RESOLUTION_KMH: f64 = 1.0 / KEYS_PER_KMH;

/// A speed rounded to [`SPEED_RESOLUTION_KMH`], for grouping, ordering and comparing rides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct SpeedKey(i64);

impl SpeedKey {
    pub(crate) fn of(speed_kmh: f64) -> Self {
        SpeedKey((speed_kmh * KEYS_PER_KMH).round() as i64)
    }

    /// The speed the key stands for (km/h): the double nearest the key's decimal, so a speed
    /// written with at most three decimals comes back as written (a division of two exact
    /// integers is rounded once; a product with 10⁻³ would be rounded twice).
    pub(crate) fn speed_kmh(self) -> f64 {
        self.0 as f64 / KEYS_PER_KMH
    }

    /// Whether two speeds are one speed.
    pub(crate) fn same(a_kmh: f64, b_kmh: f64) -> bool {
        Self::of(a_kmh) == Self::of(b_kmh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_written_with_three_decimals_round_trip_exactly() {
        for text in ["104.6", "0.3", "33.333", "0.001", "250", "72.45", "1e-3", "999.999"] {
            let v: f64 = text.parse().unwrap();
            assert_eq!(SpeedKey::of(v).speed_kmh(), v, "{text}");
        }
        // Every key of 0 to 300 km/h in steps of 1 m/h: key → speed → key and the speed is the
        // nearest double to the decimal (parsed independently from its text).
        for k in 0..=300_000i64 {
            let v = SpeedKey(k).speed_kmh();
            assert_eq!(SpeedKey::of(v), SpeedKey(k));
            let text = format!("{}.{:03}", k / 1000, k % 1000);
            assert_eq!(v, text.parse::<f64>().unwrap(), "{text}");
        }
    }

    #[test]
    fn arithmetic_near_misses_are_the_same_speed() {
        assert!(SpeedKey::same(0.1 + 0.2, 0.3));
        assert_eq!(SpeedKey::of(0.1 + 0.2).speed_kmh(), 0.3);
        assert!(SpeedKey::same(104.6, 104.60000000000001));
        assert!(!SpeedKey::same(50.0, 50.001));
    }
}
