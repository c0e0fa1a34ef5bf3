//! `fit`: calibrate a subset of the parameters to targets (ride metrics through the spectral
//! or the time path, modal frequencies, rigid-seat responses). Nelder–Mead (argmin) from
//! several starts, each coordinate kept inside its bounds by a logistic transform; at the
//! optimum, the Jacobian of the residuals says what the targets pin down.

use std::cell::{Cell, RefCell};

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, SymmetricEigen};
use serde::Serialize;

use super::targets::{FitFile, ModeQuantity, SeatQuantity, TargetKind};
use crate::error::{Error, Result};
use crate::evaluate::cpu::CpuEvaluator;
use crate::evaluate::spectral::expected_rides;
use crate::evaluate::{Evaluator, Method};
use crate::metrics::organs::OrganTable;
use crate::metrics::ride::RideMetrics;
use crate::model::modal::analyze as modal_analysis;
use crate::model::params::set_path;
use crate::model::response::RigidSeat;
use crate::model::{LinearModel, Params};
use crate::progress::{stop_requested, Progress};
use crate::scenario::{unit_latin_hypercube, Expansion, Scenario, SpeedKey};
use crate::solve::plan::Plan;

/// Starts other than the base point lie in this central part of each coordinate's range
/// (fraction of the range): the logistic transform is flat at the bounds.
const START_MARGIN: f64 = 0.05;
/// Side of the initial simplex in the transformed coordinate (at mid-range, 15 % of the range).
const START_STEP: f64 = 0.6;
/// Side of the simplex the best point is polished with.
const POLISH_STEP: f64 = 0.1;
/// Polishing rounds at most; each restarts the simplex at the best point.
const POLISH_ROUNDS: usize = 3;
/// Nelder–Mead iterations per coordinate per run.
const ITERATIONS_PER_COORDINATE: u64 = 150;
/// A run stops when the objective's spread over the simplex falls below this (σ²).
const SIMPLEX_SD_TOLERANCE: f64 = 1e-10;
/// Finite-difference step of the Jacobian (fraction of each range).
const JACOBIAN_STEP: f64 = 1e-3;
/// Directions whose singular value is below this fraction of the largest are unresolved.
const NULL_SINGULAR_FRACTION: f64 = 1e-6;
/// A parameter whose one-sigma uncertainty exceeds this fraction of its range is not pinned.
const LOOSE_FRACTION_OF_RANGE: f64 = 0.25;
/// A coordinate within this fraction of its range from a bound is held by the bound.
const AT_BOUND_FRACTION: f64 = 1e-3;
/// A parameter takes part in an unresolved direction above this weight.
const NULL_DIRECTION_WEIGHT: f64 = 0.3;

/// The model's predictions of every target at any values of the free parameters.
pub struct Predictor<'a> {
    fit: &'a FitFile,
    base: toml::Table,
    organs: OrganTable,
    /// Indices into the ride scenarios of every scenario a target reads.
    needed: Vec<usize>,
    /// Per target, its scenarios as positions in `needed` (empty for non-ride targets).
    members: Vec<Vec<usize>>,
    /// The last plan: its generated roads serve the next evaluation when nothing of the road
    /// layout changed (time path).
    previous: RefCell<Option<Plan>>,
    evaluations: Cell<usize>,
}

impl<'a> Predictor<'a> {
    /// A predictor of `fit`'s targets from the base parameters `base`, with `organs` for the
    /// organ targets; refuses a free parameter or target the model does not have.
    pub fn new(fit: &'a FitFile, base: toml::Table, organs: OrganTable) -> Result<Self> {
        let mut needed = Vec::new();
        let mut members = vec![Vec::new(); fit.targets.len()];
        if let Some(file) = &fit.scenarios {
            let expansion = Expansion::from_base(file, base.clone(), None)?;
            for (t, target) in fit.targets.iter().enumerate() {
                let TargetKind::Ride { class, speed_kmh, ride } = &target.kind else { continue };
                for (i, s) in expansion.scenarios.iter().enumerate() {
                    if s.roughness.class() == Some(*class) && SpeedKey::same(s.speed_kmh, *speed_kmh) && s.ride == *ride
                    {
                        let at = needed.iter().position(|&n| n == i).unwrap_or_else(|| {
                            needed.push(i);
                            needed.len() - 1
                        });
                        members[t].push(at);
                    }
                }
            }
        }
        Ok(Predictor { fit, base, organs, needed, members, previous: RefCell::new(None), evaluations: Cell::new(0) })
    }

