"""The compiled crab-model flight of :func:`auvsim.vehicle.long_range.fly_path_long_range`.

When the truth is a :class:`~planner.currents.fields.GriddedCurrent` (every long-range
mission), the whole step loop runs here in numba: the LOS point on the path, the current at
the vehicle (the arithmetic of :func:`auvsim.vehicle.long_range.point_sampler`), the crab
angle, the midpoint rule, the goal circle and the projection back onto the path. It is the
Python loop's arithmetic line for line, and so the same track to the bit
(``tests/auvsim/vehicle/test_long_range.py``). A 4-day mission at 60 s steps is 5760 steps,
each with two current samples and three projections: 2 s of Python, 0.05 s here.

Compiled with ``cache=True`` on the first long-range flight.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from planner.currents.gridded_kernel import count_at_most, grid_cell

__all__ = ["compiled_nearest_segment", "fly_gridded", "nearest_segment"]


def _current(xs, ys, ts, u, v, x, y, t):
    """The gridded current at one point, as ``point_sampler``'s ``gridded`` sums it."""
    ix, fx = grid_cell(xs, x)
    iy, fy = grid_cell(ys, y)
    cu = 0.0
    cv = 0.0
    n_slices = 1 if ts.shape[0] == 1 else 2
    it, ft = 0, 0.0
    if n_slices == 2:
        it, ft = grid_cell(ts, t)
    for j in range(n_slices):
        if n_slices == 1:
            k, wt = 0, 1.0
        elif j == 0:
            k, wt = it, 1.0 - ft
        else:
            k, wt = it + 1, ft
        w00, w01 = wt * (1 - fy) * (1 - fx), wt * (1 - fy) * fx
        w10, w11 = wt * fy * (1 - fx), wt * fy * fx
        cu += (w00 * u[k, iy, ix] + w01 * u[k, iy, ix + 1] + w10 * u[k, iy + 1, ix]
               + w11 * u[k, iy + 1, ix + 1])  # fmt: skip
        cv += (w00 * v[k, iy, ix] + w01 * v[k, iy, ix + 1] + w10 * v[k, iy + 1, ix]
               + w11 * v[k, iy + 1, ix + 1])  # fmt: skip
    return cu, cv


def nearest_segment(p, tangent, seg_len, s0, x, y, s_min):
    """(segment, foot's arc on it, distance) of the nearest foot of (x, y) on the polyline
    at arc >= ``s_min``; the last segment with an infinite distance when none qualifies.

    ``p`` (n, 2) segment starts, ``tangent`` (n, 2) unit directions, ``seg_len`` (n,) and
    ``s0`` (n,) each segment's length and starting arc [m]. Shared by the Python flight
    (``_Polyline.project``, compiled on its own) and this module's loop.
    """
    best, k_best, w_best = math.inf, -1, 0.0
    n = seg_len.shape[0]
    for k in range(n):
        r0, r1 = x - p[k, 0], y - p[k, 1]
        w = r0 * tangent[k, 0] + r1 * tangent[k, 1]
        w = min(max(w, 0.0), seg_len[k])
        if s0[k] + w < s_min:
            continue
        d = math.hypot(x - (p[k, 0] + tangent[k, 0] * w), y - (p[k, 1] + tangent[k, 1] * w))
        if d < best:
            best, k_best, w_best = d, k, w
    if k_best < 0:
        k = n - 1
        w = (x - p[k, 0]) * tangent[k, 0] + (y - p[k, 1]) * tangent[k, 1]
        return k, min(max(w, 0.0), seg_len[k]), math.inf
    return k_best, w_best, best


def _project(p, tangent, seg_len, s0, x, y, s_min):
    """``_Polyline.project``: (arc length, signed cross-track) of the nearest foot."""
    k, w, d = nearest_segment(p, tangent, seg_len, s0, x, y, s_min)
    side = tangent[k, 0] * (y - p[k, 1]) - tangent[k, 1] * (x - p[k, 0])
    return s0[k] + w, math.copysign(d, side)


def _ground_velocity(p, tangent, seg_len, s0, grid, x, y, t, s_min, speed, lookahead):
    """``_ground_velocity``: ground and water velocity of the crab model at (x, y, t)."""
    xs, ys, ts, u, v = grid
    s, _ = _project(p, tangent, seg_len, s0, x, y, s_min)
    s = max(s + lookahead, 0.0)  # _Polyline.at
    k = min(count_at_most(s0, s) - 1, seg_len.shape[0] - 1)
    tx = p[k, 0] + tangent[k, 0] * (s - s0[k])
    ty = p[k, 1] + tangent[k, 1] * (s - s0[k])
    d0, d1 = tx - x, ty - y
    n = math.hypot(d0, d1)
    if n < 1e-9:
        d0, d1 = tangent[-1, 0], tangent[-1, 1]
    else:
        d0, d1 = d0 / n, d1 / n
    c0, c1 = _current(xs, ys, ts, u, v, x, y, t)
    along = c0 * d0 + c1 * d1  # crab_water_velocity
    q0, q1 = c0 - along * d0, c1 - along * d1
    p2 = q0 * q0 + q1 * q1
    v2 = speed * speed
    if p2 <= v2:
        r = math.sqrt(v2 - p2)
        w0, w1 = -q0 + r * d0, -q1 + r * d1
    else:
        f = speed / math.sqrt(p2)
        w0, w1 = -q0 * f, -q1 * f
    return w0 + c0, w1 + c1, w0, w1


