//! Which road wavelengths carry comfort and sickness (spectral datasets).

use arrow_array::RecordBatch;

use super::data::{distinct, mean_by, Data, Rides};
use super::figure::{Axis, Figure, Mark, Plot, Series};
use super::html::Section;
use crate::error::Result;
use crate::output::table::{column_f64, column_str};

pub(super) fn wavelengths(data: &Data, rides: &Rides) -> Result<Section> {
    let section = Section::new("wavelengths", "Road wavelengths");
    if data.sensitivity.iter().map(RecordBatch::num_rows).sum::<usize>() == 0 {
        return Ok(section.absent_line(
            "no sensitivity table rows (a time-path dataset): run with --method spectral for the road-wavelength shares",
        ));
    }
    let ids = column_f64(&data.sensitivity, "scenario_id")?;
    let metric = column_str(&data.sensitivity, "metric")?;
    let lo = column_f64(&data.sensitivity, "band_lo_cpm")?;
    let hi = column_f64(&data.sensitivity, "band_hi_cpm")?;
    let share = column_f64(&data.sensitivity, "share")?;
    let row_of = rides.row_of();
    let centre: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| (a * b).sqrt()).collect();
    let speeds = distinct(rides.speed_kmh.iter().copied());
    let mut section = section.text(
        "Which road wavelengths carry comfort and sickness: the share of each metric's mean square per band of \
         road spatial frequency (the lowest band continues the ISO road below the generated band).",
    );
    for m in ["ovtv_m_s2", "msdv_m_s15"] {
        let series = speeds
            .iter()
            .enumerate()
            .map(|(s, &speed)| Series {
                name: format!("{speed} km/h"),
                colour: s,
                mark: Mark::Line,
                points: mean_by(&centre, f64::to_bits, &share, |i| {
                    metric[i] == m && row_of.get(&(ids[i] as i64)).is_some_and(|&r| rides.speed_kmh[r] == speed)
                }),
            })
            .collect();
        section = section.figure(Figure {
            name: format!("wavelengths_{m}"),
            title: format!("Share of {m} per road wavelength band"),
            caption: format!(
                "sensitivity: share of {m} per band (band_lo_cpm–band_hi_cpm, drawn at the geometric centre), mean \
                 over the rides of each speed_kmh."
            ),
            plot: Plot::Xy {
                x: Axis::log("road spatial frequency (cycles/m)"),
                y: Axis::linear("share of the mean square"),
                series,
                bands: vec![],
                markers: vec![],
            },
        });
    }
    Ok(section)
}
