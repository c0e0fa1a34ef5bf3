//! The dataset directory (docs/user-guide.md, "The dataset"): one folder per table with one Parquet part per
//! shard, `manifest.json`, shard completion records, and the work folder of resumable parts.
//!
//! ```text
//! OUT/manifest.json
//! OUT/scenarios/part-00000-of-00004.parquet    (also organs/, dose/)
//! OUT/_shards/part-00000-of-00004.json         written last: the shard is complete
//! OUT/_work/part-00000-of-00004/…              parts of a shard in progress (resume)
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::schema::DatasetTable;
use crate::error::{Error, Result};
use crate::metrics::axes::AxisDefinition;
use crate::model::statics::{StaticEquilibrium, StaticRange};
use crate::scenario::{Backend, Method, Shard};

/// What a dataset is: identical for every shard of one sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub(crate) tool: String,
    pub(crate) version: String,
    /// SHA-256 of everything that determines the results (scenario text, parameters,
    /// organ table, method, shard count).
    pub(crate) sweep_sha256: String,
    pub(crate) scenario_file: String,
    pub(crate) scenario_toml: String,
    /// The parameter table the sweep started from (before design factors).
    pub(crate) params_toml: String,
    pub(crate) organs_toml: String,
    pub(crate) method: Method,
    pub(crate) shard_count: u32,
    pub(crate) scenario_count: usize,
    pub(crate) dt_s: f64,
    pub(crate) settle_s: f64,
    pub(crate) contact: String,
    /// The axes' definition the metrics are read by (datasets written before it was recorded
    /// were read by the paper's), and for ISO's whether gravity along a tilted seat counts.
    #[serde(default = "axes_before_the_record")]
    pub(crate) axes: AxisDefinition,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) tilt_gravity: Option<bool>,
    /// The widest band any ride's road is generated over (cycles/m): the lowest lower edge.
    pub(crate) road_band_cpm: [f64; 2],
    /// How each ride's band was chosen: "fixed" (`[road] band_cpm`; datasets written before
    /// it was recorded) or "follows the metrics" (the scenarios table's `road_band_lo_cpm`).
    #[serde(default = "fixed_band")]
    pub(crate) road_band: String,
    pub(crate) road_dx_m: f64,
    pub(crate) lines_per_footprint: usize,
    pub(crate) checkpoint_s: f64,
    pub(crate) psd_resolution_hz: f64,
    pub(crate) factor_paths: Vec<String>,
    /// Static tyre loads and deflections of the base parameters (before design factors);
    /// absent in datasets written before it was recorded.
    #[serde(default)]
    pub(crate) static_equilibrium: Option<StaticEquilibrium>,
    /// [min, max] of each static figure over the design points, when there are factors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) static_range: Option<StaticRange>,
    /// Completion records of the shards, filled in by single-shard runs and by `analyze`.
    #[serde(default)]
    pub(crate) shards: BTreeMap<String, ShardRecord>,
}

fn fixed_band() -> String {
    "fixed".into()
}

fn axes_before_the_record() -> AxisDefinition {
    AxisDefinition::Paper
}

/// How one shard was computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ShardRecord {
    pub(crate) shard: String,
    pub(crate) scenarios: usize,
    pub(crate) backend: Backend,
    /// The GPU adapter (name, driver, device type) when the backend is the GPU.
    pub(crate) adapter: Option<String>,
    /// Why `--backend auto` chose the backend (absent where it was named).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) backend_chosen_because: Option<String>,
    pub(crate) threads: usize,
    pub(crate) wall_s: f64,
    /// Parts reused from an earlier, interrupted run.
    pub(crate) resumed_parts: usize,
}

/// Paths of a dataset directory.
#[derive(Debug, Clone)]
pub(crate) struct Dataset {
    pub(crate) root: PathBuf,
}

impl Dataset {
    pub(crate) fn new(root: &Path) -> Self {
        Dataset { root: root.to_path_buf() }
    }

    pub(crate) fn part_name(shard: Shard) -> String {
        format!("part-{:05}-of-{:05}", shard.index, shard.count)
    }

    pub(crate) fn manifest_path(&self) -> PathBuf {
        self.root.join("manifest.json")
    }

    pub(crate) fn part_path(&self, table: DatasetTable, shard: Shard) -> PathBuf {
        self.root.join(table.name()).join(format!("{}.parquet", Self::part_name(shard)))
    }

    pub(crate) fn record_path(&self, shard: Shard) -> PathBuf {
        self.root.join("_shards").join(format!("{}.json", Self::part_name(shard)))
    }

    pub(crate) fn work_dir(&self, shard: Shard) -> PathBuf {
        self.root.join("_work").join(Self::part_name(shard))
    }

    pub(crate) fn work_part(&self, table: DatasetTable, shard: Shard, part: usize) -> PathBuf {
        self.work_dir(shard).join(format!("{table}-{part:06}.parquet"))
    }

