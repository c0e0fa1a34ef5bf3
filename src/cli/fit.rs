//! `fit`: calibrate parameters to targets and write them as a `--params` file.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::{print, print_json, ParamsFlag};
use crate::analysis::fit::{fit as run_fit, FitOutcome, Predictor};
use crate::analysis::targets::{base_overrides, FitFile, FreeKind};
use crate::error::{Error, Result};
use crate::metrics::organs::OrganTable;
use crate::model::params::{default_table, merge_overrides, single_key_table};
use crate::model::Params;
use crate::output::dataset::write_atomic;
use crate::progress::install_signal_handler;

#[derive(Args, Debug)]
#[command(after_help = "The targets file:\n  \
    [fit]\n  method = \"spectral\"                  # or \"time\" (seed-averaged, slow)\n  \
    [fit.free]                           # parameter path = [lower, upper]\n  \
    \"seat.g\" = [-0.6, 0.6]\n  \
    \"human.stiffness.*\" = { scale = [0.5, 2.0] }   # one factor on every matching key\n  \
    [[target]]\n  metric = \"ovtv_m_s2\"                 # any metric of the scenarios table\n  \
    class = \"B\"\n  speed_kmh = 107\n  duration_s = 1200                    # or distance_m\n  \
    value = 0.315                        # or at_most / at_least\n  \
    sigma = 0.02                         # default 5 % of the value\n  \
    [[target]]\n  metric = \"undamped_hz\"               # normal mode 1; damped_hz, damping_ratio: damped mode 1\n  \
    mode = 1\n  value = 1.52\n\n\
    Other metrics: seat_to_head_transmissibility and apparent_mass_kg (with frequency_hz), \
    organ_peak_freq_hz, organ_peak_psd_m2_s4_hz and organ_band_power_m2_s4 (with organ). \
    [solver], [road] and [output] sections set how the rides are evaluated, as in a scenario file.\n\n\
    Examples:\n  ridesweep fit data/targets/paper.toml --out fitted.toml\n  \
    ridesweep run scenarios/paper.toml --params fitted.toml --out out/paper-fit")]
pub(crate) struct FitArgs {
    /// Targets file (TOML): `[fit]` method, `[fit.free]` bounds, `[[target]]` values.
    pub(crate) targets: PathBuf,
    /// Where to write the fitted parameters: a `--params` file with the base file's keys and the
    /// fitted ones.
    #[arg(long, value_name = "FILE")]
    pub(crate) out: PathBuf,
    #[command(flatten)]
    pub(crate) params: ParamsFlag,
    /// Print JSON: {"params", "targets", "objective_before", "objective_after", "evaluations", ...}.
    #[arg(long)]
    pub(crate) json: bool,
    /// No progress lines on stderr.
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// Entry point of `ridesweep fit`.
pub(crate) fn fit(args: FitArgs) -> Result<i32> {
    install_signal_handler();
    let (_, base) = Params::load_table(args.params.params.as_deref())?;
    let file = FitFile::load(&args.targets, &base)?;
    let predictor = Predictor::new(&file, base.clone(), OrganTable::default())?;
    let quiet = args.quiet;
    let outcome = run_fit(&predictor, &|line: &str| {
        if !quiet {
            eprintln!("{line}");
        }
    })?;
    let fitted = fitted_keys(&file, &outcome);
    write_params(&args, &file, &outcome, &fitted)?;
    if args.json {
        print_json(&json_report(&file, &outcome, &fitted))?;
    } else {
        print(&text_report(&file, &outcome, &args))?;
    }
    Ok(0)
}

/// Every parameter key the fit set, with its value.
fn fitted_keys(file: &FitFile, outcome: &FitOutcome) -> Vec<(String, f64)> {
    file.free.iter().zip(&outcome.after).flat_map(|(f, &v)| f.keys_at(v)).collect()
}

/// The `--params` file: the base file's own keys, then the fitted ones over them.
fn write_params(args: &FitArgs, file: &FitFile, outcome: &FitOutcome, fitted: &[(String, f64)]) -> Result<()> {
    let origin = args.out.display().to_string();
    let mut table = base_overrides(args.params.params.as_deref())?;
    let mut fitted_table = toml::Table::new();
    for (path, value) in fitted {
        merge_new(&mut fitted_table, &single_key_table(path, *value));
    }
    merge_new(&mut table, &fitted_table);
    // The written file must load as a parameter file.
    let mut check = default_table();
    merge_overrides(&mut check, &table, "", &origin)?;
    Params::from_table(check, &origin)?;
    let base_note = args.params.params.as_ref().map_or(String::new(), |p| format!(" ({})", p.display()));
    let header = format!(
        "# ridesweep fit of {} (method {}, {} evaluations).\n\
         # Objective (sum of squared residuals in sigmas): {:.6} before, {:.6} after.\n\
         # Use with --params; the base file's keys{base_note} are kept.\n\n",
        file.origin,
        file.method.name(),
        outcome.evaluations,
        outcome.objective_before,
        outcome.objective_after,
    );
    let body = toml::to_string(&table).map_err(|e| Error::failed(format!("TOML: {e}")))?;
    write_atomic(&args.out, (header + &body).as_bytes())
}

/// Merge `over` into `table`, adding keys `table` lacks.
fn merge_new(table: &mut toml::Table, over: &toml::Table) {
    for (key, value) in over {
        match (table.get_mut(key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(o)) => merge_new(inner, o),
            _ => {
                table.insert(key.clone(), value.clone());
            }
        }
    }
}

fn json_report(file: &FitFile, outcome: &FitOutcome, fitted: &[(String, f64)]) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> =
        fitted.iter().map(|(p, v)| (p.clone(), json!(v))).collect();
    let targets: Vec<serde_json::Value> = file
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            json!({
                "label": t.label,
                "metric": t.metric,
                "relation": t.relation.symbol(),
                "value": t.value,
                "sigma": t.sigma,
                "before": outcome.predictions_before[i],
                "after": outcome.predictions_after[i],
                "residual_after_sigma": t.residual(outcome.predictions_after[i]),
            })
        })
        .collect();
    let id = &outcome.identifiability;
    let finite = |v: f64| if v.is_finite() { json!(v) } else { serde_json::Value::Null };
    let free: Vec<serde_json::Value> = file
        .free
        .iter()
        .enumerate()
        .map(|(i, f)| {
            json!({
                "name": f.name,
                "scale": matches!(f.kind, FreeKind::Scale { .. }),
                "lower": f.lower,
                "upper": f.upper,
                "before": outcome.before[i],
                "after": outcome.after[i],
                "standard_error": finite(id.standard_error[i]),
            })
        })
        .collect();
    json!({
        "params": params,
        "targets": targets,
        "objective_before": outcome.objective_before,
        "objective_after": outcome.objective_after,
        "evaluations": outcome.evaluations,
        "free": free,
        "identifiability": {
            "singular_values": id.singular_values,
            "correlation": id.correlation.iter().map(|r| r.iter().map(|&c| finite(c)).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "not_pinned": id.not_pinned.iter().map(|(n, why)| json!({"name": n, "reason": why})).collect::<Vec<_>>(),
        },
        "starts": outcome.starts,
    })
}

