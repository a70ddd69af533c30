"""The planner modes of the paper: OCIP, SCP/SEP and FCP/FEP (Section 5.1-5.2; Fig. 4).

All three are the same DE-over-B-splines planner (:func:`plan_path`); they differ only in the
model of the environment the paths are evaluated on:

* ``ocip`` (ocean-current-ignored planner): ``plan_path(..., ignore_current=True)``. The
  current is taken as zero in the evaluation; the chart and the moving no-fly disks of the
  maps it is given are still respected.
* ``scp`` (static-current planner; ``sep`` when obstacles are present, "static environment
  planner"): the caller passes a *frozen snapshot* of the environment as sensed at
  departure (``planner.forecast``'s static maps: the current field and the obstacles held
  at their sensed state).
* ``fcp`` (forecast-current planner; ``fep``, "forecast environment planner"): the caller
  passes the Kalman forecast maps M_1..M_N.

So :func:`plan_path` is mode-agnostic: the mode is the caller's choice of
:class:`~planner.forecast.maps.ForecastMaps` plus the ``ignore_current`` flag
(:func:`ignores_current` tells which). The expected time it reports is the travel time
under that mode's own model (as Table 2's "expected time cost").

Infeasible individuals. The paper's cost (Eq. 31) is J = inf for a path with any infeasible
segment, and ``planner.optimizer=paper`` uses exactly that (``paper_infeasible="inf"``). The
testbed optimiser (and the paper optimiser with ``paper_infeasible="graded"``) uses feasibility
rules (Deb 2000) through one scalar cost instead: a feasible path costs its travel time J [s];
an infeasible one costs ``infeasible_offset_s`` plus its violation, the metres of path in
violation (segments crossing land or a no-fly disk, or facing a current the vehicle cannot
beat; :attr:`PathEvaluation.violation_m`) plus ``R_min`` times the excess turning beyond the
minimum turning radius [rad] (so both are in metres). Hence any feasible path beats any
infeasible one, and infeasible paths are ranked by how much of them is infeasible, which gives
DE a gradient out of the infeasible region when most of the first population is infeasible
(with J = inf an infeasible parent is only ever replaced by a feasible trial, Eq. 15). The
returned ``expected_time_s`` of an infeasible best path is ``inf`` and ``feasible`` is False.

Kinematic constraint (Eq. 5, R_min = 15 m for the TH-B050R): *enforced*, as a constraint of
the feasibility rules: a path whose spline curvature exceeds 1/R_min anywhere (at the dense
samples) is infeasible (``enforce_turn_radius=False`` turns it off). The guidance also caps
the yaw rate at U/R_min, so the constraint keeps planned paths flyable.

The first generation. The paper initialises at random (Sec. 3.1.2) and a re-plan reuses the
best ⌊λn⌋ of the previous population (Eq. 34); that is ``paper_init="random"``, the paper
optimiser's default. The testbed optimiser (and ``paper_init="seeded"``) also seeds the
straight start-goal individual (``seed_straight_line``), and, when the straight line crosses
the chart's land, one along the shortest route through water (``seed_chart_route``,
:mod:`planner.chart.geodesic`), and on a re-plan the rest of the path being flown. The
straight line is the optimum in still water and in uniform current (Zermelo) and is harmless
otherwise: DE's greedy selection only keeps it while nothing better is found.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from planner.chart.geodesic import route_seeds
from planner.currents.fields import ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.interfaces import PlanResult
from planner.path.evaluate import SegmentChecker, evaluate_paths
from planner.path.spline import (
    chromosome_to_control_points,
    control_points_to_chromosome,
    sample_paths,
    straight_line_control_points,
)
from planner.search.de import differential_evolution, warm_start_population
from planner.search.testbed import testbed_search
from planner.settings import (
    OPTIMIZERS,
    PLANNER_ALIASES,
    PLANNER_NAMES,
    PlannerSettings,
)

__all__ = [
    "OPTIMIZERS",
    "PLANNER_ALIASES",
    "PLANNER_NAMES",
    "PlanResult",
    "PlannerSettings",
    "canonical_planner",
    "chromosome_bounds",
    "ignores_current",
    "make_objective",
    "plan_path",
]


def canonical_planner(name: str) -> str:
    """``"ocip" | "scp" | "fcp"`` for a planner name or alias (case-insensitive)."""
    key = str(name).strip().lower()
    key = PLANNER_ALIASES.get(key, key)
    if key not in PLANNER_NAMES:
        accepted = ", ".join(PLANNER_NAMES + tuple(PLANNER_ALIASES))
        raise ValueError(f"unknown planner {name!r}; accepted names: {accepted}")
    return key


def ignores_current(name: str) -> bool:
    """True for the mode whose evaluation ignores the current (OCIP)."""
    return canonical_planner(name) == "ocip"


def chromosome_bounds(bounds, r: int) -> tuple[np.ndarray, np.ndarray]:
    """Gene bounds (2r,) in the Eq. 12 layout from the region ((xmin, ymin), (xmax, ymax))."""
    b = np.asarray(bounds, dtype=float)
    if b.shape != (2, 2) or not np.all(np.isfinite(b)) or not np.all(b[0] < b[1]):
        raise ValueError(
            f"bounds must be ((xmin, ymin), (xmax, ymax)) with min < max; got {bounds}"
        )
    lower = np.concatenate((np.full(r, b[0, 0]), np.full(r, b[0, 1])))
    upper = np.concatenate((np.full(r, b[1, 0]), np.full(r, b[1, 1])))
    return lower, upper


def make_objective(
    start_xy,
    goal_xy,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None,
    settings: PlannerSettings,
    lead_point=None,
    infeasible: str = "graded",
):
    """The DE cost (P, 2r) -> (P,) [s] of :func:`plan_path`.

    ``infeasible``: ``"graded"`` (feasibility rules: ``infeasible_offset_s`` + violation [m])
    or ``"inf"`` (Eq. 31: J = inf for an infeasible path). ``lead_point`` (2,), if given, is a
    fixed first control point after the start: the clamped B-spline then leaves the start
    towards it (a heading constraint at the start).

    Returns ``(objective, detail)`` where ``detail(chromosomes)`` gives the sampled paths and
    the evaluation, for reporting the chosen individual.
    """
    lead = None if lead_point is None else np.asarray(lead_point, dtype=float).reshape(1, 1, 2)

    def detail(chromosomes: np.ndarray):
        cps = chromosome_to_control_points(np.atleast_2d(chromosomes))
        if lead is not None:
            cps = np.concatenate((np.broadcast_to(lead, (cps.shape[0], 1, 2)), cps), axis=1)
        sp = sample_paths(
            start_xy,
            goal_xy,
            cps,
            n_samples=settings.n_path_samples,
            degree=settings.spline_degree,
            oversampling=settings.oversampling,
            r_min_m=settings.r_min_m,
        )
        ev = evaluate_paths(sp.points, t_start_s, forecast, chart, settings.evaluator)
        violation = ev.violation_m
        if settings.enforce_turn_radius:
            violation = violation + settings.r_min_m * sp.excess_turn_rad
        return sp, ev, violation

    def objective(chromosomes: np.ndarray) -> np.ndarray:
        _, ev, violation = detail(chromosomes)
        penalty = np.inf if infeasible == "inf" else settings.infeasible_offset_s + violation
        return np.where(violation > 0, penalty, ev.time_s)

    return objective, detail


def plan_path(
    start_xy,
    goal_xy,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None,
    bounds,
    settings: PlannerSettings,
    rng: np.random.Generator,
    warm_start: tuple[np.ndarray, np.ndarray] | None = None,
    ignore_current: bool = False,
    seed_control_points: np.ndarray | None = None,
    start_heading_rad: float | None = None,
    lead_in_m: float = 15.0,
) -> PlanResult:
    """Plan a minimum-time path with DE over B-splines on the forecast maps (Fig. 4).

    Args:
        start_xy: (2,) start A [m] (the vehicle's position when re-planning).
        goal_xy: (2,) goal B [m].
        t_start_s: absolute mission time of departure from A [s] (selects the maps, Eq. 28).
        forecast: the maps to plan on (the mode: Kalman forecast for FCP, static snapshot for
            SCP; any for OCIP).
        chart: static obstacles (land, cages) or None.
        bounds: mission region ((xmin, ymin), (xmax, ymax)) [m]: the genes' bounds.
        settings: :class:`PlannerSettings`.
        rng: DE's random stream.
        warm_start: (population, costs) of a previous plan: its best ⌊λn⌋ individuals seed
            the first generation (Eq. 34).
        ignore_current: evaluate with zero current (OCIP).
        seed_control_points: optional (k, r, 2) control points put into the first generation
            (after the warm start, before the random individuals), e.g. the rest of the path
            being flown, so a re-plan can never do worse than carrying on as planned. The
            paper optimiser ignores them unless ``settings.paper_init == "seeded"``.
        start_heading_rad: the vehicle's heading at the start (a re-plan in flight): the path
            must leave along it. Implemented as a fixed control point ``lead_in_m`` ahead of
            the start, so the turning-radius check covers the turn from the current heading.

    Returns:
        :class:`PlanResult`; a plan without a feasible path has ``feasible=False``,
        ``expected_time_s=inf`` and a message saying why (no exception).
    """
    cpu0 = time.process_time()
    a = np.asarray(start_xy, dtype=float).reshape(-1)
    b = np.asarray(goal_xy, dtype=float).reshape(-1)
    if (
        a.shape != (2,)
        or b.shape != (2,)
        or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)))
    ):
        raise ValueError(
            f"start_xy and goal_xy must be finite (2,) points; got {start_xy}, {goal_xy}"
        )
    if not np.isfinite(t_start_s):
        raise ValueError(f"t_start_s must be finite; got {t_start_s}")
    r = int(settings.de.control_points)
    lower, upper = chromosome_bounds(bounds, r)
    if ignore_current:
        forecast = replace(forecast, current=ZeroCurrent(), kind=f"{forecast.kind}+no-current")
    lead_point = None
    if start_heading_rad is not None:
        h = np.array([np.cos(start_heading_rad), np.sin(start_heading_rad)])
        lead_point = a + float(lead_in_m) * h
    paper = settings.optimizer == "paper"
    objective, detail = make_objective(
        a, b, t_start_s, forecast, chart, settings, lead_point=lead_point,
        infeasible=settings.paper_infeasible if paper else "graded",
    )  # fmt: skip

    seeded = not paper or settings.paper_init == "seeded"
    chart_routes = []
    if (
        seeded
        and settings.seed_chart_route
        and chart is not None
        and hasattr(chart, "water")
        and not bool(chart.segment_free(a, b))
    ):
        chart_routes = route_seeds(chart, a, b, r)
    seeds = (
        []
        if seed_control_points is None or not seeded
        else list(np.asarray(seed_control_points, dtype=float).reshape(-1, r, 2))
    )
    stages: dict = {}
    if paper:
        result = _paper_search(
            objective, a, b, lower, upper, settings, rng, warm_start, seeds, chart_routes
        )
    else:
        result, stages = testbed_search(
            objective,
            a,
            b,
            t_start_s,
            forecast,
            chart,
            bounds,
            lower,
            upper,
            settings.de,
            settings.evaluator.speed_mps,
            settings.testbed,
            rng,
            warm_start=warm_start,
            seeds=seeds + chart_routes,
            lead_point=lead_point,
            check_no_fly=settings.evaluator.check_no_fly,
            feasible_below=settings.infeasible_offset_s,
            straight_line=settings.seed_straight_line,
        )

    sp, ev, violation = detail(result.best_x)
    feasible = bool(violation[0] == 0 and np.isfinite(ev.time_s[0]))
    expected = float(ev.time_s[0]) if feasible else np.inf
    min_radius = float(sp.min_radius_m[0])
    if feasible:
        message = f"feasible path: expected {expected:.1f} s, {sp.length_m[0]:.1f} m"
    else:
        reasons = []
        if ev.violation_m[0] > 0:
            reasons.append(
                f"{ev.violation_m[0]:.1f} m of path crosses land or a no-fly disk, or faces a "
                "current faster than the vehicle"
            )
        if settings.enforce_turn_radius and sp.excess_turn_rad[0] > 0:
            reasons.append(
                f"turns tighter than R_min = {settings.r_min_m:g} m (min radius {min_radius:.1f} m)"
            )
        message = "no feasible path found; best candidate: " + "; ".join(reasons or ["infeasible"])
    return PlanResult(
        path=sp.points[0],
        control_points=chromosome_to_control_points(result.best_x),
        expected_time_s=expected,
        feasible=feasible,
        population=result.population,
        costs=result.costs,
        cpu_s=time.process_time() - cpu0,
        n_evaluations=result.n_evaluations,
        message=message,
        violation_m=float(violation[0]),
        min_radius_m=min_radius,
        history=result.history,
        stages=stages,
    )


def _paper_search(objective, a, b, lower, upper, settings, rng, warm_start, seeds, chart_routes):
    """The paper's DE (Table 1, Eq. 13-15) from its first generation: the warm start's
    survivors (Eq. 34) or random individuals; with ``paper_init="seeded"`` also the straight
    line, the chart routes and the extra seeds (the rest of the path on a re-plan; the caller
    passes none otherwise)."""
    r = int(settings.de.control_points)
    n = int(settings.de.population)
    if warm_start is not None:
        init = warm_start_population(warm_start[0], warm_start[1], settings.de, lower, upper, rng)
    else:
        init = rng.uniform(lower, upper, size=(n, 2 * r))
    if settings.paper_init == "seeded" and settings.seed_straight_line:
        # Replace the last (random) individual; warm-started survivors stay untouched.
        straight = straight_line_control_points(a, b, r)
        init[-1] = np.clip(control_points_to_chromosome(straight), lower, upper)
    for i, cp in enumerate(chart_routes[: max(0, n - 2)]):
        init[-2 - i] = np.clip(control_points_to_chromosome(cp), lower, upper)
    first = settings.de.n_reused if warm_start is not None else 0
    for i, cp in enumerate(seeds[: max(0, n - 1 - first)]):
        init[first + i] = np.clip(control_points_to_chromosome(cp), lower, upper)
    return differential_evolution(objective, lower, upper, settings.de, rng, init)
