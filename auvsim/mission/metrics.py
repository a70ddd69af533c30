"""The ``metrics.json`` contract (``docs/architecture.md``): its keys, in a fixed order, and the
one builder every ending of a run goes through (issue 22 item 2, issue 25).

All values are SI: times in seconds, energy in joules, distances in metres. ``plans`` is a
list of ``{t_s, cpu_s, expected_time_s, trigger}``; ``failure`` is null or a short reason;
``compile_s`` is the wall time of :func:`auvsim.mission.warmup.warm_up` before the mission (numba
compiling its kernels, or loading them from its disk cache; 0 when this process had already
done it; on a CLI first run, the hull kernels' compiler child starts earlier, with the world
set-up, and ``compile_s`` is what the run still waited for), so ``planning_cpu_s`` and
``wall_s`` never contain compilation;
clearances are null when there is nothing to clear (no obstacles, no land). The definitions
are in :mod:`auvsim.mission.loop`; :mod:`auvsim.experiment` writes one ``results.csv`` row per run
with these columns.

:func:`build_metrics` is the only place the record is assembled: a run that reached the goal,
one that failed (timeout, land, ``left_region``, ``stalled``, ``divergence``, no feasible path),
one stopped by a signal (``interrupted``) or by an exception (``internal error: ...``), and
the Gymnasium env's episode all report the same figures the same way, in particular the
collisions, emergency manoeuvres, penalty and energy they had up to their end.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # omegaconf: for the annotations only
    from omegaconf import DictConfig

__all__ = [
    "ENDINGS",
    "METRIC_KEYS",
    "build_metrics",
    "finite_or_none",
    "metrics_record",
    "planner_label",
]

METRIC_KEYS = (
    "scenario",
    "planner",
    "seed",
    "reached_goal",
    "failure",
    "expected_time_s",
    "execution_time_s",
    "sim_time_s",
    "penalty_time_s",
    "energy_j",
    "path_length_m",
    "min_obstacle_clearance_m",
    "min_land_clearance_m",
    "collisions",
    "emergency_maneuvers",
    "replans",
    "planning_cpu_s",
    "plans",
    "wall_s",
    "sim_steps",
    "compile_s",
)

#: How a run ended. ``finished``: the loop ended it (goal, or a failure it detected: timeout,
#: land, left the region, no feasible path); ``stalled`` and ``diverged`` are such failures
#: named apart; ``interrupted`` (SIGINT/SIGTERM) and ``crashed`` (an exception) stopped it in
#: the middle of a tick, so the rows flown but not yet checked by the threat monitor are
#: measured here too; ``env`` is an episode of :mod:`auvsim.envs`.
ENDINGS = ("finished", "failed", "stalled", "diverged", "interrupted", "crashed", "env")
#: Endings that can cut a tick in two (some rows flown, not yet checked).
_STOPPED = ("interrupted", "crashed")


def finite_or_none(x: float | None) -> float | None:
    """JSON has no infinity: an unbounded or undefined figure is ``null``."""
    return float(x) if x is not None and math.isfinite(x) else None


def planner_label(cfg: DictConfig, planner: Any = None) -> str:
    """The name of the planner that flew: ``cfg.planner.name`` (``fcp``, ``scp``, ``ocip``)
    for the built-in DE planner, else the user's class as ``module.QualName``.

    ``planner._target_=my_planner.StraightLinePlanner`` must not read as the paper's FCP in
    ``metrics.json``, ``results.csv``, the summaries or a run directory's name. ``planner`` is
    the built object when there is one; otherwise the target is imported again (it was
    checked, and imported, before the run: :func:`auvsim.config.prepare.check_planner_target`).
    """
    from omegaconf import OmegaConf

    target = OmegaConf.select(cfg, "planner._target_", default=None) if cfg is not None else None
    if not target:
        return str(cfg.planner.name)
    made = type(planner) if planner is not None else None
    if made is None:
        from auvsim.onboard.builder import load_planner_target

        try:
            made = load_planner_target(str(target))
        except ValueError:  # unreachable after the config check; the target's text names it
            return str(target)
    module = getattr(made, "__module__", None)
    name = getattr(made, "__qualname__", None) or getattr(made, "__name__", None)
    return f"{module}.{name}" if module and name else str(target)


def _plan_rows(plans: Sequence) -> list[dict]:
    return [
        {
            "t_s": p.t_s,
            "cpu_s": p.cpu_s,
            "expected_time_s": finite_or_none(p.expected_time_s),
            "trigger": p.trigger,
        }
        for p in plans
    ]


def _expected_arrival_s(plans: Sequence) -> float:
    """The start of the latest feasible plan (else the latest plan) plus its expected time."""
    feasible = [p for p in plans if p.feasible]
    latest = feasible[-1] if feasible else (plans[-1] if plans else None)
    return (latest.t_s + latest.expected_time_s) if latest is not None else math.inf


def _unchecked_clearances(world, threats, trajectory) -> tuple[float, float]:
    """(obstacle, land) minimum clearance [m] over every row of ``trajectory``.

    A run stopped in the middle of a tick has rows the threat monitor has not seen yet; a
    clearance is a nicety here, never a second crash, so failures give +inf.
    """
    obstacle = land = math.inf
    if trajectory is None or not len(trajectory.t_s):
        return obstacle, land
    rows = np.stack((trajectory.x, trajectory.y), -1)
    with contextlib.suppress(Exception):
        land = float(world.chart.clearance(rows).min())
    with contextlib.suppress(Exception):
        clear = threats.obstacle_clearance(trajectory)
        if clear.size:
            obstacle = float(clear.min())
    return obstacle, land


def metrics_record(
    cfg,
    *,
    ending: str,
    plans: Sequence,
    trajectory,
    threats,
    energy_j: float,
    end_t_s: float,
    failure: str | None,
    arrival_t_s: float | None = None,
    wall_s: float | None = None,
    planner: str | None = None,
    world=None,
) -> dict:
    """The ``metrics.json`` record, keys in :data:`METRIC_KEYS` order (``compile_s`` None).

    Args:
        cfg: the composed config (scenario name, seed, ``mission.physics_dt_s``).
        ending: one of :data:`ENDINGS`.
        plans: the run's ``PlanLog`` entries, departure first.
        trajectory: every 10 Hz row flown (a ``Trajectory``), or None.
        threats: the run's :class:`~auvsim.mission.threats.ThreatMonitor`, or None (stopped
            before one existed: no collision, manoeuvre or penalty could have happened).
        energy_j: shaft energy so far [J]; a non-finite value is reported as null.
        end_t_s: the vehicle's clock at the end [s].
        failure: None for a run that reached the goal, else the reason (first line kept).
        arrival_t_s: when the goal radius was reached [s]; None when it was not.
        wall_s: wall time of the run [s], None when unknown.
        planner: :func:`planner_label` of the run; None: from ``cfg``.
        world: the truth (its chart), for the clearances of rows a stopped run left unchecked.
    """
    if ending not in ENDINGS:
        raise ValueError(f"ending must be one of {ENDINGS}, got {ending!r}")
    reached = arrival_t_s is not None and failure is None
    sim_time = float(arrival_t_s) if arrival_t_s is not None and reached else float(end_t_s)
    path_len = 0.0
    if trajectory is not None and len(trajectory.t_s) > 1:
        path_len = float(np.hypot(np.diff(trajectory.x), np.diff(trajectory.y)).sum())
    penalty = float(threats.penalty_total_s) if threats is not None else 0.0
    min_obstacle = threats.min_obstacle_clearance_m if threats is not None else math.inf
    min_land = threats.min_land_clearance_m if threats is not None else math.inf
    if ending in _STOPPED and world is not None:
        obstacle_rows, land_rows = _unchecked_clearances(world, threats, trajectory)
        min_obstacle, min_land = min(min_obstacle, obstacle_rows), min(min_land, land_rows)
    if failure is not None:
        failure = str(failure).splitlines()[0] if str(failure).strip() else "unknown"
    values = {
        "scenario": str(cfg.scenario.name),
        "planner": planner if planner is not None else planner_label(cfg),
        "seed": int(cfg.seed),
        "reached_goal": bool(reached),
        "failure": failure,
        "expected_time_s": finite_or_none(_expected_arrival_s(plans)),
        "execution_time_s": sim_time + penalty,
        "sim_time_s": sim_time,
        "penalty_time_s": penalty,
        "energy_j": finite_or_none(energy_j),
        "path_length_m": path_len,
        "min_obstacle_clearance_m": finite_or_none(min_obstacle),
        "min_land_clearance_m": finite_or_none(min_land),
        "collisions": int(threats.collisions) if threats is not None else 0,
        "emergency_maneuvers": int(threats.manoeuvres) if threats is not None else 0,
        "replans": max(0, len(plans) - 1),
        "planning_cpu_s": float(sum(p.cpu_s for p in plans)),
        "plans": _plan_rows(plans),
        "wall_s": wall_s,
        "sim_steps": int(round(sim_time / float(cfg.mission.physics_dt_s))),
    }
    out = dict.fromkeys(METRIC_KEYS)
    out.update(values)
    return out


def build_metrics(
    mission,
    *,
    ending: str,
    failure: str | None,
    arrival_t_s: float | None = None,
    wall_s: float | None = None,
    planner: str | None = None,
) -> dict:
    """:func:`metrics_record` of a mission-like object at its end.

    ``mission`` is a :class:`auvsim.mission.loop.Mission` or the env's ``SteppedMission``: it
    has ``cfg``, ``plans``, ``trajectory`` (the list of flown ``Trajectory`` pieces),
    ``threats``, ``vehicle`` (``t_s``, ``energy_j``), ``world`` and ``onboard``; any of the
    last five may be missing on a run stopped while it was being built.
    """
    from auvsim.vehicle.trajectory import Trajectory

    cfg = mission.cfg
    pieces = [p for p in getattr(mission, "trajectory", None) or [] if len(p.t_s)]
    trajectory = Trajectory.concatenate(pieces) if pieces else None
    vehicle = getattr(mission, "vehicle", None)
    onboard = getattr(mission, "onboard", None)
    if planner is None:
        planner = planner_label(cfg, getattr(onboard, "planner", None))
    return metrics_record(
        cfg,
        ending=ending,
        plans=list(getattr(mission, "plans", None) or []),
        trajectory=trajectory,
        threats=getattr(mission, "threats", None),
        energy_j=float(vehicle.energy_j) if vehicle is not None else 0.0,
        end_t_s=float(vehicle.t_s) if vehicle is not None else 0.0,
        failure=failure,
        arrival_t_s=arrival_t_s,
        wall_s=wall_s,
        planner=planner,
        world=getattr(mission, "world", None),
    )
