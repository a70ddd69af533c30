"""The optimality gap of the DE planner: ``python -m auvsim.experiment.optimality
scenario=open_water seed=0``.

For one seeded truth world the command plans with FCP against a *perfect* forecast (the
truth oracle: the true current and the true obstacle states, evaluated in the evaluator's
continuous-time mode) and compares its expected travel time with the minimum time of the
same mission from the level-set reference (:func:`planner.optimal.minimum_time_level_set`,
same true field, same obstacles). The ratio ``T_FCP / T*`` >= 1 is how far the planner's
path is from the physical limit.

Arguments are Hydra-style overrides of the application config (``auvsim/conf``), plus these
keys of this command only (taken out before composing):

* ``grid_n=151``: level-set nodes per axis (151² is within 0.1 % of the grid limit on
  open_water; 201² costs about 1.5× more);
* ``seeds=10``: run seeds ``seed .. seed+9`` and print the median ratio as well;
* ``time_mode=continuous``: the planner's evaluator mode for the oracle forecast
  (``piecewise`` reproduces the paper's maps, then the planner's model is not the truth).

The planner is built from ``cfg.planner`` like the mission's (``planner.optimizer``,
``planner.strategy`` and the budgets are honoured). Each world prints a readable line and one
JSON line (keys: ``scenario, seed, optimizer, strategy, fcp_expected_time_s,
fcp_true_time_s, level_set_time_s, ratio, grid_n, plan_cpu_s, level_set_wall_s``).
Needs the ``oracle`` extra (``pip install -e ".[oracle]"``).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["GapResult", "main", "optimality_gap"]

_OWN_KEYS = ("grid_n", "seeds", "time_mode")


@dataclass(frozen=True)
class GapResult:
    """One world's optimality gap (all times in seconds from departure at t = 0)."""

    scenario: str
    seed: int
    optimizer: str  # planner.optimizer (testbed | paper)
    strategy: str  # planner.strategy of the paper optimiser (paper | rand1)
    fcp_expected_time_s: float  # the planner's own expected time (oracle forecast)
    fcp_true_time_s: float  # its path re-evaluated on the truth, continuous time
    level_set_time_s: float  # the minimum time T*
    ratio: float  # fcp_expected_time_s / level_set_time_s
    grid_n: int
    time_mode: str
    plan_cpu_s: float
    level_set_wall_s: float


def _truth_forecast(cfg, world):
    """The perfect forecast: true current and true obstacle states at the map times."""
    from auvsim.onboard.builder import OracleForecast, forecast_settings

    settings = forecast_settings(cfg)
    return OracleForecast(world, settings)([], [], 0.0), settings


def _plan_fcp(cfg, world, forecast, time_mode: str, rng: np.random.Generator):
    """The configured planner (FCP's DE by default) on the oracle forecast -> (PlanResult, cpu).

    Built by :func:`auvsim.onboard.builder.make_planner`, so ``planner.strategy`` and a user's
    ``planner._target_`` apply here as in the mission.
    """
    from auvsim.onboard.builder import make_planner
    from planner.interfaces import PlanRequest

    planner = make_planner(cfg, rng, time_mode=time_mode)
    request = PlanRequest(
        start_xy=world.start,
        goal_xy=world.goal,
        t_start_s=0.0,
        forecast=forecast,
        chart=world.chart,
        bounds=world.chart.bounds,
    )
    res = planner.plan(request)
    return res, float(res.cpu_s)


