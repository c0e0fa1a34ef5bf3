//! A dataset's design points as a population: per (series, speed, ride) group, each
//! response's percentiles over the design points and, for a `sobol` design, its Sobol'
//! indices per factor. A design point's value is the mean over its road seeds (a seed is a
//! road realisation, not a factor).

use std::collections::BTreeMap;
use std::fmt::Write;

use arrow_array::RecordBatch;
use serde::Serialize;

use super::sobol::{sobol_indices, spread, Estimate, SaltelliResponses, SobolIndices, Spread};
use crate::error::{Error, Result};
use crate::output::columns as column;
use crate::output::table::{column_f64, column_opt_str, column_str, Table, Values};
use crate::output::text::{number, table as text_table};
use crate::scenario::SpeedKey;

/// The rides a group's statistics are over: one series, speed and ride length.
#[derive(Debug, Clone, PartialEq, PartialOrd, Serialize)]
pub(crate) struct RideGroup {
    /// The series label (class, profile, events, forces).
    pub(crate) series: String,
    pub(crate) speed_kmh: f64,
    pub(crate) ride_kind: String,
    pub(crate) duration_s: f64,
    pub(crate) distance_m: f64,
}

impl RideGroup {
    /// The length as the sweep gave it: a distance ride's metres, a duration ride's seconds.
    pub(crate) fn nominal_length(&self) -> f64 {
        match self.ride_kind.as_str() {
            "distance" => self.distance_m,
            _ => self.duration_s,
        }
    }

    pub(crate) fn name(&self) -> String {
        let length = match self.ride_kind.as_str() {
            "distance" => format!("{} m", number(self.distance_m, 6)),
            _ => format!("{} s", number(self.duration_s, 6)),
        };
        format!("{} at {} km/h, {length}", self.series, number(self.speed_kmh, 4))
    }
}

/// A response's Sobol' indices in one group.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct SobolResult {
    pub(crate) group: usize,
    pub(crate) metric: String,
    pub(crate) indices: SobolIndices,
}

/// A response's spread over the design points of one group.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct QuantileResult {
    pub(crate) group: usize,
    pub(crate) metric: String,
    pub(crate) spread: Spread,
}

#[derive(Debug, Clone, Default, Serialize)]
pub(crate) struct Population {
    pub(crate) groups: Vec<RideGroup>,
    /// The design's factors (parameter paths) in the order of the indices.
    pub(crate) factors: Vec<String>,
    pub(crate) sobol: Vec<SobolResult>,
    pub(crate) quantiles: Vec<QuantileResult>,
}

/// One row of `sobol.parquet`: S1 and ST of a factor, or S2 of a pair.
struct SobolRow {
    group: usize,
    metric: String,
    factor: String,
    other_factor: Option<String>,
    /// S1, ST, S2.
    estimates: [Option<Estimate>; 3],
    samples: usize,
}

/// A `sobol` design's row: sample j of a matrix (with factor i swapped in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum SobolSlot {
    A(usize),
    B(usize),
    AB(usize, usize),
    BA(usize, usize),
}

impl SobolSlot {
    fn sample(self) -> usize {
        match self {
            SobolSlot::A(j) | SobolSlot::B(j) | SobolSlot::AB(_, j) | SobolSlot::BA(_, j) => j,
        }
    }
}

/// A group's design points, each with its rows (one per road seed) and its place in a `sobol`
/// design: worked out once, shared by every metric.
struct GroupDesign {
    points: Vec<(i64, Vec<usize>)>,
    slots: Vec<Option<SobolSlot>>,
}