    pub(crate) fn read_manifest(&self) -> Result<Manifest> {
        let path = self.manifest_path();
        if !self.root.is_dir() {
            return Err(Error::input(format!(
                "{}: no such dataset folder (write one with `ridesweep run SCENARIOS --out {}`)",
                self.root.display(),
                self.root.display()
            )));
        }
        if !path.exists() {
            return Err(Error::input(format!(
                "{}: not a ridesweep dataset: it has no manifest.json (`ridesweep run … --out` writes one)",
                self.root.display()
            )));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, "read", e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("{}: not a ridesweep manifest: {e}", path.display())))
    }

    /// Write the manifest, or check that the one present describes the same sweep.
    pub(crate) fn claim(&self, manifest: &Manifest) -> Result<()> {
        std::fs::create_dir_all(&self.root).map_err(|e| Error::io(&self.root, "create directory", e))?;
        if self.manifest_path().exists() {
            let present = self.read_manifest()?;
            if present.sweep_sha256 != manifest.sweep_sha256 {
                return Err(Error::input(format!(
                    "{}: holds a dataset of another sweep (from {}, {} shard(s)); use another --out or remove it",
                    self.root.display(),
                    present.scenario_file,
                    present.shard_count
                )));
            }
            return Ok(());
        }
        self.write_manifest(manifest)
    }

    pub(crate) fn write_manifest(&self, manifest: &Manifest) -> Result<()> {
        let text = serde_json::to_string_pretty(manifest).expect("a manifest serialises");
        write_atomic(&self.manifest_path(), text.as_bytes())
    }

    pub(crate) fn write_record(&self, shard: Shard, record: &ShardRecord) -> Result<()> {
        let text = serde_json::to_string_pretty(record).expect("a record serialises");
        write_atomic(&self.record_path(shard), text.as_bytes())
    }

    pub(crate) fn read_record(&self, shard: Shard) -> Result<ShardRecord> {
        let path = self.record_path(shard);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, "read", e))?;
        serde_json::from_str(&text).map_err(|e| Error::input(format!("{}: not a shard record: {e}", path.display())))
    }

    /// Shards that are not complete, with the reason.
    pub(crate) fn incomplete_shards(&self, count: u32) -> Vec<(Shard, String)> {
        (0..count)
            .map(|index| Shard { index, count })
            .filter_map(|shard| {
                if !self.record_path(shard).exists() {
                    let reason = if self.work_dir(shard).exists() { "unfinished (parts in _work)" } else { "not run" };
                    return Some((shard, reason.to_string()));
                }
                DatasetTable::ALL
                    .iter()
                    .find(|&&t| !self.part_path(t, shard).exists())
                    .map(|t| (shard, format!("{t} part missing")))
            })
            .collect()
    }

    /// Remove what an earlier run of `shard` left: its parts, record, work folder and any
    /// temporary files of its name.
    pub(crate) fn clear_shard(&self, shard: Shard) -> Result<()> {
        for table in DatasetTable::ALL {
            remove_if_exists(&self.part_path(table, shard))?;
        }
        remove_if_exists(&self.record_path(shard))?;
        let work = self.work_dir(shard);
        if work.exists() {
            std::fs::remove_dir_all(&work).map_err(|e| Error::io(&work, "remove", e))?;
        }
        self.remove_temporaries(shard)
    }

    /// Remove temporary files of `shard` (left by a killed run) outside its work folder.
    pub(crate) fn remove_temporaries(&self, shard: Shard) -> Result<()> {
        let name = Self::part_name(shard);
        for dir in DatasetTable::ALL
            .iter()
            .map(|t| self.root.join(t.name()))
            .chain([self.root.join("_shards"), self.work_dir(shard)])
        {
            let Ok(entries) = std::fs::read_dir(&dir) else { continue };
            for entry in entries.flatten() {
                let file = entry.file_name().to_string_lossy().into_owned();
                let ours = dir == self.work_dir(shard) || file.contains(&name);
                if ours && file.starts_with('.') && file.ends_with(".tmp") {
                    remove_if_exists(&entry.path())?;
                }
            }
        }
        Ok(())
    }

    /// Remove `OUT/_work` once no shard has parts in progress (every shard's own folder is
    /// removed when it finishes; the last one leaves the empty parent).
    pub(crate) fn remove_empty_work_root(&self) -> Result<()> {
        let root = self.root.join("_work");
        match std::fs::remove_dir(&root) {
            Ok(()) => Ok(()),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::NotFound | std::io::ErrorKind::DirectoryNotEmpty) => {
                Ok(())
            }
            Err(e) => Err(Error::io(&root, "remove", e)),
        }
    }
}

fn remove_if_exists(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, "remove", e)),
    }
}

/// Write a small file atomically (temporary name, then rename).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "create directory", e))?;
    }
    let tmp = super::table::temporary_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, "write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, "rename into place", e)
    })
}
