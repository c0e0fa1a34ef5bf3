#!/usr/bin/env python3
"""The yardstick of `ridesweep run`'s speed: the same rides as a vectorised NumPy ensemble.

16 rides of 60 s (after a 1 s settle) on one class C road at 16 speeds from 60 to 116 km/h,
dt = 1 ms: the sweep of `ridesweep bench`'s whole-run row. The ensemble integrates the 18-DOF
linear model that `ridesweep modal --json` exports (M, C, K, Kq, Cq) by central differences,
all rides side by side in one array (one matrix product per step), on the wheel inputs that
`ridesweep road` writes for that road, then weights the seat's vertical acceleration by ISO
2631-1 Wk and takes its RMS. It does less than a ride of `ridesweep run` (no tyre lift-off or
bump stops, one axis of twelve, no doses, spectra or organ bands), and its road is made before
the clock starts: a ratio against it is a lower bound.

Both are timed alternately, each N times; the medians and minima are printed, and with --json
a record of them.

    python3 scripts/numpy_ensemble.py [--ridesweep target/release/ridesweep] [--repeat 5]

Needs numpy, scipy and pyarrow.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

RIDES = 16
SETTLE_S = 1.0
RIDE_S = 60.0
DT_S = 0.001


def speeds_kmh():
    return [60.0 + 60.0 * i / RIDES for i in range(RIDES)]


def scenario_text():
    speeds = ", ".join(f"{v:.6f}" for v in speeds_kmh())
    return (
        f'[sweep]\nclasses = ["C"]\nspeeds_kmh = [{speeds}]\ndurations_s = [{RIDE_S:g}]\nseeds = [1]\n'
        f"[solver]\ndt_s = {DT_S}\nsettle_s = {SETTLE_S}\n[output]\ncheckpoint_s = {RIDE_S:g}\npsd_resolution_hz = 1.0\n"
    )


def wk_sos(fs_hz):
    """ISO 2631-1 Wk (band limit × a-v transition × upward step) as second-order sections
    at `fs_hz`, by the bilinear transform with prewarping at each section's frequency."""
    from math import pi, sqrt, tan

    def section(b, a, f0):
        # b, a: analog s-polynomials (highest power first, degree 2) in s/ω0.
        k = 1.0 / tan(pi * f0 / fs_hz)
        bz = [b[0] * k * k + b[1] * k + b[2], 2 * (b[2] - b[0] * k * k), b[0] * k * k - b[1] * k + b[2]]
        az = [a[0] * k * k + a[1] * k + a[2], 2 * (a[2] - a[0] * k * k), a[0] * k * k - a[1] * k + a[2]]
        return [x / az[0] for x in bz] + [x / az[0] for x in az]

    q = 1 / sqrt(2)
    f1, f2, f3, f4, q4, f5, q5, f6, q6 = 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91
    sections = [
        section([1, 0, 0], [1, 1 / q, 1], f1),  # high-pass at f1
        section([0, 0, 1], [1, 1 / q, 1], f2),  # low-pass at f2
        # a-v transition: (s/ω3 + 1) / ((s/ω4)² + s/(q4 ω4) + 1), in s/ω4
        section([0, f4 / f3, 1], [1, 1 / q4, 1], f4),
        # upward step: (s² + ω5 s/q5 + ω5²)/(s² + ω6 s/q6 + ω6²), in s/ω6
        section([1, (f5 / f6) / q5, (f5 / f6) ** 2], [1, 1 / q6, 1], f6),
    ]
    return np.array(sections)


def ensemble(model, road, wheelbase_m):
    """The ensemble's seat-vertical OVTV-like RMS per ride (m/s²) and its wall time (s)."""
    from scipy.signal import sosfilt

    start = time.perf_counter()
    n_steps = int(round((SETTLE_S + RIDE_S) / DT_S))
    t = np.arange(n_steps + 1) * DT_S
    v = np.array(speeds_kmh())[:, None] / 3.6
    x_front = v * t  # (rides, steps)
    x_road = road["x_m"]
    # Wheel inputs (fr, fl, rr, rl): the rear wheels one wheelbase behind the front.
    q = np.stack(
        [np.interp(x_front - (wheelbase_m if w >= 2 else 0.0), x_road, road[f"wheel_{name}_m"]) for w, name in enumerate(["fr", "fl", "rr", "rl"])],
        axis=-1,
    )
    q_dot = np.gradient(q, DT_S, axis=1)
    # Central differences with the damping on the left: a_n = (M + CΔt/2)⁻¹(F_n − K z_n − C v_n),
    # v_{n+1} = v_n + a_n Δt, z_{n+1} = z_n + v_{n+1} Δt, v_n = (z_n − z_{n−1})/Δt.
    gain = np.linalg.inv(np.diag(model["mass"]) + model["damping"] * DT_S / 2).T
    forces = (q @ model["input_stiffness"].T + q_dot @ model["input_damping"].T) @ gain  # (rides, steps, dof)
    n = len(model["mass"])
    # [z, v] @ W = (−K z − C v)(M + CΔt/2)⁻ᵀ: one product per step for every ride.
    w_matrix = np.vstack([-model["stiffness"].T, -model["damping"].T]) @ gain
    state = np.zeros((RIDES, 2 * n))
    z, vel = state[:, :n], state[:, n:]
    seat = model["dof_names"].index("pelvis")
    seat_acc = np.empty((RIDES, n_steps))
    acc = np.empty((RIDES, n))
    for k in range(n_steps):
        np.matmul(state, w_matrix, out=acc)
        acc += forces[:, k]
        seat_acc[:, k] = acc[:, seat]
        acc *= DT_S
        vel += acc
        z += DT_S * vel
    weighted = sosfilt(wk_sos(1.0 / DT_S), seat_acc, axis=1)
    settle = int(round(SETTLE_S / DT_S))
    rms = np.sqrt(np.mean(weighted[:, settle:] ** 2, axis=1))
    return rms, time.perf_counter() - start


