//! The solvers and what they share: the `#[repr(C)]` layouts of the shaders and their CPU
//! twins, the host's motion of each ride along its road, the twins' stages (the chunk's steps in `cpu`, the accumulate pass in `accumulate`),
//! the GPU host, the chunk driver both time paths run, the frequency-domain response of the
//! spectral path, and the prepared [`plan::Plan`] every evaluator reads.

pub mod accumulate;
pub(crate) mod cpu;
pub mod driver;
pub(crate) mod field_map;
pub mod gpu;
pub(crate) mod lanes;
pub mod layout;
pub mod models;
pub(crate) mod motion;
pub mod plan;
pub(crate) mod prepare;
pub mod record;
pub(crate) mod spectral;

#[cfg(test)]
mod nonlinear_tests;
#[cfg(test)]
mod tests;