fn text_report(file: &FitFile, outcome: &FitOutcome, args: &FitArgs) -> String {
    let mut s = String::new();
    let width = file.targets.iter().map(|t| t.label.len() + 3).max().unwrap_or(6).max(6);
    writeln!(s, "{:<width$}  {:>11}  {:>11}  {:>11}  {:>9}", "target", "value", "before", "after", "resid(σ)").ok();
    for (i, t) in file.targets.iter().enumerate() {
        let name = format!("{} {}", t.label, t.relation.symbol());
        let after = outcome.predictions_after[i];
        writeln!(
            s,
            "{name:<width$}  {:>11.5}  {:>11.5}  {after:>11.5}  {:>+9.2}",
            t.value,
            outcome.predictions_before[i],
            t.residual(after)
        )
        .ok();
    }
    writeln!(
        s,
        "objective (sum of squared residuals in sigmas): {:.6} before, {:.6} after; {} evaluations, {} starts",
        outcome.objective_before,
        outcome.objective_after,
        outcome.evaluations,
        outcome.starts.len()
    )
    .ok();
    let id = &outcome.identifiability;
    let width = file.free.iter().map(|f| f.name.len() + f.unit_note().len()).max().unwrap_or(10).max(14);
    writeln!(
        s,
        "\n{:<width$}  {:>11}  {:>11}  {:>11}  {:>11}  {:>11}",
        "free parameter", "lower", "upper", "before", "after", "±1σ"
    )
    .ok();
    for (i, f) in file.free.iter().enumerate() {
        let name = format!("{}{}", f.name, f.unit_note());
        let se = id.standard_error[i];
        let se = if se.is_nan() {
            "at bound".to_string()
        } else if se.is_finite() {
            format!("{se:.4}")
        } else {
            "unresolved".into()
        };
        writeln!(
            s,
            "{name:<width$}  {:>11.5}  {:>11.5}  {:>11.5}  {:>11.5}  {se:>11}",
            f.lower, f.upper, outcome.before[i], outcome.after[i]
        )
        .ok();
    }
    let singular: Vec<String> = id.singular_values.iter().map(|v| format!("{v:.3e}")).collect();
    writeln!(s, "\nJacobian singular values (σ of residual per unit of range): {}", singular.join(" ")).ok();
    let n = file.free.len();
    for j in 0..n {
        for k in j + 1..n {
            let c = id.correlation[j][k];
            if c.abs() > 0.9 {
                writeln!(s, "strongly correlated: {} and {} ({c:+.3})", file.free[j].name, file.free[k].name).ok();
            }
        }
    }
    if id.not_pinned.is_empty() {
        writeln!(s, "every free parameter is pinned down by the targets").ok();
    }
    for (name, why) in &id.not_pinned {
        writeln!(s, "not pinned down: {name}: {why}").ok();
    }
    writeln!(s, "fitted parameters written to {}", args.out.display()).ok();
    s
}
