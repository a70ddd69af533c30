"""Re-planning in flight (paper Sec. 4.1, Eq. 34-35): when it is due, what it is asked, and
whether carrying on is better. One implementation for the mission loop
(:class:`auvsim.mission.loop.Mission`) and the stepped loop of the Gymnasium environment
(:class:`auvsim.envs.loop.SteppedMission`).

* :class:`ReplanRule`: each tick, is a re-plan due? ``interval`` mode: every
  ``replan.interval_s``; ``trigger`` mode: the trace of a reachable track's predicted position
  covariance exceeds S (Eq. 35, :func:`trace_trigger`), or the path ahead leaves the sensed
  water / the plan is old (:class:`auvsim.onboard.resense.ResenseTrigger`, issue 11). Never more
  than
  ``replan.max_replans``, and not in the last ``replan.min_remaining_s`` of the plan.
* :class:`PathRest`: a path with its arc length, and the part still ahead of a progress along
  it (the rest flown by "carrying on", and control points spread over it to seed a re-plan).
* :func:`replan_request`: the :class:`planner.interfaces.PlanRequest` of a (re-)plan: from
  the hull's position, warm-started from the previous population (Eq. 34) and, in flight,
  leaving along the current heading (a fixed first control point ``LEAD_IN_M`` ahead: the hull
  cannot turn on the spot) and seeded with the rest of the path being flown.
* :func:`keep_if_no_slower`: on the new forecast, the rest of the current plan (if it still
  ends at the goal) replaces the new plan when it is at least as fast (trigger ``…:kept``),
  so a re-plan never makes the expected arrival later;
* :func:`plan_from_here`: the three in a row, with the onboard forecast and planner.

Units: SI (metres, seconds); positions (2,) and paths (n, 2) in the ENU mission frame.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from planner.forecast.providers import replan_trigger
from planner.interfaces import PlanRequest
from planner.path.evaluate import path_travel_times

__all__ = [
    "GOAL_MATCH_M",
    "LEAD_IN_M",
    "MIN_REMAINING_PATH_M",
    "PathRest",
    "ReplanRule",
    "keep_if_no_slower",
    "plan_from_here",
    "replan_request",
    "trace_trigger",
]

LEAD_IN_M = 15.0  # a re-plan's fixed first control point, this far ahead on the heading [m]
#: A remaining path shorter than this [m] is finished: nothing is left to carry on with.
MIN_REMAINING_PATH_M = 1.0
#: The rest of a path ends at the goal (so it is a plan, not an evasive run) within this [m].
GOAL_MATCH_M = 1e-6


class PathRest:
    """A path (n, 2) [m] and its cumulative arc length s (n,) [m], cut at a progress."""

    def __init__(self, path_xy: np.ndarray) -> None:
        self.path = np.asarray(path_xy, dtype=float)
        self.s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(self.path, axis=0).T))))
        self.length_m = float(self.s[-1])

    def _at(self, q: np.ndarray) -> np.ndarray:
        return np.column_stack((np.interp(q, self.s, self.path[:, 0]),
                                np.interp(q, self.s, self.path[:, 1])))  # fmt: skip

    def point_at(self, s_m: float) -> np.ndarray:
        """The point at arc length ``s_m`` (clamped to the ends) -> (2,) [m]."""
        return self._at(np.array([min(max(s_m, 0.0), self.length_m)]))[0]

    def rest(self, progress_m: float, from_xy: np.ndarray) -> np.ndarray | None:
        """The path beyond ``progress_m``, starting at ``from_xy`` -> (m, 2), or None when less
        than ``MIN_REMAINING_PATH_M`` is left."""
        s0 = min(progress_m, self.length_m)
        if self.length_m - s0 < MIN_REMAINING_PATH_M:
            return None
        # The vertices beyond s0 as they are (interpolating at the knots gives them exactly),
        # after the vehicle's position: the mission asks for this every tick.
        k0 = int(np.searchsorted(self.s, s0, side="right"))
        out = np.empty((self.path.shape[0] - k0 + 1, 2))
        out[0] = from_xy
        out[1:] = self.path[k0:]
        return out

    def control_points(self, progress_m: float, skip_m: float, r: int) -> np.ndarray:
        """``r`` points spread evenly over the path beyond progress + ``skip_m`` -> (1, r, 2)."""
        s0 = min(progress_m + skip_m, self.length_m)
        q = s0 + (self.length_m - s0) * np.arange(1, r + 1) / (r + 1)
        return self._at(q)[None]


def trace_trigger(t_s: float, xy: np.ndarray, track_sets, threshold_m2: float) -> bool:
    """Eq. 35 on the tracks that re-sensing can correct.

    ``track_sets``: ``(tracks, sensor range [m])`` pairs. trace P(t|k) of the position block
    of each track, predicted to ``t_s``, is compared with S = ``threshold_m2``. Only tracks
    whose predicted position lies within their sensor's range of the vehicle (``xy``) count:
    re-sensing cannot shrink the covariance of a target out of reach, so triggering on it
    would re-plan every sensing period without new information.
    """
    for tracks, reach in track_sets:
        if not tracks:
            continue
        near = [tr for tr in tracks if np.hypot(*(tr.position - xy)) <= reach]
        if near and replan_trigger(near, t_s, threshold_m2):
            return True
    return False


class ReplanRule:
    """Whether a re-plan is due (module docstring).

    Args:
        mode: "none" | "interval" | "trigger" (``mission.replan.mode`` with "auto" resolved).
        replan: the ``mission.replan`` settings (``max_replans``, ``min_remaining_s``,
            ``interval_s``, ``trigger_trace_m2``).
        resense: the unexplored-water / old-plan trigger.
        sonar_range_m, hadcp_range_m: the reach of the sensors that correct obstacle and
            vortex tracks [m].
    """

    def __init__(self, mode: str, replan, resense, sonar_range_m: float, hadcp_range_m: float):
        self.mode = mode
        self.replan = replan
        self.resense = resense
        self.sonar_range_m = float(sonar_range_m)
        self.hadcp_range_m = float(hadcp_range_m)

    def due(
        self,
        t_s: float,
        *,
        n_replans: int,
        last_plan_t_s: float,
        expected_arrival_s: float,
        rest,
        xy: np.ndarray,
        obstacle_tracks,
        vortex_tracks,
        coverage,
    ) -> bool:
        """A re-plan is due at ``t_s`` [s]; ``rest()`` gives the path ahead (or None), asked
        only when the re-sensing rule needs it."""
        rp = self.replan
        if self.mode == "none" or n_replans >= rp.max_replans:
            return False
        if expected_arrival_s - t_s < rp.min_remaining_s:
            return False  # nearly there: a re-plan cannot gain, and a late turn can lose much
        if self.mode == "interval":
            return t_s - last_plan_t_s >= rp.interval_s
        resense = self.resense
        if resense.enabled and resense.due(t_s, last_plan_t_s, rest, coverage):
            return True
        pairs = ((obstacle_tracks, self.sonar_range_m), (vortex_tracks, self.hadcp_range_m))
        return trace_trigger(t_s, xy, pairs, float(rp.trigger_trace_m2))


def replan_request(
    *,
    xy: np.ndarray,
    goal_xy: np.ndarray,
    t_s: float,
    forecast,
    planning_chart,
    raw_chart,
    last_plan,
    heading_rad: float | None,
    seed_control_points: np.ndarray | None,
) -> PlanRequest:
    """The request of a plan from ``xy`` at ``t_s`` (module docstring).

    ``planning_chart`` is the chart grown by the safety margin; after an evasive manoeuvre the
    hull may be inside that margin, and then the raw chart is planned on. ``heading_rad`` and
    ``seed_control_points`` are None at departure; ``last_plan`` the previous
    :class:`~planner.planners.PlanResult` (its population warm-starts this one, Eq. 34).
    """
    chart = planning_chart if bool(planning_chart.is_free(xy)) else raw_chart
    warm = None
    if last_plan is not None and last_plan.population is not None:
        warm = (last_plan.population, last_plan.costs)
    return PlanRequest(
        start_xy=xy,
        goal_xy=goal_xy,
        t_start_s=t_s,
        forecast=forecast,
        chart=chart,
        bounds=raw_chart.bounds,
        warm_start=warm,  # Eq. 34
        seed_control_points=seed_control_points,
        start_heading_rad=heading_rad,
        lead_in_m=LEAD_IN_M,
    )


def keep_if_no_slower(result, trigger: str, rest, request: PlanRequest, evaluator):
    """``(result, trigger)``: the rest of the current plan instead of ``result`` when it still
    ends at the goal and, on the request's forecast, is no slower (trigger ``…:kept``)."""
    if rest is None or np.hypot(*(rest[-1] - request.goal_xy)) >= GOAL_MATCH_M:
        return result, trigger
    t_rest = float(
        path_travel_times(rest[None], request.t_start_s, request.forecast, request.chart,
                          evaluator)[0]
    )  # fmt: skip
    if math.isfinite(t_rest) and t_rest <= result.expected_time_s:
        return replace(result, feasible=True, expected_time_s=t_rest, path=rest), f"{trigger}:kept"
    return result, trigger


