//! Daily exposure: the hours a day to the Directive 2002/44/EC action and limit values.

use super::data::{distinct, Data};
use super::figure::{Axis, Band, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::error::Result;
use crate::metrics::exposure::DailyExposure;

/// The hours of a day: more hours a day to a value means it is never reached.
const DAY_HOURS: f64 = 24.0;

/// Hours a day to the Directive 2002/44/EC action values (A(8) and VDV) against speed, per
/// class: the day `analyze` spreads over each class and speed's rides (nothing for datasets
/// written before the exposure columns).
pub(super) fn exposure(data: &Data) -> Result<Section> {
    let mut section = Section::new("exposure", "Daily exposure").text(
        "Directive 2002/44/EC for a seated worker: the hours a day of these rides that bring the daily exposure \
         A(8) to the action value 0.5 m/s² (from the highest of 1.4·a_wx, 1.4·a_wy and a_wz at the seat), and the \
         vibration dose value to its action value 9.1 m/s^1.75, which shocks (bumps, potholes) reach first. The \
         Directive's values are a legal criterion for employers, not a limit below which vibration is safe; analyze \
         prints the limit value too.",
    );
    let days = &data.analysis.daily_exposure;
    if days.is_empty() {
        return Ok(
            section.absent_line("no exposure columns (a dataset written before them): hours to the EAV not drawn")
        );
    }
    let classes = distinct(days.iter().map(|d| d.roughness_class.clone()));
    type Hours = fn(&DailyExposure) -> f64;
    let hours: [(&str, &str, &str, &str, &str, Hours); 2] = [
        (
            "hours_to_eav",
            "the exposure action value",
            "hours_to_eav_h",
            "mean of their A(8)²",
            "A(8) = 0.5 m/s²",
            |d| d.hours_to_eav_h,
        ),
        (
            "hours_to_vdv_eav",
            "the VDV action value",
            "hours_to_vdv_eav_h",
            "mean of their VDV⁴",
            "VDV = 9.1 m/s^1.75",
            |d| d.hours_to_vdv_eav_h,
        ),
    ];
    for (name, what, column, mean, value, of) in hours {
        // A day has 24 hours: a ride that needs more never reaches the value in a day.
        let never: Vec<String> = days
            .iter()
            .filter(|d| of(&d.exposure) > DAY_HOURS)
            .map(|d| format!("{} at {} km/h", d.roughness_class, d.speed_kmh))
            .collect();
        let series = classes
            .iter()
            .enumerate()
            .map(|(c, class)| {
                let points: Vec<(f64, f64)> = days
                    .iter()
                    .filter(|d| d.roughness_class == *class && of(&d.exposure) <= DAY_HOURS)
                    .map(|d| (d.speed_kmh, of(&d.exposure)))
                    .collect();
                let mark = if points.len() > 1 { Mark::Line } else { Mark::Points };
                Series { name: format!("class {class}"), colour: c, mark, points }
            })
            .collect();
        section = section.figure(Figure {
            name: name.into(),
            title: format!("Hours a day to {what}"),
            caption: format!(
                "analysis/daily_exposure: {column} per roughness_class and speed_kmh, a working day spread over the \
                 rides of each (the {mean}); shaded: the value is reached within an 8-hour day.{}",
                match never.is_empty() {
                    true => String::new(),
                    false => format!(" Not reached within 24 hours, so not drawn: {}.", never.join(", ")),
                }
            ),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear("speed (km/h)"),
                y: Axis::log(format!("hours to {value} (h)")),
                series,
                bands: vec![Band {
                    label: "reached within an 8-hour day".into(),
                    lo: f64::NEG_INFINITY,
                    hi: 8.0,
                    vertical: false,
                    warning: true,
                }],
                markers: vec![],
            }),
        });
    }
    Ok(section)
}
