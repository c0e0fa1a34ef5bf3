//! The dataset is the same row for row and value for value whether it was produced in one
//! go, with one thread, in three shards, or after SIGKILL and `--resume`; Ctrl-C stops at a
//! part boundary with exit code 130, keeps the finished parts and leaves no temporary file.
//! The road filters shipped in the binary are those the design makes now.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use ridesweep::output::columns as column;
use ridesweep::output::schema::DatasetTable;
use ridesweep::output::table::read_parquet;

const SWEEP: &str = r#"[sweep]
classes = ["A", "C"]
speeds_kmh = [40, 80, 120]
durations_s = [200]
seeds = [1, 2]
[solver]
settle_s = 5
[output]
checkpoint_s = 50
[factors]
"seat.g" = [-0.2]
"#;

fn run(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = common::command()
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(["--backend", "cpu", "--quiet"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Start a one-thread run in parts of one scenario and wait until its first part is written.
fn start_and_wait_for_first_part(scenario: &Path, out: &Path, stderr: Stdio) -> Child {
    let mut child = common::command()
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(["--backend", "cpu", "--quiet", "--threads", "1", "--part-size", "1"])
        .stderr(stderr)
        .spawn()
        .unwrap();
    // The part's tables are written side by side: it is done when all of them are there.
    for table in DatasetTable::ALL {
        let first = out.join(format!("_work/part-00000-of-00001/{table}-000000.parquet"));
        assert!(wait_for(&mut child, &first, Duration::from_secs(60)), "the first part's {table} never appeared");
    }
    child
}

/// Every row of every table, as exact bit patterns, ordered by scenario then written order.
fn canonical(dir: &Path) -> Vec<Vec<String>> {
    let mut tables = Vec::new();
    for table in DatasetTable::ALL {
        let mut parts: Vec<PathBuf> = std::fs::read_dir(dir.join(table.name()))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
            .collect();
        parts.sort();
        let mut rows: Vec<(i64, usize, String)> = Vec::new();
        for part in parts {
            let (_, batches) = read_parquet(&part).unwrap();
            for b in batches {
                let ids = b
                    .column_by_name(column::SCENARIO_ID)
                    .unwrap()
                    .as_any()
                    .downcast_ref::<arrow_array::Int64Array>()
                    .unwrap()
                    .clone();
                for i in 0..b.num_rows() {
                    let row: Vec<String> = b.columns().iter().map(|c| arrow_cell(c.as_ref(), i)).collect();
                    rows.push((ids.value(i), rows.len(), row.join("|")));
                }
            }
        }
        rows.sort();
        tables.push(rows.into_iter().map(|(_, _, r)| r).collect());
    }
    tables
}

fn arrow_cell(c: &dyn arrow_array::Array, i: usize) -> String {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int32Type, Int64Type};
    use arrow_array::Array;
    match c.data_type() {
        arrow_schema::DataType::Float64 => {
            let a = c.as_primitive::<Float64Type>();
            if a.is_null(i) {
                "null".into()
            } else {
                format!("{:016x}", a.value(i).to_bits())
            }
        }
        arrow_schema::DataType::Int64 => c.as_primitive::<Int64Type>().value(i).to_string(),
        arrow_schema::DataType::Utf8 => c.as_string::<i32>().value(i).to_string(),
        arrow_schema::DataType::Boolean => c.as_boolean().value(i).to_string(),
        arrow_schema::DataType::Dictionary(_, _) => {
            let d = c.as_dictionary::<Int32Type>();
            let values = d.values().as_string::<i32>();
            values.value(d.keys().value(i) as usize).to_string()
        }
        other => panic!("unexpected column type {other}"),
    }
}

fn wait_for(child: &mut Child, path: &Path, limit: Duration) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if path.exists() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

/// Every file under `dir`, at any depth.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

fn temporaries(dir: &Path) -> Vec<PathBuf> {
    files_under(dir).into_iter().filter(|p| p.to_string_lossy().ends_with(".tmp")).collect()
}

#[test]
fn one_go_one_thread_three_shards_and_a_resumed_kill_give_the_same_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("sweep.toml");
    std::fs::write(&scenario, SWEEP).unwrap();
    let whole = dir.path().join("whole");
    run(&scenario, &whole, &[]);
    let reference = canonical(&whole);
    assert_eq!(reference[0].len(), 12);

    let one_thread = dir.path().join("one_thread");
    run(&scenario, &one_thread, &["--threads", "1", "--part-size", "5"]);
    assert_eq!(canonical(&one_thread), reference, "one thread, parts of 5");

    let sharded = dir.path().join("sharded");
    for i in 0..3 {
        run(&scenario, &sharded, &["--shard", &format!("{i}/3")]);
    }
    assert_eq!(canonical(&sharded), reference, "three shards");

    // SIGKILL after the first part, then --resume.
    let killed = dir.path().join("killed");
    let mut child = start_and_wait_for_first_part(&scenario, &killed, Stdio::null());
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("scenarios/part-00000-of-00001.parquet").exists(),
        "a killed run leaves no complete-looking part"
    );
    // Without --quiet, so that the summary line says what was resumed.
    let o = common::command()
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&killed)
        .args(["--backend", "cpu", "--resume", "--threads", "1", "--part-size", "1"])
        .output()
        .unwrap();
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("resumed"), "{o:?}");
    assert_eq!(canonical(&killed), reference, "after SIGKILL and --resume");
    assert!(temporaries(&killed).is_empty(), "{:?}", temporaries(&killed));
}

