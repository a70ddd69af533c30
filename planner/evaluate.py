"""Travel time of paths over the forecast maps: Algorithm 1 (Section 3.3, Eq. 26-31).

A path ``P = {p_0, ..., p_{n-1}}`` (a polyline; here the arc-length samples of a B-spline) is
walked segment by segment from ``t_start_s``. For segment i the vehicle, holding water speed
``V_a``, crabs so that its ground velocity stays on the segment (Eq. 3). With the unit
tangent t̂ and left normal n̂ of the segment and the current split as c_t = V_c·t̂,
c_n = V_c·n̂ (``docs/architecture.md``, "Speed over ground")::

    |V_g| = sqrt(V_a² - c_n²) + c_t            t_i = |p_{i+1} - p_i| / |V_g|     (Eq. 27)

The current is that of the forecast map in force at the accumulated time (Eq. 28): map
``j = floor((t_start + Σ_{k<i} t_k - t_map0) / T_s)`` (0-based), the last map staying in force
past the horizon (the :class:`~planner.environment.ForecastMaps` contract). The travel time is
``J = Σ t_i`` (Eq. 26), or ``inf`` (Eq. 31) if any segment is infeasible (Eq. 30):

* the current cannot be beaten: ``|c_n| > V_a`` or ``|V_g| <= 0``;
* the segment crosses land or a static obstacle (``chart.segment_free`` is False);
* the segment enters a no-fly disk of a moving obstacle *at the time the vehicle is there*:
  the disks of the map in force at the segment's entry time (``time_mode="piecewise"``), or,
  in ``"continuous"`` mode, disks moving with their predicted velocity, tested exactly in the
  obstacle's frame over the segment's duration.

Choices where the paper is silent or inconsistent (documented, not hidden):

* Algorithm 1 line 12 writes ``j = ceil(t/T_s) + 1`` but Eq. 28 takes the integer part
  ``floor``; with ``ceil`` the first map would be left after the very first segment. We use
  Eq. 28 (``floor``), as ``ForecastMaps.map_index`` does.
* The current of a segment is sampled at its midpoint by default (second order in the
  segment length; the text of Eq. 30 speaks of "the counter-current at p_i", available as
  ``current_sample="start"``).
* ``"continuous"`` mode evaluates the predicted field at the exact entry time of each
  segment instead of at the map time.

Vectorisation. The map index of a segment depends on the times of all earlier segments, so
Algorithm 1 looks sequential. :func:`evaluate_paths` solves the same recursion for a whole
population by fixed-point iteration: guess entry times (still water), take the current of
the maps they select, recompute all segment times, recompute the entry times with one
cumulative sum, and repeat, re-evaluating the current only where the selected map changed.
The fixed point is unique and is exactly the sequential answer (by induction: the first k
segments are exact after k sweeps, so it terminates in at most n sweeps), and in practice
two to four sweeps suffice because only segments near a map boundary can change.
:func:`path_travel_time_reference` is the plain one-path loop of Algorithm 1 kept as the test
reference; both agree to round-off.

Infeasible segments are also *graded*: :attr:`PathEvaluation.violation_m` is the total length
of a path's infeasible segments, so the planner can rank infeasible paths (feasibility rules,
see :mod:`planner.planners`). To grade past the first infeasible segment (where Algorithm 1
stops), an infeasible segment is timed at the still-water speed for the clock only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from planner.chart import Chart
from planner.currents import (
    LinearCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
)
from planner.environment import ForecastMaps
from planner.settings import EvaluatorSettings

__all__ = [
    "EvaluatorSettings",
    "PathEvaluation",
    "SegmentChecker",
    "evaluate_paths",
    "path_travel_time_reference",
    "path_travel_times",
]


class SegmentChecker(Protocol):
    """What the evaluator needs of a chart (:class:`planner.chart.Chart` provides it)."""

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(..., 2), (..., 2) -> bool (...): the segment a-b touches no land cell."""
        ...


@dataclass(frozen=True)
class PathEvaluation:
    """Result of :func:`evaluate_paths` for P paths of n points.

    Attributes:
        time_s: (P,) travel time J [s]; inf for an infeasible path (Eq. 31).
        violation_m: (P,) total length of infeasible segments [m]; 0 iff feasible.
        segment_time_s: (P, n-1) t_i [s] (infeasible segments timed at still-water speed).
        entry_time_s: (P, n-1) absolute time at which each segment is entered [s].
        segment_ok: (P, n-1) bool, Eq. 30's feasibility mark F_i.
        sweeps: fixed-point sweeps used.
    """

    time_s: np.ndarray
    violation_m: np.ndarray
    segment_time_s: np.ndarray
    entry_time_s: np.ndarray
    segment_ok: np.ndarray
    sweeps: int

    @property
    def feasible(self) -> np.ndarray:
        return np.isfinite(self.time_s)


