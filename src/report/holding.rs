//! The report's "Road holding" section: tyre-load ratio and lift-off against speed, with the
//! region outside the linear model shaded; suspension travel against the stops; and, for a
//! design of experiments, comfort against road holding with its non-dominated designs.

use super::data::{mean_by_speed, Data, Rides};
use super::figure::{Axis, Band, Figure, Mark, Marker, Plot, Series, XyPlot};
use super::html::Section;
use crate::analysis::holding::axle_columns;
use crate::analysis::nonlinear::LinearModelEffect;
use crate::error::Result;
use crate::metrics::holding::{LINEAR_MODEL_LIMIT, TYRE_LOAD_RATIO_GUIDELINE};
use crate::output::columns as column;
use crate::output::table::column_f64;
use crate::scenario::{Method, SpeedKey};

/// Lift-off below this is not drawn: a Gaussian tail of 10⁻³⁰ says no more than one of 10⁻⁹,
/// and would squeeze the decades that matter.
const LIFT_OFF_FLOOR: f64 = 1e-9;

/// The worse axle of each ride: the larger of a `_front` and a `_rear` column.
fn worse_axle(data: &Data, name: &str, unit: &str) -> Result<Vec<f64>> {
    let [front, rear] = axle_columns(&data.scenarios, name, unit)?;
    Ok(front.iter().zip(&rear).map(|(f, r)| f.max(*r)).collect())
}

/// One mean line per class of `values` against speed.
pub(super) fn per_class(rides: &Rides, values: &[f64]) -> Vec<Series> {
    rides
        .classes()
        .iter()
        .enumerate()
        .map(|(c, class)| {
            let points = mean_by_speed(&rides.speed_kmh, values, |i| rides.class[i] == *class);
            let mark = if points.len() > 1 { Mark::Line } else { Mark::Points };
            Series { name: format!("class {class}"), colour: c, mark, points }
        })
        .collect()
}

pub(super) fn road_holding(data: &Data, rides: &Rides) -> Result<Section> {
    let section = Section::new("holding", "Road holding");
    let has = data.scenarios.first().is_some_and(|b| b.column_by_name("tyre_load_rms_ratio_front").is_some());
    if !has {
        return Ok(section.absent_line(
            "no road-holding columns (a dataset written before them): tyre loads and suspension travel not drawn",
        ));
    }
    let spectral = data.manifest.method == Method::Spectral;
    let mut section = section.text(
        "What a suspension engineer weighs against comfort: how much the tyre loads vary about their static values \
         (a ratio of 1/3 is the common guideline: a Gaussian load then leaves the road 0.13 % of the time), how \
         often a tyre leaves the road, and how far the suspensions travel towards their stops. The time path's \
         tyres leave the road and its stops engage (by default; `[solver] tyre_contact`, `bump_stops`); the \
         spectral path is the linear model, whose tyre pulls on the road where a real one leaves it and whose \
         suspension has no stops: where lift-off or a travel past the stops is more frequent than 10⁻³ (shaded), \
         the linear model's metrics describe a car that cannot exist.",
    );
    let ratio = worse_axle(data, "tyre_load_rms_ratio", "")?;
    section = section.figure(Figure {
        name: "holding_tyre_load".into(),
        title: "Road holding: dynamic tyre load against speed".into(),
        caption: "scenarios: the larger of tyre_load_rms_ratio_front and _rear (RMS dynamic tyre load over the \
                  static load of the same wheel, the worse wheel of each axle), mean per roughness_class and \
                  speed_kmh; shaded: beyond the 1/3 guideline."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear("RMS dynamic / static tyre load"),
            series: per_class(rides, &ratio),
            bands: vec![Band {
                label: "beyond the 1/3 guideline".into(),
                lo: TYRE_LOAD_RATIO_GUIDELINE,
                hi: f64::INFINITY,
                vertical: false,
                warning: true,
            }],
            markers: vec![Marker::level("guideline 1/3", TYRE_LOAD_RATIO_GUIDELINE, 1)],
        }),
    });
    let (lift_name, lift_label) = if spectral {
        ("lift_off_probability", "Gaussian probability of a tensile tyre force")
    } else {
        ("lift_off_fraction", "fraction of the time without contact force")
    };
    let lift = worse_axle(data, lift_name, "")?;
    let mut lift_series = per_class(rides, &lift);
    for s in &mut lift_series {
        s.points.retain(|p| p.1 >= LIFT_OFF_FLOOR);
    }
    section = section.figure(Figure {
        name: "holding_lift_off".into(),
        title: "Road holding: lift-off against speed".into(),
        caption: format!(
            "scenarios: the larger of {lift_name}_front and _rear ({lift_label}), mean per roughness_class and \
             speed_kmh, on a log axis (a mean below {LIFT_OFF_FLOOR:.0e}, zero included, is not drawn); shaded: \
             outside the linear model (above {LINEAR_MODEL_LIMIT:.0e})."
        ),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::log(lift_label),
            series: lift_series,
            bands: vec![Band {
                label: "outside the linear model".into(),
                lo: LINEAR_MODEL_LIMIT,
                hi: f64::INFINITY,
                vertical: false,
                warning: true,
            }],
            markers: vec![Marker::level("limit 10⁻³", LINEAR_MODEL_LIMIT, 1)],
        }),
    });
    section = section.figure(travel_figure(data, rides, spectral)?);
    if !data.manifest.factor_paths.is_empty() {
        section = trade_off(data, section, &ratio)?;
    }
    if let Some(effect) = &data.analysis.linear_model_effect {
        section = linear_model_table(section, effect);
    }
    Ok(section)
}