#[test]
fn ctrl_c_stops_at_a_part_boundary_and_resume_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("sweep.toml");
    std::fs::write(&scenario, SWEEP).unwrap();
    let out = dir.path().join("interrupted");
    let child = start_and_wait_for_first_part(&scenario, &out, Stdio::piped());
    std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(!out.join("scenarios/part-00000-of-00001.parquet").exists());
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    let done = std::fs::read_dir(out.join("_work/part-00000-of-00001")).unwrap().count();
    assert!(done >= 3, "finished parts are kept");
    run(&scenario, &out, &["--resume"]);
    let whole = dir.path().join("whole");
    run(&scenario, &whole, &[]);
    assert_eq!(canonical(&out), canonical(&whole));
}

/// The paper's road family (footprint contact, `band_cpm = [0.011, 10]`: paper.toml and every
/// fixed-band study of it) is shipped, and each shipped
/// design is what the design code makes of its inputs now: the same noise grid and the same
/// responses, to round-off (the FFTs' arithmetic differs between CPUs). With
/// `RIDESWEEP_BLESS=1` the files under `data/road/` are written instead.
#[test]
fn the_shipped_road_filters_are_what_the_design_makes() {
    use std::borrow::Cow;

    use ridesweep::road::shipped::{decode, encode, SHIPPED};
    use ridesweep::scenario::Scenarios;
    use ridesweep::solve::plan::Plan;
    let families = [("design-footprint.bin", "footprint")];
    let bless = std::env::var_os("RIDESWEEP_BLESS").is_some();
    for (file, contact) in families {
        let text = format!(
            r#"[sweep]
classes = ["C"]
speeds_kmh = [80]
durations_s = [60]
seeds = [1]
[solver]
contact = "{contact}"
[road]
band_cpm = [0.011, 10]
"#
        );
        let plan = Plan::new(Scenarios::parse(&text, contact, Path::new(".")).unwrap(), None, None).unwrap();
        let (key, design) = plan.roads.design_afresh(0);
        plan.roads.design(&[0]);
        let taken = plan.roads.designed(0);
        if bless {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/road").join(file);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, encode(&key, design.decimation(), design.responses())).unwrap();
            continue;
        }
        let (_, shipped) =
            SHIPPED.iter().find(|(name, _)| *name == file).unwrap_or_else(|| panic!("{file} is not shipped"));
        let shipped = decode(&shipped.bytes).unwrap_or_else(|| panic!("{file}: not a road design file"));
        let rewrite = "rewrite it: RIDESWEEP_BLESS=1 cargo test --release --test determinism shipped";
        assert_eq!(shipped.key, key, "{file} was made from other inputs than the paper's {contact} road's; {rewrite}");
        assert_eq!(shipped.decimation, design.decimation(), "{file}: noise grid; {rewrite}");
        let read_in_place = taken.responses().iter().flatten().flatten().all(|h| matches!(h, Cow::Borrowed(_)));
        assert!(read_in_place, "{file}: a run on the paper's {contact} road designs its filter instead of reading it");
        let fresh = design.responses();
        assert_eq!(shipped.response.len(), fresh.len(), "{file}: outputs; {rewrite}");
        for (o, (a, b)) in shipped.response.iter().zip(fresh).enumerate() {
            for (m, (a, b)) in a.iter().zip(b).enumerate() {
                let (Some(a), Some(b)) = (a, b) else {
                    assert!(a.is_none() && b.is_none(), "{file}: output {o} on noise line {m}; {rewrite}");
                    continue;
                };
                let peak = b.iter().fold(0.0f64, |p, x| p.max(x.abs()));
                let worst = a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0f64, f64::max);
                assert!(
                    a.len() == b.len() && worst <= 1e-12 * peak,
                    "{file}: output {o} on noise line {m} differs by {worst:e} of a peak {peak:e}; {rewrite}"
                );
            }
        }
    }
}

/// Every file under `dir` with its bytes and modification time (a file rewritten with the same
/// bytes is still written).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (Vec<u8>, std::time::SystemTime)> {
    files_under(dir)
        .into_iter()
        .map(|p| {
            let modified = std::fs::metadata(&p).unwrap().modified().unwrap();
            (p.strip_prefix(dir).unwrap().to_path_buf(), (std::fs::read(&p).unwrap(), modified))
        })
        .collect()
}

/// A sharded dataset is complete when its last shard is: that run gathers the shard records
/// into the manifest, and `analyze` and `report` then read it without writing a byte into it
/// (a dataset on a read-only volume analyses into another directory).
#[test]
fn analyze_and_report_read_a_dataset_and_write_only_where_told() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("sweep.toml");
    std::fs::write(
        &scenario,
        SWEEP.replace("durations_s = [200]", "durations_s = [30]").replace("checkpoint_s = 50", "checkpoint_s = 10"),
    )
    .unwrap();
    let data = dir.path().join("data");
    for i in 0..2 {
        run(&scenario, &data, &["--shard", &format!("{i}/2")]);
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("manifest.json")).unwrap()).unwrap();
    let shards = manifest["shards"].as_object().expect("shard records");
    assert_eq!(shards.keys().collect::<Vec<_>>(), ["0/2", "1/2"], "{manifest}");
    let before = snapshot(&data);
    // Apart in time from the run's writes, so that a rewrite shows in the modification time.
    std::thread::sleep(Duration::from_millis(20));
    let elsewhere = dir.path().join("elsewhere");
    for (command, out, written) in
        [("analyze", "analysis", "partial_correlations.parquet"), ("report", "report", "index.html")]
    {
        let o = common::command().arg(command).arg(&data).arg("--out").arg(elsewhere.join(out)).output().unwrap();
        assert!(o.status.success(), "{command}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(elsewhere.join(out).join(written).exists(), "{command} wrote no {written}");
    }
    let after = snapshot(&data);
    assert_eq!(after.keys().collect::<Vec<_>>(), before.keys().collect::<Vec<_>>(), "files added or removed");
    assert!(after == before, "a file of the dataset changed");
}
