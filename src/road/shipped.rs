//! Road filters designed ahead of time for the paper's road family (`band_cpm = [0.011, 10]`)
//! and shipped in the binary: designing one (FFT plans, a dozen long transforms and the
//! noise-grid check) costs about 40 ms, more than the integration of a short run. The bands
//! that follow the metrics (one per half-octave of speed) are designed when asked for. `StreamDesign::new` takes a shipped design when
//! its inputs are exactly those it was made from, and designs the filter otherwise.
//!
//! The files under `data/road/` are written by the test that also checks them
//! (`RIDESWEEP_BLESS=1 cargo test --release --test determinism shipped`); it fails when the
//! design code or the default parameters change and the files were not written again.
//!
//! Format: a line `ridesweep road design <FORMAT>`, a line holding the design's inputs as
//! JSON (the key), then little-endian u32 decimation, outputs, rows and bins per response, one
//! byte per (output, noise line) saying whether that response is present, zeros up to a
//! multiple of 8 bytes, and the present responses' little-endian f64 values in (output, noise
//! line) order: read in place from the binary (on a big-endian machine the filter is designed).

use std::borrow::Cow;

use serde::Serialize;

use super::spectrum::SpatialBand;
use super::surface::{RoadOutput, SurfaceLayout};

/// Per output, per noise line: a filter's block-grid response on the coarse bins (designed,
/// or read in place from a shipped file), or `None` where the output does not depend on that
/// line.
pub(crate) type Responses = Vec<Vec<Option<Cow<'static, [f64]>>>>;

/// Version of the file format and of the key; a key of another version never matches.
const FORMAT: u32 = 1;

/// The shipped designs, by file name under `data/road/`: the paper's footprint road (the
/// default contact; point contact's filter, a third as large, is designed when asked for).
pub const SHIPPED: &[(&str, &Aligned<[u8]>)] = &[("design-footprint.bin", FOOTPRINT)];

static FOOTPRINT: &Aligned<[u8]> =
    &Aligned { f64_alignment: [], bytes: *include_bytes!("../../data/road/design-footprint.bin") };

/// Bytes aligned as f64, so that a shipped design's values are read in place.
#[repr(C)]
pub struct Aligned<Bytes: ?Sized> {
    f64_alignment: [f64; 0],
    /// The bytes themselves.
    pub bytes: Bytes,
}

#[derive(Serialize)]
struct Key<'a> {
    format: u32,
    layout: &'a SurfaceLayout,
    dx_m: f64,
    band: SpatialBand,
    waviness: f64,
    outputs: &'a [RoadOutput],
}

/// What a design is made from, as the line that names it in a shipped file (floats printed
/// so that they read back to the same bits).
pub(crate) fn key(
    layout: &SurfaceLayout,
    dx_m: f64,
    band: SpatialBand,
    waviness: f64,
    outputs: &[RoadOutput],
) -> String {
    serde_json::to_string(&Key { format: FORMAT, layout, dx_m, band, waviness, outputs }).expect("plain data")
}

/// The decimation and responses of the shipped design named `key`, if one is shipped and has
/// the shape a design of `outputs` outputs, `rows` factor rows and `fft_len`-point blocks has.
pub(crate) fn find(key: &str, outputs: usize, rows: usize, fft_len: usize) -> Option<(usize, Responses)> {
    let (_, file) = SHIPPED.iter().find(|(_, file)| key_of(&file.bytes) == Some(key))?;
    let shipped = decode(&file.bytes)?;
    let bins = fft_len / (2 * shipped.decimation) + 1;
    let fits = shipped.response.len() == outputs
        && shipped.response.iter().all(|o| o.len() == rows)
        && shipped.response.iter().flatten().flatten().all(|h| h.len() == bins);
    fits.then_some((shipped.decimation, shipped.response))
}

/// The key line of a shipped file of this format.
fn key_of(bytes: &[u8]) -> Option<&str> {
    let mut lines = bytes.splitn(3, |&b| b == b'\n');
    if lines.next()? != format!("ridesweep road design {FORMAT}").as_bytes() {
        return None;
    }
    std::str::from_utf8(lines.next()?).ok()
}

/// A design as read from a shipped file.
pub struct Shipped {
    /// The line that names what the design is made from.
    pub key: String,
    /// The noise's decimation factor.
    pub decimation: usize,
    /// The design's responses: per output, per noise line (see `Responses`).
    pub response: Responses,
}

/// The file of a design with noise `decimation` and responses `response`, made from the
/// inputs `key` names.
pub fn encode(key: &str, decimation: usize, response: &Responses) -> Vec<u8> {
    let rows = response.first().map_or(0, Vec::len);
    let bins = response.iter().flatten().flatten().next().map_or(0, |h| h.len());
    let mut out = format!("ridesweep road design {FORMAT}\n{key}\n").into_bytes();
    for n in [decimation, response.len(), rows, bins] {
        out.extend_from_slice(&(n as u32).to_le_bytes());
    }
    out.extend(response.iter().flatten().map(|h| h.is_some() as u8));
    out.resize(out.len().next_multiple_of(8), 0);
    for h in response.iter().flatten().flatten() {
        out.extend(h.iter().flat_map(|x| x.to_le_bytes()));
    }
    out
}

/// A shipped file read back, its values in place where `bytes` is aligned as f64 and this
/// machine little-endian; `None` if it is not a file of this format or cannot be read so.
pub fn decode(bytes: &'static [u8]) -> Option<Shipped> {
    let key = key_of(bytes)?.to_string();
    let body_at = bytes.len() - bytes.splitn(3, |&b| b == b'\n').nth(2)?.len();
    let word = |i: usize| {
        bytes
            .get(body_at + 4 * i..body_at + 4 * i + 4)
            .map(|w| u32::from_le_bytes(w.try_into().expect("4 bytes")) as usize)
    };
    let (decimation, outputs, rows, bins) = (word(0)?, word(1)?, word(2)?, word(3)?);
    let present = bytes.get(body_at + 16..body_at + 16 + outputs * rows)?;
    let values: &[f64] = if cfg!(target_endian = "little") {
        bytemuck::try_cast_slice(bytes.get((body_at + 16 + outputs * rows).next_multiple_of(8)..)?).ok()?
    } else {
        return None;
    };
    let mut chunks = values.chunks_exact(bins.max(1));
    let mut response: Responses = vec![vec![None; rows]; outputs];
    for (slot, &p) in response.iter_mut().flatten().zip(present) {
        if p == 1 {
            *slot = Some(Cow::Borrowed(chunks.next()?));
        }
    }
    (chunks.next().is_none() && chunks.remainder().is_empty() && decimation > 0).then_some(Shipped {
        key,
        decimation,
        response,
    })
}