impl GroupDesign {
    /// The points of `members` (rows of one group), refusing two sobol designs in one group.
    fn new(members: &[usize], design_point: &[f64], slots: &[Option<SobolSlot>], group: &RideGroup) -> Result<Self> {
        let mut rows_of: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
        for &r in members {
            rows_of.entry(design_point[r] as i64).or_default().push(r);
        }
        let points: Vec<(i64, Vec<usize>)> = rows_of.into_iter().collect();
        let slots: Vec<Option<SobolSlot>> = points.iter().map(|(_, rows)| slots[rows[0]]).collect();
        let mut filled: BTreeMap<SobolSlot, i64> = BTreeMap::new();
        for ((point, _), slot) in points.iter().zip(&slots) {
            let Some(slot) = slot else { continue };
            if let Some(other) = filled.insert(*slot, *point) {
                return Err(Error::input(format!(
                    "{}: two sobol designs share its rides (design points {other} and {point} are both {slot:?}); \
                     give their sweeps different classes, speeds or rides",
                    group.name()
                )));
            }
        }
        Ok(GroupDesign { points, slots })
    }

    /// Each design point's mean of `values` over its seeds.
    fn means(&self, values: &[f64]) -> Vec<f64> {
        self.points.iter().map(|(_, rows)| rows.iter().map(|&r| values[r]).sum::<f64>() / rows.len() as f64).collect()
    }

    /// The points that sample the population independently: all but a `sobol` design's A_B^i
    /// and B_A^i rows, which repeat the coordinates of A and B.
    fn drawn(&self, means: &[f64]) -> Vec<f64> {
        let independent = |s: &Option<SobolSlot>| matches!(s, None | Some(SobolSlot::A(_) | SobolSlot::B(_)));
        means.iter().zip(&self.slots).filter(|(_, s)| independent(s)).map(|(m, _)| *m).collect()
    }

    /// The point means as Saltelli responses; None without `sobol` rows.
    fn saltelli(&self, means: &[f64], dim: usize) -> Option<SaltelliResponses> {
        let n = self.slots.iter().flatten().map(|s| s.sample() + 1).max()?;
        let second_order = self.slots.iter().flatten().any(|s| matches!(s, SobolSlot::BA(..)));
        let mut f = SaltelliResponses {
            a: vec![f64::NAN; n],
            b: vec![f64::NAN; n],
            ab: vec![vec![f64::NAN; n]; dim],
            ba: if second_order { vec![vec![f64::NAN; n]; dim] } else { Vec::new() },
        };
        for (slot, &value) in self.slots.iter().zip(means) {
            match *slot {
                Some(SobolSlot::A(j)) => f.a[j] = value,
                Some(SobolSlot::B(j)) => f.b[j] = value,
                Some(SobolSlot::AB(i, j)) => f.ab[i][j] = value,
                Some(SobolSlot::BA(i, j)) => f.ba[i][j] = value,
                None => {}
            }
        }
        Some(f)
    }
}

