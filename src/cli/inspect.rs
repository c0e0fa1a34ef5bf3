//! `params`, `modal` and `road`: look at the model and the roads before sweeping.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::{print, print_json, ParamsFlag};
use crate::api;
use crate::error::{Error, Result};
use crate::model::modal::{analyze as modal_analysis, max_circular_frequency};
use crate::model::response::seat_resonance;
use crate::model::statics::StaticEquilibrium;
use crate::model::{LinearModel, Params, WHEELS};
use crate::output::table::{make_durable, write_table, Table, Values};
use crate::output::text::{number, table};
use crate::road::record::RoadSpec;
use crate::road::spectrum::DEFAULT_WAVINESS;
use crate::road::{Contact, SpatialBand};
use crate::scenario::file::metrics_road_band;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  ridesweep params --dump > my-car.toml   # edit, keep only what you change\n  \
                         ridesweep params --params my-car.toml    # check it")]
pub(crate) struct ParamsArgs {
    /// Print the full parameter set as TOML (defaults merged with --params).
    #[arg(long)]
    pub(crate) dump: bool,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
}

/// Entry point of `ridesweep params`.
pub(crate) fn params(args: ParamsArgs) -> Result<i32> {
    let (params, table) = Params::load_table(args.params.params.as_deref())?;
    if args.dump {
        let text = toml::to_string(&table).map_err(|e| Error::failed(format!("TOML: {e}")))?;
        print(&text)?;
        return Ok(0);
    }
    let model = LinearModel::full(&params);
    let w_max = max_circular_frequency(&model);
    let mut s = String::new();
    let origin = args.params.params.as_ref().map_or("built-in defaults".to_string(), |p| p.display().to_string());
    writeln!(s, "parameters: {origin} (valid)").ok();
    writeln!(s, "  wheelbase a + b            {:.3} m", params.vehicle.wheelbase()).ok();
    writeln!(s, "  driver mass on the seat    {:.1} kg", params.human.total_mass()).ok();
    writeln!(s, "  highest natural frequency  {:.2} Hz", w_max / (2.0 * std::f64::consts::PI)).ok();
    writeln!(s, "  largest stable dt_s        {:.6} s (central differences: ω_max·Δt < 2)", 2.0 / w_max).ok();
    writeln!(s, "Print the full set with --dump.").ok();
    print(&s)?;
    Ok(0)
}

#[derive(Args, Debug)]
pub(crate) struct ModalArgs {
    /// Print JSON: {"normal_modes": [{"natural_hz", "dominant_dof"}], "modes": [{"natural_hz", "damped_hz",
    /// "damping_ratio", "overdamped", "real_poles_hz", "dominant_dof"}],
    /// "seat_resonance": {"frequency_hz", "transmissibility"} (a suspension seat on a platform with the
    /// driver on it, ISO 10326-1's test; null for a rigid seat),
    /// "static_equilibrium": {"total_weight_n", "tyre_load_n", "suspension_compression_m", "tyre_compression_m",
    /// "seat_compression_m"},
    /// "linear_model": {"dof_names", "input_names", "mass", "stiffness", "damping", "input_stiffness",
    /// "input_damping"}} (wheels in the order fr, fl, rr, rl; the linear model M z̈ + C ż + K z = Kq q + Cq q̇
    /// in SI units, matrices as lists of rows, for use in other tools).
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
}

/// Entry point of `ridesweep modal`.
pub(crate) fn modal(args: ModalArgs) -> Result<i32> {
    let params = Params::load(args.params.params.as_deref())?;
    let model = LinearModel::full(&params);
    let modal = modal_analysis(&model);
    let statics = StaticEquilibrium::of(&params);
    if args.json {
        print_json(&api::model_json(&params))?;
        return Ok(0);
    }
    let damped: Vec<Vec<String>> = modal
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let rates: Vec<String> = m.real_poles_hz.iter().map(|r| number(*r, 4)).collect();
            vec![
                (i + 1).to_string(),
                format!("{:.3}", m.natural_hz),
                if m.overdamped { "-".into() } else { format!("{:.3}", m.damped_hz) },
                format!("{:.3}", m.damping_ratio),
                m.dominant_dof.clone(),
                if m.overdamped { format!("overdamped: real poles {} Hz", rates.join(", ")) } else { String::new() },
            ]
        })
        .collect();
    let mut s = String::from("Damped modes (pole pairs of the state matrix; natural_hz = |λ|/2π):\n");
    s += &table(&["mode", "natural_hz", "damped_hz", "damping_ratio", "dominant_dof", ""], &damped, 0);
    let normal: Vec<Vec<String>> = modal
        .normal_modes
        .iter()
        .enumerate()
        .map(|(i, m)| vec![(i + 1).to_string(), format!("{:.3}", m.natural_hz), m.dominant_dof.clone()])
        .collect();
    s += "\nUndamped normal modes (K φ = ω² M φ), on their own: damping couples them, so a damped mode need not match one:\n";
    s += &table(&["mode", "natural_hz", "dominant_dof"], &normal, 0);
    match seat_resonance(&params) {
        Some(r) => writeln!(
            s,
            "\nSeat on a platform with the driver on it (ISO 10326-1's test, the car's body replaced by the floor): \
             resonance {:.3} Hz, transmissibility |seat/floor| {:.3} there",
            r.frequency_hz, r.transmissibility
        ),
        None => writeln!(s, "\nSeat: rigid on the body (no seat mode; [seat] kind = \"suspension\" adds one)"),
    }
    .ok();
    writeln!(s, "\nstatic equilibrium (total weight {:.1} N)", statics.total_weight_n).ok();
    writeln!(s, "wheel  tyre_load_n  tyre_compression_mm  suspension_compression_mm").ok();
    for (w, wheel) in WHEELS.iter().enumerate() {
        writeln!(
            s,
            "{wheel:>5}  {:>11.1}  {:>19.2}  {:>25.2}",
            statics.tyre_load_n[w],
            1e3 * statics.tyre_compression_m[w],
            1e3 * statics.suspension_compression_m[w]
        )
        .ok();
    }
    print(&s)?;
    Ok(0)
}

