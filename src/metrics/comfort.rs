//! ISO 2631-1 comfort: the 12 measurement axes of a seated person, their weightings and
//! axis factors, the overall vibration total value (OVTV) and the paper's comfort levels.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use super::weighting::Weighting;
use crate::error::Error;

/// An ISO 2631-1 measurement axis of a seated person.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IsoAxis {
    SeatX,
    SeatY,
    SeatZ,
    SeatRx,
    SeatRy,
    SeatRz,
    BackX,
    BackY,
    BackZ,
    FeetX,
    FeetY,
    FeetZ,
}

impl IsoAxis {
    pub(crate) const ALL: [IsoAxis; 12] = [
        Self::SeatX,
        Self::SeatY,
        Self::SeatZ,
        Self::SeatRx,
        Self::SeatRy,
        Self::SeatRz,
        Self::BackX,
        Self::BackY,
        Self::BackZ,
        Self::FeetX,
        Self::FeetY,
        Self::FeetZ,
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::SeatX => "seat_x",
            Self::SeatY => "seat_y",
            Self::SeatZ => "seat_z",
            Self::SeatRx => "seat_rx",
            Self::SeatRy => "seat_ry",
            Self::SeatRz => "seat_rz",
            Self::BackX => "back_x",
            Self::BackY => "back_y",
            Self::BackZ => "back_z",
            Self::FeetX => "feet_x",
            Self::FeetY => "feet_y",
            Self::FeetZ => "feet_z",
        }
    }

    /// The comfort weighting ISO 2631-1 prescribes for the axis.
    pub(crate) fn weighting(self) -> Weighting {
        match self {
            Self::SeatX | Self::SeatY | Self::BackY | Self::BackZ => Weighting::Wd,
            Self::SeatZ | Self::FeetX | Self::FeetY | Self::FeetZ => Weighting::Wk,
            Self::SeatRx | Self::SeatRy | Self::SeatRz => Weighting::We,
            Self::BackX => Weighting::Wc,
        }
    }

    /// The comfort axis factor k of ISO 2631-1 §8.2.
    pub(crate) fn comfort_factor(self) -> f64 {
        match self {
            Self::SeatX | Self::SeatY | Self::SeatZ => 1.0,
            Self::SeatRx => 0.63,
            Self::SeatRy => 0.40,
            Self::SeatRz => 0.20,
            Self::BackX => 0.80,
            Self::BackY => 0.50,
            Self::BackZ => 0.40,
            Self::FeetX | Self::FeetY => 0.25,
            Self::FeetZ => 0.40,
        }
    }

    /// The axes the paper weights by Wf for motion sickness (Section 2.3, factors 1).
    pub(crate) fn in_motion_sickness(self) -> bool {
        matches!(self, Self::SeatZ | Self::BackZ | Self::FeetZ | Self::SeatRx | Self::SeatRy)
    }
}

impl fmt::Display for IsoAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for IsoAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        Self::ALL.into_iter().find(|a| a.name() == s.trim()).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|a| a.name()).collect();
            Error::input(format!("unknown ISO axis `{s}` (expected one of {})", names.join(", ")))
        })
    }
}

/// The measurement points of ISO 2631-1 §8.2 (the seat's rotational axes count as a point).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum MeasurementPoint {
    Seat,
    SeatRotational,
    Back,
    Feet,
}

impl MeasurementPoint {
    pub(crate) const ALL: [MeasurementPoint; 4] = [Self::Seat, Self::SeatRotational, Self::Back, Self::Feet];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Seat => "seat",
            Self::SeatRotational => "seat_rot",
            Self::Back => "back",
            Self::Feet => "feet",
        }
    }
}

impl IsoAxis {
    pub(crate) fn point(self) -> MeasurementPoint {
        match self {
            Self::SeatX | Self::SeatY | Self::SeatZ => MeasurementPoint::Seat,
            Self::SeatRx | Self::SeatRy | Self::SeatRz => MeasurementPoint::SeatRotational,
            Self::BackX | Self::BackY | Self::BackZ => MeasurementPoint::Back,
            Self::FeetX | Self::FeetY | Self::FeetZ => MeasurementPoint::Feet,
        }
    }
}

