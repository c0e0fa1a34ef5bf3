//! `report`: the source study's figures and tables drawn from any complete dataset, plus the
//! model's own responses, as one self-contained HTML page (figures inline as SVG) and each
//! figure as SVG and PNG. A section whose data the dataset lacks says so in one line.

pub mod figure;
mod holding;
mod html;
mod population;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;

use crate::analysis::analyze::{
    analyze_tables, open_complete, read_tables, riding_time_text, Analysis, MsiKind, MsiTimeFit, RideSeries,
    ANALYZED_TABLES, MSI_LEVELS_PCT,
};
use crate::dsp::psd::Welch;
use crate::error::{Error, Result};
use crate::metrics::comfort::{ComfortLevel, COMFORT_THRESHOLDS_M_S2};
use crate::metrics::exposure::DailyExposure;
use crate::model::modal::analyze as modal_analysis;
use crate::model::response::{RigidSeat, C64};
use crate::model::{LinearModel, Params};
use crate::output::dataset::{write_atomic, Manifest};
use crate::output::table::{column_f64, column_str, read_parquet};
use crate::scenario::SpeedKey;
use figure::{Axis, Band, Figure, Mark, Marker, Plot, Series};
pub use html::Section;

/// Resolution of the PSD of a recorded ride (Hz).
const RIDE_PSD_RESOLUTION_HZ: f64 = 0.1;
/// Seconds of a recorded ride drawn as a time history.
const RIDE_WINDOW_S: f64 = 10.0;
/// Sample spacing the time history is drawn at (s): 200 points per second.
const RIDE_DRAW_DT_S: f64 = 0.005;

/// What to draw where the dataset offers a choice.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The roughness class of the segment spectra (default: the roughest in the dataset).
    pub class: Option<String>,
    /// The speed of the segment spectra (default: the class's highest) and of the model's
    /// frequency responses (default: the dataset's median speed), km/h.
    pub speed_kmh: Option<f64>,
    /// A time history written by `ridesweep ride`, drawn for `segment`.
    pub ride: Option<PathBuf>,
    pub segment: String,
    /// The MSI drawn and correlated.
    pub msi: MsiKind,
}

/// What was written.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    pub index: PathBuf,
    pub figures: usize,
    /// Sections left out, each with the one line the page shows.
    pub absent: Vec<String>,
}

/// The dataset's tables, read once.
struct Data {
    manifest: Manifest,
    analysis: Analysis,
    scenarios: Vec<RecordBatch>,
    organs: Vec<RecordBatch>,
    dose: Vec<RecordBatch>,
    sensitivity: Vec<RecordBatch>,
    spectra: Vec<RecordBatch>,
}

/// The scenario columns every section uses.
struct Rides {
    id: Vec<i64>,
    class: Vec<String>,
    /// Any ride drives a speed profile.
    has_profiles: bool,
    speed_kmh: Vec<f64>,
    kind: Vec<String>,
    duration_s: Vec<f64>,
    distance_m: Vec<f64>,
}

impl Rides {
    fn read(batches: &[RecordBatch]) -> Result<Self> {
        // A speed-profile ride is drawn at its mean speed.
        let series = RideSeries::read(batches)?;
        Ok(Rides {
            id: column_f64(batches, "scenario_id")?.iter().map(|&v| v as i64).collect(),
            has_profiles: series.has_profiles(),
            class: series.label,
            speed_kmh: column_f64(batches, "speed_kmh")?,
            kind: column_str(batches, "ride_kind")?,
            duration_s: column_f64(batches, "duration_s")?,
            distance_m: column_f64(batches, "distance_m")?,
        })
    }

    fn classes(&self) -> Vec<String> {
        distinct(self.class.iter().cloned())
    }

    fn row_of(&self) -> BTreeMap<i64, usize> {
        self.id.iter().enumerate().map(|(i, &id)| (id, i)).collect()
    }
}

