//! ISO 2631-1 evaluation: frequency weightings, dose values, comfort, motion sickness,
//! organ vibration risk and the daily exposure of Directive 2002/44/EC; road holding and
//! suspension travel beside them; the seat's SEAT value and travel; the metrics of one ride, and of measured signals.

pub mod axes;
pub(crate) mod comfort;
pub mod dose;
pub mod exposure;
pub mod holding;
pub(crate) mod measured;
pub mod organs;
pub mod ride;
pub mod seat;
pub(crate) mod sickness;
pub(crate) mod signals;
pub mod spine;
pub mod weighting;
