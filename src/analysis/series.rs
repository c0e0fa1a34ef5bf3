//! What sets a ride's series apart in `analyze` and the report: its class and, where a dataset
//! holds more than one kind, its speed profile, road events, seat and forces.

use arrow_array::RecordBatch;

use crate::error::Result;
use crate::output::columns as column;
use crate::output::table::{column_bool, column_opt_str, column_str};

/// What sets a ride's series apart beside its speed: its class, its speed profile, its
/// road events and, in a dataset that holds both, its seat kind and the linear model beside the
/// default forces. A profile ride or an event ride is a series of its own ("B · urban", "C · bump
/// 0.075x3.7 m every 250 m", "C · rigid seat", "C · linear tyres, no stops"), not a point of its
/// class's constant-speed curve.
pub(crate) struct RideSeries {
    pub(crate) label: Vec<String>,
    /// Each ride's profile and events (empty for datasets written before them).
    pub(crate) profiles: Vec<Option<String>>,
    pub(crate) events: Vec<Option<String>>,
    /// Each ride's departure from the default forces ("linear tyres", "no stops"), where the
    /// dataset holds more than one kind (empty otherwise).
    pub(crate) forces: Vec<Option<String>>,
}

impl RideSeries {
    pub(crate) fn read(sc: &[RecordBatch]) -> Result<Self> {
        let optional = |name: &str| match sc.first().is_some_and(|b| b.column_by_name(name).is_some()) {
            true => column_opt_str(sc, name),
            false => Ok(Vec::new()),
        };
        let (profiles, events) = (optional("profile")?, optional("road_events")?);
        let forces = match sc.first().is_some_and(|b| b.column_by_name(column::BUMP_STOPS).is_some()) {
            true => forces_labels(&column_str(sc, column::TYRE_CONTACT)?, &column_bool(sc, column::BUMP_STOPS)?),
            false => Vec::new(),
        };
        let seats = match sc.first().is_some_and(|b| b.column_by_name(column::SEAT_KIND).is_some()) {
            true => seat_labels(&column_str(sc, column::SEAT_KIND)?),
            false => Vec::new(),
        };
        let mut label = column_str(sc, column::ROUGHNESS_CLASS)?;
        for extra in [&profiles, &events, &seats, &forces] {
            for (l, e) in label.iter_mut().zip(extra.iter()) {
                if let Some(e) = e {
                    *l = format!("{l} · {e}");
                }
            }
        }
        Ok(RideSeries { label, profiles, events, forces })
    }

    pub(crate) fn has_profiles(&self) -> bool {
        self.profiles.iter().any(Option::is_some)
    }
}

/// Each ride's seat ("rigid seat", "suspension seat"), where the rides sit on both kinds; none
/// otherwise.
fn seat_labels(kinds: &[String]) -> Vec<Option<String>> {
    match kinds.iter().any(|k| *k != kinds[0]) {
        true => kinds.iter().map(|k| Some(format!("{k} seat"))).collect(),
        false => Vec::new(),
    }
}

/// Each ride's departure from the default forces (unilateral tyres and stops), where the rides
/// do not all share one kind; none otherwise.
fn forces_labels(tyre_contact: &[String], bump_stops: &[bool]) -> Vec<Option<String>> {
    let kinds: std::collections::BTreeSet<(&String, &bool)> = tyre_contact.iter().zip(bump_stops).collect();
    if kinds.len() < 2 {
        return Vec::new();
    }
    tyre_contact
        .iter()
        .zip(bump_stops)
        .map(|(contact, &stops)| {
            let parts: Vec<&str> = [(contact == "linear", "linear tyres"), (!stops, "no stops")]
                .into_iter()
                .filter_map(|(departs, name)| departs.then_some(name))
                .collect();
            (!parts.is_empty()).then(|| parts.join(", "))
        })
        .collect()
}
