//! Discrete road events superposed on the random road (or on a flat one): speed bumps, a
//! circular-arc hump across the lane, and potholes, a flat-bottomed dip with vertical edges
//! in one or both wheel tracks. An event's elevation is given along the ride, from where the
//! front axle stands when measurement starts; the road module turns it into wheel inputs
//! through the same contact as the random road (the footprint averages it over the contact
//! patch, the point contact reads it under the wheel centre).

use std::fmt;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// What a `[road] events` entry gives, as written (checked by [`RoadEventSpec::check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RoadEventSpec {
    pub(crate) kind: EventKind,
    /// A bump's height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) height_m: Option<f64>,
    /// A pothole's depth (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) depth_m: Option<f64>,
    /// Length along the road (m): a bump's chord, a pothole's opening.
    pub(crate) length_m: f64,
    /// Events every this many metres, the first one this far into the ride ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) every_m: Option<f64>,
    /// ... or at these distances into the ride (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) at_m: Option<Vec<f64>>,
    /// The wheel tracks a pothole lies in (a bump spans the lane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) side: Option<Side>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum EventKind {
    Bump,
    Pothole,
}

/// Which wheel tracks a pothole lies in; the right track is the one at positive lateral y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Side {
    Left,
    Right,
    Both,
}

impl Side {
    fn covers(self, right_track: bool) -> bool {
        match self {
            Side::Both => true,
            Side::Right => right_track,
            Side::Left => !right_track,
        }
    }
}

/// The cross-section of one event along the road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Shape {
    /// A circular arc of chord `length_m` rising `height_m` at its middle, across the lane.
    Bump { height_m: f64, radius_m: f64 },
    /// A dip `depth_m` deep over its whole opening, in the tracks of `side`.
    Pothole { depth_m: f64, side: Side },
}

/// Where along the ride an event's start lies (m from the ride's start).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Placement {
    /// At `every_m`, 2·`every_m`, …
    Every(f64),
    /// At each listed distance, ascending.
    At(Vec<f64>),
}

/// One checked event.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RoadEvent {
    pub(crate) shape: Shape,
    pub(crate) length_m: f64,
    pub(crate) placement: Placement,
}

/// The events of a sweep's roads and a short label naming them (the scenario key's and the
/// `road_events` column's).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadEvents {
    pub(crate) events: Vec<RoadEvent>,
    pub(crate) label: String,
}

impl RoadEventSpec {
    /// The checked event; `at` names the entry in errors (`FILE: road.events[1]`).
    pub(crate) fn check(&self, at: &str) -> Result<RoadEvent> {
        let positive = |key: &str, v: Option<f64>| -> Result<f64> {
            match v {
                Some(v) if v.is_finite() && v > 0.0 => Ok(v),
                Some(v) => Err(Error::input(format!("{at}.{key} = {v}: expected a positive length in metres"))),
                None => Err(Error::input(format!("{at}: a {} needs `{key}`", self.kind.name()))),
            }
        };
        let refuse = |key: &str, given: bool| -> Result<()> {
            match given {
                true => Err(Error::input(format!("{at}.{key}: does not apply to a {}", self.kind.name()))),
                false => Ok(()),
            }
        };
        let length_m = positive("length_m", Some(self.length_m))?;
        let shape = match self.kind {
            EventKind::Bump => {
                refuse("depth_m", self.depth_m.is_some())?;
                refuse("side", self.side.is_some())?;
                let height_m = positive("height_m", self.height_m)?;
                if height_m >= 0.5 * length_m {
                    return Err(Error::input(format!(
                        "{at}.height_m = {height_m}: a circular-arc bump is lower than half its length_m ({length_m})"
                    )));
                }
                let half = 0.5 * length_m;
                Shape::Bump { height_m, radius_m: (half * half + height_m * height_m) / (2.0 * height_m) }
            }
            EventKind::Pothole => {
                refuse("height_m", self.height_m.is_some())?;
                Shape::Pothole { depth_m: positive("depth_m", self.depth_m)?, side: self.side.unwrap_or(Side::Both) }
            }
        };
        let placement = match (&self.every_m, &self.at_m) {
            (Some(every), None) => {
                let every = positive("every_m", Some(*every))?;
                if every <= length_m {
                    return Err(Error::input(format!(
                        "{at}.every_m = {every}: expected more than the event's length_m ({length_m}) so that events \
                         do not overlap"
                    )));
                }
                Placement::Every(every)
            }
            (None, Some(list)) => {
                if list.is_empty() {
                    return Err(Error::input(format!("{at}.at_m: expected at least one distance")));
                }
                if let Some((i, x)) = list.iter().enumerate().find(|(_, x)| !(x.is_finite() && **x >= 0.0)) {
                    return Err(Error::input(format!("{at}.at_m[{i}] = {x}: expected a distance >= 0 m")));
                }
                let mut sorted = list.clone();
                sorted.sort_by(f64::total_cmp);
                if let Some(w) = sorted.windows(2).find(|w| w[1] - w[0] < length_m) {
                    return Err(Error::input(format!(
                        "{at}.at_m: events at {} m and {} m overlap (length_m = {length_m}): give each place once, \
                         at least length_m apart",
                        w[0], w[1]
                    )));
                }
                Placement::At(sorted)
            }
            (Some(_), Some(_)) => return Err(Error::input(format!("{at}: give `every_m` or `at_m`, not both"))),
            (None, None) => return Err(Error::input(format!("{at}: give `every_m` or `at_m`"))),
        };
        Ok(RoadEvent { shape, length_m, placement })
    }
}

