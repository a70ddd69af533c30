"""Ocean current fields: the Lamb-Oseen vortex model of the paper and friends.

Every field implements the :class:`CurrentField` protocol: ``velocity(xy, t_s)`` takes
points of any leading shape ``(..., 2)`` (metres, ENU: x east, y north) and a time in
seconds that is a scalar or broadcasts against ``xy.shape[:-1]``, and returns the current
``(..., 2)`` in m/s. All evaluation is vectorised numpy: no Python loop over points.

Fields: still water, uniform, linear in space and time (a background mean flow), tidal
harmonics (:class:`TidalCurrent`), moving Lamb-Oseen vortices, a regular grid (e.g. an
ocean-model forecast read by :mod:`planner.currents.gridded`), and their sum (:class:`SumCurrent`),
which is how a truth world composes its parts.

Paper references: Eq. 10 (Lamb-Oseen vortex velocity), Eq. 11 (constant-velocity drift of
the vortex centres). The paper's Eq. 10 carries a sign typo in the exponent
(``exp(-(-r²)/δ²)`` would blow up); the physical Lamb-Oseen vortex, used here, has
``1 - exp(-r²/δ²)``.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "VORTEX_STATE",
    "CurrentField",
    "TIDAL_PERIODS_H",
    "GriddedCurrent",
    "LinearCurrent",
    "MovingVortexField",
    "ScalarGrid",
    "SumCurrent",
    "TidalConstituent",
    "TidalCurrent",
    "UniformCurrent",
    "ZeroCurrent",
    "lamb_oseen_velocity",
    "max_speed_on_grid",
    "time_arrays_exact",
]

#: Column order of a vortex state row (Eq. 25): centre (m), centre velocity (m/s),
#: strength Γ (m²/s, positive = counter-clockwise), core radius δ (m).
VORTEX_STATE = ("x", "y", "vx", "vy", "gamma", "delta")


@runtime_checkable
class CurrentField(Protocol):
    """A 2-D current field ``V_c(x, y, t)``."""

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        """Current at points ``xy`` (..., 2) [m] and time(s) ``t_s`` [s] -> (..., 2) [m/s]."""
        ...


def _regular_core_factor(r2: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``(1 - exp(-r²/δ²)) / r²`` evaluated without 0/0 at the vortex centre.

    With ``s = r²/δ²`` this is ``-expm1(-s)/s / δ²``; ``-expm1(-s)/s -> 1 - s/2`` as s -> 0,
    so the value at the centre is ``1/δ²`` and the velocity there is exactly zero and
    continuous (solid-body rotation of the core).
    """
    s = r2 / (delta * delta)
    small = s < 1e-8
    s_safe = np.where(small, 1.0, s)
    ratio = np.where(small, 1.0 - 0.5 * s, -np.expm1(-s_safe) / s_safe)
    return ratio / (delta * delta)


def lamb_oseen_velocity(
    xy: np.ndarray,
    centre: np.ndarray,
    gamma: float | np.ndarray,
    delta: float | np.ndarray,
) -> np.ndarray:
    """Velocity of one Lamb-Oseen vortex (Eq. 10, with the exponent's sign corrected).

    ``v = Γ / (2π r²) · (1 - exp(-r²/δ²)) · (-(y - y0), x - x0)``

    Args:
        xy: points (..., 2) [m].
        centre: vortex centre (..., 2) [m], broadcast against ``xy``.
        gamma: strength Γ [m²/s], broadcast against ``xy.shape[:-1]``.
        delta: core radius δ [m] (> 0), broadcast against ``xy.shape[:-1]``.

    Returns:
        (..., 2) velocity [m/s]. Tangential; peak speed ≈ 0.1016 Γ/δ at r ≈ 1.1209 δ;
        ≈ Γ/(2πr) far away.
    """
    xy = np.asarray(xy, dtype=float)
    d = xy - np.asarray(centre, dtype=float)
    dx = d[..., 0]
    dy = d[..., 1]
    r2 = dx * dx + dy * dy
    k = (
        np.asarray(gamma, dtype=float)
        / (2.0 * np.pi)
        * _regular_core_factor(r2, np.asarray(delta, dtype=float))
    )
    return np.stack((-k * dy, k * dx), axis=-1)


