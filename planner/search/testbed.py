"""The testbed optimiser: global lattice route -> adaptive DE -> quasi-Newton polish.

``planner.optimizer=testbed`` (the default of ``auvsim.run`` and the experiments). It plans
over the same chromosome (Eq. 12: r free B-spline control points), the same objective
(Algorithm 1's travel time under the mode's maps, with the feasibility rules of
:mod:`planner.planners`) and the same constraints (land, static zones, moving no-fly disks,
the 15 m turning radius) as the paper's DE (``planner.optimizer=paper``, Eq. 13-15, Table 1),
and keeps its warm start for re-plans (Eq. 34). Only the search differs, so that comparisons
between forecasts or planner modes measure the information, not the optimiser's noise:

1. **Global stage** (:mod:`planner.search.lattice`): the fastest route on a 16-connected lattice
   over the forecast maps (time-dependent Dijkstra, compiled, a few ms) fixes the homotopy
   class: which side of each vortex, obstacle and island. Its least-squares spline fit
   (:func:`planner.path.spline.fit_control_points`) is the seed.
2. **DE stage** (:mod:`planner.search.jade`): JADE (current-to-pbest/1 with an archive and adaptive
   F, CR) from a first generation of the warm start's survivors (Eq. 34), the seeds (the
   lattice route, the rest of the path being flown on a re-plan, the straight line, the
   chart routes), Gaussian perturbations of the lattice seed and uniform random individuals
   (exploration, in case the lattice's coarse model chose the wrong class).
3. **Local stage** (:mod:`planner.search.polish`): batched-finite-difference BFGS from the best
   distinct individuals of the final population, against the exact evaluator; the best
   result wins. The polish never leaves the feasible set.

Why these stages (measured with ``benchmarks/bench_optimality.py`` and on the tuning worlds
open_water seeds 0-19, never on the benchmark's worlds): with the true current the lattice
route alone, fitted to five control points, is within 0-1.7 % of the level-set minimum time,
so it puts the search in the right class in every world tried, which the paper's DE (median
+2 %, up to +5 %) and DE/rand/1 (median +0.2 %, but +7 % when it settles on the wrong side of
a vortex) do not; JADE from that seed converges faster than either fixed-F DE at the same
budget; the polish closes the last few tenths of a percent that DE leaves. The budget
(30 x 60 DE evaluations, polish of two candidates) keeps a plan near the paper DE's cost.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.path.spline import (
    control_points_to_chromosome,
    fit_control_points,
    straight_line_control_points,
)
from planner.search.de import DEResult, DESettings, warm_start_population
from planner.search.jade import jade
from planner.search.lattice import fastest_lattice_route
from planner.search.polish import polish
from planner.settings import TestbedSettings

__all__ = ["TestbedSettings", "testbed_search"]


def _distinct_best(pop: np.ndarray, costs: np.ndarray, k: int, limit: float, min_gap_m: float):
    """Indices of up to k best feasible individuals at least ``min_gap_m`` apart (max gene)."""
    chosen: list[int] = []
    for i in np.argsort(costs, kind="stable"):
        if not costs[i] < limit or len(chosen) >= k:
            break
        if all(np.max(np.abs(pop[i] - pop[j])) >= min_gap_m for j in chosen):
            chosen.append(int(i))
    return chosen


def testbed_search(
    objective,
    start_xy: np.ndarray,
    goal_xy: np.ndarray,
    t_start_s: float,
    forecast,
    chart,
    bounds,
    lower: np.ndarray,
    upper: np.ndarray,
    de_settings: DESettings,
    speed_mps: float,
    settings: TestbedSettings,
    rng: np.random.Generator,
    *,
    warm_start: tuple[np.ndarray, np.ndarray] | None = None,
    seeds: list[np.ndarray] | None = None,
    lead_point: np.ndarray | None = None,
    check_no_fly: bool = True,
    feasible_below: float = 1e9,
    straight_line: bool = True,
) -> tuple[DEResult, dict]:
    """Run the three stages on ``objective`` (the planner's penalised cost, (P, 2r) -> (P,)).

    Args:
        objective: the penalised cost of :func:`planner.planners.make_objective`.
        start_xy, goal_xy: (2,) ends [m]; t_start_s: departure time [s].
        forecast: the maps of the mode (already without current for OCIP).
        chart: static obstacles or None; bounds: the region; lower, upper: gene bounds (2r,).
        de_settings: gives r (``control_points``) and λ (``reuse_rate``) of Eq. 34.
        speed_mps: V_a [m/s]; settings: :class:`TestbedSettings`; rng: the planner's stream.
        warm_start: (population, costs) of the previous plan (Eq. 34).
        seeds: extra (r, 2) control-point sets for the first generation (e.g. the rest of
            the path being flown, the chart routes).
        lead_point: (2,) fixed first control point of a re-plan (heading constraint), or None.
        check_no_fly: whether the lattice closes edges in the no-fly disks.
        feasible_below: costs at or above this are infeasible.
        straight_line: put the straight start-goal individual into the first generation.

    Returns:
        (the DE result with the polished best in ``best_x``/``best_cost``, stage report).
    """
    r = int(de_settings.control_points)
    route = fastest_lattice_route(
        lead_point if lead_point is not None else start_xy, goal_xy, t_start_s, forecast,
        chart, bounds, speed_mps, settings.lattice_spacing_m, check_no_fly=check_no_fly,
    )  # fmt: skip
    lattice_seed = _lattice_seed(route, start_xy, goal_xy, r, lead_point)
    straight = control_points_to_chromosome(straight_line_control_points(start_xy, goal_xy, r))
    rows = [] if lattice_seed is None else [lattice_seed]
    rows += [
        control_points_to_chromosome(np.asarray(cp, float).reshape(r, 2)) for cp in seeds or []
    ]
    if straight_line:
        rows.append(straight)
    centre = lattice_seed if lattice_seed is not None else straight
    init = _first_generation(
        rows, centre, lower, upper, de_settings, settings, rng, warm_start=warm_start
    )
    result = jade(objective, lower, upper, settings.de, rng, init)
    best_x, best_cost, n_eval, polished = _polish_the_best(
        objective, result, lower, upper, settings, feasible_below
    )
    pop, costs = result.population.copy(), result.costs.copy()
    worst = int(np.argmax(costs))
    if best_cost < costs.min():  # the polished best joins the population (for Eq. 34)
        pop[worst], costs[worst] = best_x, best_cost
    report = {
        "lattice_time_s": route.time_s,
        "lattice_nodes": route.nodes_settled,
        "de_best_s": result.best_cost,
        "polish_iterations": polished,
    }
    return (
        DEResult(np.asarray(best_x).copy(), float(best_cost), pop, costs, n_eval, result.history),
        report,
    )


def _lattice_seed(route, start_xy, goal_xy, r: int, lead_point) -> np.ndarray | None:
    """The chromosome (2r,) whose spline fits the lattice route, or None without a route."""
    if not route.found:
        return None
    pts = route.points
    if lead_point is not None:  # the spline runs start -> lead -> free points -> goal
        pts = np.vstack((start_xy, pts))
    return control_points_to_chromosome(
        fit_control_points(pts, start_xy, goal_xy, r, lead_xy=lead_point)
    )


def _first_generation(
    rows: list[np.ndarray],
    centre: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    de_settings: DESettings,
    settings: TestbedSettings,
    rng: np.random.Generator,
    *,
    warm_start: tuple[np.ndarray, np.ndarray] | None,
) -> np.ndarray:
    """JADE's first generation (n, 2r): the warm-start survivors of Eq. 34 first, then the
    seed ``rows`` (lattice route, given seeds, straight line), then Gaussian perturbations of
    ``centre`` (``seed_spread_m``), the rest uniform in the gene bounds; clipped to them."""
    n = int(settings.de.population)
    dim = lower.shape[0]
    if warm_start is not None:
        sized = replace(de_settings, population=n)
        init = warm_start_population(warm_start[0], warm_start[1], sized, lower, upper, rng)
        k = min(sized.n_reused, warm_start[0].shape[0])
    else:
        init = rng.uniform(lower, upper, size=(n, dim))
        k = 0
    for row in rows:
        if k >= n:
            break
        init[k] = row
        k += 1
    for _ in range(int(round(settings.perturbed_fraction * n))):
        if k >= n:
            break
        init[k] = centre + settings.seed_spread_m * rng.standard_normal(dim)
        k += 1
    return np.clip(init, lower, upper)


def _polish_the_best(objective, result, lower, upper, settings: TestbedSettings, feasible_below):
    """The local stage from the best distinct feasible individuals of JADE's last generation
    -> (best x, its cost, evaluations in all, polish iterations run)."""
    best_x, best_cost = result.best_x, result.best_cost
    n_eval = result.n_evaluations
    polished = 0
    candidates = _distinct_best(
        result.population, result.costs, settings.n_polished, feasible_below, 5.0
    )
    for i in candidates:
        out = polish(
            objective,
            result.population[i],
            float(result.costs[i]),
            lower,
            upper,
            replace(settings.polish, feasible_below=feasible_below),
        )
        n_eval += out.n_evaluations
        polished += out.iterations
        if out.cost < best_cost:
            best_x, best_cost = out.x, out.cost
    return best_x, best_cost, n_eval, polished