impl EventKind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            EventKind::Bump => "bump",
            EventKind::Pothole => "pothole",
        }
    }
}

impl RoadEvents {
    /// The checked events of `specs` (None when there are none); `at` names the list in errors.
    pub(crate) fn check(specs: &[RoadEventSpec], at: &str) -> Result<Option<Arc<RoadEvents>>> {
        if specs.is_empty() {
            return Ok(None);
        }
        let events =
            specs.iter().enumerate().map(|(i, s)| s.check(&format!("{at}[{i}]"))).collect::<Result<Vec<_>>>()?;
        let label = events.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(" + ");
        Ok(Some(Arc::new(RoadEvents { events, label })))
    }

    /// Elevation (m) at `x_m` along the ride of a wheel track on the right (`right_track`) or
    /// the left side of the lane; 0 where no event lies.
    pub(crate) fn elevation_m(&self, x_m: f64, right_track: bool) -> f64 {
        self.events.iter().map(|e| e.elevation_m(x_m, right_track)).sum()
    }

    /// Whether no event reaches into [from_m, to_m] (the stretch is flat).
    pub(crate) fn none_within(&self, from_m: f64, to_m: f64) -> bool {
        self.events.iter().all(|e| e.starts_within(from_m - e.length_m, to_m).is_none())
    }
}

impl RoadEvent {
    /// The elevation `u_m` into the event (0 ≤ u < length) on the given side.
    fn profile_m(&self, u_m: f64, right_track: bool) -> f64 {
        match self.shape {
            Shape::Bump { height_m, radius_m } => {
                let from_middle = u_m - 0.5 * self.length_m;
                (radius_m * radius_m - from_middle * from_middle).sqrt() - (radius_m - height_m)
            }
            Shape::Pothole { depth_m, side } => match side.covers(right_track) {
                true => -depth_m,
                false => 0.0,
            },
        }
    }

    /// The start of an event that begins inside [from_m, to_m], if any (the first).
    fn starts_within(&self, from_m: f64, to_m: f64) -> Option<f64> {
        match &self.placement {
            Placement::Every(every) => {
                let k = (from_m / every).ceil().max(1.0);
                let start = k * every;
                (start <= to_m).then_some(start)
            }
            Placement::At(list) => list.iter().copied().find(|&s| (from_m..=to_m).contains(&s)),
        }
    }

    fn elevation_m(&self, x_m: f64, right_track: bool) -> f64 {
        // Events of one entry never overlap (every_m > length_m); listed ones may, and add.
        let every_start;
        let starts: &[f64] = match &self.placement {
            Placement::Every(_) => {
                every_start = self.starts_within(x_m - self.length_m, x_m);
                every_start.as_slice()
            }
            Placement::At(list) => list,
        };
        starts
            .iter()
            .filter(|&&s| (0.0..self.length_m).contains(&(x_m - s)))
            .map(|&s| self.profile_m(x_m - s, right_track))
            .sum()
    }
}

