//! TEMPORARY
use clap::Args;
use crate::error::{Error, Result};
#[derive(Args, Debug)]
pub struct ValidateArgs { pub scenario: std::path::PathBuf }
pub fn validate(_a: ValidateArgs) -> Result<i32> { Err(Error::failed("todo")) }
