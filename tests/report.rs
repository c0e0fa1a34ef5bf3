//! `ridesweep report` on quick.toml's dataset (with a recorded ride): every figure as SVG and
//! PNG in a self-contained page, the figures' data equal to the dataset's, the recorded ride
//! equal to `run`'s, and the page as headless Chromium renders it (ignored unless asked for).

mod common;

use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

use common::{figures_read_as_drawn, refused, report_options, ridesweep, run_quick, stderr, stdout};
use ridesweep::analysis::analyze::analyze;
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_str, read_parquet};
use ridesweep::report::build_sections;
use ridesweep::report::figure::{Plot, XyPlot};

/// The figures of quick.toml's report with a recorded ride: comfort 1, sickness 4, exposure 2,
/// organs (peaks of 3 classes, 11 segment spectra, correlations, the ride's 2), road holding 3
/// (no trade-off chart without factors), model 2.
const QUICK_FIGURES: usize = 31;

/// Scenario 32 of quick.toml: class C, 120 km/h, 120 s, seed 1 (the paper's Figure 8 case).
const RIDE_ID: &str = "32";

/// quick.toml's dataset, a 60 s recording of scenario 32, and the report of both.
fn reported() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = run_quick(dir.path());
        let ride = out.join("ride.parquet");
        let args =
            ["ride", "scenarios/quick.toml", "--id", RIDE_ID, "--seconds", "60", "--out", ride.to_str().unwrap()];
        let o = ridesweep(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = ridesweep(&["report", out.to_str().unwrap(), "--ride", ride.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("figures ->"), "{}", stdout(&o));
        dir
    })
    .path()
}