def time_arrays_exact(field: Any) -> bool:
    """Whether ``field.velocity(xy, t)`` with a time per point (an array ``t``) gives, point
    by point and to the bit, what a call per distinct time gives (class attribute
    ``TIME_ARRAYS_EXACT``; a sum when all its parts do). The evaluator then makes one call
    for all its maps. Not so for the vortex fields: their per-point times go another way
    (``np.interp`` per column) than one time's states."""
    if isinstance(field, SumCurrent):
        return all(time_arrays_exact(f) for f in field.fields)
    return bool(getattr(field, "TIME_ARRAYS_EXACT", False))


@dataclass(frozen=True)
class ZeroCurrent:
    """Still water."""

    TIME_ARRAYS_EXACT: ClassVar[bool] = True

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        return np.zeros(shape + (2,))


@dataclass(frozen=True)
class UniformCurrent:
    """A current equal everywhere and always: ``velocity_mps`` = (u, v) [m/s]."""

    TIME_ARRAYS_EXACT: ClassVar[bool] = True
    velocity_mps: tuple[float, float] = (0.0, 0.0)

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        return np.broadcast_to(np.asarray(self.velocity_mps, dtype=float), shape + (2,)).copy()


@dataclass(frozen=True)
class SumCurrent:
    """Superposition of fields (the Lamb-Oseen model is linear in the vortices)."""

    fields: tuple[CurrentField, ...]

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        out = None
        for f in self.fields:
            v = f.velocity(xy, t_s)
            out = v if out is None else out + v
        if out is None:
            return ZeroCurrent().velocity(xy, t_s)
        return out


@dataclass(frozen=True)
class LinearCurrent:
    """A background flow linear in space and in time (a mean flow with a gradient and a trend).

    ``V(p, t) = v0 + G (p - p0) + a (t - t_ref)``

    Attributes:
        velocity_mps: ``v0`` (2,), the flow at ``origin_xy`` and ``t_ref_s`` [m/s].
        gradient_per_s: ``G`` (2, 2) = ``[[du/dx, du/dy], [dv/dx, dv/dy]]`` [1/s].
        origin_xy: ``p0`` (2,) [m], where the flow equals ``v0``.
        rate_mps2: ``a`` (2,), the trend of a slowly varying mean flow [m/s²] (the forecast
            of :class:`planner.tracking.background.MeanFlowFilter` carries it; truth backgrounds
            are steady, ``a = 0``).
        t_ref_s: ``t_ref`` [s].

    With ``G = 0`` and ``a = 0`` this is :class:`UniformCurrent`.
    """

    velocity_mps: tuple[float, float] = (0.0, 0.0)
    gradient_per_s: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    origin_xy: tuple[float, float] = (0.0, 0.0)
    rate_mps2: tuple[float, float] = (0.0, 0.0)
    t_ref_s: float = 0.0

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        out = np.broadcast_to(np.asarray(self.velocity_mps, dtype=float), shape + (2,)).copy()
        g = np.asarray(self.gradient_per_s, dtype=float)
        if np.any(g):
            d = xy - np.asarray(self.origin_xy, dtype=float)
            out += d @ g.T
        a = np.asarray(self.rate_mps2, dtype=float)
        if np.any(a):
            dt = np.asarray(t_s, dtype=float) - float(self.t_ref_s)
            out += dt[..., None] * a
        return out


#: Periods of the main tidal constituents [h] (Doodson; M2 and S2 semidiurnal, K1 and O1
#: diurnal, N2 the larger lunar elliptic). A constituent given by name takes its period here.
TIDAL_PERIODS_H = {
    "M2": 12.4206012,
    "S2": 12.0,
    "N2": 12.65834751,
    "K2": 11.96723606,
    "K1": 23.93447213,
    "O1": 25.81934171,
}


