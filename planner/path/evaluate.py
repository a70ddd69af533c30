"""Travel time of paths over the forecast maps: Algorithm 1 (Section 3.3, Eq. 26-31).

A path ``P = {p_0, ..., p_{n-1}}`` (a polyline; here the arc-length samples of a B-spline) is
walked segment by segment from ``t_start_s``. For segment i the vehicle, holding water speed
``V_a``, crabs so that its ground velocity stays on the segment (Eq. 3). With the unit
tangent t̂ and left normal n̂ of the segment and the current split as c_t = V_c·t̂,
c_n = V_c·n̂ (``docs/architecture.md``, "Speed over ground")::

    |V_g| = sqrt(V_a² - c_n²) + c_t            t_i = |p_{i+1} - p_i| / |V_g|     (Eq. 27)

The current is that of the forecast map in force at the accumulated time (Eq. 28): map
``j = floor((t_start + Σ_{k<i} t_k - t_map0) / T_s)`` (0-based), the last map staying in force
past the horizon (the :class:`~planner.forecast.maps.ForecastMaps` contract). The travel time is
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
reference; both agree to round-off. For the scenarios' fields (uniform + moving Lamb-Oseen
vortices) :func:`evaluate_paths` runs that loop compiled instead, path by path
(:mod:`planner.path.evaluate_kernel`, the ``"compiled"`` backend).

Infeasible segments are also *graded*: :attr:`PathEvaluation.violation_m` is the total length
of a path's infeasible segments, so the planner can rank infeasible paths (feasibility rules,
see :mod:`planner.planners`). To grade past the first infeasible segment (where Algorithm 1
stops), an infeasible segment is timed at the still-water speed for the clock only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from planner.currents.fields import time_arrays_exact
from planner.forecast.maps import ForecastMaps
from planner.path.evaluate_kernel import HAVE_NUMBA, evaluate_compiled, vortex_table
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
    """What the evaluator needs of a chart (:class:`planner.chart.grid.Chart` provides it)."""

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
    flat_key = key.reshape(-1)
    flat_q = q.reshape(-1, 2)
    if time_arrays_exact(forecast.current):  # one call, each point at its map's time
        times = forecast.start_time_s + flat_key.astype(float) * forecast.interval_s
        return np.asarray(forecast.current.velocity(flat_q, times)).reshape(q.shape)
    out = np.empty(flat_q.shape)
    # The points of each map, in their original order (a stable sort: the same groups a
    # boolean mask per map would give, without N passes over every point).
    order = np.argsort(flat_key, kind="stable")
    bounds = np.flatnonzero(np.diff(flat_key[order])) + 1
    for sel in np.split(order, bounds):
        if sel.size == 0:
            continue
        j = flat_key[sel[0]]
        out[sel] = forecast.current.velocity(
            flat_q[sel], forecast.start_time_s + float(j) * forecast.interval_s
        )
    return out.reshape(q.shape)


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
    if backend != "numpy" and HAVE_NUMBA:
        table = vortex_table(forecast.current)
        if table is not None:
            arrays = evaluate_compiled(p, t_start_s, forecast, chart, settings, table)
            return PathEvaluation(*arrays, sweeps=1)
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
