"""The geometry of what a recording draws, in world metres: ellipses, grids, coastlines.

Plain NumPy (and contourpy for the coastline, imported when needed): nothing here knows
Rerun, so each shape can be checked on its own against the formula it draws.
"""

from __future__ import annotations

import numpy as np

from auvsim.recording.entities import Bounds

#: Points on a drawn ellipse or circle outline (closed: first point repeated).
ELLIPSE_POINTS = 33

#: 2-sigma covariance ellipses (Mahalanobis distance 2).
N_SIGMA = 2.0


def covariance_ellipses(
    means: np.ndarray, covs: np.ndarray, n_sigma: float = N_SIGMA, n_points: int = ELLIPSE_POINTS
) -> np.ndarray:
    """Outlines of the ``n_sigma`` covariance ellipses: (M, 2), (M, 2, 2) -> (M, n_points, 2).

    A point ``p`` on the outline satisfies ``(p - m)^T P^{-1} (p - m) = n_sigma²``: with
    ``P = V diag(λ) V^T``, ``p = m + n_sigma V diag(√λ) (cos θ, sin θ)``. Eigenvalues are
    clipped at 0 so a singular (or slightly indefinite from round-off) P still draws.
    The outline is closed (last point = first).
    """
    m = np.asarray(means, float).reshape(-1, 2)
    p = np.asarray(covs, float).reshape(-1, 2, 2)
    if p.shape[0] != m.shape[0]:
        raise ValueError(
            f"covariance ellipses need means (M, 2) and covs (M, 2, 2); got {np.shape(means)} "
            f"and {np.shape(covs)}"
        )
    lam, vec = np.linalg.eigh(0.5 * (p + np.swapaxes(p, -1, -2)))
    axes = vec * (n_sigma * np.sqrt(np.clip(lam, 0.0, None)))[:, None, :]  # (M, 2, 2) columns
    theta = np.linspace(0.0, 2.0 * np.pi, n_points)
    unit = np.stack((np.cos(theta), np.sin(theta)), axis=0)  # (2, n)
    return m[:, None, :] + np.swapaxes(axes @ unit, -1, -2)


def grid_points(bounds: Bounds, grid_n: int) -> np.ndarray:
    """Centres of a ``grid_n`` × ``grid_n`` subdivision of ``bounds`` -> (grid_n², 2) [m]."""
    (x0, y0), (x1, y1) = ((float(a), float(b)) for a, b in bounds)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(
            f"bounds must be ((xmin, ymin), (xmax, ymax)) with max > min; got {bounds}"
        )
    if grid_n < 1:
        raise ValueError(f"grid_n must be >= 1; got {grid_n}")
    k = (np.arange(grid_n) + 0.5) / grid_n
    gx, gy = np.meshgrid(x0 + k * (x1 - x0), y0 + k * (y1 - y0))
    return np.column_stack((gx.ravel(), gy.ravel()))


def coastline(chart) -> list[np.ndarray]:
    """0.5 contour of the water mask sampled at cell centres -> list of (n, 2) strips [m]."""
    water = np.asarray(chart.water, float)
    if water.min() == water.max():
        return []
    import contourpy  # a dependency of matplotlib

    ny, nx = water.shape
    x0, y0 = chart.origin_xy
    res = float(chart.resolution_m)
    xs = x0 + (np.arange(nx) + 0.5) * res
    ys = y0 + (np.arange(ny) + 0.5) * res
    lines = contourpy.contour_generator(xs, ys, water).lines(0.5)
    # contourpy types lines() as the union of every line type; the default (Separate) is a
    # list of (n, 2) arrays.
    return [np.asarray(ln, float) for ln in lines if len(ln) > 1]  # type: ignore[arg-type]


def vortex_field_states(field, t_s: float) -> np.ndarray:
    """(V, 6) vortex states of every MovingVortexField inside ``field`` at ``t_s``.

    A composite field (one with ``fields``) is opened in place, depth first, so the
    vortices come in the order the field sums them.
    """
    stack, rows = [field], []
    while stack:
        f = stack.pop(0)
        if hasattr(f, "fields"):
            stack[:0] = list(f.fields)
        elif hasattr(f, "states_at"):
            rows.append(np.asarray(f.states_at(float(t_s)), float).reshape(-1, 6))
    return np.concatenate(rows) if rows else np.zeros((0, 6))
