//! The white noise under every road: drawn by sample index from seekable ChaCha8 streams, and
//! what one block carries to the next.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Noise samples per independently seeded tile.
pub(crate) const NOISE_TILE: usize = 4096;

/// ChaCha words reserved per tile: 4096 normals take about 8 200 (the ziggurat rarely
/// draws twice), so tiles never overlap.
const TILE_WORDS: u128 = 1 << 20;

/// Noise kept for the next blocks of the roads being read, at most (bytes): a footprint
/// road's four lines carry about 2 MB from block to block on 1 cm samples, so sixteen roads
/// read side by side.
const CARRIED_NOISE_BYTES: usize = 32 << 20;

/// Noise lines one block drew that the next block of the same road reads too (consecutive
/// transforms overlap by about half, and drawing was the largest part of a block), by seed,
/// line and first noise sample. A block takes what its predecessor kept; the oldest are
/// dropped beyond [`CARRIED_NOISE_BYTES`]. The samples are those [`white_noise`] draws for
/// the same indices, so the road does not depend on whether they were kept.
#[derive(Default)]
pub(super) struct CarriedNoise {
    pub(super) lines: VecDeque<(u64, usize, i64, Vec<f64>)>,
    bytes: usize,
}

impl CarriedNoise {
    pub(super) fn take(&mut self, seed: u64, line: usize, first: i64) -> Option<Vec<f64>> {
        let at = self.lines.iter().position(|&(s, l, f, _)| (s, l, f) == (seed, line, first))?;
        let (.., noise) = self.lines.remove(at).expect("just found");
        self.bytes -= std::mem::size_of_val(&noise[..]);
        Some(noise)
    }

    pub(super) fn keep(&mut self, seed: u64, line: usize, first: i64, noise: Vec<f64>) {
        // A block made again (after the road cache dropped it) keeps what is kept already.
        if self.lines.iter().any(|&(s, l, f, _)| (s, l, f) == (seed, line, first)) {
            return;
        }
        self.bytes += std::mem::size_of_val(&noise[..]);
        self.lines.push_back((seed, line, first, noise));
        while self.bytes > CARRIED_NOISE_BYTES {
            let (.., oldest) = self.lines.pop_front().expect("bytes are held by lines");
            self.bytes -= std::mem::size_of_val(&oldest[..]);
        }
    }
}

/// Unit white noise of line `line` of road `seed` at samples first..first + out.len().
pub(super) fn white_noise(seed: u64, line: u64, first: i64, out: &mut [f64]) {
    let tile_of = |i: i64| i.div_euclid(NOISE_TILE as i64);
    let mut i = first;
    let end = first + out.len() as i64;
    while i < end {
        let tile = tile_of(i);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(line);
        // Tiles left of x = 0 exist too (the filter reads before the road's start).
        rng.set_word_pos((tile as i128 + (1i128 << 62)) as u128 * TILE_WORDS);
        let tile_start = tile * NOISE_TILE as i64;
        let tile_end = (tile_start + NOISE_TILE as i64).min(end);
        for j in tile_start..tile_end {
            let x: f64 = StandardNormal.sample(&mut rng);
            if j >= i {
                out[(j - first) as usize] = x;
            }
        }
        i = tile_end;
    }
}
