"""The onboard extension points: a forecast provider and a path planner (paper Fig. 1).

The mission loop (``auvsim.mission.loop``) talks to the onboard algorithms only through these two
small protocols, so either can be replaced by a stub in a test or by a user's own
implementation (``planner._target_=my_pkg.MyPlanner``, see the README's "Bring your own
planner"):

* :class:`ForecastProvider`: the tracks at time ``t`` -> :class:`ForecastMaps` M_1..M_N
  (Kalman N-step prediction for FCP, Eq. 20-24; the static snapshot for SCP/SEP);
* :class:`PathPlanner`: a :class:`PlanRequest` (start, departure time, forecast, chart, and
  for a re-plan the warm start of Eq. 34) -> :class:`PlanResult`.

Both are structural (``typing.Protocol``): any object with the right method fits, no base
class needed. Units: SI, ENU frame (x east, y north), headings counter-clockwise from east.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # annotations only: this module imports nothing heavier than numpy
    from planner.forecast.maps import ForecastMaps
    from planner.path.evaluate import SegmentChecker
    from planner.tracking.tracks import Track

__all__ = ["ForecastProvider", "PathPlanner", "PlanRequest", "PlanResult"]


@runtime_checkable
class ForecastProvider(Protocol):
    """Tracks -> the forecast maps a planner plans against (paper Sec. 4.2)."""

    def __call__(
        self, obstacle_tracks: Sequence[Track], vortex_tracks: Sequence[Track], t_s: float
    ) -> ForecastMaps:
        """Maps starting at ``t_s`` [s] from the obstacle and vortex tracks of the trackers."""
        ...


@dataclass(frozen=True)
class PlanRequest:
    """Everything a plan needs (paper Fig. 4: the inputs of the DE planner).

    Attributes:
        start_xy: (2,) departure point A [m]: the vehicle's position at a re-plan.
        goal_xy: (2,) goal B [m].
        t_start_s: mission time of departure [s]; selects the forecast maps (Eq. 28).
        forecast: the maps M_1..M_N to plan on.
        chart: static obstacles (land grown by the safety margin), or None.
        bounds: mission region ((xmin, ymin), (xmax, ymax)) [m].
        warm_start: (population (P, 2r), costs (P,)) of the previous plan, for Eq. 34; None
            at departure.
        seed_control_points: (k, r, 2) control points [m] worth trying first (the rest of
            the path being flown), or None.
        start_heading_rad: heading the path must leave along (a re-plan in flight), or None.
        lead_in_m: distance [m] of the fixed first control point along ``start_heading_rad``.
    """

    start_xy: np.ndarray
    goal_xy: np.ndarray
    t_start_s: float
    forecast: ForecastMaps
    chart: SegmentChecker | None
    bounds: tuple[tuple[float, float], tuple[float, float]]
    warm_start: tuple[np.ndarray, np.ndarray] | None = None
    seed_control_points: np.ndarray | None = None
    start_heading_rad: float | None = None
    lead_in_m: float = 15.0


@runtime_checkable
class PathPlanner(Protocol):
    """A :class:`PlanRequest` -> :class:`PlanResult`.

    The result's ``path`` (n, 2) [m] runs from ``start_xy`` to ``goal_xy``;
    ``expected_time_s`` is the travel time under the planner's own model (``inf`` and
    ``feasible=False`` when it found nothing). ``population``/``costs`` are handed back as
    the next request's ``warm_start``; a planner without a population may return empty
    arrays.
    """

    def plan(self, request: PlanRequest) -> PlanResult: ...


@dataclass
class PlanResult:
    """Outcome of a plan (:func:`planner.planners.plan_path`, or any :class:`PathPlanner`).

    Attributes:
        path: (n, 2) planned path [m], start to goal (arc-length samples of the spline).
        control_points: (r, 2) free control points of the best individual [m].
        expected_time_s: travel time under the planner's own model [s]; inf if infeasible.
        feasible: whether the best path satisfies every constraint.
        population: (P, 2r) final DE population (for a warm start, Eq. 34).
        costs: (P,) its penalised costs (for a warm start's ranking).
        cpu_s: CPU time of the plan [s] (process time).
        n_evaluations: paths evaluated.
        message: one line for logs; says why when no feasible path was found.
        violation_m: the best path's violation in metres (0 when feasible).
        min_radius_m: the best path's tightest turning radius [m].
        history: (G + 1,) best penalised cost per generation.
        stages: the testbed optimiser's stage report (``lattice_time_s``: the global route's
            time on the lattice model [s], ``lattice_nodes``: nodes it settled,
            ``de_best_s``: the DE stage's best penalised cost [s], ``polish_iterations``);
            empty for the paper optimiser.
    """

    path: np.ndarray
    control_points: np.ndarray
    expected_time_s: float
    feasible: bool
    population: np.ndarray
    costs: np.ndarray
    cpu_s: float
    n_evaluations: int
    message: str
    violation_m: float = 0.0
    min_radius_m: float = np.inf
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stages: dict = field(default_factory=dict)
