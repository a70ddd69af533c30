"""Benchmark: vectorised evaluation of a 4-vortex moving Lamb-Oseen field (Eq. 10-11).

Prints one JSON object. Times 10^6 points in one call (with an array of per-point times,
and with one scalar time) and, in the same run and interleaved with it, a Python loop over
10^4 points of the same field, one ``velocity`` call per point; the per-point ratio is
the figure to compare (the machine is shared and noisy, absolute times are not).

    python benchmarks/bench_currents.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from planner.currents import MovingVortexField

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

    vec_array_t, vec_scalar_t, cv_array_t, py_loop = [], [], [], []
    for _ in range(args.repeats):  # interleaved, so load changes hit all alike
        vec_array_t.append(timed(lambda: field.velocity(xy, t)))
        cv_array_t.append(timed(lambda: cv_field.velocity(xy, t)))
        vec_scalar_t.append(timed(lambda: field.velocity(xy, 300.0)))
        py_loop.append(timed(loop))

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
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
