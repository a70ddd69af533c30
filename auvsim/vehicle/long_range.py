"""A hull mode affordable over days: the steady-state crab model of the path follower.

The MuJoCo hull (:mod:`auvsim.vehicle.simulator`) resolves the surge, sway and yaw dynamics
at 100 Hz; its transients (seconds to a minute) do not matter on a 200 km leg through
mesoscale eddies, where the current changes over kilometres and hours. The long-range mode
keeps what does matter: the vehicle holds its water-relative speed ``V`` and the path
follower (LOS toward a point ``lookahead_m`` ahead on the path, with the crab angle that
cancels the cross-path current, as the ``clos`` guidance law does in steady state) points the
hull so that its velocity over ground runs toward that point:

    d = unit vector from the vehicle to the lookahead point,   c = current at the vehicle,
    c_⊥ = c - (c·d) d,    water velocity w = -c_⊥ + sqrt(V² - |c_⊥|²) d     (|c_⊥| <= V),
    w = -V c_⊥ / |c_⊥| otherwise (the best the hull can do: it drifts),
    ṗ = w + c,

integrated with the explicit midpoint rule at ``step_s`` (30 s by default). Energy is the
shaft power of the full hull cruising at ``V`` in still water (measured once per speed by
:func:`steady_shaft_power_w` with the MuJoCo hull) times the time flown: the propeller
turns at the cruise rpm whatever the current, as the speed loop holds ``V`` through the
water.

Error against the full hull on 10 km legs through the real altimetry field:
:func:`compare_with_full_hull` (README "The real ocean" gives the figures;
tests/auvsim/vehicle/test_long_range.py holds the 1 % target).
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass

import numpy as np

from planner.currents.fields import CurrentField, GriddedCurrent

__all__ = [
    "LongRangeTrack",
    "compare_with_full_hull",
    "crab_water_velocity",
    "fly_path_long_range",
    "point_sampler",
    "steady_shaft_power_w",
]


@dataclass
class LongRangeTrack:
    """A flown long-range track: one row per step.

    Attributes: t_s (n,) [s]; xy (n, 2) [m]; water_velocity (n, 2) [m/s] (the hull's velocity
    through the water, so its heading); progress_m (n,) arc length along the path [m];
    cross_track_m (n,) signed distance from the path [m] (left positive); reached_end: the
    path's end was reached; arrival_t_s: time the goal circle was entered (nan: not).
    """

    t_s: np.ndarray
    xy: np.ndarray
    water_velocity: np.ndarray
    progress_m: np.ndarray
    cross_track_m: np.ndarray
    reached_end: bool = False
    arrival_t_s: float = math.nan


def crab_water_velocity(direction: np.ndarray, current: np.ndarray, speed_mps: float):
    """Water velocity (2,) of speed ``V`` whose sum with ``current`` runs along ``direction``."""
    d = direction
    along = current[0] * d[0] + current[1] * d[1]
    perp = current - along * d
    p2 = perp[0] * perp[0] + perp[1] * perp[1]
    v2 = speed_mps * speed_mps
    if p2 <= v2:
        return -perp + math.sqrt(v2 - p2) * d
    return -perp * (speed_mps / math.sqrt(p2))


class _Polyline:
    """Arc length, projection and point-at-arc on a sampled path (n, 2)."""

    def __init__(self, path_xy: np.ndarray) -> None:
        self.p = np.asarray(path_xy, float)
        seg = np.diff(self.p, axis=0)
        self.seg = seg
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.s0 = np.concatenate(([0.0], np.cumsum(self.seg_len)))
        self.length = float(self.s0[-1])
        self.tangent = seg / np.maximum(self.seg_len, 1e-12)[:, None]

    def project(self, xy: np.ndarray, s_min: float) -> tuple[float, float]:
        """(arc length, signed cross-track) of ``xy``'s nearest point at arc >= ``s_min``.

        A compiled loop over the segments (:func:`_nearest_segment`), the same arithmetic as
        :meth:`project_numpy` to the bit; a long-range mission projects twice per step."""
        x, y = float(xy[0]), float(xy[1])
        k, w, dist = _nearest_segment()(self.p, self.tangent, self.seg_len, self.s0, x, y, s_min)
        t = self.tangent[k]
        side = t[0] * (y - self.p[k, 1]) - t[1] * (x - self.p[k, 0])
        return float(self.s0[k] + w), float(math.copysign(dist, side))

    def project_numpy(self, xy: np.ndarray, s_min: float) -> tuple[float, float]:
        """:meth:`project` in whole-array numpy (the reference the compiled loop is held to)."""
        rel = xy - self.p[:-1]
        w = np.clip((rel * self.tangent).sum(1), 0.0, self.seg_len)
        foot = self.p[:-1] + self.tangent * w[:, None]
        dist = np.hypot(*(xy - foot).T)
        dist[self.s0[:-1] + w < s_min] = np.inf
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]):
            k = self.seg_len.size - 1
        t = self.tangent[k]
        side = t[0] * rel[k, 1] - t[1] * rel[k, 0]
        return float(self.s0[k] + w[k]), float(math.copysign(dist[k], side))

    def at(self, s: float) -> np.ndarray:
        """The point at arc length ``s``; past the end, on the last segment's extension (so
        a lookahead point never lies behind a vehicle that has just passed the end)."""
        s = max(s, 0.0)
        k = min(int(np.searchsorted(self.s0, s, side="right")) - 1, self.seg_len.size - 1)
        return self.p[k] + self.tangent[k] * (s - self.s0[k])


@functools.cache
def _nearest_segment():
    """The compiled :func:`~auvsim.vehicle.long_range_kernel.nearest_segment` (numba, cached
    on disk; compiled on the first long-range flight, so the main job never pays for it)."""
    from auvsim.vehicle.long_range_kernel import compiled_nearest_segment

    return compiled_nearest_segment()


def point_sampler(current: CurrentField):
    """``(x, y, t) -> (u, v)`` for one point: scalar arithmetic for a :class:`GriddedCurrent`
    (the truth of a long-range mission; 50x faster than its vectorised ``velocity`` on one
    point, same values: linear in x, y and t, edges held), else the field's own method."""
    if not isinstance(current, GriddedCurrent):

        def generic(x: float, y: float, t: float) -> tuple[float, float]:
            c = np.asarray(current.velocity(np.array([x, y]), t), float).reshape(2)
            return float(c[0]), float(c[1])

        return generic
    xs, ys = current.x_m.tolist(), current.y_m.tolist()
    ts = np.atleast_1d(current.t_s).tolist()
    nt = len(ts)
    u = np.asarray(current.u, float).reshape(nt, len(ys), len(xs))
    v = np.asarray(current.v, float).reshape(nt, len(ys), len(xs))

    def cell(axis: list, q: float) -> tuple[int, float]:
        q = min(max(q, axis[0]), axis[-1])
        i = min(max(bisect.bisect_right(axis, q) - 1, 0), len(axis) - 2)
        return i, (q - axis[i]) / (axis[i + 1] - axis[i])

    def gridded(x: float, y: float, t: float) -> tuple[float, float]:
        ix, fx = cell(xs, x)
        iy, fy = cell(ys, y)
        slices: tuple[tuple[int, float], ...]
        if nt == 1:
            slices = ((0, 1.0),)
        else:
            it, ft = cell(ts, t)
            slices = ((it, 1.0 - ft), (it + 1, ft))
        cu = cv = 0.0
        for k, wt in slices:
            w00, w01 = wt * (1 - fy) * (1 - fx), wt * (1 - fy) * fx
            w10, w11 = wt * fy * (1 - fx), wt * fy * fx
            uk, vk = u[k], v[k]
            cu += (w00 * uk[iy, ix] + w01 * uk[iy, ix + 1] + w10 * uk[iy + 1, ix]
                   + w11 * uk[iy + 1, ix + 1])  # fmt: skip
            cv += (w00 * vk[iy, ix] + w01 * vk[iy, ix + 1] + w10 * vk[iy + 1, ix]
                   + w11 * vk[iy + 1, ix + 1])  # fmt: skip
        return float(cu), float(cv)

    return gridded


