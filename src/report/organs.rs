//! The paper's organ band-peak indicator: PSD peaks in each organ's band against speed, the
//! segment spectra, and a recorded ride's time history and spectrum.

use std::path::Path;

use arrow_array::RecordBatch;

use super::data::{distinct, distinct_speeds, file_stem, mean_by_speed, Data, ReportOptions, Rides};
use super::figure::{Axis, Band, BarPlot, Figure, Mark, Marker, Plot, Series, XyPlot};
use super::html::Section;
use crate::dsp::psd::Welch;
use crate::error::{Error, Result};
use crate::output::columns as column;
use crate::output::table::{column_bool, column_f64, column_str, read_parquet};
use crate::scenario::SpeedKey;

/// Resolution of the PSD of a recorded ride (Hz).
const RIDE_PSD_RESOLUTION_HZ: f64 = 0.1;

/// Seconds of a recorded ride drawn as a time history.
const RIDE_WINDOW_S: f64 = 10.0;

/// Sample spacing the time history is drawn at (s): 200 points per second.
const RIDE_DRAW_DT_S: f64 = 0.005;

pub(super) fn organs(data: &Data, rides: &Rides, options: &ReportOptions) -> Result<Section> {
    let mut section = Section::new("organs", "Organs").text(
        "The paper's organ band-peak indicator: the peak of each organ segment's acceleration PSD inside \
         the organ's natural-frequency band (the paper's Table 2), against speed, and how roughness, speed and \
         riding time correlate with it. An indicator, not a risk: no dose–response stands behind it, and the \
         segments are lumped masses, not organs (the liver is read on the 0.5 kg diaphragm segment).",
    );
    let ids = column_f64(&data.organs, column::SCENARIO_ID)?;
    let names = column_str(&data.organs, column::ORGAN)?;
    let peaks = column_f64(&data.organs, column::PEAK_PSD)?;
    let classes = rides.classes();
    let class = options.class.clone().or_else(|| classes.last().cloned());
    let Some(class) = class else { return Ok(section.absent_line("no rides")) };
    if !classes.contains(&class) {
        return Err(Error::input(format!("--class {class}: the dataset has classes {}", classes.join(", "))));
    }
    let row_of = rides.row_of();
    let speeds: Vec<f64> =
        ids.iter().map(|id| row_of.get(&(*id as i64)).map_or(f64::NAN, |&r| rides.speed_kmh[r])).collect();
    let organ_names = distinct(names.iter().cloned());
    for drawn in &classes {
        let series = organ_names
            .iter()
            .enumerate()
            .map(|(o, organ)| Series {
                name: organ.replace('_', " "),
                colour: o,
                mark: Mark::Line,
                points: mean_by_speed(&speeds, &peaks, |i| {
                    names[i] == *organ && row_of.get(&(ids[i] as i64)).is_some_and(|&r| rides.class[r] == *drawn)
                }),
            })
            .collect();
        section = section.figure(Figure {
            name: file_stem(&format!("organ_peaks_{drawn}")),
            title: format!("Organ in-band PSD peaks against speed, class {drawn}"),
            caption: format!(
                "organs: peak_psd_m2_s4_hz per organ of the class {drawn} rides, mean over rides per speed_kmh."
            ),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear("speed (km/h)"),
                y: Axis::log("peak PSD (m²/s⁴/Hz)"),
                series,
                bands: vec![],
                markers: vec![],
            }),
        });
    }
    section = segment_spectra(data, rides, &class, options, section)?;
    section = match &options.ride {
        Some(path) => ride_figures(path, &options.segment, &data.organs, section)?,
        None => section.absent_line(
            "no ride time history: record one with `ridesweep ride SCENARIO --id N --out FILE` and pass `--ride FILE`",
        ),
    };
    let factors = distinct(data.analysis.partial_correlations.iter().map(|p| p.factor.clone()));
    let responses = distinct(data.analysis.partial_correlations.iter().map(|p| p.response.clone()));
    let values = responses
        .iter()
        .map(|r| {
            factors
                .iter()
                .map(|f| {
                    data.analysis
                        .partial_correlations
                        .iter()
                        .find(|p| p.response == *r && p.factor == *f)
                        .map_or(f64::NAN, |p| p.r)
                })
                .collect()
        })
        .collect();
    Ok(section.figure(Figure {
        name: "partial_correlations".into(),
        title: "Partial correlations of each response with each factor".into(),
        caption: "analyze: partial r of every response (rows) with every factor (bars), controlling for the \
                  other factors, over all rides."
            .into(),
        plot: Plot::Bars(BarPlot {
            value: Axis::linear("partial correlation r").over(-1.0, 1.0),
            categories: responses.clone(),
            groups: factors,
            values,
            errors: vec![],
        }),
    }))
}

