"""The Python module against the CLI it wraps: the same datasets, analysis, evaluation and
messages, byte for byte where the CLI writes them.

Run from the repository root after `pip install ./python[test]`; the CLI is
target/release/ridesweep (or $RIDESWEEP_BIN), built by `cargo build --release`.
"""

import json
import os
import subprocess
import threading
import tomllib
from pathlib import Path

import pyarrow
import pyarrow.parquet
import pytest

import ridesweep

ROOT = Path(__file__).resolve().parents[2]
CLI = os.environ.get("RIDESWEEP_BIN", str(ROOT / "target" / "release" / "ridesweep"))
QUICK = ROOT / "scenarios" / "quick.toml"
TABLES = ["scenarios", "organs", "dose", "sensitivity", "spectra"]


def cli(*args: str) -> str:
    done = subprocess.run([CLI, *args], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


def cli_dataset(tmp_path: Path, *args: str) -> Path:
    out = tmp_path / "cli"
    cli("run", str(QUICK), "--out", str(out), "--quiet", *args)
    return out


def cli_table(out: Path, name: str) -> pyarrow.Table:
    import pyarrow.parquet as pq

    return pq.read_table(out / name / "part-00000-of-00001.parquet")


def decoded(table: pyarrow.Table) -> pyarrow.Table:
    """The table's values: dictionary columns decoded (an all-null column's dictionary is
    empty as pyarrow reads it and [""] as the Rust reader does), without the file's metadata."""
    columns = [
        c.cast(c.type.value_type) if pyarrow.types.is_dictionary(c.type) else c for c in table.columns
    ]
    return pyarrow.table(columns, names=table.column_names)


def same_values(got, want: pyarrow.Table) -> bool:
    got = pyarrow.table(got)
    return got.column_names == want.column_names and decoded(got).equals(decoded(want))


@pytest.mark.parametrize("method", ["time", "spectral"])
def test_every_table_of_a_run_is_the_clis(tmp_path, method):
    expected = cli_dataset(tmp_path, "--backend", "cpu", "--method", method)
    dataset = ridesweep.run(QUICK, method=method, backend="cpu")
    assert dataset.run["scenarios"] == 36 and dataset.run["backend"] == "cpu"
    for name in TABLES:
        got, want = pyarrow.table(dataset.table(name)), cli_table(expected, name)
        assert got.num_rows == want.num_rows, name
        assert same_values(got, want), f"{name}: the Python run differs from the CLI's"
    assert pyarrow.table(dataset.scenarios).num_rows == 36


def test_a_run_into_out_writes_the_clis_dataset_and_analysis(tmp_path):
    out = tmp_path / "py"
    ridesweep.run(ridesweep.Scenario.from_toml(str(QUICK)), method="spectral", backend="cpu", out=out)
    expected = cli_dataset(tmp_path, "--backend", "cpu", "--method", "spectral")
    analysis = ridesweep.analyze(out)
    assert analysis.text == cli("analyze", str(expected))
    assert "partial_correlations" in analysis.names
    for name in analysis.names:
        want = pyarrow.parquet.read_table(expected / "analysis" / f"{name}.parquet")
        assert same_values(analysis.table(name), want), name
    assert pyarrow.table(analysis.critical_speeds).num_rows > 0


def test_a_dict_is_the_file_it_spells():
    text = QUICK.read_text()
    as_dict = tomllib.loads(text)
    a = ridesweep.run(ridesweep.Scenario.from_dict(as_dict, base=QUICK.parent), method="spectral", backend="cpu")
    b = ridesweep.run(ridesweep.Scenario.from_toml(text, base=QUICK.parent), method="spectral", backend="cpu")
    assert pyarrow.table(a.scenarios).equals(pyarrow.table(b.scenarios))


def test_tables_reach_polars_and_duckdb_through_the_capsule():
    dataset = ridesweep.run(QUICK, method="spectral", backend="cpu")
    polars = pytest.importorskip("polars")
    frame = polars.DataFrame(dataset.scenarios)
    assert frame.height == 36 and "ovtv_m_s2" in frame.columns
    duckdb = pytest.importorskip("duckdb")
    rides = dataset.scenarios  # noqa: F841 (DuckDB reads the local by name, through its capsule)
    assert duckdb.sql("select count(*) from rides where ovtv_m_s2 > 0").fetchall() == [(36,)]


def test_params_are_the_clis_dump(tmp_path):
    assert ridesweep.params() == tomllib.loads(cli("params", "--dump"))
    merged = ridesweep.params({"seat": {"kind": "suspension"}})
    assert merged["seat"]["kind"] == "suspension"
    assert merged["vehicle"] == ridesweep.params()["vehicle"]


def test_evaluate_is_the_clis_json():
    example = ROOT / "data" / "examples" / "seat_vibration.csv"
    axes = {"seat_z": "seat_z_m_s2", "back_z": "back_z_m_s2", "feet_z": "floor_z_m_s2", "seat_x": "seat_x_m_s2"}
    args = [f"--axis={a}={c}" for a, c in axes.items()]
    want = json.loads(cli("evaluate", str(example), *args, "--json"))
    import csv

    with open(example) as f:
        rows = list(csv.DictReader(f))
    signals = {name: [float(r[name]) for r in rows] for name in rows[0]}
    got = ridesweep.evaluate(signals, axes=axes)
    assert got == want


@pytest.mark.parametrize(
    "text, needles",
    [
        ("[sweep]\nclasses = [\"A\"]\nspeeds_kmh = [40]\ndurations_s = [60]\nseeds = [1]\nspeed = 3\n", ["speed"]),
        ("[sweep]\nclasses = [\"Q\"]\nspeeds_kmh = [40]\ndurations_s = [60]\nseeds = [1]\n", ["classes[0]", "Q"]),
    ],
)
def test_bad_input_raises_input_error_naming_the_key(text, needles):
    with pytest.raises(ridesweep.InputError) as e:
        ridesweep.run(ridesweep.Scenario.from_toml(text), method="spectral")
    assert isinstance(e.value, ValueError)
    assert "scenario text" in str(e.value) and all(n in str(e.value) for n in needles), str(e.value)


def test_a_missing_file_and_a_bad_parameter_are_named(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ridesweep.InputError, match="nope.toml"):
        ridesweep.Scenario.from_toml(str(missing))
    with pytest.raises(ridesweep.InputError, match="vehicle.sprung_mass"):
        ridesweep.params({"vehicle": {"sprung_mass": -1.0}})
    with pytest.raises(ridesweep.InputError, match="method"):
        ridesweep.run(QUICK, method="fast")


def test_two_threads_run_at_once_and_give_each_its_own_dataset():
    results = {}

    def work(key, backend):
        results[key] = pyarrow.table(ridesweep.run(QUICK, method="spectral", backend=backend, threads=1).scenarios)

    threads = [threading.Thread(target=work, args=(k, "cpu")) for k in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    alone = pyarrow.table(ridesweep.run(QUICK, method="spectral", backend="cpu").scenarios)
    assert results["a"].equals(alone) and results["b"].equals(alone)


def test_the_model_is_the_clis_modal_json():
    want = json.loads(cli("modal", "--json"))
    model = ridesweep.Model()
    assert model.modes() == want["modes"] and model.normal_modes() == want["normal_modes"]
    assert model.static_equilibrium() == want["static_equilibrium"] and model.seat_resonance() is None
    lm = model.linear_model()
    assert lm["stiffness"].shape == (18, 18) and lm["stiffness"].tolist() == want["linear_model"]["stiffness"]
    seated = ridesweep.Model({"seat": {"kind": "suspension"}})
    assert len(seated.modes()) == 19 and 1.2 < seated.seat_resonance()["frequency_hz"] < 2.0


def test_a_ride_is_the_clis(tmp_path):
    out = tmp_path / "ride.parquet"
    cli("ride", str(QUICK), "--id", "5", "--seconds", "5", "--out", str(out))
    got = ridesweep.ride(QUICK, 5, seconds=5)
    assert same_values(got, pyarrow.parquet.read_table(out))
    with pytest.raises(ridesweep.InputError, match="scenario_id 99: .* has scenarios 0 to 35"):
        ridesweep.ride(QUICK, 99)


def test_a_spectral_design_point_is_the_datasets_row(tmp_path):
    text = (
        '[sweep]\nclasses = ["C"]\nspeeds_kmh = [70]\ndurations_s = [600]\nseeds = [1]\n'
        '[factors]\n"vehicle.suspension_damping_front" = [1000, 1800]\n'
    )
    path = tmp_path / "design.toml"
    path.write_text(text)
    out = tmp_path / "cli"
    cli("run", str(path), "--method", "spectral", "--out", str(out), "--quiet")
    rows = pyarrow.parquet.read_table(out / "scenarios" / "part-00000-of-00001.parquet").to_pylist()
    row = next(r for r in rows if r["factor_vehicle_suspension_damping_front"] == 1800)
    got = ridesweep.Model().spectral("C", 70, 600, {"vehicle.suspension_damping_front": 1800})
    identity = {"scenario_id", "scenario_key", "design_point"}
    assert set(got) - identity == set(row) - identity - {"factor_vehicle_suspension_damping_front"}
    for name, value in got.items():
        if name not in identity:
            assert value == row[name], f"{name}: Model.spectral {value}, the dataset {row[name]}"
    assert got["ovtv_m_s2"] != ridesweep.Model().spectral("C", 70, 600)["ovtv_m_s2"]
    with pytest.raises(ridesweep.InputError, match="vehicle.suspension_damping_front"):
        ridesweep.Model().spectral("C", 70, 600, {"vehicle.suspension_damping_front": -5})
