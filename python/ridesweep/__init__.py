"""ridesweep in Python: how road roughness, speed and riding time shake a seated driver.

The sweeps, ``analyze`` and ISO 2631-1 ``evaluate`` of the ``ridesweep`` CLI, in-process, with
its parsing, validation and messages. Tables come back as Arrow tables through the Arrow
PyCapsule interface: ``pyarrow.table(t)``, ``polars.DataFrame(t)`` and DuckDB read them
without a copy. Units are in the names, as in the CLI's datasets (``speed_kmh``,
``ovtv_m_s2``).

    import ridesweep, pyarrow
    scenario = ridesweep.Scenario.from_toml("scenarios/quick.toml")
    dataset = ridesweep.run(scenario, method="spectral")
    rides = pyarrow.table(dataset.scenarios)
    print(ridesweep.analyze(dataset).text)
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping, Optional, Union

from . import _ridesweep as _native
from ._ridesweep import InputError, __version__

__all__ = [
    "Analysis",
    "Dataset",
    "InputError",
    "Model",
    "Scenario",
    "analyze",
    "evaluate",
    "params",
    "ride",
    "run",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]


class Scenario:
    """A scenario file (the CLI's TOML), parsed and checked as ``ridesweep run`` checks it."""

    def __init__(self, native: Any) -> None:
        self._native = native

    @classmethod
    def from_toml(cls, path_or_text: Union[PathLike, str], base: Optional[PathLike] = None) -> "Scenario":
        """A scenario file from a path, or from TOML text (one with a newline or a ``[``).

        Relative paths inside it (``params``, profiles, measured roads) start from the file's
        folder, or from ``base`` (default: the working directory) for text. Bad input raises
        :class:`InputError` naming the file and key.
        """
        text = os.fspath(path_or_text)
        if "\n" in text or text.lstrip().startswith("["):
            return cls(_native.parse_scenario(text, "scenario text", os.fspath(base or os.getcwd())))
        return cls(_native.load_scenario(text))

    @classmethod
    def from_dict(cls, scenario: Mapping[str, Any], base: Optional[PathLike] = None) -> "Scenario":
        """A scenario file from a dict of the keys a scenario file holds (``{"sweep": {...}}``)."""
        return cls(_native.scenario_from_json(json.dumps(scenario), "scenario dict", os.fspath(base or os.getcwd())))

    @property
    def origin(self) -> str:
        """What messages call it: its path, or "scenario text" / "scenario dict"."""
        return self._native.origin

    @property
    def toml(self) -> str:
        """The scenario file's TOML text."""
        return self._native.toml

    def __repr__(self) -> str:
        return f"Scenario({self.origin!r})"


def _params_arguments(params: Union[None, PathLike, Mapping[str, Any]]) -> dict:
    if params is None:
        return {}
    if isinstance(params, Mapping):
        return {"params_json": json.dumps(params)}
    return {"params_path": os.fspath(params)}


class Dataset:
    """A ridesweep dataset: the directory ``ridesweep run`` writes, its tables as Arrow tables."""

    def __init__(self, path: PathLike, _keep: Any = None, run: Optional[dict] = None) -> None:
        self.path = Path(path)
        self.run = run or {}
        self._keep = _keep
        self._tables: dict = {}

    def table(self, name: str) -> Any:
        """Table ``name`` (scenarios, organs, dose, sensitivity, spectra), every part in order."""
        if name not in self._tables:
            self._tables[name] = _native.read_table(os.fspath(self.path), name)
        return self._tables[name]

    @property
    def scenarios(self) -> Any:
        """One row per ride: its inputs and metrics (comfort, sickness, doses, road holding, seat)."""
        return self.table("scenarios")

    @property
    def organs(self) -> Any:
        """One row per ride and organ: the PSD peak in the organ's natural-frequency band."""
        return self.table("organs")

    @property
    def dose(self) -> Any:
        """One row per ride and checkpoint: MSDV and MSI against riding time."""
        return self.table("dose")

    @property
    def sensitivity(self) -> Any:
        """One row per spectral ride, metric and road band: the band's share of the metric."""
        return self.table("sensitivity")

    @property
    def spectra(self) -> Any:
        """Segment PSDs, where the scenario file keeps them (``[output] spectra = true``)."""
        return self.table("spectra")

    def __repr__(self) -> str:
        return f"Dataset({os.fspath(self.path)!r})"


def run(
    scenario: Union[Scenario, PathLike],
    method: str = "time",
    backend: str = "auto",
    params: Union[None, PathLike, Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    progress: bool = False,
) -> Dataset:
    """Run every scenario of ``scenario`` as ``ridesweep run`` does and return its dataset.

    ``method``: "time" (integration) or "spectral" (the linear model's exact expectation);
    ``backend``: "auto", "cpu" (f64 reference), "cpu-f32" or "gpu"; ``params``: a parameter
    file, or a dict of overrides as a parameter file holds them, in place of the scenario
    file's ``params``; ``threads``: worker threads (default all cores); ``out``: the dataset
    directory to write (default: a temporary one that lives as long as the Dataset). The GIL is
    released while it runs.
    """
    if not isinstance(scenario, Scenario):
        scenario = Scenario.from_toml(scenario)
    keep = None
    if out is None:
        keep = tempfile.TemporaryDirectory(prefix="ridesweep-")
        out = Path(keep.name) / "dataset"
    outcome = _native.run(
        scenario._native, os.fspath(out), method, backend, threads=threads, progress=progress, **_params_arguments(params)
    )
    return Dataset(out, _keep=keep, run=json.loads(outcome))


class Analysis:
    """What ``ridesweep analyze`` says of a dataset: its summary text and its tables."""

    def __init__(self, text: str, folder: PathLike, dataset: Optional[Dataset] = None) -> None:
        self.text = text
        self.folder = Path(folder)
        self._dataset = dataset
        self._tables: dict = {}

    @property
    def names(self) -> list:
        """The analysis tables by name (partial_correlations, critical_speeds, msi_time, …)."""
        return sorted(p.stem for p in self.folder.glob("*.parquet"))

    def table(self, name: str) -> Any:
        """Analysis table ``name`` as an Arrow table."""
        if name not in self._tables:
            path = self.folder / f"{name}.parquet"
            if not path.exists():
                raise InputError(f"{self.folder}: no analysis table `{name}` (tables: {', '.join(self.names)})")
            self._tables[name] = _native.read_parquet(os.fspath(path))
        return self._tables[name]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self.table(name)
        except InputError as e:
            raise AttributeError(str(e)) from None

    def __repr__(self) -> str:
        return f"Analysis({os.fspath(self.folder)!r})"


def analyze(dataset: Union[Dataset, PathLike]) -> Analysis:
    """``ridesweep analyze``: writes DIR/analysis as the CLI does and returns its text and tables."""
    ds = dataset if isinstance(dataset, Dataset) else None
    path = dataset.path if isinstance(dataset, Dataset) else Path(dataset)
    text, folder = _native.analyze(os.fspath(path))
    return Analysis(text, folder, ds)


def params(params: Union[None, PathLike, Mapping[str, Any]] = None) -> dict:
    """The merged parameters (``ridesweep params --dump``): the defaults with ``params`` over them."""
    return json.loads(_native.params(**_params_arguments(params)))


def _columns(signals: Any) -> list:
    if hasattr(signals, "__arrow_c_stream__") or hasattr(signals, "__arrow_c_array__"):
        import pyarrow

        table = pyarrow.table(signals)
        return [(name, table.column(name).to_numpy().astype("float64").tolist()) for name in table.column_names]
    if isinstance(signals, Mapping):
        import numpy

        return [(str(name), numpy.asarray(values, dtype="float64").tolist()) for name, values in signals.items()]
    raise InputError(f"signals: expected a dict of arrays or an Arrow table, not {type(signals).__name__}")


def evaluate(
    signals: Any,
    fs_hz: Optional[float] = None,
    axes: Optional[Mapping[str, str]] = None,
    weighting: Optional[str] = None,
) -> dict:
    """ISO 2631-1 metrics of measured accelerations: what ``ridesweep evaluate --json`` prints.

    ``signals``: a dict of arrays (m/s², rad/s² for rotational axes) or an Arrow table; a
    ``t_s`` column gives the sampling rate where ``fs_hz`` is not given. ``axes`` maps an ISO
    axis to a column (``{"seat_z": "az"}``), each weighted as ISO 2631-1 prescribes;
    ``weighting`` ("Wk", "Wd", …) weights every other column.
    """
    pairs = list((axes or {}).items())
    return json.loads(_native.evaluate(_columns(signals), fs_hz=fs_hz, weighting=weighting, axes=pairs))


class Model:
    """The driver-vehicle model of a parameter set: the defaults, a parameter file, or a dict of
    overrides (``{"seat": {"kind": "suspension"}}``); what ``ridesweep modal --json`` gives."""

    def __init__(self, params: Union[None, PathLike, Mapping[str, Any]] = None) -> None:
        arguments = _params_arguments(params)
        self._json = json.loads(_native.model_json(**arguments))
        self._spectral = _native.SpectralModel(**arguments)

    def spectral(
        self,
        roughness_class: str,
        speed_kmh: float,
        duration_s: float,
        params: Optional[Mapping[str, float]] = None,
    ) -> dict:
        """One ride through the exact spectral path: the spectral ``scenarios`` row (by its
        column names: ``ovtv_m_s2``, ``msi_iso_pct``, ``tyre_load_rms_ratio_front``, …) of class
        ``roughness_class`` at ``speed_kmh`` for ``duration_s``, with ``params`` (dotted
        parameter paths as factors name them, ``{"vehicle.suspension_damping_front": 1400}``)
        set on this model's parameters. Refuses what ``run`` refuses (InputError). The GIL is
        released while it runs."""
        pairs = [(str(k), float(v)) for k, v in (params or {}).items()]
        return json.loads(self._spectral.evaluate(roughness_class, float(speed_kmh), float(duration_s), pairs))

    def modes(self) -> list:
        """The damped modes: each pole pair's natural_hz (|λ|/2π), damped_hz, damping_ratio and
        dominant_dof (overdamped pairs with their real poles)."""
        return self._json["modes"]

    def normal_modes(self) -> list:
        """The undamped normal modes (K φ = ω² M φ): natural_hz and dominant_dof."""
        return self._json["normal_modes"]

    def seat_resonance(self) -> Optional[dict]:
        """A suspension seat's resonance on a platform with the driver on it (frequency_hz,
        transmissibility); None for a rigid seat."""
        return self._json["seat_resonance"]

    def static_equilibrium(self) -> dict:
        """Total weight (N), tyre loads (N), tyre, suspension and seat compressions (m)."""
        return self._json["static_equilibrium"]

    def linear_model(self) -> dict:
        """M z̈ + C ż + K z = Kq q + Cq q̇ in SI units: ``mass`` (the diagonal), ``stiffness``,
        ``damping``, ``input_stiffness``, ``input_damping`` as NumPy arrays, with
        ``dof_names`` and ``input_names`` (wheels fr, fl, rr, rl)."""
        import numpy

        lm = self._json["linear_model"]
        return {k: (v if k.endswith("_names") else numpy.asarray(v, dtype="float64")) for k, v in lm.items()}


def ride(
    scenario: Union[Scenario, PathLike],
    scenario_id: int,
    seconds: Optional[float] = None,
    params: Union[None, PathLike, Mapping[str, Any]] = None,
) -> Any:
    """``ridesweep ride``: the time history of one scenario as an Arrow table (t_s, wheel inputs,
    every DOF's acceleration, the weighted ISO axes, tyre forces, suspension and seat travel),
    step for step the CPU reference path's ride; ``seconds`` of it from its start (default all)."""
    if not isinstance(scenario, Scenario):
        scenario = Scenario.from_toml(scenario)
    return _native.ride(scenario._native, scenario_id, seconds=seconds, **_params_arguments(params))
