"""The chart's grid geometry: which closed cells a point, a segment, a disk or a polygon meets.

A :class:`planner.chart.grid.Chart` is a grid of square cells; these functions work in its grid
units ``u = (x - x0) / res``, ``v = (y - y0) / res`` (cell (row j, column i) is the closed
square ``[i, i+1] × [j, j+1]``) or take the grid's shape, origin and cell size, and return
cell indices or (ny, nx) land masks. They hold the rules the chart's queries and builders
rest on: cells are *closed*, so touching a cell counts (:func:`closed_range`,
:func:`segment_cells`, the supercover), and a shape marks the cells whose centre it covers,
or with ``touch=True`` every cell it meets (:func:`rasterise_disks`,
:func:`rasterise_polygons`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "closed_range",
    "rasterise_disks",
    "rasterise_polygons",
    "ring_array",
    "segment_cells",
]


def closed_range(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the closed unit cells containing coordinate ``u``: [ceil(u)-1, floor(u)].

    Both are the same cell for a non-integer ``u``; on a grid line they are the two
    neighbours.
    """
    return np.ceil(u).astype(np.intp) - 1, np.floor(u).astype(np.intp)


def segment_cells(
    u0: np.ndarray, v0: np.ndarray, u1: np.ndarray, v1: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every closed grid cell met by each closed segment (a vectorised supercover).

    Args:
        u0, v0, u1, v1: (S,) finite segment end points in grid units.

    Returns:
        ``(seg, i, j)``: flat arrays; cell (column ``i``, row ``j``) meets segment ``seg``.
        Indices may lie outside the grid (the caller clips or filters); a cell can be
        listed more than once.

    Why this is exact: moving along a segment, one only ever passes from one cell to
    another by crossing a vertical grid line ``u = k`` or a horizontal one ``v = l``
    (through a vertex, both at once). So the cells met are exactly the closed cells that
    contain an end point or a crossing point. At a crossing of ``u = k`` the coordinate
    ``u`` is set to the integer ``k`` itself (not recomputed in floating point), so both
    neighbours ``k-1`` and ``k`` are always listed; the other coordinate, if it lands on
    an integer too (a vertex), lists both of its neighbours as well. This is a
    supercover: clipping a corner of a cell by any positive length, or touching it, counts.
    The crossings of all segments are generated at once as a ragged array
    (``np.repeat`` of per-segment counts), so there is no Python loop over segments and no
    padding to the longest segment.
    """
    seg_ids = np.arange(u0.shape[0])
    parts_seg, parts_i, parts_j = [], [], []

    def add_point_cells(seg: np.ndarray, u: np.ndarray, v: np.ndarray) -> None:
        ilo, ihi = closed_range(u)
        jlo, jhi = closed_range(v)
        for i in (ilo, ihi):
            for j in (jlo, jhi):
                parts_seg.append(seg)
                parts_i.append(i)
                parts_j.append(j)

    # End points.
    add_point_cells(seg_ids, u0, v0)
    add_point_cells(seg_ids, u1, v1)

    # Crossings of vertical lines u = k (k strictly between the end points), then of
    # horizontal lines v = l: the same code with the axes swapped.
    for a0, a1, b0, b1, swap in ((u0, u1, v0, v1, False), (v0, v1, u0, u1, True)):
        lo = np.minimum(a0, a1)
        hi = np.maximum(a0, a1)
        first = np.floor(lo).astype(np.intp) + 1  # smallest integer > lo
        count = np.maximum(np.ceil(hi).astype(np.intp) - first, 0)  # integers in (lo, hi)
        total = int(count.sum())
        if total == 0:
            continue
        seg = np.repeat(seg_ids, count)
        starts = np.cumsum(count) - count
        k = np.repeat(first, count) + (np.arange(total) - np.repeat(starts, count))
        t = (k - a0[seg]) / (a1[seg] - a0[seg])  # count > 0 implies a1 != a0
        b = b0[seg] + t * (b1[seg] - b0[seg])
        kf = k.astype(float)
        if swap:
            add_point_cells(seg, b, kf)
        else:
            add_point_cells(seg, kf, b)

    return np.concatenate(parts_seg), np.concatenate(parts_i), np.concatenate(parts_j)


def ring_array(ring: np.ndarray, what: str) -> np.ndarray:
    r = np.asarray(ring, dtype=float)
    if r.ndim != 2 or r.shape[1] != 2 or r.shape[0] < 3:
        raise ValueError(f"{what} must be an (n >= 3, 2) array of vertices; got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError(f"{what} has non-finite vertices")
    return r


def rasterise_disks(
    shape: tuple[int, int],
    origin_xy: tuple[float, float],
    resolution_m: float,
    centres: np.ndarray,
    radii: np.ndarray,
    touch: bool,
) -> np.ndarray:
    """Land mask (ny, nx) of closed disks: centres (K, 2), radii (K,) [m], checked by the caller.

    ``touch=False``: the cells whose centre is within the radius; ``touch=True``: every cell
    the disk meets.
    """
    ny, nx = shape
    res = resolution_m
    land = np.zeros(shape, dtype=bool)
    x0, y0 = origin_xy
    for (cx, cy), rk in zip(centres, radii, strict=True):
        # Only the cells of the disk's bounding box can be affected.
        i0 = max(int(np.floor((cx - rk - x0) / res)) - 1, 0)
        i1 = min(int(np.floor((cx + rk - x0) / res)) + 2, nx)
        j0 = max(int(np.floor((cy - rk - y0) / res)) - 1, 0)
        j1 = min(int(np.floor((cy + rk - y0) / res)) + 2, ny)
        if i0 >= i1 or j0 >= j1:
            continue
        xs = x0 + np.arange(i0, i1) * res  # west edges of the window's columns
        ys = y0 + np.arange(j0, j1) * res
        if touch:  # distance from the centre to the nearest point of each square
            dx = np.clip(cx, xs, xs + res) - cx
            dy = np.clip(cy, ys, ys + res) - cy
        else:
            dx = xs + 0.5 * res - cx
            dy = ys + 0.5 * res - cy
        land[j0:j1, i0:i1] |= dy[:, None] ** 2 + dx[None, :] ** 2 <= rk * rk
    return land


def rasterise_polygons(
    shape: tuple[int, int],
    origin_xy: tuple[float, float],
    resolution_m: float,
    shapes: Sequence[tuple[np.ndarray, Sequence[np.ndarray]]],
    touch: bool,
) -> np.ndarray:
    """Land mask (ny, nx) of polygons-with-holes [(exterior (n, 2), [hole (m, 2), ...]), ...].

    ``touch=False``: the cells whose centre is inside (``matplotlib.path.Path``);
    ``touch=True`` also every cell an outline passes through.
    """
    # Imported here: matplotlib costs about 0.25 s to import and only polygon charts need it.
    from matplotlib.path import Path as MplPath

    ny, nx = shape
    res = resolution_m
    x0, y0 = origin_xy
    land = np.zeros((ny, nx), dtype=bool)
    for exterior, holes in shapes:
        lo = exterior.min(axis=0)
        hi = exterior.max(axis=0)
        # Window of cells whose centres can be inside (bounding box).
        i0 = max(int(np.floor((lo[0] - x0) / res)), 0)
        i1 = min(int(np.ceil((hi[0] - x0) / res)) + 1, nx)
        j0 = max(int(np.floor((lo[1] - y0) / res)), 0)
        j1 = min(int(np.ceil((hi[1] - y0) / res)) + 1, ny)
        if i0 < i1 and j0 < j1:
            gx, gy = np.meshgrid(
                x0 + (np.arange(i0, i1) + 0.5) * res, y0 + (np.arange(j0, j1) + 0.5) * res
            )
            pts = np.column_stack((gx.ravel(), gy.ravel()))
            inside = MplPath(exterior).contains_points(pts)
            for h in holes:
                inside &= ~MplPath(h).contains_points(pts)
            land[j0:j1, i0:i1] |= inside.reshape(gx.shape)
        if touch:
            for ring in (exterior, *holes):
                closed = np.vstack((ring, ring[:1]))
                u = (closed[:, 0] - x0) / res
                v = (closed[:, 1] - y0) / res
                _, i, j = segment_cells(u[:-1], v[:-1], u[1:], v[1:])
                keep = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
                land[j[keep], i[keep]] = True
    return land
