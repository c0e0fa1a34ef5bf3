//! A sweep list: levels written out, or an inclusive range { from, to, step }.

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::ensure;
use crate::error::{Error, Result};

/// Largest number of scenarios one file may expand to (a typo guard, not a capacity limit).
pub(crate) const MAX_SCENARIOS: usize = 10_000_000;

/// A list of levels, or an inclusive range { from, to, step }.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub(crate) enum Levels {
    List(Vec<f64>),
    Range { from: f64, to: f64, step: f64 },
}

impl<'de> Deserialize<'de> for Levels {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        struct LevelsVisitor;
        impl<'de> Visitor<'de> for LevelsVisitor {
            type Value = Levels;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of numbers or a table { from = …, to = …, step = … }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Levels, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(Levels::List(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Levels, A::Error> {
                let (mut from, mut to, mut step) = (None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    let slot = match key.as_str() {
                        "from" => &mut from,
                        "to" => &mut to,
                        "step" => &mut step,
                        other => return Err(de::Error::unknown_field(other, &["from", "to", "step"])),
                    };
                    *slot = Some(map.next_value::<f64>()?);
                }
                match (from, to, step) {
                    (Some(from), Some(to), Some(step)) => Ok(Levels::Range { from, to, step }),
                    _ => Err(de::Error::custom("a range needs all of `from`, `to` and `step`")),
                }
            }
        }
        deserializer.deserialize_any(LevelsVisitor)
    }
}

impl Levels {
    /// The levels, checked: non-empty, finite, none repeated, a range with a positive step.
    pub(crate) fn values(&self, key: &str) -> Result<Vec<f64>> {
        let values = match *self {
            Levels::List(ref v) => {
                refuse_repeats(v, key)?;
                v.clone()
            }
            Levels::Range { from, to, step } => {
                ensure!(
                    from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from,
                    "{key} = {{ from = {from}, to = {to}, step = {step} }}: expected finite from <= to and step > 0"
                );
                let steps = (to - from) / step;
                if (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
                    return Err(Error::input(format!(
                        "{key} = {{ from = {from}, to = {to}, step = {step} }}: `to` is not `from` plus a whole number \
                         of steps (the last level would be {}); make `to` a level",
                        from + steps.floor() * step
                    )));
                }
                let n = steps.round() as usize + 1;
                if n > MAX_SCENARIOS {
                    return Err(Error::input(format!("{key}: the range has {n} levels, more than {MAX_SCENARIOS}")));
                }
                (0..n).map(|i| from + i as f64 * step).collect()
            }
        };
        if values.is_empty() {
            return Err(Error::input(format!("{key}: expected at least one value")));
        }
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::input(format!("{key}[{i}] = {v}: expected a finite number")));
        }
        Ok(values)
    }
}

/// Refuse a list that holds a value twice: the repeat would run the same rides again and weight
/// every statistic by them.
pub(crate) fn refuse_repeats<T: PartialEq + fmt::Display>(values: &[T], key: &str) -> Result<()> {
    for (j, v) in values.iter().enumerate() {
        if let Some(i) = values[..j].iter().position(|u| u == v) {
            return Err(Error::input(format!(
                "{key}[{j}] = {v} repeats item [{i}] of the list: give each value once (a repeat runs the same rides again and \
                 weights every statistic by them)"
            )));
        }
    }
    Ok(())
}