@dataclass(frozen=True)
class TidalConstituent:
    """One harmonic of a rectilinear tidal stream.

    Speed along the stream axis ``A cos(ω t - φ)``, ``ω = 2π / period``; the water flows
    toward ``direction_deg`` (ENU, counter-clockwise from east, like every heading in this
    code; a compass "set" θ_N is ``90 - θ_N``) when the cosine is positive, the opposite way
    (the ebb) when negative. ``t = 0`` is the mission's departure.

    Attributes:
        name: e.g. "M2" (only a label once ``period_s`` is set).
        period_s: period [s] (M2: 44 714.2 s).
        amplitude_mps: A >= 0 [m/s].
        direction_deg: flood direction θ [deg].
        phase_deg: φ [deg]; maximum flood at ``t = φ / ω``.
    """

    name: str
    period_s: float
    amplitude_mps: float
    direction_deg: float = 0.0
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        if not self.period_s > 0:
            raise ValueError(f"tidal constituent {self.name}: period must be > 0 s")
        if not self.amplitude_mps >= 0:
            raise ValueError(
                f"tidal constituent {self.name}: amplitude must be >= 0 m/s; "
                f"got {self.amplitude_mps}"
            )

    @classmethod
    def named(
        cls, name: str, amplitude_mps: float, direction_deg: float = 0.0, phase_deg: float = 0.0
    ) -> TidalConstituent:
        """A constituent of :data:`TIDAL_PERIODS_H` by its name (e.g. "M2")."""
        if name not in TIDAL_PERIODS_H:
            raise ValueError(
                f"unknown tidal constituent {name!r}; known: {', '.join(TIDAL_PERIODS_H)} "
                "(or give period_h)"
            )
        return cls(name, TIDAL_PERIODS_H[name] * 3600.0, amplitude_mps, direction_deg, phase_deg)

    @property
    def omega_rad_s(self) -> float:
        return 2.0 * np.pi / self.period_s


