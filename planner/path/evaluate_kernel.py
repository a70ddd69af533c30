"""The compiled path of Algorithm 1: one numba loop over a population of paths.

:func:`planner.path.evaluate.evaluate_paths` hands a population here when the forecast's current
can be written as ``uniform + moving Lamb-Oseen vortices`` (:func:`vortex_table`: the zero,
uniform, spatially uniform linear and moving-vortex fields and their sums, which is every
scenario's field); any other field goes to the numpy evaluator of :mod:`planner.path.evaluate`.

The kernel ``_algorithm1_compiled`` walks each path segment by segment exactly as the
reference loop :func:`planner.path.evaluate.path_travel_time_reference` does (same arithmetic,
the current written out as Eq. 10), but goes on past an infeasible segment to grade the
path. A :class:`~planner.chart.grid.Chart` is tested inside the loop on its grid (the chart's
supercover, with an early exit and a distance-transform shortcut far from land); any other
chart object is asked for all segments at once beforehand.

The kernels are compiled with ``cache=True`` (machine code kept on disk beside the module)
and always receive C-contiguous float64 arrays and a read-only water grid, so each compiles
one specialisation; ``auvsim.mission.warmup`` compiles them before a mission.
"""

from __future__ import annotations

import numpy as np

from planner.chart.grid import Chart
from planner.currents.fields import (
    LinearCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
)

__all__ = [
    "COMPILED_KERNELS",
    "HAVE_NUMBA",
    "evaluate_compiled",
    "grid_segment_free",
    "vortex_table",
]


try:  # numba compiles the per-path loop of Algorithm 1 (declared dependency; optional here)
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a hard dependency of the package
    HAVE_NUMBA = False


