//! The roads of a sweep: one realisation per (seed, track layout, contact, waviness), streamed
//! at unit roughness and shared by every class and speed. A road is made block by block
//! (`road::stream`) on first use and kept in a cache bounded in bytes, so memory does not grow
//! with ride length; a seed's road is the same in every shard, block size and thread count.
//! A measured profile is held whole (as read); its wheel inputs are formed from its lines
//! the way the stream forms a random road's from its lines.
//!
//! A road with discrete events is a key of its own (its events, its class's scale and where
//! its ride starts): it reads the blocks of the unit road it is built on, scales them and adds
//! the events' wheel inputs, formed from the events' elevation the way a measured road's are
//! from its lines. Its rides then multiply their samples by 1 ([`RoadSet::solver_scale`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;

use super::events::RoadEvents;
use super::measured::MeasuredProfile;
use super::stream::{along_track, block_spans, footprint_margin, footprint_weights, BlockGeometry, StreamDesign};
use super::surface::{RoadGrid, RoadOutput, SurfaceLayout};
use super::{Contact, SpatialBand};
use crate::error::{Error, Result};
use crate::model::{Params, N_WHEEL};

/// What makes two scenarios share a road.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RoadKey {
    pub(crate) seed: u64,
    pub(crate) layout: SurfaceLayout,
    pub(crate) contact: Contact,
    /// ISO 8608 waviness w of the road's PSD.
    pub(crate) waviness: f64,
    /// The spatial band it is generated over.
    pub(crate) band: SpatialBand,
    /// Discrete events on the road, if any.
    pub(crate) events: Option<RideEvents>,
}

impl RoadKey {
    /// Whether the road reads generated blocks (a flat road with events does not).
    fn reads_blocks(&self) -> bool {
        self.events.as_ref().is_none_or(|e| e.road_scale != 0.0)
    }
}

/// The events of one ride's road and what places them on it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RideEvents {
    pub(crate) events: Arc<RoadEvents>,
    /// What the unit random road is multiplied by under them: the class's road scale (0 on a
    /// flat road, 1 on a measured one).
    pub(crate) road_scale: f64,
    /// Road x (m) of the events' origin: the front axle's position when measurement starts.
    pub(crate) origin_m: f64,
}

/// What a scenario asks of its road.
#[derive(Debug, Clone)]
pub(crate) struct RoadNeed {
    pub(crate) seed: u64,
    pub(crate) params: Params,
    /// ISO 8608 waviness w of the road's PSD.
    pub(crate) waviness: f64,
    /// The spatial band of its road.
    pub(crate) band: SpatialBand,
    /// The road length it travels (m).
    pub(crate) length_m: f64,
    pub(crate) events: Option<RideEvents>,
}

/// Wheel inputs of one road at unit roughness, whole: per sample, the input of each wheel's
/// track ([FR, FL, RR, RL]) at x = i·dx. The rear wheels read it one wheelbase behind the front.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRoad {
    pub grid: RoadGrid,
    pub samples: Vec<[f64; N_WHEEL]>,
}

/// Road memory kept between uses at most (bytes). Blocks stay while the sweep has other
/// rides on the same road; a road ridden once keeps only its working blocks.
pub(crate) const ROAD_CACHE_BYTES: usize = 192 << 20;
/// Blocks kept in any case: the working window of every thread.
const MIN_BLOCKS_PER_THREAD: usize = 2;

type Block = Vec<Vec<f64>>;
/// A block (generated once, by whoever asks first), the request count of its last use and
/// its size in bytes.
type CacheEntry = (Arc<OnceLock<Block>>, u64, usize);

/// Generated blocks by (key index, block index), and the bytes they hold together.
#[derive(Default)]
struct BlockCache {
    entries: HashMap<(usize, u64), CacheEntry>,
    requests: u64,
    bytes: usize,
}

