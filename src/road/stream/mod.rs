//! Roads streamed block by block: a stationary multi-line filter over seeded white noise,
//! applied by overlap-save in the frequency domain (realfft), so a road of any length is made
//! in fixed memory and depends only on its seed.
//!
//! - **Noise**: per generated line, unit Gaussian white noise drawn by sample index: tiles of
//!   [`NOISE_TILE`](noise::NOISE_TILE) samples, each from its own position of a seekable ChaCha8 stream (stream =
//!   line, word position = tile). Sample i of line m is the same whatever block, ride length
//!   or thread asks for it. The noise is drawn on a grid d times coarser than the road (d = 4
//!   at Δx = 0.01 m: [`noise_decimation`](design::noise_decimation)), at every d-th road sample, scaled by sqrt(d):
//!   below the coarse Nyquist bin its block spectrum is that of noise on every sample, and
//!   the responses are cut above it.
//! - **Filter**: per spatial-frequency bin of the design grid, the outputs are the lower
//!   Cholesky factor of a coherence times sqrt(G_d(n)/(2Δx)) times the noise (one-sided PSD of
//!   unit white noise at spacing Δx is 2Δx). The factor's rows are the track centre lines, then
//!   the outputs, each as the lines it averages; the coherence of two rows is the mean of
//!   z·K1(z) over their pairs of lines. Column m is noise line m, and each row depends on the
//!   rows before it only: a point-contact road needs two noise lines and is the centre lines
//!   of every road of its seed, a footprint road four (its centre lines and what the two
//!   footprint averages add to them) instead of one per line of the footprints, ten. A record
//!   of the lines themselves (`ridesweep road`) puts them after the footprint tracks, so
//!   their averages are the footprint inputs of a ride on that seed. Each output's response
//!   to each noise line is transformed to a centred impulse response of `2·half + 1` taps,
//!   Hann-windowed, and transformed back on the block
//!   grid. The window's main lobe, ±2/(2·half·Δx), rounds the band edges: `half` is chosen
//!   so that it spans [`EDGE_FRACTION`](design::EDGE_FRACTION) of the band's narrowest feature (its lower edge, or
//!   its width), up to 2^17 taps each side. At Δx = 0.01 m the default band (0.011–10
//!   cycles/m) reaches that cap: ±1310 m, 14 wavelengths of its lowest frequency, edges
//!   rounded over ±7 % of 0.011 cycles/m. (With ±28 %, 3.6 wavelengths, the time path's MSDV
//!   at 110–120 km/h fell 7–10 % below the spectral expectation of the sharp band.)
//! - **Contact**: the footprint output is the mean of the track's lines (its row of the
//!   factor), then averaged along the track over the patch length L by a short symmetric FIR
//!   fitted to the continuous average's response sin(πnL)/(πnL) over the band: the FIR a
//!   measured profile's lines go through in the sample domain, applied here as its gain on
//!   each block bin (the block keeps `margin` more samples each side for it).
//! - **Blocks**: the noise lines' block spectra, summed per output with its responses on the
//!   bins below the coarse Nyquist bin, are transformed back as d inverses on the noise grid
//!   (one per phase of the road grid); what a block's noise shares with the next block's is
//!   kept for it ([`CarriedNoise`](noise::CarriedNoise)).
//!
//! The statistics this makes and how they are checked: `docs/methods.md` ("Road").

mod block;
mod design;
mod noise;
mod plans;
#[cfg(test)]
mod tests;

pub(crate) use block::{block_spans, generate};
pub(crate) use design::{along_track, footprint_margin, footprint_weights, BlockGeometry, StreamDesign};