/// The same rides with the default forces and on the linear model (`analyze`'s
/// `linear_model_effect`): flight, stops, and the ratios of the shock metrics.
fn linear_model_table(section: Section, effect: &LinearModelEffect) -> Section {
    let header = [
        "series",
        "speed (km/h)",
        "rear flight (%)",
        "linear tyre tensile (%)",
        "in the stops (%)",
        "VDV seat z ×",
        "crest factor ×",
        "S_d ×",
    ];
    let rows = effect
        .groups
        .iter()
        .map(|g| {
            let ratio = |k: usize| format!("{:.3}", g.metrics[k].1 / g.metrics[k].2);
            vec![
                g.series.clone(),
                format!("{}", g.speed_kmh),
                format!("{:.2}", 100.0 * g.lift_off_fraction[1]),
                format!("{:.2}", 100.0 * g.tensile_fraction_linear[1]),
                format!("{:.2}", 100.0 * g.bump_stop_fraction[0].max(g.bump_stop_fraction[1])),
                ratio(0),
                ratio(1),
                ratio(2),
            ]
        })
        .collect();
    section.table(
        "Against the linear model: the same rides with linear tyres and no stops (ratios: default forces over linear; \
         analysis/linear_model_effect.parquet)",
        &header,
        rows,
    )
}

/// A travel figure's shading past a stop at `stop_mm` (labelled `band`) and the stop's level
/// line (labelled `level`); none where the stop is unknown.
pub(super) fn past_a_stop(stop_mm: Option<f64>, band: &str, level: &str) -> (Vec<Band>, Vec<Marker>) {
    let Some(at) = stop_mm else { return (Vec::new(), Vec::new()) };
    let shading = Band { label: band.into(), lo: at, hi: f64::INFINITY, vertical: false, warning: true };
    (vec![shading], vec![Marker::level(level, at, 1)])
}

/// Suspension travel against the nearest stop of the base parameters: the time path's peak
/// travel, or three standard deviations of the spectral path's (exceeded 0.27 % of the time).
fn travel_figure(data: &Data, rides: &Rides, spectral: bool) -> Result<Figure> {
    let (values, what, column) = if spectral {
        let rms = worse_axle(data, "suspension_travel_rms", "_m")?;
        (rms.iter().map(|v| 3e3 * v).collect::<Vec<_>>(), "3 × RMS travel", "suspension_travel_rms_{front,rear}_m × 3")
    } else {
        let peak = worse_axle(data, "suspension_travel_peak", "_m")?;
        (peak.iter().map(|v| 1e3 * v).collect(), "peak travel", "suspension_travel_peak_{front,rear}_m")
    };
    let params = data.params().ok();
    let nearest_stop_mm = params.map(|p| {
        let v = &p.vehicle;
        1e3 * [v.jounce_travel.front, v.rebound_travel.front, v.jounce_travel.rear, v.rebound_travel.rear]
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    });
    let (bands, markers) = past_a_stop(nearest_stop_mm, "past the nearest stop", "nearest stop");
    Ok(Figure {
        name: "holding_travel".into(),
        title: format!("Suspension travel: {what} against speed"),
        caption: format!(
            "scenarios: the larger axle of {column} (body corner minus wheel, from the static position), mean per \
             roughness_class and speed_kmh; shaded: beyond the nearest of the base parameters' jounce and rebound \
             travels (vehicle.jounce_travel_*, vehicle.rebound_travel_*)."
        ),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear(format!("{what} (mm)")),
            series: per_class(rides, &values),
            bands,
            markers,
        }),
    })
}

/// The designs no other design beats on both OVTV and tyre-load ratio (both lower is
/// better), ascending in OVTV: indices into `points`.
pub(crate) fn non_dominated(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> =
        (0..points.len()).filter(|&i| points[i].0.is_finite() && points[i].1.is_finite()).collect();
    order.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0).then(points[a].1.total_cmp(&points[b].1)));
    let mut best = f64::INFINITY;
    order
        .into_iter()
        .filter(|&i| {
            let better = points[i].1 < best;
            best = best.min(points[i].1);
            better
        })
        .collect()
}