fn distinct<T: PartialOrd + Clone>(values: impl Iterator<Item = T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for v in values {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    out
}

/// Mean of `y` per speed (one [`SpeedKey`]) among the rows `keep` selects, ascending in speed.
fn mean_by_speed(speed_kmh: &[f64], y: &[f64], keep: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    mean_by(speed_kmh, SpeedKey::of, y, keep)
}

/// Mean of `y` per group of `x` (rows whose `x` has one `key`) among the rows `keep` selects,
/// ascending in x.
fn mean_by<K: Ord>(x: &[f64], key: impl Fn(f64) -> K, y: &[f64], keep: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    let mut groups: BTreeMap<K, (f64, f64, usize)> = BTreeMap::new();
    for i in (0..x.len()).filter(|&i| keep(i) && y[i].is_finite()) {
        let g = groups.entry(key(x[i])).or_insert((x[i], 0.0, 0));
        g.1 += y[i];
        g.2 += 1;
    }
    let mut out: Vec<(f64, f64)> = groups.values().map(|&(x, s, n)| (x, s / n as f64)).collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// A figure's file name from a label that may hold a series name ("B · bump 0.075x3.7 m …"):
/// letters, digits, `.` and `-` kept, every other run of characters one `_`.
fn file_stem(label: &str) -> String {
    let mut stem = String::new();
    for c in label.chars() {
        match c.is_ascii_alphanumeric() || c == '.' || c == '-' {
            true => stem.push(c),
            false if !stem.ends_with('_') => stem.push('_'),
            false => {}
        }
    }
    stem
}

/// Write `dir/report/`: `index.html`, and every figure as SVG and PNG.
pub fn write_report(dir: &Path, options: &ReportOptions) -> Result<ReportSummary> {
    let (manifest, sections) = build_sections(dir, options)?;
    // Written beside and swapped in whole: no half-written report, no stale figure of an
    // earlier one.
    let out = dir.join(".report-partial");
    if out.exists() {
        std::fs::remove_dir_all(&out).map_err(|e| Error::io(&out, "remove", e))?;
    }
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", e))?;
    let mut figures = 0;
    let mut svgs: BTreeMap<String, String> = BTreeMap::new();
    for f in sections.iter().flat_map(|s| &s.figures) {
        let svg = f.svg()?;
        write_atomic(&out.join(format!("{}.svg", f.name)), svg.as_bytes())?;
        f.png(&out.join(format!("{}.png", f.name)))?;
        svgs.insert(f.name.clone(), svg);
        figures += 1;
    }
    let page = html::page(&manifest, dir, &sections, &svgs);
    write_atomic(&out.join("index.html"), page.as_bytes())?;
    let report = dir.join("report");
    if report.exists() {
        std::fs::remove_dir_all(&report).map_err(|e| Error::io(&report, "remove", e))?;
    }
    std::fs::rename(&out, &report).map_err(|e| Error::io(&report, "create", e))?;
    let index = report.join("index.html");
    let absent = sections.iter().filter_map(|s| s.absent.clone()).collect();
    Ok(ReportSummary { index, figures, absent })
}

/// Every section of the report of the dataset in `dir` (runs `analyze` on the same tables,
/// which writes `dir/analysis/`), with its figures as data.
pub fn build_sections(dir: &Path, options: &ReportOptions) -> Result<(Manifest, Vec<Section>)> {
    let (dataset, manifest) = open_complete(dir)?;
    let mut names = ANALYZED_TABLES.to_vec();
    names.push("spectra");
    let mut tables = read_tables(&dataset, &manifest, &names)?;
    let analysis = analyze_tables(&dataset, &manifest, &tables, options.msi)?;
    let mut take = |name: &str| tables.remove(name).unwrap_or_default();
    let data = Data {
        analysis,
        scenarios: take("scenarios"),
        organs: take("organs"),
        dose: take("dose"),
        sensitivity: take("sensitivity"),
        spectra: take("spectra"),
        manifest,
    };
    let rides = Rides::read(&data.scenarios)?;
    let sections = vec![
        comfort(&data, &rides)?,
        sickness(&data, &rides)?,
        exposure(&data)?,
        organs(&data, &rides, options)?,
        holding::road_holding(&data, &rides)?,
        design_factors(&data)?,
        population::population(&data)?,
        wavelengths(&data, &rides)?,
        model(&data, &rides, options)?,
    ];
    Ok((data.manifest, sections))
}

fn comfort(data: &Data, rides: &Rides) -> Result<Section> {
    let ovtv = column_f64(&data.scenarios, "ovtv_m_s2")?;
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
        plot: Plot::Xy { x: Axis::linear("speed (km/h)"), y: Axis::linear("OVTV (m/s²)"), series, bands, markers },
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
struct SpeedMetric {
    column: &'static str,
    /// Its figures' names start with this.
    short: &'static str,
    label: &'static str,
    unit: &'static str,
}

/// `values` (of `metric`) against speed for the `kind` rides ("distance" or "duration") of the
/// longest such ride, the mean over seeds per class (a profile its own series); None where
/// there are no `kind` rides.
fn against_speed(rides: &Rides, values: &[f64], kind: &str, metric: &SpeedMetric) -> Option<Figure> {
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
        plot: Plot::Xy {
            x: Axis::linear("speed (km/h)"),
            y: Axis::linear(format!("{} ({})", metric.label, metric.unit)),
            series,
            bands: vec![],
            markers: vec![],
        },
    })
}

/// The hours of a day: more hours a day to a value means it is never reached.
const DAY_HOURS: f64 = 24.0;

/// Hours a day to the Directive 2002/44/EC action values (A(8) and VDV) against speed, per
/// class: the day `analyze` spreads over each class and speed's rides (nothing for datasets
/// written before the exposure columns).
fn exposure(data: &Data) -> Result<Section> {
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
            plot: Plot::Xy {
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
            },
        });
    }
    Ok(section)
}