    /// Model evaluations so far.
    pub(crate) fn evaluations(&self) -> usize {
        self.evaluations.get()
    }

    /// The free coordinates of the base parameters.
    pub fn base_values(&self) -> Vec<f64> {
        self.fit.free.iter().map(|f| f.base).collect()
    }

    /// The parameter table at `values` of the free coordinates.
    pub(crate) fn table_at(&self, values: &[f64]) -> Result<toml::Table> {
        let mut table = self.base.clone();
        for (free, &value) in self.fit.free.iter().zip(values) {
            for (path, v) in free.keys_at(value) {
                set_path(&mut table, &path, v, &self.fit.origin)?;
            }
        }
        Ok(table)
    }

    /// Every target's prediction at `values`.
    pub fn predict(&self, values: &[f64]) -> Result<Vec<f64>> {
        self.evaluations.set(self.evaluations.get() + 1);
        let table = self.table_at(values)?;
        let params = Params::from_table(table.clone(), &format!("{}: the fitted parameters", self.fit.origin))?;
        let kinds = || self.fit.targets.iter().map(|t| &t.kind);
        let modal =
            kinds().any(|k| matches!(k, TargetKind::Mode { .. })).then(|| modal_analysis(&LinearModel::full(&params)));
        let seat = kinds().any(|k| matches!(k, TargetKind::RigidSeat { .. })).then(|| RigidSeat::new(&params));
        let rides = self.rides(table)?;
        self.fit
            .targets
            .iter()
            .zip(&self.members)
            .map(|(target, members)| match &target.kind {
                TargetKind::Mode { mode, quantity } => {
                    // Mode k of its own list: the k-th normal mode, or the k-th damped mode.
                    let modal = modal.as_ref().expect("modes computed");
                    Ok(match quantity {
                        ModeQuantity::UndampedHz => modal.normal_modes[mode - 1].natural_hz,
                        ModeQuantity::DampedHz => modal.modes[mode - 1].damped_hz,
                        ModeQuantity::DampingRatio => modal.modes[mode - 1].damping_ratio,
                    })
                }
                TargetKind::RigidSeat { frequency_hz, quantity } => {
                    let seat = seat.as_ref().expect("rigid seat built");
                    Ok(match quantity {
                        SeatQuantity::Transmissibility => seat.seat_to_head_transmissibility(*frequency_hz),
                        SeatQuantity::ApparentMassKg => seat.apparent_mass_kg(*frequency_hz),
                    })
                }
                TargetKind::Ride { .. } => {
                    let values = members
                        .iter()
                        .map(|&m| named_value(&rides[m], &target.metric, &target.label, &self.fit.origin))
                        .collect::<Result<Vec<f64>>>()?;
                    Ok(values.iter().sum::<f64>() / values.len() as f64)
                }
            })
            .collect()
    }

    /// The ride metrics of every needed scenario with the parameters `table`.
    fn rides(&self, table: toml::Table) -> Result<Vec<RideMetrics>> {
        let Some(file) = &self.fit.scenarios else { return Ok(Vec::new()) };
        let expansion = Expansion::from_base(file, table, Some("the fitted parameters"))?;
        let mut plan = Plan::from_expansion(file.clone(), expansion, self.organs.clone())?;
        if let Some(previous) = self.previous.take() {
            plan.roads.reuse(previous.roads);
        }
        let scenarios: Vec<&Scenario> = self.needed.iter().map(|&i| &plan.expansion.scenarios[i]).collect();
        let rides = match self.fit.method {
            Method::Spectral => expected_rides(&plan, &scenarios),
            Method::Time => CpuEvaluator::Reference
                .evaluate(&plan, &scenarios, &Progress::hidden())?
                .into_iter()
                .map(|r| r.metrics)
                .collect(),
        };
        drop(scenarios);
        self.previous.replace(Some(plan));
        Ok(rides)
    }

    /// Σ residual² (in sigmas) of `predictions`.
    pub fn objective(&self, predictions: &[f64]) -> f64 {
        self.fit.targets.iter().zip(predictions).map(|(t, &p)| t.residual(p).powi(2)).sum()
    }
}

