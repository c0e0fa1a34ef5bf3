//! `run`: evaluate one shard of a sweep in parts, writing each finished part at once (so a
//! killed run resumes where it stopped), then merge the parts into the shard's dataset parts.

use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::evaluate::Evaluator;
use crate::metrics::axes::AxisDefinition;
use crate::model::statics::{StaticEquilibrium, StaticRange};
use crate::model::Params;
use crate::output::dataset::{Dataset, Manifest, ShardRecord};
use crate::output::schema::{DatasetTable, RunColumns};
use crate::output::table::{make_durable, read_metadata, read_parquet, write_parquet, write_table, Metadata};
use crate::progress::{stop_requested, Progress};
use crate::scenario::{Backend, Method, Scenario, Shard};
use crate::solve::plan::Plan;

pub(crate) struct RunOptions {
    pub(crate) out: PathBuf,
    pub(crate) shard: Shard,
    pub(crate) resume: bool,
    /// Scenarios per resumable part; `None`: [`default_part_size`].
    pub(crate) part_size: Option<usize>,
    pub(crate) quiet: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub(crate) struct RunSummary {
    pub(crate) record: ShardRecord,
    pub(crate) already_complete: bool,
    /// Wall time in the evaluator (s) and in writing, merging and syncing the tables (s).
    pub(crate) evaluate_s: f64,
    pub(crate) write_s: f64,
}

/// The manifest of `plan` evaluated by `method` in `shard_count` shards.
pub(crate) fn manifest(plan: &Plan, method: Method, shard_count: u32) -> Manifest {
    let f = &plan.file;
    let params_toml = toml::to_string(&plan.expansion.base_params).expect("parameters serialise");
    let organs_toml = toml::to_string(&plan.organs).expect("organs serialise");
    let solver = &f.file.solver;
    // The axes are hashed as read: a default that changed must not resume another's parts.
    let axes = format!("axes {} tilt_gravity {}", solver.axes, solver.tilt_gravity);
    let band = format!("road band {}", f.road_band().rule());
    let mut hash = Sha256::new();
    for part in [f.text.as_str(), &params_toml, &organs_toml, method.name(), &shard_count.to_string(), &axes, &band] {
        hash.update(part.as_bytes());
        hash.update([0u8]);
    }
    Manifest {
        tool: "ridesweep".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        sweep_sha256: format!("{:x}", hash.finalize()),
        scenario_file: f.origin.clone(),
        scenario_toml: f.text.clone(),
        params_toml,
        organs_toml,
        method,
        shard_count,
        scenario_count: plan.expansion.scenarios.len(),
        dt_s: solver.dt_s,
        settle_s: solver.settle_s,
        contact: solver.contact.name().into(),
        axes: solver.axes,
        tilt_gravity: (solver.axes == AxisDefinition::Iso).then_some(solver.tilt_gravity),
        road_band_cpm: widest_band(plan),
        road_band: f.road_band().rule().into(),
        road_dx_m: f.file.road.dx_m,
        lines_per_footprint: f.file.road.lines_per_footprint,
        checkpoint_s: f.file.output.checkpoint_s(),
        psd_resolution_hz: f.file.output.psd_resolution_hz,
        factor_paths: plan.expansion.factor_paths.clone(),
        static_equilibrium: Params::from_table(plan.expansion.base_params.clone(), &f.origin)
            .ok()
            .map(|p| StaticEquilibrium::of(&p)),
        static_range: (!plan.expansion.factor_paths.is_empty())
            .then(|| StaticRange::over(plan.expansion.design_points.iter().map(|p| &p.statics)))
            .flatten(),
        shards: Default::default(),
    }
}

/// The widest road band of the plan's roads: the lowest lower edge (cycles/m).
fn widest_band(plan: &Plan) -> [f64; 2] {
    let bands = plan.roads.keys.iter().map(|k| k.band);
    let widest = bands.reduce(|a, b| if b.lo_cpm < a.lo_cpm { b } else { a }).unwrap_or(plan.file.reference_band());
    [widest.lo_cpm, widest.hi_cpm]
}

/// Scenario-steps in a default part of a CPU time integration: seconds of work on two
/// cores, so that each part's five files (each written and synced) cost little beside it, and
/// Ctrl-C or a crash loses at most that.
const PART_STEPS: u64 = 50_000_000;

/// Scenarios per part where the user does not say: a GPU batch (4096) on the GPU; 64 spectral
/// responses; in a CPU time integration about [`PART_STEPS`] of work, 64 (long rides) to 4096
/// (short ones). Parts of 64 two-second rides spent half of a run writing and syncing files.
pub(crate) fn default_part_size(plan: &Plan, scenarios: &[&Scenario], evaluator: &dyn Evaluator) -> usize {
    const MOST: usize = 4096;
    const LEAST: usize = 64;
    if evaluator.backend() == Backend::Gpu {
        return MOST;
    }
    if evaluator.method() == Method::Spectral {
        return LEAST;
    }
    let steps: u64 = scenarios.iter().map(|s| plan.total_steps(s)).sum();
    let mean = (steps / scenarios.len().max(1) as u64).max(1);
    ((PART_STEPS / mean) as usize).clamp(LEAST, MOST)
}

/// The work plan of a shard in progress, kept beside its parts so a resume cuts the same parts.
#[derive(serde::Serialize, serde::Deserialize, PartialEq)]
struct WorkPlan {
    part_size: usize,
    scenario_ids: Vec<u32>,
}

/// Run one shard of `plan` with `evaluator` into `opts.out`: resume or clear the shard's
/// work, evaluate and write its pending parts, merge them into the shard's tables, record it.
pub(crate) fn run(plan: &Plan, evaluator: &mut dyn Evaluator, opts: &RunOptions) -> Result<RunSummary> {
    let started = Instant::now();
    evaluator.accepts(plan)?;
    let dataset = Dataset::new(&opts.out);
    let mut manifest = manifest(plan, evaluator.method(), opts.shard.count);
    dataset.claim(&manifest)?;
    let shard = opts.shard;
    if opts.resume && dataset.incomplete_shards(shard.count).iter().all(|(s, _)| *s != shard) {
        return Ok(RunSummary {
            record: dataset.read_record(shard)?,
            already_complete: true,
            evaluate_s: 0.0,
            write_s: 0.0,
        });
    }
    let scenarios = plan.expansion.shard(shard);
    let columns = plan.run_columns(evaluator.backend(), evaluator.method());
    let metadata = part_metadata(&manifest, shard, evaluator);
    let work = ShardWork { plan, dataset: &dataset, shard, columns: &columns, metadata: &metadata };
    let parts = work.evaluate_parts(evaluator, &scenarios, opts)?;
    let finishing = Instant::now();
    merge_parts(&dataset, shard, parts.count, &columns, &metadata)?;
    make_durable(&DatasetTable::ALL.map(|t| dataset.part_path(t, shard)))?;
    let record = ShardRecord {
        shard: shard.to_string(),
        scenarios: scenarios.len(),
        backend: evaluator.backend(),
        adapter: evaluator.adapter(),
        backend_chosen_because: evaluator.chosen_because(),
        threads: evaluator.threads(),
        wall_s: started.elapsed().as_secs_f64(),
        resumed_parts: parts.resumed,
    };
    record_shard(&dataset, &mut manifest, shard, &record)?;
    let write_s = parts.write_s + finishing.elapsed().as_secs_f64();
    Ok(RunSummary { record, already_complete: false, evaluate_s: parts.evaluate_s, write_s })
}

/// What one shard's run writes into and with.
struct ShardWork<'a> {
    plan: &'a Plan,
    dataset: &'a Dataset,
    shard: Shard,
    columns: &'a RunColumns<'a>,
    metadata: &'a Metadata,
}

