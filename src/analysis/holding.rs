//! Road holding in `analyze`: per class and speed, how much the tyre loads vary and how often
//! a scenario leaves the linear model (a tyre that would pull on the road, a travel past the
//! stops), and the speed at which each class's tyre-load ratio passes the road-holding
//! guideline.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use arrow_array::RecordBatch;
use serde::Serialize;

use super::stats::speed_crossing;
use crate::error::Result;
use crate::metrics::holding::{AXLES, LINEAR_MODEL_LIMIT, TYRE_LOAD_RATIO_GUIDELINE};
use crate::output::columns as column;
use crate::output::table::{column_f64, Metadata, Table, Values};
use crate::scenario::{Method, SpeedKey};

/// One class and speed, the mean over its rides (the worse wheel of each axle).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct HoldingGroup {
    pub(crate) roughness_class: String,
    pub(crate) speed_kmh: f64,
    pub(crate) rides: usize,
    pub(crate) tyre_load_rms_ratio: [f64; 2],
    pub(crate) suspension_travel_rms_m: [f64; 2],
    /// The time path's fraction of time without contact force, or the spectral path's
    /// Gaussian probability of a tensile tyre force.
    pub(crate) lift_off: [f64; 2],
    /// The time path's fraction of time past a stop, or the spectral path's Gaussian
    /// probability of a travel past the stops (NaN in datasets written before the stops).
    pub(crate) bump_stop: [f64; 2],
}

impl HoldingGroup {
    /// Whether the linear model holds: no lift-off or bump-stop value above
    /// [`LINEAR_MODEL_LIMIT`].
    pub(crate) fn linear_model_holds(&self) -> bool {
        self.lift_off.iter().chain(&self.bump_stop).all(|v| v.is_nan() || *v <= LINEAR_MODEL_LIMIT)
    }
}

/// The speed at which a class's mean tyre-load ratio on one axle reaches the guideline.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct HoldingSpeed {
    pub(crate) roughness_class: String,
    pub(crate) axle: &'static str,
    pub(crate) speed_kmh: Option<f64>,
    pub(crate) note: String,
}

/// What `analyze` says of road holding.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct RoadHoldingAnalysis {
    pub(crate) groups: Vec<HoldingGroup>,
    pub(crate) critical_speeds: Vec<HoldingSpeed>,
    /// The scenarios columns (before `_front`/`_rear`) the lift-off and bump-stop means are
    /// of: the time path's fractions or the spectral path's probabilities.
    pub(crate) lift_off_column: &'static str,
    pub(crate) bump_stop_column: &'static str,
}

/// A per-axle column of the road-holding table: name, unit suffix, and its values.
type AxleColumn = (&'static str, &'static str, fn(&HoldingGroup) -> [f64; 2]);

/// The axle columns of metric `name` (`_front`/`_rear` before the unit suffix `unit`).
pub(crate) fn axle_columns(sc: &[RecordBatch], name: &str, unit: &str) -> Result<[Vec<f64>; 2]> {
    Ok([column_f64(sc, &format!("{name}_front{unit}"))?, column_f64(sc, &format!("{name}_rear{unit}"))?])
}

impl RoadHoldingAnalysis {
    /// From the scenarios table; `classes` and `speeds` its rows' series label and speed.
    pub(crate) fn of(sc: &[RecordBatch], classes: &[String], speeds: &[f64], method: Method) -> Result<Self> {
        let ratio = axle_columns(sc, "tyre_load_rms_ratio", "")?;
        let travel = axle_columns(sc, "suspension_travel_rms", "_m")?;
        let spectral = method == Method::Spectral;
        let lift_off_column = if spectral { "lift_off_probability" } else { "lift_off_fraction" };
        let lift_off = axle_columns(sc, lift_off_column, "")?;
        // The time path's count (datasets written before it: NaN from the spectral column).
        let has_fraction = sc.first().is_some_and(|b| b.column_by_name("bump_stop_fraction_front").is_some());
        let bump_stop_column = if spectral || !has_fraction { "bump_stop_probability" } else { "bump_stop_fraction" };
        let bump_stop = axle_columns(sc, bump_stop_column, "")?;
        let mut by_group: BTreeMap<(String, SpeedKey), Vec<usize>> = BTreeMap::new();
        for i in (0..classes.len()).filter(|&i| ratio[0][i].is_finite()) {
            by_group.entry((classes[i].clone(), SpeedKey::of(speeds[i]))).or_default().push(i);
        }
        let mean = |col: &[Vec<f64>; 2], rows: &[usize]| -> [f64; 2] {
            [0, 1].map(|a| rows.iter().map(|&i| col[a][i]).sum::<f64>() / rows.len() as f64)
        };
        let groups: Vec<HoldingGroup> = by_group
            .into_iter()
            .map(|((class, speed), rows)| HoldingGroup {
                roughness_class: class,
                speed_kmh: speed.speed_kmh(),
                rides: rows.len(),
                tyre_load_rms_ratio: mean(&ratio, &rows),
                suspension_travel_rms_m: mean(&travel, &rows),
                lift_off: mean(&lift_off, &rows),
                bump_stop: mean(&bump_stop, &rows),
            })
            .collect();
        let mut critical_speeds = Vec::new();
        let mut class_names: Vec<&String> = groups.iter().map(|g| &g.roughness_class).collect();
        class_names.dedup();
        for class in class_names {
            let of_class: Vec<&HoldingGroup> = groups.iter().filter(|g| &g.roughness_class == class).collect();
            let xs: Vec<f64> = of_class.iter().map(|g| g.speed_kmh).collect();
            for (a, axle) in AXLES.iter().enumerate() {
                let ys: Vec<f64> = of_class.iter().map(|g| g.tyre_load_rms_ratio[a]).collect();
                let (speed, note) = speed_crossing(&xs, &ys, TYRE_LOAD_RATIO_GUIDELINE);
                critical_speeds.push(HoldingSpeed { roughness_class: class.clone(), axle, speed_kmh: speed, note });
            }
        }
        Ok(RoadHoldingAnalysis { groups, critical_speeds, lift_off_column, bump_stop_column })
    }