#[test]
fn report_writes_every_figure_as_svg_and_png_in_a_self_contained_page() {
    let out = reported().join("quick");
    let report = out.join("report");
    let page = std::fs::read_to_string(report.join("index.html")).unwrap();
    let (_, sections) = build_sections(&out, &report_options(Some(out.join("ride.parquet")))).unwrap();
    let figures: Vec<_> = sections.iter().flat_map(|s| &s.figures).collect();
    assert_eq!(figures.len(), QUICK_FIGURES, "{:?}", figures.iter().map(|f| &f.name).collect::<Vec<_>>());
    for f in &figures {
        let svg = std::fs::read_to_string(report.join(format!("{}.svg", f.name))).unwrap();
        assert!(svg.contains("<svg") && svg.contains(&f.title.replace('&', "&amp;")[..10]), "{}", f.name);
        let png = std::fs::read(report.join(format!("{}.png", f.name))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", f.name);
        assert!(png.len() > 10_000, "{}: {} bytes", f.name, png.len());
        assert!(page.contains(&format!("id=\"fig-{}\"", f.name)), "{} is on the page", f.name);
        assert!(!f.caption.is_empty() && page.contains(&f.caption[..20]), "{}: caption", f.name);
    }
    assert_eq!(page.matches("<svg").count(), figures.len(), "every figure inline");
    // Self-contained: nothing fetched from anywhere.
    for banned in ["<script", "<link", "<img", "src=", "url(", "@import"] {
        assert!(!page.contains(banned), "the page contains {banned}");
    }
    let outside: Vec<&str> = page
        .match_indices("http")
        .map(|(i, _)| &page[i..(i + 40).min(page.len())])
        .filter(|s| !s.starts_with("http://www.w3.org/"))
        .collect();
    assert!(outside.is_empty(), "external references: {outside:?}");
    // What this dataset lacks is said in one line each.
    assert!(page.contains("the sweep has no [factors]"), "design factors");
    assert!(page.contains("no sensitivity table rows"), "road wavelengths");
}

#[test]
fn figure_data_are_the_datasets() {
    let out = reported().join("quick");
    let analysis = analyze(&out, Default::default()).unwrap();
    let (_, sections) = build_sections(&out, &report_options(None)).unwrap();
    figures_read_as_drawn(&sections);
    let figure = |name: &str| sections.iter().flat_map(|s| &s.figures).find(|f| f.name == name).unwrap().clone();
    // The critical speeds marked are analyze's.
    let Plot::Xy(XyPlot { markers, .. }) = figure("comfort_ovtv").plot else { panic!("comfort is an x-y plot") };
    let expected: Vec<(f64, f64)> =
        analysis.critical_speeds.iter().filter_map(|c| Some((c.speed_kmh?, c.threshold_m_s2))).collect();
    let drawn: Vec<(f64, f64)> = markers.iter().map(|m| (m.x, m.y)).collect();
    assert_eq!(drawn, expected);
    assert!(!drawn.is_empty());
    // The hours to the exposure action values are analyze's working days, class by class.
    type Hours = fn(&ridesweep::metrics::exposure::DailyExposure) -> f64;
    let hours: [(&str, Hours); 2] =
        [("hours_to_eav", |e| e.hours_to_eav_h), ("hours_to_vdv_eav", |e| e.hours_to_vdv_eav_h)];
    for (name, of) in hours {
        let Plot::Xy(XyPlot { series, .. }) = figure(name).plot else { panic!("an x-y plot") };
        // A class that never reaches the value in a day has no line (and no legend entry).
        let reaching: std::collections::BTreeSet<String> = analysis
            .daily_exposure
            .iter()
            .filter(|d| of(&d.exposure) <= 24.0)
            .map(|d| format!("class {}", d.roughness_class))
            .collect();
        assert_eq!(series.iter().map(|s| s.name.clone()).collect::<std::collections::BTreeSet<_>>(), reaching);
        for s in &series {
            let of_class =
                || analysis.daily_exposure.iter().filter(|d| format!("class {}", d.roughness_class) == s.name);
            // A day has 24 hours: more hours a day to the value is never, and not drawn.
            let days: Vec<(f64, f64)> =
                of_class().map(|d| (d.speed_kmh, of(&d.exposure))).filter(|p| p.1 <= 24.0).collect();
            assert_eq!(s.points, days, "{name}: {}", s.name);
            assert_eq!(of_class().count(), 3, "{name}: {}: three speeds", s.name);
        }
    }
    // The comfort lines are the mean OVTV of each class and speed in the scenarios table.
    let (_, sc) =
        read_parquet(&std::fs::read_dir(out.join("scenarios")).unwrap().next().unwrap().unwrap().path()).unwrap();
    let (class, speed, ovtv) = (
        column_str(&sc, column::ROUGHNESS_CLASS).unwrap(),
        column_f64(&sc, column::SPEED_KMH).unwrap(),
        column_f64(&sc, column::OVTV).unwrap(),
    );
    let Plot::Xy(XyPlot { series, .. }) = figure("comfort_ovtv").plot else { unreachable!() };
    let c_line = series.iter().find(|s| s.name == "class C: mean").unwrap();
    let rows: Vec<f64> = (0..ovtv.len()).filter(|&i| class[i] == "C" && speed[i] == 120.0).map(|i| ovtv[i]).collect();
    let mean = rows.iter().sum::<f64>() / rows.len() as f64;
    let drawn = c_line.points.iter().find(|p| p.0 == 120.0).unwrap().1;
    assert!((drawn - mean).abs() <= 1e-12 * mean, "{drawn} vs {mean}");
    // The tyre-load lines are the mean over each class and speed's rides of the worse axle's
    // ratio, and the guideline is marked at 1/3.
    let (front, rear) =
        (column_f64(&sc, "tyre_load_rms_ratio_front").unwrap(), column_f64(&sc, "tyre_load_rms_ratio_rear").unwrap());
    let Plot::Xy(XyPlot { series, markers, .. }) = figure("holding_tyre_load").plot else { unreachable!() };
    let c_line = series.iter().find(|s| s.name == "class C").unwrap();
    let rows: Vec<f64> =
        (0..ovtv.len()).filter(|&i| class[i] == "C" && speed[i] == 120.0).map(|i| front[i].max(rear[i])).collect();
    let mean = rows.iter().sum::<f64>() / rows.len() as f64;
    let drawn = c_line.points.iter().find(|p| p.0 == 120.0).unwrap().1;
    assert!((drawn - mean).abs() <= 1e-12 * mean, "tyre-load ratio {drawn} vs {mean}");
    assert_eq!(markers[0].y, 1.0 / 3.0);
    // The stomach's peak marked on the abdomen spectrum is the organs table's row of scenario 32.
    let Plot::Xy(XyPlot { markers, series, .. }) = figure("psd_abdomen").plot else { unreachable!() };
    let (_, org) =
        read_parquet(&std::fs::read_dir(out.join("organs")).unwrap().next().unwrap().unwrap().path()).unwrap();
    let (ids, organ, peak_f, peak) = (
        column_f64(&org, column::SCENARIO_ID).unwrap(),
        column_str(&org, column::ORGAN).unwrap(),
        column_f64(&org, column::PEAK_FREQ_HZ).unwrap(),
        column_f64(&org, column::PEAK_PSD).unwrap(),
    );
    let row = (0..ids.len()).find(|&i| ids[i] == 32.0 && organ[i] == "stomach").unwrap();
    let stomach = markers.iter().find(|m| m.label.starts_with("stomach")).unwrap();
    assert_eq!((stomach.x, stomach.y), (peak_f[row], peak[row]));
    // ... and it lies on the drawn spectrum, at its largest value inside the band.
    let in_band: Vec<&(f64, f64)> = series[0].points.iter().filter(|p| (2.0..=3.0).contains(&p.0)).collect();
    let top = in_band.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(**top, (peak_f[row], peak[row]));
}

#[test]
fn a_recorded_ride_is_runs_ride_step_for_step() {
    let out = reported().join("quick");
    let (_, ride) = read_parquet(&out.join("ride.parquet")).unwrap();
    let t = column_f64(&ride, column::T_S).unwrap();
    assert_eq!(t.len(), 60_000, "60 s at 1 ms");
    // The whole 120 s ride: its weighted RMS equals the dataset's, to rounding.
    let whole = out.join("ride-whole.parquet");
    let o = ridesweep(&["ride", "scenarios/quick.toml", "--id", RIDE_ID, "--out", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, ride) = read_parquet(&whole).unwrap();
    let (_, sc) =
        read_parquet(&std::fs::read_dir(out.join("scenarios")).unwrap().next().unwrap().unwrap().path()).unwrap();
    let ids = column_f64(&sc, column::SCENARIO_ID).unwrap();
    let row = ids.iter().position(|&i| i == 32.0).unwrap();
    for axis in ridesweep::metrics::ride::SIMULATED_AXES {
        let name = ridesweep::metrics::ride::metric_name::aw(axis, ridesweep::metrics::axes::AxisDefinition::Iso);
        let samples = column_f64(&ride, &name).unwrap();
        let rms = (samples.iter().map(|a| a * a).sum::<f64>() / samples.len() as f64).sqrt();
        let dataset = column_f64(&sc, &name).unwrap()[row];
        assert!((rms - dataset).abs() <= 1e-12 * dataset, "{name}: recorded {rms}, run {dataset}");
    }
    // The tyre forces (static load included) and travels give the dataset's road holding: the
    // worse wheel of each axle, RMS about the static loads of `modal`.
    let statics = ridesweep::model::statics::StaticEquilibrium::of(&ridesweep::model::Params::default());
    let rms = |name: String, offset: f64| {
        let samples = column_f64(&ride, &name).unwrap();
        (samples.iter().map(|x| (x - offset).powi(2)).sum::<f64>() / samples.len() as f64).sqrt()
    };
    for (axle, wheels) in [("front", ["fr", "fl"]), ("rear", ["rr", "rl"])] {
        let w0 = if axle == "front" { 0 } else { 2 };
        let ratio = (0..2)
            .map(|k| {
                rms(format!("tyre_force_{}_n", wheels[k]), statics.tyre_load_n[w0 + k]) / statics.tyre_load_n[w0 + k]
            })
            .fold(0.0, f64::max);
        let travel = (0..2).map(|k| rms(format!("suspension_travel_{}_m", wheels[k]), 0.0)).fold(0.0, f64::max);
        let dataset = column_f64(&sc, &format!("tyre_load_rms_ratio_{axle}")).unwrap()[row];
        assert!((ratio - dataset).abs() <= 1e-9 * dataset, "{axle} tyre-load ratio: recorded {ratio}, run {dataset}");
        let dataset = column_f64(&sc, &format!("suspension_travel_rms_{axle}_m")).unwrap()[row];
        assert!((travel - dataset).abs() <= 1e-9 * dataset, "{axle} travel: recorded {travel}, run {dataset}");
    }
    // Bad ids and durations are refused.
    let o = ridesweep(&["ride", "scenarios/quick.toml", "--id", "36", "--out", whole.to_str().unwrap()]);
    refused(&o, &["--id 36", "scenarios 0 to 35"]);
    let o =
        ridesweep(&["ride", "scenarios/quick.toml", "--id", "1", "--seconds", "0", "--out", whole.to_str().unwrap()]);
    refused(&o, &["--seconds 0", "positive"]);
}

/// `tests/browser_check.py` on the report of the dataset `out` (screenshot to `shot`): its
/// JSON summary, after asserting that every check passed.
fn browser_check(out: &Path, shot: &Path) -> serde_json::Value {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var("RIDESWEEP_PYTHON").unwrap_or_else(|_| "python3".into());
    let o = Command::new(python)
        .arg(repo.join("tests/browser_check.py"))
        .arg(out.join("report/index.html"))
        .arg(shot)
        .output()
        .expect("python runs");
    eprintln!("{}: {}", out.display(), stdout(&o));
    assert!(o.status.success(), "{}: {}\n{}", out.display(), stdout(&o), stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

/// Every figure of three differently shaped datasets, as a person sees it in Chromium: no
/// empty plot area, no series or legend entry without data (the checker's own test: on a
/// one-speed report that still drew its speed figures it fails, for the organ peaks).
#[test]
#[ignore = "needs headless Chromium (`apt-get install chromium`; RIDESWEEP_CHROMIUM names another binary)"]
fn the_report_renders_in_headless_chromium() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Kept as a CI artifact.
    let shots = repo.join("out");
    std::fs::create_dir_all(&shots).unwrap();
    let summary = browser_check(&reported().join("quick"), &shots.join("report-screenshot.png"));
    assert_eq!(summary["figures"], QUICK_FIGURES);
    // A one-speed Sobol' study (sobol.toml's factors, 16 samples, spectral) and a flat road
    // with events (time path): the figures their shape gives meaning to, the rest named.
    let dir = tempfile::tempdir().unwrap();
    let sobol =
        std::fs::read_to_string(repo.join("scenarios/sobol.toml")).unwrap().replace("samples = 1024", "samples = 16");
    let events = std::fs::read_to_string(repo.join("tests/data/f32/events_flat.toml")).unwrap();
    for (name, text, method) in [("one_speed_sobol", sobol, "spectral"), ("flat_events", events, "time")] {
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join(name);
        let o =
            ridesweep(&["run", file.to_str().unwrap(), "--method", method, "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let o = ridesweep(&["report", out.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        if name == "one_speed_sobol" {
            assert!(stdout(&o).contains("not drawn (one speed (km/h) only, 80"), "{}", stdout(&o));
        }
        let summary = browser_check(&out, &dir.path().join(format!("{name}.png")));
        assert!(summary["figures"].as_u64().unwrap() >= 5, "{name}: {summary}");
    }
}

#[test]
fn report_refuses_what_it_cannot_draw_naming_it() {
    let out = reported().join("quick");
    let dir = out.to_str().unwrap();
    refused(&ridesweep(&["report", dir, "--class", "E"]), &["--class E", "A, B, C"]);
    refused(&ridesweep(&["report", dir, "--speed-kmh", "55"]), &["--speed-kmh 55", "40, 80, 120"]);
    refused(&ridesweep(&["report", dir, "--ride", "no-such-ride.parquet"]), &["no-such-ride.parquet"]);
    let ride = out.join("ride.parquet");
    let o = ridesweep(&["report", dir, "--ride", ride.to_str().unwrap(), "--segment", "tail"]);
    refused(&o, &["a_tail_m_s2", "--segment"]);
    let empty = tempfile::tempdir().unwrap();
    refused(&ridesweep(&["report", empty.path().to_str().unwrap()]), &["manifest.json"]);
}

/// The seat study (a suspension seat's designs beside the rigid seat) on the spectral path draws
/// the Seat section from its dataset: the SEAT line of a class and seat is the mean of
/// seat_factor per speed over that seat's rides, 1 for the rigid seat; the rigid seat's rows
/// leave the seat factors empty; a time dataset says why it has none.
#[test]
fn a_suspension_seat_study_draws_the_seat_section() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seat");
    let args = ["run", "scenarios/seat.toml", "--method", "spectral", "--quiet", "--out", out.to_str().unwrap()];
    let o = ridesweep(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, sections) = build_sections(&out, &report_options(None)).unwrap();
    figures_read_as_drawn(&sections);
    let figure = |name: &str| sections.iter().flat_map(|s| &s.figures).find(|f| f.name == name).cloned();
    assert!(["seat_transmissibility", "seat_travel", "seat_trade_off"].iter().all(|f| figure(f).is_some()));
    let Plot::Xy(XyPlot { series, .. }) = figure("seat_factor").expect("the SEAT figure").plot else {
        panic!("an x-y plot")
    };
    let (_, batches) = read_parquet(&out.join("scenarios/part-00000-of-00001.parquet")).unwrap();
    let (class, speed, seat, kind, stiffness) = (
        column_str(&batches, "roughness_class").unwrap(),
        column_f64(&batches, "speed_kmh").unwrap(),
        column_f64(&batches, "seat_factor").unwrap(),
        column_str(&batches, "seat_kind").unwrap(),
        column_f64(&batches, "factor_seat_suspension_stiffness").unwrap(),
    );
    let rigid: Vec<usize> = (0..kind.len()).filter(|&i| kind[i] == "rigid").collect();
    assert_eq!(rigid.len(), 9, "one rigid ride per class and speed");
    assert!(rigid.iter().all(|&i| stiffness[i].is_nan()), "the rigid seat's rows leave the seat factors empty");
    assert!((0..kind.len()).filter(|i| !rigid.contains(i)).all(|i| stiffness[i].is_finite()));
    for seat_kind in ["rigid", "suspension"] {
        let name = format!("class D · {seat_kind} seat");
        let line = series.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("a line for {name}"));
        assert_eq!(line.points.len(), 3);
        for &(v, drawn) in &line.points {
            let of: Vec<f64> = (0..seat.len())
                .filter(|&i| class[i] == "D" && speed[i] == v && kind[i] == seat_kind)
                .map(|i| seat[i])
                .collect();
            let mean = of.iter().sum::<f64>() / of.len() as f64;
            assert!((drawn - mean).abs() <= 1e-12 * mean, "{name} at {v} km/h: {drawn} vs {mean}");
            match seat_kind {
                "rigid" => assert!((mean - 1.0).abs() < 1e-12, "{name}: SEAT {mean}, not 1 on ISO's axes"),
                _ => assert!(mean < 1.0, "{name}: SEAT {mean}"),
            }
        }
    }
    let page = std::fs::read_to_string(reported().join("quick/report/index.html")).unwrap();
    assert!(
        !page.contains("no SEAT values") && page.contains("a rigid seat: no seat travel"),
        "the rigid seat's lines"
    );
}

/// A suspension seat's recorded ride: its travel gives the run's travel RMS and peak, its seat
/// pan the run's aw, and its floor column is the seat mount's motion.
#[test]
fn a_suspension_seats_ride_records_its_travel_frame_and_floor() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("seat.toml");
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/seat_params.toml");
    std::fs::write(
        &scenario,
        format!(
            "params = {:?}\n[sweep]\nclasses = [\"D\"]\nspeeds_kmh = [80, 100]\ndurations_s = [30]\nseeds = [1]\n",
            params.to_str().unwrap()
        ),
    )
    .unwrap();
    let (data, ride) = (dir.path().join("data"), dir.path().join("ride.parquet"));
    common::run_cpu(&scenario, &data);
    let o = ridesweep(&["ride", scenario.to_str().unwrap(), "--id", "0", "--out", ride.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, ride) = read_parquet(&ride).unwrap();
    let (_, sc) =
        read_parquet(&std::fs::read_dir(data.join("scenarios")).unwrap().next().unwrap().unwrap().path()).unwrap();
    let dataset = |name: &str| column_f64(&sc, name).unwrap()[0];
    let travel = column_f64(&ride, "seat_travel_m").unwrap();
    let rms = (travel.iter().map(|s| s * s).sum::<f64>() / travel.len() as f64).sqrt();
    let peak = travel.iter().map(|s| s.abs()).fold(0.0, f64::max);
    assert!((rms / dataset("seat_travel_rms_m") - 1.0).abs() < 1e-9, "travel RMS {rms}");
    assert!((peak / dataset("seat_travel_peak_m") - 1.0).abs() < 1e-12, "travel peak {peak}");
    assert!(dataset("seat_end_stop_fraction") > 0.0, "the seat reaches its stops at 80 km/h on class D");
    let frame = column_f64(&ride, "a_seat_frame_m_s2").unwrap();
    let seat_z = column_f64(&ride, "aw_seat_z_m_s2").unwrap();
    let rms_of = |x: &[f64]| (x.iter().map(|a| a * a).sum::<f64>() / x.len() as f64).sqrt();
    assert!((rms_of(&seat_z) / dataset("aw_seat_z_m_s2") - 1.0).abs() < 1e-12, "the seat pan's aw");
    assert!(rms_of(&frame) > rms_of(&seat_z), "the frame unweighted above its Wk-weighted pan");
    // The floor at the mount z_r + g·α − h·β, from the body's own columns.
    let seat = ridesweep::model::Params::default().seat;
    let (floor, body) = (column_f64(&ride, "a_floor_z_m_s2").unwrap(), column_f64(&ride, "a_sprung_z_m_s2").unwrap());
    let (pitch, roll) = (column_f64(&ride, "a_pitch_rad_s2").unwrap(), column_f64(&ride, "a_roll_rad_s2").unwrap());
    for i in (0..floor.len()).step_by(997) {
        let mount = body[i] + seat.g * pitch[i] - seat.h * roll[i];
        assert!((floor[i] - mount).abs() <= 1e-12 * mount.abs().max(1.0), "floor at step {i}: {} vs {mount}", floor[i]);
    }
    // On a time dataset the report's seat travel is the peak each ride reached, not 3 × RMS.
    let (_, sections) = build_sections(&data, &report_options(None)).unwrap();
    let travel = sections.iter().flat_map(|s| &s.figures).find(|f| f.name == "seat_travel").expect("seat travel");
    let Plot::Xy(XyPlot { series, .. }) = &travel.plot else { panic!("an x-y plot") };
    let (speeds, peaks) = (column_f64(&sc, "speed_kmh").unwrap(), column_f64(&sc, "seat_travel_peak_m").unwrap());
    assert_eq!((speeds[0], peaks[0]), (80.0, peak), "ride 0 is the 80 km/h one");
    let drawn: Vec<_> = speeds.iter().zip(&peaks).map(|(&v, &p)| (v, 1e3 * p)).collect();
    assert_eq!(series[0].points, drawn, "{}", travel.title);
}
