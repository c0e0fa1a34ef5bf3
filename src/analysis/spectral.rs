//! TEMPORARY
use crate::error::{Error, Result};
use crate::output::schema::ScenarioResult;
use crate::scenario::Scenario;
use crate::sweep::progress::Progress;
use crate::sweep::run::Evaluator;
use crate::sweep::Sweep;
pub struct SpectralEvaluator;
impl Evaluator for SpectralEvaluator {
    fn backend(&self) -> &str { "cpu" }
    fn method(&self) -> &str { "spectral" }
    fn evaluate(&mut self, _: &Sweep, _: &[&Scenario], _: &Progress) -> Result<Vec<ScenarioResult>> { Err(Error::failed("todo")) }
}
