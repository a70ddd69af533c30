"""Cost and accuracy of the level-set minimum-time reference (planner.optimal).

Prints one JSON object: for the open_water world of seed 0 the minimum time and wall time at
101², 151² and 201² (same run, side by side), and the relative error against the Zermelo
closed forms (uniform current, linear shear) at 151².

    python benchmarks/bench_optimal.py
"""

from __future__ import annotations

import json
import time

import numpy as np

from planner.currents.fields import GriddedCurrent, UniformCurrent
from planner.optimal import minimum_time_level_set, zermelo_linear_shear, zermelo_uniform_time

START, GOAL, BOX = (50.0, 50.0), (450.0, 400.0), ((0.0, 0.0), (500.0, 500.0))


def timed(field, n: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    r = minimum_time_level_set(field, START, GOAL, 1.0, BOX, t_max_s=800.0, grid_n=n)
    return r.time_s, time.perf_counter() - t0


def main() -> None:
    from auvsim.config.schema import compose
    from auvsim.world.truth import TruthWorld

    world = TruthWorld.generate(compose(["scenario=open_water"]).scenario, 0)
    timed(world.current, 101)  # warm up JAX
    out: dict[str, float] = {}
    for n in (101, 151, 201):
        t, wall = timed(world.current, n)
        out[f"open_water_T_{n}_s"] = t
        out[f"open_water_wall_{n}_s"] = wall
    t_u, _ = timed(UniformCurrent((0.5, -0.3)), 151)
    out["uniform_rel_err_151"] = t_u / zermelo_uniform_time(START, GOAL, (0.5, -0.3), 1.0) - 1
    s = 0.0015
    shear = GriddedCurrent(
        np.array([0.0, 500.0]), np.array([0.0, 500.0]), np.array([0.0]),
        np.array([[0.0, 0.0], [s * 500, s * 500]]), np.zeros((2, 2)),
    )  # fmt: skip
    t_s, _ = timed(shear, 151)
    out["shear_rel_err_151"] = t_s / zermelo_linear_shear(START, GOAL, s, 1.0).time_s - 1
    print(json.dumps(out))


if __name__ == "__main__":
    main()