fn named_value(ride: &RideMetrics, metric: &str, label: &str, origin: &str) -> Result<f64> {
    let values = ride.named_values();
    values.iter().find(|(name, _)| name == metric).map(|(_, v)| *v).ok_or_else(|| {
        let mut names: Vec<&str> = Vec::new();
        for (name, _) in &values {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
        Error::input(format!(
            "{origin}: target {label}: no metric `{metric}` (expected one of: {}; or undamped_hz, damped_hz, \
             damping_ratio with `mode`; seat_to_head_transmissibility, apparent_mass_kg with `frequency_hz`; \
             organ_peak_freq_hz, organ_peak_psd_m2_s4_hz, organ_band_power_m2_s4 with `organ`)",
            names.join(", ")
        ))
    })
}

/// The optimiser's coordinate u ↦ the parameter's value: a logistic map onto (lower, upper).
fn value_of(u: f64, lower: f64, upper: f64) -> f64 {
    lower + (upper - lower) / (1.0 + (-u).exp())
}

/// The inverse of [`value_of`] at a fraction `x` of the range.
fn coordinate_of_fraction(x: f64) -> f64 {
    (x / (1.0 - x)).ln()
}

/// The objective in the optimiser's coordinates.
struct Objective<'p, 'a> {
    predictor: &'p Predictor<'a>,
}

impl Objective<'_, '_> {
    fn values(&self, u: &[f64]) -> Vec<f64> {
        self.predictor.fit.free.iter().zip(u).map(|(f, &u)| value_of(u, f.lower, f.upper)).collect()
    }
}

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        if stop_requested() {
            return Err(Error::interrupted("interrupted: the fit was stopped").into());
        }
        let predictions = self.predictor.predict(&self.values(u))?;
        Ok(self.predictor.objective(&predictions))
    }
}

/// One Nelder–Mead run from `u0` with a simplex of side `step`: the best point and its objective.
fn nelder_mead(objective: &Objective, u0: &[f64], step: f64) -> Result<(Vec<f64>, f64)> {
    let n = u0.len();
    let mut simplex = vec![u0.to_vec()];
    for i in 0..n {
        let mut vertex = u0.to_vec();
        vertex[i] += step;
        simplex.push(vertex);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(SIMPLEX_SD_TOLERANCE)
        .map_err(|e| Error::failed(format!("Nelder–Mead: {e}")))?;
    let result = Executor::new(Objective { predictor: objective.predictor }, solver)
        .configure(|state| state.max_iters(ITERATIONS_PER_COORDINATE * n as u64))
        .run()
        .map_err(from_argmin)?;
    let state = result.state();
    let best = state.get_best_param().cloned().ok_or_else(|| Error::failed("Nelder–Mead returned no point"))?;
    Ok((best, state.get_best_cost()))
}

/// Keep the kind of an error raised inside the objective (bad input, interrupted).
fn from_argmin(e: argmin::core::Error) -> Error {
    e.downcast::<Error>().unwrap_or_else(|e| Error::failed(format!("optimiser: {e}")))
}

/// One start of the optimiser.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct StartOutcome {
    /// Where it started (free-coordinate values).
    pub(crate) from: Vec<f64>,
    pub(crate) objective_start: f64,
    pub(crate) objective_end: f64,
    pub(crate) evaluations: usize,
}

/// What the targets determine at the optimum.
#[derive(Debug, Clone, Serialize)]
pub struct Identifiability {
    /// Singular values of the Jacobian of the residuals (σ per unit of each range) over the
    /// coordinates not held at a bound, descending.
    pub singular_values: Vec<f64>,
    /// One-sigma uncertainty of each free coordinate (its own unit; infinite when unresolved,
    /// NaN when held at a bound).
    pub standard_error: Vec<f64>,
    /// Correlation of the coordinates' estimates (NaN where unresolved).
    pub(crate) correlation: Vec<Vec<f64>>,
    /// Coordinates the targets cannot pin down, each with the reason.
    pub not_pinned: Vec<(String, String)>,
}

/// The fit's result.
#[derive(Debug, Clone, Serialize)]
pub struct FitOutcome {
    /// The free coordinates before the fit (the base parameters' values).
    pub before: Vec<f64>,
    /// The free coordinates the fit found.
    pub after: Vec<f64>,
    pub(crate) predictions_before: Vec<f64>,
    pub(crate) predictions_after: Vec<f64>,
    /// The objective (weighted sum of squared relative misses) before the fit.
    pub objective_before: f64,
    pub(crate) objective_after: f64,
    pub(crate) evaluations: usize,
    pub(crate) starts: Vec<StartOutcome>,
    /// How well the targets pin each free coordinate.
    pub identifiability: Identifiability,
}

