"""The compiled trilinear interpolation of :class:`planner.currents.fields.GriddedCurrent`.

One numba loop over the query points does what the numpy version does with whole-array
operations: per axis the lower node and the fraction (``searchsorted(side="right") - 1``,
clipped to the last cell, the query held inside the axis), then the 8 corners of the
(t, y, x) cell weighted and summed in the same order. The arithmetic is the numpy version's
step for step, so the two agree to the bit (``tests/planner/currents/test_gridded_kernel.py``).
It is 5-10x faster on the planner's large calls, because it gathers no (n, 8, 2) corner
array. On the hull's 7-point calls it is faster still, because there is no per-call array
overhead.

Compiled with ``cache=True`` on first use (a gridded field), so a mission whose current has no
grid never compiles it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["HAVE_NUMBA", "count_at_most", "grid_cell", "trilinear_velocity"]

try:
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a hard dependency of the package
    HAVE_NUMBA = False


def count_at_most(axis: np.ndarray, q: float) -> int:
    """How many of the increasing ``axis`` are <= ``q``: ``searchsorted(axis, q, "right")``
    by bisection (numpy's searchsorted costs a compilation of its own in numba)."""
    lo, hi = 0, axis.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if axis[mid] <= q:
            lo = mid + 1
        else:
            hi = mid
    return lo


def grid_cell(axis: np.ndarray, q: float) -> tuple[int, float]:
    """Lower node index (clipped to the last cell) and fraction of ``q`` on ``axis``, the
    query held inside the axis: the interpolation cell of one coordinate."""
    n = axis.shape[0]
    if q < axis[0]:
        q = axis[0]
    if q > axis[n - 1]:
        q = axis[n - 1]
    i = count_at_most(axis, q) - 1
    if i > n - 2:
        i = n - 2
    if i < 0:
        i = 0
    return i, (q - axis[i]) / (axis[i + 1] - axis[i])


def _trilinear_loop(t_axis, y_axis, x_axis, values, offsets, t, xy, out) -> None:
    """``out[k] = `` the trilinear value at ``(t[k], xy[k, 1], xy[k, 0])`` -> fills out (n, 2).

    ``values``: (nt * ny * nx, 2), the (t, y, x) grid flattened; ``offsets`` (8,): linear
    index of corner k = (dt, dy, dx) in binary order from the cell's lower corner; ``t``:
    (n,) or (1,), one time for every point.
    """
    ny, nx = y_axis.shape[0], x_axis.shape[0]
    one_time = t.shape[0] == 1
    for k in range(xy.shape[0]):
        it, wt = grid_cell(t_axis, t[0] if one_time else t[k])
        iy, wy = grid_cell(y_axis, xy[k, 1])
        ix, wx = grid_cell(x_axis, xy[k, 0])
        base = (it * ny + iy) * nx + ix
        u = 0.0
        v = 0.0
        c = 0
        for a in range(2):
            ft = 1.0 - wt if a == 0 else wt
            for b in range(2):
                fty = ft * (1.0 - wy if b == 0 else wy)
                for d in range(2):
                    w = fty * (1.0 - wx if d == 0 else wx)
                    node = base + offsets[c]
                    u += w * values[node, 0]
                    v += w * values[node, 1]
                    c += 1
        out[k, 0] = u
        out[k, 1] = v


_trilinear_compiled: Any = _trilinear_loop
if HAVE_NUMBA:
    count_at_most = numba.njit(cache=True, nogil=True)(count_at_most)
    grid_cell = numba.njit(cache=True, nogil=True)(grid_cell)
    _trilinear_compiled = numba.njit(cache=True, nogil=True)(_trilinear_loop)


def trilinear_velocity(axes, values, offsets, t, xy) -> np.ndarray:
    """The compiled loop on C-contiguous float64 points xy (n, 2) and times t (n,) or (1,)
    -> (n, 2) [m/s]."""
    t_axis, y_axis, x_axis = axes
    out = np.empty((xy.shape[0], 2))
    _trilinear_compiled(t_axis, y_axis, x_axis, values, offsets, t, xy, out)
    return out
