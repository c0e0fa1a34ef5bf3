//! Motion sickness: MSDV and MSI against speed and against riding time (the √t law beside
//! the paper's straight line).

use std::collections::BTreeMap;

use super::comfort::{against_speed, SpeedMetric};
use super::data::{distinct_speeds, Data, Rides};
use super::figure::{Axis, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::analysis::analyze::{MsiTimeFit, MSI_LEVELS_PCT};
use crate::analysis::summary::riding_time_text;
use crate::error::Result;
use crate::output::columns as column;
use crate::output::table::column_f64;
use crate::scenario::SpeedKey;

/// The riding time a working day is drawn to (h).
const DAY_H: f64 = 8.0;

pub(super) fn sickness(data: &Data, rides: &Rides) -> Result<Section> {
    let kind = data.analysis.msi;
    let msi = column_f64(&data.scenarios, kind.column())?;
    let mut section = Section::new("sickness", "Motion sickness").text(&format!(
        "Motion sickness incidence, MSI (per cent of people who may vomit), by {}; against speed at a fixed \
         distance and at a fixed riding time, and against riding time from the checkpoints along each ride \
         (`ridesweep report --msi paper` draws the paper's MSI instead).",
        kind.description()
    ));
    let msi_metric = SpeedMetric { column: kind.column(), short: "msi", label: kind.label(), unit: "%" };
    for kind in ["distance", "duration"] {
        section = match against_speed(rides, &msi, kind, &msi_metric) {
            Some(figure) if kind == "duration" => section.figure(band_edge_caption(figure, data, rides)),
            Some(figure) => section.figure(figure),
            None => section.absent_line(&format!("no {kind} rides: MSI against speed at a fixed {kind} is not drawn")),
        };
    }
    // Speed profiles sicken fore and aft (at a constant speed the channel holds only α̇²g).
    if rides.has_profiles {
        section = section.text(
            "Speed profiles: the fore-aft MSDV (the seat's x axis, α̇²g plus the vehicle's dv/dt, through Wf) \
             against each profile's mean speed, beside the constant speeds of its class. It is outside both MSIs \
             unless [output] msdv_fore_aft = true adds it to the paper's total.",
        );
        let fore_aft = column_f64(&data.scenarios, column::MSDV_X)?;
        let metric = SpeedMetric { column: column::MSDV_X, short: "msdv_x", label: "fore-aft MSDV", unit: "m/s^1.5" };
        for kind in ["distance", "duration"] {
            if let Some(figure) = against_speed(rides, &fore_aft, kind, &metric) {
                section = section.figure(figure);
            }
        }
    }
    section = msi_against_time(data, rides, section)?;
    let rows = data
        .analysis
        .msi_time
        .iter()
        .map(|f| {
            let mut row = vec![f.roughness_class.clone(), format!("{}", f.speed_kmh), format!("{:.4}", f.r2)];
            for (law, line) in f.time_to_msi_s.iter().zip(&f.linear_time_to_msi_s) {
                row.push(riding_time_text(law.1, f.max_time_s));
                row.push(riding_time_text(line.1, f.max_time_s));
            }
            row
        })
        .collect();
    let mut header = vec!["class".to_string(), "speed (km/h)".into(), "R² of √t".into()];
    for level in MSI_LEVELS_PCT {
        header.push(format!("MSI {level} %: √t law"));
        header.push(format!("MSI {level} %: paper's line"));
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut section = section.table(
        "Riding time to MSI levels: the law of a dose MSI = c·√t fitted to the checkpoints, and the source \
         paper's straight line MSI = a + b·t beside it (* beyond the longest ride, an extrapolation; † outside \
         the 20 min to 6 h of exposures ISO 2631-1 Annex D's K_m rests on)",
        &header,
        rows,
    );
    if data.analysis.msi_time.iter().any(|f| !f.stationary) {
        section = section.text(
            "A series with a speed profile or road events is not stationary: its √t law is the one closest to its \
             checkpoints, and a time beyond the ride assumes the ride repeats as it was.",
        );
    }
    Ok(section)
}

/// The caption of MSI at a fixed riding time, with what the road band leaves out: below
/// n_lo the road has no content, so at speed v it holds no frequency below v·n_lo, and Wf's
/// peak (0.125–0.25 Hz) falls below that edge as the speed rises.
fn band_edge_caption(mut figure: Figure, data: &Data, rides: &Rides) -> Figure {
    let n_lo = data.manifest.road_band_cpm[0];
    let speeds = distinct_speeds(rides.speed_kmh.iter().copied());
    let edges: Vec<String> = speeds.iter().map(|v| format!("{v} km/h: {:.2} Hz", v / 3.6 * n_lo)).collect();
    let below = data
        .analysis
        .wavelengths
        .iter()
        .filter(|w| w.metric == column::MSDV)
        .max_by(|a, b| a.speed_kmh.total_cmp(&b.speed_kmh).then(a.below_band_share.total_cmp(&b.below_band_share)));
    let share = match below {
        Some(w) => format!(
            " analyze's road wavelengths put {:.0} % of the paper's MSDV of class {} at {} km/h below the band: a \
             share these rides leave out, so part of the fall of MSI at high speed is the band's edge, not the road.",
            100.0 * w.below_band_share,
            w.roughness_class,
            w.speed_kmh
        ),
        None => " Part of the fall of MSI at high speed is that edge, not the road: a spectral run \
                 (`--method spectral`) measures the share below the band (analyze's road wavelengths)."
            .to_string(),
    };
    figure.caption += &format!(
        " The road is generated from {n_lo} cycles/m, so its lowest frequency at each speed is {}, against Wf's \
         peak at 0.125–0.25 Hz.{share}",
        edges.join(", ")
    );
    figure
}

/// The speed with the most dose checkpoints (rows `ids`) of duration rides.
fn busiest_speed(ids: &[f64], rides: &Rides, row_of: &BTreeMap<i64, usize>) -> Option<SpeedKey> {
    let mut per_speed: BTreeMap<SpeedKey, usize> = BTreeMap::new();
    for r in ids.iter().filter_map(|id| row_of.get(&(*id as i64))).filter(|&&r| rides.kind[r] == "duration") {
        *per_speed.entry(SpeedKey::of(rides.speed_kmh[*r])).or_default() += 1;
    }
    per_speed.into_iter().max_by_key(|&(_, n)| n).map(|(key, _)| key)
}

/// MSI against riding time at the speed with the most checkpoints: the checkpoints with both
/// fitted laws, then both laws carried to a working day.
fn msi_against_time(data: &Data, rides: &Rides, section: Section) -> Result<Section> {
    let kind = data.analysis.msi;
    let ids = column_f64(&data.dose, column::SCENARIO_ID)?;
    let t = column_f64(&data.dose, column::T_S)?;
    let dose_msi = column_f64(&data.dose, kind.column())?;
    let row_of = rides.row_of();
    let Some(key) = busiest_speed(&ids, rides, &row_of) else {
        return Ok(section.absent_line("no dose checkpoints of duration rides: MSI against riding time is not drawn"));
    };
    let speed = key.speed_kmh();
    let fits: Vec<(usize, &MsiTimeFit)> = rides
        .classes()
        .iter()
        .enumerate()
        .filter_map(|(c, class)| {
            let fit = data
                .analysis
                .msi_time
                .iter()
                .find(|f| f.roughness_class == *class && SpeedKey::same(f.speed_kmh, speed))?;
            Some((c, fit))
        })
        .collect();
    let law = |f: &MsiTimeFit, t_s: f64| f.coefficient_pct_per_sqrt_s * t_s.sqrt();
    let line = |f: &MsiTimeFit, t_s: f64| f.linear_intercept_pct + f.linear_slope_pct_per_s * t_s;
    let curves = |f: &MsiTimeFit, c: usize, end_s: f64, minutes: f64| {
        let at = |k: usize| end_s * k as f64 / 100.0;
        [
            Series {
                name: format!("class {}: √t law", f.roughness_class),
                colour: c,
                mark: Mark::Line,
                points: (0..=100).map(|k| (at(k) / minutes, law(f, at(k)))).collect(),
            },
            Series {
                name: format!("class {}: paper's line", f.roughness_class),
                colour: c,
                mark: Mark::Dashed,
                points: (0..=100).map(|k| (at(k) / minutes, line(f, at(k)))).collect(),
            },
        ]
    };
    let mut series = Vec::new();
    for (c, class) in rides.classes().iter().enumerate() {
        let points: Vec<(f64, f64)> = (0..ids.len())
            .filter_map(|i| {
                let r = *row_of.get(&(ids[i] as i64))?;
                (rides.kind[r] == "duration" && SpeedKey::same(rides.speed_kmh[r], speed) && rides.class[r] == *class)
                    .then_some((t[i] / 60.0, dose_msi[i]))
            })
            .collect();
        series.push(Series { name: format!("class {class}: checkpoints"), colour: c, mark: Mark::Points, points });
        if let Some((_, fit)) = fits.iter().find(|(k, _)| *k == c) {
            series.extend(curves(fit, c, fit.max_time_s, 60.0));
        }
    }
    let xy = |x: &str, series: Vec<Series>| {
        Plot::Xy(XyPlot {
            x: Axis::linear(x),
            y: Axis::linear(format!("{} (%)", kind.label())),
            series,
            bands: vec![],
            markers: vec![],
        })
    };
    let section = section.figure(Figure {
        name: "msi_time".into(),
        title: format!("MSI against riding time at {speed} km/h"),
        caption: format!(
            "dose: {} at every checkpoint t_s of the duration rides at {speed} km/h (points), with the law of a \
             dose MSI = c·√t fitted by analyze (lines) and the source paper's straight line MSI = a + b·t \
             (dashed).",
            kind.column()
        ),
        plot: xy("riding time (min)", series),
    });
    if fits.is_empty() {
        return Ok(section);
    }
    let day_s = DAY_H * 3600.0;
    let departures: Vec<String> = fits
        .iter()
        .map(|(_, f)| format!("class {} {:.2} % against {:.2} %", f.roughness_class, line(f, day_s), law(f, day_s)))
        .collect();
    let series = fits.iter().flat_map(|&(c, f)| curves(f, c, day_s, 3600.0)).collect();
    Ok(section.figure(Figure {
        name: "msi_time_day".into(),
        title: format!("Both laws carried to an {DAY_H}-hour ride at {speed} km/h"),
        caption: format!(
            "analysis/msi_time: the √t law (lines) and the paper's straight line (dashed) fitted to rides of at \
             most {:.0} s, extrapolated to {DAY_H} h (ISO 2631-1 Annex D's K_m rests on exposures of 20 min to \
             6 h: beyond them the MSI itself is an extrapolation). After {DAY_H} h the line gives {} by the law.",
            fits.iter().map(|(_, f)| f.max_time_s).fold(0.0, f64::max),
            departures.join("; ")
        ),
        plot: xy("riding time (h)", series),
    }))
}
