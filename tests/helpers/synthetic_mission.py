"""A synthetic stand-in for the mission, for the experiment runner's tests and benchmark.

NOT the testbed: it hard-codes the magnitudes of the paper's Table 2 and Fig. 12/15 so that a
synthetic sweep prints plausible tables, and it runs no physics. It lives in the tests so that no
product path can mistake it for a result; ``summary.md`` names the run function of every sweep.

Import it with this directory on ``sys.path`` (module ``synthetic_mission``); a spawned worker
inherits the parent's ``sys.path``, a CLI subprocess needs it in ``PYTHONPATH``.
"""

from __future__ import annotations

import json
import os
import time
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

# (expected time factor, execution time factor, CPU s, clearance mean m) per planner, at the
# paper's vortex drift (0.1 m/s) and radius (delta_range [40, 80] m, mean 60 m).
SYNTH_PLANNERS = {
    "ocip": (0.93, 1.12, 1.6, 4.0),
    "scp": (0.95, 1.07, 2.6, 4.0),
    "sep": (0.95, 1.07, 2.6, 4.0),
    "fcp": (1.0, 1.0, 3.0, 9.0),
    "fep": (1.0, 1.0, 3.0, 9.0),
}
PAPER_DRIFT_MPS = 0.1
PAPER_DELTA_M = 60.0


def parse_overrides(overrides: Sequence[str]) -> dict[str, str]:
    out = {}
    for o in overrides:
        k, sep, v = str(o).lstrip("+~").partition("=")
        if not sep:
            raise ValueError(f"override must look like key=value, got {o!r}")
        out[k] = v
    return out


def _int_set(s: str | None) -> set[int]:
    return (
        {int(x) for x in str(s).strip("[]").replace(";", ",").split(",") if x.strip()}
        if s
        else set()
    )


def drift_excess_scale(o: dict[str, str]) -> float:
    """How much of the static planners' execution excess a cell has: (drift / 0.1 m/s) x
    (60 m / mean δ), so the synthetic FCP saving grows with the drift displacement in δ."""
    drift = float(o.get("scenario.current.random.drift_speed_mps", PAPER_DRIFT_MPS))
    delta = o.get("scenario.current.random.delta_range")
    d = float(np.mean(json.loads(delta))) if delta else PAPER_DELTA_M
    return (drift / PAPER_DRIFT_MPS) * (PAPER_DELTA_M / d)


