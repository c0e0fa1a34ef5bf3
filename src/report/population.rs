//! The report's section on the design as a population: Sobol' indices (S1 and ST with their
//! intervals) per metric, and the p05–p95 band around the median of OVTV and MSI against
//! speed.

use super::data::Data;
use super::figure::{Axis, BarPlot, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::analysis::population::{Population, RideGroup};
use crate::error::Result;
use crate::output::columns as column;
use crate::output::text::number;

/// Groups whose Sobol' bars are drawn (the rest are in `analysis/sobol.parquet`).
const MAX_SOBOL_GROUPS: usize = 4;

pub(crate) fn population(data: &Data) -> Result<Section> {
    let section = Section::new("population", "Sensitivity and population");
    let p = &data.analysis.population;
    if p.quantiles.is_empty() {
        return Ok(section.absent_line("no design over factors: no Sobol' indices or percentiles"));
    }
    let msi = data.analysis.msi.column();
    let mut section = sobol_figures(section, p, msi);
    let bands: Vec<Figure> = [(column::OVTV, "OVTV (m/s²)"), (msi, "MSI (%)")]
        .into_iter()
        .filter_map(|(metric, label)| percentile_band(p, metric, label))
        .collect();
    let drawn = match bands.is_empty() {
        true => "the table below (no speed axis to draw a band along: the rides have one speed)",
        false => "the band from the 5th to the 95th percentile around the median against speed, and the table below",
    };
    section = section.text(&format!(
        "Percentiles over the design points (each point's mean over its road seeds; of a sobol design the A and B \
         rows only, which sample the factors' distributions independently): {drawn}. analysis/quantiles.parquet \
         holds every metric."
    ));
    for figure in bands {
        section = section.figure(figure);
    }
    let rows: Vec<Vec<String>> = p
        .quantiles
        .iter()
        .filter(|q| q.metric == column::OVTV || q.metric == msi)
        .map(|q| {
            let s = &q.spread;
            let mut row = vec![p.groups[q.group].name(), q.metric.clone()];
            row.extend([s.p05, s.p50, s.p95, s.mean, s.sd].map(|v| number(v, 4)));
            row.push(s.points.to_string());
            row
        })
        .collect();
    Ok(section.table(
        "analysis/quantiles.parquet: OVTV and MSI over the design points.",
        &["rides", "metric", "p05", "p50", "p95", "mean", "sd", "points"],
        rows,
    ))
}

fn sobol_figures(mut section: Section, p: &Population, msi: &str) -> Section {
    if p.sobol.is_empty() {
        return section.text("The design is not a sobol design: no Sobol' indices (design = \"sobol\" gives them).");
    }
    section = section.text(
        "Sobol' indices: S1 the share of a metric's variance a factor causes alone, ST the share it takes part in \
         (with its interactions); the whiskers are 95 % bootstrap intervals. A factor with ST near 0 can be fixed \
         at any value of its range.",
    );
    let metrics = [column::OVTV, msi, column::AW_SEAT_Z, "tyre_load_rms_ratio_front", "tyre_load_rms_ratio_rear"];
    let groups: Vec<usize> = {
        let mut g: Vec<usize> = p.sobol.iter().map(|r| r.group).collect();
        g.dedup();
        g
    };
    if groups.len() > MAX_SOBOL_GROUPS {
        section = section.text(&format!(
            "{} groups of rides have Sobol' indices; the first {MAX_SOBOL_GROUPS} are drawn, \
             analysis/sobol.parquet holds all.",
            groups.len()
        ));
    }
    for (k, r) in p
        .sobol
        .iter()
        .filter(|r| groups.iter().take(MAX_SOBOL_GROUPS).any(|g| *g == r.group) && metrics.contains(&r.metric.as_str()))
        .enumerate()
    {
        let i = &r.indices;
        // The factor with the largest ST on top (rows are drawn bottom up).
        let mut order: Vec<usize> = (0..p.factors.len()).collect();
        order.sort_by(|&a, &b| i.total[a].value.total_cmp(&i.total[b].value));
        // A share of the variance, on 0..1, and below 0 as far as an estimate's interval goes.
        let lowest = i.first.iter().chain(&i.total).map(|e| e.value - e.conf).filter(|v| v.is_finite());
        let lowest = lowest.fold(0.0, f64::min);
        section = section.figure(Figure {
            name: format!("sobol_{k}"),
            title: format!("Sobol' indices of {}", r.metric),
            caption: format!(
                "analysis/sobol.parquet: s1, st and their 95 % half-widths of {} over {} samples, {}; {}.",
                r.metric,
                i.samples,
                p.groups[r.group].name(),
                p.spread_text(r).unwrap_or_else(|| "its spread over the design is not known".into())
            ),
            plot: Plot::Bars(BarPlot {
                value: Axis::linear("Sobol' index").over(lowest, 1.0),
                categories: order.iter().map(|&f| p.factors[f].clone()).collect(),
                groups: vec!["S1 (alone)".into(), "ST (with interactions)".into()],
                values: order.iter().map(|&f| vec![i.first[f].value, i.total[f].value]).collect(),
                errors: order.iter().map(|&f| vec![i.first[f].conf, i.total[f].conf]).collect(),
            }),
        });
    }
    section
}

/// A percentile curve's series, ride kind and nominal length (its bits).
type CurveKey = (String, String, u64);
/// A speed (km/h) and the p05, p50 and p95 there.
type SpeedPercentiles = (f64, [f64; 3]);

/// The p05–p95 band and the median of `metric` against speed, one colour per series and
/// ride length; None without two speeds in any series.
fn percentile_band(p: &Population, metric: &str, label: &str) -> Option<Figure> {
    // A curve's rides share their series and nominal length (a duration ride's distance
    // grows with speed).
    let key = |g: &RideGroup| (g.series.clone(), g.ride_kind.clone(), g.nominal_length().to_bits());
    let mut curves: Vec<(CurveKey, Vec<SpeedPercentiles>)> = Vec::new();
    for q in p.quantiles.iter().filter(|q| q.metric == metric) {
        let g = &p.groups[q.group];
        let point = (g.speed_kmh, [q.spread.p05, q.spread.p50, q.spread.p95]);
        match curves.iter_mut().find(|(k, _)| *k == key(g)) {
            Some((_, points)) => points.push(point),
            None => curves.push((key(g), vec![point])),
        }
    }
    if curves.iter().all(|(_, points)| points.len() < 2) {
        return None;
    }
    let lengths: Vec<(String, u64)> = {
        let mut l: Vec<(String, u64)> = curves.iter().map(|(k, _)| (k.1.clone(), k.2)).collect();
        l.sort();
        l.dedup();
        l
    };
    let mut series = Vec::new();
    for (c, ((name, kind, length), mut points)) in curves.into_iter().enumerate() {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let unit = if kind == "distance" { "m" } else { "s" };
        let name = match lengths.len() {
            1 => name,
            _ => format!("{name} · {} {unit}", number(f64::from_bits(length), 6)),
        };
        let upper = points.iter().map(|(v, q)| (*v, q[2]));
        let lower = points.iter().rev().map(|(v, q)| (*v, q[0]));
        series.push(Series {
            name: format!("{name}: p05–p95"),
            colour: c,
            mark: Mark::Area,
            points: upper.chain(lower).collect(),
        });
        series.push(Series {
            name: format!("{name}: median"),
            colour: c,
            mark: Mark::Line,
            points: points.iter().map(|(v, q)| (*v, q[1])).collect(),
        });
    }
    Some(Figure {
        name: format!("percentiles_{}", metric.trim_end_matches("_m_s2").trim_end_matches("_pct")),
        title: format!("{label}: the population's spread against speed"),
        caption: format!("analysis/quantiles.parquet: p05, p50 and p95 of {metric} over the design points."),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear(label),
            series,
            bands: vec![],
            markers: vec![],
        }),
    })
}