/// OVTV against the tyre-load ratio, one point per design point (the mean over its rides of
/// the first class and speed), the non-dominated designs as a line, numbered, and listed.
fn trade_off(data: &Data, section: Section, ratio: &[f64]) -> Result<Section> {
    let sc = &data.scenarios;
    let ovtv = column_f64(sc, column::OVTV)?;
    let class = super::column_str(sc, column::ROUGHNESS_CLASS)?;
    let speed = column_f64(sc, column::SPEED_KMH)?;
    let point = column_f64(sc, column::DESIGN_POINT)?;
    let Some(first) = (0..ovtv.len()).find(|&i| ovtv[i].is_finite() && ratio[i].is_finite()) else {
        return Ok(section.absent_line("no ride with both OVTV and a tyre-load ratio: no trade-off chart"));
    };
    let columns: Vec<String> =
        data.manifest.factor_paths.iter().map(|p| crate::output::schema::factor_column(p)).collect();
    let factors: Vec<Vec<f64>> = columns.iter().map(|c| column_f64(sc, c)).collect::<Result<_>>()?;
    let rows: Vec<usize> =
        (0..ovtv.len()).filter(|&i| class[i] == class[first] && SpeedKey::same(speed[i], speed[first])).collect();
    let travel = worse_axle(data, "suspension_travel_rms", "_m")?;
    // Per design point: Σ ratio, Σ OVTV, Σ travel, rides, and its first row (for the factors).
    let mut designs: std::collections::BTreeMap<i64, ([f64; 3], usize, usize)> = Default::default();
    for &i in &rows {
        let d = designs.entry(point[i] as i64).or_insert(([0.0; 3], 0, i));
        for (sum, v) in d.0.iter_mut().zip([ratio[i], ovtv[i], travel[i]]) {
            *sum += v;
        }
        d.1 += 1;
    }
    let means: Vec<([f64; 3], usize)> = designs.values().map(|&(s, n, row)| (s.map(|x| x / n as f64), row)).collect();
    let points: Vec<(f64, f64)> = means.iter().map(|(m, _)| (m[0], m[1])).collect();
    let front = non_dominated(&points.iter().map(|&(r, o)| (o, r)).collect::<Vec<_>>());
    let line: Vec<(f64, f64)> = front.iter().map(|&i| points[i]).collect();
    let markers = front
        .iter()
        .enumerate()
        .map(|(k, &i)| Marker { label: format!("{}", k + 1), x: points[i].0, y: points[i].1, colour: 1, level: false })
        .collect();
    let figure = Figure {
        name: "holding_trade_off".into(),
        title: format!("Comfort against road holding, class {} at {} km/h", class[first], speed[first]),
        caption: format!(
            "scenarios: ovtv_m_s2 against the larger of tyre_load_rms_ratio_front and _rear, one point per \
             design_point (mean over its rides of roughness_class {} at speed_kmh {}); the line joins the \
             non-dominated designs (no other design has both a lower OVTV and a lower ratio), numbered as in \
             the table below (a number that would overlap another is left out of the chart; the table has them \
             all).",
            class[first], speed[first]
        ),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("RMS dynamic / static tyre load (worse axle)"),
            y: Axis::linear("OVTV (m/s²)"),
            series: vec![
                Series { name: "design point".into(), colour: 0, mark: Mark::Points, points: points.clone() },
                Series { name: "non-dominated".into(), colour: 1, mark: Mark::Line, points: line },
            ],
            bands: vec![],
            markers,
        }),
    };
    let mut header = vec!["#".to_string(), "OVTV (m/s²)".into(), "tyre-load ratio".into(), "RMS travel (mm)".into()];
    header.extend(data.manifest.factor_paths.iter().map(|p| super::factors::factor_axis_label(p)));
    let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let table = front
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let (m, row) = means[i];
            let mut cells = vec![
                format!("{}", k + 1),
                format!("{:.3}", m[1]),
                format!("{:.3}", m[0]),
                format!("{:.1}", 1e3 * m[2]),
            ];
            cells.extend(factors.iter().map(|f| significant(f[row])));
            cells
        })
        .collect();
    Ok(section.figure(figure).table("Non-dominated designs (the trade-off line)", &header_refs, table))
}

/// A factor value with four significant digits, without an exponent in the usual ranges.
fn significant(v: f64) -> String {
    let decimals = (3 - v.abs().max(1e-12).log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_dominated_designs_are_those_no_other_beats_on_both() {
        // (OVTV, ratio): 2 is beaten by 0 on both; 3 ties 1's OVTV with a worse ratio.
        let points = [(1.0, 0.30), (1.2, 0.25), (1.1, 0.35), (1.2, 0.27), (0.9, 0.40), (f64::NAN, 0.1)];
        assert_eq!(non_dominated(&points), vec![4, 0, 1]);
    }
}