/// The parts of a shard once all are written.
struct PartsDone {
    count: usize,
    /// Parts an earlier, interrupted run had finished.
    resumed: usize,
    /// Wall time in the evaluator and in writing the parts (s).
    evaluate_s: f64,
    write_s: f64,
}

impl ShardWork<'_> {
    /// Cuts `scenarios` into parts (those of an interrupted run on `--resume`), then evaluates
    /// and writes each part not yet done; Ctrl-C stops between parts.
    fn evaluate_parts(
        &self,
        evaluator: &mut dyn Evaluator,
        scenarios: &[&Scenario],
        opts: &RunOptions,
    ) -> Result<PartsDone> {
        let (plan, dataset, shard) = (self.plan, self.dataset, self.shard);
        let ids: Vec<u32> = scenarios.iter().map(|s| s.id).collect();
        let part_size = opts.part_size.unwrap_or_else(|| default_part_size(plan, scenarios, evaluator)).max(1);
        let part_size = work_plan(dataset, shard, ids, opts.resume, part_size)?;
        let parts: Vec<&[&Scenario]> = scenarios.chunks(part_size).collect();
        // A part is done when all its tables are there and readable: files are made durable
        // once, at the shard's end, so one that a power loss cut short before then is made again.
        let done = |p: usize| DatasetTable::ALL.iter().all(|&t| read_metadata(&dataset.work_part(t, shard, p)).is_ok());
        let resumed = (0..parts.len()).filter(|&p| done(p)).count();
        let pending_steps: u64 =
            (0..parts.len()).filter(|&p| !done(p)).flat_map(|p| parts[p].iter()).map(|s| plan.total_steps(s)).sum();
        let progress = Progress::new(pending_steps, opts.quiet, &shard.name());
        let (mut evaluate_s, mut write_s) = (0.0, 0.0);
        for (p, part) in parts.iter().enumerate() {
            if done(p) {
                continue;
            }
            if stop_requested() {
                progress.finish();
                let finished = (0..parts.len()).filter(|&q| done(q)).count();
                return Err(Error::interrupted(format!(
                    "interrupted: {finished} of {} parts of {} are done; run again with --resume to finish",
                    parts.len(),
                    shard.name()
                )));
            }
            progress.set_message(format!("{} part {}/{}", shard.name(), p + 1, parts.len()));
            let evaluating = Instant::now();
            let results = evaluator.evaluate(plan, part, &progress).inspect_err(|_| progress.finish())?;
            evaluate_s += evaluating.elapsed().as_secs_f64();
            let writing = Instant::now();
            // Side by side (the pool is idle between parts); a part is done only when all exist.
            DatasetTable::ALL.par_iter().try_for_each(|&table| {
                write_table(&dataset.work_part(table, shard, p), &table.of(&results, self.columns), self.metadata)
            })?;
            write_s += writing.elapsed().as_secs_f64();
        }
        progress.finish();
        Ok(PartsDone { count: parts.len(), resumed, evaluate_s, write_s })
    }
}

