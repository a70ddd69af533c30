"""Chromosome <-> B-spline path (Section 3.1.1 and 3.1.3, Eq. 12; Fig. 5).

A DE individual holds ``r`` free control points, coded as in Eq. 12::

    C_i = [x_1, ..., x_r, y_1, ..., y_r]        (2r genes)

The path is the clamped B-spline whose control polygon is ``start, c_1..c_r, goal``: a
clamped knot vector makes the curve start exactly at ``start`` and end exactly at ``goal``
(the boundary conditions of Eq. 5), tangent to the first and last legs of the polygon, and
lie inside the convex hull of the polygon (so inside the mission region when every gene is).

Everything here is vectorised over a population: control points ``(P, r, 2)`` give paths
``(P, n, 2)`` in one pass. The knot vector is uniform and the same for every individual, so
the B-spline basis at fixed parameter values is a constant matrix (cached): evaluating a
population is one matrix product. The dense parameter samples are then resampled to ``n``
points equally spaced in arc length (the path ``P = {p_0..p_n}`` that Algorithm 1 walks).

Curvature uses the analytic first and second derivatives of the spline,
``κ(u) = |x'y'' - y'x''| / |r'|³``. The paper's kinematic constraint (Eq. 5, "sharp curves are
undesired"; TH-B050R minimum turning radius 15 m, Section 5) is expressed as
``max κ <= 1/R_min``; :func:`sample_paths` returns both the peak curvature and the *excess
turning* ``∫ max(0, κ - 1/R_min) ds`` [rad], a graded measure of how badly a path violates
the constraint (zero for a compliant path), which the planner uses to rank infeasible paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np
from scipy.interpolate import BSpline

__all__ = [
    "COMPILED_KERNELS",
    "SampledPaths",
    "basis_matrices",
    "chromosome_to_control_points",
    "clamped_knots",
    "control_points_to_chromosome",
    "fit_control_points",
    "sample_paths",
    "straight_line_control_points",
]


def chromosome_to_control_points(chromosomes: np.ndarray) -> np.ndarray:
    """Decode Eq. 12: genes (..., 2r) ``[x_1..x_r, y_1..y_r]`` -> control points (..., r, 2) [m]."""
    c = np.asarray(chromosomes, dtype=float)
    if c.ndim < 1 or c.shape[-1] % 2:
        raise ValueError(f"a chromosome needs an even number of genes (Eq. 12); got {c.shape}")
    r = c.shape[-1] // 2
    return np.stack((c[..., :r], c[..., r:]), axis=-1)


def control_points_to_chromosome(points: np.ndarray) -> np.ndarray:
    """Encode Eq. 12: control points (..., r, 2) [m] -> genes (..., 2r) ``[x.., y..]``."""
    p = np.asarray(points, dtype=float)
    if p.ndim < 2 or p.shape[-1] != 2:
        raise ValueError(f"control points must have shape (..., r, 2); got {p.shape}")
    return np.concatenate((p[..., 0], p[..., 1]), axis=-1)


def straight_line_control_points(start_xy, goal_xy, r: int) -> np.ndarray:
    """``r`` control points evenly spaced on the segment start-goal -> (r, 2) [m].

    Their spline is the straight line itself (a B-spline of collinear, evenly spaced control
    points with a clamped uniform knot vector reproduces the line), which makes it a useful
    seed individual: the minimum-time path in still water or uniform current (Zermelo).
    """
    a = np.asarray(start_xy, dtype=float)
    b = np.asarray(goal_xy, dtype=float)
    f = np.arange(1, r + 1, dtype=float)[:, None] / (r + 1)
    return a + f * (b - a)


def fit_control_points(
    route, start_xy, goal_xy, r: int, degree: int = 3, lead_xy=None
) -> np.ndarray:
    """Free control points (r, 2) [m] whose clamped spline best fits a polyline (least squares).

    The polyline ``route`` (n, 2) is parametrised by its chord length on [0, 1], the knots are
    those of :func:`sample_paths` (clamped, uniform), the end control points are fixed at
    ``start`` and ``goal``, and the r free points minimise the summed squared distance between
    the route's points and the spline at their parameters. The spline of the result is the
    smooth path nearest the route that the chromosome of Eq. 12 can express (used to turn a
    lattice route into a DE individual). Routes with fewer points than the spline has free
    points are densified first so the fit is determined. ``lead_xy`` (2,), if given, is a fixed
    control point after the start (the heading constraint of a re-plan, see
    :func:`planner.planners.make_objective`).
    """
    p = np.asarray(route, dtype=float)
    a = np.asarray(start_xy, dtype=float).reshape(2)
    b = np.asarray(goal_xy, dtype=float).reshape(2)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"route must be (n >= 2, 2); got {p.shape}")
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    if s[-1] <= 0:
        return straight_line_control_points(a, b, r)
    # At least 8 samples per free control point, equally spaced along the route.
    q = np.linspace(0.0, s[-1], max(p.shape[0], 8 * (r + 2)))
    pts = np.column_stack((np.interp(q, s, p[:, 0]), np.interp(q, s, p[:, 1])))
    u = q / s[-1]
    fixed_head = [a] if lead_xy is None else [a, np.asarray(lead_xy, dtype=float).reshape(2)]
    h = len(fixed_head)
    n_ctrl = r + h + 1
    k = min(int(degree), n_ctrl - 1)
    knots = clamped_knots(n_ctrl, k)
    design = BSpline.design_matrix(np.clip(u, 0.0, 1.0 - 1e-12), knots, k).toarray()
    rhs = pts - design[:, -1:] * b - design[:, :h] @ np.vstack(fixed_head)
    # Chord-length parameters, no parameter correction: a route fitted within a few metres
    # is all a DE seed needs (the correction converges slowly and costs more than the fit).
    free, *_ = np.linalg.lstsq(design[:, h:-1], rhs, rcond=None)
    return free


def clamped_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """Clamped uniform knots on [0, 1] for ``n_ctrl`` control points -> (n_ctrl + degree + 1,)."""
    if degree < 1 or n_ctrl < degree + 1:
        raise ValueError(f"need n_ctrl >= degree + 1 >= 2; got n_ctrl={n_ctrl}, degree={degree}")
    n_inner = n_ctrl - degree - 1
    inner = np.linspace(0.0, 1.0, n_inner + 2)[1:-1]
    return np.concatenate((np.zeros(degree + 1), inner, np.ones(degree + 1)))


@lru_cache(maxsize=32)
def basis_matrices(n_ctrl: int, degree: int, n_dense: int) -> tuple[np.ndarray, ...]:
    """B-spline basis and its first two derivatives at ``n_dense`` uniform parameters.

    Returns three read-only (n_dense, n_ctrl) matrices ``B0, B1, B2`` such that for control
    points ``Q`` (n_ctrl, 2) the curve is ``B0 @ Q`` and its parameter derivatives are
    ``B1 @ Q`` and ``B2 @ Q`` (parameter u in [0, 1]).
    """
    knots = clamped_knots(n_ctrl, degree)
    u = np.linspace(0.0, 1.0, n_dense)
    # A spline whose coefficient vectors are the unit vectors yields each basis function.
    spl = BSpline(knots, np.eye(n_ctrl), degree, extrapolate=False)
    mats = [spl(u)]
    for order in (1, 2):
        if order <= degree:
            mats.append(spl.derivative(order)(u))
        else:  # a piecewise-linear path has no second derivative inside its pieces
            mats.append(np.zeros((n_dense, n_ctrl)))
    out = []
    for m in mats:
        m = np.nan_to_num(np.asarray(m, dtype=float))
        m.setflags(write=False)
        out.append(m)
    return tuple(out)


@lru_cache(maxsize=32)
def _stacked_basis(n_ctrl: int, degree: int, n_dense: int) -> np.ndarray:
    """``[B0 | B1 | B2]`` transposed and contiguous -> (n_ctrl, 3 n_dense), for one GEMM."""
    out = np.ascontiguousarray(np.concatenate(basis_matrices(n_ctrl, degree, n_dense)).T)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class SampledPaths:
    """A population of B-spline paths sampled for evaluation.

    Attributes:
        points: (P, n, 2) arc-length samples p_0..p_{n-1} [m]; p_0 = start, p_{n-1} = goal.
        length_m: (P,) length of the sampled polyline [m].
        max_curvature: (P,) peak curvature of the spline [1/m] (at the dense samples).
        excess_turn_rad: (P,) ``∫ max(0, κ - κ_max) ds`` [rad]; 0 when the path respects the
            minimum turning radius everywhere.
    """

    points: np.ndarray
    length_m: np.ndarray
    max_curvature: np.ndarray
    excess_turn_rad: np.ndarray

    @property
    def min_radius_m(self) -> np.ndarray:
        """(P,) tightest turning radius along each path [m] (inf for a straight path)."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.max_curvature