@dataclass(frozen=True)
class ScalarGrid:
    """A dimensionless scale field ``s(x, y)`` on a regular grid, bilinear between nodes.

    Used as the shape of a tidal stream (e.g. slower over shallow water or near the coast).
    ``values`` (ny, nx) on nodes ``x_m`` (nx,), ``y_m`` (ny,); held at the edge outside.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    values: np.ndarray
    _interp: Any = field(init=False, repr=False, compare=False)  # a RegularGridInterpolator

    def __post_init__(self) -> None:
        # scipy.interpolate is imported here, not with the module: the recorder's child
        # process unpickles current fields and would otherwise pay its import (~0.1 s).
        from scipy.interpolate import RegularGridInterpolator

        x = np.asarray(self.x_m, float)
        y = np.asarray(self.y_m, float)
        v = np.asarray(self.values, float).reshape(y.size, x.size)
        object.__setattr__(
            self,
            "_interp",
            RegularGridInterpolator((y, x), v, bounds_error=False, fill_value=None),
        )
        object.__setattr__(self, "_box", (y[0], y[-1], x[0], x[-1]))

    def scale(self, xy: np.ndarray) -> np.ndarray:
        """``s`` at points ``xy`` (..., 2) -> (...)."""
        xy = np.asarray(xy, dtype=float)
        # _box, _axes, _values: set by __post_init__ through object.__setattr__ (frozen), not
        # dataclass fields (so equality and repr stay on the data): mypy cannot see them.
        y0, y1, x0, x1 = self._box  # type: ignore[attr-defined]
        pts = np.stack(
            (np.clip(xy[..., 1], y0, y1).ravel(), np.clip(xy[..., 0], x0, x1).ravel()), -1
        )
        return self._interp(pts).reshape(xy.shape[:-1])


@dataclass(frozen=True)
class TidalCurrent:
    """A tidal stream: a sum of harmonic constituents, uniform or scaled by a shape field.

    ``V(p, t) = s(p) Σ_c A_c cos(ω_c t - φ_c) (cos θ_c, sin θ_c)`` with ``s = 1`` when
    ``shape`` is None. Spatially uniform tides are what a tidal-stream atlas gives for a
    small area; ``shape`` lets the stream weaken toward the coast (continuity: the same
    flux through shallower water is faster, stagnant water at the shore is slower).
    """

    constituents: tuple[TidalConstituent, ...]
    shape: ScalarGrid | None = None

    def amplitude_vector(self, t_s: float | np.ndarray) -> np.ndarray:
        """The unscaled stream ``Σ_c ...`` at time(s) ``t_s`` -> (..., 2) [m/s]."""
        t = np.asarray(t_s, dtype=float)
        out = np.zeros(t.shape + (2,))
        for c in self.constituents:
            th = np.deg2rad(c.direction_deg)
            speed = c.amplitude_mps * np.cos(c.omega_rad_s * t - np.deg2rad(c.phase_deg))
            out[..., 0] += speed * np.cos(th)
            out[..., 1] += speed * np.sin(th)
        return out

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        v = np.broadcast_to(self.amplitude_vector(t_s), shape + (2,))
        if self.shape is None:
            return v.copy()
        return v * self.shape.scale(np.broadcast_to(xy, shape + (2,)))[..., None]


@dataclass(frozen=True)
class MovingVortexField:
    """Superposition of Lamb-Oseen vortices whose parameters evolve in time (Eq. 10-11).

    The evolution is given as samples ``states[k]`` (V, 6) at times ``times_s[k]`` (T,),
    columns as :data:`VORTEX_STATE`. Between samples every column is interpolated linearly
    in time (centres then move at the chord velocity, which is what a CV step with process
    noise produces); before the first and after the last sample the centres drift at their
    own velocity (Eq. 11 without noise) and strength and radius are held.

    With a single sample this is the deterministic CV field ``x0 + v (t - t0)``; that is
    also how a Kalman forecast of the vortices is represented (the mean of a CV prediction
    is exactly linear in time).
    """

    times_s: np.ndarray
    states: np.ndarray
    _times_list: list = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        times = np.atleast_1d(np.asarray(self.times_s, dtype=float))
        states = np.asarray(self.states, dtype=float)
        if states.ndim == 2:
            states = states[None]
        if states.ndim != 3 or states.shape[-1] != 6 or states.shape[0] != times.shape[0]:
            raise ValueError(
                "MovingVortexField needs states of shape (T, V, 6) matching times (T,); got "
                f"states {states.shape} and times {times.shape}"
            )
        if np.any(np.diff(times) <= 0):
            raise ValueError("MovingVortexField times must be strictly increasing")
        if np.any(states[..., 5] <= 0):
            raise ValueError(f"vortex radius delta must be > 0; got {states[..., 5].min()}")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "_times_list", times.tolist())

    @classmethod
    def constant_velocity(cls, states: np.ndarray, t0_s: float = 0.0) -> MovingVortexField:
        """Vortices drifting at constant velocity from ``states`` (V, 6) at ``t0_s``."""
        return cls(np.array([t0_s]), np.asarray(states, dtype=float)[None])

    @property
    def n_vortices(self) -> int:
        return self.states.shape[1]

    def states_at(self, t_s: float | np.ndarray) -> np.ndarray:
        """Vortex states at time(s) ``t_s`` -> (..., V, 6) (``...`` = shape of ``t_s``)."""
        times, states = self.times_s, self.states
        if np.ndim(t_s) == 0 and times.shape[0] > 1:
            # Scalar fast path (the hull asks once per control step): plain float arithmetic.
            tf = float(t_s)
            ks = min(max(bisect.bisect_right(self._times_list, tf) - 1, 0), times.shape[0] - 2)
            lo, hi = self._times_list[ks], self._times_list[ks + 1]
            wf = min(max((tf - lo) / (hi - lo), 0.0), 1.0)
            at = states[ks] * (1.0 - wf) + states[ks + 1] * wf
            extra = tf - min(max(tf, self._times_list[0]), self._times_list[-1])
            if extra:
                at[:, 0] += at[:, 2] * extra
                at[:, 1] += at[:, 3] * extra
            return at
        t = np.asarray(t_s, dtype=float)
        if times.shape[0] == 1:
            base = np.broadcast_to(states[0], t.shape + states[0].shape)
            dt = (t - times[0])[..., None]
        else:
            # Index of the sample interval for each t (clipped to the ends).
            k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.shape[0] - 2)
            t_lo, t_hi = times[k], times[k + 1]
            w = np.clip((t - t_lo) / (t_hi - t_lo), 0.0, 1.0)[..., None, None]
            base = states[k] * (1.0 - w) + states[k + 1] * w
            # CV extrapolation outside the sampled span.
            dt = (t - np.clip(t, times[0], times[-1]))[..., None]
        out = np.array(base, copy=True)
        out[..., 0] += out[..., 2] * dt
        out[..., 1] += out[..., 3] * dt
        return out

    def _vortex_at(self, j: int, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """Centre x, y, strength Γ and radius δ of vortex ``j`` at times ``t`` (any shape).

        Per-column ``np.interp`` (linear between samples, held outside) plus CV drift outside
        the sampled span: the same values as :meth:`states_at`, without building the
        (..., V, 6) array that fancy indexing would (5x faster for 10⁶ times).
        """
        times, st = self.times_s, self.states[:, j, :]
        if times.shape[0] == 1:
            dt = t - times[0]
            s = st[0]
            return s[0] + s[2] * dt, s[1] + s[3] * dt, s[4] + 0.0 * dt, s[5] + 0.0 * dt
        col = [np.interp(t, times, st[:, c]) for c in range(6)]
        extra = t - np.clip(t, times[0], times[-1])
        return col[0] + col[2] * extra, col[1] + col[3] * extra, col[4], col[5]

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        total = np.zeros(np.broadcast_shapes(xy.shape[:-1], np.shape(t_s)) + (2,))
        if np.ndim(t_s) == 0:
            st = self.states_at(t_s)  # (V, 6): one set of parameters for every point
            for j in range(self.n_vortices):
                s = st[j]
                total += lamb_oseen_velocity(xy, s[0:2], s[4], s[5])
            return total
        t = np.asarray(t_s, dtype=float)
        for j in range(self.n_vortices):
            x0, y0, gamma, delta = self._vortex_at(j, t)
            total += lamb_oseen_velocity(xy, np.stack((x0, y0), axis=-1), gamma, delta)
        return total


def _flat_as(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` broadcast to ``shape`` and flattened (no broadcast when it already has it)."""
    a = np.asarray(a)
    return a.ravel() if a.shape == shape else np.broadcast_to(a, shape).ravel()