def vortex_table(field) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Express a field as ``uniform + moving Lamb-Oseen vortices`` for the compiled kernel.

    Returns (times (T,), states (T, V, 6), uniform (4,)) or None when the field is anything
    else (then the generic numpy evaluator is used). Vortex fields that are summed must share
    their sample times. ``uniform`` = ``[u, v, u̇, v̇]``: the spatially uniform part is
    ``(u, v) + (u̇, v̇) t`` (a :class:`LinearCurrent` without gradient, e.g. the mean-flow
    forecast ``b(t0) + ḃ (t - t0)``, folds into it as ``b(t0) - ḃ t0`` and ``ḃ``).
    """
    uniform = np.zeros(4)
    tables: list[MovingVortexField] = []
    stack = [field]
    while stack:
        f = stack.pop()
        if isinstance(f, SumCurrent):
            stack.extend(f.fields)
        elif isinstance(f, ZeroCurrent):
            pass
        elif isinstance(f, UniformCurrent):
            uniform[:2] += np.asarray(f.velocity_mps, dtype=float)
        elif isinstance(f, LinearCurrent) and not np.any(f.gradient_per_s):
            rate = np.asarray(f.rate_mps2, dtype=float)
            uniform[:2] += np.asarray(f.velocity_mps, dtype=float) - rate * float(f.t_ref_s)
            uniform[2:] += rate
        elif isinstance(f, MovingVortexField):
            tables.append(f)
        else:
            return None
    if not tables:
        return np.zeros(1), np.zeros((1, 0, 6)), uniform
    times = tables[0].times_s
    if any(t.times_s.shape != times.shape or np.any(t.times_s != times) for t in tables[1:]):
        return None
    states = np.concatenate([t.states for t in tables], axis=1)
    return np.ascontiguousarray(times), np.ascontiguousarray(states), uniform


def _cell_is_water(water, i, j):
    ny, nx = water.shape
    i = 0 if i < 0 else (nx - 1 if i > nx - 1 else i)
    j = 0 if j < 0 else (ny - 1 if j > ny - 1 else j)
    return water[j, i]


def _point_cells_water(water, u, v):
    """All closed cells containing grid point (u, v) are water (``Chart`` semantics)."""
    ilo, ihi = int(np.ceil(u)) - 1, int(np.floor(u))
    jlo, jhi = int(np.ceil(v)) - 1, int(np.floor(v))
    return (
        _cell_is_water(water, ilo, jlo)
        and _cell_is_water(water, ilo, jhi)
        and _cell_is_water(water, ihi, jlo)
        and _cell_is_water(water, ihi, jhi)
    )


def grid_segment_free(water, u0, v0, u1, v1):
    """``Chart.segment_free`` for one segment in grid units, with an early exit.

    The same supercover as ``planner.chart.grid``: the closed cells met are those containing an
    end point or a crossing of a grid line (the crossed coordinate set to the integer).
    """
    ny, nx = water.shape
    if not (0.0 <= u0 <= nx and 0.0 <= v0 <= ny and 0.0 <= u1 <= nx and 0.0 <= v1 <= ny):
        return False
    if not (_point_cells_water(water, u0, v0) and _point_cells_water(water, u1, v1)):
        return False
    for axis in range(2):
        if axis == 0:
            a0, a1, b0, b1 = u0, u1, v0, v1
        else:
            a0, a1, b0, b1 = v0, v1, u0, u1
        lo = a0 if a0 < a1 else a1
        hi = a1 if a0 < a1 else a0
        first = int(np.floor(lo)) + 1
        last = int(np.ceil(hi)) - 1
        for k in range(first, last + 1):
            t = (k - a0) / (a1 - a0)
            b = b0 + t * (b1 - b0)
            blo, bhi = int(np.ceil(b)) - 1, int(np.floor(b))
            if axis == 0:
                ok = (
                    _cell_is_water(water, k - 1, blo)
                    and _cell_is_water(water, k - 1, bhi)
                    and _cell_is_water(water, k, blo)
                    and _cell_is_water(water, k, bhi)
                )
            else:
                ok = (
                    _cell_is_water(water, blo, k - 1)
                    and _cell_is_water(water, bhi, k - 1)
                    and _cell_is_water(water, blo, k)
                    and _cell_is_water(water, bhi, k)
                )
            if not ok:
                return False
    return True


def _algorithm1_loop(
    px, py, t0, va, piecewise, midpoint, map_t0, map_dt, n_maps,
    v_times, v_states, uniform, seg_free, use_grid, water, grid_x0, grid_y0, grid_res,
    check_no_fly, obs_xy, obs_v, obs_r, out_time, out_viol, out_seg_t, out_entry, out_ok,
    clear_m,
):  # fmt: skip
    """Algorithm 1 for each row of (P, n) coordinates: the reference loop, compiled.

    Same arithmetic as :func:`path_travel_time_reference` with the current written out as
    ``uniform + Σ Lamb-Oseen`` (Eq. 10, regular core as in ``planner.currents.fields``), but it
    keeps
    walking after an infeasible segment (clocked at still-water speed) to grade the path.

    Land test shortcut: ``clear_m`` is the chart's distance transform (cell centre to the
    nearest land-cell centre [m]); a point of cell c lies at least ``clear_m[c] - √2 res``
    from any land cell, so a segment shorter than that, with both ends on the grid, is free
    without walking its cells. Only a segment near land pays for the exact supercover walk.
    """
    n_paths, n_pts = px.shape
    n_t = v_times.shape[0]
    n_v = v_states.shape[1]
    n_obs = obs_r.shape[1]
    two_pi = 2.0 * np.pi
    for p in range(n_paths):
        t = t0
        total = 0.0
        viol = 0.0
        all_ok = True
        for i in range(n_pts - 1):
            ax, ay = px[p, i], py[p, i]
            dx, dy = px[p, i + 1] - ax, py[p, i + 1] - ay
            length = np.sqrt(dx * dx + dy * dy)
            if midpoint:
                qx, qy = ax + 0.5 * dx, ay + 0.5 * dy
            else:
                qx, qy = ax, ay
            j = np.floor((t - map_t0) / map_dt)
            j = 0 if j < 0 else (n_maps - 1 if j > n_maps - 1 else int(j))
            t_map = map_t0 + j * map_dt
            t_eval = t_map if piecewise else t
            cx = uniform[0] + uniform[2] * t_eval
            cy = uniform[1] + uniform[3] * t_eval
            if n_v > 0:
                # Vortex states at t_eval, as MovingVortexField.states_at.
                if n_t == 1:
                    k0, w, dt = 0, 0.0, t_eval - v_times[0]
                else:
                    # np.searchsorted(v_times, t_eval, side="right") - 1, by bisection:
                    # numpy's searchsorted costs 0.35 s of compilation on the first run.
                    lo, hi = 0, n_t
                    while lo < hi:
                        mid = (lo + hi) // 2
                        if v_times[mid] <= t_eval:
                            lo = mid + 1
                        else:
                            hi = mid
                    k0 = lo - 1
                    k0 = 0 if k0 < 0 else (n_t - 2 if k0 > n_t - 2 else k0)
                    w = (t_eval - v_times[k0]) / (v_times[k0 + 1] - v_times[k0])
                    w = 0.0 if w < 0.0 else (1.0 if w > 1.0 else w)
                    tc = v_times[0] if t_eval < v_times[0] else t_eval
                    tc = v_times[n_t - 1] if tc > v_times[n_t - 1] else tc
                    dt = t_eval - tc
                for v in range(n_v):
                    if n_t == 1:
                        s0 = v_states[0, v]
                        x0, y0 = s0[0], s0[1]
                        vx, vy, gam, dl = s0[2], s0[3], s0[4], s0[5]
                    else:
                        sa, sb = v_states[k0, v], v_states[k0 + 1, v]
                        x0 = sa[0] * (1.0 - w) + sb[0] * w
                        y0 = sa[1] * (1.0 - w) + sb[1] * w
                        vx = sa[2] * (1.0 - w) + sb[2] * w
                        vy = sa[3] * (1.0 - w) + sb[3] * w
                        gam = sa[4] * (1.0 - w) + sb[4] * w
                        dl = sa[5] * (1.0 - w) + sb[5] * w
                    x0 += vx * dt
                    y0 += vy * dt
                    rx, ry = qx - x0, qy - y0
                    r2 = rx * rx + ry * ry
                    dl2 = dl * dl
                    sr = r2 / dl2
                    if sr < 1e-8:
                        ratio = 1.0 - 0.5 * sr
                    else:
                        ratio = -np.expm1(-sr) / sr
                    kf = gam / two_pi * (ratio / dl2)
                    cx += -kf * ry
                    cy += kf * rx
            ok = True
            t_i = 0.0
            if length > 0.0:
                tx, ty = dx / length, dy / length
                ct = cx * tx + cy * ty
                cn = cy * tx - cx * ty
                along = va * va - cn * cn
                vg = np.sqrt(along if along > 0.0 else 0.0) + ct
                if along < 0.0 or vg <= 0.0:
                    ok = False
                    t_i = length / va
                else:
                    t_i = length / vg
            if use_grid:
                ci = int(np.floor((ay - grid_y0) / grid_res))
                cj = int(np.floor((ax - grid_x0) / grid_res))
                ei = np.floor((py[p, i + 1] - grid_y0) / grid_res)
                ej = np.floor((px[p, i + 1] - grid_x0) / grid_res)
                far = (
                    0 <= ci < water.shape[0]
                    and 0 <= cj < water.shape[1]
                    and 0 <= ei < water.shape[0]
                    and 0 <= ej < water.shape[1]
                    and clear_m[ci, cj] - 1.4142135623730951 * grid_res > length
                )
                if not far and not grid_segment_free(
                    water,
                    (ax - grid_x0) / grid_res,
                    (ay - grid_y0) / grid_res,
                    (px[p, i + 1] - grid_x0) / grid_res,
                    (py[p, i + 1] - grid_y0) / grid_res,
                ):
                    ok = False
            elif not seg_free[p, i]:
                ok = False
            if check_no_fly:
                for k in range(n_obs):
                    ox, oy = obs_xy[j, k, 0], obs_xy[j, k, 1]
                    ex, ey = dx, dy
                    if not piecewise:
                        ox += obs_v[j, k, 0] * (t - t_map)
                        oy += obs_v[j, k, 1] * (t - t_map)
                        ex -= obs_v[j, k, 0] * t_i
                        ey -= obs_v[j, k, 1] * t_i
                    relx, rely = ox - ax, oy - ay
                    ee = ex * ex + ey * ey
                    s = 0.0
                    if ee > 0.0:
                        s = (relx * ex + rely * ey) / ee
                        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
                    gx, gy = s * ex - relx, s * ey - rely
                    if gx * gx + gy * gy < obs_r[j, k] * obs_r[j, k]:
                        ok = False
            out_entry[p, i] = t
            out_seg_t[p, i] = t_i
            out_ok[p, i] = ok
            if not ok:
                all_ok = False
                viol += length
            t += t_i
            total += t_i
        out_time[p] = total if all_ok else np.inf
        out_viol[p] = viol


if HAVE_NUMBA:
    _jit = numba.njit(cache=True, nogil=True)
    _cell_is_water = _jit(_cell_is_water)
    _point_cells_water = _jit(_point_cells_water)
    grid_segment_free = _jit(grid_segment_free)
    _algorithm1_compiled = _jit(_algorithm1_loop)
    #: The numba kernels a mission calls from Python (the warm-up and its cache check).
    COMPILED_KERNELS: tuple = (_algorithm1_compiled,)
else:
    COMPILED_KERNELS = ()


def evaluate_compiled(
    p, t0, forecast, chart, settings, table
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the compiled loop on paths ``p`` (P, n, 2) over a field given as ``table``.

    ``table`` is :func:`vortex_table` of the forecast's current; ``settings`` an
    :class:`~planner.settings.EvaluatorSettings`. Returns the arrays of a
    :class:`planner.path.evaluate.PathEvaluation`, in its order: time (P,), violation (P,),
    segment times, entry times and segment feasibility (P, n - 1).
    """
    n_paths, n_pts, _ = p.shape
    m = n_pts - 1
    px = np.ascontiguousarray(p[..., 0])
    py = np.ascontiguousarray(p[..., 1])
    # A planner.chart.grid.Chart is tested inside the loop (same supercover, early exit); any
    # other chart object is asked for all segments at once.
    use_grid = isinstance(chart, Chart)
    if chart is not None and not use_grid:
        seg_free = np.ascontiguousarray(chart.segment_free(p[:, :-1], p[:, 1:]), dtype=np.bool_)
    else:  # unused by the loop (grid or open water), but indexed (P, m): keep it full size
        seg_free = np.ones((n_paths, m), dtype=np.bool_)
    if use_grid:
        water, (gx0, gy0), gres = chart.water, chart.origin_xy, chart.resolution_m
        clear_m = chart.clearance_grid_m  # cached on the (frozen) chart
    else:
        water, gx0, gy0, gres = np.ones((1, 1), dtype=np.bool_), 0.0, 0.0, 1.0
        water.setflags(write=False)  # read-only like Chart.water: one compiled signature
        clear_m = np.zeros((1, 1))
    times, states, uniform = table
    # C-contiguous float64 throughout, so numba compiles (and caches) the loop once: each
    # other layout of an argument (a sliced forecast gives 'A') would be a full compile.
    obs_xy, obs_v, obs_r = (
        np.ascontiguousarray(a, dtype=float)
        for a in (forecast.obstacle_xy, forecast.obstacle_v, forecast.no_fly_radius)
    )
    clear_m = np.ascontiguousarray(clear_m, dtype=float)
    out_time = np.empty(n_paths)
    out_viol = np.empty(n_paths)
    out_seg_t = np.empty((n_paths, m))
    out_entry = np.empty((n_paths, m))
    out_ok = np.empty((n_paths, m), dtype=np.bool_)
    _algorithm1_compiled(
        px, py, float(t0), float(settings.speed_mps), settings.piecewise,
        settings.current_sample == "midpoint", float(forecast.start_time_s),
        float(forecast.interval_s), int(forecast.n_maps), times, states, uniform, seg_free,
        use_grid, water, float(gx0), float(gy0), float(gres),
        bool(settings.check_no_fly and forecast.n_obstacles > 0),
        obs_xy, obs_v, obs_r,
        out_time, out_viol, out_seg_t, out_entry, out_ok, clear_m,
    )  # fmt: skip
    return out_time, out_viol, out_seg_t, out_entry, out_ok