def _resample_by_arc_length(x: np.ndarray, y: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Resample polylines given as coordinates x, y (P, m) to ``n`` points equally spaced in
    arc length -> points (P, n, 2) and polyline length (P,).

    All rows are handled by one ``searchsorted``: each row's normalised cumulative length in
    [0, 1] is shifted by twice its row index, which keeps the flattened array sorted.
    """
    p_count, m = x.shape
    seg = np.hypot(np.diff(x, axis=1), np.diff(y, axis=1))  # (P, m-1)
    s = np.empty((p_count, m))
    s[:, 0] = 0.0
    np.cumsum(seg, axis=1, out=s[:, 1:])
    total = s[:, -1].copy()
    safe_total = np.where(total > 0, total, 1.0)
    rows = 2.0 * np.arange(p_count)[:, None]
    u_out = np.linspace(0.0, 1.0, n)
    flat_s = (s / safe_total[:, None] + rows).ravel()
    idx = np.searchsorted(flat_s, (u_out[None, :] + rows).ravel(), side="right") - 1
    base = (np.arange(p_count) * m)[:, None]
    # Segment index within each row, then back to a flat index into the (P, m) arrays.
    local = np.clip(idx.reshape(p_count, n) - base, 0, m - 2)
    flat = (local + base).ravel()
    s_lo = s.ravel()[flat]
    seg_len = np.diff(s, axis=1).ravel()[(local + np.arange(p_count)[:, None] * (m - 1)).ravel()]
    want = (u_out[None, :] * total[:, None]).ravel()
    frac = np.clip((want - s_lo) / np.where(seg_len > 0, seg_len, 1.0), 0.0, 1.0)
    xf, yf = x.ravel(), y.ravel()
    px = xf[flat] + frac * (xf[flat + 1] - xf[flat])
    py = yf[flat] + frac * (yf[flat + 1] - yf[flat])
    pts = np.stack((px, py), axis=-1).reshape(p_count, n, 2)
    # The ends are exact by construction; pin them against round-off.
    pts[:, 0, 0], pts[:, 0, 1] = x[:, 0], y[:, 0]
    pts[:, -1, 0], pts[:, -1, 1] = x[:, -1], y[:, -1]
    return pts, total


def _curvature_and_resample_loop(x, y, x1, y1, x2, y2, n, r_min, du, pts, kmax, excess, s):
    """Per row: peak curvature, excess turning and arc-length resampling (compiled).

    The same arithmetic as the numpy path of :func:`sample_paths`, as one pass per row
    (a merge of the sorted cumulative lengths with the sorted target lengths). ``s`` (m,)
    is scratch for a row's cumulative length, passed in so that the kernel allocates
    nothing (numpy's ``empty`` would be one more compilation on the first run).
    """
    n_rows, m = x.shape
    for p in range(n_rows):
        peak = 0.0
        acc = 0.0
        for i in range(m):
            cr = abs(x1[p, i] * y2[p, i] - y1[p, i] * x2[p, i])
            sp = np.sqrt(x1[p, i] * x1[p, i] + y1[p, i] * y1[p, i])
            sp = sp if sp > 1e-12 else 1e-12
            kap = cr / (sp * sp * sp)
            peak = kap if kap > peak else peak
            f = cr / (sp * sp) - sp / r_min
            if f > 0.0:
                acc += 0.5 * f if (i == 0 or i == m - 1) else f
        kmax[p] = peak
        excess[p] = du * acc
        s[0] = 0.0
        for i in range(1, m):
            ddx, ddy = x[p, i] - x[p, i - 1], y[p, i] - y[p, i - 1]
            s[i] = s[i - 1] + np.sqrt(ddx * ddx + ddy * ddy)
        total = s[m - 1]
        k = 0
        for j in range(n):
            want = total * (j / (n - 1))
            while k < m - 2 and s[k + 1] <= want:
                k += 1
            seg = s[k + 1] - s[k]
            fr = (want - s[k]) / seg if seg > 0.0 else 0.0
            fr = 0.0 if fr < 0.0 else (1.0 if fr > 1.0 else fr)
            pts[p, j, 0] = x[p, k] + fr * (x[p, k + 1] - x[p, k])
            pts[p, j, 1] = y[p, k] + fr * (y[p, k + 1] - y[p, k])
        pts[p, 0, 0], pts[p, 0, 1] = x[p, 0], y[p, 0]
        pts[p, n - 1, 0], pts[p, n - 1, 1] = x[p, m - 1], y[p, m - 1]


# Compiled with numba (a declared dependency); the numpy path stays as the test reference.
_curvature_and_resample = numba.njit(cache=True, nogil=True)(_curvature_and_resample_loop)
#: The numba kernels a mission calls from Python (the warm-up and its cache check).
COMPILED_KERNELS = (_curvature_and_resample,)


def sample_paths(
    start_xy,
    goal_xy,
    control_points: np.ndarray,
    n_samples: int = 101,
    degree: int = 3,
    oversampling: int = 4,
    r_min_m: float = 15.0,
    backend: str = "auto",
) -> SampledPaths:
    """Clamped B-spline paths from ``start`` through control points to ``goal`` (Section 3.1.3).

    Args:
        start_xy: (2,) start A [m].
        goal_xy: (2,) goal B [m].
        control_points: (P, r, 2) or (r, 2) free control points [m] (decoded Eq. 12).
        n_samples: number of arc-length samples n (>= 2) per path, ends included.
        degree: spline degree (3 = cubic); lowered automatically when r + 2 control points
            cannot carry it (r = 0 gives the straight line).
        oversampling: dense parameter samples per output segment, used for the arc-length
            table and the curvature check.
        r_min_m: minimum turning radius [m] for the excess-turning measure (paper: 15 m).
        backend: ``"numpy"``, ``"compiled"`` (numba) or ``"auto"`` (= compiled);
            both give the same numbers to round-off.

    Returns:
        :class:`SampledPaths` with points (P, n, 2) (P = 1 for a single (r, 2) input).
    """
    a = np.asarray(start_xy, dtype=float).reshape(2)
    b = np.asarray(goal_xy, dtype=float).reshape(2)
    cp = np.asarray(control_points, dtype=float)
    if cp.ndim == 2:
        cp = cp[None]
    if cp.ndim != 3 or cp.shape[-1] != 2:
        raise ValueError(f"control_points must be (P, r, 2) or (r, 2); got {cp.shape}")
    if n_samples < 2:
        raise ValueError(f"n_samples must be >= 2; got {n_samples}")
    if oversampling < 1:
        raise ValueError(f"oversampling must be >= 1; got {oversampling}")
    if r_min_m <= 0:
        raise ValueError(f"r_min_m must be > 0; got {r_min_m}")
    p_count, r, _ = cp.shape
    n_ctrl = r + 2
    k = min(int(degree), n_ctrl - 1)
    # Work on separate x and y arrays (P, n_ctrl): each product below is one small GEMM.
    cx = np.empty((p_count, n_ctrl))
    cy = np.empty((p_count, n_ctrl))
    cx[:, 0], cy[:, 0] = a
    cx[:, -1], cy[:, -1] = b
    cx[:, 1:-1], cy[:, 1:-1] = cp[..., 0], cp[..., 1]
    n_dense = (n_samples - 1) * oversampling + 1
    stacked = _stacked_basis(n_ctrl, k, n_dense)  # (n_ctrl, 3 m): [B0 | B1 | B2] transposed
    out = np.concatenate((cx, cy)) @ stacked  # one GEMM for curve and both derivatives
    m = n_dense
    x, y = out[:p_count, :m], out[p_count:, :m]  # (P, m) curve
    x1, y1 = out[:p_count, m : 2 * m], out[p_count:, m : 2 * m]  # dr/du
    x2, y2 = out[:p_count, 2 * m :], out[p_count:, 2 * m :]  # d2r/du2
    du = 1.0 / (n_dense - 1)
    if backend not in ("auto", "numpy", "compiled"):
        raise ValueError(f"backend must be 'auto', 'numpy' or 'compiled'; got {backend!r}")
    if backend != "numpy":
        pts = np.empty((p_count, n_samples, 2))
        kmax = np.empty(p_count)
        excess = np.empty(p_count)
        # C-contiguous copies: one compiled signature whether P is 1 (slices already
        # contiguous) or more (strided slices), instead of a second full compile.
        x, y, x1, y1, x2, y2 = (np.ascontiguousarray(c) for c in (x, y, x1, y1, x2, y2))
        _curvature_and_resample(
            x, y, x1, y1, x2, y2, n_samples, float(r_min_m), du, pts, kmax, excess,
            np.empty(x.shape[1]),
        )  # fmt: skip
    else:
        cross = np.abs(x1 * y2 - y1 * x2)  # (P, m)
        speed = np.maximum(np.hypot(x1, y1), 1e-12)  # |dr/du| [m per unit u]
        kmax = (cross / (speed * speed * speed)).max(axis=1)
        # ∫ max(0, κ - κmax) ds with ds = |r'| du: the integrand |cross|/|r'|² - κmax |r'|
        # stays bounded where |r'| is small but nonzero; a true cusp shows up as a huge value.
        integrand = np.maximum(0.0, cross / (speed * speed) - speed / r_min_m)
        excess = du * (integrand.sum(axis=1) - 0.5 * (integrand[:, 0] + integrand[:, -1]))
        pts, _ = _resample_by_arc_length(x, y, n_samples)
    length = np.hypot(np.diff(pts[..., 0], axis=1), np.diff(pts[..., 1], axis=1)).sum(axis=1)
    return SampledPaths(pts, length, kmax, excess)
