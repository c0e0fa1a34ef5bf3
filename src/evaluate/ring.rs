//! The GPU path's roads on the device: one ring per distinct road of a batch, written ahead
//! of its fastest front axle and overwritten behind its slowest rear axle, so device memory
//! is bounded by what the batch's rides span at once, not by their length. A ride indexes its
//! road by absolute sample modulo the ring's length (the shader's `road_offset + index %
//! road_len`), so its cursors, and its bits, are those of the whole road.
//!
//! A ring is at least one road block long (so every block is generated once however many
//! roads a batch drives) and at most the whole road (where it never wraps); in between it
//! holds the widest span its rides can reach: one chunk of the fastest ride plus the lead the
//! fastest gains on the slowest over the longest ride.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::solve::layout::{Cursor, ScenarioParams};
use crate::solve::motion::Motion;
use crate::solve::plan::Plan;

/// Samples a ride reads beyond its front axle's position: the look-ahead sample, the
/// whole-sample rounding of rear and front, and one for f32 round-off of the position.
const LOOK_AHEAD_SAMPLES: u64 = 4;

struct Ring {
    key: usize,
    /// First sample of the ring in the device buffer, and its length (samples).
    offset: usize,
    len: u64,
    /// Road samples [0, written) have been written (the last `len` of them are held).
    written: u64,
}

/// The rings of one batch and which ring each of its scenarios reads.
pub(crate) struct RoadRings {
    rings: Vec<Ring>,
    /// Each road's ring, and each scenario's.
    index: HashMap<usize, usize>,
    ring_of: Vec<usize>,
    /// Per scenario: steps it takes, and its front axle's whole-sample offset.
    total_steps: Vec<u32>,
    front_offset: Vec<u32>,
    /// Chunks advanced so far (the driver's chunks are all one length, so the next one
    /// starts at `chunks` times it).
    chunks: u32,
    /// The samples of the write being made, as the road gives them (f64) and as the device
    /// takes them (f32): reused chunk to chunk.
    staged: Vec<[f64; 4]>,
    outgoing: Vec<[f32; 4]>,
}