#[derive(Args, Debug)]
#[command(after_help = "Example:\n  ridesweep road --class C --length-m 2000 --seed 1 --out road.parquet --json")]
pub(crate) struct RoadArgs {
    /// ISO 8608 roughness class, A to H (G_d(n0) = 16·4^k ·10⁻⁶ m³).
    #[arg(long)]
    pub(crate) class: String,
    /// Road length (m).
    #[arg(long = "length-m")]
    pub(crate) length_m: f64,
    /// Realisation seed: the same seed gives the same road.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Output Parquet file: x_m, one column per generated line, wheel_fr_m … wheel_rl_m. It
    /// starts at x = −1 m, so that as a measured `[road] profile` a ride on it starts at x = 0
    /// on the very road a ride of this class, seed and band drives (`--speed-kmh` gives a
    /// ride's default band).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Sample spacing (m).
    #[arg(long = "dx-m", default_value_t = 0.01)]
    pub(crate) dx_m: f64,
    /// Lowest spatial frequency (cycles/m); without it and `--speed-kmh`, the source paper's
    /// 0.011.
    #[arg(long = "band-lo-cpm", conflicts_with = "speed_kmh")]
    pub(crate) band_lo_cpm: Option<f64>,
    /// The band a ride at this top speed drives by default: down to the wavelength Wf's
    /// 0.08 Hz high pass has at that speed (rounded down to a half-octave step).
    #[arg(long = "speed-kmh")]
    pub(crate) speed_kmh: Option<f64>,
    /// Highest spatial frequency (cycles/m).
    #[arg(long = "band-hi-cpm", default_value_t = SpatialBand::default().hi_cpm)]
    pub(crate) band_hi_cpm: f64,
    /// ISO 8608 waviness w of the PSD G_d(n0)·(n/n0)^(−w).
    #[arg(long, default_value_t = DEFAULT_WAVINESS)]
    pub(crate) waviness: f64,
    /// Lines across each tyre footprint (odd).
    #[arg(long = "lines-per-footprint", default_value_t = 5)]
    pub(crate) lines_per_footprint: usize,
    /// Wheel inputs from the footprint average (default) or the centre line.
    #[arg(long, value_enum, default_value = "footprint")]
    pub(crate) contact: ContactArg,
    /// Print the summary as JSON.
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub(crate) enum ContactArg {
    Footprint,
    Point,
}

impl From<ContactArg> for Contact {
    fn from(c: ContactArg) -> Contact {
        match c {
            ContactArg::Footprint => Contact::Footprint,
            ContactArg::Point => Contact::Point,
        }
    }
}

#[derive(Serialize)]
struct LineSummary {
    column: String,
    y_m: f64,
}

#[derive(Serialize)]
struct WheelSummary {
    wheel: String,
    column: String,
    track_y_m: f64,
    /// Fitted G_d(n0) of the track's centre line (10⁻⁶ m³).
    gd_n0_1e6_m3: f64,
    /// IRI of the track's centre line (m/km).
    iri_m_km: f64,
}

#[derive(Serialize)]
struct RoadSummary {
    class: String,
    class_gd_n0_1e6_m3: f64,
    seed: u64,
    length_m: f64,
    dx_m: f64,
    band_cpm: [f64; 2],
    waviness: f64,
    /// IRI a Gaussian road of this class, waviness and band has on average (m/km).
    expected_iri_m_km: f64,
    contact: String,
    out: String,
    lines: Vec<LineSummary>,
    wheels: Vec<WheelSummary>,
}

/// `--band-lo-cpm`, the default band's at `--speed-kmh`, or the paper's.
fn road_band_lo_cpm(args: &RoadArgs) -> Result<f64> {
    match (args.band_lo_cpm, args.speed_kmh) {
        (Some(lo), _) => Ok(lo),
        (None, Some(v)) if v.is_finite() && v > 0.0 => Ok(metrics_road_band().at(v / 3.6).lo_cpm),
        (None, Some(v)) => Err(Error::input(format!("--speed-kmh {v}: expected a speed above 0"))),
        (None, None) => Ok(SpatialBand::PAPER.lo_cpm),
    }
}

/// Entry point of `ridesweep road`.
pub(crate) fn road(args: RoadArgs) -> Result<i32> {
    let spec = RoadSpec {
        class: args.class.parse().map_err(|e: Error| e.context("--class"))?,
        seed: args.seed,
        length_m: args.length_m,
        dx_m: args.dx_m,
        band: SpatialBand { lo_cpm: road_band_lo_cpm(&args)?, hi_cpm: args.band_hi_cpm },
        waviness: args.waviness,
        contact: args.contact.into(),
        lines_per_footprint: args.lines_per_footprint,
    };
    spec.check(|key| match key {
        "band_cpm" => "--band-lo-cpm/--band-hi-cpm".to_string(),
        other => format!("--{}", other.replace('_', "-")),
    })?;
    let params = Params::load(args.params.params.as_deref())?;
    let record = spec.record(&params);
    let (class, band, contact) = (spec.class, spec.band, spec.contact);
    let mut table = Table::default();
    let column = |v: &[f64]| Values::Float(v.iter().map(|x| Some(*x)).collect());
    table.push("x_m", column(&record.x_m));
    let mut lines = Vec::new();
    for (i, line) in record.lines.iter().enumerate() {
        let name = format!("line_{i:02}_m");
        table.push(name.clone(), column(&line.samples_m));
        lines.push(LineSummary { column: name, y_m: line.y_m });
    }
    let mut wheels = Vec::new();
    for w in &record.wheels {
        let name = format!("wheel_{}_m", w.wheel);
        table.push(name.clone(), column(&w.samples_m));
        wheels.push(WheelSummary {
            wheel: w.wheel.to_string(),
            column: name,
            track_y_m: w.track_y_m,
            gd_n0_1e6_m3: w.gd_n0_m3 * 1e6,
            iri_m_km: w.iri_m_km,
        });
    }
    let lines_y_m: Vec<f64> = record.lines.iter().map(|l| l.y_m).collect();
    let meta = vec![
        ("ridesweep.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("ridesweep.road.class".into(), class.to_string()),
        ("ridesweep.road.seed".into(), args.seed.to_string()),
        ("ridesweep.road.lines_y_m".into(), serde_json::to_string(&lines_y_m).unwrap_or_default()),
        ("ridesweep.road.band_cpm".into(), format!("[{}, {}]", band.lo_cpm, band.hi_cpm)),
        ("ridesweep.road.waviness".into(), args.waviness.to_string()),
        ("ridesweep.road.contact".into(), contact.name().into()),
    ];
    write_table(&args.out, &table, &meta)?;
    make_durable(std::slice::from_ref(&args.out))?;
    let summary = RoadSummary {
        class: class.to_string(),
        class_gd_n0_1e6_m3: class.gd_n0_m3() * 1e6,
        seed: args.seed,
        length_m: args.length_m,
        dx_m: args.dx_m,
        band_cpm: [band.lo_cpm, band.hi_cpm],
        waviness: args.waviness,
        expected_iri_m_km: record.expected_iri_m_km,
        contact: contact.name().into(),
        out: args.out.display().to_string(),
        lines,
        wheels,
    };
    if args.json {
        print_json(&summary)?;
    } else {
        let mut s = format!(
            "road class {} (G_d(n0) = {} ·10⁻⁶ m³, w = {}; expected IRI {:.3} m/km), seed {}, {} m at dx {} m → {}\n",
            summary.class,
            summary.class_gd_n0_1e6_m3,
            summary.waviness,
            summary.expected_iri_m_km,
            summary.seed,
            summary.length_m,
            summary.dx_m,
            summary.out
        );
        s.push_str("wheel  track_y_m  fitted G_d(n0) 1e-6 m3  IRI m/km\n");
        for w in &summary.wheels {
            writeln!(s, "{:<5}  {:>9.3}  {:>22.1}  {:>8.3}", w.wheel, w.track_y_m, w.gd_n0_1e6_m3, w.iri_m_km).ok();
        }
        print(&s)?;
    }
    Ok(0)
}
