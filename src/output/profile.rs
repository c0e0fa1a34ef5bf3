//! A measured road profile from its file (`[road] profile`): the record's columns, handed to
//! [`MeasuredProfile`] to be checked and conditioned.

use std::path::Path;

use super::signals::read_columns;
use crate::error::Result;
use crate::road::measured::{profile_columns, MeasuredProfile};
use crate::road::SpatialBand;

/// Read and condition the profile at `path` for spacing `dx_m` and `band`; `waviness` is the
/// slope its G_d(n0) is fitted with.
pub(crate) fn load_profile(path: &Path, dx_m: f64, band: SpatialBand, waviness: f64) -> Result<MeasuredProfile> {
    let origin = path.display().to_string();
    let columns = read_columns(path)?;
    let names: Vec<String> = columns.iter().map(|(n, _)| n.clone()).collect();
    let wanted = profile_columns(&names, &origin)?;
    let lines: Vec<Vec<f64>> = wanted.lines.iter().map(|&i| columns[i].1.clone()).collect();
    let name = path.file_stem().map_or_else(|| origin.clone(), |s| s.to_string_lossy().into_owned());
    MeasuredProfile::new(&name, &origin, &columns[wanted.x].1, &lines, dx_m, band, waviness)
}