/// The riding time a working day is drawn to (h).
const DAY_H: f64 = 8.0;

fn sickness(data: &Data, rides: &Rides) -> Result<Section> {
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
        let fore_aft = column_f64(&data.scenarios, "msdv_x_m_s15")?;
        let metric = SpeedMetric { column: "msdv_x_m_s15", short: "msdv_x", label: "fore-aft MSDV", unit: "m/s^1.5" };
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
         paper's straight line MSI = a + b·t beside it (* beyond the longest ride, an extrapolation)",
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
    let speeds = distinct(rides.speed_kmh.iter().copied().filter(|v| v.is_finite()));
    let edges: Vec<String> = speeds.iter().map(|v| format!("{v} km/h: {:.2} Hz", v / 3.6 * n_lo)).collect();
    let below = data
        .analysis
        .wavelengths
        .iter()
        .filter(|w| w.metric == "msdv_m_s15")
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

/// MSI against riding time at the speed with the most checkpoints: the checkpoints with both
/// fitted laws, then both laws carried to a working day.
fn msi_against_time(data: &Data, rides: &Rides, section: Section) -> Result<Section> {
    let kind = data.analysis.msi;
    let ids = column_f64(&data.dose, "scenario_id")?;
    let t = column_f64(&data.dose, "t_s")?;
    let dose_msi = column_f64(&data.dose, kind.column())?;
    let row_of = rides.row_of();
    let mut per_speed: BTreeMap<SpeedKey, usize> = BTreeMap::new();
    for &id in &ids {
        if let Some(&r) = row_of.get(&(id as i64)) {
            if rides.kind[r] == "duration" {
                *per_speed.entry(SpeedKey::of(rides.speed_kmh[r])).or_default() += 1;
            }
        }
    }
    let Some((&key, _)) = per_speed.iter().max_by_key(|(_, &n)| n) else {
        return Ok(section.absent_line("no dose checkpoints of duration rides: MSI against riding time is not drawn"));
    };
    let speed = key.speed_kmh();
    let fits: Vec<(usize, &MsiTimeFit)> = rides
        .classes()
        .iter()
        .enumerate()
        .filter_map(|(c, class)| {
            let fit = data.analysis.msi_time.iter().find(|f| f.roughness_class == *class && f.speed_kmh == speed)?;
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
                (rides.kind[r] == "duration" && rides.speed_kmh[r] == speed && rides.class[r] == *class)
                    .then_some((t[i] / 60.0, dose_msi[i]))
            })
            .collect();
        series.push(Series { name: format!("class {class}: checkpoints"), colour: c, mark: Mark::Points, points });
        if let Some((_, fit)) = fits.iter().find(|(k, _)| *k == c) {
            series.extend(curves(fit, c, fit.max_time_s, 60.0));
        }
    }
    let xy = |x: &str, series: Vec<Series>| Plot::Xy {
        x: Axis::linear(x),
        y: Axis::linear(format!("{} (%)", kind.label())),
        series,
        bands: vec![],
        markers: vec![],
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
             most {:.0} s, extrapolated to {DAY_H} h. After {DAY_H} h the line gives {} by the law.",
            fits.iter().map(|(_, f)| f.max_time_s).fold(0.0, f64::max),
            departures.join("; ")
        ),
        plot: xy("riding time (h)", series),
    }))
}

