//! The model's own responses: natural frequencies and the frequency responses of the seat
//! and segments.

use super::data::{distinct_speeds, Data, ReportOptions, Rides};
use super::figure::{Axis, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::error::Result;
use crate::model::modal::analyze as modal_analysis;
use crate::model::response::{RigidSeat, C64};
use crate::model::{LinearModel, Params};

/// Log-spaced frequencies from `lo` to `hi` Hz.
pub(super) fn frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64)).collect()
}

/// Rates (Hz) as "0.41 and 213 Hz".
fn join_hz(rates: &[f64]) -> String {
    let parts: Vec<String> = rates.iter().map(|r| crate::output::text::number(*r, 3)).collect();
    format!("{} Hz", parts.join(" and "))
}

pub(super) fn model(data: &Data, rides: &Rides, options: &ReportOptions) -> Result<Section> {
    let params = data.params()?;
    let modal = modal_analysis(&LinearModel::full(&params));
    let damped_rows = modal
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let damped = match m.overdamped {
                true => format!("overdamped (decays {})", join_hz(&m.real_poles_hz)),
                false => format!("{:.3}", m.damped_hz),
            };
            vec![
                format!("{}", i + 1),
                format!("{:.3}", m.natural_hz),
                damped,
                format!("{:.3}", m.damping_ratio),
                m.dominant_dof.clone(),
            ]
        })
        .collect();
    let normal_rows = modal
        .normal_modes
        .iter()
        .enumerate()
        .map(|(i, m)| vec![format!("{}", i + 1), format!("{:.3}", m.natural_hz), m.dominant_dof.clone()])
        .collect();
    let whole_body = rigid_seat_figure(&params);
    let speeds = distinct_speeds(rides.speed_kmh.iter().copied());
    let speed_kmh = options.speed_kmh.unwrap_or_else(|| speeds.get(speeds.len() / 2).copied().unwrap_or(80.0));
    let road = road_response_figure(&params, speed_kmh);
    Ok(Section::new("model", "The model")
        .text("The 18-DOF driver–vehicle model with the dataset's parameters: its modes and its frequency responses.")
        .table(
            "Damped modes (pole pairs of the state matrix, each with its own natural frequency |λ|/2π)",
            &["mode", "natural (Hz)", "damped (Hz)", "damping ratio", "dominant DOF"],
            damped_rows,
        )
        .table("Undamped normal modes (K φ = ω² M φ)", &["mode", "natural (Hz)", "dominant DOF"], normal_rows)
        .figure(whole_body)
        .figure(road))
}

/// Seat-to-head transmissibility and normalised apparent mass of the driver on a rigid seat.
fn rigid_seat_figure(params: &Params) -> Figure {
    let seat = RigidSeat::new(params);
    let f = frequencies(0.5, 20.0, 300);
    Figure {
        name: "rigid_seat".into(),
        title: "The driver on a rigid seat".into(),
        caption: "The linear model of the dataset's parameters: seat-to-head transmissibility and normalised \
                  apparent mass (apparent mass / static mass on the seat) against frequency."
            .into(),
        plot: Plot::Xy(XyPlot {
            x: Axis::log("frequency (Hz)"),
            y: Axis::linear("ratio (–)"),
            series: vec![
                Series {
                    name: "seat-to-head transmissibility".into(),
                    colour: 0,
                    mark: Mark::Line,
                    points: f.iter().map(|&f| (f, seat.seat_to_head_transmissibility(f))).collect(),
                },
                Series {
                    name: "apparent mass / static mass".into(),
                    colour: 1,
                    mark: Mark::Line,
                    points: f.iter().map(|&f| (f, seat.apparent_mass_kg(f) / params.human.total_mass())).collect(),
                },
            ],
            bands: vec![],
            markers: vec![],
        }),
    }
}

/// |acceleration| per metre of one road profile under all four wheels at `speed_kmh`, for the
/// body and the driver's segments.
fn road_response_figure(params: &Params, speed_kmh: f64) -> Figure {
    let full = LinearModel::full(params);
    let delay_s = params.vehicle.wheelbase() / (speed_kmh / 3.6);
    // The same road under all four wheels, the rear ones a wheelbase later.
    let outputs = ["sprung_z", "pelvis", "abdomen", "thorax", "head"];
    let dofs: Vec<usize> = outputs.iter().map(|d| full.dof(d).expect("a DOF of the full model")).collect();
    let f = frequencies(0.3, 40.0, 400);
    let responses: Vec<Vec<f64>> = f
        .iter()
        .map(|&hz| {
            let x = full.displacement_response(hz);
            let w = 2.0 * std::f64::consts::PI * hz;
            let rear = C64::from_polar(1.0, -w * delay_s);
            dofs.iter()
                .map(|&d| {
                    let h = x[(d, 0)] + x[(d, 1)] + (x[(d, 2)] + x[(d, 3)]) * rear;
                    w * w * h.norm()
                })
                .collect()
        })
        .collect();
    let names = ["sprung mass (centre)", "pelvis = seat z", "abdomen (stomach)", "thorax (heart, lung)", "head"];
    let series = names
        .iter()
        .enumerate()
        .map(|(k, name)| Series {
            name: name.to_string(),
            colour: k,
            mark: Mark::Line,
            points: f.iter().zip(&responses).map(|(&hz, r)| (hz, r[k])).collect(),
        })
        .collect();
    Figure {
        name: "road_response".into(),
        title: format!("Acceleration per unit road displacement at {speed_kmh} km/h"),
        caption: format!(
            "The linear model of the dataset's parameters: |acceleration| per metre of one road profile under all \
             four wheels (rear wheels {delay_s:.3} s later), for the body and the driver's segments."
        ),
        plot: Plot::Xy(XyPlot {
            x: Axis::log("frequency (Hz)"),
            y: Axis::log("|a / road| (m/s² per m)"),
            series,
            bands: vec![],
            markers: vec![],
        }),
    }
}