def optimality_gap(
    cfg, world, *, grid_n: int = 151, time_mode: str = "continuous", seed: int | None = None
) -> GapResult:
    """FCP's expected time over the truth oracle vs the level-set minimum time.

    Args:
        cfg: composed application config (``auvsim.config.schema.compose``).
        world: the truth world (``auvsim.world.truth.TruthWorld``) of ``cfg.scenario`` and ``seed``.
        grid_n: level-set nodes per axis.
        time_mode: evaluator mode of the planner ("continuous" = exact-time truth).
        seed: the world's seed (labels the result; default ``cfg.seed``).
    """
    from auvsim.world.truth import RandomStreams
    from planner.optimal import minimum_time_level_set
    from planner.path.evaluate import EvaluatorSettings, evaluate_paths

    seed = int(cfg.seed if seed is None else seed)
    forecast, fsettings = _truth_forecast(cfg, world)
    rng = RandomStreams(seed, cfg.env_seed).generator("planner")
    plan, cpu = _plan_fcp(cfg, world, forecast, time_mode, rng)
    if not plan.feasible:
        raise RuntimeError(f"FCP found no feasible path on {cfg.scenario.name} seed {seed}")
    truth = evaluate_paths(
        np.asarray(plan.path)[None],
        0.0,
        forecast,
        world.chart,
        EvaluatorSettings(speed_mps=world.speed_mps, time_mode="continuous"),
    )
    t_true = float(truth.time_s[0])
    t_fcp = float(plan.expected_time_s)

    land = world.chart if world.chart.land_area_m2 > 0 else None
    radii = np.asarray(world.obstacle_radii, float) + fsettings.safety_margin_m

    def disks(t: float) -> tuple[np.ndarray, np.ndarray]:
        return world.obstacle_states(t)[:, :2], radii

    t0 = time.perf_counter()
    ls = minimum_time_level_set(
        world.current,
        world.start,
        world.goal,
        world.speed_mps,
        world.chart.bounds,
        # T* <= the time of any feasible path, so FCP's time bounds the horizon.
        t_max_s=1.1 * max(t_fcp, t_true),
        dt_s=2.0,
        grid_n=grid_n,
        static_land=land,
        moving_disks=disks if world.n_obstacles else None,
    )
    wall = time.perf_counter() - t0
    return GapResult(
        scenario=str(cfg.scenario.name),
        seed=seed,
        optimizer=str(cfg.planner.optimizer),
        strategy=str(cfg.planner.strategy),
        fcp_expected_time_s=t_fcp,
        fcp_true_time_s=t_true,
        level_set_time_s=float(ls.time_s),
        ratio=t_fcp / float(ls.time_s),
        grid_n=int(grid_n),
        time_mode=time_mode,
        plan_cpu_s=cpu,
        level_set_wall_s=wall,
    )


def _split_args(argv: list[str]) -> tuple[dict[str, str], list[str]]:
    own, rest = {}, []
    for a in argv:
        key = a.split("=", 1)[0]
        if key in _OWN_KEYS and "=" in a:
            own[key] = a.split("=", 1)[1]
        else:
            rest.append(a)
    return own, rest


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    from auvsim.config.schema import ConfigError, compose
    from auvsim.world.truth import TruthWorld

    own, overrides = _split_args(argv)
    try:
        grid_n = int(own.get("grid_n", 151))
        n_seeds = int(own.get("seeds", 1))
        time_mode = own.get("time_mode", "continuous")
        if grid_n < 51 or n_seeds < 1 or time_mode not in ("continuous", "piecewise"):
            raise ValueError
    except ValueError:
        print(
            "error: grid_n must be an integer >= 51, seeds an integer >= 1, time_mode "
            f"'continuous' or 'piecewise'; got {own}",
            file=sys.stderr,
        )
        return 2
    try:
        cfg = compose(overrides)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        import hj_reachability  # noqa: F401
    except ImportError:
        print('error: the level-set reference needs the oracle extra: pip install -e ".[oracle]"')
        return 2

    results = []
    for k in range(n_seeds):
        seed = int(cfg.seed) + k
        world = TruthWorld.generate(cfg.scenario, seed, env_seed=cfg.env_seed)
        r = optimality_gap(cfg, world, grid_n=grid_n, time_mode=time_mode, seed=seed)
        results.append(r)
        print(
            f"{r.scenario} seed {seed} ({r.optimizer}): FCP (perfect forecast) "
            f"{r.fcp_expected_time_s:.1f} s "
            f"(on the truth {r.fcp_true_time_s:.1f} s), level-set minimum "
            f"{r.level_set_time_s:.1f} s ({grid_n}²), ratio {r.ratio:.4f}"
        )
        print(json.dumps(asdict(r)))
    if n_seeds > 1:
        ratios = np.array([r.ratio for r in results])
        summary = {
            "scenario": results[0].scenario,
            "optimizer": results[0].optimizer,
            "strategy": results[0].strategy,
            "seeds": [r.seed for r in results],
            "median_ratio": float(np.median(ratios)),
            "max_ratio": float(ratios.max()),
            "min_ratio": float(ratios.min()),
        }
        print(f"median ratio over {n_seeds} worlds: {summary['median_ratio']:.4f}")
        print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
