"""Shortest collision-free route on the chart: a seed for DE in cluttered charts.

DE with the paper's budget (50 × 100 evaluations, 5 control points, random initialisation)
searches the whole mission region; around land and cages most random paths are infeasible and
the search can settle on a feasible but long detour. One individual of the first generation is
therefore seeded with control points spread along the shortest 8-connected route through the
chart's water cells (Dijkstra, ``scipy.sparse.csgraph``). The route ignores currents and
moving obstacles: it only gives DE a feasible corridor to start from, and greedy selection keeps
it only while nothing better is found. This is our addition, not part of the paper.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["control_points_along", "grid_route", "route_seeds"]

#: Water-route graphs a chart keeps at once (one per margin asked for).
_CACHE_SIZE = 8


def _graph(water: np.ndarray):
    """Undirected 8-connected graph of water cells (no corner cutting) -> (csr, node index)."""
    ny, nx = water.shape
    node = np.full(water.shape, -1, dtype=np.int64)
    node[water] = np.arange(int(water.sum()))
    rows, cols, w = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = water[max(0, -di) : ny - max(0, di), max(0, -dj) : nx - max(0, dj)]
        i0, j0 = np.nonzero(a)
        i0 = i0 + max(0, -di)
        j0 = j0 + max(0, -dj)
        i1, j1 = i0 + di, j0 + dj
        ok = (j1 >= 0) & (j1 < nx) & (i1 < ny)
        i0, j0, i1, j1 = i0[ok], j0[ok], i1[ok], j1[ok]
        ok = water[i1, j1]
        if di and dj:  # a diagonal step needs both orthogonal neighbours free
            ok &= water[i0 + di, j0] & water[i0, j0 + dj]
        rows.append(node[i0[ok], j0[ok]])
        cols.append(node[i1[ok], j1[ok]])
        w.append(np.full(int(ok.sum()), np.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    n = int(water.sum())
    g = coo_matrix((ww, (r, c)), shape=(n, n)).tocsr()
    return g, node


def _water_with_margin(chart, margin_m: float) -> np.ndarray:
    water = np.asarray(chart.water, dtype=bool)
    if margin_m <= 0:
        return water
    edt = getattr(chart, "clearance_grid_m", None)  # a planner.chart.grid.Chart caches it
    if edt is None:
        from scipy.ndimage import distance_transform_edt

        edt = distance_transform_edt(water) * float(chart.resolution_m)
    return water & (edt > margin_m)


def grid_route(chart, start_xy, goal_xy, margin_m: float = 0.0) -> np.ndarray | None:
    """Shortest route start -> goal through water cells, as (n, 2) points [m], or None.

    The route runs through cell centres (8-connected, diagonal steps never cut a land corner);
    its ends are the exact start and goal. ``margin_m`` keeps the route that far from land
    (cells nearer are treated as land; the start and goal cells are always allowed). None when
    either end is on land or no route exists.
    """
    # Held by the chart (Chart.derived); a chart object without that cache is not cached.
    key = ("water_route_graph", float(margin_m))
    cache = getattr(chart, "derived", None)
    cached = None if cache is None else cache.get(key)
    if cached is None or cached[2] is not chart.water:
        water = _water_with_margin(chart, margin_m)
        g, node = _graph(water)
        if cache is not None:
            if len(cache) >= _CACHE_SIZE:
                cache.pop(next(iter(cache)))
            cache[key] = (g, node, chart.water)
    else:
        g, node = cached[0], cached[1]
    water = node >= 0
    x0, y0 = chart.origin_xy
    res = float(chart.resolution_m)

    raw = np.asarray(chart.water, dtype=bool)

    def cell(p):
        j = int(np.floor((p[0] - x0) / res))
        i = int(np.floor((p[1] - y0) / res))
        if not (0 <= i < raw.shape[0] and 0 <= j < raw.shape[1]) or not raw[i, j]:
            return -1  # on land or off the chart
        if node[i, j] >= 0:
            return int(node[i, j])
        # Inside the margin: join the route at the nearest cell that keeps it.
        ii, jj = np.nonzero(water)
        if ii.size == 0:
            return -1
        k = int(np.argmin((ii - i) ** 2 + (jj - j) ** 2))
        return int(node[ii[k], jj[k]])

    s, t = cell(np.asarray(start_xy, float)), cell(np.asarray(goal_xy, float))
    if s < 0 or t < 0:
        return None
    dist, pred = dijkstra(g, directed=False, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        return None
    chain = [t]
    while chain[-1] != s:
        chain.append(int(pred[chain[-1]]))
    ii, jj = np.nonzero(node >= 0)
    order = node[ii, jj]
    lookup_i = np.empty(order.size, dtype=np.int64)
    lookup_j = np.empty(order.size, dtype=np.int64)
    lookup_i[order], lookup_j[order] = ii, jj
    idx = np.array(chain[::-1])
    pts = np.column_stack((x0 + (lookup_j[idx] + 0.5) * res, y0 + (lookup_i[idx] + 0.5) * res))
    pts[0], pts[-1] = start_xy, goal_xy
    return pts


def route_seeds(chart, start_xy, goal_xy, r: int, margins_m=(0.0, 10.0, 25.0)) -> list:
    """Control points (r, 2) along the shortest water route kept ``margin`` from land, for
    each margin that has a route: wider margins give smoother routes, which the 15 m turning
    limit accepts more often."""
    out = []
    for m in margins_m:
        route = grid_route(chart, start_xy, goal_xy, m)
        if route is not None:
            out.append(control_points_along(route, r))
    return out


def control_points_along(route: np.ndarray, r: int) -> np.ndarray:
    """r points at arc-length fractions 1/(r+1) .. r/(r+1) of a polyline (n, 2) -> (r, 2)."""
    seg = np.hypot(*np.diff(route, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    q = s[-1] * np.arange(1, r + 1) / (r + 1)
    return np.column_stack((np.interp(q, s, route[:, 0]), np.interp(q, s, route[:, 1])))
