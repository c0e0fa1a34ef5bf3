//! The 18-DOF driver–vehicle model: parameters, assembly, harmonic response, modes, static
//! equilibrium.

pub(crate) mod assembly;
pub(crate) mod modal;
pub(crate) mod nonlinear;
pub mod params;
pub(crate) mod plausibility;
pub mod poles;
pub(crate) mod response;
pub mod seat;
pub mod statics;
pub(crate) mod vehicle;

pub use assembly::{LinearModel, DOF_NAMES, N_DOF, N_WHEEL, WHEELS};
pub(crate) use nonlinear::{Nonlinearity, TyreContact};
pub use params::Params;
