//! ISO 2631-1 evaluation: frequency weightings, dose values, comfort, motion sickness and
//! organ vibration risk.

pub mod comfort;
pub mod decimate;
pub mod dose;
pub mod evaluate;
pub mod filter;
pub mod organs;
pub mod psd;
pub mod ride;
pub mod sickness;
pub mod signals;
pub mod weighting;
