//! One meaning of "the same speed": rides grouped by speed (`analyze`, the report) and a sweep's
//! speeds told apart (the scenario file) at one resolution.

/// Speeds closer than this are one speed (km/h).
pub const SPEED_RESOLUTION_KMH: f64 = 1e-3;

/// A speed rounded to [`SPEED_RESOLUTION_KMH`], for grouping and ordering rides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SpeedKey(i64);

impl SpeedKey {
    pub fn of(speed_kmh: f64) -> Self {
        SpeedKey((speed_kmh / SPEED_RESOLUTION_KMH).round() as i64)
    }

    /// The speed the key stands for (km/h).
    pub fn speed_kmh(self) -> f64 {
        self.0 as f64 * SPEED_RESOLUTION_KMH
    }
}
