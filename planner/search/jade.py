"""Adaptive differential evolution (JADE: current-to-pbest/1/bin with an archive).

The DE stage of the testbed optimiser (:mod:`planner.search.testbed`). JADE (Zhang and Sanderson,
IEEE Trans. Evol. Comput. 13(5), 2009) differs from the paper's DE (:mod:`planner.search.de`,
Eq. 13-15) in three ways, each of which matters on a budget of a few thousand evaluations:

* mutation ``v_i = x_i + F_i (x_pbest - x_i) + F_i (x_r1 - x~_r2)``: the base moves towards one
  of the best ``p`` share of the population (greedy, but not towards a single best), and the
  difference vector spans the population and an archive of recently replaced parents
  (diversity);
* every individual draws its own F_i ~ Cauchy(μ_F, 0.1) (truncated to (0, 1]) and
  CR_i ~ N(μ_CR, 0.1) (clipped to [0, 1]);
* μ_F and μ_CR follow the values that produced successful trials: μ_CR <- (1-c) μ_CR +
  c mean(S_CR), μ_F <- (1-c) μ_F + c Lehmer-mean(S_F).

Crossover, the bounce-back bound handling and the greedy selection are those of
:func:`planner.search.de.differential_evolution` (one gene always from the donor; a gene leaving the
box is bounced between its parent and the bound). The objective takes the whole population
(P, D) -> (P,), as there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planner.intervals import check_intervals
from planner.search.de import DEResult, crossover_and_bounce

__all__ = ["JADESettings", "jade"]


@dataclass(frozen=True)
class JADESettings:
    """JADE's parameters (defaults: Zhang and Sanderson's, except the population).

    Attributes:
        population: individuals P (>= 4).
        iterations: generations after the initial one (>= 0).
        p_best: share of the population the base moves towards, in (0, 1].
        adaptation: c, the learning rate of μ_F and μ_CR, in [0, 1].
        mu_f: initial μ_F, in (0, 1].
        mu_cr: initial μ_CR, in [0, 1].
        archive: keep replaced parents as extra difference-vector ends.
    """

    population: int = 30
    iterations: int = 60
    p_best: float = 0.2
    adaptation: float = 0.1
    mu_f: float = 0.5
    mu_cr: float = 0.6
    archive: bool = True

    #: Accepted intervals (the one table: ``planner.testbed_population`` and
    #: ``planner.testbed_iterations`` read it too).
    RULES: ClassVar[dict[str, str]] = {
        "population": "int [4, 10000]",
        "iterations": "int [0, 100000]",
        "p_best": "(0, 1]",
        "adaptation": "[0, 1]",
        "mu_f": "(0, 1]",
        "mu_cr": "[0, 1]",
    }

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "JADE")


def _costs(objective, x: np.ndarray) -> np.ndarray:
    c = np.asarray(objective(x), dtype=float).reshape(-1)
    if c.shape != (x.shape[0],):
        raise ValueError(f"objective must return ({x.shape[0]},) costs; got {c.shape}")
    return np.where(np.isnan(c), np.inf, c)


def _scale_factors(rng: np.random.Generator, mu_f: float, n: int) -> np.ndarray:
    """F_i ~ Cauchy(μ_F, 0.1): redrawn where <= 0, truncated to 1 above (JADE)."""
    f = mu_f + 0.1 * rng.standard_cauchy(n)
    bad = f <= 0
    while bad.any():
        f[bad] = mu_f + 0.1 * rng.standard_cauchy(int(bad.sum()))
        bad = f <= 0
    return np.minimum(f, 1.0)


def jade(
    objective: Callable[[np.ndarray], np.ndarray],
    lower,
    upper,
    settings: JADESettings,
    rng: np.random.Generator,
    initial_population: np.ndarray,
) -> DEResult:
    """Minimise ``objective`` over the box [lower, upper] with JADE (module docstring).

    Args:
        objective: (P, D) -> (P,) costs.
        lower, upper: (D,) box bounds.
        settings: :class:`JADESettings`.
        rng: the random stream (the only source of randomness).
        initial_population: (P, D) first generation (seeds + random; clipped into the box).

    Returns:
        :class:`planner.search.de.DEResult` (same fields as the paper's DE).
    """
    lo = np.asarray(lower, dtype=float).ravel()
    hi = np.asarray(upper, dtype=float).ravel()
    n = int(settings.population)
    pop = np.clip(np.array(initial_population, dtype=float), lo, hi)
    if pop.shape != (n, lo.size):
        raise ValueError(f"initial_population must be ({n}, {lo.size}); got {pop.shape}")
    dim = lo.size
    costs = _costs(objective, pop)
    n_eval = n
    history = np.empty(int(settings.iterations) + 1)
    history[0] = costs.min()
    mu_f, mu_cr, c = float(settings.mu_f), float(settings.mu_cr), float(settings.adaptation)
    n_top = max(1, int(round(settings.p_best * n)))
    archive = np.empty((0, dim))
    rows = np.arange(n)
    for g in range(int(settings.iterations)):
        f = _scale_factors(rng, mu_f, n)
        cr = np.clip(mu_cr + 0.1 * rng.standard_normal(n), 0.0, 1.0)
        order = np.argsort(costs, kind="stable")
        pbest = pop[order[rng.integers(0, n_top, size=n)]]
        r1 = (rows + rng.integers(1, n, size=n)) % n  # != i
        pool = np.concatenate((pop, archive)) if settings.archive else pop
        r2 = rng.integers(0, pool.shape[0], size=n)
        clash = (r2 == rows) | (r2 == r1)
        while clash.any():  # r2 differs from i and r1 (the pool has >= n >= 4 rows)
            r2[clash] = rng.integers(0, pool.shape[0], size=int(clash.sum()))
            clash = (r2 == rows) | (r2 == r1)
        fi = f[:, None]
        donor = pop + fi * (pbest - pop) + fi * (pop[r1] - pool[r2])
        trial = crossover_and_bounce(pop, donor, cr[:, None], lo, hi, rng)
        trial_costs = _costs(objective, trial)
        n_eval += n
        better = trial_costs < costs
        if better.any():
            if settings.archive:
                archive = np.concatenate((archive, pop[better]))
                if archive.shape[0] > n:  # random removal down to the population size
                    keep = rng.choice(archive.shape[0], size=n, replace=False)
                    archive = archive[keep]
            s_f, s_cr = f[better], cr[better]
            mu_cr = (1.0 - c) * mu_cr + c * float(s_cr.mean())
            mu_f = (1.0 - c) * mu_f + c * float((s_f * s_f).sum() / s_f.sum())
            pop[better] = trial[better]
            costs[better] = trial_costs[better]
        history[g + 1] = costs.min()
    best = int(np.argmin(costs))
    return DEResult(pop[best].copy(), float(costs[best]), pop, costs, n_eval, history)
