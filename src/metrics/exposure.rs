//! Daily exposure to whole-body vibration under Directive 2002/44/EC (Annex, Part B) for a
//! seated worker: the basis is the highest of 1.4·a_wx, 1.4·a_wy and a_wz at the seat (the
//! ISO 2631-1 weighted RMS, Wd horizontally and Wk vertically), and of 1.4·VDV_x, 1.4·VDV_y
//! and VDV_z for the dose value. A(8) = basis·(T/8 h)^½ and VDV(T) = VDV·(T/t)^¼ over a day of
//! T spent on the ride. The action and limit values are a legal criterion for employers, not a
//! limit below which vibration is safe.

use serde::Serialize;

/// The reference day (s): A(8) is the exposure of eight hours.
pub(crate) const REFERENCE_DAY_S: f64 = 8.0 * 3600.0;
/// Article 3: daily exposure action and limit values, A(8) (m/s²) and VDV (m/s^1.75).
pub(crate) const A8_ACTION_M_S2: f64 = 0.5;
pub(crate) const A8_LIMIT_M_S2: f64 = 1.15;
pub(crate) const VDV_ACTION_M_S175: f64 = 9.1;
pub(crate) const VDV_LIMIT_M_S175: f64 = 21.0;
/// The Annex's factor on the horizontal axes of a seated worker.
pub(crate) const HORIZONTAL_FACTOR: f64 = 1.4;

/// One ride's daily exposure, as if a working day were spent on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DailyExposure {
    /// A(8) of an eight-hour day of this ride: its basis value (m/s²).
    pub(crate) a8_m_s2: f64,
    /// Hours of this ride a day that reach the exposure action value (A(8) = 0.5 m/s²).
    pub hours_to_eav_h: f64,
    /// Hours that reach the exposure limit value (A(8) = 1.15 m/s²).
    pub(crate) hours_to_elv_h: f64,
    /// The VDV basis scaled to an eight-hour day (m/s^1.75).
    pub(crate) vdv_8h_m_s175: f64,
    /// Hours of this ride a day that reach the VDV action value (9.1 m/s^1.75).
    pub hours_to_vdv_eav_h: f64,
    /// Hours that reach the VDV limit value (21 m/s^1.75).
    pub(crate) hours_to_vdv_elv_h: f64,
}

impl DailyExposure {
    /// From the seat's weighted RMS `aw_m_s2` and VDVs `vdv_m_s175` (x, y, z) over a ride of
    /// `duration_s`. An axis a path cannot give (NaN) does not count towards its basis.
    pub(crate) fn of(aw_m_s2: [f64; 3], vdv_m_s175: [f64; 3], duration_s: f64) -> Self {
        let basis = |v: [f64; 3]| {
            [HORIZONTAL_FACTOR * v[0], HORIZONTAL_FACTOR * v[1], v[2]]
                .into_iter()
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max)
        };
        Self::of_day(basis(aw_m_s2), basis(vdv_m_s175) * (REFERENCE_DAY_S / duration_s).powf(0.25))
    }

    /// From an eight-hour day's A(8) and VDV: A(8) grows as the square root of the hours, VDV
    /// as the fourth root.
    pub(crate) fn of_day(a8_m_s2: f64, vdv_8h_m_s175: f64) -> Self {
        let day_h = REFERENCE_DAY_S / 3600.0;
        DailyExposure {
            a8_m_s2,
            hours_to_eav_h: day_h * (A8_ACTION_M_S2 / a8_m_s2).powi(2),
            hours_to_elv_h: day_h * (A8_LIMIT_M_S2 / a8_m_s2).powi(2),
            vdv_8h_m_s175,
            hours_to_vdv_eav_h: day_h * (VDV_ACTION_M_S175 / vdv_8h_m_s175).powi(4),
            hours_to_vdv_elv_h: day_h * (VDV_LIMIT_M_S175 / vdv_8h_m_s175).powi(4),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Directive's own arithmetic: A(8) = a·(T/8 h)^½ reaches 0.5 m/s² after 8·(0.5/a)²
    /// hours, and VDV grows as the fourth root of time.
    #[test]
    fn hours_to_the_values_follow_the_directives_scaling() {
        // Seat z 0.4 m/s², x 0.3 (1.4·0.3 = 0.42 > 0.4): the x axis sets the basis.
        let e = DailyExposure::of([0.3, 0.1, 0.4], [2.0, 1.0, 3.0], 1800.0);
        assert!((e.a8_m_s2 - 0.42).abs() < 1e-15);
        let a8_at = |hours: f64| e.a8_m_s2 * (hours * 3600.0 / REFERENCE_DAY_S).sqrt();
        assert!((a8_at(e.hours_to_eav_h) - 0.5).abs() < 1e-12, "{}", e.hours_to_eav_h);
        assert!((a8_at(e.hours_to_elv_h) - 1.15).abs() < 1e-12, "{}", e.hours_to_elv_h);
        // VDV basis: 1.4·2.0 = 2.8 < 3.0 (z). Over 8 h: 3.0·16^¼ = 6.0.
        assert!((e.vdv_8h_m_s175 - 6.0).abs() < 1e-12, "{}", e.vdv_8h_m_s175);
        let vdv_at = |hours: f64| 3.0 * (hours * 3600.0 / 1800.0).powf(0.25);
        assert!((vdv_at(e.hours_to_vdv_eav_h) - 9.1).abs() < 1e-12, "{}", e.hours_to_vdv_eav_h);
        assert!((vdv_at(e.hours_to_vdv_elv_h) - 21.0).abs() < 1e-12, "{}", e.hours_to_vdv_elv_h);
        // Without the horizontal axes (a path that cannot give them) z alone is the basis.
        let z = DailyExposure::of([f64::NAN, f64::NAN, 0.4], [f64::NAN, f64::NAN, 3.0], 1800.0);
        assert_eq!((z.a8_m_s2, z.hours_to_eav_h), (0.4, 8.0 * (0.5f64 / 0.4).powi(2)));
    }
}
