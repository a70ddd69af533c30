"""Benchmark: vectorised evaluation of a 4-vortex moving Lamb-Oseen field (Eq. 10-11).

Prints one JSON object. Times 10^6 points in one call (with an array of per-point times,
and with one scalar time) and, in the same run and interleaved with it, a Python loop over
10^4 points of the same field, one ``velocity`` call per point; the per-point ratio is
the figure to compare (the machine is shared and noisy, absolute times are not).

Issue 11 adds, measured in the same interleaved loop: the gridded ocean-model field
(``models/currents/gridded_example.nc``, linear in x, y, t) evaluated at 10^6 points
(points/s, and its ratio to the vortex field's rate), and the beam H-ADCP estimator's time
per scan (3 beams x 30 cells; ms) with the vortex known to the tracker and with it discovered
in the residual (target < 20 ms for the first).

    python benchmarks/bench_currents.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent
from planner.currents.gridded import load_netcdf_current

GRIDDED_EXAMPLE = Path(__file__).resolve().parents[1] / "models" / "currents" / "gridded_example.nc"
N_SCANS = 20

N_VECTOR = 1_000_000
N_LOOP = 10_000


def make_field(rng: np.random.Generator) -> MovingVortexField:
    """Four vortices in a 500 m box (paper Section 5), sampled at two times 600 s apart."""
    s0 = np.column_stack(
        (
            rng.uniform(0, 500, 4),
            rng.uniform(0, 500, 4),
            rng.uniform(-0.1, 0.1, 4),
            rng.uniform(-0.1, 0.1, 4),
            rng.uniform(-8, 8, 4),
            rng.uniform(15, 40, 4),
        )
    )
    s1 = s0.copy()
    s1[:, :2] += 600.0 * s0[:, 2:4]
    return MovingVortexField(np.array([0.0, 600.0]), np.stack([s0, s1]))


def _beam_scans(rng: np.random.Generator):
    """Two workloads of N_SCANS pings (3 beams x 30 cells) of one vortex in a mean flow:
    the tracker knows the vortex (the usual in-flight case), or it must be discovered."""
    from auvsim.onboard.sensors import HADCP, HADCPSettings
    from planner.tracking.beam_estimator import BeamData, fit_beams

    st = np.array([[150.0, 40.0, 0.0, 0.0, 200.0, 50.0]])
    truth = SumCurrent((MovingVortexField.constant_velocity(st), UniformCurrent((0.2, -0.1))))
    h = HADCP(HADCPSettings(), rng)
    pings = []
    for _ in range(N_SCANS):
        p, d, v = h.ping(np.zeros(2), 0.0, truth, 0.0, rng)
        pings.append(BeamData(p.reshape(-1, 2), np.repeat(d, 30, 0), v.reshape(-1), 0.02, 0.01))
    start = np.array([[160.0, 30.0, 180.0, 60.0]])

    def tracked() -> None:
        for data in pings:
            fit_beams(data, start)

    def discovered() -> None:
        for data in pings:
            fit_beams(data, np.zeros((0, 4)))

    return tracked, discovered


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    rng = np.random.default_rng(20240601)
    field = make_field(rng)
    cv_field = MovingVortexField.constant_velocity(field.states[0])  # one sample, Eq. 11
    xy = rng.uniform(0, 500, size=(N_VECTOR, 2))
    t = rng.uniform(0, 600, size=N_VECTOR)
    xy_loop, t_loop = xy[:N_LOOP], t[:N_LOOP]

    def loop() -> None:
        for k in range(N_LOOP):
            field.velocity(xy_loop[k], float(t_loop[k]))

    # Agreement check on the loop's points (the benchmark must compare equal work).
    vec = field.velocity(xy_loop, t_loop)
    ref = np.stack([field.velocity(xy_loop[k], float(t_loop[k])) for k in range(200)])
    max_diff = float(np.abs(vec[:200] - ref).max())

    grid = load_netcdf_current(GRIDDED_EXAMPLE, origin_lonlat=(121.2, 27.95))
    gxy = np.column_stack((rng.uniform(0, 1200, N_VECTOR), rng.uniform(0, 1000, N_VECTOR)))
    gt = rng.uniform(0, 14400, N_VECTOR)
    scans_tracked, scans_new = _beam_scans(rng)

    vec_array_t, vec_scalar_t, cv_array_t, py_loop = [], [], [], []
    grid_t, beam_tracked_t, beam_new_t = [], [], []
    for _ in range(args.repeats):  # interleaved, so load changes hit all alike
        vec_array_t.append(timed(lambda: field.velocity(xy, t)))
        cv_array_t.append(timed(lambda: cv_field.velocity(xy, t)))
        vec_scalar_t.append(timed(lambda: field.velocity(xy, 300.0)))
        py_loop.append(timed(loop))
        grid_t.append(timed(lambda: grid.velocity(gxy, gt)))
        beam_tracked_t.append(timed(scans_tracked) / N_SCANS)
        beam_new_t.append(timed(scans_new) / N_SCANS)

    best_a, best_s, best_l = min(vec_array_t), min(vec_scalar_t), min(py_loop)
    per_point_vec = best_a / N_VECTOR
    per_point_loop = best_l / N_LOOP
    out = {
        "benchmark": "moving Lamb-Oseen field, 4 vortices",
        "n_points_vectorised": N_VECTOR,
        "n_points_loop": N_LOOP,
        "repeats": args.repeats,
        "vectorised_array_t_s": best_a,
        "vectorised_scalar_t_s": best_s,
        "vectorised_cv_field_array_t_s": min(cv_array_t),
        "python_loop_s": best_l,
        "per_point_vectorised_ns": per_point_vec * 1e9,
        "per_point_loop_us": per_point_loop * 1e6,
        "per_point_ratio_loop_over_vectorised": per_point_loop / per_point_vec,
        "per_point_ratio_loop_over_vectorised_scalar_t": per_point_loop / (best_s / N_VECTOR),
        "array_t_over_scalar_t": best_a / best_s,
        "vectorised_array_t_all_s": vec_array_t,
        "python_loop_all_s": py_loop,
        "max_abs_diff_vectorised_vs_loop_mps": max_diff,
        "gridded_points": N_VECTOR,
        "gridded_eval_s": min(grid_t),
        "gridded_points_per_s": N_VECTOR / min(grid_t),
        "vortex_points_per_s": N_VECTOR / best_a,
        "gridded_over_vortex_rate": (N_VECTOR / min(grid_t)) / (N_VECTOR / best_a),
        "beam_cells_per_scan": 90,
        "beam_scan_ms_tracked": 1e3 * min(beam_tracked_t),
        "beam_scan_ms_discovered": 1e3 * min(beam_new_t),
        "beam_scan_target_ms": 20.0,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