@dataclass(frozen=True)
class GriddedCurrent:
    """A data-driven current on a regular (t, y, x) grid, interpolated linearly.

    ``u`` and ``v`` have shape (nt, ny, nx) [m/s]; ``x_m`` (nx,), ``y_m`` (ny,) and
    ``t_s`` (nt,) are increasing. A single time slice (nt = 1) is a steady field. Outside
    the grid the nearest edge value is used (the field is held, not extrapolated).

    Evaluation is trilinear: per axis one ``searchsorted`` for the cell and its fraction, then
    the 8 corner values weighted (the same arithmetic as scipy's ``RegularGridInterpolator``
    with ``method="linear"``, about 10x faster here because the cell lookup is done once per
    axis and both components share it).
    """

    TIME_ARRAYS_EXACT: ClassVar[bool] = True  # the compiled loop takes one time per point
    x_m: np.ndarray
    y_m: np.ndarray
    t_s: np.ndarray
    u: np.ndarray
    v: np.ndarray

    def __post_init__(self) -> None:
        x = np.asarray(self.x_m, float)
        y = np.asarray(self.y_m, float)
        t = np.atleast_1d(np.asarray(self.t_s, float))
        u = np.asarray(self.u, float).reshape(t.size, y.size, x.size)
        v = np.asarray(self.v, float).reshape(t.size, y.size, x.size)
        values = np.stack((u, v), axis=-1)
        if t.size == 1:  # steady: duplicate the slice so the interpolator has a t axis
            t = np.array([t[0], t[0] + 1.0])
            values = np.concatenate([values, values], axis=0)
        if x.size < 2 or y.size < 2 or np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
            raise ValueError("GriddedCurrent needs >= 2 strictly increasing nodes in x and y")
        if np.any(np.diff(t) <= 0):
            raise ValueError("GriddedCurrent times must be strictly increasing")
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "y_m", y)
        object.__setattr__(self, "t_s", np.atleast_1d(np.asarray(self.t_s, float)))
        object.__setattr__(self, "_axes", (t, y, x))
        object.__setattr__(self, "_values", np.ascontiguousarray(values))  # (nt, ny, nx, 2)
        # Linear-index offsets (8,) of a cell's corners from its lower corner, corner k =
        # (dt, dy, dx) in binary order.
        ny, nx = y.size, x.size
        offsets = [(dt * ny + dy) * nx + dx for dt in (0, 1) for dy in (0, 1) for dx in (0, 1)]
        object.__setattr__(self, "_corner_offsets", np.array(offsets, dtype=np.int64))

    @staticmethod
    def _cell(axis: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower node index (clipped to the last cell) and fraction in [0, 1] of ``q``."""
        # minimum/maximum rather than np.clip: the same values, a fraction of the overhead on
        # the few points per call of the hull's Taylor expansion (7 points every 0.1 s).
        q = np.minimum(np.maximum(q, axis[0]), axis[-1])
        i = np.minimum(np.maximum(np.searchsorted(axis, q, side="right") - 1, 0), axis.size - 2)
        w = (q - axis[i]) / (axis[i + 1] - axis[i])
        return i, w

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        """Trilinear velocity (..., 2) [m/s] at points xy (..., 2) [m] and times t_s [s]
        (compiled: :mod:`planner.currents.gridded_kernel`, the same bits as
        :meth:`velocity_numpy`)."""
        from planner.currents.gridded_kernel import trilinear_velocity

        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        points = np.ascontiguousarray(
            xy.reshape(-1, 2) if xy.shape[:-1] == shape else np.broadcast_to(xy, shape + (2,))
        ).reshape(-1, 2)
        if np.ndim(t_s) == 0:
            times = np.array([float(t_s)])  # one time for every point
        else:
            times = np.ascontiguousarray(_flat_as(np.asarray(t_s, float), shape))
        out = trilinear_velocity(
            self._axes,  # type: ignore[attr-defined]
            self._values.reshape(-1, 2),  # type: ignore[attr-defined]
            self._corner_offsets,  # type: ignore[attr-defined]
            times,
            points,
        )
        return out.reshape(shape + (2,))

    def velocity_numpy(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        """:meth:`velocity` in whole-array numpy (the reference the compiled loop is held to)."""
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        # (_axes, _values, _corner_offsets: set in __post_init__, see ScalarGrid.scale)
        t_ax, y_ax, x_ax = self._axes  # type: ignore[attr-defined]
        vals = self._values  # type: ignore[attr-defined]
        it, wt = self._cell(t_ax, _flat_as(np.asarray(t_s, float), shape))
        iy, wy = self._cell(y_ax, _flat_as(xy[..., 1], shape))
        ix, wx = self._cell(x_ax, _flat_as(xy[..., 0], shape))
        ny, nx = vals.shape[1], vals.shape[2]
        base = (it * ny + iy) * nx + ix  # linear index of the lower corner
        # The 8 corners in one gather (n, 8, 2), corner k = (dt, dy, dx) in binary order.
        offsets = self._corner_offsets  # type: ignore[attr-defined]
        corners = vals.reshape(-1, 2)[base[:, None] + offsets]
        out = np.zeros((it.size, 2))
        k = 0
        for ft in (1.0 - wt, wt):
            for fy in (1.0 - wy, wy):
                fty = ft * fy
                for fx in (1.0 - wx, wx):
                    out += (fty * fx)[:, None] * corners[:, k]
                    k += 1
        return out.reshape(shape + (2,))

    @classmethod
    def sample(
        cls, source: CurrentField, x_m: np.ndarray, y_m: np.ndarray, t_s: np.ndarray
    ) -> GriddedCurrent:
        """Tabulate another field on a grid (e.g. to cache an expensive model)."""
        t_s = np.atleast_1d(np.asarray(t_s, float))
        gx, gy = np.meshgrid(x_m, y_m)
        pts = np.stack((gx, gy), axis=-1)
        vel = np.stack([source.velocity(pts, t) for t in t_s])  # (nt, ny, nx, 2)
        return cls(np.asarray(x_m), np.asarray(y_m), t_s, vel[..., 0], vel[..., 1])


def max_speed_on_grid(
    current: CurrentField,
    lower_xy: tuple[float, float],
    upper_xy: tuple[float, float],
    t_s: float = 0.0,
    n: int = 101,
) -> float:
    """Largest current speed [m/s] over an n × n grid of the rectangle at time ``t_s``."""
    gx, gy = np.meshgrid(
        np.linspace(lower_xy[0], upper_xy[0], n), np.linspace(lower_xy[1], upper_xy[1], n)
    )
    v = current.velocity(np.stack((gx, gy), axis=-1), t_s)
    return float(np.sqrt((v * v).sum(-1)).max())
