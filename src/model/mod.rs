//! The 18-DOF driver–vehicle model: parameters, assembly, harmonic response, modes, static
//! equilibrium.

pub mod assembly;
pub mod modal;
pub mod nonlinear;
pub mod params;
pub mod plausibility;
pub mod poles;
pub mod response;
pub mod statics;
pub mod vehicle;

pub use assembly::{LinearModel, DOF_NAMES, N_DOF, N_WHEEL, WHEELS};
pub use nonlinear::{Nonlinearity, TyreContact};
pub use params::Params;
