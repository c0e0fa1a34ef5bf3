//! A sweep's design: its design points over the factors that apply to it (a rigid seat leaves
//! out those that set only a suspension seat's keys), and the parameters it starts from (its
//! own seat kind, if it names one).

use super::doe::{full_factorial, quantiles, saltelli, unit_latin_hypercube, SobolRole};
use super::factor::Factor;
use super::file::{Design, SweepSection};
use crate::error::{Error, Result};

/// A sweep's design points as factor values, each with its place in a `sobol` design.
fn unit_design(factors: &[Factor], sweep: &SweepSection) -> Vec<(Vec<f64>, Option<SobolRole>)> {
    let (samples, seed) = (sweep.samples.unwrap_or(1), sweep.design_seed.unwrap_or(0));
    match sweep.design {
        Design::Full => full_factorial(factors).into_iter().map(|v| (v, None)).collect(),
        Design::Lhs => unit_latin_hypercube(factors.len(), samples, seed)
            .into_iter()
            .map(|u| (quantiles(factors, &u), None))
            .collect(),
        Design::Sobol => saltelli(factors.len(), samples, seed, sweep.second_order.unwrap_or(false))
            .into_iter()
            .map(|(u, role)| (quantiles(factors, &u), Some(role)))
            .collect(),
    }
}

/// A sweep's design points over the factors that apply to it (`applies`, in factor order),
/// a factor that does not apply valued NaN (no value: null in the dataset). A sweep that no
/// factor applies to is one design point, its parameters as given.
pub(super) fn sweep_design(
    factors: &[Factor],
    applies: &[bool],
    sweep: &SweepSection,
    at_sweep: &str,
) -> Result<Vec<(Vec<f64>, Option<SobolRole>)>> {
    if applies.iter().all(|&a| a) {
        return Ok(unit_design(factors, sweep));
    }
    let active: Vec<Factor> = factors.iter().zip(applies).filter(|(_, &a)| a).map(|(f, _)| f.clone()).collect();
    let design = match (active.is_empty(), sweep.design) {
        (true, _) => vec![(Vec::new(), None)],
        (false, Design::Sobol) => {
            return Err(Error::input(format!(
                "{at_sweep}: a sobol design needs every factor, and its rigid seat leaves out the factors that set \
                 only seat.suspension.* keys (design their suspension seat in a sweep of its own)"
            )))
        }
        (false, _) => unit_design(&active, sweep),
    };
    let spread = |values: Vec<f64>| {
        let mut active = values.into_iter();
        applies
            .iter()
            .map(|&a| if a { active.next().expect("one value per active factor") } else { f64::NAN })
            .collect()
    };
    Ok(design.into_iter().map(|(values, sobol)| (spread(values), sobol)).collect())
}

/// `base` with the seat kind `sweep` asks for, if it asks for one.
pub(super) fn with_sweep_seat(base: &toml::Table, sweep: &SweepSection, at_sweep: &str) -> Result<toml::Table> {
    let mut table = base.clone();
    if let Some(kind) = sweep.seat {
        let seat = table.get_mut("seat").and_then(toml::Value::as_table_mut).ok_or_else(|| {
            Error::input(format!("{at_sweep}: seat = \"{}\" needs the parameters' [seat] table", kind.name()))
        })?;
        seat.insert("kind".into(), toml::Value::String(kind.name().into()));
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::model::seat::SeatKind;
    use crate::scenario::{Expansion, Scenarios};

    fn expand(text: &str) -> crate::error::Result<Expansion> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        Expansion::new(&Scenarios::parse(text, "test.toml", &dir)?, None)
    }

    const RIDES: &str = "classes = [\"C\"]\nspeeds_kmh = [60]\ndurations_s = [60]\nseeds = [1]\n";

    fn both_seats(suspension_design: &str, factors: &str) -> String {
        format!(
            "params = \"seat_params.toml\"\n[[sweep]]\nseat = \"rigid\"\n{RIDES}design = \"lhs\"\nsamples = 4\n\
             [[sweep]]\n{RIDES}{suspension_design}[factors]\n{factors}"
        )
    }

    /// The rigid seat's sweep is one design point on the same rides, its seat factors without
    /// a value; the suspension seat's sweep is its design.
    #[test]
    fn a_rigid_sweep_leaves_out_the_suspension_seats_factors() {
        let factors = "\"seat.suspension.stiffness\" = [4000, 12000]\n\"seat.suspension.damping\" = [200, 900]\n";
        let e = expand(&both_seats("design = \"lhs\"\nsamples = 5\n", factors)).unwrap();
        assert_eq!(e.design_points.len(), 1 + 5);
        let rigid = &e.design_points[0];
        assert_eq!(rigid.params.seat.kind, SeatKind::Rigid);
        assert!(rigid.values.iter().all(|v| v.is_nan()), "{:?}", rigid.values);
        let defaults = &rigid.params.seat.suspension;
        assert_eq!(defaults.stiffness, 7200.0, "the unused keys keep their base values");
        for p in &e.design_points[1..] {
            assert_eq!(p.params.seat.kind, SeatKind::Suspension);
            assert!(p.values.iter().all(|v| v.is_finite()));
            assert_eq!(p.params.seat.suspension.stiffness, p.values[0]);
        }
        assert_eq!(e.scenarios.len(), 6, "the same ride on both seats is no repeat");
    }

    /// A factor beside the seat's still applies to the rigid seat.
    #[test]
    fn a_rigid_sweep_keeps_the_other_factors() {
        let factors = "\"seat.suspension.damping\" = [200, 900]\n\"vehicle.suspension_damping_front\" = [1000, 1800]\n";
        let e = expand(&both_seats("design = \"lhs\"\nsamples = 3\n", factors)).unwrap();
        assert_eq!(e.design_points.len(), 4 + 3);
        for p in &e.design_points[..4] {
            assert!(p.values[0].is_nan() && p.values[1].is_finite());
            assert_eq!(p.params.vehicle.suspension_damping.of_wheel(0), p.values[1]);
        }
    }

    #[test]
    fn a_sobol_design_needs_every_factor() {
        let factors = "\"seat.suspension.damping\" = [200, 900]\n\"vehicle.suspension_damping_front\" = [1000, 1800]\n";
        let text = format!(
            "params = \"seat_params.toml\"\n[sweep]\nseat = \"rigid\"\n{RIDES}design = \"sobol\"\nsamples = 8\n\
             [factors]\n{factors}"
        );
        let e = expand(&text).unwrap_err();
        assert!(e.message.contains("test.toml: sweep 1: a sobol design needs every factor"), "{}", e.message);
    }
}