def _check_paths(paths: np.ndarray) -> np.ndarray:
    p = np.asarray(paths, dtype=float)
    if p.ndim == 2:
        p = p[None]
    if p.ndim != 3 or p.shape[-1] != 2 or p.shape[1] < 2:
        raise ValueError(f"paths must have shape (P, n >= 2, 2); got {np.shape(paths)}")
    return p


def _ground_times(
    length: np.ndarray, tx: np.ndarray, ty: np.ndarray, c: np.ndarray, va: float
) -> tuple[np.ndarray, np.ndarray]:
    """Segment times (Eq. 27) and the current part of F_i (Eq. 30) for currents c (..., 2)."""
    ct = c[..., 0] * tx + c[..., 1] * ty
    cn = c[..., 1] * tx - c[..., 0] * ty  # component along the left normal (-ty, tx)
    along = va * va - cn * cn
    vg = np.sqrt(np.maximum(along, 0.0)) + ct
    ok = (along >= 0.0) & (vg > 0.0)
    ok |= length == 0.0  # a zero-length segment takes no time whatever the current
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ok & (length > 0), length / np.where(vg > 0, vg, 1.0), length / va)
    return t, ok


def _disk_hits(
    a: np.ndarray,
    e: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
) -> np.ndarray:
    """Does segment a -> a + e (..., 2) pass strictly inside any disk (..., K, 2), (..., K)?"""
    rel = centres - a[..., None, :]  # (..., K, 2)
    ee = np.sum(e * e, axis=-1)[..., None]  # (..., 1)
    proj = (rel[..., 0] * e[..., None, 0] + rel[..., 1] * e[..., None, 1]) / np.where(
        ee > 0, ee, 1.0
    )
    s = np.clip(proj, 0.0, 1.0)
    dx = s * e[..., None, 0] - rel[..., 0]
    dy = s * e[..., None, 1] - rel[..., 1]
    return np.any(dx * dx + dy * dy < radii * radii, axis=-1)


def _current_by_map(forecast: ForecastMaps, q: np.ndarray, key: np.ndarray) -> np.ndarray:
    """Current of map ``key`` (...) at points q (..., 2): one field call per distinct map.

    Each call gets a scalar map time, so the field works out its state (vortex positions)
    once per map instead of once per point; at most N calls.
    """
    out = np.empty(q.shape)
    for j in np.unique(key):
        sel = key == j
        out[sel] = forecast.current.velocity(
            q[sel], forecast.start_time_s + float(j) * forecast.interval_s
        )
    return out


try:  # numba compiles the per-path loop of Algorithm 1 (declared dependency; optional here)
    import numba

    _HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a hard dependency of the package
    _HAVE_NUMBA = False


def _vortex_table(field) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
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


