"""scipy's differential evolution as the side-by-side baseline of the planner benchmarks.

``scipy.optimize.differential_evolution`` configured as the paper's DE would be if it were
DE/rand/1/bin (F 0.5, CR 0.6, no convergence stop, no polish), vectorised over the population,
from a given first generation (so it starts where the planner's DE starts).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import differential_evolution

__all__ = ["scipy_rand1bin"]


def scipy_rand1bin(objective, lower, upper, init: np.ndarray, iterations: int, rng) -> np.ndarray:
    """Best chromosome (D,) of scipy's DE on ``objective`` ((P, D) -> (P,)) from ``init``."""
    out = differential_evolution(
        lambda x: objective(np.asarray(x).T),
        list(zip(lower, upper, strict=True)),
        strategy="rand1bin",
        mutation=0.5,
        recombination=0.6,
        maxiter=int(iterations),
        tol=0,
        polish=False,
        vectorized=True,
        updating="deferred",
        init=init,
        rng=rng,
    )
    return out.x