/// The roads a sweep needs and a bounded cache of their generated blocks.
pub struct RoadSet {
    pub(crate) keys: Vec<RoadKey>,
    /// The key whose generated blocks each key reads: the first with its seed, layout,
    /// contact, waviness and band (itself unless it has events).
    source: Vec<usize>,
    /// The along-track average of the events' elevation of each key with events and
    /// footprint contact (empty otherwise).
    event_weights: Vec<Vec<f64>>,
    /// The samples each road's longest ride reads.
    pub grids: Vec<RoadGrid>,
    /// The filter of each key's family, designed on first use (keys of one family share it).
    designs: Vec<Arc<OnceLock<StreamDesign>>>,
    cache: Mutex<BlockCache>,
    budget_bytes: usize,
    /// The sweep's measured road, if it drives one instead of random roads ...
    measured: Option<Arc<MeasuredProfile>>,
    /// ... and each key's wheel-track inputs on it, formed on first use.
    measured_tracks: Vec<OnceLock<Vec<Vec<f64>>>>,
}

/// The outputs a road's design makes: one per wheel track, in the key's contact.
fn track_outputs(key: &RoadKey) -> Vec<RoadOutput> {
    (0..key.layout.tracks.len()).map(|track| RoadOutput::Track { track, contact: key.contact }).collect()
}

/// Refuse a measured profile that a road of the sweep needs more of than it holds, or whose
/// two tracks the vehicle does not fit.
fn check_measured_reach(m: &MeasuredProfile, keys: &[RoadKey], grids: &[RoadGrid], dx_m: f64) -> Result<()> {
    for (k, g) in keys.iter().zip(grids) {
        if k.layout.tracks.len() != 2 {
            return Err(Error::input(format!(
                "{}: a measured profile has two wheel tracks: the vehicle's rear track half-width d must equal \
                     the front's c",
                m.origin
            )));
        }
        let needed = g.n_samples + footprint_margin(&k.layout, dx_m);
        if needed > m.ride_samples() {
            return Err(Error::input(format!(
                "{}: too short: the longest ride needs {:.1} m of road from its start ({} m after the \
                     record's first x_m; settling, the ride, the wheelbase and the footprint included), the \
                     record holds {:.1} m",
                m.origin,
                needed as f64 * dx_m,
                super::measured::LEAD_M,
                m.ride_samples() as f64 * dx_m
            )));
        }
    }
    Ok(())
}