/// The segment PSDs of one ride of `class` at the chosen speed (default: the highest), each
/// with its organs' bands shaded and their in-band peaks (the `organs` rows) marked.
fn segment_spectra(
    data: &Data,
    rides: &Rides,
    class: &str,
    options: &ReportOptions,
    section: Section,
) -> Result<Section> {
    if data.spectra.iter().map(RecordBatch::num_rows).sum::<usize>() == 0 {
        return Ok(section.absent_line(
            "no spectra table rows: set `spectra = true` in the scenario file's [output] for the segment PSD figures",
        ));
    }
    let speeds = distinct_speeds((0..rides.id.len()).filter(|&i| rides.class[i] == class).map(|i| rides.speed_kmh[i]));
    let speed = options.speed_kmh.or_else(|| speeds.last().copied()).unwrap_or(f64::NAN);
    if !speeds.iter().any(|&s| SpeedKey::same(s, speed)) {
        let list: Vec<String> = speeds.iter().map(|s| s.to_string()).collect();
        return Err(Error::input(format!("--speed-kmh {speed}: class {class} has rides at {} km/h", list.join(", "))));
    }
    // The longest ride of that class and speed, lowest scenario id first.
    let Some(row) = (0..rides.id.len())
        .filter(|&i| rides.class[i] == class && SpeedKey::same(rides.speed_kmh[i], speed))
        .max_by(|&a, &b| rides.duration_s[a].total_cmp(&rides.duration_s[b]).then(rides.id[b].cmp(&rides.id[a])))
    else {
        return Ok(section);
    };
    let id = rides.id[row];
    let spectra_ids = column_f64(&data.spectra, column::SCENARIO_ID)?;
    let spectra_segment = column_str(&data.spectra, column::SEGMENT)?;
    let freq = column_f64(&data.spectra, column::FREQ_HZ)?;
    let psd = column_f64(&data.spectra, column::PSD)?;
    let organ_ids = column_f64(&data.organs, column::SCENARIO_ID)?;
    let organ = column_str(&data.organs, column::ORGAN)?;
    let organ_segment = column_str(&data.organs, column::SEGMENT)?;
    let lo = column_f64(&data.organs, column::BAND_LO_HZ)?;
    let hi = column_f64(&data.organs, column::BAND_HI_HZ)?;
    let peak_f = column_f64(&data.organs, column::PEAK_FREQ_HZ)?;
    let peak = column_f64(&data.organs, column::PEAK_PSD)?;
    // Datasets written before the flag: none marked.
    let at_edge = column_bool(&data.organs, column::PEAK_AT_BAND_EDGE).unwrap_or_else(|_| vec![false; peak.len()]);
    let mut section = section;
    for segment in distinct(organ_segment.iter().cloned()) {
        let points: Vec<(f64, f64)> = (0..psd.len())
            .filter(|&i| spectra_ids[i] as i64 == id && spectra_segment[i] == segment && freq[i] > 0.0)
            .map(|i| (freq[i], psd[i]))
            .collect();
        let members: Vec<usize> =
            (0..organ.len()).filter(|&i| organ_ids[i] as i64 == id && organ_segment[i] == segment).collect();
        let bands = members
            .iter()
            .map(|&i| Band { label: organ[i].replace('_', " "), lo: lo[i], hi: hi[i], vertical: true, warning: false })
            .collect();
        let markers = members
            .iter()
            .enumerate()
            .map(|(k, &i)| Marker {
                label: match at_edge[i] {
                    true => format!(
                        "{} {:.2} Hz: at the band edge (no resonance inside)",
                        organ[i].replace('_', " "),
                        peak_f[i]
                    ),
                    false => format!("{} peak {:.2} Hz", organ[i].replace('_', " "), peak_f[i]),
                },
                x: peak_f[i],
                y: peak[i],
                colour: k + 1,
                level: false,
            })
            .collect();
        let organs: Vec<String> = members.iter().map(|&i| organ[i].replace('_', " ")).collect();
        section = section.figure(Figure {
            name: format!("psd_{segment}"),
            title: format!("{} acceleration PSD: class {class}, {speed} km/h", segment.replace('_', " ")),
            caption: format!(
                "spectra: psd_m2_s4_hz of segment {segment} for scenario {id} ({:.0} s ride); shaded: the bands of                  {} (organs table), crosses: their in-band peaks.",
                rides.duration_s[row],
                organs.join(", ")
            ),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear("frequency (Hz)"),
                y: Axis::log("PSD (m²/s⁴/Hz)"),
                series: vec![Series { name: format!("scenario {id}"), colour: 0, mark: Mark::Line, points }],
                bands,
                markers,
            }),
        });
    }
    Ok(section)
}

