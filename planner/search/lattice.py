"""Global stage of the testbed optimiser: the fastest route on a lattice over the forecast maps.

DE over five B-spline control points is a local search in disguise: it reliably refines a
path, but which side of a vortex, an obstacle or an island the path passes (its homotopy
class) is decided by where the population happens to start. This module decides the class
first, by a time-dependent shortest-path search on a coarse lattice laid over the same
forecast maps the planner evaluates (Algorithm 1's model, Section 3.3):

* nodes every ``h`` metres over the mission region, aligned so that the start is a node;
* edges to the 16 neighbours ``(±1, 0), (0, ±1), (±1, ±1), (±1, ±2), (±2, ±1)`` (the
  16-connected stencil: headings every 22.5° or closer, so a straight line on the lattice
  is at most ~2.6 % longer than in the plane, against 8.2 % with 8 neighbours);
* the time of an edge entered at time t is Eq. 27 with the current of the map in force at t
  (Eq. 28), taken as the mean of the map's current at the two end nodes;
* an edge is closed when the current cannot be beaten on it (Eq. 30), when it crosses land or
  a static obstacle (``chart.segment_free``, exact), or when it passes inside a no-fly disk of
  the map in force at its entry time.

The search is Dijkstra's algorithm on arrival times (time-dependent Dijkstra). It is exact
for a FIFO network (leaving later never arrives earlier), which holds here up to the jump of
the current at a map boundary; the route is only a seed, so this approximation is harmless.
The goal joins the lattice through every node within ``2.5 h`` whose straight segment to the
goal is open. The turning radius is not modelled: the later stages (DE, polish) smooth the
route into a flyable spline.

Everything per plan is one vectorised evaluation of the current at the lattice nodes for the
maps that can matter, and one compiled search (numba). The land mask of the edges depends
only on the chart and the lattice, and is cached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from planner.chart.grid import Chart
from planner.forecast.maps import ForecastMaps
from planner.path.evaluate_kernel import grid_segment_free

__all__ = ["COMPILED_KERNELS", "LatticeRoute", "fastest_lattice_route"]

#: The 16-connected stencil (di, dj) in lattice steps.
_STENCIL = np.array(
    [
        (1, 0), (0, 1), (-1, 0), (0, -1),
        (1, 1), (-1, 1), (-1, -1), (1, -1),
        (1, 2), (2, 1), (-1, 2), (-2, 1), (-1, -2), (-2, -1), (1, -2), (2, -1),
    ],
    dtype=np.int64,
)  # fmt: skip
#: The goal joins the lattice from nodes this many lattice steps away or closer.
_GOAL_REACH_STEPS = 2.5

#: Open-water lattices (no chart) keyed by their geometry alone; a chart keeps its own
#: (``Chart.derived``). At most this many of each.
_EDGE_CACHE: dict[tuple, tuple[object, np.ndarray]] = {}
_EDGE_CACHE_SIZE = 8


@dataclass(frozen=True)
class LatticeRoute:
    """The fastest lattice route.

    Attributes:
        points: (n, 2) route from start to goal [m] (start and goal exact, nodes between).
        time_s: its travel time on the lattice model [s] (inf if no route was found).
        spacing_m: lattice spacing h [m].
        nodes_settled: nodes settled by the search (its work).
    """

    points: np.ndarray
    time_s: float
    spacing_m: float
    nodes_settled: int

    @property
    def found(self) -> bool:
        return bool(np.isfinite(self.time_s))


@numba.njit(cache=True)
def _heap_push(keys, vals, size, key, val):
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@numba.njit(cache=True)
def _heap_pop(keys, vals, size):
    key, val = keys[0], vals[0]
    size -= 1
    keys[0], vals[0] = keys[size], vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            child = left + 1
        if keys[i] <= keys[child]:
            break
        keys[child], keys[i] = keys[i], keys[child]
        vals[child], vals[i] = vals[i], vals[child]
        i = child
    return key, val, size


@numba.njit(cache=True)
def _edge_time(ux, uy, vx, vy, cx, cy, va):
    """Eq. 27 on the edge u -> v with current (cx, cy) [m/s]; inf where Eq. 30 closes it."""
    ex, ey = vx - ux, vy - uy
    length = np.sqrt(ex * ex + ey * ey)
    tx, ty = ex / length, ey / length
    ct = cx * tx + cy * ty
    cn = cy * tx - cx * ty
    along = va * va - cn * cn
    if along < 0.0:
        return np.inf
    vg = np.sqrt(along) + ct
    if vg <= 1e-9:
        return np.inf
    return length / vg


@numba.njit(cache=True)
def _hits_disk(ux, uy, vx, vy, centres, radii):
    """Does the segment u -> v pass strictly inside any disk (K, 2), (K,)?"""
    ex, ey = vx - ux, vy - uy
    ee = ex * ex + ey * ey
    for k in range(radii.shape[0]):
        rx, ry = centres[k, 0] - ux, centres[k, 1] - uy
        s = (rx * ex + ry * ey) / ee if ee > 0 else 0.0
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)  # not min/max: fewer compiles
        dx, dy = s * ex - rx, s * ey - ry
        if dx * dx + dy * dy < radii[k] * radii[k]:
            return True
    return False


@numba.njit(cache=True)
def _search(
    x0, y0, h, nx, ny, start_i, start_j, goal_x, goal_y,
    stencil, edge_open, goal_open, current, disk_xy, disk_r,
    t_start, t_map0, interval, va, arrival, pred, done, keys, vals,
):  # fmt: skip
    """Time-dependent Dijkstra -> (last node, goal time, settled); fills ``arrival``, ``pred``.

    The work arrays come from the caller, initialised: ``arrival`` (ny*nx,) inf, ``pred``
    (ny*nx,) -1, ``done`` (ny*nx,) False, the heap's ``keys`` and ``vals`` (ny*nx*17 + 1,).
    Allocating them here would compile numpy's ``full``/``zeros``/``empty`` for each dtype
    (0.3 s of the first run) for no speed at run time.
    """
    n_maps = current.shape[0]
    s = start_j * nx + start_i
    arrival[s] = t_start
    size = np.int64(0)  # not the literal 0: then one compiled _heap_push serves both calls
    size = _heap_push(keys, vals, size, t_start, s)
    best_goal, best_node = np.inf, -1
    settled = 0
    while size > 0:
        t, u, size = _heap_pop(keys, vals, size)
        if done[u] or t > arrival[u]:
            continue
        if t >= best_goal:
            break
        done[u] = True
        settled += 1
        ui, uj = u % nx, u // nx
        ux, uy = x0 + ui * h, y0 + uj * h
        fm = np.floor((t - t_map0) / interval)
        m = 0 if fm < 0 else (n_maps - 1 if fm > n_maps - 1 else int(fm))
        if goal_open[uj, ui]:
            # The goal is off the lattice: the current of the last node stands for the edge.
            cx, cy = current[m, uj, ui, 0], current[m, uj, ui, 1]
            if goal_x != ux or goal_y != uy:
                dt = _edge_time(ux, uy, goal_x, goal_y, cx, cy, va)
                blocked = _hits_disk(ux, uy, goal_x, goal_y, disk_xy[m], disk_r[m])
                if np.isfinite(dt) and not blocked and t + dt < best_goal:
                    best_goal, best_node = t + dt, u
            elif t < best_goal:
                best_goal, best_node = t, u
        for d in range(stencil.shape[0]):
            if not edge_open[uj, ui, d]:
                continue
            vi, vj = ui + stencil[d, 0], uj + stencil[d, 1]
            v = vj * nx + vi
            if done[v]:
                continue
            vx, vy = x0 + vi * h, y0 + vj * h
            cx = 0.5 * (current[m, uj, ui, 0] + current[m, vj, vi, 0])
            cy = 0.5 * (current[m, uj, ui, 1] + current[m, vj, vi, 1])
            dt = _edge_time(ux, uy, vx, vy, cx, cy, va)
            if not np.isfinite(dt):
                continue
            if _hits_disk(ux, uy, vx, vy, disk_xy[m], disk_r[m]):
                continue
            if t + dt < arrival[v]:
                arrival[v] = t + dt
                pred[v] = u
                size = _heap_push(keys, vals, size, t + dt, v)
    return best_node, best_goal, settled


@numba.njit(cache=True)
def _close_edges_on_land(water, clear_m, gx0, gy0, gres, x0, y0, h, stencil, ok):
    """Clear ``ok[j, i, d]`` (ny, nx, 16) for every edge that meets land -> ``ok`` updated.

    The verdict is ``Chart.segment_free``'s, exactly: the evaluator's compiled supercover
    walk (:func:`planner.path.evaluate_kernel.grid_segment_free`, the same cells and crossings),
    with the evaluator's shortcut for an edge shorter than the start cell's clearance minus
    a cell diagonal (free without the walk). The end points are computed as in numpy,
    ``x0 + index * h``.
    """
    ny, nx = ok.shape[0], ok.shape[1]
    gny, gnx = water.shape
    diagonal = 1.4142135623730951 * gres
    for j in range(ny):
        for i in range(nx):
            ax = x0 + i * h
            ay = y0 + j * h
            ua = (ax - gx0) / gres
            va = (ay - gy0) / gres
            ci = int(np.floor(va))
            cj = int(np.floor(ua))
            start_on_grid = 0 <= ci < gny and 0 <= cj < gnx
            for d in range(stencil.shape[0]):
                if not ok[j, i, d]:
                    continue
                bx = x0 + (i + stencil[d, 0]) * h
                by = y0 + (j + stencil[d, 1]) * h
                ub = (bx - gx0) / gres
                vb = (by - gy0) / gres
                ei = np.floor(vb)
                ej = np.floor(ub)
                length = np.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
                far = (
                    start_on_grid
                    and 0 <= ei < gny
                    and 0 <= ej < gnx
                    and clear_m[ci, cj] - diagonal > length
                )
                if not far and not grid_segment_free(water, ua, va, ub, vb):
                    ok[j, i, d] = False


#: The numba kernels a mission calls from Python (the warm-up and its cache check).
COMPILED_KERNELS = (_search, _close_edges_on_land)


def _lattice(start, bounds, spacing_m):
    """Lattice aligned on the start: origin (x0, y0), counts (nx, ny), start indices."""
    (xmin, ymin), (xmax, ymax) = np.asarray(bounds, float)
    h = float(spacing_m)
    i_lo = int(np.ceil((xmin - start[0]) / h - 1e-9))
    j_lo = int(np.ceil((ymin - start[1]) / h - 1e-9))
    i_hi = int(np.floor((xmax - start[0]) / h + 1e-9))
    j_hi = int(np.floor((ymax - start[1]) / h + 1e-9))
    x0, y0 = start[0] + i_lo * h, start[1] + j_lo * h
    return x0, y0, i_hi - i_lo + 1, j_hi - j_lo + 1, -i_lo, -j_lo


def _open_edges(chart, x0, y0, h, nx, ny) -> np.ndarray:
    """(ny, nx, 16) bool: the edge stays on the lattice and (with a chart) off land. Cached."""
    # Cached on the chart (a Chart holds its derived results), or by the lattice alone in open
    # water; another kind of chart object is not cached.
    water = getattr(chart, "water", None) if chart is not None else None
    key = ("lattice_edges", float(x0), float(y0), float(h), nx, ny)
    cache = _EDGE_CACHE if chart is None else getattr(chart, "derived", None)
    hit = None if cache is None else cache.get(key)
    if hit is not None and hit[0] is water:
        return hit[1]
    jj, ii = np.mgrid[0:ny, 0:nx]
    ti = ii[..., None] + _STENCIL[:, 0]
    tj = jj[..., None] + _STENCIL[:, 1]
    ok = (ti >= 0) & (ti < nx) & (tj >= 0) & (tj < ny)
    if isinstance(chart, Chart):
        # Compiled: the numpy path below took 26 ms per luxi plan, this one 3 ms.
        clear_m = np.ascontiguousarray(chart.clearance_grid_m, dtype=float)  # cached on the chart
        gx0, gy0 = (float(c) for c in chart.origin_xy)
        _close_edges_on_land(
            chart.water, clear_m, gx0, gy0, float(chart.resolution_m),
            float(x0), float(y0), float(h), _STENCIL, ok,
        )  # fmt: skip
    elif chart is not None:
        a = np.stack((x0 + ii * h, y0 + jj * h), axis=-1)[:, :, None, :]
        b = np.stack((x0 + ti * h, y0 + tj * h), axis=-1)
        a = np.broadcast_to(a, b.shape)
        free = np.zeros(ok.shape, bool)
        sa, sb = a[ok], b[ok]
        clear = np.zeros(sa.shape[0], bool)  # nothing is provably clear without a bound
        if hasattr(chart, "clearance") and hasattr(chart, "resolution_m"):
            # Provably clear edges skip the exact walk: every point of the edge is within
            # half its length of the midpoint, and the distance transform is measured
            # between cell centres (each at most res/sqrt(2) from the points they stand for).
            mid = 0.5 * (sa + sb)
            half = 0.5 * np.hypot(*(sb - sa).T)
            slack = np.sqrt(2.0) * float(chart.resolution_m)
            clear = np.asarray(chart.clearance(mid)) - slack > half
        exact = ~clear
        verdict = clear.copy()
        if exact.any():
            verdict[exact] = np.asarray(chart.segment_free(sa[exact], sb[exact]), bool)
        free[ok] = verdict
        ok &= free
    if cache is not None:
        if len(cache) >= _EDGE_CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = (water, ok)
    return ok


def fastest_lattice_route(
    start_xy,
    goal_xy,
    t_start_s: float,
    forecast: ForecastMaps,
    chart,
    bounds,
    speed_mps: float,
    spacing_m: float,
    check_no_fly: bool = True,
) -> LatticeRoute:
    """Fastest route start -> goal on a lattice over the forecast maps (module docstring).

    Args:
        start_xy, goal_xy: (2,) points [m].
        t_start_s: departure time (absolute mission time) [s].
        forecast: the maps (current field and moving no-fly disks) the planner plans on.
        chart: static obstacles with ``segment_free`` (a :class:`planner.chart.grid.Chart`) or None.
        bounds: mission region ((xmin, ymin), (xmax, ymax)) [m].
        speed_mps: V_a, speed through the water [m/s].
        spacing_m: lattice spacing h [m].
        check_no_fly: close edges that enter the moving no-fly disks.

    Returns:
        :class:`LatticeRoute` (``found`` False when the goal cannot be reached on the lattice).
    """
    a = np.asarray(start_xy, float).reshape(2)
    b = np.asarray(goal_xy, float).reshape(2)
    h = float(spacing_m)
    if not h > 0:
        raise ValueError(f"spacing_m must be > 0; got {spacing_m}")
    x0, y0, nx, ny, si, sj = _lattice(a, bounds, h)
    if nx < 2 or ny < 2 or not (0 <= si < nx and 0 <= sj < ny):
        return LatticeRoute(np.stack((a, b)), np.inf, h, 0)
    edge_open = _open_edges(chart, x0, y0, h, nx, ny)
    nodes = np.stack(np.meshgrid(x0 + np.arange(nx) * h, y0 + np.arange(ny) * h), axis=-1)

    j_first, current, disk_xy, disk_r = _maps_on_the_lattice(
        forecast, nodes, a, b, t_start_s, speed_mps, check_no_fly
    )
    reach = _GOAL_REACH_STEPS * h
    near = np.hypot(nodes[..., 0] - b[0], nodes[..., 1] - b[1]) <= reach
    goal_open = near.copy()
    if chart is not None and near.any():
        pts = nodes[near]
        goal_open[near] = np.asarray(chart.segment_free(pts, np.broadcast_to(b, pts.shape)), bool)
    n_nodes = nx * ny
    heap_cap = n_nodes * (_STENCIL.shape[0] + 1) + 1  # one push per relaxation, at most
    pred = np.full(n_nodes, -1, np.int64)
    last, t_goal, settled = _search(
        x0, y0, h, nx, ny, si, sj, float(b[0]), float(b[1]),
        _STENCIL, edge_open, goal_open, current, disk_xy, disk_r,
        float(t_start_s), forecast.start_time_s + j_first * forecast.interval_s,
        float(forecast.interval_s), float(speed_mps),
        np.full(n_nodes, np.inf), pred, np.zeros(n_nodes, np.bool_),
        np.empty(heap_cap), np.empty(heap_cap, np.int64),
    )  # fmt: skip
    if last < 0 or not np.isfinite(t_goal):
        return LatticeRoute(np.stack((a, b)), np.inf, h, int(settled))
    chain = [int(last)]
    while pred[chain[-1]] >= 0:
        chain.append(int(pred[chain[-1]]))
    idx = np.array(chain[::-1])
    pts = np.column_stack((x0 + (idx % nx) * h, y0 + (idx // nx) * h))
    pts[0] = a
    if np.hypot(*(pts[-1] - b)) > 1e-9:
        pts = np.vstack((pts, b))
    return LatticeRoute(pts, float(t_goal - t_start_s), h, int(settled))


def _maps_on_the_lattice(forecast, nodes, a, b, t_start_s, speed_mps, check_no_fly):
    """The maps that can matter, sampled at the lattice nodes (ny, nx, 2) [m]: up to a
    generous bound on the arrival time (3x the still-water time of the straight line, at
    least two maps), the last one staying in force after -> (first map index, current
    (M, ny, nx, 2) [m/s], no-fly centres (M, K, 2) [m] and radii (M, K) [m])."""
    t_straight = float(np.hypot(*(b - a))) / float(speed_mps)
    j_first = int(forecast.map_index(t_start_s))
    j_last = int(forecast.map_index(t_start_s + 3.0 * t_straight + 2 * forecast.interval_s))
    maps = np.arange(j_first, j_last + 1)
    ny, nx = nodes.shape[:2]
    current = np.empty((maps.size, ny, nx, 2))
    for k, j in enumerate(maps):
        current[k] = forecast.current.velocity(
            nodes, forecast.start_time_s + float(j) * forecast.interval_s
        )
    if check_no_fly and forecast.n_obstacles:
        disk_xy = np.ascontiguousarray(forecast.obstacle_xy[maps])
        disk_r = np.ascontiguousarray(forecast.no_fly_radius[maps])
    else:
        disk_xy = np.zeros((maps.size, 0, 2))
        disk_r = np.zeros((maps.size, 0))
    return j_first, current, disk_xy, disk_r
