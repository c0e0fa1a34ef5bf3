//! Which road wavelengths carry comfort and sickness (spectral datasets).

use arrow_array::RecordBatch;

use super::data::{distinct_speeds, mean_by, Data, Rides};
use super::figure::{Axis, Band, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::error::Result;
use crate::output::columns as column;
use crate::output::table::{column_bool, column_f64, column_str};
use crate::scenario::SpeedKey;

pub(super) fn wavelengths(data: &Data, rides: &Rides) -> Result<Section> {
    let section = Section::new("wavelengths", "Road wavelengths");
    if data.sensitivity.iter().map(RecordBatch::num_rows).sum::<usize>() == 0 {
        return Ok(section.absent_line(
            "no sensitivity table rows (a time-path dataset): run with --method spectral for the road-wavelength shares",
        ));
    }
    let ids = column_f64(&data.sensitivity, column::SCENARIO_ID)?;
    let metric = column_str(&data.sensitivity, column::METRIC)?;
    let lo = column_f64(&data.sensitivity, column::BAND_LO_CPM)?;
    let hi = column_f64(&data.sensitivity, column::BAND_HI_CPM)?;
    let share = column_f64(&data.sensitivity, column::SHARE)?;
    let row_of = rides.row_of();
    // Datasets written before the flag: every band counted as generated.
    let in_road = column_bool(&data.sensitivity, column::IN_ROAD_BAND).unwrap_or_else(|_| vec![true; lo.len()]);
    let of_speed =
        |i: usize, speed: f64| row_of.get(&(ids[i] as i64)).is_some_and(|&r| SpeedKey::same(rides.speed_kmh[r], speed));
    let speeds = distinct_speeds(rides.speed_kmh.iter().copied());
    // Below every speed's generated band: the ISO line continued, which no ride's road holds.
    let generated_from = (0..lo.len()).filter(|&i| in_road[i]).map(|i| lo[i]).fold(f64::INFINITY, f64::min);
    let lowest = lo.iter().copied().fold(f64::INFINITY, f64::min);
    let mut section = section.text(
        "Which road wavelengths carry comfort and sickness: the share of each metric's mean square per decade of \
         road spatial frequency, band by band (a band's share over its width, so that a band cut at the road \
         band's edge reads like its neighbours); shaded: below the generated band, where the ISO road goes on \
         but no ride's road holds anything.",
    );
    for m in [column::OVTV, column::MSDV] {
        let series = speeds
            .iter()
            .enumerate()
            .map(|(s, &speed)| {
                // Each band's mean share, keyed by its lower edge, then drawn as a step over it.
                let bands = mean_by(&lo, f64::to_bits, &share, |i| metric[i] == m && of_speed(i, speed));
                let tops = mean_by(&lo, f64::to_bits, &hi, |i| metric[i] == m && of_speed(i, speed));
                let points = bands
                    .iter()
                    .zip(&tops)
                    .flat_map(|(&(lo, share), &(_, hi))| {
                        let per_decade = share / (hi / lo).log10();
                        [(lo, per_decade), (hi, per_decade)]
                    })
                    .collect();
                Series { name: format!("{speed} km/h"), colour: s, mark: Mark::Line, points }
            })
            .collect();
        let bands = match generated_from.is_finite() && generated_from > lowest {
            true => vec![Band {
                label: "below the road band".into(),
                lo: lowest,
                hi: generated_from,
                vertical: true,
                warning: false,
            }],
            false => vec![],
        };
        section = section.figure(Figure {
            name: format!("wavelengths_{m}"),
            title: format!("Share of {m} per road wavelength band"),
            caption: format!(
                "sensitivity: share of {m} per band (band_lo_cpm–band_hi_cpm) over the band's width in decades, \
                 mean over the rides of each speed_kmh; shaded: below the lowest in_road_band band."
            ),
            plot: Plot::Xy(XyPlot {
                x: Axis::log("road spatial frequency (cycles/m)"),
                y: Axis::linear("share of the mean square per decade"),
                series,
                bands,
                markers: vec![],
            }),
        });
    }
    Ok(section)
}