fn organs(data: &Data, rides: &Rides, options: &ReportOptions) -> Result<Section> {
    let mut section = Section::new("organs", "Organs").text(
        "Vibration risk to organs: the peak of each organ segment's acceleration PSD inside the organ's \
         natural-frequency band (the paper's Table 2), against speed, and how roughness, speed and riding \
         time correlate with it.",
    );
    let ids = column_f64(&data.organs, "scenario_id")?;
    let names = column_str(&data.organs, "organ")?;
    let peaks = column_f64(&data.organs, "peak_psd_m2_s4_hz")?;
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
            plot: Plot::Xy {
                x: Axis::linear("speed (km/h)"),
                y: Axis::log("peak PSD (m²/s⁴/Hz)"),
                series,
                bands: vec![],
                markers: vec![],
            },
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
        plot: Plot::Bars {
            value: Axis::linear("partial correlation r").over(-1.0, 1.0),
            categories: responses.clone(),
            groups: factors,
            values,
            errors: vec![],
        },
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
    let speeds = distinct((0..rides.id.len()).filter(|&i| rides.class[i] == class).map(|i| rides.speed_kmh[i]));
    let speed = options.speed_kmh.or_else(|| speeds.last().copied()).unwrap_or(f64::NAN);
    if !speeds.contains(&speed) {
        let list: Vec<String> = speeds.iter().map(|s| s.to_string()).collect();
        return Err(Error::input(format!("--speed-kmh {speed}: class {class} has rides at {} km/h", list.join(", "))));
    }
    // The longest ride of that class and speed, lowest scenario id first.
    let Some(row) = (0..rides.id.len())
        .filter(|&i| rides.class[i] == class && rides.speed_kmh[i] == speed)
        .max_by(|&a, &b| rides.duration_s[a].total_cmp(&rides.duration_s[b]).then(rides.id[b].cmp(&rides.id[a])))
    else {
        return Ok(section);
    };
    let id = rides.id[row];
    let spectra_ids = column_f64(&data.spectra, "scenario_id")?;
    let spectra_segment = column_str(&data.spectra, "segment")?;
    let freq = column_f64(&data.spectra, "freq_hz")?;
    let psd = column_f64(&data.spectra, "psd_m2_s4_hz")?;
    let organ_ids = column_f64(&data.organs, "scenario_id")?;
    let organ = column_str(&data.organs, "organ")?;
    let organ_segment = column_str(&data.organs, "segment")?;
    let lo = column_f64(&data.organs, "band_lo_hz")?;
    let hi = column_f64(&data.organs, "band_hi_hz")?;
    let peak_f = column_f64(&data.organs, "peak_freq_hz")?;
    let peak = column_f64(&data.organs, "peak_psd_m2_s4_hz")?;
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
                label: format!("{} peak {:.2} Hz", organ[i].replace('_', " "), peak_f[i]),
                x: peak_f[i],
                y: peak[i],
                colour: k + 1,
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
            plot: Plot::Xy {
                x: Axis::linear("frequency (Hz)"),
                y: Axis::log("PSD (m²/s⁴/Hz)"),
                series: vec![Series { name: format!("scenario {id}"), colour: 0, mark: Mark::Line, points }],
                bands,
                markers,
            },
        });
    }
    Ok(section)
}

