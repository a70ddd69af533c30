"""The minimum-time reference for any known current: the level-set method.

For an arbitrary known current with static land and moving no-fly disks, the front of the
set a vehicle of speed F can reach is the zero level set of φ (Lolla et al., Ocean
Dynamics 64, 2014)::

    ∂φ/∂t + F |∇φ| + v(x, t)·∇φ = 0,    φ(x, t0) = |x - x_start| - r0.

The minimum time is the first t with φ(goal, t) <= 0 and the optimal path is the backward
integral of ``dx/dt = v + F ∇φ/|∇φ|`` from the goal. Obstacles enter as φ <- max(φ, ψ_obs)
after every step, with ψ_obs > 0 inside.

The solver uses ``hj_reachability`` (JAX), an optional extra: ``pip install -e
".[oracle]"``. JAX is imported only inside :func:`minimum_time_level_set`, so importing this
module never needs it; :mod:`planner.optimal.jax_currents` hands the current to JAX.

Settings that are accurate enough (``docs/architecture.md``, "The minimum-time reference"):
WENO5 + TVD-RK3 (``accuracy="very_high"``); never first order (+15-21 % off). The start disk
of radius r0 gives the front a head start of about r0 / ground speed, which is added back here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.currents.fields import CurrentField
from planner.optimal.jax_currents import jnp_current
from planner.optimal.zermelo import as_point, check_speed

__all__ = ["LevelSetResult", "minimum_time_level_set"]

_ORACLE_HINT = (
    "the level-set minimum-time reference needs the optional 'oracle' extra "
    '(jax, hj-reachability): pip install -e ".[oracle]"'
)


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
    start_xy = as_point(start, "start")
    goal_xy = as_point(goal, "goal")
    f = check_speed(speed)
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
    velocity = jnp_current(jnp, current, x_m, y_m, out_times)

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