impl RoadRings {
    /// The rings of a batch whose scenarios read road `keys[i]` with parameters `params[i]`
    /// and motion `motions[i]`, integrated `chunk_steps` at a time.
    pub(crate) fn new(
        plan: &Plan,
        keys: &[usize],
        params: &[ScenarioParams<f64>],
        motions: &[Motion],
        chunk_steps: u32,
    ) -> Self {
        // Each distinct road's riders, in order of first appearance.
        let mut index: HashMap<usize, usize> = HashMap::new();
        let mut riders: Vec<(usize, Vec<usize>)> = Vec::new();
        let ring_of: Vec<usize> = keys
            .iter()
            .enumerate()
            .map(|(i, &key)| {
                let r = *index.entry(key).or_insert_with(|| {
                    riders.push((key, Vec::new()));
                    riders.len() - 1
                });
                riders[r].1.push(i);
                r
            })
            .collect();
        let total_steps: Vec<u32> = params.iter().map(|p| p.n_settle + p.n_measure).collect();
        let mut offset = 0;
        let rings = riders
            .iter()
            .map(|(key, on)| {
                let (slowest, fastest) = on
                    .iter()
                    .map(|&i| motions[i].step_samples_range())
                    .fold((f64::INFINITY, 0.0f64), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)));
                let longest = on.iter().map(|&i| total_steps[i]).max().unwrap_or(0) as f64;
                let front = on.iter().map(|&i| params[i].front_offset_index).max().unwrap_or(0) as u64;
                let span = ((fastest - slowest) * longest + (chunk_steps as f64 + 2.0) * fastest).ceil() as u64
                    + front
                    + 2 * LOOK_AHEAD_SAMPLES;
                let whole = plan.roads.grids[*key].n_samples as u64 + LOOK_AHEAD_SAMPLES;
                let len = span.max(plan.roads.block_len(*key)).min(whole);
                let ring = Ring { key: *key, offset, len, written: 0 };
                offset += len as usize;
                ring
            })
            .collect();
        RoadRings {
            rings,
            index,
            ring_of,
            total_steps,
            front_offset: params.iter().map(|p| p.front_offset_index).collect(),
            chunks: 0,
            staged: Vec::new(),
            outgoing: Vec::new(),
        }
    }

    /// The length of road `key`'s ring (samples; 0 if no scenario reads it).
    pub(crate) fn len_of(&self, key: usize) -> u64 {
        self.index.get(&key).map_or(0, |&r| self.rings[r].len)
    }

    /// Samples of the device buffer the rings take together.
    pub(crate) fn samples(&self) -> usize {
        self.rings.iter().map(|r| r.len as usize).sum()
    }

    /// Point each scenario at its ring.
    pub(crate) fn place(&self, params: &mut [ScenarioParams<f64>]) {
        for (p, &r) in params.iter_mut().zip(&self.ring_of) {
            p.road_offset = self.rings[r].offset as u32;
            p.road_len = self.rings[r].len as u32;
        }
    }

    /// Make the writes that put on the device, before the next chunk of `steps` steps runs
    /// from `cursors`, every sample it reads: `write(at, samples)` for samples from position
    /// `at` of the device's road buffer, each ring filled as far ahead as it holds once a ride
    /// needs a sample it has not written yet. Errors where a ring cannot hold what its rides
    /// span.
    pub(crate) fn advance(
        &mut self,
        plan: &Plan,
        steps: u32,
        cursors: &[Cursor<f32>],
        mut write: impl FnMut(usize, &[[f32; 4]]),
    ) -> Result<()> {
        let start = self.chunks * steps;
        self.chunks += 1;
        // Per ring, what its rides still running read (a finished one reads nothing).
        let mut spans = vec![(u64::MAX, 0u64); self.rings.len()];
        for (i, c) in cursors.iter().enumerate().filter(|&(i, _)| start < self.total_steps[i]) {
            let (first, end) = &mut spans[self.ring_of[i]];
            *first = (*first).min(c.start.rear_index as u64);
            let front = c.start.rear_index as u64 + c.reach(steps).ceil() as u64 + self.front_offset[i] as u64;
            *end = (*end).max(front + LOOK_AHEAD_SAMPLES);
        }
        for (ring, &(first, end)) in self.rings.iter_mut().zip(&spans) {
            if first == u64::MAX || end <= ring.written {
                continue;
            }
            if end - first > ring.len {
                return Err(Error::failed(format!(
                    "GPU road ring of {} samples cannot hold samples {first}..{end} of road {}",
                    ring.len, ring.key
                )));
            }
            // Everything before `first` is behind every ride: fill up to it plus a ring.
            let (from, to) = (ring.written.max(first), first + ring.len);
            self.staged.clear();
            plan.roads.wheel_samples(ring.key, from, (to - from) as usize, &mut self.staged);
            // [from, to) is at most a ring long: it wraps at most once.
            let head = ((ring.len - from % ring.len) as usize).min(self.staged.len());
            self.outgoing.clear();
            self.outgoing.extend(self.staged.iter().map(|w| w.map(|x| x as f32)));
            let (head, tail) = self.outgoing.split_at(head);
            for (at, piece) in [(from % ring.len, head), (0, tail)] {
                if !piece.is_empty() {
                    write(ring.offset + at as usize, piece);
                }
            }
            ring.written = to;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {

    use super::*;
    use crate::scenario::Scenario;

    /// One band for every speed, so that rides at two speeds share one road.
    const ROAD: &str = "[road]\nband_cpm = [0.011, 10]\n";

    fn plan(sweep: &str) -> Plan {
        let text =
            format!("[sweep]\n{sweep}\nseeds = [1]\n[solver]\ndt_s = 0.001\n[output]\npsd_resolution_hz = 1.0\n{ROAD}");
        Plan::from_text(&text, "ring test").unwrap()
    }

    /// Drive every ride of `plan` chunk by chunk with its rings' writes applied to a buffer,
    /// as the device applies them, and compare every sample each running ride reads with its
    /// whole road's. Returns the rings' samples and the whole road's.
    fn ride_rings(plan: &Plan) -> (usize, usize) {
        let scenarios: Vec<&Scenario> = plan.expansion.scenarios.iter().collect();
        let keys: Vec<usize> = scenarios.iter().map(|s| plan.road_of[s.id as usize]).collect();
        let (mut params, motions): (Vec<_>, Vec<_>) = scenarios.iter().map(|s| plan.ride_motion(s)).unzip();
        let whole = plan.roads.get(&keys);
        let mut rings = RoadRings::new(plan, &keys, &params, &motions, plan.chunk_steps);
        rings.place(&mut params);
        let mut buffer = vec![[f32::NAN; 4]; rings.samples()];
        let steps = plan.chunk_steps;
        let total = |p: &ScenarioParams<f64>| p.n_settle + p.n_measure;
        let longest = params.iter().map(total).max().unwrap();
        for start in (0..longest).step_by(steps as usize) {
            let cursors: Vec<Cursor<f32>> =
                params.iter().zip(&motions).map(|(p, m)| m.cursor(start.min(total(p)), steps)).collect();
            rings
                .advance(plan, steps, &cursors, |at, samples| buffer[at..at + samples.len()].copy_from_slice(samples))
                .unwrap();
            for ((p, c), road) in params.iter().zip(&cursors).zip(&whole).filter(|((p, _), _)| start < total(p)) {
                // From the rear axle at the chunk's start to the front axle's look-ahead at its end.
                let first = c.start.rear_index as usize;
                let end = first + c.reach(steps).ceil() as usize + p.front_offset_index as usize + 3;
                for i in first..end.min(road.samples.len()) {
                    let got = buffer[p.road_offset as usize + i % p.road_len as usize];
                    assert_eq!(got, road.samples[i].map(|x| x as f32), "sample {i} at step {start}");
                }
            }
        }
        (rings.samples(), whole[0].samples.len())
    }

    #[test]
    fn rides_at_one_speed_read_their_road_through_a_ring_one_block_long_at_any_length() {
        let rings = [150, 300].map(|duration_s| {
            let plan = plan(&format!("classes = [\"A\", \"C\"]\nspeeds_kmh = [120]\ndurations_s = [{duration_s}]"));
            let (ring, whole) = ride_rings(&plan);
            assert_eq!(ring as u64, plan.roads.block_len(0), "one ring, a block long, for {whole} samples of road");
            (ring, whole)
        });
        assert!(rings[0].0 == rings[1].0 && rings[1].1 > 4 * rings[1].0, "{rings:?}");
    }

    #[test]
    fn rides_at_two_speeds_share_a_ring_that_spans_their_drift() {
        // 40 and 120 km/h for 200 s: the fast ride gains 4.4 km on the slow one, more than a
        // block, and drives 6.7 km, so the ring wraps before its end.
        let plan = plan("classes = [\"C\"]\nspeeds_kmh = [40, 120]\ndurations_s = [200]");
        let (ring, whole) = ride_rings(&plan);
        assert!(ring as u64 > plan.roads.block_len(0) && ring < whole, "{ring} of {whole} samples");
    }
}