impl RoadSet {
    /// `needs`: what each scenario asks of its road. Returns the set and each scenario's road
    /// index. With `measured`, every scenario drives that profile; one whose vehicle needs
    /// more than two tracks or more road than it holds is refused.
    pub(crate) fn plan(
        needs: impl Iterator<Item = RoadNeed>,
        contact: Contact,
        lines_per_footprint: usize,
        dx_m: f64,
        measured: Option<Arc<MeasuredProfile>>,
    ) -> Result<(RoadSet, Vec<usize>)> {
        let lines_per_footprint = measured.as_ref().map_or(lines_per_footprint, |m| m.lines_per_track);
        let mut keys: Vec<RoadKey> = Vec::new();
        let mut lengths: Vec<f64> = Vec::new();
        let mut riders: Vec<usize> = Vec::new();
        let mut index = Vec::new();
        for need in needs {
            let layout = SurfaceLayout::new(&need.params, lines_per_footprint);
            let key = RoadKey {
                seed: need.seed,
                layout,
                contact,
                waviness: need.waviness,
                band: need.band,
                events: need.events,
            };
            let length = need.length_m;
            let k = match keys.iter().position(|k| *k == key) {
                Some(k) => k,
                None => {
                    keys.push(key);
                    lengths.push(0.0);
                    riders.push(0);
                    keys.len() - 1
                }
            };
            lengths[k] = lengths[k].max(length);
            riders[k] += 1;
            index.push(k);
        }
        let grids: Vec<RoadGrid> =
            keys.iter().zip(&lengths).map(|(k, &l)| RoadGrid::covering(l, dx_m, k.band, k.waviness)).collect();
        if let Some(m) = &measured {
            check_measured_reach(m, &keys, &grids, dx_m)?;
        }
        let mut designs: Vec<Arc<OnceLock<StreamDesign>>> = Vec::new();
        let mut source = Vec::new();
        for (i, k) in keys.iter().enumerate() {
            let same_family = |o: &RoadKey| o.layout == k.layout && o.waviness == k.waviness && o.band == k.band;
            let family = keys[..i].iter().position(same_family);
            designs.push(family.map_or_else(|| Arc::new(OnceLock::new()), |j| designs[j].clone()));
            let unit = |o: &RoadKey| o.seed == k.seed && same_family(o);
            source.push(keys[..i].iter().position(unit).unwrap_or(i));
        }
        // A block is kept between its rides when several rides read it, whatever their events.
        let mut source_riders = vec![0; keys.len()];
        for (k, n) in riders.iter().enumerate() {
            if keys[k].reads_blocks() {
                source_riders[source[k]] += n;
            }
        }
        // One filter fit per layout (keys with events are one per ride speed and class).
        let mut event_weights: Vec<Vec<f64>> = Vec::new();
        for (i, k) in keys.iter().enumerate() {
            let weights = match (&k.events, contact) {
                (Some(_), Contact::Footprint) => {
                    let same = |o: usize| keys[o].layout == k.layout && keys[o].band.hi_cpm == k.band.hi_cpm;
                    match (0..i).find(|&o| same(o) && !event_weights[o].is_empty()) {
                        Some(o) => event_weights[o].clone(),
                        None => footprint_weights(&k.layout, dx_m, k.band),
                    }
                }
                _ => Vec::new(),
            };
            event_weights.push(weights);
        }
        // What rides share is worth keeping whole (in whole blocks); what one ride reads is
        // not read again.
        let shared_bytes: usize = (0..keys.len())
            .filter(|&k| source_riders[k] > 1)
            .map(|k| {
                let outputs = track_outputs(&keys[k]);
                let geometry = BlockGeometry::new(&keys[k].layout, dx_m, keys[k].band, &outputs);
                let longest = (0..keys.len()).filter(|&o| source[o] == k).map(|o| grids[o].n_samples).max();
                longest.unwrap_or(0).div_ceil(geometry.block_len) * geometry.block_bytes(outputs.len())
            })
            .sum();
        let set = RoadSet {
            measured_tracks: keys.iter().map(|_| OnceLock::new()).collect(),
            keys,
            source,
            event_weights,
            grids,
            designs,
            cache: Mutex::default(),
            budget_bytes: shared_bytes.min(ROAD_CACHE_BYTES),
            measured,
        };
        Ok((set, index))
    }

    /// The measured road the sweep drives, if any.
    pub(crate) fn measured(&self) -> Option<&MeasuredProfile> {
        self.measured.as_deref()
    }

    /// The measured road's wheel-track inputs for `key`'s layout and contact: the centre line
    /// (point), or the mean of the footprint's lines averaged along the track by the stream's
    /// own filter (footprint), from the rides' start.
    fn measured_tracks(&self, profile: &MeasuredProfile, key: usize) -> Vec<Vec<f64>> {
        let k = &self.keys[key];
        let g = &self.grids[key];
        let start = profile.lead_samples();
        k.layout
            .tracks
            .iter()
            .map(|track| match k.contact {
                Contact::Point => profile.lines[track.centre_line][start..start + g.n_samples].to_vec(),
                Contact::Footprint => {
                    let margin = footprint_margin(&k.layout, g.dx_m);
                    let span = start - margin..start + g.n_samples + margin;
                    let mean: Vec<f64> = span
                        .map(|i| {
                            track.lines.iter().map(|&l| profile.lines[l][i]).sum::<f64>() / track.lines.len() as f64
                        })
                        .collect();
                    along_track(&footprint_weights(&k.layout, g.dx_m, g.band), &mean, g.n_samples)
                }
            })
            .collect()
    }

    /// Take over `previous`'s designs and generated blocks when both sets plan the same roads
    /// (a fit that changes no parameter of the road layout or the wheelbase regenerates nothing).
    pub(crate) fn reuse(&mut self, previous: RoadSet) {
        if self.keys == previous.keys && self.grids == previous.grids && self.measured == previous.measured {
            self.designs = previous.designs;
            self.cache = previous.cache;
            self.measured_tracks = previous.measured_tracks;
        }
    }

    fn new_design(&self, key: usize) -> StreamDesign {
        self.with_filter_inputs(key, StreamDesign::new)
    }

