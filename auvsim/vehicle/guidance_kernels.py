"""Compiled (numba) path-following law: the arithmetic of
:class:`auvsim.vehicle.guidance.PathFollower`.

One control period of the guidance, heading autopilot and speed loop documented in
:mod:`auvsim.vehicle.guidance`, on plain float arrays so that the hull's control loop can call it
from compiled code (``auvsim.vehicle.hydro_kernels.guide_and_predict``) without a Python round
trip. It was a Python method costing about 7 µs a control step, a quarter of the whole
loop (``benchmarks/bench_vehicle.py``, key ``profile_us_per_control_step``); the
:class:`~auvsim.vehicle.guidance.PathFollower` object keeps its attributes as views of the state
vector below, so there is one implementation, called from Python or from a kernel.

State vector ``g`` (``N_STATE``,), written in place: ``G_SEG`` index of the path segment
of the projection (a float holding an integer), ``G_YE`` cross-track error y_e [m],
``G_PROGRESS`` arc length of the projection [m], ``G_ANGLE`` path angle π_p [rad],
``G_DONE`` 1.0 once the end is reached, ``G_HEADING_REF`` ψ_ref [rad] (NaN until the first
update), ``G_RATE_REF`` ṙ of ψ_ref [rad/s], ``G_Y_INT`` ILOS integral [m], ``G_BETA_HAT``
ALOS estimate [rad], ``G_CRAB`` filtered crab angle [rad], ``G_R_INT`` yaw-rate integral
[rad], ``G_RATE_CMD`` yaw-rate command [rad/s], ``G_U_INT`` speed integral [m].

Settings vector ``st`` (``N_SETTINGS``,), from :meth:`GuidanceSettings.kernel_vector`.

Path table (n, ``N_TABLE``), from :func:`path_table`: per point k the point (``T_X``,
``T_Y``), the segment to the next point (``T_DX``, ``T_DY``), its length ``T_LEN`` and angle
``T_ANGLE``, and the arc length ``T_S`` at the point (the last row: no segment, the total
length). One array instead of five: every array argument of a compiled call costs its
dispatch about 60 ns, and the hull loop makes the call every control period.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "N_SETTINGS",
    "N_STATE",
    "follow_path",
    "nearest_on_segments",
    "new_state",
    "project_on_path",
]

# -- state slots
G_SEG = 0
G_YE = 1
G_PROGRESS = 2
G_ANGLE = 3
G_DONE = 4
G_HEADING_REF = 5
G_RATE_REF = 6
G_Y_INT = 7
G_BETA_HAT = 8
G_CRAB = 9
G_R_INT = 10
G_RATE_CMD = 11
G_U_INT = 12
N_STATE = 13

# -- settings slots
S_LAW = 0  # index into auvsim.vehicle.guidance.GUIDANCE_LAWS: 0 los, 1 ilos, 2 alos, 3 clos
S_LOOKAHEAD = 1  # Δ [m]
S_WINDOW = 2  # projection window ahead of the last segment, 3 Δ + 5 [m]
S_KAPPA = 3
S_GAMMA = 4
S_CRAB_TAU = 5  # [s]
S_CRAB_MIN_SPEED = 6  # [m/s]
S_HEADING_GAIN = 7  # [1/s]
S_RATE_MAX = 8  # U / R_min [rad/s]
S_YAW_ACCEL_MAX = 9  # [rad/s²]
S_NOMOTO_K = 10  # [1/s]
S_RATE_KP = 11
S_RATE_KI = 12
S_RUDDER_MAX = 13  # [rad]
S_RPM_PER_MPS = 14
S_SPEED = 15  # U_d [m/s]
S_SPEED_KP = 16
S_SPEED_KI = 17
S_RPM_MAX = 18
S_END_TOLERANCE = 19  # [m]
N_SETTINGS = 20

LAW_LOS, LAW_ILOS, LAW_ALOS, LAW_CLOS = 0, 1, 2, 3

# -- path table columns
T_X, T_Y, T_DX, T_DY, T_LEN, T_ANGLE, T_S = 0, 1, 2, 3, 4, 5, 6
N_TABLE = 7


def path_table(path_xy: np.ndarray) -> np.ndarray:
    """The path table (module docstring) of a polyline (n, 2) [m] with distinct points."""
    path = np.asarray(path_xy, dtype=float)
    seg = np.diff(path, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    table = np.zeros((path.shape[0], N_TABLE))
    table[:, T_X : T_Y + 1] = path
    table[:-1, T_DX : T_DY + 1] = seg
    table[:-1, T_LEN] = length
    table[:-1, T_ANGLE] = np.arctan2(seg[:, 1], seg[:, 0])
    table[-1, T_ANGLE] = table[-2, T_ANGLE]
    table[1:, T_S] = np.cumsum(length)
    return table


def new_state(path_angle: float) -> np.ndarray:
    """A fresh follower state: first segment, no heading reference yet, integrators zero."""
    g = np.zeros(N_STATE)
    g[G_ANGLE] = path_angle
    g[G_HEADING_REF] = math.nan
    return g


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True)
def nearest_on_segments(table, lo, hi, x, y):
    """Nearest point of (x, y) on the path's segments lo..hi-1 -> (index, t in [0, 1], y_e [m]).

    Of (near-)equal distances the latest segment wins: past a corner the end of one segment
    and the start of the next are equally near, and only the next one steers.
    y_e = -(x - x_k) sin π_p + (y - y_k) cos π_p (positive left of the path).
    """
    best = 1e300
    bi = lo
    bt = 0.0
    bye = 0.0
    for i in range(lo, hi):
        px = x - table[i, T_X]
        py = y - table[i, T_Y]
        dx = table[i, T_DX]
        dy = table[i, T_DY]
        ln = table[i, T_LEN]
        t = _clip((px * dx + py * dy) / (ln * ln), 0.0, 1.0)
        ex = px - t * dx
        ey = py - t * dy
        d2 = ex * ex + ey * ey
        if d2 <= best + 1e-9:
            if d2 < best:
                best = d2
            bi = i
            bt = t
            bye = (-px * dy + py * dx) / ln
    return bi, bt, bye


@njit(cache=True)
def project_on_path(g, st, table, x, y):
    """Project (x, y) onto the path in a window ahead of the last segment -> ``g`` updated.

    The window keeps progress monotone and stops a lawnmower's neighbouring lane from
    capturing the projection: from the segment before the last one to the first point
    ``S_WINDOW`` of arc length ahead. Writes ``G_SEG``, ``G_ANGLE``, ``G_YE``,
    ``G_PROGRESS`` and ``G_DONE`` (within ``S_END_TOLERANCE`` of the end).
    """
    i_now = int(g[G_SEG])
    n_seg = table.shape[0] - 1
    # First index with T_S >= the window's end (np.searchsorted, side "left"), by
    # bisection: the numpy call costs numba a second of typing on the first run.
    s_end = table[i_now, T_S] + st[S_WINDOW]
    lo_b, hi = 0, table.shape[0]
    while lo_b < hi:
        mid = (lo_b + hi) // 2
        if table[mid, T_S] < s_end:
            lo_b = mid + 1
        else:
            hi = mid
    lo = i_now - 1 if i_now > 0 else 0
    hi = hi if hi > i_now + 2 else i_now + 2
    hi = hi if hi < n_seg else n_seg
    bi, bt, bye = nearest_on_segments(table, lo, hi, x, y)
    g[G_SEG] = bi
    g[G_ANGLE] = table[bi, T_ANGLE]
    g[G_YE] = bye
    g[G_PROGRESS] = table[bi, T_S] + bt * table[bi, T_LEN]
    if g[G_PROGRESS] >= table[n_seg, T_S] - st[S_END_TOLERANCE]:
        g[G_DONE] = 1.0


@njit(cache=True)
def follow_path(g, st, table, x, y, psi, r, u_r, vg_x, vg_y, dt, cmd):
    """One control period -> ``cmd`` = (rudder [rad], propeller [rpm]); updates ``g``.

    Args: position x, y [m]; heading psi [rad]; yaw rate r [rad/s]; water-relative surge
    u_r [m/s]; velocity over ground vg_x, vg_y [m/s]; period dt [s]; ``table`` the path
    table. The laws and loops are those of the :mod:`auvsim.vehicle.guidance` docstring.
    """
    project_on_path(g, st, table, x, y)
    ye = g[G_YE]
    delta_l = st[S_LOOKAHEAD]
    pi_p = g[G_ANGLE]
    law = int(st[S_LAW])
    if law == LAW_LOS:
        psi_d = pi_p - math.atan(ye / delta_l)
    elif law == LAW_ILOS:
        e = ye + st[S_KAPPA] * g[G_Y_INT]
        psi_d = pi_p - math.atan(e / delta_l)
        g[G_Y_INT] += dt * delta_l * ye / (delta_l * delta_l + e * e)
    elif law == LAW_ALOS:
        psi_d = pi_p - g[G_BETA_HAT] - math.atan(ye / delta_l)
        g[G_BETA_HAT] += dt * st[S_GAMMA] * delta_l * ye / math.hypot(delta_l, ye)
    else:  # course LOS with the measured crab angle
        if math.hypot(vg_x, vg_y) > st[S_CRAB_MIN_SPEED]:
            crab = _wrap(math.atan2(vg_y, vg_x) - psi)
            g[G_CRAB] += (1.0 - math.exp(-dt / st[S_CRAB_TAU])) * _wrap(crab - g[G_CRAB])
        psi_d = pi_p - math.atan(ye / delta_l) - g[G_CRAB]

    # Rate-limited heading reference (the R_min cap).
    if math.isnan(g[G_HEADING_REF]):
        g[G_HEADING_REF] = psi
    r_max = st[S_RATE_MAX]
    step = _clip(_wrap(psi_d - g[G_HEADING_REF]), -r_max * dt, r_max * dt)
    g[G_HEADING_REF] += step
    g[G_RATE_REF] = step / dt

    # Heading autopilot, a cascade: the heading loop asks for a yaw rate clipped to the cap
    # (so corrections never command a turn tighter than R_min either), then a PI yaw-rate
    # loop with a Nomoto feedforward turns it into rudder.
    e_psi = _wrap(psi - g[G_HEADING_REF])
    r_cmd = _clip(g[G_RATE_REF] - st[S_HEADING_GAIN] * e_psi, -r_max, r_max)
    # Slew-limit the rate command: the hull's first response to rudder is a fast yaw
    # before the sway drift builds up, so a rate step overshoots the cap.
    a = st[S_YAW_ACCEL_MAX] * dt
    r_cmd = _clip(r_cmd, g[G_RATE_CMD] - a, g[G_RATE_CMD] + a)
    g[G_RATE_CMD] = r_cmd
    e_r = r_cmd - r
    rud = r_cmd / st[S_NOMOTO_K] + st[S_RATE_KP] * e_r + st[S_RATE_KI] * g[G_R_INT]
    rud_max = st[S_RUDDER_MAX]
    if abs(rud) < rud_max:  # conditional integration = anti-windup
        g[G_R_INT] += e_r * dt
    cmd[0] = _clip(rud, -rud_max, rud_max)

    # Speed loop on the water-relative surge speed.
    e_u = st[S_SPEED] - u_r
    rpm = st[S_RPM_PER_MPS] * st[S_SPEED] + st[S_SPEED_KP] * e_u + st[S_SPEED_KI] * g[G_U_INT]
    rpm_max = st[S_RPM_MAX]
    if abs(rpm) < rpm_max:
        g[G_U_INT] += e_u * dt
    cmd[1] = _clip(rpm, -rpm_max, rpm_max)