def _grid_segment_free(water, u0, v0, u1, v1):
    """``Chart.segment_free`` for one segment in grid units, with an early exit.

    The same supercover as ``planner.chart``: the closed cells met are those containing an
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
    ``uniform + Σ Lamb-Oseen`` (Eq. 10, regular core as in ``planner.currents``), but it keeps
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
                    k0 = np.searchsorted(v_times, t_eval, side="right") - 1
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
                if not far and not _grid_segment_free(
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


if _HAVE_NUMBA:
    _jit = numba.njit(cache=True, nogil=True)
    _cell_is_water = _jit(_cell_is_water)
    _point_cells_water = _jit(_point_cells_water)
    _grid_segment_free = _jit(_grid_segment_free)
    _algorithm1_compiled = _jit(_algorithm1_loop)


def _evaluate_compiled(p, t0, forecast, chart, settings, table) -> PathEvaluation:
    n_paths, n_pts, _ = p.shape
    m = n_pts - 1
    px = np.ascontiguousarray(p[..., 0])
    py = np.ascontiguousarray(p[..., 1])
    # A planner.chart.Chart is tested inside the loop (same supercover, early exit); any
    # other chart object is asked for all segments at once.
    use_grid = isinstance(chart, Chart)
    if chart is not None and not use_grid:
        seg_free = np.ascontiguousarray(chart.segment_free(p[:, :-1], p[:, 1:]), dtype=np.bool_)
    else:  # unused by the loop (grid or open water), but indexed (P, m): keep it full size
        seg_free = np.ones((n_paths, m), dtype=np.bool_)
    if use_grid:
        water, (gx0, gy0), gres = chart.water, chart.origin_xy, chart.resolution_m
        clear_m = chart._edt_m  # cached on the (frozen) chart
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
    return PathEvaluation(out_time, out_viol, out_seg_t, out_entry, out_ok, 1)


def evaluate_paths(
    paths: np.ndarray,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None = None,
    settings: EvaluatorSettings | None = None,
    backend: str = "auto",
) -> PathEvaluation:
    """Algorithm 1 (Eq. 26-31) for a whole population of paths at once.

    Args:
        paths: (P, n, 2) polylines [m] (or one (n, 2) path).
        t_start_s: absolute mission time at p_0 [s].
        forecast: forecast maps M_1..M_N (current and moving no-fly disks).
        chart: static obstacles (land, cages); None = open water.
        settings: :class:`EvaluatorSettings` (default: the paper's).
        backend: ``"numpy"`` (fixed-point sweeps; any CurrentField), ``"compiled"`` (numba
            loop; uniform/zero currents and Lamb-Oseen vortex fields, the scenarios' fields)
            or ``"auto"`` (compiled when the field allows it).

    Returns:
        :class:`PathEvaluation`; ``time_s`` (P,) is inf for infeasible paths.
    """
    settings = settings or EvaluatorSettings()
    p = _check_paths(paths)
    if backend not in ("auto", "numpy", "compiled"):
        raise ValueError(f"backend must be 'auto', 'numpy' or 'compiled'; got {backend!r}")
    if backend != "numpy" and _HAVE_NUMBA:
        table = _vortex_table(forecast.current)
        if table is not None:
            return _evaluate_compiled(p, t_start_s, forecast, chart, settings, table)
        if backend == "compiled":
            raise ValueError(
                f"the compiled evaluator supports uniform + vortex fields, not {forecast.current!r}"
            )
    return _evaluate_numpy(p, t_start_s, forecast, chart, settings)


def _evaluate_numpy(
    p: np.ndarray,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None,
    settings: EvaluatorSettings,
) -> PathEvaluation:
    """The generic evaluator: any CurrentField, fixed-point sweeps over the population."""
    va = float(settings.speed_mps)
    piecewise = settings.piecewise
    t0 = float(t_start_s)

    a = p[:, :-1]
    e = p[:, 1:] - a  # (P, m, 2)
    length = np.sqrt(e[..., 0] ** 2 + e[..., 1] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(length > 0, 1.0 / length, 0.0)
    tx, ty = e[..., 0] * inv, e[..., 1] * inv
    q = a + 0.5 * e if settings.current_sample == "midpoint" else a

    def entry_times(t_seg: np.ndarray) -> np.ndarray:
        out = np.empty_like(t_seg)
        out[:, 0] = t0
        np.cumsum(t_seg[:, :-1], axis=1, out=out[:, 1:])
        out[:, 1:] += t0
        return out

    # Sweep 0: still-water clock, then iterate to the fixed point of the Eq. 28 recursion.
    entry = entry_times(length / va)
    if piecewise:
        key = forecast.map_index(entry)
        c = _current_by_map(forecast, q, key)
    else:
        c = forecast.current.velocity(q, entry)
    max_sweeps = p.shape[1] + 1
    sweeps = 1
    while True:
        t_seg, ok = _ground_times(length, tx, ty, c, va)
        new_entry = entry_times(t_seg)
        if piecewise:
            new_key = forecast.map_index(new_entry)
            changed = new_key != key
            key = new_key
        else:
            tol = 1e-13 * np.maximum(1.0, np.abs(new_entry))
            changed = np.abs(new_entry - entry) > tol
        entry = new_entry
        if not changed.any() or sweeps >= max_sweeps:
            break
        idx = np.nonzero(changed)
        if piecewise:
            c[idx] = _current_by_map(forecast, q[idx], key[idx])
        else:
            c[idx] = forecast.current.velocity(q[idx], entry[idx])
        sweeps += 1

    if chart is not None:
        ok &= np.asarray(chart.segment_free(a, p[:, 1:]), dtype=bool)
    if settings.check_no_fly and forecast.n_obstacles > 0:
        j = forecast.map_index(entry)  # (P, m)
        centres = forecast.obstacle_xy[j]  # (P, m, K, 2)
        radii = forecast.no_fly_radius[j]
        if piecewise:
            hit = _disk_hits(a, e, centres, radii)
        else:
            v = forecast.obstacle_v[j]
            dt = (entry - (forecast.start_time_s + j * forecast.interval_s))[..., None, None]
            centres = centres + v * dt
            # In the frame of an obstacle moving at v the vehicle goes a -> b - v t_i, and the
            # disk is fixed: one static test per segment and obstacle is exact.
            e_rel = e[..., None, :] - v * t_seg[..., None, None]  # (P, m, K, 2)
            hit = _disk_hits_moving(a, e_rel, centres, radii)
        ok &= ~hit

    violation = np.where(ok, 0.0, length).sum(axis=1)
    total = np.where(ok.all(axis=1), t_seg.sum(axis=1), np.inf)
    return PathEvaluation(total, violation, t_seg, entry, ok, sweeps)


def _disk_hits_moving(
    a: np.ndarray, e_rel: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """Like :func:`_disk_hits` with one relative displacement per obstacle: e_rel (..., K, 2)."""
    rel = centres - a[..., None, :]
    ee = np.sum(e_rel * e_rel, axis=-1)
    proj = np.sum(rel * e_rel, axis=-1) / np.where(ee > 0, ee, 1.0)
    s = np.clip(proj, 0.0, 1.0)[..., None]
    d = s * e_rel - rel
    return np.any(np.sum(d * d, axis=-1) < radii * radii, axis=-1)


def path_travel_times(
    paths: np.ndarray,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None = None,
    settings: EvaluatorSettings | None = None,
    backend: str = "auto",
) -> np.ndarray:
    """Travel time J (Eq. 26, 31) of each path (P, n, 2) -> (P,) [s]; inf = infeasible."""
    return evaluate_paths(paths, t_start_s, forecast, chart, settings, backend).time_s


def path_travel_time_reference(
    path: np.ndarray,
    t_start_s: float,
    forecast: ForecastMaps,
    chart: SegmentChecker | None = None,
    settings: EvaluatorSettings | None = None,
) -> float:
    """Algorithm 1 exactly as printed, one path and one segment at a time (test reference).

    Args:
        path: (n, 2) polyline [m].
        t_start_s, forecast, chart, settings: as :func:`evaluate_paths`.

    Returns:
        travel time J [s], or inf as soon as a segment is infeasible (Eq. 30-31).
    """
    settings = settings or EvaluatorSettings()
    pts = np.asarray(path, dtype=float)
    if pts.ndim != 2 or pts.shape[-1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"path must have shape (n >= 2, 2); got {pts.shape}")
    va = float(settings.speed_mps)
    t = float(t_start_s)  # absolute clock; the map in force follows from it (Eq. 28)
    total = 0.0
    for i in range(pts.shape[0] - 1):
        a, b = pts[i], pts[i + 1]
        d = b - a
        length = float(np.hypot(d[0], d[1]))
        q = 0.5 * (a + b) if settings.current_sample == "midpoint" else a
        c = np.asarray(forecast.current_at(q, t, piecewise=settings.piecewise), dtype=float)
        if length > 0:
            tan = d / length
            c_t = float(c @ tan)
            c_n = float(c[1] * tan[0] - c[0] * tan[1])
            if c_n * c_n > va * va:
                return np.inf
            vg = np.sqrt(va * va - c_n * c_n) + c_t
            if vg <= 0:
                return np.inf
            t_i = length / vg
        else:
            t_i = 0.0
        if chart is not None and not bool(chart.segment_free(a, b)):
            return np.inf
        if settings.check_no_fly and forecast.n_obstacles > 0:
            j = int(forecast.map_index(t))
            for k in range(forecast.n_obstacles):
                centre = forecast.obstacle_xy[j, k].copy()
                move = np.zeros(2)
                if not settings.piecewise:
                    centre += forecast.obstacle_v[j, k] * (
                        t - (forecast.start_time_s + j * forecast.interval_s)
                    )
                    move = forecast.obstacle_v[j, k] * t_i
                # Closest approach of the vehicle (a -> b) to the obstacle centre over the
                # segment, with the obstacle moving by `move` meanwhile.
                rel_e = d - move
                rel_c = centre - a
                ee = float(rel_e @ rel_e)
                s = 0.0 if ee == 0 else min(1.0, max(0.0, float(rel_c @ rel_e) / ee))
                gap = s * rel_e - rel_c
                if float(gap @ gap) < forecast.no_fly_radius[j, k] ** 2:
                    return np.inf
        t += t_i
        total += t_i
    return total