def synthetic_run(
    overrides: Sequence[str],
    run_dir: Path | None = None,
    *,
    interrupt_after: int | None = None,
    counter_dir: str | None = None,
    fail_seeds: Sequence[int] = (),
) -> dict[str, Any]:
    """A deterministic stand-in for ``auvsim.mission.runner.run_from_overrides`` (no physics).

    Returns the metrics.json keys with travel times shaped like Table 2 (the world's seed sets a
    base time ~ 571 s; planners scale it, the static planners' excess scaled by
    :func:`drift_excess_scale`; ``env_seed`` adds execution noise; ``mission.replan.*``
    overrides shorten the execution and multiply CPU time). Knobs, as overrides:
    ``synthetic.work_s`` (busy CPU seconds per run), ``synthetic.sleep_s`` (idle seconds per
    run), ``synthetic.fail_seeds`` (comma list: raise ``ValueError`` like an impossible world),
    ``synthetic.crash_seeds`` (the process dies: ``os._exit``), ``synthetic.unreached_seeds``
    (mission fails: timeout). ``interrupt_after``/``counter_dir``: count calls in files under
    ``counter_dir`` and raise ``KeyboardInterrupt`` once ``interrupt_after`` runs have started.
    ``fail_seeds``: like ``synthetic.fail_seeds`` but outside the run's identity (overrides).
    With a ``run_dir`` it writes ``metrics.json`` there, as the mission does. Every call
    touches ``synthetic.pid_dir``/<pid> when that override is given (tests find the workers).
    """
    if counter_dir is not None:
        cdir = Path(counter_dir)
        cdir.mkdir(parents=True, exist_ok=True)
        n_started = len(list(cdir.iterdir()))
        if interrupt_after is not None and n_started >= interrupt_after:
            raise KeyboardInterrupt(f"synthetic interrupt after {interrupt_after} runs")
        (cdir / f"{os.getpid()}-{time.perf_counter_ns()}").touch()
    o = parse_overrides(overrides)
    if o.get("synthetic.pid_dir"):
        Path(o["synthetic.pid_dir"]).mkdir(parents=True, exist_ok=True)
        (Path(o["synthetic.pid_dir"]) / str(os.getpid())).touch()
    scenario = o.get("scenario", "open_water")
    planner = o.get("planner", "fcp")
    seed = int(o.get("seed", "0"))
    env_seed = int(o.get("env_seed", "-1"))
    if seed in _int_set(o.get("synthetic.fail_seeds")) | set(fail_seeds):
        raise ValueError(f"impossible world: seed {seed} puts the goal on land")
    if seed in _int_set(o.get("synthetic.crash_seeds")):
        os._exit(3)
    time.sleep(float(o.get("synthetic.sleep_s", "0")))
    work_s = float(o.get("synthetic.work_s", "0"))
    t_end = time.process_time() + work_s
    x = 0.0
    while time.process_time() < t_end:  # CPU-bound on purpose: benchmarks measure parallelism
        x += sum(i * i for i in range(2000)) * 1e-12
    if planner not in SYNTH_PLANNERS:
        raise ValueError(f"unknown planner {planner!r} (known: {sorted(SYNTH_PLANNERS)})")
    f_exp, f_exe, cpu, clear_mean = SYNTH_PLANNERS[planner]
    f_exe = 1.0 + (f_exe - 1.0) * drift_excess_scale(o)
    pid = zlib.crc32(planner.encode())  # stable across processes, unlike hash()
    world = np.random.default_rng([seed, 7])
    base = 571.7 * (1.0 + 0.05 * world.standard_normal())
    plan_rng = np.random.default_rng([seed, pid, 1])
    expected = base * f_exp * (1.0 + 0.01 * plan_rng.standard_normal())
    env = np.random.default_rng([seed, pid, 2, env_seed + 1])
    mode = o.get("mission.replan.mode", "none")
    n_replans = 0 if mode == "none" else int(o.get("mission.replan.max_replans", "2"))
    execution = base * f_exe * (1.0 - 0.03 * n_replans) * (1.0 + 0.02 * env.standard_normal())
    clearance = float(np.abs(clear_mean + 3.0 * env.standard_normal()))
    reached = seed not in _int_set(o.get("synthetic.unreached_seeds"))
    plans = [
        {"t_s": 0.0, "cpu_s": cpu, "expected_time_s": expected, "trigger": "initial"},
        *(
            {"t_s": 150.0 * (i + 1), "cpu_s": cpu, "expected_time_s": expected, "trigger": mode}
            for i in range(n_replans)
        ),
    ]
    metrics = {
        "scenario": scenario,
        "planner": planner,
        "seed": seed,
        "reached_goal": reached,
        "failure": None if reached else "timeout",
        "expected_time_s": float(expected),
        "execution_time_s": float(execution) if reached else None,
        "sim_time_s": float(execution),
        "penalty_time_s": 0.0,
        "energy_j": float(60.0 * execution),
        "path_length_m": float(execution * 0.95),
        "min_obstacle_clearance_m": clearance,
        "min_land_clearance_m": 25.0,
        "collisions": 0,
        "emergency_maneuvers": 0,
        "replans": n_replans,
        "planning_cpu_s": cpu * (1 + n_replans) + 0.0 * x,
        "plans": plans,
        "wall_s": work_s,
        "sim_steps": int(execution / 0.01),
    }
    if run_dir is not None:
        (Path(run_dir) / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics
