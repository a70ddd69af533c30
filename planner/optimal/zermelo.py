"""Closed-form minimum times: Zermelo's problem where the answer has a formula.

Any planner's travel time is bounded below by the time-optimal (Zermelo) solution for the
same vehicle speed F in the same current. For simple currents that bound has a closed form:

* a uniform current: the straight line, its time the root of a quadratic
  (:func:`zermelo_uniform_time`, :func:`zermelo_uniform_heading`);
* the linear shear ``u = s y``: Zermelo's navigation law ``tan θ(t) = tan θ0 - s t``
  (:func:`zermelo_linear_shear`);
* still water around one disk: two tangents and an arc (:func:`tangent_arc_tangent_length`).

They are the exact answers the level-set solver (:mod:`planner.optimal.level_set`) and the planners
are tested against. :func:`as_point` and :func:`check_speed` check the inputs of both.
The reference as a whole is imported from :mod:`planner.optimal`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from scipy import optimize

__all__ = [
    "ZermeloShearSolution",
    "as_point",
    "check_speed",
    "tangent_arc_tangent_length",
    "zermelo_linear_shear",
    "zermelo_uniform_heading",
    "zermelo_uniform_time",
]


def as_point(p: Any, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (2,) point [m]; got {p!r}")
    return a


def check_speed(speed: float) -> float:
    if not np.isfinite(speed) or speed <= 0:
        raise ValueError(f"vehicle speed must be > 0 m/s; got {speed}")
    return float(speed)


def zermelo_uniform_time(start: Any, goal: Any, current: Any, speed: float) -> float:
    """Minimum travel time [s] from ``start`` to ``goal`` in a uniform current.

    With d = goal - start, the vehicle's ground velocity is d/T = c + F ĥ, so
    |d - c T| = F T, i.e. (F² - |c|²) T² + 2 (c·d) T - |d|² = 0, whose smallest positive
    root is ``T = [-c·d + sqrt((c·d)² + (F² - |c|²)|d|²)] / (F² - |c|²)``; the optimal path
    is the straight line. A current at least as fast as the vehicle can still carry it to
    some goals (the reachable set is then a cone); unreachable goals give ``inf``.

    Args:
        start, goal: (2,) points [m].
        current: (2,) current velocity [m/s].
        speed: F, vehicle speed through the water [m/s] (> 0).

    Returns:
        T [s] (0 for start == goal, ``inf`` if the goal cannot be reached).
    """
    a_pt = as_point(start, "start")
    b_pt = as_point(goal, "goal")
    c = as_point(current, "current")
    f = check_speed(speed)
    d = b_pt - a_pt
    dd = float(d @ d)
    if dd == 0.0:
        return 0.0
    cd = float(c @ d)
    a = f * f - float(c @ c)
    if abs(a) < 1e-12 * f * f:
        # |c| = F: the quadratic degenerates to 2 (c·d) T = |d|².
        return dd / (2.0 * cd) if cd > 0 else float("inf")
    disc = cd * cd + a * dd
    if disc < 0:
        return float("inf")
    roots = np.array([(-cd + np.sqrt(disc)) / a, (-cd - np.sqrt(disc)) / a])
    roots = roots[roots > 0]
    return float(roots.min()) if roots.size else float("inf")


def zermelo_uniform_heading(start: Any, goal: Any, current: Any, speed: float) -> float:
    """Optimal constant heading [rad, ENU, CCW from east] in a uniform current.

    The heading of the water-relative velocity ``(d/T - c) / F`` with T from
    :func:`zermelo_uniform_time`. Raises ``ValueError`` if the goal is unreachable.
    """
    t = zermelo_uniform_time(start, goal, current, speed)
    if not np.isfinite(t):
        raise ValueError(
            f"goal {goal!r} is unreachable from {start!r} at {speed} m/s in current {current!r}"
        )
    d = np.asarray(goal, float) - np.asarray(start, float)
    if t == 0.0:
        return float(np.arctan2(d[1], d[0]))
    h = d / t - np.asarray(current, float)
    return float(np.arctan2(h[1], h[0]))


class ZermeloShearSolution(NamedTuple):
    """Time-optimal path in the linear shear ``u = s y, v = 0`` (unpacks as a 4-tuple).

    Attributes:
        time_s: minimum travel time T [s].
        theta0_rad: heading at departure [rad, CCW from east].
        thetaf_rad: heading on arrival [rad].
        path: (n, 2) points [m] at the equally spaced times ``linspace(0, T, n)``.
    """

    time_s: float
    theta0_rad: float
    thetaf_rad: float
    path: np.ndarray


def _shear_endpoint(
    a: np.ndarray, b: np.ndarray, x0: float, y0: float, s: float, f: float
) -> tuple[np.ndarray, np.ndarray]:
    """Position after steering from tan θ0 = a to tan θ = b (Zermelo, u = s y), cos θ > 0.

    With sec θ = sqrt(1 + tan²θ) and L(θ) = ln(sec θ + tan θ) = asinh(tan θ)::

        y = y0 - (F/s)(sec θ - sec θ0)
        x = x0 - (F/2s)[L(θ) - L(θ0)] + (F/2s)[sec θ tan θ - sec θ0 tan θ0]
               - (y0 + (F/s) sec θ0)(tan θ - tan θ0)
    """
    sa = np.sqrt(1.0 + a * a)
    sb = np.sqrt(1.0 + b * b)
    y = y0 - (f / s) * (sb - sa)
    x = (
        x0
        - (f / (2 * s)) * (np.arcsinh(b) - np.arcsinh(a))
        + (f / (2 * s)) * (sb * b - sa * a)
        - (y0 + (f / s) * sa) * (b - a)
    )
    return x, y


def _shear_branch(
    start: np.ndarray, goal: np.ndarray, s: float, f: float
) -> tuple[float, float, float] | None:
    """Smallest-time solution (T, tan θ0, tan θf) with cos θ > 0 throughout, or None."""
    x0, y0 = start
    scale = max(float(np.hypot(*(goal - start))), 1.0)
    theta_line = np.arctan2(goal[1] - start[1], goal[0] - start[0])
    t_line = scale / f
    best: tuple[float, float, float] | None = None
    guesses = []
    # The straight-line heading, then a fan of departure headings (multi-start: the two
    # equations can have several roots, e.g. paths that loop with the current).
    for th in np.concatenate(([theta_line], np.linspace(-1.45, 1.45, 13))):
        for t_fac in (1.0, 0.7, 1.5):
            a0 = np.tan(np.clip(th, -1.5, 1.5))
            guesses.append((a0, a0 - s * t_line * t_fac))

    def residual(z: np.ndarray) -> np.ndarray:
        x, y = _shear_endpoint(z[0], z[1], x0, y0, s, f)
        return np.array([x - goal[0], y - goal[1]]) / scale

    for g in guesses:
        sol = optimize.least_squares(residual, np.array(g), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if not sol.success or np.max(np.abs(sol.fun)) * scale > 1e-7 * scale:
            continue
        a, b = sol.x
        t = (a - b) / s
        if t <= 0:
            continue
        if best is None or t < best[0] - 1e-9:
            best = (float(t), float(a), float(b))
    return best


def zermelo_linear_shear(
    start: Any, goal: Any, shear_per_s: float, speed: float, n_path: int = 201
) -> ZermeloShearSolution:
    """Time-optimal crossing of the linear shear current ``u = s y, v = 0`` (Zermelo).

    Zermelo's navigation law for this flow is ``tan θ(t) = tan θ0 - s t``; integrating the
    kinematics gives the endpoint in closed form (see :func:`_shear_endpoint`) and
    ``T = (tan θ0 - tan θf) / s``. The two equations x(θf) = x_goal, y(θf) = y_goal are
    solved for (θ0, θf) by least squares from several starts; both heading branches
    (eastward, cos θ > 0, and westward by mirroring x, which flips the sign of s) are
    tried and the smallest positive T is returned.

    Args:
        start, goal: (2,) points [m] (y measured from the line of zero current).
        shear_per_s: s [1/s], nonzero (use :func:`zermelo_uniform_time` for s = 0).
        speed: F [m/s].
        n_path: number of path samples.

    Returns:
        :class:`ZermeloShearSolution` (T, θ0, θf, path). Raises ``ValueError`` if no
        solution is found (goal unreachable).
    """
    a_pt = as_point(start, "start")
    b_pt = as_point(goal, "goal")
    f = check_speed(speed)
    s = float(shear_per_s)
    if not np.isfinite(s) or s == 0.0:
        raise ValueError(f"shear_per_s must be finite and nonzero; got {shear_per_s}")
    if n_path < 2:
        raise ValueError(f"n_path must be >= 2; got {n_path}")
    if np.allclose(a_pt, b_pt):
        return ZermeloShearSolution(0.0, 0.0, 0.0, np.stack([a_pt, b_pt]))
    candidates = []
    east = _shear_branch(a_pt, b_pt, s, f)
    if east is not None:
        candidates.append((east, False))
    # Westward branch: mirror x about the start (x' = 2 x0 - x) so that u' = -s y.
    mirror = np.array([2 * a_pt[0] - b_pt[0], b_pt[1]])
    west = _shear_branch(a_pt, mirror, -s, f)
    if west is not None:
        candidates.append((west, True))
    if not candidates:
        raise ValueError(
            f"no Zermelo solution from {start!r} to {goal!r} in the shear s = {s} /s at {f} m/s"
        )
    (t, a, b), mirrored = min(candidates, key=lambda c: c[0][0])
    s_eff = -s if mirrored else s
    times = np.linspace(0.0, t, n_path)
    tan_theta = a - s_eff * times
    x, y = _shear_endpoint(np.full_like(times, a), tan_theta, a_pt[0], a_pt[1], s_eff, f)
    th0, thf = float(np.arctan(a)), float(np.arctan(b))
    if mirrored:
        x = 2 * a_pt[0] - x
        th0, thf = float(np.pi - th0), float(np.pi - thf)
        th0, thf = (float(np.angle(np.exp(1j * th))) for th in (th0, thf))
    path = np.stack([x, y], axis=-1)
    path[0], path[-1] = a_pt, b_pt
    return ZermeloShearSolution(float(t), th0, thf, path)


def tangent_arc_tangent_length(start: Any, goal: Any, centre: Any, radius: float) -> float:
    """Shortest path length [m] from ``start`` to ``goal`` around one disk (no current).

    If the segment misses the disk, the straight-line length; otherwise the two tangent
    segments plus the arc between the tangent points: ``t_A + t_B + R (γ - α_A - α_B)``
    with ``t = sqrt(|PC|² - R²)``, ``α = acos(R / |PC|)`` and γ the angle ACB.
    Divide by the speed for the minimum time.
    """
    a = as_point(start, "start")
    b = as_point(goal, "goal")
    c = as_point(centre, "centre")
    r = float(radius)
    if r <= 0:
        raise ValueError(f"radius must be > 0; got {radius}")
    da, db = np.hypot(*(a - c)), np.hypot(*(b - c))
    if da <= r or db <= r:
        raise ValueError("start and goal must lie outside the disk")
    ab = b - a
    u = np.clip(((c - a) @ ab) / (ab @ ab), 0.0, 1.0)
    if np.hypot(*(a + u * ab - c)) >= r:
        return float(np.hypot(*ab))
    gamma = np.arccos(np.clip(((a - c) @ (b - c)) / (da * db), -1.0, 1.0))
    arc = gamma - np.arccos(r / da) - np.arccos(r / db)
    return float(np.sqrt(da * da - r * r) + np.sqrt(db * db - r * r) + r * arc)
