"""Local stage of the testbed optimiser: quasi-Newton polish against the exact evaluator.

After the global and DE stages the best path is in the right homotopy class and near a local
optimum, but DE closes the last fraction of a percent slowly (its steps are differences of
population members, which shrink with the population's spread). The polish takes the best
candidates the rest of the way with BFGS on the chromosome (Eq. 12), where every objective
call is one *batched* evaluation through the vectorised Algorithm 1:

* the gradient is central differences, all 2D probes ``x ± δ e_k`` in one call (D = 2r = 10
  genes: 20 paths; a population-sized batch costs about the same per path as the DE's);
* the line search is one call too: a handful of step lengths along the BFGS direction are
  evaluated together and the best is kept if it improves the cost;
* feasibility is kept: a probe or a trial that is infeasible costs the feasibility-rule
  penalty (> 1e9 s), so it is never accepted, and a gradient component whose probes are
  infeasible on one side uses the other side only (zero if both are infeasible).

The inverse-Hessian estimate is the standard BFGS update, skipped when the curvature
condition ``sᵀy > 0`` fails; on a failed line search it is reset to a scaled identity once,
then the polish stops. The objective is the planner's own (the travel time of Eq. 26 under the
mode's maps), so the polish can only lower the expected time it reports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planner.intervals import check_intervals

__all__ = ["PolishResult", "PolishSettings", "polish"]

#: Step lengths (multiples of the BFGS step) tried together in each line search.
_STEP_FACTORS = np.array([2.0, 1.0, 0.5, 0.25, 0.1, 0.03])


@dataclass(frozen=True)
class PolishSettings:
    """Settings of :func:`polish`.

    Attributes:
        iterations: BFGS iterations at most (>= 0; 0 disables the polish).
        fd_step_m: central-difference step δ [m] (about the arc-length resolution of a
            101-sample path is 5 m; δ well below it keeps the difference local).
        first_step_m: length of the first (steepest-descent) step [m].
        tolerance_s: stop when an iteration gains less than this [s].
        feasible_below: costs at or above this are infeasible (the planner's
            ``infeasible_offset_s``).
    """

    iterations: int = 25
    fd_step_m: float = 0.5
    first_step_m: float = 5.0
    tolerance_s: float = 1e-3
    feasible_below: float = 1e9

    #: Accepted intervals (the one table: ``planner.polish_iterations`` reads it too).
    RULES: ClassVar[dict[str, str]] = {
        "iterations": "int [0, 10000]",
        "fd_step_m": "(0, inf)",
        "first_step_m": "(0, inf)",
        "tolerance_s": "(0, inf)",
        "feasible_below": "(0, inf)",
    }

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "polish")


@dataclass(frozen=True)
class PolishResult:
    """Outcome of :func:`polish`: the point, its cost, evaluations used, iterations run."""

    x: np.ndarray
    cost: float
    n_evaluations: int
    iterations: int


def _gradient(objective, x, fx, lower, upper, delta, limit):
    """Central differences with all probes in one call; one-sided next to infeasibility."""
    d = x.size
    eye = np.eye(d) * delta
    probes = np.concatenate((x + eye, x - eye))
    probes = np.clip(probes, lower, upper)
    f = np.asarray(objective(probes), dtype=float)
    fp, fm = f[:d], f[d:]
    k = np.arange(d)
    hp = probes[k, k] - x  # the actual steps after clipping into the box
    hm = x - probes[d + k, k]
    ok_p = (fp < limit) & (hp > 0)
    ok_m = (fm < limit) & (hm > 0)
    g = np.zeros(d)
    both = ok_p & ok_m
    g[both] = (fp[both] - fm[both]) / (hp[both] + hm[both])
    only_p = ok_p & ~ok_m
    g[only_p] = (fp[only_p] - fx) / hp[only_p]
    only_m = ok_m & ~ok_p
    g[only_m] = (fx - fm[only_m]) / hm[only_m]
    return g, 2 * d


def polish(
    objective: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    cost0: float,
    lower,
    upper,
    settings: PolishSettings,
) -> PolishResult:
    """Lower ``objective`` from the feasible point ``x0`` (cost ``cost0``) by batched BFGS.

    Args:
        objective: (P, D) -> (P,) costs (the planner's penalised cost).
        x0: (D,) start; should be feasible (``cost0 < settings.feasible_below``), otherwise
            it is returned unchanged.
        cost0: objective at x0.
        lower, upper: (D,) box bounds the iterates stay in.
        settings: :class:`PolishSettings`.

    Returns:
        :class:`PolishResult`; its cost is never above ``cost0``.
    """
    lo = np.asarray(lower, dtype=float).ravel()
    hi = np.asarray(upper, dtype=float).ravel()
    x = np.clip(np.asarray(x0, dtype=float).ravel(), lo, hi)
    fx = float(cost0)
    limit = float(settings.feasible_below)
    n_eval = 0
    if not fx < limit or settings.iterations == 0:
        return PolishResult(x, fx, 0, 0)
    g, used = _gradient(objective, x, fx, lo, hi, settings.fd_step_m, limit)
    n_eval += used
    gnorm = float(np.linalg.norm(g))
    if gnorm == 0.0:
        return PolishResult(x, fx, n_eval, 0)
    scale = settings.first_step_m / gnorm
    h_inv = np.eye(x.size) * scale
    fresh = True  # h_inv is the scaled identity
    iterations = 0
    for _ in range(int(settings.iterations)):
        iterations += 1
        direction = -h_inv @ g
        if float(direction @ g) >= 0.0:  # not a descent direction: restart
            h_inv, fresh = np.eye(x.size) * scale, True
            direction = -h_inv @ g
        trials = np.clip(x + _STEP_FACTORS[:, None] * direction, lo, hi)
        f_trials = np.asarray(objective(trials), dtype=float)
        n_eval += trials.shape[0]
        k = int(np.argmin(f_trials))
        gain = fx - float(f_trials[k])
        if not gain > 0.0:
            if fresh:
                break
            h_inv, fresh = np.eye(x.size) * scale, True
            continue
        x_new, f_new = trials[k], float(f_trials[k])
        g_new, used = _gradient(objective, x_new, f_new, lo, hi, settings.fd_step_m, limit)
        n_eval += used
        s, y = x_new - x, g_new - g
        sy = float(s @ y)
        if sy > 1e-12:
            if fresh:  # Nocedal and Wright's scaling of the first inverse Hessian
                h_inv = np.eye(x.size) * (sy / float(y @ y))
            rho = 1.0 / sy
            v = np.eye(x.size) - rho * np.outer(s, y)
            h_inv = v @ h_inv @ v.T + rho * np.outer(s, s)
            fresh = False
        x, fx, g = x_new, f_new, g_new
        if gain < settings.tolerance_s:
            break
    return PolishResult(x, fx, n_eval, iterations)