/// Time history and PSD of one segment from a `ridesweep ride` file, the segment's organ bands
/// shaded (the source paper's Figure 8).
fn ride_figures(path: &Path, segment: &str, organs: &[RecordBatch], section: Section) -> Result<Section> {
    let (_, batches) = read_parquet(path)?;
    let wanted = format!("a_{segment}_m_s2");
    let t = column_f64(&batches, column::T_S).map_err(|e| e.context(path.display()))?;
    let a = column_f64(&batches, &wanted).map_err(|e| {
        Error::input(format!(
            "{}: no column {wanted}: --segment names a driver segment ({})",
            path.display(),
            e.message
        ))
    })?;
    if t.len() < 2 || t[1] <= t[0] {
        return Err(Error::input(format!(
            "{}: expected a time history (t_s rising), found {} rows",
            path.display(),
            t.len()
        )));
    }
    let dt = t[1] - t[0];
    let fs = 1.0 / dt;
    let welch = Welch::new(Welch::nperseg_for(fs, RIDE_PSD_RESOLUTION_HZ), fs);
    if a.len() < welch.nperseg() {
        return Err(Error::input(format!(
            "{}: {} samples; the PSD at {RIDE_PSD_RESOLUTION_HZ} Hz resolution needs at least {} ({:.0} s)",
            path.display(),
            a.len(),
            welch.nperseg(),
            welch.nperseg() as f64 * dt
        )));
    }
    let shown = (RIDE_WINDOW_S / dt).round() as usize;
    let stride = ((RIDE_DRAW_DT_S / dt).round() as usize).max(1);
    let history: Vec<(f64, f64)> = (0..a.len().min(shown)).step_by(stride).map(|i| (t[i], a[i])).collect();
    let psd = welch.auto(&a);
    let top = column_f64(organs, column::BAND_HI_HZ)?.into_iter().fold(0.0, f64::max);
    let spectrum: Vec<(f64, f64)> =
        (1..psd.len()).map(|k| (welch.frequency(k), psd[k])).take_while(|(f, _)| *f <= top).collect();
    let names = column_str(organs, column::ORGAN)?;
    let segments = column_str(organs, column::SEGMENT)?;
    let (lo, hi) = (column_f64(organs, column::BAND_LO_HZ)?, column_f64(organs, column::BAND_HI_HZ)?);
    let mut bands: Vec<Band> = Vec::new();
    for i in (0..names.len()).filter(|&i| segments[i] == segment) {
        if !bands.iter().any(|b| b.label == names[i].replace('_', " ")) {
            bands.push(Band {
                label: names[i].replace('_', " "),
                lo: lo[i],
                hi: hi[i],
                vertical: true,
                warning: false,
            });
        }
    }
    let file = path.display().to_string();
    let name = segment.replace('_', " ");
    Ok(section
        .figure(Figure {
            name: "ride_history".into(),
            title: format!("{name} acceleration: the first {RIDE_WINDOW_S} s of the recorded ride"),
            caption: format!("{file}: {wanted} against t_s (drawn every {RIDE_DRAW_DT_S} s)."),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear("time (s)"),
                y: Axis::linear("acceleration (m/s²)"),
                series: vec![Series { name: name.clone(), colour: 0, mark: Mark::Line, points: history }],
                bands: vec![],
                markers: vec![],
            }),
        })
        .figure(Figure {
            name: "ride_psd".into(),
            title: format!("{name} acceleration PSD of the recorded ride"),
            caption: format!(
                "{file}: Welch PSD of {wanted} over the whole record (Hann, 50 % overlap, {:.3} Hz bins); shaded:                  the organ bands of this segment.",
                welch.resolution_hz()
            ),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear("frequency (Hz)"),
                y: Axis::log("PSD (m²/s⁴/Hz)"),
                series: vec![Series { name: name.clone(), colour: 1, mark: Mark::Line, points: spectrum }],
                bands,
                markers: vec![],
            }),
        }))
}