    /// The filter of road `key`'s family designed now (never a shipped one), and the key that
    /// names its inputs in a shipped file.
    pub fn design_afresh(&self, key: usize) -> (String, StreamDesign) {
        (self.with_filter_inputs(key, super::shipped::key), self.with_filter_inputs(key, StreamDesign::designed))
    }

    /// `f` of the inputs of road `key`'s filter: layout, spacing, band, waviness and outputs.
    fn with_filter_inputs<T>(
        &self,
        key: usize,
        f: impl FnOnce(&SurfaceLayout, f64, SpatialBand, f64, &[RoadOutput]) -> T,
    ) -> T {
        let (k, g) = (&self.keys[key], &self.grids[key]);
        f(&k.layout, g.dx_m, g.band, k.waviness, &track_outputs(k))
    }

    /// The filter runs on road `key` use (its family's, designed by [`design`](Self::design)
    /// or [`prepare`](Self::prepare)).
    pub fn designed(&self, key: usize) -> &StreamDesign {
        self.designs[key].get().expect("designed by prepare()")
    }

    /// Design the filters of `wanted` roads (each family once; the first [`prepare`](Self::prepare)
    /// does it too). Call from outside the pool's tasks. Returns the designed families.
    pub fn design(&self, wanted: &[usize]) -> Vec<usize> {
        let mut keys: Vec<usize> =
            wanted.iter().filter(|&&k| self.keys[k].reads_blocks()).map(|&k| self.source[k]).collect();
        keys.sort_unstable();
        keys.dedup();
        for &k in &keys {
            if self.designs[k].get().is_none() {
                // Designed outside the OnceLock: its parallel bins must not run inside a lock.
                let _ = self.designs[k].set(self.new_design(k));
            }
        }
        keys
    }

    /// Design the filters of `wanted` roads and generate their first two blocks, in parallel.
    /// Call before reading them, from outside the pool's tasks.
    pub(crate) fn prepare(&self, wanted: &[usize]) {
        if let Some(profile) = &self.measured {
            let mut keys = wanted.to_vec();
            keys.sort_unstable();
            keys.dedup();
            keys.par_iter().for_each(|&k| {
                self.measured_tracks[k].get_or_init(|| self.measured_tracks(profile, k));
            });
            return;
        }
        let keys = self.design(wanted);
        // The first two blocks of each (those its rides read): work for both cores even with one road.
        let first: Vec<(usize, u64)> = keys
            .iter()
            .flat_map(|&k| {
                let blocks = (self.grids[k].n_samples as u64).div_ceil(self.block_len(k));
                (0..blocks.min(2)).map(move |b| (k, b))
            })
            .collect();
        first.par_iter().for_each(|&(k, b)| {
            self.block(k, b);
        });
    }

    /// What a ride on road `key` multiplies its samples by: `roughness_scale` (its class's road
    /// scale), or 1 where the road's samples carry their scale with their events.
    pub(crate) fn solver_scale(&self, key: usize, roughness_scale: f64) -> f64 {
        match self.keys[key].events {
            Some(_) => 1.0,
            None => roughness_scale,
        }
    }

    /// The cache entry of block `b` of road `key` (a source key), and whether it was just made. Evicts the
    /// least recently used blocks beyond the budget (those being read stay alive through
    /// their Arc until their readers drop them).
    fn entry(&self, key: usize, b: u64) -> (Arc<OnceLock<Block>>, bool) {
        let block_bytes = self.designed(key).block_bytes();
        let mut guard = self.cache.lock().expect("road cache lock");
        let cache = &mut *guard;
        cache.requests += 1;
        let now = cache.requests;
        let mut fresh = false;
        let entry = cache.entries.entry((key, b)).or_insert_with(|| {
            fresh = true;
            (Arc::new(OnceLock::new()), now, block_bytes)
        });
        entry.1 = now;
        let wanted = entry.0.clone();
        let keep = MIN_BLOCKS_PER_THREAD * rayon::current_num_threads();
        if fresh {
            cache.bytes += block_bytes;
        }
        while cache.entries.len() > keep && cache.bytes > self.budget_bytes {
            let oldest = *cache.entries.iter().min_by_key(|(_, (_, used, _))| *used).expect("non-empty").0;
            cache.bytes -= cache.entries.remove(&oldest).expect("just found").2;
        }
        (wanted, fresh)
    }

