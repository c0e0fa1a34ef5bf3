//! Comfort: OVTV against speed per class, with the comfort levels, and the weighted axes.

use super::data::{distinct, mean_by_speed, Data, Rides};
use super::figure::{Axis, Band, Figure, Mark, Marker, Plot, Series, XyPlot};
use super::html::Section;
use crate::error::Result;
use crate::metrics::comfort::{ComfortLevel, COMFORT_THRESHOLDS_M_S2};
use crate::output::columns as column;
use crate::output::table::column_f64;

pub(super) fn comfort(data: &Data, rides: &Rides) -> Result<Section> {
    let ovtv = column_f64(&data.scenarios, column::OVTV)?;
    let mut series = Vec::new();
    for (c, class) in rides.classes().iter().enumerate() {
        let scatter: Vec<(f64, f64)> =
            (0..ovtv.len()).filter(|&i| rides.class[i] == *class).map(|i| (rides.speed_kmh[i], ovtv[i])).collect();
        let mean = mean_by_speed(&rides.speed_kmh, &ovtv, |i| rides.class[i] == *class);
        series.push(Series { name: format!("class {class}: mean"), colour: c, mark: Mark::Line, points: mean });
        series.push(Series { name: String::new(), colour: c, mark: Mark::Points, points: scatter });
    }
    let mut edges = vec![0.0];
    edges.extend(COMFORT_THRESHOLDS_M_S2);
    edges.push(f64::INFINITY);
    let bands = ComfortLevel::ALL
        .iter()
        .enumerate()
        .map(|(i, level)| Band {
            label: level.name().replace('_', " "),
            lo: edges[i],
            hi: edges[i + 1],
            vertical: false,
            warning: false,
        })
        .collect();
    let classes = rides.classes();
    let markers = data
        .analysis
        .critical_speeds
        .iter()
        .filter_map(|c| {
            let speed = c.speed_kmh?;
            let colour = classes.iter().position(|k| *k == c.roughness_class).unwrap_or(0);
            Some(Marker {
                label: format!("{} {speed:.0} km/h", c.roughness_class),
                x: speed,
                y: c.threshold_m_s2,
                colour,
                level: false,
            })
        })
        .collect();
    let figure = Figure {
        name: "comfort_ovtv".into(),
        title: "Comfort: overall vibration total value against speed".into(),
        caption: "scenarios: ovtv_m_s2 of every ride (points) and its mean per roughness_class and speed_kmh \
                  (lines), over the comfort levels of the paper's Table 1; crosses: the critical speeds of \
                  analyze (mean OVTV reaching a threshold)."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear("OVTV (m/s²)"),
            series,
            bands,
            markers,
        }),
    };
    let rows = data
        .analysis
        .critical_speeds
        .iter()
        .map(|c| {
            vec![
                c.roughness_class.clone(),
                c.level.replace('_', " "),
                format!("{:.3}", c.threshold_m_s2),
                c.speed_kmh.map_or("–".into(), |v| format!("{v:.1}")),
                c.note.clone(),
            ]
        })
        .collect();
    Ok(Section::new("comfort", "Comfort")
        .text(
            "ISO 2631-1 overall vibration total value (seat, seat rotation, back, feet) against speed, \
             one line per road class, over the comfort levels the source paper's Table 1 names.",
        )
        .figure(figure)
        .table(
            "Comfort critical speeds (analyze)",
            &["class", "level from", "threshold (m/s²)", "speed (km/h)", "note"],
            rows,
        ))
}

/// A `scenarios` column drawn against speed.
pub(super) struct SpeedMetric {
    pub(super) column: &'static str,
    /// Its figures' names start with this.
    pub(super) short: &'static str,
    pub(super) label: &'static str,
    pub(super) unit: &'static str,
}

/// `values` (of `metric`) against speed for the `kind` rides ("distance" or "duration") of the
/// longest such ride, the mean over seeds per class (a profile its own series); None where
/// there are no `kind` rides.
pub(super) fn against_speed(rides: &Rides, values: &[f64], kind: &str, metric: &SpeedMetric) -> Option<Figure> {
    let (lengths, unit) = if kind == "distance" { (&rides.distance_m, "m") } else { (&rides.duration_s, "s") };
    let candidates = distinct((0..values.len()).filter(|&i| rides.kind[i] == kind).map(|i| lengths[i]));
    let &length = candidates.iter().max_by(|a, b| a.total_cmp(b))?;
    let series = rides
        .classes()
        .iter()
        .enumerate()
        .map(|(c, class)| {
            let points = mean_by_speed(&rides.speed_kmh, values, |i| {
                rides.kind[i] == kind && lengths[i] == length && rides.class[i] == *class
            });
            // A profile sits at one mean speed: a line through one point would not show.
            let mark = if points.len() > 1 { Mark::Line } else { Mark::Points };
            Series { name: format!("class {class}"), colour: c, mark, points }
        })
        .collect();
    let what = match kind {
        "distance" => format!("{} km", length / 1000.0),
        _ if length % 60.0 == 0.0 => format!("{} min", length / 60.0),
        _ => format!("{length} s"),
    };
    Some(Figure {
        name: format!("{}_speed_{kind}", metric.short),
        title: format!("{} against speed, rides of {what}", metric.label),
        caption: format!(
            "scenarios: {} of the {kind} rides with {kind} = {length} {unit}, mean over seeds per roughness_class \
             and speed_kmh.",
            metric.column
        ),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear(format!("{} ({})", metric.label, metric.unit)),
            series,
            bands: vec![],
            markers: vec![],
        }),
    })
}