/// Point vibration total values (ISO 2631-1 §8.2): root-sum-of-squares of k·a_w,rms over the
/// axes of each point present.
pub(crate) fn point_vibration_total_values(weighted_rms: &[(IsoAxis, f64)]) -> Vec<(MeasurementPoint, f64)> {
    MeasurementPoint::ALL
        .into_iter()
        .filter_map(|p| {
            let axes: Vec<(IsoAxis, f64)> = weighted_rms.iter().copied().filter(|(a, _)| a.point() == p).collect();
            (!axes.is_empty()).then(|| (p, ovtv(&axes)))
        })
        .collect()
}

/// Overall vibration total value: root-sum-of-squares of k·a_w,rms over the given axes.
pub(crate) fn ovtv(weighted_rms: &[(IsoAxis, f64)]) -> f64 {
    weighted_rms.iter().map(|(axis, rms)| (axis.comfort_factor() * rms).powi(2)).sum::<f64>().sqrt()
}

/// The comfort levels of the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum ComfortLevel {
    Comfortable,
    ALittleUncomfortable,
    RelativelyUncomfortable,
    Uncomfortable,
    VeryUncomfortable,
    ExtremelyUncomfortable,
}

/// Upper OVTV limits (m/s²) of the first five levels of Table 1.
pub(crate) const COMFORT_THRESHOLDS_M_S2: [f64; 5] = [0.315, 0.580, 0.920, 1.460, 2.250];

impl ComfortLevel {
    pub(crate) const ALL: [ComfortLevel; 6] = [
        Self::Comfortable,
        Self::ALittleUncomfortable,
        Self::RelativelyUncomfortable,
        Self::Uncomfortable,
        Self::VeryUncomfortable,
        Self::ExtremelyUncomfortable,
    ];

    /// The level of an OVTV (m/s²); a value on a boundary belongs to the level above.
    pub(crate) fn of(ovtv_m_s2: f64) -> Self {
        let index = COMFORT_THRESHOLDS_M_S2.iter().filter(|&&t| ovtv_m_s2 >= t).count();
        Self::ALL[index]
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Comfortable => "comfortable",
            Self::ALittleUncomfortable => "a_little_uncomfortable",
            Self::RelativelyUncomfortable => "relatively_uncomfortable",
            Self::Uncomfortable => "uncomfortable",
            Self::VeryUncomfortable => "very_uncomfortable",
            Self::ExtremelyUncomfortable => "extremely_uncomfortable",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comfort_levels_follow_table_1() {
        assert_eq!(ComfortLevel::of(0.1), ComfortLevel::Comfortable);
        assert_eq!(ComfortLevel::of(0.315), ComfortLevel::ALittleUncomfortable);
        assert_eq!(ComfortLevel::of(0.7), ComfortLevel::RelativelyUncomfortable);
        assert_eq!(ComfortLevel::of(1.0), ComfortLevel::Uncomfortable);
        assert_eq!(ComfortLevel::of(2.0), ComfortLevel::VeryUncomfortable);
        assert_eq!(ComfortLevel::of(3.0), ComfortLevel::ExtremelyUncomfortable);
    }

    #[test]
    fn ovtv_is_the_weighted_root_sum_of_squares() {
        let v = ovtv(&[(IsoAxis::SeatZ, 0.3), (IsoAxis::BackX, 0.5), (IsoAxis::FeetZ, 1.0)]);
        let want = (0.09f64 + 0.16 + 0.16).sqrt();
        assert!((v - want).abs() < 1e-12);
        let points =
            point_vibration_total_values(&[(IsoAxis::SeatZ, 0.3), (IsoAxis::SeatX, 0.4), (IsoAxis::FeetZ, 1.0)]);
        assert_eq!(points, vec![(MeasurementPoint::Seat, 0.5), (MeasurementPoint::Feet, 0.4)]);
        // OVTV is the root-sum-of-squares of the point values.
        let all = [(IsoAxis::SeatZ, 0.3), (IsoAxis::SeatRx, 0.2), (IsoAxis::BackX, 0.5), (IsoAxis::FeetY, 0.7)];
        let from_points = point_vibration_total_values(&all).iter().map(|(_, v)| v * v).sum::<f64>().sqrt();
        assert!((from_points - ovtv(&all)).abs() < 1e-12);
    }
}
