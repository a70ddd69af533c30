"""Where a recording keeps things: the timeline's name and the entity path of everything drawn.

Writing (:mod:`~auvsim.recording.recorder`), the layout (:mod:`~auvsim.recording.style`)
and reading back (:mod:`~auvsim.recording.reading`) all name entities through
:data:`ENTITY_PATHS`, so a path is spelled in one place only. Nothing here imports Rerun.

What is logged where (the keys of :data:`ENTITY_PATHS`):

* static (``log_setup``): the chart as an RGB image placed in world metres by a
  ``Transform3D`` (translation = chart origin, scale = cell size) plus the coastline as line
  strips (the 0.5 contour of the water mask), the region outline, start and goal;
* ``world/current/truth``: the true current as arrows on a grid (Eq. 10-11); arrow
  length is speed times a display scale (seconds) fixed by the first field logged, and
  the grid origins are logged only when they change (latest-at joins them to later rows);
* ``plan/{i}/forecast/current`` and ``plan/{i}/forecast/no_fly``: forecast maps M_1..M_N
  (Section 3.2-3.3) of plan ``i``, each at its own map time ``t_j = t_0 + j T_s``, so
  scrubbing the timeline shows the map in force (Eq. 28); a newer plan's forecast clears
  the older ones from its start time on;
* ``world/vortices/*``: true vortex centres and the estimates with 2-sigma covariance
  ellipses (the Kalman filter of Eq. 25);
* ``world/obstacles/*``: true obstacle disks, tracks with 2-sigma ellipses, no-fly circles
  (radius already including R_eta of Eq. 8);
* ``plan/{i}/path``: every planned path, one entity per plan (they stay visible);
* ``vehicle/trajectory`` (one 2-D point per 10 Hz row, shown from mission start to the
  time cursor via a per-entity visible time range in the blueprint), ``vehicle/pose``
  (an arrow along the heading at the last row);
* ``metrics/*`` scalars and the ``events`` text log.

Frames and the north-up map: data are stored in the ENU world frame (x east, y north,
metres), so what :func:`~auvsim.recording.reading.read_trajectory` returns is what was
logged. Rerun draws 2-D views with y pointing *down* (rerun-io/rerun#1387 is still open),
so each spatial root (:data:`SPATIAL_ROOTS`: ``world``, ``plan``, ``vehicle``) carries a
static ``Transform3D(scale=(1, -1, 1))`` that mirrors the display to north-up. If a viewer
ignored that mirror the map would only appear upside down; the data stay correct.
"""

from __future__ import annotations

from collections.abc import Sequence

#: Name of the simulated-time timeline (a duration timeline; values in seconds).
TIMELINE = "sim_time"

#: Every entity the recorder writes; ``{i}`` is the plan index.
ENTITY_PATHS: dict[str, str] = {
    "chart_image": "world/chart/image",
    "chart_coast": "world/chart/coast",
    "region": "world/region",
    "start": "world/start",
    "goal": "world/goal",
    "start_label": "world/labels/start",
    "goal_label": "world/labels/goal",
    "current_truth": "world/current/truth",
    "vortices_truth": "world/vortices/truth",
    "vortices_estimate": "world/vortices/estimate",
    "vortices_estimate_cov": "world/vortices/estimate_cov",
    "obstacles_truth": "world/obstacles/truth",
    "obstacles_tracks": "world/obstacles/tracks",
    "obstacles_track_cov": "world/obstacles/track_cov",
    "obstacles_no_fly": "world/obstacles/no_fly",
    "plan_path": "plan/{i}/path",
    "forecast_current": "plan/{i}/forecast/current",
    "forecast_no_fly": "plan/{i}/forecast/no_fly",
    "forecast_vortices": "plan/{i}/forecast/vortices",
    "forecast_vortex_cov": "plan/{i}/forecast/vortex_cov",
    "forecast_obstacles": "plan/{i}/forecast/obstacles",
    "forecast_obstacle_cov": "plan/{i}/forecast/obstacle_cov",
    "forecast_note": "plan/{i}/forecast/note",
    "trajectory": "vehicle/trajectory",
    "pose": "vehicle/pose",
    "speed": "metrics/speed_mps",
    "cross_track": "metrics/cross_track_m",
    "energy": "metrics/energy_j",
    "planning_cpu": "metrics/planning_cpu_s",
    "planning_cpu_bars": "metrics/planning_cpu_per_plan_s",
    "plan_expected_time": "metrics/plan_expected_time_s",
    "events": "events",
}

#: The entities of one plan's forecast (cleared together when a newer plan replaces it).
FORECAST_KEYS = (
    "forecast_current",
    "forecast_no_fly",
    "forecast_vortices",
    "forecast_vortex_cov",
    "forecast_obstacles",
    "forecast_obstacle_cov",
    "forecast_note",
)

#: Spatial roots that get the north-up mirror (and that the map view shows).
SPATIAL_ROOTS = ("world", "plan", "vehicle")

#: A rectangle ``((xmin, ymin), (xmax, ymax))`` in world metres, as ``Chart.bounds``.
Bounds = tuple[tuple[float, float], tuple[float, float]]


def path_for(key: str, i: int | None = None) -> str:
    """The entity path of ``key`` in :data:`ENTITY_PATHS`, with plan index ``i`` filled in."""
    p = ENTITY_PATHS[key]
    return p.format(i=i) if i is not None else p


def plan_indices(paths: Sequence[str] | set[str]) -> list[int]:
    """Plan indices ``i`` of the ``plan/{i}/path`` entities among ``paths``, sorted."""
    out = []
    for p in paths:
        parts = p.strip("/").split("/")
        if len(parts) == 3 and parts[0] == "plan" and parts[2] == "path" and parts[1].isdigit():
            out.append(int(parts[1]))
    return sorted(out)