/// Fit the free coordinates; `progress` receives one line per start.
pub fn fit(predictor: &Predictor, progress: &dyn Fn(&str)) -> Result<FitOutcome> {
    let free = &predictor.fit.free;
    let n = free.len();
    let before = predictor.base_values();
    let predictions_before = predictor.predict(&before)?;
    let objective_before = predictor.objective(&predictions_before);
    let fraction = |v: f64, i: usize| ((v - free[i].lower) / (free[i].upper - free[i].lower)).clamp(0.02, 0.98);
    let mut starts: Vec<Vec<f64>> = vec![(0..n).map(|i| fraction(before[i], i)).collect()];
    let others = unit_latin_hypercube(n, predictor.fit.starts - 1, predictor.fit.design_seed);
    starts
        .extend(others.into_iter().map(|x| x.iter().map(|x| START_MARGIN + x * (1.0 - 2.0 * START_MARGIN)).collect()));
    let objective = Objective { predictor };
    let mut outcomes = Vec::new();
    let mut best: Option<(Vec<f64>, f64)> = None;
    for (k, x0) in starts.iter().enumerate() {
        let u0: Vec<f64> = x0.iter().map(|&x| coordinate_of_fraction(x)).collect();
        let from = objective.values(&u0);
        let used = predictor.evaluations();
        let objective_start = predictor.objective(&predictor.predict(&from)?);
        let (u, cost) = nelder_mead(&objective, &u0, START_STEP)?;
        let evaluations = predictor.evaluations() - used;
        progress(&format!(
            "fit: start {}/{} ({}): objective {objective_start:.4} -> {cost:.4} in {evaluations} evaluations",
            k + 1,
            starts.len(),
            if k == 0 { "base parameters" } else { "Latin hypercube" }
        ));
        outcomes.push(StartOutcome { from, objective_start, objective_end: cost, evaluations });
        if best.as_ref().is_none_or(|(_, c)| cost < *c) {
            best = Some((u, cost));
        }
    }
    let (mut u, mut cost) = best.expect("at least one start");
    for _ in 0..POLISH_ROUNDS {
        let (next, next_cost) = nelder_mead(&objective, &u, POLISH_STEP)?;
        let gain = cost - next_cost;
        if next_cost < cost {
            (u, cost) = (next, next_cost);
        }
        if gain <= 1e-6 * cost.max(1e-12) {
            break;
        }
    }
    progress(&format!("fit: polished best start: objective {cost:.6}"));
    let after = objective.values(&u);
    let predictions_after = predictor.predict(&after)?;
    let objective_after = predictor.objective(&predictions_after);
    let identifiability = identifiability(predictor, &after)?;
    Ok(FitOutcome {
        before,
        after,
        predictions_before,
        predictions_after,
        objective_before,
        objective_after,
        evaluations: predictor.evaluations(),
        starts: outcomes,
        identifiability,
    })
}

/// ∂ residual_i / ∂ value_j at `values`, in fractions of each range, by central differences
/// (one-sided at a bound).
fn residual_jacobian(predictor: &Predictor, values: &[f64]) -> Result<DMatrix<f64>> {
    let (free, targets) = (&predictor.fit.free, &predictor.fit.targets);
    let n = free.len();
    let residuals = |v: &[f64]| -> Result<Vec<f64>> {
        let p = predictor.predict(v)?;
        Ok(targets.iter().zip(&p).map(|(t, &p)| t.residual(p)).collect())
    };
    let mut jacobian = DMatrix::zeros(targets.len(), n);
    for j in 0..n {
        let range = free[j].upper - free[j].lower;
        let step = JACOBIAN_STEP * range;
        let hi = (values[j] + step).min(free[j].upper);
        let lo = (values[j] - step).max(free[j].lower);
        let at = |x: f64| {
            let mut v = values.to_vec();
            v[j] = x;
            residuals(&v)
        };
        let (r_hi, r_lo) = (at(hi)?, at(lo)?);
        for i in 0..targets.len() {
            jacobian[(i, j)] = (r_hi[i] - r_lo[i]) / ((hi - lo) / range);
        }
    }
    Ok(jacobian)
}