def _goal_entry(x0, y0, x1, y1, gx, gy, radius):
    """``_goal_entry``: fraction of the step where the goal circle is entered, or -1."""
    dp0, dp1 = x1 - x0, y1 - y0
    r0, r1 = x0 - gx, y0 - gy
    a = dp0 * dp0 + dp1 * dp1
    b = 2.0 * (r0 * dp0 + r1 * dp1)
    c = r0 * r0 + r1 * r1 - radius * radius
    if c <= 0:
        return 0.0
    disc = b * b - 4 * a * c
    if a <= 0 or disc < 0:
        return -1.0
    tau = (-b - math.sqrt(disc)) / (2 * a)
    return tau if 0.0 <= tau <= 1.0 else -1.0


def _fly_loop(p, tangent, seg_len, s0, length, grid, x, y, t, until, step, speed, lookahead,
              has_goal, gx, gy, radius, out):  # fmt: skip
    """The step loop; rows [t, x, y, wx, wy, s, cross] into ``out`` -> (rows, reached,
    arrival)."""
    s_prev, reached, arrival = 0.0, False, math.nan
    n = 0
    while t < until - 1e-9:
        dt = min(step, until - t)
        v1x, v1y, _, _ = _ground_velocity(
            p, tangent, seg_len, s0, grid, x, y, t, s_prev, speed, lookahead
        )
        mx, my = x + 0.5 * dt * v1x, y + 0.5 * dt * v1y
        v2x, v2y, w2x, w2y = _ground_velocity(
            p, tangent, seg_len, s0, grid, mx, my, t + 0.5 * dt, s_prev, speed, lookahead
        )
        nx, ny = x + dt * v2x, y + dt * v2y
        if has_goal:
            tau = _goal_entry(x, y, nx, ny, gx, gy, radius)
            if tau >= 0.0:
                arrival = t + tau * dt
                nx, ny = x + tau * dt * v2x, y + tau * dt * v2y
                dt = tau * dt
        x, y, t = nx, ny, t + dt
        s_prev, cross = _project(p, tangent, seg_len, s0, x, y, s_prev - lookahead)
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = t, x, y, w2x
        out[n, 4], out[n, 5], out[n, 6] = w2y, s_prev, cross
        n += 1
        if not math.isnan(arrival):
            break
        if s_prev >= length - 1e-6 or math.hypot(x - p[-1, 0], y - p[-1, 1]) < 1.0:
            reached = True
            break
    return n, reached, arrival


@functools.cache
def _compiled():
    """The compiled step loop. Its helpers are rebound to their numba versions in this
    module's namespace, which is where numba resolves the loop's global calls (each is
    compiled on its first call, so a caller of one helper compiles only that one)."""
    import numba

    jit = numba.njit(cache=True, nogil=True)
    for f in (nearest_segment, _current, _project, _ground_velocity, _goal_entry):
        globals()[f.__name__] = jit(f)
    return jit(_fly_loop)


def compiled_nearest_segment():
    """The numba version of :func:`nearest_segment` (``_Polyline.project``'s loop)."""
    _compiled()
    return globals()["nearest_segment"]


def fly_gridded(line, grid, xy, t0_s, until_s, step_s, speed_mps, lookahead_m, goal, radius_m):
    """The compiled flight -> (t, xy, water velocity, progress, cross, reached, arrival).

    ``line``: the path's ``_Polyline``; ``grid``: (x (nx,), y (ny,), t (nt,), u, v
    (nt, ny, nx)) of the truth, as ``point_sampler`` reads it.
    """
    n_max = int(math.ceil((until_s - t0_s) / step_s)) + 2
    out = np.empty((max(n_max, 1), 7))
    has_goal = goal is not None
    gx, gy = (float(goal[0]), float(goal[1])) if has_goal else (0.0, 0.0)
    n, reached, arrival = _compiled()(
        line.p, line.tangent, line.seg_len, line.s0, float(line.length), grid,
        float(xy[0]), float(xy[1]), float(t0_s), float(until_s), float(step_s),
        float(speed_mps), float(lookahead_m), has_goal, gx, gy, float(radius_m), out,
    )  # fmt: skip
    rows = out[:n]
    return rows[:, 0], rows[:, 1:3], rows[:, 3:5], rows[:, 5], rows[:, 6], bool(reached), arrival
