"""The minimum-time reference: Zermelo closed forms and a level-set solver.

Any planner's travel time is bounded below by the time-optimal (Zermelo) solution for the
same vehicle speed F in the same current ``v(x, t)``. This module gives that bound

* in closed form for a uniform current (straight line) and for a linear shear ``u = s y``
  (Zermelo's navigation law, ``tan θ(t) = tan θ0 - s t``);
* for an arbitrary known current with static land and moving no-fly disks, by the
  level-set method of Lolla et al. (Ocean Dynamics 64, 2014)::

      ∂φ/∂t + F |∇φ| + v(x, t)·∇φ = 0,    φ(x, t0) = |x - x_start| - r0,

  whose zero level set is the front of the reachable set. The minimum time is the first t
  with φ(goal, t) <= 0 and the optimal path is the backward integral of
  ``dx/dt = v + F ∇φ/|∇φ|`` from the goal. Obstacles enter as φ <- max(φ, ψ_obs) after
  every step, with ψ_obs > 0 inside.

The level-set solver uses ``hj_reachability`` (JAX), an optional extra: ``pip install -e
".[oracle]"``. JAX is imported only inside :func:`minimum_time_level_set`, so importing this
module (and the closed forms) never needs it.

Settings that are accurate enough (``docs/architecture.md``, "The minimum-time reference"):
WENO5 + TVD-RK3 (``accuracy="very_high"``); never first order (+15-21 % off). The start disk
of radius r0 gives the front a head start of about r0 / ground speed, which is added back here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from scipy import optimize

from planner.currents import (
    CurrentField,
    GriddedCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
)

__all__ = [
    "LevelSetResult",
    "ZermeloShearSolution",
    "minimum_time_level_set",
    "tangent_arc_tangent_length",
    "zermelo_linear_shear",
    "zermelo_uniform_heading",
    "zermelo_uniform_time",
]

_ORACLE_HINT = (
    "the level-set minimum-time reference needs the optional 'oracle' extra "
    '(jax, hj-reachability): pip install -e ".[oracle]"'
)


def _as_point(p: Any, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (2,) point [m]; got {p!r}")
    return a


def _check_speed(speed: float) -> float:
    if not np.isfinite(speed) or speed <= 0:
        raise ValueError(f"vehicle speed must be > 0 m/s; got {speed}")
    return float(speed)


# --------------------------------------------------------------------------------------
# Zermelo closed forms
# --------------------------------------------------------------------------------------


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
    a_pt = _as_point(start, "start")
    b_pt = _as_point(goal, "goal")
    c = _as_point(current, "current")
    f = _check_speed(speed)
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
    a_pt = _as_point(start, "start")
    b_pt = _as_point(goal, "goal")
    f = _check_speed(speed)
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
    a = _as_point(start, "start")
    b = _as_point(goal, "goal")
    c = _as_point(centre, "centre")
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


# --------------------------------------------------------------------------------------
# Level-set solver (hj_reachability, JAX; optional)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LevelSetResult:
    """Result of :func:`minimum_time_level_set`.

    Attributes:
        time_s: minimum travel time T* [s] (start-disk bias corrected); ``inf`` if the goal
            was not reached within the horizon.
        path: (n, 2) optimal path from start to goal [m] (empty (0, 2) if not reached).
        path_times_s: (n,) absolute times of the path points [s].
        raw_time_s: first time the zero level set reaches the goal, minus the departure
            time, before the start-disk correction [s].
        start_radius_m: r0 of the initial disk [m].
        reached: whether the goal was reached within the horizon.
        x_m, y_m: grid coordinates (nx,), (ny,) [m].
        times_s: (nt,) absolute times of the stored value functions [s] (if kept).
        values: (nt, nx, ny) value functions φ (``values[k, i, j]`` at ``(x_m[i], y_m[j])``,
            hj_reachability's "ij" layout) if ``keep_values``; otherwise None.
    """

    time_s: float
    path: np.ndarray
    path_times_s: np.ndarray
    raw_time_s: float
    start_radius_m: float
    reached: bool
    x_m: np.ndarray
    y_m: np.ndarray
    times_s: np.ndarray | None = None
    values: np.ndarray | None = None


def _import_oracle() -> tuple[Any, Any, Any]:
    try:
        import hj_reachability as hj
        import jax
        import jax.numpy as jnp
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(_ORACLE_HINT) from exc
    return jax, jnp, hj


def _jnp_lamb_oseen_sum(jnp: Any, state: Any, st: Any) -> Any:
    """Sum of Lamb-Oseen vortices (Eq. 10) at one point; ``st`` (V, 6) vortex states.

    The jnp twin of :func:`planner.currents.lamb_oseen_velocity` (same regularisation at
    the centre, via ``-expm1(-s)/s`` and its Taylor series for small s = r²/δ²).
    """
    dx = state[0] - st[:, 0]
    dy = state[1] - st[:, 1]
    delta2 = st[:, 5] * st[:, 5]
    s = (dx * dx + dy * dy) / delta2
    # float32 in JAX: switch to the series 1 - s/2 + s²/6 well before expm1 loses digits.
    small = s < 1e-4
    s_safe = jnp.where(small, 1.0, s)
    ratio = jnp.where(small, 1.0 - 0.5 * s + s * s / 6.0, -jnp.expm1(-s_safe) / s_safe)
    k = st[:, 4] / (2.0 * jnp.pi) * ratio / delta2
    return jnp.stack((jnp.sum(-k * dy), jnp.sum(k * dx)))


def _jnp_vortex_states(jnp: Any, times: Any, states: Any, t: Any) -> Any:
    """jnp twin of :meth:`MovingVortexField.states_at` for a scalar time -> (V, 6)."""
    if times.shape[0] == 1:
        base = states[0]
        dt = t - times[0]
    else:
        k = jnp.clip(jnp.searchsorted(times, t, side="right") - 1, 0, times.shape[0] - 2)
        t_lo, t_hi = times[k], times[k + 1]
        w = jnp.clip((t - t_lo) / (t_hi - t_lo), 0.0, 1.0)
        base = states[k] * (1.0 - w) + states[k + 1] * w
        dt = t - jnp.clip(t, times[0], times[-1])
    return base.at[:, 0].add(base[:, 2] * dt).at[:, 1].add(base[:, 3] * dt)


def _jnp_trilinear(jnp: Any, t_ax: Any, y_ax: Any, x_ax: Any, table: Any, state: Any, t: Any):
    """Linear interpolation of ``table`` (nt, ny, nx, 2) at (t, y, x), held at the edges."""

    def locate(ax: Any, q: Any) -> tuple[Any, Any]:
        if ax.shape[0] == 1:
            return jnp.array(0), jnp.array(0.0)
        q = jnp.clip(q, ax[0], ax[-1])
        i = jnp.clip(jnp.searchsorted(ax, q, side="right") - 1, 0, ax.shape[0] - 2)
        return i, (q - ax[i]) / (ax[i + 1] - ax[i])

    it, wt = locate(t_ax, t)
    iy, wy = locate(y_ax, state[1])
    ix, wx = locate(x_ax, state[0])
    nt, ny, nx = table.shape[:3]
    out = 0.0
    for dt_, ft in ((0, 1 - wt), (1, wt)):
        for dy_, fy in ((0, 1 - wy), (1, wy)):
            for dx_, fx in ((0, 1 - wx), (1, wx)):
                v = table[
                    jnp.minimum(it + dt_, nt - 1),
                    jnp.minimum(iy + dy_, ny - 1),
                    jnp.minimum(ix + dx_, nx - 1),
                ]
                out = out + ft * fy * fx * v
    return out


def _jnp_current(
    jnp: Any, current: CurrentField, x_m: np.ndarray, y_m: np.ndarray, times: np.ndarray
) -> Callable[[Any, Any], Any]:
    """A JAX function ``(state (2,), t) -> (2,)`` equal to ``current.velocity``.

    ``CurrentField`` is numpy, so the fields of :mod:`planner.currents` are re-expressed in
    jnp from their parameters: zero, uniform, sums, the moving Lamb-Oseen vortices (from
    their state samples, as :meth:`MovingVortexField.states_at`) and gridded data. Any other
    field is tabulated on the solver grid at the output times and interpolated linearly in
    space and time (exact at the nodes).
    """
    if isinstance(current, ZeroCurrent):
        return lambda state, t: jnp.zeros(2, dtype=state.dtype)
    if isinstance(current, UniformCurrent):
        c = jnp.asarray(current.velocity_mps, dtype=jnp.float32)
        return lambda state, t: c
    if isinstance(current, SumCurrent):
        parts = [_jnp_current(jnp, f, x_m, y_m, times) for f in current.fields]
        if not parts:
            return lambda state, t: jnp.zeros(2, dtype=state.dtype)

        def summed(state: Any, t: Any) -> Any:
            out = parts[0](state, t)
            for p in parts[1:]:
                out = out + p(state, t)
            return out

        return summed
    if isinstance(current, MovingVortexField):
        vt = jnp.asarray(current.times_s, dtype=jnp.float32)
        vs = jnp.asarray(current.states, dtype=jnp.float32)
        if vs.shape[1] == 0:
            return lambda state, t: jnp.zeros(2, dtype=state.dtype)
        return lambda state, t: _jnp_lamb_oseen_sum(jnp, state, _jnp_vortex_states(jnp, vt, vs, t))
    if isinstance(current, GriddedCurrent):
        gx = np.asarray(current.x_m, float)
        gy = np.asarray(current.y_m, float)
        gt = np.atleast_1d(np.asarray(current.t_s, float))
        u = np.asarray(current.u, float).reshape(gt.size, gy.size, gx.size)
        v = np.asarray(current.v, float).reshape(gt.size, gy.size, gx.size)
        table = jnp.asarray(np.stack((u, v), -1), dtype=jnp.float32)
        axes = [jnp.asarray(a, dtype=jnp.float32) for a in (gt, gy, gx)]
        return lambda state, t: _jnp_trilinear(jnp, axes[0], axes[1], axes[2], table, state, t)
    # Generic field: tabulate on the solver's own nodes.
    gx_, gy_ = np.meshgrid(x_m, y_m)
    pts = np.stack((gx_, gy_), -1)
    vel = np.stack([current.velocity(pts, float(t)) for t in times])  # (nt, ny, nx, 2)
    table = jnp.asarray(vel, dtype=jnp.float32)
    axes = [jnp.asarray(a, dtype=jnp.float32) for a in (times, y_m, x_m)]
    return lambda state, t: _jnp_trilinear(jnp, axes[0], axes[1], axes[2], table, state, t)


def _free_mask(static_land: Any, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray | None:
    """Water mask (nx, ny) in "ij" layout from a chart, an ``is_free`` callable or a grid."""
    if static_land is None:
        return None
    gx, gy = np.meshgrid(x_m, y_m, indexing="ij")
    pts = np.stack((gx, gy), -1)
    if hasattr(static_land, "is_free"):
        free = np.asarray(static_land.is_free(pts), dtype=bool)
    elif callable(static_land):
        free = np.asarray(static_land(pts), dtype=bool)
    else:
        grid = np.asarray(static_land, dtype=bool)
        if grid.shape != (y_m.size, x_m.size):
            raise ValueError(
                "a boolean static_land grid must have shape (ny, nx) = "
                f"{(y_m.size, x_m.size)} (rows = y, True = water); got {grid.shape}"
            )
        free = grid.T
    if free.shape != gx.shape:
        raise ValueError(f"static_land.is_free returned shape {free.shape}, expected {gx.shape}")
    return free


def _land_level_set(free: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """Signed distance ψ (nx, ny): > 0 in land, < 0 in water, zero midway between cells."""
    from scipy.ndimage import distance_transform_edt

    land = ~free
    if not land.any():
        return np.full(free.shape, -np.inf)
    d_in_land = distance_transform_edt(land, sampling=(dx, dy))
    d_in_water = distance_transform_edt(free, sampling=(dx, dy))
    return np.where(land, d_in_land, -d_in_water) - np.where(land, 0.5, -0.5) * min(dx, dy)


def _bilinear(values: np.ndarray, x_m: np.ndarray, y_m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of ``values`` (..., nx, ny) at one point p (2,) -> (...)."""
    dx, dy = x_m[1] - x_m[0], y_m[1] - y_m[0]
    fx = np.clip((p[0] - x_m[0]) / dx, 0.0, x_m.size - 1.000001)
    fy = np.clip((p[1] - y_m[0]) / dy, 0.0, y_m.size - 1.000001)
    i, j = int(fx), int(fy)
    wx, wy = fx - i, fy - j
    return (
        values[..., i, j] * (1 - wx) * (1 - wy)
        + values[..., i + 1, j] * wx * (1 - wy)
        + values[..., i, j + 1] * (1 - wx) * wy
        + values[..., i + 1, j + 1] * wx * wy
    )


def minimum_time_level_set(
    current: CurrentField,
    start: Any,
    goal: Any,
    speed: float,
    bounds: Any,
    *,
    t_max_s: float,
    dt_s: float = 2.0,
    grid_n: int = 201,
    t_start_s: float = 0.0,
    static_land: Any = None,
    moving_disks: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
    accuracy: str = "very_high",
    start_radius_m: float | None = None,
    chunk_steps: int = 25,
    keep_values: bool = False,
) -> LevelSetResult:
    """Minimum travel time and optimal path by the level-set method (Lolla et al. 2014).

    Solves ``∂φ/∂t + F |∇φ| + v(x, t)·∇φ = 0`` forward in time from
    ``φ(x, t0) = |x - start| - r0`` with ``hj_reachability`` (control set the ball of
    radius F, ``control_mode="max"``, the current as the open-loop dynamics), applying
    ``φ <- max(φ, ψ_land, ψ_disks(t))`` after every time step. The solve runs in chunks of
    ``chunk_steps`` output steps and stops at the first chunk in which φ(goal) <= 0.

    T* is the first zero crossing of φ(goal, t) (linear in t between output steps) plus
    the start-disk correction r0 / (F + v(start, t0)·n̂), the time the front of a point
    source takes to reach the circle |x - start| = r0 along the optimal departure normal
    n̂ (first order in r0; exact for a uniform current). The path is integrated
    backward from the goal with Heun steps of ``dx/dt = v + F ∇φ/|∇φ|`` through the stored
    value functions (∇φ by central differences, bilinear in space and linear in time).

    Args:
        current: the known current (absolute time) [m/s]. Zero, uniform, sum, moving
            Lamb-Oseen vortex and gridded fields are evaluated exactly in JAX; any other
            field is tabulated on the grid at the output times.
        start, goal: (2,) points [m].
        speed: F, vehicle speed through the water [m/s].
        bounds: ((x_min, y_min), (x_max, y_max)) of the computational box [m], the
            convention of ``Chart.bounds``; it should contain the optimal path.
        t_max_s: horizon after departure [s] (rounded up to a whole chunk).
        dt_s: spacing of the stored value functions [s] (the solver's internal step is set
            by the CFL condition, not by this).
        grid_n: nodes per axis (201 is about 0.5 % above the grid limit in a vortex field).
        t_start_s: departure time (absolute mission time) [s].
        static_land: None, a chart (object with ``is_free(xy) -> bool``), an ``is_free``
            callable, or a boolean (ny, nx) grid on the solver nodes (True = water).
        moving_disks: None or ``t -> (centres (K, 2), radii (K,))`` in numpy; tabulated at
            steps of min(dt_s, 1 s) and interpolated linearly in time (exact for
            constant-velocity motion).
        accuracy: hj_reachability preset; "very_high" = WENO5 + TVD-RK3 (default).
        start_radius_m: r0 [m]; default 3 grid spacings.
        chunk_steps: output steps per ``hj.solve`` call.
        keep_values: keep all value functions in the result (memory: nt × grid_n² × 4 B).

    Returns:
        :class:`LevelSetResult`.

    Raises:
        ImportError: if the ``oracle`` extra (jax, hj-reachability) is not installed.
        ValueError: for bad arguments, or a start/goal outside the box or in an obstacle.
    """
    start_xy = _as_point(start, "start")
    goal_xy = _as_point(goal, "goal")
    f = _check_speed(speed)
    bad_bounds = f"bounds must be ((x_min, y_min), (x_max, y_max)); got {bounds!r}"
    try:
        (x_lo, y_lo), (x_hi, y_hi) = (tuple(map(float, b)) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(bad_bounds) from None
    if not (x_hi > x_lo and y_hi > y_lo):
        raise ValueError(bad_bounds)
    for name, p in (("start", start_xy), ("goal", goal_xy)):
        if not (x_lo <= p[0] <= x_hi and y_lo <= p[1] <= y_hi):
            raise ValueError(f"{name} {p.tolist()} lies outside the bounds {bounds!r}")
    if grid_n < 11:
        raise ValueError(f"grid_n must be >= 11; got {grid_n}")
    if not (t_max_s > 0 and dt_s > 0):
        raise ValueError(f"t_max_s and dt_s must be > 0; got {t_max_s}, {dt_s}")
    if accuracy == "low":
        raise ValueError('accuracy="low" (first order) is 15-21 % off; use "high" or "very_high"')
    if accuracy not in ("medium", "high", "very_high"):
        raise ValueError(f"accuracy must be 'medium', 'high' or 'very_high'; got {accuracy!r}")
    if chunk_steps < 1:
        raise ValueError(f"chunk_steps must be >= 1; got {chunk_steps}")

    jax, jnp, hj = _import_oracle()

    x_m = np.linspace(x_lo, x_hi, grid_n)
    y_m = np.linspace(y_lo, y_hi, grid_n)
    dx, dy = x_m[1] - x_m[0], y_m[1] - y_m[0]
    r0 = 3.0 * max(dx, dy) if start_radius_m is None else float(start_radius_m)
    if r0 <= 0:
        raise ValueError(f"start_radius_m must be > 0; got {start_radius_m}")
    n_out = int(np.ceil(t_max_s / dt_s))
    n_chunks = int(np.ceil(n_out / chunk_steps))
    out_times = t_start_s + dt_s * np.arange(n_chunks * chunk_steps + 1)

    grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(
        hj.sets.Box(np.array([x_lo, y_lo]), np.array([x_hi, y_hi])), (grid_n, grid_n)
    )
    velocity = _jnp_current(jnp, current, x_m, y_m, out_times)

    # hj is imported at run time (the optional oracle extra): a base mypy cannot resolve.
    class _VehicleInCurrent(hj.ControlAndDisturbanceAffineDynamics):  # type: ignore[name-defined]
        """dx/dt = v(x, t) + u, |u| <= F (no disturbance)."""

        def __init__(self) -> None:
            super().__init__(
                control_mode="max",
                disturbance_mode="min",
                control_space=hj.sets.Ball(jnp.zeros(2), jnp.asarray(f)),
                disturbance_space=hj.sets.Box(jnp.zeros(1), jnp.zeros(1)),
            )

        def open_loop_dynamics(self, state: Any, time: Any) -> Any:
            return velocity(state, time)

        def control_jacobian(self, state: Any, time: Any) -> Any:
            return jnp.eye(2)

        def disturbance_jacobian(self, state: Any, time: Any) -> Any:
            return jnp.zeros((2, 1))

        # Names used on hj_reachability's main branch.
        control_directions = control_jacobian
        disturbance_directions = disturbance_jacobian

    dynamics = _VehicleInCurrent()

    # Obstacles: ψ > 0 inside; applied after each step as φ <- max(φ, ψ).
    free = _free_mask(static_land, x_m, y_m)
    psi_land = None if free is None else _land_level_set(free, dx, dy)
    if psi_land is not None:
        for name, p in (("start", start_xy), ("goal", goal_xy)):
            if _bilinear(psi_land, x_m, y_m, p) > 0:
                raise ValueError(f"{name} {p.tolist()} lies on land")
    disk_tab = None
    if moving_disks is not None:
        h_tab = min(dt_s, 1.0)
        tab_t = t_start_s + h_tab * np.arange(int(np.ceil((out_times[-1] - t_start_s) / h_tab)) + 1)
        cs, rs = zip(*(moving_disks(float(t)) for t in tab_t), strict=True)
        cs = np.asarray(cs, float).reshape(len(tab_t), -1, 2)
        rs = np.asarray(rs, float).reshape(len(tab_t), -1)
        if cs.shape[1] > 0:
            # The goal may be covered at some times (the front then waits); the start not.
            if np.any(np.hypot(*(cs[0] - start_xy).T) < rs[0]):
                raise ValueError(f"start {start_xy.tolist()} lies in a moving disk at departure")
            disk_tab = (
                jnp.asarray(tab_t, jnp.float32),
                jnp.asarray(cs, jnp.float32),
                jnp.asarray(rs, jnp.float32),
            )
    gx = grid.states[..., 0]
    gy = grid.states[..., 1]
    psi_land_j = None if psi_land is None else jnp.asarray(psi_land, jnp.float32)

    def postprocess(t: Any, v: Any) -> Any:
        if psi_land_j is not None:
            v = jnp.maximum(v, psi_land_j)
        if disk_tab is not None:
            tt, cc, rr = disk_tab
            k = jnp.clip(jnp.searchsorted(tt, t, side="right") - 1, 0, tt.shape[0] - 2)
            w = jnp.clip((t - tt[k]) / (tt[k + 1] - tt[k]), 0.0, 1.0)
            c = cc[k] * (1 - w) + cc[k + 1] * w  # (K, 2)
            r = rr[k] * (1 - w) + rr[k + 1] * w  # (K,)
            ddx = gx[None] - c[:, 0, None, None]
            ddy = gy[None] - c[:, 1, None, None]
            d = jnp.sqrt(ddx * ddx + ddy * ddy)  # (K, nx, ny)
            v = jnp.maximum(v, jnp.max(r[:, None, None] - d, axis=0))
        return v

    settings = hj.SolverSettings.with_accuracy(accuracy, value_postprocessor=postprocess)
    phi0 = np.hypot(gx - start_xy[0], gy - start_xy[1]) - r0
    phi0 = postprocess(jnp.float32(t_start_s), jnp.asarray(phi0, jnp.float32))

    slices = [np.asarray(phi0)]
    goal_phi = [float(_bilinear(slices[0], x_m, y_m, goal_xy))]
    hit = None
    carry = phi0
    for c in range(n_chunks):
        times_c = jnp.asarray(out_times[c * chunk_steps : (c + 1) * chunk_steps + 1], jnp.float32)
        vals = hj.solve(settings, dynamics, grid, times_c, carry, progress_bar=False)
        carry = vals[-1]
        vals_np = np.asarray(vals[1:])
        for v in vals_np:
            slices.append(v)
            goal_phi.append(float(_bilinear(v, x_m, y_m, goal_xy)))
            if hit is None and goal_phi[-1] <= 0.0:
                hit = len(slices) - 1
        if hit is not None:
            break
    values = np.stack(slices)
    times = out_times[: values.shape[0]]

    if hit is None:
        empty = np.zeros((0, 2))
        return LevelSetResult(
            float("inf"), empty, np.zeros(0), float("inf"), r0, False, x_m, y_m,
            times if keep_values else None, values if keep_values else None,
        )  # fmt: skip
    if hit == 0:
        raise ValueError("the goal lies inside the start disk; use a smaller start_radius_m")
    p0, p1 = goal_phi[hit - 1], goal_phi[hit]
    t_hit = times[hit - 1] + dt_s * p0 / (p0 - p1)

    path, path_t = _backtrack(current, values, times, x_m, y_m, goal_xy, start_xy, t_hit, f, r0)
    # Start-disk bias: the front left the circle |x - start| = r0 at t0, a head start of
    # r0 over the front's normal speed F + v·n̂ there. n̂ is the outward normal where the
    # optimal path leaves the circle (the backtrack's last point), which is the optimal
    # heading, not the track direction (they differ in a cross-current).
    n_dep = path[1] - start_xy if path.shape[0] > 2 else goal_xy - start_xy
    n_dep = n_dep / max(np.hypot(*n_dep), 1e-12)
    c0 = np.asarray(current.velocity(start_xy, t_start_s), float)
    normal_speed = f + float(c0 @ n_dep)
    correction = r0 / normal_speed if normal_speed > 1e-9 else 0.0
    raw = float(t_hit - t_start_s)
    path_t = path_t + correction
    path_t[0] = t_start_s
    return LevelSetResult(
        raw + correction, path, path_t, raw, r0, True, x_m, y_m,
        times if keep_values else None, values if keep_values else None,
    )  # fmt: skip


def _backtrack(
    current: CurrentField,
    values: np.ndarray,
    times: np.ndarray,
    x_m: np.ndarray,
    y_m: np.ndarray,
    goal: np.ndarray,
    start: np.ndarray,
    t_hit: float,
    speed: float,
    r0: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Optimal path by backward integration of ``dx/dt = v + F ∇φ/|∇φ|`` from the goal.

    Returns the path (n, 2) from start to goal and the (uncorrected) absolute times (n,).
    """
    dx, dy = x_m[1] - x_m[0], y_m[1] - y_m[0]
    t0, dt = times[0], times[1] - times[0]
    cache: dict[int, np.ndarray] = {}

    def grad_slice(k: int) -> np.ndarray:
        if k not in cache:
            if len(cache) > 8:
                cache.pop(next(iter(cache)))
            gxs, gys = np.gradient(values[k], dx, dy)
            cache[k] = np.stack((gxs, gys))
        return cache[k]

    def rhs(p: np.ndarray, t: float) -> np.ndarray:
        u = (t - t0) / dt
        k = int(np.clip(np.floor(u), 0, len(times) - 2))
        w = float(np.clip(u - k, 0.0, 1.0))
        g = (1 - w) * _bilinear(grad_slice(k), x_m, y_m, p) + w * _bilinear(
            grad_slice(k + 1), x_m, y_m, p
        )
        n = np.hypot(*g)
        heading = g / n if n > 1e-12 else np.zeros(2)
        return np.asarray(current.velocity(p, t), float) + speed * heading

    c_goal = np.hypot(*np.asarray(current.velocity(goal, t_hit), float))
    h = 0.25 * min(dx, dy) / (speed + c_goal + 1e-9)
    pts, ts = [goal.copy()], [t_hit]
    p, t = goal.copy(), float(t_hit)
    max_steps = int(4 * (t_hit - t0) / h) + 100
    for _ in range(max_steps):
        if np.hypot(*(p - start)) <= r0 or t <= t0:
            break
        step = min(h, t - t0)
        k1 = rhs(p, t)
        pp = p - step * k1
        k2 = rhs(pp, t - step)
        p = p - 0.5 * step * (k1 + k2)
        t -= step
        pts.append(p.copy())
        ts.append(t)
    pts.append(start.copy())
    ts.append(t0)
    return np.asarray(pts[::-1]), np.asarray(ts[::-1])
