//! The roads of a sweep: one realisation per (seed, track layout, contact, waviness), long enough for
//! the longest ride that uses it, generated once at unit roughness and shared by every class
//! and speed. Lengths come from the whole expansion, so a seed's road is the same in every
//! shard; generated roads are cached within a byte budget and regenerated if evicted.

use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::surface::{generate, RoadGrid, RoadOutput, SurfaceLayout};
use super::{Contact, SpatialBand};
use crate::model::{Params, N_WHEEL};

/// What makes two scenarios share a road.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadKey {
    pub seed: u64,
    pub layout: SurfaceLayout,
    pub contact: Contact,
    /// ISO 8608 waviness w of the road's PSD.
    pub waviness: f64,
}

/// Wheel inputs of one road at unit roughness: per sample, the input of each wheel's track
/// ([FR, FL, RR, RL]) at x = i·dx. The rear wheels read it one wheelbase behind the front.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRoad {
    pub grid: RoadGrid,
    pub samples: Vec<[f64; N_WHEEL]>,
}

impl WheelRoad {
    pub fn generate(key: &RoadKey, grid: &RoadGrid) -> Self {
        let outputs: Vec<RoadOutput> =
            (0..key.layout.tracks.len()).map(|track| RoadOutput::Track { track, contact: key.contact }).collect();
        let tracks = generate(&key.layout, grid, key.seed, &outputs);
        let samples =
            (0..grid.n_samples).map(|i| std::array::from_fn(|w| tracks[key.layout.wheel_track[w]][i])).collect();
        WheelRoad { grid: *grid, samples }
    }

    pub fn bytes(&self) -> usize {
        self.samples.len() * std::mem::size_of::<[f64; N_WHEEL]>()
    }
}

/// The roads a sweep needs and a bounded cache of generated ones.
pub struct RoadSet {
    pub keys: Vec<RoadKey>,
    pub grids: Vec<RoadGrid>,
    cache: Mutex<RoadCache>,
    budget_bytes: usize,
}

/// Generated roads by key index, each with the request count at which it was last used.
#[derive(Default)]
struct RoadCache {
    entries: Vec<(usize, Arc<WheelRoad>, u64)>,
    requests: u64,
}

/// Road memory kept between uses (bytes).
pub const ROAD_CACHE_BYTES: usize = 2 << 30;

impl RoadSet {
    /// `needs`: for each scenario, (seed, its parameters, its road's waviness, the road length
    /// it travels in m). Returns the set and each scenario's road index.
    pub fn plan(
        needs: impl Iterator<Item = (u64, Params, f64, f64)>,
        contact: Contact,
        lines_per_footprint: usize,
        dx_m: f64,
        band: SpatialBand,
    ) -> (RoadSet, Vec<usize>) {
        let mut keys: Vec<RoadKey> = Vec::new();
        let mut lengths: Vec<f64> = Vec::new();
        let mut index = Vec::new();
        for (seed, params, waviness, length) in needs {
            let key = RoadKey { seed, layout: SurfaceLayout::new(&params, lines_per_footprint), contact, waviness };
            let k = match keys.iter().position(|k| *k == key) {
                Some(k) => k,
                None => {
                    keys.push(key);
                    lengths.push(0.0);
                    keys.len() - 1
                }
            };
            lengths[k] = lengths[k].max(length);
            index.push(k);
        }
        let grids = keys.iter().zip(&lengths).map(|(k, &l)| RoadGrid::covering(l, dx_m, band, k.waviness)).collect();
        let set = RoadSet { keys, grids, cache: Mutex::default(), budget_bytes: ROAD_CACHE_BYTES };
        (set, index)
    }

    /// Take over `previous`'s generated roads when both sets plan the same roads (a fit that
    /// changes no parameter of the road layout or the wheelbase regenerates nothing).
    pub fn reuse(&mut self, previous: RoadSet) {
        if self.keys == previous.keys && self.grids == previous.grids {
            self.cache = previous.cache;
        }
    }

    /// The generated roads for `wanted` (indices into `keys`), generating missing ones in parallel.
    pub fn get(&self, wanted: &[usize]) -> Vec<Arc<WheelRoad>> {
        let mut unique: Vec<usize> = wanted.to_vec();
        unique.sort_unstable();
        unique.dedup();
        let missing: Vec<usize> = {
            let cache = self.cache.lock().expect("road cache lock");
            unique.iter().copied().filter(|k| !cache.entries.iter().any(|(c, _, _)| c == k)).collect()
        };
        let fresh: Vec<(usize, Arc<WheelRoad>)> =
            missing.par_iter().map(|&k| (k, Arc::new(WheelRoad::generate(&self.keys[k], &self.grids[k])))).collect();
        let mut guard = self.cache.lock().expect("road cache lock");
        let cache = &mut *guard;
        cache.entries.extend(fresh.into_iter().map(|(k, road)| (k, road, 0)));
        cache.requests += 1;
        let now = cache.requests;
        let entries = &mut cache.entries;
        let out: Vec<Arc<WheelRoad>> = wanted
            .iter()
            .map(|k| {
                let entry = entries.iter_mut().find(|(c, _, _)| c == k).expect("just generated");
                entry.2 = now;
                entry.1.clone()
            })
            .collect();
        // Evict the least recently used roads beyond the budget (those in use stay alive
        // through their Arc until the caller drops them).
        while entries.iter().map(|(_, r, _)| r.bytes()).sum::<usize>() > self.budget_bytes && entries.len() > 1 {
            let oldest = (0..entries.len()).min_by_key(|&i| entries[i].2).expect("non-empty");
            if entries[oldest].2 == now {
                break;
            }
            entries.swap_remove(oldest);
        }
        out
    }
}
