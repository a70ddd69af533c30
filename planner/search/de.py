"""Differential evolution as in the paper (Section 3.1.2, Eq. 13-15; Table 1) and its warm
start for re-planning (Section 4.2, Eq. 34).

One generation, for the whole population at once (the paper updates generation by
generation, so every trial vector of generation t is built from generation t):

* mutation (Eq. 13): ``v_i = c_i + F (c_p - c_q)`` with p, q "two different individuals who
  are chosen randomly from the population" (either may be i itself). The base vector is the
  individual itself (the paper's operator, ``strategy="paper"``); ``strategy="rand1"`` uses a
  third random individual ``c_r`` as base (the classic DE/rand/1, as scipy's ``rand1bin``,
  with r, p, q and i all different), for ablations.
* binomial crossover (Eq. 14) with rate K: gene j comes from the donor when
  ``rand_ij < K``.
* bounds: the genes are coordinates "in the 2-D mission region" (Sec. 3.1.2); the paper does
  not say what happens to a trial gene that leaves it. The default puts it on the violated
  bound (clipping: the nearest point of the region), the least a reader must add.
* selection (Eq. 15): the trial replaces its parent when strictly better, ``J(u) < J(c)``.

Three additions, each off by default and named by a :class:`DESettings` field, make the
operator the classic DE of Storn and Price instead (the testbed's JADE always uses the first
two, :func:`crossover_and_bounce`):

* ``donor_gene``: one randomly chosen gene always comes from the donor (Eq. 14 omits this;
  without it a trial equals its parent with probability ``(1-K)^D`` = 1e-4 for D = 10, a
  wasted evaluation);
* ``bounds="bounce"``: a gene leaving [lower, upper] is put at a uniformly random point between
  its parent's gene and the violated bound (Price, Storn and Lampinen 2005), which keeps the
  search inside the region without piling individuals up on the border;
* ``exclude_parent``: p and q are also different from i.

The objective receives the whole population (P, D) and returns (P,) costs; NaN counts as
inf. Infeasibility is the objective's business (see :mod:`planner.planners`: J = inf as in
Eq. 31, or a graded penalty), so the DE itself only compares numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planner.intervals import check_intervals

__all__ = [
    "BOUNDS_RULES",
    "STRATEGIES",
    "DEResult",
    "DESettings",
    "binomial_crossover",
    "bounce_back",
    "crossover_and_bounce",
    "difference_pairs",
    "differential_evolution",
    "warm_start_population",
]

#: The accepted ``DESettings.strategy`` values (the config checks names against this).
STRATEGIES = ("paper", "rand1")
#: What happens to a trial gene outside the region (``DESettings.bounds``; module docstring).
BOUNDS_RULES = ("clip", "bounce")


@dataclass(frozen=True)
class DESettings:
    """DE parameters (Table 1 defaults) and the re-planning reuse rate λ (Eq. 34).

    Attributes:
        population: population size n (Table 1: 50).
        iterations: generations G after the initial one (Table 1: 100).
        scale_f: scaling factor F of Eq. 13 (Table 1: 0.5).
        crossover: crossover rate K of Eq. 14 (Table 1: 0.6).
        control_points: control points r per path, 2r genes (Table 1: 5; used by the planner).
        reuse_rate: λ of Eq. 34, fraction of the previous population kept on re-planning.
        strategy: ``"paper"`` (base vector c_i, Eq. 13) or ``"rand1"`` (base c_r).
        donor_gene: one random gene of every trial always from the donor (not in Eq. 14).
        bounds: ``"clip"`` (default) or ``"bounce"`` for a trial gene outside the region.
        exclude_parent: draw p, q of Eq. 13 from the individuals other than i (the paper draws
            them from the whole population).
    """

    population: int = 50
    iterations: int = 100
    scale_f: float = 0.5
    crossover: float = 0.6
    control_points: int = 5
    reuse_rate: float = 0.3
    strategy: str = "paper"
    donor_gene: bool = False
    bounds: str = "clip"
    exclude_parent: bool = False

    #: Accepted intervals (the one table: ``planner.population`` etc. read it too). The caps
    #: are far beyond Table 1 and below what would exhaust memory or time.
    RULES: ClassVar[dict[str, str]] = {
        "population": "int [3, 10000]",
        "iterations": "int [0, 100000]",
        "scale_f": "(0, 2]",
        "crossover": "[0, 1]",
        "control_points": "int [1, 100]",
        "reuse_rate": "[0, 1)",
    }

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {STRATEGIES}; got {self.strategy!r}")
        if self.bounds not in BOUNDS_RULES:
            raise ValueError(f"bounds must be one of {BOUNDS_RULES}; got {self.bounds!r}")
        check_intervals(self, self.RULES, "DE")
        if self.strategy == "rand1" and self.population < 4:  # three distinct donors + target
            raise ValueError(
                f"DE population must be >= 4 for strategy 'rand1'; got {self.population}"
            )

    @classmethod
    def paper(cls) -> DESettings:
        """Table 1: n = 50, 100 iterations, F = 0.5, K = 0.6, 5 control points."""
        return cls()

    @property
    def n_reused(self) -> int:
        """⌊λ n⌋ individuals kept by a warm start (Eq. 34)."""
        return int(math.floor(self.reuse_rate * self.population + 1e-9))


@dataclass(frozen=True)
class DEResult:
    """Outcome of :func:`differential_evolution`.

    Attributes:
        best_x: (D,) best individual.
        best_cost: its cost.
        population: (P, D) final population.
        costs: (P,) final costs.
        n_evaluations: objective evaluations (individuals, not calls).
        history: (G + 1,) best cost after each generation (index 0 = initial population).
    """

    best_x: np.ndarray
    best_cost: float
    population: np.ndarray
    costs: np.ndarray
    n_evaluations: int
    history: np.ndarray


def _bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lower, dtype=float).ravel()
    hi = np.asarray(upper, dtype=float).ravel()
    if lo.shape != hi.shape or lo.size == 0:
        raise ValueError(f"lower, upper must be equal-length vectors; got {lo.shape}, {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise ValueError(f"need finite bounds with lower < upper; got {lo} and {hi}")
    return lo, hi


def _costs(objective, x: np.ndarray) -> np.ndarray:
    c = np.asarray(objective(x), dtype=float).reshape(-1)
    if c.shape != (x.shape[0],):
        raise ValueError(f"objective must return ({x.shape[0]},) costs; got {c.shape}")
    return np.where(np.isnan(c), np.inf, c)


def binomial_crossover(
    pop: np.ndarray, donor: np.ndarray, rate, rng: np.random.Generator, donor_gene: bool
) -> np.ndarray:
    """Binomial crossover (Eq. 14) -> trial vectors (P, D).

    Gene j of individual i comes from the donor when ``rand_ij < rate`` (``rate`` a scalar K
    or a (P, 1) column of per-individual rates); with ``donor_gene`` one random gene per
    individual always does (Storn and Price).
    """
    n, dim = pop.shape
    take = rng.random((n, dim)) < rate
    if donor_gene:
        take[np.arange(n), rng.integers(0, dim, size=n)] = True
    return np.where(take, donor, pop)


def bounce_back(
    trial: np.ndarray, pop: np.ndarray, lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """A trial gene outside [lo, hi] put at a uniformly random point between the parent's gene
    and the violated bound (module docstring); draws nothing when every gene is inside."""
    below, above = trial < lo, trial > hi
    if below.any() or above.any():
        u = rng.random(trial.shape)
        trial = np.where(below, lo + u * (pop - lo), trial)
        trial = np.where(above, hi - u * (hi - pop), trial)
    return trial


def crossover_and_bounce(
    pop: np.ndarray,
    donor: np.ndarray,
    rate,
    lo: np.ndarray,
    hi: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """Storn and Price's crossover with one gene always from the donor, then bounce-back
    bounds -> trial vectors (P, D) (the testbed's JADE uses this)."""
    return bounce_back(binomial_crossover(pop, donor, rate, rng, donor_gene=True), pop, lo, hi, rng)


def difference_pairs(n: int, rng: np.random.Generator, exclude_parent: bool):
    """Indices of Eq. 13's difference vector for every individual i: ``(p, q, k1, k2)``,
    (P,) each, p != q drawn uniformly from the whole population (the paper); with
    ``exclude_parent`` both also != i, drawn as offsets ``k1, k2`` from i (returned for the
    third index of rand1; None otherwise)."""
    rows = np.arange(n)
    if exclude_parent:  # offsets from i, the second skips the first
        k1 = rng.integers(1, n, size=n)
        k2 = rng.integers(1, n - 1, size=n)
        k2 = k2 + (k2 >= k1)
        return (rows + k1) % n, (rows + k2) % n, k1, k2
    p = rng.integers(0, n, size=n)
    q = rng.integers(0, n - 1, size=n)
    q = q + (q >= p)
    return p, q, None, None


def differential_evolution(
    objective: Callable[[np.ndarray], np.ndarray],
    lower,
    upper,
    settings: DESettings,
    rng: np.random.Generator,
    initial_population: np.ndarray | None = None,
) -> DEResult:
    """Minimise ``objective`` over the box [lower, upper] with the paper's DE (Eq. 13-15).

    Args:
        objective: (P, D) -> (P,) costs (vectorised over the population).
        lower, upper: (D,) box bounds (for the planner: the mission region, Eq. 12 layout).
        settings: :class:`DESettings`.
        rng: the random stream (the only source of randomness).
        initial_population: (P, D) start (e.g. :func:`warm_start_population`); default:
            uniform in the box (Section 3.1.2, "Initialization"). Clipped into the box.

    Returns:
        :class:`DEResult`.
    """
    lo, hi = _bounds(lower, upper)
    dim = lo.size
    n = int(settings.population)
    if initial_population is None:
        pop = rng.uniform(lo, hi, size=(n, dim))
    else:
        pop = np.array(initial_population, dtype=float)
        if pop.shape != (n, dim):
            raise ValueError(f"initial_population must be ({n}, {dim}); got {pop.shape}")
        pop = np.clip(pop, lo, hi)
    costs = _costs(objective, pop)
    n_eval = n
    history = np.empty(int(settings.iterations) + 1)
    history[0] = costs.min()
    f, k = float(settings.scale_f), float(settings.crossover)
    rows = np.arange(n)
    rand1 = settings.strategy == "rand1"
    for g in range(int(settings.iterations)):
        p, q, k1, k2 = difference_pairs(n, rng, settings.exclude_parent or rand1)
        if rand1:  # a third index r, different from i, p and q
            k3 = rng.integers(1, n - 2, size=n)
            lo_k, hi_k = np.minimum(k1, k2), np.maximum(k1, k2)
            k3 = k3 + (k3 >= lo_k)
            k3 = k3 + (k3 >= hi_k)
            base = pop[(rows + k3) % n]
        else:
            base = pop
        donor = base + f * (pop[p] - pop[q])  # Eq. 13
        trial = binomial_crossover(pop, donor, k, rng, settings.donor_gene)  # Eq. 14
        if settings.bounds == "bounce":
            trial = bounce_back(trial, pop, lo, hi, rng)
        else:
            trial = np.clip(trial, lo, hi)
        trial_costs = _costs(objective, trial)
        n_eval += n
        better = trial_costs < costs  # Eq. 15
        pop[better] = trial[better]
        costs[better] = trial_costs[better]
        history[g + 1] = costs.min()
    best = int(np.argmin(costs))
    return DEResult(pop[best].copy(), float(costs[best]), pop, costs, n_eval, history)


def warm_start_population(
    previous_population: np.ndarray,
    previous_costs: np.ndarray,
    settings: DESettings,
    lower,
    upper,
    rng: np.random.Generator,
) -> np.ndarray:
    """First generation of a re-plan (Eq. 34): the best ⌊λn⌋ previous individuals + new ones.

    Args:
        previous_population: (P', D) final population of the previous plan.
        previous_costs: (P',) its costs (lower is better; NaN/inf rank last).
        settings: gives n (population) and λ (reuse_rate).
        lower, upper: (D,) bounds; kept individuals are clipped into them, new ones are
            uniform in them (Section 3.1.1).
        rng: random stream for the new individuals.

    Returns:
        (n, D): rows 0..⌊λn⌋-1 are the kept individuals, best first; the rest are new.
    """
    lo, hi = _bounds(lower, upper)
    prev = np.asarray(previous_population, dtype=float)
    prev_c = np.asarray(previous_costs, dtype=float).ravel()
    if prev.ndim != 2 or prev.shape[1] != lo.size or prev_c.shape != (prev.shape[0],):
        raise ValueError(
            f"previous population (P, {lo.size}) and costs (P,) expected; "
            f"got {prev.shape} and {prev_c.shape}"
        )
    n = int(settings.population)
    keep = min(settings.n_reused, prev.shape[0])
    order = np.argsort(np.where(np.isnan(prev_c), np.inf, prev_c), kind="stable")
    kept = np.clip(prev[order[:keep]], lo, hi)
    fresh = rng.uniform(lo, hi, size=(n - keep, lo.size))
    return np.concatenate((kept, fresh), axis=0)