    /// `analysis/road_holding.parquet` (per class and speed) and
    /// `analysis/holding_critical_speeds.parquet`.
    pub(crate) fn tables(&self) -> [(&'static str, Table); 2] {
        let g = &self.groups;
        let finite = |v: f64| Some(v).filter(|x| x.is_finite());
        let mut t = Table::default();
        t.push(column::ROUGHNESS_CLASS, Values::Category(g.iter().map(|x| x.roughness_class.clone()).collect()));
        t.push(column::SPEED_KMH, Values::Float(g.iter().map(|x| Some(x.speed_kmh)).collect()));
        t.push("rides", Values::Int(g.iter().map(|x| x.rides as i64).collect()));
        let per_axle: [AxleColumn; 4] = [
            ("tyre_load_rms_ratio", "", |x| x.tyre_load_rms_ratio),
            ("suspension_travel_rms", "_m", |x| x.suspension_travel_rms_m),
            (self.lift_off_column, "", |x| x.lift_off),
            (self.bump_stop_column, "", |x| x.bump_stop),
        ];
        for (name, unit, f) in per_axle {
            for (a, axle) in AXLES.iter().enumerate() {
                t.push(format!("{name}_{axle}{unit}"), Values::Float(g.iter().map(|x| finite(f(x)[a])).collect()));
            }
        }
        t.push("linear_model_holds", Values::Bool(g.iter().map(|x| x.linear_model_holds()).collect()));
        let c = &self.critical_speeds;
        let mut s = Table::default();
        s.push(column::ROUGHNESS_CLASS, Values::Category(c.iter().map(|x| x.roughness_class.clone()).collect()));
        s.push("axle", Values::Category(c.iter().map(|x| x.axle.to_string()).collect()));
        s.push("tyre_load_rms_ratio", Values::Float(c.iter().map(|_| Some(TYRE_LOAD_RATIO_GUIDELINE)).collect()));
        s.push("critical_speed_kmh", Values::Float(c.iter().map(|x| x.speed_kmh).collect()));
        s.push("note", Values::Text(c.iter().map(|x| x.note.clone()).collect()));
        [("road_holding.parquet", t), ("holding_critical_speeds.parquet", s)]
    }

    /// The printed part of `analyze`'s summary.
    pub(crate) fn summary(&self, s: &mut String) {
        writeln!(
            s,
            "\nRoad holding (the worse wheel of each axle): the speed at which the RMS dynamic tyre load \
             reaches a third of the static load (the 3σ guideline: a Gaussian load then leaves the road 0.13 % \
             of the time):"
        )
        .ok();
        let width = self.critical_speeds.iter().map(|c| c.roughness_class.chars().count()).max().unwrap_or(0);
        for c in &self.critical_speeds {
            let speed = c.speed_kmh.map_or("-".to_string(), |v| format!("{v:.1} km/h"));
            writeln!(s, "  class {:<width$} {:<5} {:>12}  ({})", c.roughness_class, c.axle, speed, c.note).ok();
        }
        let outside: Vec<&HoldingGroup> = self.groups.iter().filter(|g| !g.linear_model_holds()).collect();
        if outside.is_empty() {
            writeln!(
                s,
                "The linear model holds for every class and speed: no lift-off or bump-stop probability or \
                 fraction above {LINEAR_MODEL_LIMIT:.0e}."
            )
            .ok();
            return;
        }
        writeln!(
            s,
            "Where the linear model does not hold (lift-off or bump-stop probability or fraction above \
             {LINEAR_MODEL_LIMIT:.0e}): its linear tyre pulls on the road, or its travel passes the stops, so its \
             metrics describe a car that cannot exist:"
        )
        .ok();
        for g in outside {
            let pct = |v: f64| if v.is_finite() { format!("{:.2} %", 100.0 * v) } else { "-".to_string() };
            writeln!(
                s,
                "  class {} at {} km/h: tyre-load ratio {:.2}/{:.2}, lift-off {}/{}, bump stops {}/{} (front/rear)",
                g.roughness_class,
                g.speed_kmh,
                g.tyre_load_rms_ratio[0],
                g.tyre_load_rms_ratio[1],
                pct(g.lift_off[0]),
                pct(g.lift_off[1]),
                pct(g.bump_stop[0]),
                pct(g.bump_stop[1])
            )
            .ok();
        }
    }
}

/// Write the road-holding tables to `dir`.
pub(crate) fn write_holding(dir: &std::path::Path, holding: &RoadHoldingAnalysis, meta: &Metadata) -> Result<()> {
    for (name, table) in holding.tables() {
        crate::output::table::write_table(&dir.join(name), &table, meta)?;
    }
    Ok(())
}
