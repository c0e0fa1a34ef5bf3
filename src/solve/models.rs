//! The solver coefficients of a study's design points, by seat kind: each kind is its own DOF
//! count and so its own compiled solver, and a study may hold both (a rigid seat beside a
//! suspension seat), each kind's rides running in the solver of its count.

use super::layout::{ModelCoeffs, N_DOF, N_DOF_SEATED, N_WHEEL};
use super::prepare::model_coeffs;
use crate::error::Result;
use crate::metrics::axes::AxisReading;
use crate::scenario::{DesignPoint, Scenario};

/// One DOF count's coefficients: those of the design points its seat kind has.
#[derive(Debug, Clone)]
pub struct KindModels<const D: usize> {
    coeffs: Vec<ModelCoeffs<f64, D>>,
    /// Each design point's index into `coeffs` (none at the other kind's points).
    slot: Vec<Option<usize>>,
}

impl<const D: usize> KindModels<D> {
    /// The coefficients of design point `p`, which must be of this kind.
    pub fn of(&self, p: usize) -> &ModelCoeffs<f64, D> {
        &self.coeffs[self.slot[p].expect("a design point of this seat kind")]
    }

    /// Whether design point `p` is of this kind.
    pub fn holds(&self, p: usize) -> bool {
        self.slot[p].is_some()
    }

    /// Every design point's coefficients, in design-point order, where all are of this kind.
    pub fn all(&self) -> Option<&[ModelCoeffs<f64, D>]> {
        (self.coeffs.len() == self.slot.len()).then_some(self.coeffs.as_slice())
    }

    /// The indices into `scenarios` of the rides at this kind's design points, and those rides.
    pub(crate) fn select<'a>(&self, scenarios: &[&'a Scenario]) -> (Vec<usize>, Vec<&'a Scenario>) {
        scenarios.iter().enumerate().filter(|(_, s)| self.holds(s.design_point)).map(|(i, s)| (i, *s)).unzip()
    }

    fn of_points(
        points: &[DesignPoint],
        is_kind: impl Fn(&DesignPoint) -> bool,
        axes: AxisReading,
        dt_s: f64,
    ) -> Result<Self> {
        let (mut coeffs, mut slot) = (Vec::new(), Vec::with_capacity(points.len()));
        for p in points {
            slot.push(match is_kind(p) {
                true => {
                    coeffs.push(model_coeffs(&p.params, p.nonlinearity, axes, dt_s)?);
                    Some(coeffs.len() - 1)
                }
                false => None,
            });
        }
        Ok(KindModels { coeffs, slot })
    }
}

/// The coefficients of every design point: the rigid seat's 18 DOFs, a suspension seat's 19
/// (its frame the last).
#[derive(Debug, Clone)]
pub struct Models {
    /// The rigid seat's points.
    pub rigid: KindModels<N_DOF>,
    /// The suspension seats' points.
    pub seated: KindModels<N_DOF_SEATED>,
}

impl Models {
    /// The coefficients of `points` for the time step `dt_s`, ISO's axes read as `axes`.
    pub(crate) fn of(points: &[DesignPoint], axes: AxisReading, dt_s: f64) -> Result<Self> {
        let seated = |p: &DesignPoint| p.params.seat.suspension().is_some();
        Ok(Models {
            rigid: KindModels::of_points(points, |p| !seated(p), axes, dt_s)?,
            seated: KindModels::of_points(points, seated, axes, dt_s)?,
        })
    }

    /// Design point `p`'s static tyre loads (N).
    pub fn static_load(&self, p: usize) -> &[f64; N_WHEEL] {
        match self.seated.holds(p) {
            true => &self.seated.of(p).static_load,
            false => &self.rigid.of(p).static_load,
        }
    }
}

/// Results of `scenarios` in their order, from the results of each seat kind's rides:
/// `parts` holds, per kind, the indices of its rides and their results.
pub(crate) fn in_order<T>(count: usize, parts: [(Vec<usize>, Vec<T>); 2]) -> Vec<T> {
    let mut out: Vec<Option<T>> = (0..count).map(|_| None).collect();
    for (index, results) in parts {
        for (i, r) in index.into_iter().zip(results) {
            out[i] = Some(r);
        }
    }
    out.into_iter().map(|r| r.expect("every ride has one seat kind")).collect()
}

/// `$body` (a `Result<Vec<_>>`, one per ride of `$group`) run once per seat kind, with `$m`
/// bound to the plan's [`KindModels`] of that kind and `$group` to the rides of `$scenarios`
/// at its design points (a kind with no rides is skipped); the results, in the order of
/// `$scenarios`, or the first error.
#[macro_export]
macro_rules! per_seat_kind {
    (@kind $models:expr, $scenarios:expr, |$m:ident, $group:ident| $body:expr) => {{
        let $m = $models;
        let (index, $group) = $m.select($scenarios);
        let results = if index.is_empty() { Vec::new() } else { $body? };
        (index, results)
    }};
    ($plan:expr, $scenarios:expr, |$m:ident, $group:ident| $body:expr) => {{
        let (plan, scenarios): (_, &[&$crate::scenario::Scenario]) = ($plan, $scenarios);
        let rigid = $crate::per_seat_kind!(@kind &plan.models.rigid, scenarios, |$m, $group| $body);
        let seated = $crate::per_seat_kind!(@kind &plan.models.seated, scenarios, |$m, $group| $body);
        $crate::solve::models::in_order(scenarios.len(), [rigid, seated])
    }};
}