impl Population {
    /// The population statistics of the scenario rows `sc` (labels and speeds as `analyze`
    /// read them) for every response; empty without design factors.
    pub(crate) fn of(
        sc: &[RecordBatch],
        series: &[String],
        speeds_kmh: &[f64],
        factors: &[String],
        responses: &[(String, Vec<f64>)],
    ) -> Result<Self> {
        if factors.is_empty() || sc.first().is_none_or(|b| b.column_by_name(column::SOBOL_SAMPLE).is_none()) {
            return Ok(Population::default());
        }
        let (kind, duration, distance) = (
            column_str(sc, column::RIDE_KIND)?,
            column_f64(sc, column::DURATION_S)?,
            column_f64(sc, column::DISTANCE_M)?,
        );
        let design_point = column_f64(sc, column::DESIGN_POINT)?;
        let (sample, matrix, swapped) = (
            column_f64(sc, column::SOBOL_SAMPLE)?,
            column_opt_str(sc, column::SOBOL_MATRIX)?,
            column_opt_str(sc, column::SOBOL_FACTOR)?,
        );
        let mut groups: Vec<RideGroup> = Vec::new();
        let mut members: Vec<Vec<usize>> = Vec::new();
        let mut slots = Vec::with_capacity(series.len());
        for r in 0..series.len() {
            let group = RideGroup {
                series: series[r].clone(),
                speed_kmh: speeds_kmh[r],
                ride_kind: kind[r].clone(),
                duration_s: duration[r],
                distance_m: distance[r],
            };
            let same = |g: &RideGroup| {
                g.series == group.series
                    && SpeedKey::same(g.speed_kmh, group.speed_kmh)
                    && g.ride_kind == group.ride_kind
                    && g.nominal_length() == group.nominal_length()
            };
            let index = groups.iter().position(same).unwrap_or_else(|| {
                groups.push(group);
                members.push(Vec::new());
                groups.len() - 1
            });
            members[index].push(r);
            let slot = match matrix[r].as_deref() {
                None => None,
                Some(m) => {
                    let j = sample[r] as usize;
                    let factor = swapped[r].as_ref().and_then(|f| factors.iter().position(|p| p == f));
                    Some(match (m, factor) {
                        ("A", _) => SobolSlot::A(j),
                        ("B", _) => SobolSlot::B(j),
                        ("AB", Some(i)) => SobolSlot::AB(i, j),
                        ("BA", Some(i)) => SobolSlot::BA(i, j),
                        _ => {
                            return Err(Error::input(format!(
                                "{}: a sobol row names matrix {m} without a factor of the manifest",
                                groups[index].name()
                            )))
                        }
                    })
                }
            };
            slots.push(slot);
        }
        let mut population = Population { groups, factors: factors.to_vec(), ..Default::default() };
        for (g, group) in population.groups.iter().enumerate() {
            let design = GroupDesign::new(&members[g], &design_point, &slots, group)?;
            for (m, (metric, values)) in responses.iter().enumerate() {
                let means = design.means(values);
                if let Some(spread) = spread(&design.drawn(&means)) {
                    population.quantiles.push(QuantileResult { group: g, metric: metric.clone(), spread });
                }
                if let Some(f) = design.saltelli(&means, factors.len()) {
                    let seed = (g * responses.len() + m) as u64;
                    let indices = sobol_indices(&f, seed);
                    population.sobol.push(SobolResult { group: g, metric: metric.clone(), indices });
                }
            }
        }
        Ok(population)
    }

    /// `analysis/sobol.parquet`: a row per (group, metric, factor) with S1 and ST, and per
    /// factor pair with S2 (`other_factor` set) when the design sampled second order.
    pub(crate) fn sobol_table(&self) -> Table {
        let mut rows: Vec<SobolRow> = Vec::new();
        for r in &self.sobol {
            let row = |factor: usize, other: Option<usize>, s1, st, s2| SobolRow {
                group: r.group,
                metric: r.metric.clone(),
                factor: self.factors[factor].clone(),
                other_factor: other.map(|k| self.factors[k].clone()),
                estimates: [s1, st, s2],
                samples: r.indices.samples,
            };
            for i in 0..self.factors.len() {
                rows.push(row(i, None, Some(r.indices.first[i]), Some(r.indices.total[i]), None));
            }
            for &(i, k, s2) in &r.indices.second {
                rows.push(row(i, Some(k), None, None, Some(s2)));
            }
        }
        let mut t = self.group_columns(rows.iter().map(|r| r.group));
        t.push(column::METRIC, Values::Category(rows.iter().map(|r| r.metric.clone()).collect()));
        t.push("factor", Values::Category(rows.iter().map(|r| r.factor.clone()).collect()));
        t.push("other_factor", Values::NullableCategory(rows.iter().map(|r| r.other_factor.clone()).collect()));
        let finite = |v: f64| Some(v).filter(|v| v.is_finite());
        for (k, name) in ["s1", "st", "s2"].into_iter().enumerate() {
            t.push(name, Values::Float(rows.iter().map(|r| r.estimates[k].and_then(|e| finite(e.value))).collect()));
            t.push(
                format!("{name}_conf"),
                Values::Float(rows.iter().map(|r| r.estimates[k].and_then(|e| finite(e.conf))).collect()),
            );
        }
        t.push("samples", Values::Int(rows.iter().map(|r| r.samples as i64).collect()));
        t
    }