/// Writes the shard's completion record and removes its work; the run that completes the
/// dataset (the only one, or the last shard to finish) gathers every shard's record into the
/// manifest, so readers (`analyze`, the report) write nothing.
fn record_shard(dataset: &Dataset, manifest: &mut Manifest, shard: Shard, record: &ShardRecord) -> Result<()> {
    dataset.write_record(shard, record)?;
    let work = dataset.work_dir(shard);
    std::fs::remove_dir_all(&work).map_err(|e| Error::io(&work, "remove", e))?;
    if !dataset.incomplete_shards(shard.count).is_empty() {
        return Ok(());
    }
    dataset.remove_empty_work_root()?;
    for index in 0..shard.count {
        let each = Shard { index, count: shard.count };
        let record = if each == shard { record.clone() } else { dataset.read_record(each)? };
        manifest.shards.insert(each.to_string(), record);
    }
    dataset.write_manifest(manifest)
}

/// The part size of a shard's run, written beside its parts: on `resume`, the one its
/// unfinished parts were cut with (the scenarios must be the same); otherwise `part_size`,
/// the shard's earlier parts cleared.
fn work_plan(dataset: &Dataset, shard: Shard, ids: Vec<u32>, resume: bool, mut part_size: usize) -> Result<usize> {
    let plan_path = dataset.work_dir(shard).join("plan.json");
    if resume {
        dataset.remove_temporaries(shard)?;
        if let Ok(text) = std::fs::read_to_string(&plan_path) {
            let work: WorkPlan = serde_json::from_str(&text)
                .map_err(|e| Error::input(format!("{}: unreadable work plan: {e}", plan_path.display())))?;
            if work.scenario_ids != ids {
                return Err(Error::input(format!(
                    "{}: the unfinished parts belong to other scenarios; run without --resume",
                    plan_path.display()
                )));
            }
            part_size = work.part_size;
        }
    } else {
        dataset.clear_shard(shard)?;
    }
    let work = WorkPlan { part_size, scenario_ids: ids };
    crate::output::dataset::write_atomic(&plan_path, serde_json::to_string(&work).expect("plan").as_bytes())?;
    Ok(part_size)
}