def _ground_velocity(line, xy, t, s_min, current, speed_mps, lookahead_m):
    s, _ = line.project(xy, s_min)
    target = line.at(s + lookahead_m)
    d = target - xy
    # np.hypot (the C library's), not math.hypot (CPython's own, which rounds differently in
    # the last bit): the compiled loop calls the C library's, and must give the same track.
    n = float(np.hypot(d[0], d[1]))
    if n < 1e-9:
        d = line.tangent[-1]
    else:
        d = d / n
    c = np.array(current(float(xy[0]), float(xy[1]), t))
    w = crab_water_velocity(d, c, speed_mps)
    return w + c, w


def _goal_entry(p0, p1, goal, radius) -> float | None:
    """Fraction in [0, 1] of the step p0 -> p1 where the goal circle is entered, or None."""
    dp, r0 = p1 - p0, p0 - goal
    a, b, c = dp @ dp, 2.0 * (r0 @ dp), r0 @ r0 - radius * radius
    if c <= 0:
        return 0.0
    disc = b * b - 4 * a * c
    if a <= 0 or disc < 0:
        return None
    tau = (-b - math.sqrt(disc)) / (2 * a)
    return tau if 0.0 <= tau <= 1.0 else None


def fly_path_long_range(
    path_xy: np.ndarray,
    current: CurrentField,
    *,
    speed_mps: float,
    t0_s: float = 0.0,
    until_s: float | None = None,
    start_xy=None,
    step_s: float = 30.0,
    lookahead_m: float = 500.0,
    goal_xy=None,
    goal_radius_m: float = 0.0,
    compiled: bool = True,
) -> LongRangeTrack:
    """Fly ``path_xy`` (n, 2) [m] from ``start_xy`` (default its first point) with the crab
    model until ``until_s`` (default: 3 x the still-water time + 1 h), the path's end or the
    goal circle (``goal_xy``, ``goal_radius_m``).

    Through a :class:`GriddedCurrent` the loop runs compiled
    (:func:`auvsim.vehicle.long_range_kernel.fly_gridded`, the same track to the bit);
    ``compiled=False`` or any other field runs it here, in Python."""
    line = _Polyline(path_xy)
    xy = np.asarray(path_xy[0] if start_xy is None else start_xy, float).copy()
    if until_s is None:
        until_s = t0_s + 3.0 * line.length / speed_mps + 3600.0
    goal = None if goal_xy is None else np.asarray(goal_xy, float)
    if compiled and isinstance(current, GriddedCurrent):
        from auvsim.vehicle.long_range_kernel import fly_gridded

        nt = np.atleast_1d(current.t_s).size
        ny, nx = current.y_m.size, current.x_m.size
        grid = (
            current.x_m, current.y_m, np.ascontiguousarray(np.atleast_1d(current.t_s), float),
            np.ascontiguousarray(np.asarray(current.u, float).reshape(nt, ny, nx)),
            np.ascontiguousarray(np.asarray(current.v, float).reshape(nt, ny, nx)),
        )  # fmt: skip
        t, rows_xy, rows_w, s, c, reached, arrival = fly_gridded(
            line, grid, xy, t0_s, until_s, step_s, speed_mps, lookahead_m, goal, goal_radius_m
        )
        return LongRangeTrack(t, rows_xy, rows_w, s, c, reached, arrival)
    current = point_sampler(current)
    rows_t, rows_xy, rows_w, rows_s, rows_c = [], [], [], [], []
    t, s_prev, reached, arrival = float(t0_s), 0.0, False, math.nan
    while t < until_s - 1e-9:
        dt = min(step_s, until_s - t)
        v1, w1 = _ground_velocity(line, xy, t, s_prev, current, speed_mps, lookahead_m)
        mid = xy + 0.5 * dt * v1
        v2, w2 = _ground_velocity(line, mid, t + 0.5 * dt, s_prev, current, speed_mps, lookahead_m)
        new = xy + dt * v2
        if goal is not None:
            tau = _goal_entry(xy, new, goal, goal_radius_m)
            if tau is not None:
                arrival = t + tau * dt
                new, dt = xy + tau * dt * v2, tau * dt
        xy, t = new, t + dt
        s_prev, cross = line.project(xy, s_prev - lookahead_m)
        rows_t.append(t)
        rows_xy.append(xy.copy())
        rows_w.append(w2)
        rows_s.append(s_prev)
        rows_c.append(cross)
        if math.isfinite(arrival):
            break
        if s_prev >= line.length - 1e-6 or float(np.hypot(*(xy - line.p[-1]))) < 1.0:
            reached = True
            break
    return LongRangeTrack(
        np.asarray(rows_t), np.asarray(rows_xy).reshape(-1, 2), np.asarray(rows_w).reshape(-1, 2),
        np.asarray(rows_s), np.asarray(rows_c), reached, arrival,
    )  # fmt: skip