/// Time history and PSD of one segment from a `ridesweep ride` file, the segment's organ bands
/// shaded (the source paper's Figure 8).
fn ride_figures(path: &Path, segment: &str, organs: &[RecordBatch], section: Section) -> Result<Section> {
    let (_, batches) = read_parquet(path)?;
    let column = format!("a_{segment}_m_s2");
    let t = column_f64(&batches, "t_s").map_err(|e| e.context(path.display()))?;
    let a = column_f64(&batches, &column).map_err(|e| {
        Error::input(format!(
            "{}: no column {column}: --segment names a driver segment ({})",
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
    let top = column_f64(organs, "band_hi_hz")?.into_iter().fold(0.0, f64::max);
    let spectrum: Vec<(f64, f64)> =
        (1..psd.len()).map(|k| (welch.frequency(k), psd[k])).take_while(|(f, _)| *f <= top).collect();
    let names = column_str(organs, "organ")?;
    let segments = column_str(organs, "segment")?;
    let (lo, hi) = (column_f64(organs, "band_lo_hz")?, column_f64(organs, "band_hi_hz")?);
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
            caption: format!("{file}: {column} against t_s (drawn every {RIDE_DRAW_DT_S} s)."),
            plot: Plot::Xy {
                x: Axis::linear("time (s)"),
                y: Axis::linear("acceleration (m/s²)"),
                series: vec![Series { name: name.clone(), colour: 0, mark: Mark::Line, points: history }],
                bands: vec![],
                markers: vec![],
            },
        })
        .figure(Figure {
            name: "ride_psd".into(),
            title: format!("{name} acceleration PSD of the recorded ride"),
            caption: format!(
                "{file}: Welch PSD of {column} over the whole record (Hann, 50 % overlap, {:.3} Hz bins); shaded:                  the organ bands of this segment.",
                welch.resolution_hz()
            ),
            plot: Plot::Xy {
                x: Axis::linear("frequency (Hz)"),
                y: Axis::log("PSD (m²/s⁴/Hz)"),
                series: vec![Series { name: name.clone(), colour: 1, mark: Mark::Line, points: spectrum }],
                bands,
                markers: vec![],
            },
        }))
}

fn design_factors(data: &Data) -> Result<Section> {
    let section = Section::new("factors", "Design factors");
    let paths = &data.manifest.factor_paths;
    if paths.is_empty() {
        return Ok(section.absent_line("the sweep has no [factors]: no design-factor figures"));
    }
    let columns: Vec<String> = paths.iter().map(|p| crate::output::schema::factor_column(p)).collect();
    let responses = ["ovtv_m_s2", data.analysis.msi.column(), "aw_seat_z_m_s2"];
    let values: Vec<Vec<f64>> = columns
        .iter()
        .map(|c| {
            responses
                .iter()
                .map(|r| {
                    data.analysis
                        .partial_correlations
                        .iter()
                        .find(|p| p.response == *r && p.factor == *c)
                        .map_or(f64::NAN, |p| p.r)
                })
                .collect()
        })
        .collect();
    // A tornado: the factor that moves OVTV most on top (rows are drawn bottom up).
    let mut order: Vec<usize> = (0..paths.len()).collect();
    order.sort_by(|&a, &b| values[a][0].abs().total_cmp(&values[b][0].abs()));
    let mut section = section
        .text("How each design factor moves comfort and sickness, controlling for roughness, speed and time.")
        .figure(Figure {
            name: "factors_tornado".into(),
            title: "Design factors: partial correlations".into(),
            caption: format!(
                "analyze: partial r of ovtv_m_s2, {} and aw_seat_z_m_s2 with each design factor, the factor with the \
                 largest |r| on OVTV on top.",
                data.analysis.msi.column()
            ),
            plot: Plot::Bars {
                value: Axis::linear("partial correlation r").over(-1.0, 1.0),
                categories: order.iter().map(|&i| paths[i].clone()).collect(),
                groups: responses.iter().map(|r| r.to_string()).collect(),
                values: order.iter().map(|&i| values[i].clone()).collect(),
                errors: vec![],
            },
        });
    let ovtv = column_f64(&data.scenarios, "ovtv_m_s2")?;
    for (k, (path, column)) in paths.iter().zip(&columns).enumerate() {
        let x = column_f64(&data.scenarios, column)?;
        section = section.figure(Figure {
            name: format!("factor_{k}"),
            title: format!("OVTV against {path}"),
            caption: format!("scenarios: ovtv_m_s2 of every ride against {column}."),
            plot: Plot::Xy {
                x: Axis::linear(path.clone()),
                y: Axis::linear("OVTV (m/s²)"),
                series: vec![Series {
                    name: "one ride".into(),
                    colour: k,
                    mark: Mark::Points,
                    points: x.iter().copied().zip(ovtv.iter().copied()).collect(),
                }],
                bands: vec![],
                markers: vec![],
            },
        });
    }
    Ok(section)
}

fn wavelengths(data: &Data, rides: &Rides) -> Result<Section> {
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

/// Log-spaced frequencies from `lo` to `hi` Hz.
fn frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64)).collect()
}