    /// Block `b` of road `key`, generated by the first thread that asks (the others wait for it).
    fn block(&self, key: usize, b: u64) -> Arc<OnceLock<Block>> {
        let (entry, _) = self.entry(key, b);
        entry.get_or_init(|| self.generate(key, b));
        entry
    }

    /// Block `b` of road `key`, made from its seed (uncached).
    fn generate(&self, key: usize, b: u64) -> Block {
        self.designed(key).block(self.keys[key].seed, b as i64, self.is_read(key, b + 1))
    }

    /// Whether a ride reads block `b` of source key `key` (the planned roads of every key
    /// built on it; a block read beyond them is made all the same, its noise drawn anew).
    fn is_read(&self, key: usize, b: u64) -> bool {
        let start = b * self.block_len(key);
        (0..self.keys.len()).any(|k| self.source[k] == key && start < self.grids[k].n_samples as u64)
    }

    /// Have block `b` of road `key` generated on a free pool thread, ahead of its readers. A
    /// no-op where the block is cached already, past the road's planned length, or evicted
    /// before its turn.
    pub(crate) fn prefetch<'s>(&'s self, scope: &rayon::Scope<'s>, key: usize, b: u64) {
        // Nothing past the longest ride's road (a measured road is one block).
        let past_end = || b * self.block_len(key) >= self.grids[key].n_samples as u64;
        if self.measured.is_some() || !self.keys[key].reads_blocks() || past_end() {
            return;
        }
        let key = self.source[key];
        let (entry, fresh) = self.entry(key, b);
        if fresh {
            let entry = Arc::downgrade(&entry);
            scope.spawn(move |_| {
                if let Some(entry) = entry.upgrade() {
                    entry.get_or_init(|| self.generate(key, b));
                }
            });
        }
    }

    /// Samples per block of road `key` (a measured road, or a flat one, is one block).
    pub(crate) fn block_len(&self, key: usize) -> u64 {
        if self.measured.is_some() || !self.keys[key].reads_blocks() {
            return self.grids[key].n_samples as u64;
        }
        // Known before the design is made.
        self.designs[key].get().map_or_else(
            || {
                let (k, g) = (&self.keys[key], &self.grids[key]);
                BlockGeometry::new(&k.layout, g.dx_m, g.band, &track_outputs(k)).block_len
            },
            StreamDesign::block_len,
        ) as u64
    }

    /// Wheel inputs of road `key` at samples start..start + len, appended to `out`.
    pub(crate) fn wheel_samples(&self, key: usize, start: u64, len: usize, out: &mut Vec<[f64; N_WHEEL]>) {
        if len == 0 {
            return;
        }
        let Some(events) = &self.keys[key].events else {
            return self.unit_samples(key, start, len, out);
        };
        let from = out.len();
        if events.road_scale == 0.0 {
            out.resize(from + len, [0.0; N_WHEEL]);
        } else {
            self.unit_samples(key, start, len, out);
            for sample in &mut out[from..] {
                sample.iter_mut().for_each(|q| *q *= events.road_scale);
            }
        }
        self.add_events(key, events, start, &mut out[from..]);
    }

    /// Adds the wheel inputs of `events` on road `key` at samples start..start + out.len() to
    /// `out`: per track, its elevation under the centre line (point contact) or averaged along
    /// the track by the footprint's weights; a bump spans every line of a track and a pothole
    /// its whole track, so the mean across the footprint's lines is the track's elevation.
    fn add_events(&self, key: usize, events: &RideEvents, start: u64, out: &mut [[f64; N_WHEEL]]) {
        // Stretches checked for events at a time: most of a road between events is flat.
        const STRETCH: usize = 4096;
        let k = &self.keys[key];
        let dx_m = self.grids[key].dx_m;
        let weights = &self.event_weights[key];
        let margin = weights.len() / 2;
        for (piece, first) in out.chunks_mut(STRETCH).zip((start..).step_by(STRETCH)) {
            let ride_x_m = |i: usize| (first as f64 + i as f64 - margin as f64) * dx_m - events.origin_m;
            let reach = piece.len() + 2 * margin;
            if events.events.none_within(ride_x_m(0), ride_x_m(reach)) {
                continue;
            }
            for (t, track) in k.layout.tracks.iter().enumerate() {
                let raw: Vec<f64> =
                    (0..reach).map(|i| events.events.elevation_m(ride_x_m(i), track.y_m > 0.0)).collect();
                let input = if weights.is_empty() { raw } else { along_track(weights, &raw, piece.len()) };
                for (sample, q) in piece.iter_mut().zip(&input) {
                    for (w, value) in sample.iter_mut().enumerate() {
                        if k.layout.wheel_track[w] == t {
                            *value += q;
                        }
                    }
                }
            }
        }
    }

    /// Wheel inputs of road `key`'s unit road (or measured road) at samples start..start +
    /// len, appended to `out`.
    fn unit_samples(&self, key: usize, start: u64, len: usize, out: &mut Vec<[f64; N_WHEEL]>) {
        let wheel_track = self.keys[key].layout.wheel_track;
        if self.measured.is_some() {
            // Past the planned road (ROAD_MARGIN_M beyond the longest ride) read only the
            // steps a chunk would take after its ride has ended, which no ride uses: they see
            // the last sample.
            let tracks = self.measured_tracks[key].get().expect("formed by prepare()");
            let last = self.grids[key].n_samples - 1;
            let within = start as usize..start as usize + len;
            out.extend(within.map(|i| std::array::from_fn(|w| tracks[wheel_track[w]][i.min(last)])));
            return;
        }
        for (b, within) in block_spans(start as i64, len, self.designed(key).block_len()) {
            let entry = self.block(self.source[key], b as u64);
            let block = entry.get().expect("generated by block()");
            // Four slices zipped, not indexed per sample and wheel: no bounds checks in the loop.
            let [a, b, c, d] = wheel_track.map(|t| &block[t][within.clone()]);
            out.extend(a.iter().zip(b).zip(c).zip(d).map(|(((a, b), c), d)| [*a, *b, *c, *d]));
        }
    }

    /// The whole roads for `wanted` (indices into `keys`), one per entry, each distinct road
    /// assembled once.
    pub fn get(&self, wanted: &[usize]) -> Vec<Arc<WheelRoad>> {
        self.prepare(wanted);
        let mut made: Vec<(usize, Arc<WheelRoad>)> = Vec::new();
        wanted
            .iter()
            .map(|&k| {
                if let Some((_, road)) = made.iter().find(|(m, _)| *m == k) {
                    return road.clone();
                }
                let grid = self.grids[k];
                let mut samples = Vec::with_capacity(grid.n_samples);
                self.wheel_samples(k, 0, grid.n_samples, &mut samples);
                let road = Arc::new(WheelRoad { grid, samples });
                made.push((k, road.clone()));
                road
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rides that share a road keep all of its blocks between them, whatever their distance
    /// along it: a second ride over the whole road regenerates nothing.
    #[test]
    fn a_shared_road_is_made_once_per_block() {
        let params = Params::default();
        // 20 km on one seed, point contact: 8 blocks of 2.6 km, more than the working blocks.
        let needs = (0..2).map(|_| RoadNeed {
            seed: 1,
            params: params.clone(),
            waviness: 2.0,
            band: SpatialBand::PAPER,
            length_m: 20_000.0,
            events: None,
        });
        let (roads, index) = RoadSet::plan(needs, Contact::Point, 5, 0.01, None).unwrap();
        assert_eq!(index, [0, 0]);
        roads.prepare(&[0]);
        let n = roads.grids[0].n_samples;
        let blocks = (n as u64).div_ceil(roads.block_len(0));
        assert!(blocks as usize > MIN_BLOCKS_PER_THREAD * rayon::current_num_threads());
        let mut samples = Vec::new();
        roads.wheel_samples(0, 0, n, &mut samples);
        let first: Vec<_> = (0..blocks).map(|b| roads.block(0, b)).collect();
        samples.clear();
        roads.wheel_samples(0, 0, n, &mut samples);
        let second: Vec<_> = (0..blocks).map(|b| roads.block(0, b)).collect();
        assert!(first.iter().zip(&second).all(|(a, b)| Arc::ptr_eq(a, b)), "a block was made again");
    }
}