@functools.lru_cache(maxsize=16)
def steady_shaft_power_w(speed_mps: float) -> float:
    """Shaft power [W] of the full MuJoCo hull cruising at ``speed_mps`` in still water."""
    from auvsim.vehicle.guidance import GuidanceSettings
    from auvsim.vehicle.simulator import VehicleSimulator
    from planner.currents.fields import ZeroCurrent

    sim = VehicleSimulator(
        ZeroCurrent(), np.zeros(2), 0.0, guidance=GuidanceSettings(speed_mps=speed_mps),
        start_speed_mps=speed_mps,
    )  # fmt: skip
    sim.set_path(np.array([[0.0, 0.0], [speed_mps * 1000.0, 0.0]]))
    tr = sim.advance(300.0)
    late = tr.t_s >= tr.t_s[-1] - 150.0
    return float(np.polyfit(tr.t_s[late], tr.energy_j[late], 1)[0])


def compare_with_full_hull(
    path_xy: np.ndarray, current: CurrentField, speed_mps: float, t0_s: float = 0.0, **kwargs
) -> dict:
    """Fly ``path_xy`` with the full MuJoCo hull and the long-range mode -> their differences.

    At each long-range row the full hull's position at the same time (interpolated in its
    10 Hz rows) is compared in the path's frame: along-track and cross-track differences [m]
    (their maxima over the leg, absolute and as % of the leg's length), the arrival times at
    the path's end [s] and the energies [J].
    """
    from auvsim.vehicle.guidance import GuidanceSettings
    from auvsim.vehicle.simulator import fly_path

    full = fly_path(
        path_xy, current, t0_s=t0_s, guidance=GuidanceSettings(speed_mps=speed_mps),
        start_speed_mps=speed_mps,
    )  # fmt: skip
    lr = fly_path_long_range(path_xy, current, speed_mps=speed_mps, t0_s=t0_s, **kwargs)
    line = _Polyline(path_xy)
    t_common = lr.t_s[lr.t_s <= full.t_s[-1]]
    fx = np.interp(t_common, full.t_s, full.x)
    fy = np.interp(t_common, full.t_s, full.y)
    along, cross = [], []
    for k in range(t_common.size):
        s_full, c_full = line.project(np.array([fx[k], fy[k]]), 0.0)
        along.append(lr.progress_m[k] - s_full)
        cross.append(lr.cross_track_m[k] - c_full)
    length = line.length
    along_max, cross_max = float(np.max(np.abs(along))), float(np.max(np.abs(cross)))
    energy_lr = steady_shaft_power_w(speed_mps) * (lr.t_s[-1] - t0_s)
    return {
        "leg_m": length,
        "along_track_max_m": along_max,
        "cross_track_max_m": cross_max,
        "along_track_max_pct": 100.0 * along_max / length,
        "cross_track_max_pct": 100.0 * cross_max / length,
        "time_full_s": float(full.t_s[-1] - t0_s),
        "time_long_range_s": float(lr.t_s[-1] - t0_s),
        "energy_full_j": float(full.energy_j[-1]),
        "energy_long_range_j": float(energy_lr),
    }