impl fmt::Display for RoadEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.shape {
            Shape::Bump { height_m, .. } => write!(f, "bump {height_m}x{} m", self.length_m)?,
            Shape::Pothole { depth_m, side } => {
                let side = match side {
                    Side::Both => "",
                    Side::Left => " left",
                    Side::Right => " right",
                };
                write!(f, "pothole{side} {depth_m}x{} m", self.length_m)?
            }
        }
        match &self.placement {
            Placement::Every(every) => write!(f, " every {every} m"),
            Placement::At(list) => {
                let list: Vec<String> = list.iter().map(|x| x.to_string()).collect();
                write!(f, " at {} m", list.join(","))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> RoadEventSpec {
        toml::from_str(text).unwrap()
    }

    /// The arc rises from 0 at both ends to the height at the middle, on the circle through
    /// those three points; a pothole is its depth below the road in its tracks only.
    #[test]
    fn shapes_follow_their_geometry() {
        let bump = spec("kind = 'bump'\nheight_m = 0.075\nlength_m = 3.7\nevery_m = 250").check("b").unwrap();
        let events = RoadEvents { label: bump.to_string(), events: vec![bump] };
        assert_eq!(events.label, "bump 0.075x3.7 m every 250 m");
        for k in [1.0, 2.0, 7.0] {
            let start = 250.0 * k;
            assert!(events.elevation_m(start, true).abs() < 1e-12);
            assert!((events.elevation_m(start + 1.85, false) - 0.075).abs() < 1e-12);
            // A point a quarter along: its distance to the circle's centre is the radius.
            let r = (1.85f64.powi(2) + 0.075f64.powi(2)) / 0.15;
            let y = events.elevation_m(start + 0.925, true);
            assert!(((0.925f64.powi(2) + (y + r - 0.075).powi(2)).sqrt() - r).abs() < 1e-12);
            assert!(events.elevation_m(start + 3.7, true).abs() < 1e-12);
            assert_eq!(events.elevation_m(start - 1e-9, true), 0.0);
        }
        assert_eq!(events.elevation_m(1.85, true), 0.0, "the first bump is at every_m, not at 0");
        assert!(events.none_within(3.8, 249.9) && !events.none_within(3.8, 250.1) && !events.none_within(253.6, 300.0));

        let hole = spec("kind = 'pothole'\ndepth_m = 0.05\nlength_m = 0.6\nat_m = [400, 10]\nside = 'right'")
            .check("p")
            .unwrap();
        let events = RoadEvents { label: hole.to_string(), events: vec![hole] };
        assert_eq!(events.label, "pothole right 0.05x0.6 m at 10,400 m");
        assert_eq!(events.elevation_m(400.3, true), -0.05);
        assert_eq!(events.elevation_m(10.0, true), -0.05);
        assert_eq!(events.elevation_m(400.3, false), 0.0);
        assert_eq!(events.elevation_m(400.6, true), 0.0);
    }

    #[test]
    fn bad_events_name_their_key() {
        let error = |text: &str| spec(text).check("f: road.events[0]").unwrap_err().message;
        assert!(
            error("kind = 'bump'\nlength_m = 3\nevery_m = 9").contains("f: road.events[0]: a bump needs `height_m`")
        );
        assert!(error("kind = 'bump'\nheight_m = 0.1\nlength_m = 3\nevery_m = 2").contains("every_m = 2"));
        assert!(error("kind = 'bump'\nheight_m = 2\nlength_m = 3\nat_m = [1]").contains("height_m = 2"));
        assert!(error("kind = 'bump'\nheight_m = 0.05\nlength_m = 3\nat_m = [100, 40, 100]")
            .contains("events at 100 m and 100 m overlap"));
        assert!(error("kind = 'bump'\nheight_m = 0.05\nlength_m = 3\nat_m = [10, 12]").contains("at 10 m and 12 m"));
        assert!(error("kind = 'pothole'\ndepth_m = 0.1\nlength_m = 1").contains("give `every_m` or `at_m`"));
        assert!(error("kind = 'pothole'\ndepth_m = -1\nlength_m = 1\nat_m = [3]").contains("depth_m = -1"));
        assert!(error("kind = 'bump'\nheight_m = 0.1\nlength_m = 3\nat_m = [1]\nside = 'left'").contains("side"));
        assert!(toml::from_str::<RoadEventSpec>("kind = 'ramp'\nlength_m = 1").is_err());
    }
}
