"""Benchmark of a full DE plan (issue 5): paper configuration, side by side in one run.

Scenario: 500 m x 500 m region, (50, 50) -> (450, 400), four drifting Lamb-Oseen vortices
(peak current ~0.5 m/s), three moving obstacles (0.08, 0.08, 0.06 m/s) with growing no-fly
disks, 30 forecast maps 50 s apart, a 5 m chart with one static no-fly disk. DE: Table 1
(population 50, 100 iterations, F 0.5, K 0.6, 5 control points).

Printed (one JSON object; times are medians over seeds, one core):
* plan_ms: a full ``plan_path`` (compiled evaluator).
* reference_plan_ms_extrapolated: the same plan with the one-path-at-a-time Algorithm 1
  (``path_travel_time_reference``); a full run takes minutes, so ``reference_generations``
  generations are timed and the time is *extrapolated* to the 101 evaluated generations. The
  reference and the fast evaluator agree to round-off, so DE follows the same trajectory with
  either (checked: ``reference_same_trajectory``).
* reference_cost: median over seeds of the best path's travel time re-evaluated by the
  one-path reference (measured; equal to ``cost`` when the two evaluators agree).
* testbed_plan_ms / testbed_cost: the testbed optimiser (``planner.optimizer=testbed``:
  lattice route -> JADE -> polish) on the same problem, timed in the same loop.
* scipy_plan_ms: ``scipy.optimize.differential_evolution`` (rand1bin, mutation 0.5,
  recombination 0.6, maxiter 100, tol 0, polish False, vectorized) on the same objective
  from the same initial population.
* cost / reference_cost / scipy_cost: median expected travel time [s] of the best path
  (inf if infeasible), plus the per-seed lists; rand1_cost: this DE with the DE/rand/1 base
  vector (``DESettings(strategy="rand1")``) instead of the paper's c_i (Eq. 13).

Run: ``python benchmarks/bench_planner.py [--seeds 5]``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # "one core": no BLAS/numba thread pools

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy_baseline import scipy_rand1bin  # noqa: E402

from planner.chart.grid import Chart  # noqa: E402
from planner.currents.fields import MovingVortexField  # noqa: E402
from planner.forecast.maps import ForecastMaps  # noqa: E402
from planner.path.evaluate import path_travel_time_reference  # noqa: E402
from planner.path.spline import (  # noqa: E402
    chromosome_to_control_points,
    control_points_to_chromosome,
    sample_paths,
    straight_line_control_points,
)
from planner.planners import (  # noqa: E402
    PlannerSettings,
    chromosome_bounds,
    make_objective,
    plan_path,
)
from planner.search.de import DESettings, differential_evolution  # noqa: E402

A, B = (50.0, 50.0), (450.0, 400.0)
REGION = ((0.0, 0.0), (500.0, 500.0))


def scenario() -> tuple[ForecastMaps, Chart]:
    vortices = np.array(
        [  # x, y, vx, vy, Γ, δ  (peak speed ≈ 0.1016 Γ/δ ≈ 0.45-0.55 m/s)
            [150.0, 300.0, 0.07, -0.07, 200.0, 40.0],
            [350.0, 150.0, -0.1, 0.0, -220.0, 40.0],
            [300.0, 350.0, 0.0, 0.1, 180.0, 35.0],
            [120.0, 120.0, 0.06, 0.08, -200.0, 40.0],
        ]
    )
    n, dt = 30, 50.0
    t = np.arange(n) * dt
    xy0 = np.array([[200.0, 250.0], [320.0, 80.0], [80.0, 380.0]])
    v = np.array([[0.08, 0.0], [0.0, 0.08], [0.06, 0.0]])
    maps = ForecastMaps(
        MovingVortexField.constant_velocity(vortices),
        0.0,
        dt,
        xy0[None] + v[None] * t[:, None, None],
        np.broadcast_to(v, (n, 3, 2)).copy(),
        12.0 + 0.01 * t[:, None] + np.zeros((n, 3)),
        kind="kalman",
    )
    chart = Chart.empty(500.0, 500.0, 5.0).with_disks(np.array([[260.0, 180.0]]), np.array([25.0]))
    return maps, chart


def expected_time(detail, x) -> float:
    _, ev, violation = detail(x)
    return float(ev.time_s[0]) if violation[0] == 0 else float("inf")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--reference-generations", type=int, default=2)
    args = ap.parse_args()

    maps, chart = scenario()
    settings = PlannerSettings.paper()
    r = settings.de.control_points
    lower, upper = chromosome_bounds(REGION, r)
    objective, detail = make_objective(A, B, 0.0, maps, chart, settings)
    # Warm up the compiled kernels (numba caches them on disk after the first run).
    plan_path(A, B, 0.0, maps, chart, REGION, settings, np.random.default_rng(0))

    plan_ms, costs, scipy_ms, scipy_costs, rand1_costs = [], [], [], [], []
    reference_costs, testbed_ms, testbed_costs = [], [], []
    rand1 = PlannerSettings(optimizer="paper", de=DESettings(strategy="rand1"))
    testbed = PlannerSettings(evaluator=settings.evaluator)
    plan_path(A, B, 0.0, maps, chart, REGION, testbed, np.random.default_rng(0))  # compile
    for seed in range(args.seeds):
        rand1_costs.append(
            plan_path(
                A, B, 0.0, maps, chart, REGION, rand1, np.random.default_rng(seed)
            ).expected_time_s
        )
        t0 = time.perf_counter()
        res = plan_path(A, B, 0.0, maps, chart, REGION, settings, np.random.default_rng(seed))
        plan_ms.append(1e3 * (time.perf_counter() - t0))
        costs.append(res.expected_time_s)
        reference_costs.append(
            path_travel_time_reference(res.path, 0.0, maps, chart, settings.evaluator)
        )
        t0 = time.perf_counter()
        tb = plan_path(A, B, 0.0, maps, chart, REGION, testbed, np.random.default_rng(seed))
        testbed_ms.append(1e3 * (time.perf_counter() - t0))
        testbed_costs.append(tb.expected_time_s)

        # scipy from the same first generation as plan_path (random + the straight seed).
        rng = np.random.default_rng(seed)
        init = rng.uniform(lower, upper, size=(settings.de.population, 2 * r))
        init[-1] = control_points_to_chromosome(straight_line_control_points(A, B, r))
        t0 = time.perf_counter()
        best_x = scipy_rand1bin(
            objective,
            lower,
            upper,
            init,
            settings.de.iterations,
            np.random.default_rng(seed + 1000),
        )
        scipy_ms.append(1e3 * (time.perf_counter() - t0))
        scipy_costs.append(expected_time(detail, best_x))

    # The one-path reference evaluator: time a few generations of the same DE, and check
    # that it follows the same trajectory as the fast evaluator.
    def reference_objective(x: np.ndarray) -> np.ndarray:
        sp = sample_paths(
            A, B, chromosome_to_control_points(x), n_samples=settings.n_path_samples,
            degree=settings.spline_degree, oversampling=settings.oversampling,
            r_min_m=settings.r_min_m,
        )  # fmt: skip
        t = np.array(
            [path_travel_time_reference(p, 0.0, maps, chart, settings.evaluator) for p in sp.points]
        )
        fast = objective(x)  # only the penalty grade of infeasible paths is taken from it
        bad = ~np.isfinite(t) | (sp.excess_turn_rad > 0)
        return np.where(bad, fast, t)

    g = args.reference_generations
    short = DESettings(iterations=g)
    rng = np.random.default_rng(0)
    init = rng.uniform(lower, upper, size=(settings.de.population, 2 * r))
    t0 = time.perf_counter()
    ref = differential_evolution(
        reference_objective, lower, upper, short, np.random.default_rng(1), init
    )
    ref_s = time.perf_counter() - t0
    fast_short = differential_evolution(
        objective, lower, upper, short, np.random.default_rng(1), init
    )
    same = bool(np.allclose(ref.population, fast_short.population, rtol=0, atol=0))
    # Time only the reference evaluator's own share: subtract the fast objective it calls.
    t0 = time.perf_counter()
    for _ in range(g + 1):
        objective(init)
    overhead = time.perf_counter() - t0
    reference_plan_ms = 1e3 * (ref_s - overhead) / (g + 1) * (settings.de.iterations + 1)

    med = float(np.median(plan_ms))
    print(
        json.dumps(
            {
                "plan_ms": round(med, 2),
                "reference_plan_ms_extrapolated": round(reference_plan_ms, 1),
                "scipy_plan_ms": round(float(np.median(scipy_ms)), 2),
                "cost": float(np.median(costs)),
                "reference_cost": float(np.median(reference_costs)),
                "testbed_plan_ms": round(float(np.median(testbed_ms)), 2),
                "testbed_cost": float(np.median(testbed_costs)),
                "testbed_costs": [round(c, 2) for c in testbed_costs],
                "testbed_plan_ms_ratio_to_paper": round(float(np.median(testbed_ms)) / med, 3),
                "scipy_cost": float(np.median(scipy_costs)),
                "rand1_cost": float(np.median(rand1_costs)),
                "rand1_costs": [round(c, 2) for c in rand1_costs],
                "speedup_vs_reference_extrapolated": round(reference_plan_ms / med, 1),
                "costs": [round(c, 2) for c in costs],
                "scipy_costs": [round(c, 2) for c in scipy_costs],
                "plan_ms_all": [round(t, 2) for t in plan_ms],
                "scipy_ms_all": [round(t, 2) for t in scipy_ms],
                "reference_generations": g + 1,
                "reference_same_trajectory": same,
                "seeds": args.seeds,
                "population": settings.de.population,
                "iterations": settings.de.iterations,
                "control_points": r,
                "n_path_samples": settings.n_path_samples,
                "n_maps": maps.n_maps,
                "vortices": 4,
                "obstacles": maps.n_obstacles,
            }
        )
    )


if __name__ == "__main__":
    main()