def ridesweep_run(exe, scenario, out):
    start = time.perf_counter()
    subprocess.run([exe, "run", str(scenario), "--out", str(out), "--quiet"], check=True, capture_output=True)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ridesweep", default="target/release/ridesweep", help="the binary to time")
    parser.add_argument("--repeat", type=int, default=5, help="alternated runs of each")
    parser.add_argument("--json", action="store_true", help="print a JSON record")
    args = parser.parse_args()
    exe = args.ridesweep
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        modal = json.loads(subprocess.run([exe, "modal", "--json"], check=True, capture_output=True, text=True).stdout)
        lm = modal["linear_model"]
        model = {k: np.array(lm[k]) for k in ["mass", "stiffness", "damping", "input_stiffness", "input_damping"]}
        model["dof_names"] = lm["dof_names"]
        params = subprocess.run([exe, "params", "--dump"], check=True, capture_output=True, text=True).stdout
        vehicle = tomllib.loads(params)["vehicle"]
        wheelbase_m = vehicle["a"] + vehicle["b"]
        length_m = max(speeds_kmh()) / 3.6 * (SETTLE_S + RIDE_S) + wheelbase_m + 2.0
        road_file = tmp / "road.parquet"
        subprocess.run(
            [exe, "road", "--class", "C", "--length-m", f"{length_m:.1f}", "--seed", "1", "--out", str(road_file)],
            check=True,
            capture_output=True,
        )
        table = pq.read_table(road_file)
        road = {c: table.column(c).to_numpy() for c in table.column_names}
        scenario = tmp / "ensemble.toml"
        scenario.write_text(scenario_text())
        numpy_s, ridesweep_s = [], []
        for i in range(args.repeat):
            rms, elapsed = ensemble(model, road, wheelbase_m)
            numpy_s.append(elapsed)
            ridesweep_s.append(ridesweep_run(exe, scenario, tmp / f"out{i}"))
        rides = pq.read_table(tmp / "out0" / "scenarios").sort_by("speed_kmh")
        aw = rides.column("aw_seat_z_m_s2").to_numpy()
    sim_s = RIDES * (SETTLE_S + RIDE_S)
    record = {
        "rides": RIDES,
        "simulated_s": sim_s,
        "numpy_median_s": statistics.median(numpy_s),
        "numpy_min_s": min(numpy_s),
        "ridesweep_median_s": statistics.median(ridesweep_s),
        "ridesweep_min_s": min(ridesweep_s),
        "ratio_of_medians": statistics.median(numpy_s) / statistics.median(ridesweep_s),
        "ridesweep_sim_s_per_s_median": sim_s / statistics.median(ridesweep_s),
        "numpy_seat_wk_rms_m_s2": [round(x, 4) for x in rms],
        "ridesweep_aw_seat_z_m_s2": [round(x, 4) for x in aw],
        "largest_relative_difference": float(np.max(np.abs(rms / aw - 1.0))),
    }
    if args.json:
        print(json.dumps(record, indent=1))
    else:
        print(
            f"NumPy ensemble {record['numpy_median_s']:.3f} s (min {record['numpy_min_s']:.3f}), "
            f"ridesweep run {record['ridesweep_median_s']:.3f} s (min {record['ridesweep_min_s']:.3f}): "
            f"{record['ratio_of_medians']:.1f}x, {record['ridesweep_sim_s_per_s_median']:.0f} simulated s per s\n"
            f"seat Wk RMS, ensemble against ridesweep's aw_seat_z: within {100 * record['largest_relative_difference']:.1f} %"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
