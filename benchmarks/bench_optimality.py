"""How near the minimum travel time each optimiser plans (issue 10), side by side in one run.

Worlds: open_water seeds 1000..1000+N-1 (default N = 20). The testbed optimiser was tuned on
seeds 0-19 and no test uses seeds >= 1000, so these worlds are unseen. Two fields: the
scenario's default vortices and a 2x field (``gamma_range=[300,600]``, ``speed_cap_mps=1.2``).

For every world the FCP plan is made on the *true* current (the oracle forecast, Algorithm 1
in continuous time, as ``python -m auvsim.experiment.optimality``) by four optimisers over the same
chromosome, objective and constraints:

* ``testbed``: lattice route -> JADE -> polish (``planner.optimizer=testbed``, the default);
* ``paper``: the Table 1 DE of Eq. 13-15 (``planner.optimizer=paper``);
* ``rand1``: the same DE with the DE/rand/1 base vector (``planner.strategy=rand1``);
* ``scipy``: ``scipy.optimize.differential_evolution`` (rand1bin, F 0.5, CR 0.6, 50 x 100,
  tol 0, no polish, vectorised) from the paper DE's first generation.

and the expected time is divided by the level-set minimum time T* of the same world
(``planner.optimal.minimum_time_level_set``, 151² by default; it sits 0.1-0.2 % above the
true optimum on these worlds, so a ratio slightly below 1 is the reference's error, and a
ratio below 0.995 would mean an optimistic evaluator). Printed, one JSON object:

* ``<opt>_gap_median``, ``_p90``, ``_max``, ``_min`` (default field) and the same with
  ``_2x``: ratios T_opt / T*;
* ``<opt>_seed_spread``: the largest, over 3 fixed worlds, of std / mean of the expected time
  over 10 planner seeds;
* ``<opt>_plan_ms``: median wall time of one plan (all optimisers timed in the same run, the
  order rotated per world), and ``testbed_plan_ms_ratio_to_paper``;
* the per-world lists, the seeds and the grid.

Run: ``python benchmarks/bench_optimality.py [--worlds 20] [--grid-n 151] [--cache DIR]``
(needs the oracle extra; ``--cache`` keeps the level-set times between runs). About 5-10 min
on a 2-core machine, most of it the 40 level-set solves.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # "one core": no BLAS/numba thread pools

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy_baseline import scipy_rand1bin  # noqa: E402

from auvsim.config.planner_settings import planner_settings  # noqa: E402
from auvsim.config.schema import compose  # noqa: E402
from auvsim.world.truth import TruthWorld  # noqa: E402
from planner.forecast.providers import ForecastSettings, oracle_forecast  # noqa: E402
from planner.optimal import minimum_time_level_set  # noqa: E402
from planner.path.spline import (  # noqa: E402
    control_points_to_chromosome,
    straight_line_control_points,
)
from planner.planners import chromosome_bounds, make_objective, plan_path  # noqa: E402
from planner.search.de import DESettings  # noqa: E402

OPTIMISERS = ("testbed", "paper", "rand1", "scipy")
FIELDS = {
    "": [],
    "_2x": [
        "scenario.current.random.gamma_range=[300,600]",
        "scenario.current.random.speed_cap_mps=1.2",
    ],
}
FIRST_SEED = 1000
SPREAD_WORLDS = (1000, 1001, 1002)
SPREAD_SEEDS = 10


def build(seed: int, extra: list[str]):
    cfg = compose(["scenario=open_water", f"seed={seed}", *extra])
    world = TruthWorld.generate(cfg.scenario, seed, env_seed=cfg.env_seed)
    p = cfg.planner
    fs = ForecastSettings(
        interval_s=float(p.interval_s),
        n_maps=int(p.n_maps),
        safety_margin_m=float(p.safety_margin_m),
    )
    forecast = oracle_forecast(world.current, world.obstacle_states, world.obstacle_radii, 0.0, fs)
    base = planner_settings(cfg.planner, world.speed_mps, time_mode="continuous")
    settings = {
        "testbed": base,
        "paper": replace(base, optimizer="paper"),
        "rand1": replace(base, optimizer="paper", de=replace(base.de, strategy="rand1")),
    }
    return world, forecast, settings


def plan(name, world, forecast, settings, seed: int) -> float:
    """Expected time [s] of one plan by optimiser ``name`` with planner seed ``seed``."""
    a, b, bounds = world.start, world.goal, world.chart.bounds
    if name != "scipy":
        rng = np.random.default_rng(seed)
        res = plan_path(a, b, 0.0, forecast, world.chart, bounds, settings[name], rng)
        return float(res.expected_time_s)
    s = settings["paper"]
    r = s.de.control_points
    lower, upper = chromosome_bounds(bounds, r)
    objective, detail = make_objective(a, b, 0.0, forecast, world.chart, s)
    rng = np.random.default_rng(seed)
    init = rng.uniform(lower, upper, size=(s.de.population, 2 * r))
    init[-1] = control_points_to_chromosome(straight_line_control_points(a, b, r))
    best_x = scipy_rand1bin(
        objective, lower, upper, init, s.de.iterations, np.random.default_rng(seed + 1)
    )
    _, ev, violation = detail(best_x[None])
    return float(ev.time_s[0]) if violation[0] == 0 else float("inf")


def level_set_time(world, t_max_s: float, grid_n: int, cache: Path | None, key: str) -> float:
    if cache is not None:
        f = cache / f"{key}_{grid_n}.json"
        if f.exists():
            return float(json.loads(f.read_text())["time_s"])
    ls = minimum_time_level_set(
        world.current, world.start, world.goal, world.speed_mps, world.chart.bounds,
        t_max_s=t_max_s, dt_s=2.0, grid_n=grid_n,
    )  # fmt: skip
    if cache is not None:
        f.write_text(json.dumps({"time_s": float(ls.time_s)}))
    return float(ls.time_s)


def summarise(ratios: list[float]) -> dict:
    r = np.asarray(ratios)
    return {
        "median": round(float(np.median(r)), 5),
        "p90": round(float(np.quantile(r, 0.9)), 5),
        "max": round(float(r.max()), 5),
        "min": round(float(r.min()), 5),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--grid-n", type=int, default=151)
    ap.add_argument("--cache", type=Path, default=None)
    args = ap.parse_args()
    if args.worlds < 3 or args.grid_n < 51:
        raise SystemExit("error: --worlds must be >= 3 and --grid-n >= 51")
    if args.cache is not None:
        args.cache.mkdir(parents=True, exist_ok=True)
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.worlds))
    out: dict = {"worlds": seeds, "grid_n": args.grid_n}
    plan_ms = {n: [] for n in OPTIMISERS}
    t_bench = time.perf_counter()
    warm = build(seeds[0], [])
    for n in OPTIMISERS:  # compile the kernels before anything is timed
        plan(n, *warm, seed=0)
    for suffix, extra in FIELDS.items():
        ratios = {n: [] for n in OPTIMISERS}
        for k, seed in enumerate(seeds):
            world, forecast, settings = build(seed, extra)
            times = {}
            order = OPTIMISERS[k % 4 :] + OPTIMISERS[: k % 4]  # rotate: no arm always first
            for n in order:
                t0 = time.perf_counter()
                times[n] = plan(n, world, forecast, settings, seed=seed)
                plan_ms[n].append(1e3 * (time.perf_counter() - t0))
            finite = [t for t in times.values() if np.isfinite(t)]
            t_star = level_set_time(
                world, 1.1 * max(finite), args.grid_n, args.cache, f"ow{suffix or '_1x'}_{seed}"
            )
            for n in OPTIMISERS:
                ratios[n].append(times[n] / t_star)
        for n in OPTIMISERS:
            s = summarise(ratios[n])
            for stat, v in s.items():
                out[f"{n}_gap_{stat}{suffix}"] = v
            out[f"{n}_ratios{suffix}"] = [round(x, 5) for x in ratios[n]]
    for n in OPTIMISERS:
        spreads = []
        for seed in SPREAD_WORLDS:
            world, forecast, settings = build(seed, [])
            t = [
                plan(n, world, forecast, settings, seed=100 * seed + j) for j in range(SPREAD_SEEDS)
            ]
            spreads.append(float(np.std(t) / np.mean(t)))
        out[f"{n}_seed_spread"] = round(max(spreads), 6)
        out[f"{n}_seed_spreads"] = [round(x, 6) for x in spreads]
    for n in OPTIMISERS:
        out[f"{n}_plan_ms"] = round(float(np.median(plan_ms[n])), 1)
    out["testbed_plan_ms_ratio_to_paper"] = round(out["testbed_plan_ms"] / out["paper_plan_ms"], 3)
    out["spread_worlds"] = list(SPREAD_WORLDS)
    out["spread_planner_seeds"] = SPREAD_SEEDS
    out["paper_de"] = DESettings.paper().__dict__
    out["bench_wall_s"] = round(time.perf_counter() - t_bench, 1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