/// The Jacobian of the residuals at `values` ([`residual_jacobian`]), its singular values, and what it leaves unresolved.
pub fn identifiability(predictor: &Predictor, values: &[f64]) -> Result<Identifiability> {
    let free = &predictor.fit.free;
    let targets = &predictor.fit.targets;
    let n = free.len();
    let jacobian = residual_jacobian(predictor, values)?;
    // A coordinate held at a bound is fixed there by the bound, not by the targets: the
    // analysis runs over the others.
    let at_bound: Vec<Option<&str>> = (0..n)
        .map(|j| {
            let x = (values[j] - free[j].lower) / (free[j].upper - free[j].lower);
            (x < AT_BOUND_FRACTION).then_some("lower").or((x > 1.0 - AT_BOUND_FRACTION).then_some("upper"))
        })
        .collect();
    let interior: Vec<usize> = (0..n).filter(|&j| at_bound[j].is_none()).collect();
    let m = interior.len();
    let sub = DMatrix::from_fn(targets.len(), m, |i, c| jacobian[(i, interior[c])]);
    // Every coordinate at a bound leaves nothing to decompose (nalgebra refuses 0 × 0).
    let (eigenvalues, vectors) = match m {
        0 => (nalgebra::DVector::zeros(0), DMatrix::zeros(0, 0)),
        _ => {
            let eigen = SymmetricEigen::new(sub.transpose() * &sub);
            (eigen.eigenvalues, eigen.eigenvectors)
        }
    };
    let vectors = &vectors;
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| eigenvalues[b].total_cmp(&eigenvalues[a]));
    let singular_values: Vec<f64> = order.iter().map(|&k| eigenvalues[k].max(0.0).sqrt()).collect();
    let largest = singular_values.first().copied().unwrap_or(0.0);
    let resolved = |s: f64| s > NULL_SINGULAR_FRACTION * largest && s > 0.0;
    // Covariance of the range fractions: the pseudo-inverse of JᵀJ over resolved directions.
    let mut covariance = DMatrix::zeros(m, m);
    let mut unresolved: Vec<usize> = Vec::new();
    for (&k, &s) in order.iter().zip(&singular_values) {
        let v = vectors.column(k);
        if resolved(s) {
            covariance += v * v.transpose() / (s * s);
        } else {
            unresolved.push(k);
        }
    }
    let weight = |c: usize, k: usize| vectors[(c, k)].abs() > NULL_DIRECTION_WEIGHT;
    let in_null = |c: usize| unresolved.iter().any(|&k| weight(c, k));
    let position = |j: usize| interior.iter().position(|&i| i == j);
    let standard_error: Vec<f64> = (0..n)
        .map(|j| match position(j) {
            None => f64::NAN,
            Some(c) if in_null(c) => f64::INFINITY,
            Some(c) => covariance[(c, c)].sqrt() * (free[j].upper - free[j].lower),
        })
        .collect();
    let correlation = (0..n)
        .map(|j| {
            (0..n)
                .map(|k| match (position(j), position(k)) {
                    (Some(a), Some(b)) if !in_null(a) && !in_null(b) => {
                        covariance[(a, b)] / (covariance[(a, a)] * covariance[(b, b)]).sqrt()
                    }
                    _ => f64::NAN,
                })
                .collect()
        })
        .collect();
    let column_norm = |j: usize| jacobian.column(j).norm();
    let largest_column = (0..n).map(column_norm).fold(0.0, f64::max);
    let mut not_pinned = Vec::new();
    for j in 0..n {
        let name = free[j].name.clone();
        let reason = if column_norm(j) <= NULL_SINGULAR_FRACTION * largest_column {
            "no target moves it".to_string()
        } else if let Some(bound) = at_bound[j] {
            format!("held at its {bound} bound: the targets pull it beyond")
        } else {
            let c = position(j).expect("interior");
            if in_null(c) {
                let partners: Vec<String> = unresolved
                    .iter()
                    .filter(|&&k| weight(c, k))
                    .flat_map(|&k| (0..m).filter(move |&l| l != c && weight(l, k)))
                    .map(|l| free[interior[l]].name.clone())
                    .collect();
                if partners.is_empty() {
                    "the targets do not resolve it".to_string()
                } else {
                    format!("only a combination with {} is determined", partners.join(", "))
                }
            } else if standard_error[j] > LOOSE_FRACTION_OF_RANGE * (free[j].upper - free[j].lower) {
                format!("±{:.4} (one sigma), more than a quarter of its range", standard_error[j])
            } else {
                continue;
            }
        };
        not_pinned.push((name, reason));
    }
    Ok(Identifiability { singular_values, standard_error, correlation, not_pinned })
}