/// Rates (Hz) as "0.41 and 213 Hz".
fn join_hz(rates: &[f64]) -> String {
    let parts: Vec<String> = rates.iter().map(|r| crate::output::text::number(*r, 3)).collect();
    format!("{} Hz", parts.join(" and "))
}

fn model(data: &Data, rides: &Rides, options: &ReportOptions) -> Result<Section> {
    let table: toml::Table =
        data.manifest.params_toml.parse().map_err(|e| Error::input(format!("manifest.json: params_toml: {e}")))?;
    let params = Params::from_table(table, "the dataset's parameters")?;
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
    let seat = RigidSeat::new(&params);
    let f = frequencies(0.5, 20.0, 300);
    let whole_body = Figure {
        name: "rigid_seat".into(),
        title: "The driver on a rigid seat".into(),
        caption: "The linear model of the dataset's parameters: seat-to-head transmissibility and normalised \
                  apparent mass (apparent mass / static mass on the seat) against frequency."
            .into(),
        plot: Plot::Xy {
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
        },
    };
    let speeds = distinct(rides.speed_kmh.iter().copied());
    let speed_kmh = options.speed_kmh.unwrap_or_else(|| speeds.get(speeds.len() / 2).copied().unwrap_or(80.0));
    let full = LinearModel::full(&params);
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
    let road = Figure {
        name: "road_response".into(),
        title: format!("Acceleration per unit road displacement at {speed_kmh} km/h"),
        caption: format!(
            "The linear model of the dataset's parameters: |acceleration| per metre of one road profile under all \
             four wheels (rear wheels {delay_s:.3} s later), for the body and the driver's segments."
        ),
        plot: Plot::Xy {
            x: Axis::log("frequency (Hz)"),
            y: Axis::log("|a / road| (m/s² per m)"),
            series,
            bands: vec![],
            markers: vec![],
        },
    };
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
