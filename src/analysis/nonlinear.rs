//! Where the linear model stops, in `analyze`: the same rides with the default forces (tyres
//! that leave the road, bump stops) and with the linear model's (`[[sweep]] tyre_contact =
//! "linear"`, `bump_stops = false`), side by side per series and speed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use arrow_array::RecordBatch;
use serde::Serialize;

use super::holding::axle_columns;
use crate::error::Result;
use crate::metrics::holding::AXLES;
use crate::output::columns as column;
use crate::output::table::{column_f64, Table, Values};
use crate::scenario::SpeedKey;

/// The metrics a shock changes most, compared between the two models.
pub(crate) const EFFECT_METRICS: [&str; 5] =
    ["vdv_seat_z_m_s175", "crest_factor_seat_z", "sd_mpa", "dz_m_s2", column::AW_SEAT_Z];

/// The label [`super::series::RideSeries`] gives the linear model's rides.
pub(crate) const LINEAR_FORCES: &str = "linear tyres, no stops";

/// One series and speed: the means over the rides both models drove.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct EffectGroup {
    /// The series without the model (class, profile, events).
    pub(crate) series: String,
    pub(crate) speed_kmh: f64,
    /// Pairs of rides (the same road, speed, length and seed on both models).
    pub(crate) rides: usize,
    /// With the default forces: the share of time a wheel flies and a suspension is past a stop.
    pub(crate) lift_off_fraction: [f64; 2],
    pub(crate) bump_stop_fraction: [f64; 2],
    /// The linear model's share of time with a tensile tyre.
    pub(crate) tensile_fraction_linear: [f64; 2],
    /// Per [`EFFECT_METRICS`]: (default forces, linear model).
    pub(crate) metrics: Vec<(String, f64, f64)>,
}

/// A per-axle value of a group.
type AxleValues = fn(&EffectGroup) -> [f64; 2];

/// The comparison, where a dataset holds both models.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct LinearModelEffect {
    pub(crate) groups: Vec<EffectGroup>,
}

impl LinearModelEffect {
    /// From the scenarios table: `labels` each ride's series, `forces` its departure from the
    /// default forces ([`super::series::RideSeries`]), `keys` what else makes two rides the same
    /// (speed, length, seed, factors). None where the dataset holds no pair.
    pub(crate) fn of(
        sc: &[RecordBatch],
        labels: &[String],
        forces: &[Option<String>],
        keys: &[Vec<f64>],
    ) -> Result<Option<Self>> {
        if forces.is_empty() {
            return Ok(None);
        }
        let speeds = column_f64(sc, column::SPEED_KMH)?;
        let lift_off = axle_columns(sc, "lift_off_fraction", "")?;
        let bump_stop = axle_columns(sc, "bump_stop_fraction", "")?;
        let metrics: Vec<Vec<f64>> = EFFECT_METRICS.iter().map(|m| column_f64(sc, m)).collect::<Result<_>>()?;
        let series = |i: usize| match &forces[i] {
            Some(f) => labels[i].trim_end_matches(&format!(" · {f}")).to_string(),
            None => labels[i].clone(),
        };
        let key = |i: usize| (series(i), keys[i].iter().map(|v| v.to_bits()).collect::<Vec<u64>>());
        let linear: BTreeMap<_, usize> =
            (0..labels.len()).filter(|&i| forces[i].as_deref() == Some(LINEAR_FORCES)).map(|i| (key(i), i)).collect();
        let mut groups: BTreeMap<(String, SpeedKey), Vec<(usize, usize)>> = BTreeMap::new();
        for i in (0..labels.len()).filter(|&i| forces[i].is_none()) {
            if let Some(&j) = linear.get(&key(i)) {
                groups.entry((series(i), SpeedKey::of(speeds[i]))).or_default().push((i, j));
            }
        }
        if groups.is_empty() {
            return Ok(None);
        }
        let mean = |pairs: &[(usize, usize)], f: &dyn Fn(&(usize, usize)) -> f64| {
            pairs.iter().map(f).sum::<f64>() / pairs.len() as f64
        };
        let groups = groups
            .into_iter()
            .map(|((series, speed), pairs)| EffectGroup {
                series,
                speed_kmh: speed.speed_kmh(),
                rides: pairs.len(),
                lift_off_fraction: [0, 1].map(|a| mean(&pairs, &|p| lift_off[a][p.0])),
                bump_stop_fraction: [0, 1].map(|a| mean(&pairs, &|p| bump_stop[a][p.0])),
                tensile_fraction_linear: [0, 1].map(|a| mean(&pairs, &|p| lift_off[a][p.1])),
                metrics: EFFECT_METRICS
                    .iter()
                    .zip(&metrics)
                    .map(|(m, col)| (m.to_string(), mean(&pairs, &|p| col[p.0]), mean(&pairs, &|p| col[p.1])))
                    .collect(),
            })
            .collect();
        Ok(Some(LinearModelEffect { groups }))
    }

    /// `analysis/linear_model_effect.parquet`: per series and speed, flight and stops, and each
    /// metric with the default forces, on the linear model, and their ratio.
    pub(crate) fn table(&self) -> Table {
        let g = &self.groups;
        let mut t = Table::default();
        t.push("series", Values::Category(g.iter().map(|x| x.series.clone()).collect()));
        t.push(column::SPEED_KMH, Values::Float(g.iter().map(|x| Some(x.speed_kmh)).collect()));
        t.push("rides", Values::Int(g.iter().map(|x| x.rides as i64).collect()));
        let per_axle: [(&str, AxleValues); 3] = [
            ("lift_off_fraction", |x| x.lift_off_fraction),
            ("bump_stop_fraction", |x| x.bump_stop_fraction),
            ("tensile_fraction_linear", |x| x.tensile_fraction_linear),
        ];
        for (name, f) in per_axle {
            for (a, axle) in AXLES.iter().enumerate() {
                t.push(format!("{name}_{axle}"), Values::Float(g.iter().map(|x| Some(f(x)[a])).collect()));
            }
        }
        for (k, metric) in EFFECT_METRICS.iter().enumerate() {
            let column = |f: fn(&(String, f64, f64)) -> f64| {
                Values::Float(g.iter().map(|x| Some(f(&x.metrics[k])).filter(|v| v.is_finite())).collect())
            };
            t.push(metric.to_string(), column(|m| m.1));
            t.push(format!("{metric}_linear"), column(|m| m.2));
            t.push(format!("{metric}_ratio"), column(|m| m.1 / m.2));
        }
        t
    }

    /// The printed part of `analyze`'s summary.
    pub(crate) fn summary(&self, s: &mut String) {
        writeln!(
            s,
            "\nAgainst the linear model (the same rides with linear tyres and no stops): the share of time a \
             rear wheel flies and a suspension is in its stops, and the ratio of seat VDV, crest factor and \
             spinal dose S_d with the default forces to the linear model's:"
        )
        .ok();
        for g in &self.groups {
            let ratio = |k: usize| g.metrics[k].1 / g.metrics[k].2;
            writeln!(
                s,
                "  {} at {} km/h: flight {:.2} % (linear tyre tensile {:.2} %), stops {:.2} %; VDV ×{:.3}, crest ×{:.3}, S_d ×{:.3}",
                g.series,
                g.speed_kmh,
                100.0 * g.lift_off_fraction[1],
                100.0 * g.tensile_fraction_linear[1],
                100.0 * g.bump_stop_fraction[0].max(g.bump_stop_fraction[1]),
                ratio(0),
                ratio(1),
                ratio(2)
            )
            .ok();
        }
    }
}