/// Every table of the shard as the concatenation of its `parts` parts in order (one part is
/// its own concatenation: renamed into place); an empty shard still writes a zero-row part
/// with the full schema.
fn merge_parts(dataset: &Dataset, shard: Shard, parts: usize, columns: &RunColumns, metadata: &Metadata) -> Result<()> {
    for table in DatasetTable::ALL {
        if parts == 1 {
            let (from, to) = (dataset.work_part(table, shard, 0), dataset.part_path(table, shard));
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "create directory", e))?;
            }
            std::fs::rename(&from, &to).map_err(|e| Error::io(&to, "rename into place", e))?;
            continue;
        }
        let mut schema = None;
        let mut batches = Vec::new();
        for p in 0..parts {
            let (s, b) = read_parquet(&dataset.work_part(table, shard, p))?;
            schema.get_or_insert(s);
            batches.extend(b);
        }
        let schema = match schema {
            Some(s) => s,
            None => table.of(&[], columns).schema(),
        };
        write_parquet(&dataset.part_path(table, shard), schema, &batches, metadata)?;
    }
    Ok(())
}

fn part_metadata(manifest: &Manifest, shard: Shard, evaluator: &dyn Evaluator) -> Metadata {
    vec![
        ("ridesweep.version".into(), manifest.version.clone()),
        ("ridesweep.sweep_sha256".into(), manifest.sweep_sha256.clone()),
        ("ridesweep.scenario_file".into(), manifest.scenario_file.clone()),
        ("ridesweep.shard".into(), shard.to_string()),
        ("ridesweep.backend".into(), evaluator.backend().to_string()),
        ("ridesweep.method".into(), evaluator.method().to_string()),
        ("ridesweep.adapter".into(), evaluator.adapter().unwrap_or_default()),
        ("ridesweep.params_toml".into(), manifest.params_toml.clone()),
    ]
}

#[cfg(test)]
mod tests {

    use super::*;
    use crate::evaluate::cpu::CpuEvaluator;
    use crate::evaluate::spectral::SpectralEvaluator;

    fn plan(durations_s: &str) -> Plan {
        let text = format!(
            "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [60, 80]\ndurations_s = [{durations_s}]\nseeds = [1]\n\
             [solver]\ndt_s = 0.001\nsettle_s = 1.0\n[output]\npsd_resolution_hz = 1.0\n"
        );
        Plan::from_text(&text, "parts").expect("plan")
    }

    /// Parts hold about `PART_STEPS` of CPU work, within 64…4096 scenarios.
    #[test]
    fn default_parts_hold_seconds_of_work() {
        let part = |p: &Plan, evaluator: &dyn Evaluator| {
            let scenarios: Vec<&Scenario> = p.expansion.scenarios.iter().collect();
            default_part_size(p, &scenarios, evaluator)
        };
        // 2 s rides after a 1 s settle: 3000 steps, so 16 666 would fit; the most is 4096.
        assert_eq!(part(&plan("2"), &CpuEvaluator::F32), 4096);
        // 120 s: 121 000 steps, 413 of them.
        assert_eq!(part(&plan("120"), &CpuEvaluator::Reference), 413);
        // 20 min: 1 201 000 steps, 41 of them; the least is 64.
        assert_eq!(part(&plan("1200"), &CpuEvaluator::Reference), 64);
        assert_eq!(part(&plan("2"), &SpectralEvaluator), 64);
    }
}
