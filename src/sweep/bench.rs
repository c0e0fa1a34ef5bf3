//! TEMPORARY
use crate::error::{Error, Result};
#[derive(serde::Serialize)]
pub struct BenchReport;
impl BenchReport { pub fn table(&self) -> String { String::new() } }
pub fn bench(_: &[usize], _: f64, _: bool, _: usize) -> Result<BenchReport> { Err(Error::failed("todo")) }
