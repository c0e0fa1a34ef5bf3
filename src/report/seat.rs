//! The report's "Seat" section: ISO 10326-1's SEAT value against speed, how far the seat
//! travels against its end stops, and, for a design, the daily exposure against the travel it
//! costs.

use super::data::{Data, Rides};
use super::figure::{Axis, Figure, Mark, Marker, Plot, Series, XyPlot};
use super::holding::{past_a_stop, per_class};
use super::html::Section;
use super::model::frequencies;
use crate::error::Result;
use crate::metrics::seat::SEAT_FACTOR;
use crate::model::params::SeatParams;
use crate::model::response::seat_transmissibility;
use crate::model::seat::SeatKind;
use crate::model::Params;
use crate::output::columns as column;
use crate::output::table::column_f64;
use crate::scenario::Method;

pub(super) fn seat(data: &Data, rides: &Rides) -> Result<Section> {
    let section = Section::new("seat", "Seat");
    let has = data.scenarios.first().is_some_and(|b| b.column_by_name(SEAT_FACTOR).is_some());
    let seat_factor = if has { column_f64(&data.scenarios, SEAT_FACTOR)? } else { Vec::new() };
    if !seat_factor.iter().any(|v| v.is_finite()) {
        return Ok(
            section.absent_line("no SEAT values (datasets written before them lack the columns): the seat not drawn")
        );
    }
    let params = data.params().ok();
    let half_stroke_mm = params.as_ref().and_then(|p| p.seat.suspension()).map(|s| 500.0 * s.stroke);
    let kind = params.as_ref().map_or("unknown", |p| p.seat.kind.name());
    let mut section = section.text(&format!(
        "What a seat engineer designs: the SEAT value of ISO 10326-1 (clause 10.2.2), the Wk-weighted r.m.s. \
         vertical acceleration on the seat over the same on the floor at the seat mount (below 1 the seat \
         isolates, above 1 it amplifies), and the seat's travel against its end stops. The base parameters' seat \
         is {kind}; a rigid seat read on ISO's axes has SEAT = 1 (with the paper's axes the seat is the pelvis)."
    ));
    if let Some(p) = &params {
        section = section.figure(transmissibility_figure(p));
    }
    section = section.figure(Figure {
        name: "seat_factor".into(),
        title: "SEAT value against speed".into(),
        caption: "scenarios: seat_factor (aw of seat z over aw of the floor at the seat mount, both Wk), mean per \
                  roughness_class and speed_kmh."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear("SEAT"),
            series: per_class(rides, &seat_factor),
            bands: Vec::new(),
            markers: vec![Marker::level("no isolation", 1.0, 1)],
        }),
    });
    let travel_mm: Vec<f64> = column_f64(&data.scenarios, "seat_travel_rms_m")?.iter().map(|v| 1e3 * v).collect();
    if travel_mm.iter().all(|v| *v == 0.0) {
        return Ok(section.absent_line("a rigid seat: no seat travel, nor its trade-off with A(8), to draw"));
    }
    section = section.figure(travel_figure(data, rides, &travel_mm, half_stroke_mm)?);
    if !data.manifest.factor_paths.is_empty() {
        section = section.figure(trade_off(data, rides, &travel_mm)?);
    }
    Ok(section)
}

/// The seat's travel against its end stops, as the suspension's against its bump stops: the
/// time path's peak travel, or three standard deviations of the spectral path's RMS `rms_mm`
/// (exceeded 0.27 % of the time).
fn travel_figure(data: &Data, rides: &Rides, rms_mm: &[f64], half_stroke_mm: Option<f64>) -> Result<Figure> {
    let (values, what, column, stops) = if data.manifest.method == Method::Spectral {
        let three_sd = rms_mm.iter().map(|v| 3.0 * v).collect::<Vec<_>>();
        (three_sd, "3 × RMS seat travel", "seat_travel_rms_m × 3", "seat_end_stop_probability")
    } else {
        let peak = column_f64(&data.scenarios, "seat_travel_peak_m")?.iter().map(|v| 1e3 * v).collect();
        (peak, "peak seat travel", "seat_travel_peak_m", "seat_end_stop_fraction")
    };
    let (bands, markers) = past_a_stop(half_stroke_mm, "past an end stop", "end stop");
    Ok(Figure {
        name: "seat_travel".into(),
        title: format!("Seat: {what} against speed"),
        caption: format!(
            "scenarios: {column} (seat frame minus mount, from the static position), mean per roughness_class \
             and speed_kmh; shaded: past the base parameters' end stop at seat.suspension.stroke / 2. The time \
             in the end stops is {stops}."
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

/// |seat / floor| against frequency for the rigid seat and for the base parameters'
/// `[seat.suspension]` (whichever kind the dataset rode): the seat on a platform with the
/// driver on it, which in the car is the seat pan over the floor at the mount.
fn transmissibility_figure(params: &Params) -> Figure {
    let freqs = frequencies(0.3, 30.0, 241);
    let series = SeatKind::ALL
        .iter()
        .enumerate()
        .map(|(colour, &kind)| {
            let seat = SeatParams { kind, ..params.seat.clone() };
            let t = seat_transmissibility(&Params { seat, ..params.clone() }, &freqs);
            Series {
                name: format!("{} seat", kind.name()),
                colour,
                mark: Mark::Line,
                points: freqs.iter().copied().zip(t).collect(),
            }
        })
        .collect();
    Figure {
        name: "seat_transmissibility".into(),
        title: "Seat transmissibility: seat over floor against frequency".into(),
        caption: "The base parameters' model: |seat pan / floor at the mount| of the seat with the driver on it (the \
                  frame per unit floor motion; 1 for the rigid seat), for the rigid seat and for [seat.suspension] \
                  without its friction and end stops (the linear seat)."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::log("frequency (Hz)"),
            y: Axis::log("|seat / floor|"),
            series,
            bands: Vec::new(),
            markers: Vec::new(),
        }),
    }
}

/// Daily exposure A(8) against RMS seat travel, every ride of a design a point per class:
/// a softer seat isolates more and travels further.
fn trade_off(data: &Data, rides: &Rides, travel_mm: &[f64]) -> Result<Figure> {
    let a8 = column_f64(&data.scenarios, column::A8)?;
    let series = rides
        .classes()
        .iter()
        .enumerate()
        .map(|(c, class)| Series {
            name: format!("class {class}"),
            colour: c,
            mark: Mark::Points,
            points: (0..a8.len()).filter(|&i| rides.class[i] == *class).map(|i| (travel_mm[i], a8[i])).collect(),
        })
        .collect();
    Ok(Figure {
        name: "seat_trade_off".into(),
        title: "Seat: daily exposure against seat travel".into(),
        caption: "scenarios: a8_m_s2 (A(8) over the [exposure] day) against seat_travel_rms_m, one point per ride \
                  of the design, per roughness_class."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::linear("RMS seat travel (mm)"),
            y: Axis::linear("A(8) (m/s²)"),
            series,
            bands: Vec::new(),
            markers: Vec::new(),
        }),
    })
}