    /// `analysis/quantiles.parquet`: a row per (group, metric).
    pub(crate) fn quantile_table(&self) -> Table {
        let q = &self.quantiles;
        let mut t = self.group_columns(q.iter().map(|r| r.group));
        t.push(column::METRIC, Values::Category(q.iter().map(|r| r.metric.clone()).collect()));
        let of_spread = |f: fn(&Spread) -> f64| Values::Float(q.iter().map(|r| Some(f(&r.spread))).collect());
        t.push("p05", of_spread(|s| s.p05));
        t.push("p50", of_spread(|s| s.p50));
        t.push("p95", of_spread(|s| s.p95));
        t.push("mean", of_spread(|s| s.mean));
        t.push("sd", of_spread(|s| s.sd));
        t.push("design_points", Values::Int(q.iter().map(|r| r.spread.points as i64).collect()));
        t
    }

    fn group_columns(&self, groups: impl Iterator<Item = usize> + Clone) -> Table {
        let g = |f: fn(&RideGroup) -> f64| Values::Float(groups.clone().map(|i| Some(f(&self.groups[i]))).collect());
        let mut t = Table::default();
        t.push(
            column::ROUGHNESS_CLASS,
            Values::Category(groups.clone().map(|i| self.groups[i].series.clone()).collect()),
        );
        t.push(column::SPEED_KMH, g(|x| x.speed_kmh));
        t.push(column::RIDE_KIND, Values::Category(groups.clone().map(|i| self.groups[i].ride_kind.clone()).collect()));
        t.push(column::DURATION_S, g(|x| x.duration_s));
        t.push(column::DISTANCE_M, g(|x| x.distance_m));
        t
    }

    /// How far the response of `r` spreads over the design points, in words: the indices
    /// share out that spread, so a large index of a tiny spread reads as what it is.
    pub(crate) fn spread_text(&self, r: &SobolResult) -> Option<String> {
        let q = self.quantiles.iter().find(|q| q.group == r.group && q.metric == r.metric)?.spread;
        Some(format!(
            "the response over the design: p05–p95 {}–{}, coefficient of variation {} %",
            number(q.p05, 4),
            number(q.p95, 4),
            number(100.0 * q.sd / q.mean, 2)
        ))
    }

    /// The factors ranked by ST for `metrics`, one table per group.
    pub(crate) fn summary(&self, s: &mut String, metrics: &[&str]) {
        if self.sobol.is_empty() {
            return;
        }
        writeln!(
            s,
            "\nSobol' indices (variance-based; ST the share of the variance a factor takes part in, S1 its own; \
             ± the 95 % bootstrap half-width), factors ranked by ST:"
        )
        .ok();
        for r in self.sobol.iter().filter(|r| metrics.contains(&r.metric.as_str())) {
            writeln!(s, "  {}, {} ({} samples):", self.groups[r.group].name(), r.metric, r.indices.samples).ok();
            // The indices share out the response's spread: say how large that spread is.
            if let Some(spread) = self.spread_text(r) {
                writeln!(s, "    {spread}").ok();
            }
            let mut order: Vec<usize> = (0..self.factors.len()).collect();
            order.sort_by(|&a, &b| r.indices.total[b].value.total_cmp(&r.indices.total[a].value));
            let pm = |e: Estimate| format!("{} ± {}", number(e.value, 3), number(e.conf, 2));
            let rows: Vec<Vec<String>> = order
                .iter()
                .map(|&i| vec![self.factors[i].clone(), pm(r.indices.total[i]), pm(r.indices.first[i])])
                .collect();
            *s += &text_table(&["factor", "ST", "S1"], &rows, 4);
            let sum: f64 = r.indices.first.iter().map(|e| e.value).sum();
            writeln!(s, "    Σ S1 = {} (1 − Σ S1: the share in interactions)", number(sum, 3)).ok();
        }
    }
}
