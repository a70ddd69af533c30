"""Small statistics for Monte Carlo sweeps: t intervals, paired differences, safety rates.

The paper reports plain averages over its Monte Carlo experiments (Table 2, Fig. 12, Fig. 15)
and a safety-rate curve (Fig. 10). Beside each average we give a two-sided Student-t confidence
interval, and for two planners flown on the same seeded worlds the paired difference (which
removes the world-to-world variance that dominates travel times) with its own t interval.

All functions are pure; NaN entries are dropped (a run that failed has no travel time), and an
interval that cannot be computed (fewer than two samples) is NaN rather than an exception, so a
half-finished sweep can still be summarised.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

__all__ = [
    "MeanCI",
    "PairedDiff",
    "Proportion",
    "mean_ci",
    "paired_difference",
    "safety_rate",
    "wilson_interval",
]


def _check_level(level: float) -> None:
    if not 0.0 < level < 1.0:
        raise ValueError(f"confidence level must be in (0, 1), got {level!r}")


@dataclass(frozen=True)
class MeanCI:
    """Sample mean with a two-sided Student-t interval.

    ``lo, hi = mean -+ t_{(1+level)/2, n-1} * s / sqrt(n)`` with ``s`` the sample standard
    deviation (ddof = 1). ``half_width`` is the ``t * s / sqrt(n)`` term.
    """

    n: int
    mean: float
    std: float
    half_width: float
    lo: float
    hi: float
    level: float = 0.95


def mean_ci(x, level: float = 0.95) -> MeanCI:
    """Mean and t confidence interval of the finite entries of ``x`` (shape (n,), any unit)."""
    _check_level(level)
    a = np.asarray(x, dtype=float).ravel()
    a = a[np.isfinite(a)]
    n = int(a.size)
    if n == 0:
        return MeanCI(0, np.nan, np.nan, np.nan, np.nan, np.nan, level)
    mean = float(a.mean())
    if n == 1:
        return MeanCI(1, mean, np.nan, np.nan, np.nan, np.nan, level)
    s = float(a.std(ddof=1))
    half = float(_st.t.ppf(0.5 + level / 2.0, n - 1) * s / np.sqrt(n))
    return MeanCI(n, mean, s, half, mean - half, mean + half, level)


@dataclass(frozen=True)
class PairedDiff:
    """Paired comparison of a reference and a treatment on the same worlds.

    ``diff = reference - treatment`` per world (positive = the treatment saves), summarised by
    :class:`MeanCI`. ``saving_pct = 100 * mean(diff) / mean(reference)``, which equals the
    paper's "saved x %" (relative difference of the two averages over the paired worlds);
    its interval divides the difference interval by the reference mean, treating that mean as
    fixed (a first-order approximation, good when the reference mean is well determined).
    ``ratio = mean(treatment) / mean(reference)`` (e.g. the CPU-time multiple of re-planning).
    """

    n: int
    reference_mean: float
    treatment_mean: float
    diff: MeanCI
    saving_pct: float
    saving_lo_pct: float
    saving_hi_pct: float
    ratio: float


def paired_difference(reference, treatment, level: float = 0.95) -> PairedDiff:
    """Paired difference ``reference - treatment`` over worlds where both are finite.

    ``reference`` and ``treatment`` have shape (n_worlds,), entry i from world i.
    """
    r = np.asarray(reference, dtype=float).ravel()
    t = np.asarray(treatment, dtype=float).ravel()
    if r.shape != t.shape:
        raise ValueError(f"paired samples need equal lengths, got {r.shape[0]} and {t.shape[0]}")
    keep = np.isfinite(r) & np.isfinite(t)
    r, t = r[keep], t[keep]
    d = mean_ci(r - t, level)
    rm = float(r.mean()) if r.size else np.nan
    tm = float(t.mean()) if t.size else np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = 100.0 / rm if rm != 0 else np.nan
        ratio = tm / rm if rm != 0 else np.nan
    return PairedDiff(
        n=int(r.size),
        reference_mean=rm,
        treatment_mean=tm,
        diff=d,
        saving_pct=d.mean * scale,
        saving_lo_pct=d.lo * scale,
        saving_hi_pct=d.hi * scale,
        ratio=float(ratio),
    )


@dataclass(frozen=True)
class Proportion:
    """A share ``k / n`` with its Wilson score interval (both as fractions in [0, 1])."""

    k: int
    n: int
    rate: float
    lo: float
    hi: float


def wilson_interval(k: int, n: int, level: float = 0.95) -> Proportion:
    """Wilson score interval for ``k`` successes in ``n`` trials.

    Chosen over the normal (Wald) interval because safety rates sit near 100 %, where the
    Wald interval collapses to zero width.
    """
    _check_level(level)
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k!r}, n={n!r}")
    if n == 0:
        return Proportion(0, 0, np.nan, np.nan, np.nan)
    z = float(_st.norm.ppf(0.5 + level / 2.0))
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # At k = 0 or k = n the bound on that side is exactly 0 or 1 (rounding would miss it).
    lo = 0.0 if k == 0 else max(0.0, float(centre - half))
    hi = 1.0 if k == n else min(1.0, float(centre + half))
    return Proportion(k, n, p, lo, hi)


def safety_rate(min_clearance_m, distances_m) -> tuple[np.ndarray, np.ndarray]:
    """Safety rate against safety distance (Fig. 10).

    A run is *threatened* at safety distance d when an obstacle came within d of the vehicle,
    i.e. its minimum obstacle clearance is <= d. The safety rate at d is the share of runs that
    were never threatened: ``mean(min_clearance > d)``.

    Args:
        min_clearance_m: (n_runs,) minimum obstacle clearance of each run [m]; NaN entries
            (runs without a measurement) are dropped, +inf (no obstacle ever seen) is safe.
        distances_m: (n_d,) safety distances [m].

    Returns:
        ``(rate, k)``: (n_d,) safety rate in [0, 1] (NaN if no runs) and (n_d,) safe counts.
    """
    c = np.asarray(min_clearance_m, dtype=float).ravel()
    c = c[~np.isnan(c)]
    d = np.asarray(distances_m, dtype=float).ravel()
    if np.any(~np.isfinite(d)) or np.any(d < 0):
        raise ValueError(f"safety distances must be finite and >= 0, got {d.tolist()!r}")
    k = (c[None, :] > d[:, None]).sum(axis=1)
    rate = k / c.size if c.size else np.full(d.shape, np.nan)
    return rate.astype(float), k.astype(int)
