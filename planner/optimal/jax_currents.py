"""The current fields of :mod:`planner.currents.fields` written in JAX, for the level-set solver.

:class:`~planner.currents.fields.CurrentField` is numpy, while the level-set solver
(:mod:`planner.optimal.level_set`) integrates in JAX and needs the current as a traceable function
``(state (2,), t) -> (2,)``. :func:`jnp_current` rebuilds each field from its parameters:
zero, uniform, sums, the moving Lamb-Oseen vortices (jnp twins of
:func:`planner.currents.fields.lamb_oseen_velocity` and
:meth:`~planner.currents.fields.MovingVortexField.states_at`) and gridded data; any other field is
tabulated on the solver's grid.

JAX is optional (the ``oracle`` extra) and is never imported here: the caller passes its
``jax.numpy`` module in as ``jnp``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from planner.currents.fields import (
    CurrentField,
    GriddedCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
)

__all__ = ["jnp_current"]


def _jnp_lamb_oseen_sum(jnp: Any, state: Any, st: Any) -> Any:
    """Sum of Lamb-Oseen vortices (Eq. 10) at one point; ``st`` (V, 6) vortex states.

    The jnp twin of :func:`planner.currents.fields.lamb_oseen_velocity` (same regularisation at
    the centre, via ``-expm1(-s)/s`` and its Taylor series for small s = r²/δ²).
    """
    dx = state[0] - st[:, 0]
    dy = state[1] - st[:, 1]
    delta2 = st[:, 5] * st[:, 5]
    s = (dx * dx + dy * dy) / delta2
    # float32 in JAX: switch to the series 1 - s/2 + s²/6 well before expm1 loses digits.
    small = s < 1e-4
    s_safe = jnp.where(small, 1.0, s)
    ratio = jnp.where(small, 1.0 - 0.5 * s + s * s / 6.0, -jnp.expm1(-s_safe) / s_safe)
    k = st[:, 4] / (2.0 * jnp.pi) * ratio / delta2
    return jnp.stack((jnp.sum(-k * dy), jnp.sum(k * dx)))


def _jnp_vortex_states(jnp: Any, times: Any, states: Any, t: Any) -> Any:
    """jnp twin of :meth:`MovingVortexField.states_at` for a scalar time -> (V, 6)."""
    if times.shape[0] == 1:
        base = states[0]
        dt = t - times[0]
    else:
        k = jnp.clip(jnp.searchsorted(times, t, side="right") - 1, 0, times.shape[0] - 2)
        t_lo, t_hi = times[k], times[k + 1]
        w = jnp.clip((t - t_lo) / (t_hi - t_lo), 0.0, 1.0)
        base = states[k] * (1.0 - w) + states[k + 1] * w
        dt = t - jnp.clip(t, times[0], times[-1])
    return base.at[:, 0].add(base[:, 2] * dt).at[:, 1].add(base[:, 3] * dt)


def _jnp_trilinear(jnp: Any, t_ax: Any, y_ax: Any, x_ax: Any, table: Any, state: Any, t: Any):
    """Linear interpolation of ``table`` (nt, ny, nx, 2) at (t, y, x), held at the edges."""

    def locate(ax: Any, q: Any) -> tuple[Any, Any]:
        if ax.shape[0] == 1:
            return jnp.array(0), jnp.array(0.0)
        q = jnp.clip(q, ax[0], ax[-1])
        i = jnp.clip(jnp.searchsorted(ax, q, side="right") - 1, 0, ax.shape[0] - 2)
        return i, (q - ax[i]) / (ax[i + 1] - ax[i])

    it, wt = locate(t_ax, t)
    iy, wy = locate(y_ax, state[1])
    ix, wx = locate(x_ax, state[0])
    nt, ny, nx = table.shape[:3]
    out = 0.0
    for dt_, ft in ((0, 1 - wt), (1, wt)):
        for dy_, fy in ((0, 1 - wy), (1, wy)):
            for dx_, fx in ((0, 1 - wx), (1, wx)):
                v = table[
                    jnp.minimum(it + dt_, nt - 1),
                    jnp.minimum(iy + dy_, ny - 1),
                    jnp.minimum(ix + dx_, nx - 1),
                ]
                out = out + ft * fy * fx * v
    return out


def jnp_current(
    jnp: Any, current: CurrentField, x_m: np.ndarray, y_m: np.ndarray, times: np.ndarray
) -> Callable[[Any, Any], Any]:
    """A JAX function ``(state (2,), t) -> (2,)`` equal to ``current.velocity``.

    ``CurrentField`` is numpy, so the fields of :mod:`planner.currents.fields` are re-expressed in
    jnp from their parameters: zero, uniform, sums, the moving Lamb-Oseen vortices (from
    their state samples, as :meth:`MovingVortexField.states_at`) and gridded data. Any other
    field is tabulated on the solver grid at the output times and interpolated linearly in
    space and time (exact at the nodes).
    """
    if isinstance(current, ZeroCurrent):
        return lambda state, t: jnp.zeros(2, dtype=state.dtype)
    if isinstance(current, UniformCurrent):
        c = jnp.asarray(current.velocity_mps, dtype=jnp.float32)
        return lambda state, t: c
    if isinstance(current, SumCurrent):
        parts = [jnp_current(jnp, f, x_m, y_m, times) for f in current.fields]
        if not parts:
            return lambda state, t: jnp.zeros(2, dtype=state.dtype)

        def summed(state: Any, t: Any) -> Any:
            out = parts[0](state, t)
            for p in parts[1:]:
                out = out + p(state, t)
            return out

        return summed
    if isinstance(current, MovingVortexField):
        vt = jnp.asarray(current.times_s, dtype=jnp.float32)
        vs = jnp.asarray(current.states, dtype=jnp.float32)
        if vs.shape[1] == 0:
            return lambda state, t: jnp.zeros(2, dtype=state.dtype)
        return lambda state, t: _jnp_lamb_oseen_sum(jnp, state, _jnp_vortex_states(jnp, vt, vs, t))
    if isinstance(current, GriddedCurrent):
        gx = np.asarray(current.x_m, float)
        gy = np.asarray(current.y_m, float)
        gt = np.atleast_1d(np.asarray(current.t_s, float))
        u = np.asarray(current.u, float).reshape(gt.size, gy.size, gx.size)
        v = np.asarray(current.v, float).reshape(gt.size, gy.size, gx.size)
        table = jnp.asarray(np.stack((u, v), -1), dtype=jnp.float32)
        axes = [jnp.asarray(a, dtype=jnp.float32) for a in (gt, gy, gx)]
        return lambda state, t: _jnp_trilinear(jnp, axes[0], axes[1], axes[2], table, state, t)
    # Generic field: tabulate on the solver's own nodes.
    gx_, gy_ = np.meshgrid(x_m, y_m)
    pts = np.stack((gx_, gy_), -1)
    vel = np.stack([current.velocity(pts, float(t)) for t in times])  # (nt, ny, nx, 2)
    table = jnp.asarray(vel, dtype=jnp.float32)
    axes = [jnp.asarray(a, dtype=jnp.float32) for a in (times, y_m, x_m)]
    return lambda state, t: _jnp_trilinear(jnp, axes[0], axes[1], axes[2], table, state, t)
