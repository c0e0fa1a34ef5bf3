//! TEMPORARY
use crate::error::{Error, Result};
pub fn slurm(_a: crate::cli::SlurmArgs) -> Result<i32> { Err(Error::failed("todo")) }
