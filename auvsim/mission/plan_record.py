"""What a run keeps for its figures: every plan, the emergencies, and the truth it flew through.

A run directory's ``metrics.json`` and ``trajectory.csv`` say how the mission went; the two
files written here say what the vehicle knew and what was really there, so that
``python -m auvsim.figures RUN_DIR`` can draw the run's map and timeline from the directory
alone (nothing is simulated again):

* ``plans.json``: one entry per plan (departure first), with its start time [s] and position
  [m], trigger, feasibility, expected travel time [s] (Algorithm 1 on the plan's own forecast),
  planning CPU [s], the planned path (n, 2) [m] and a summary of the forecast it was planned
  on: the onboard vortex and obstacle tracks predicted to the plan time (Eq. 20-24, one CV
  step from each track's last scan) with their position covariances (2-sigma ellipses are
  drawn from them), and the forecast's no-fly disks in force at the plan time (Eq. 8);
  plus every emergency manoeuvre (time, position, obstacle, the evasive run);
* ``truth.json``: the true vortex states ``[x, y, vx, vy, Γ, δ]`` (T, V, 6) and obstacle
  states ``[x, y, vx, vy]`` (T, K, 4) every :data:`TRUTH_SAMPLE_S` from departure to the end of
  the run, the obstacle radii (K,), and the true current at departure on a regular grid
  (the whole current, every part summed; land cells included, the figure masks them).

Both files are written atomically (a temporary file, flushed, renamed) like the run's others.
Numbers are rounded to what a figure can show (1 mm, 1 µm/s), which keeps the luxi files at a
few hundred kB.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvsim.mission.metrics import finite_or_none
from auvsim.mission.outputs import atomic_write
from planner.forecast.providers import predict_tracks

__all__ = [
    "CURRENT_GRID_CELLS",
    "PLAN_FILES",
    "TRUTH_SAMPLE_S",
    "PlanRecord",
    "departure_current_grid",
    "truth_record",
    "write_plan_files",
]

#: The files this module writes into a run directory.
PLAN_FILES = ("plans.json", "truth.json")
#: Spacing [s] of the saved truth states (the obstacles move < 0.2 m in it).
TRUTH_SAMPLE_S = 2.0
#: Cells along the longer side of the saved departure-current grid.
CURRENT_GRID_CELLS = 48


def _rounded(a, decimals: int = 3) -> list:
    """A float array as nested lists rounded to ``decimals`` places."""
    return np.round(np.asarray(a, float), decimals).tolist()


def _track_rows(tracks: Sequence, t_s: float) -> list[dict]:
    """Tracks predicted to ``t_s`` -> [{id, confirmed, x (n,), position_cov (2, 2)}]."""
    if not tracks:
        return []
    x, P = predict_tracks(tracks, t_s)
    return [
        {
            "id": int(tr.id),
            "confirmed": bool(tr.confirmed),
            "x": _rounded(x[i], 6),
            "position_cov": _rounded(P[i, :2, :2], 6),
        }
        for i, tr in enumerate(tracks)
    ]


@dataclass
class PlanRecord:
    """Every plan and emergency manoeuvre of one mission, in the order they happened."""

    plans: list[dict] = field(default_factory=list)
    emergencies: list[dict] = field(default_factory=list)

    def add_plan(
        self,
        t_s: float,
        start_xy: np.ndarray,
        result,
        trigger: str,
        forecast,
        vortex_tracks: Sequence,
        obstacle_tracks: Sequence,
    ) -> None:
        """One plan: ``result`` a :class:`planner.planners.PlanResult`, ``forecast`` the
        :class:`planner.forecast.maps.ForecastMaps` it was planned on, the tracks the onboard
        trackers held at ``t_s`` [s]."""
        if forecast is not None:
            centres, radii = forecast.no_fly_at(t_s)
            kind = str(forecast.kind)
        else:
            centres, radii, kind = np.zeros((0, 2)), np.zeros(0), "none"
        self.plans.append(
            {
                "index": len(self.plans),
                "t_s": float(t_s),
                "start_xy": _rounded(start_xy),
                "trigger": str(trigger),
                "feasible": bool(result.feasible),
                "expected_time_s": finite_or_none(result.expected_time_s),
                "cpu_s": float(result.cpu_s),
                "path": _rounded(result.path) if result.feasible else [],
                "forecast": {
                    "kind": kind,
                    "vortex_tracks": _track_rows(vortex_tracks, t_s),
                    "obstacle_tracks": _track_rows(obstacle_tracks, t_s),
                    "no_fly_xy": _rounded(centres),
                    "no_fly_radius_m": _rounded(radii),
                },
            }
        )

    def add_emergency(
        self, t_s: float, xy: np.ndarray, obstacle: int, evasive_path: np.ndarray
    ) -> None:
        """An emergency manoeuvre begun at ``t_s`` [s] at ``xy`` [m] away from true obstacle
        ``obstacle``, flying ``evasive_path`` (n, 2) [m]."""
        self.emergencies.append(
            {
                "t_s": float(t_s),
                "xy": _rounded(xy),
                "obstacle": int(obstacle),
                "path": _rounded(evasive_path),
            }
        )

    def to_dict(self) -> dict:
        return {"plans": self.plans, "emergencies": self.emergencies}


def departure_current_grid(world, t_s: float = 0.0, cells: int = CURRENT_GRID_CELLS) -> dict:
    """The true current at ``t_s`` on a regular grid of cell centres over the region.

    Returns ``{"t_s", "x_m" (nx,), "y_m" (ny,), "u_mps" (ny, nx), "v_mps" (ny, nx)}``: row
    ``i`` is ``y_m[i]`` (south first), as ``matplotlib``'s ``quiver``/``streamplot`` take it.
    """
    (x0, y0), (x1, y1) = world.chart.bounds
    step = max(x1 - x0, y1 - y0) / cells
    xs = x0 + (np.arange(max(1, round((x1 - x0) / step))) + 0.5) * step
    ys = y0 + (np.arange(max(1, round((y1 - y0) / step))) + 0.5) * step
    gx, gy = np.meshgrid(xs, ys)
    uv = np.asarray(world.current.velocity(np.column_stack((gx.ravel(), gy.ravel())), t_s))
    uv = uv.reshape(len(ys), len(xs), 2)
    return {
        "t_s": float(t_s),
        "x_m": _rounded(xs),
        "y_m": _rounded(ys),
        "u_mps": _rounded(uv[..., 0], 6),
        "v_mps": _rounded(uv[..., 1], 6),
    }


def truth_record(world, end_t_s: float) -> dict:
    """The true vortices and obstacles every :data:`TRUTH_SAMPLE_S` over ``[0, end_t_s]``
    (the last sample at or after the end) and the current at departure."""
    n = max(1, math.ceil(max(float(end_t_s), 0.0) / TRUTH_SAMPLE_S)) + 1
    times = np.arange(n) * TRUTH_SAMPLE_S
    vortices = np.array([world.vortex_states(t) for t in times]).reshape(n, -1, 6)
    obstacles = world.obstacle_states_many(times)
    return {
        "times_s": _rounded(times),
        "vortices": _rounded(vortices, 4),
        "obstacles": _rounded(obstacles, 4),
        "obstacle_radii_m": _rounded(world.obstacle_radii),
        "current_at_departure": departure_current_grid(world, 0.0),
    }


def write_plan_files(mission, run_dir: Path) -> None:
    """``plans.json`` and ``truth.json`` of a finished (or stopped) mission into ``run_dir``."""
    record: PlanRecord = mission.plan_record
    atomic_write(Path(run_dir) / "plans.json", json.dumps(record.to_dict()) + "\n")
    truth = truth_record(mission.world, float(mission.vehicle.t_s))
    atomic_write(Path(run_dir) / "truth.json", json.dumps(truth) + "\n")