def plan_from_here(
    onboard,
    *,
    raw_chart,
    goal_xy: np.ndarray,
    t_s: float,
    xy: np.ndarray,
    trigger: str,
    last_plan,
    heading_rad: float | None = None,
    seed_control_points: np.ndarray | None = None,
    rest: np.ndarray | None = None,
):
    """Forecast from the onboard tracks, plan, and keep ``rest`` when no slower.

    ``onboard`` (:class:`auvsim.onboard.builder.Onboard`) gives the trackers, the forecast provider,
    the path planner, the planning chart and the evaluator. In flight, ``heading_rad``, the
    seed and the ``rest`` of the path being flown are given; at departure they are None.
    Returns ``(result, trigger, forecast)``; a kept rest's trigger ends in ``:kept``.
    """
    forecast = onboard.forecast(onboard.obstacle_tracker.tracks, onboard.vortex_tracker.tracks, t_s)
    request = replan_request(
        xy=xy, goal_xy=goal_xy, t_s=t_s, forecast=forecast, planning_chart=onboard.planning_chart,
        raw_chart=raw_chart, last_plan=last_plan, heading_rad=heading_rad,
        seed_control_points=seed_control_points,
    )  # fmt: skip
    result = onboard.planner.plan(request)
    if heading_rad is not None:
        result, trigger = keep_if_no_slower(result, trigger, rest, request, onboard.evaluator)
    return result, trigger, forecast
