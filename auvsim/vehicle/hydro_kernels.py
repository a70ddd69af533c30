"""Compiled (numba) kernels for the hull's hydrodynamics and the current at the hull.

These are the hot inner routines of :mod:`auvsim.vehicle.simulator`: plain scalar arithmetic on the
planar state, written once, compiled with ``numba.njit(cache=True)``. Everything here is
pure (outputs go to caller-provided arrays); the physics is documented in
:mod:`auvsim.vehicle.simulator` and ``models/th_b050r/README.md``.

The hull loop makes two compiled calls per control period around ``mj_step(m, d, nsub)``:
:func:`guide_and_predict` (the path follower's commands, :func:`predict_interval` and the
held effort) and :func:`finish_interval` (the current at the hull, the sanity bounds, the
trajectory row). Fusing them cut the loop from 2900x to about 4700x real time
(``benchmarks/bench_vehicle.py``): each Python-level call of a kernel costs a dispatch of
0.2-1.5 µs, as much as the arithmetic it runs.

Current representation (``kind``):

* ``CURRENT_UNIFORM`` (0): ``uniform`` (2,) everywhere, steady.
* ``CURRENT_VORTEX`` (1): ``uniform`` plus a sum of Lamb-Oseen vortices (Eq. 10) whose
  states (V, 6) = (x, y, vx, vy, Γ, δ) are given at every physics-step time of the control
  interval, ``nodes`` (K + 1, V, 6) (from ``MovingVortexField.states_at``); between two
  nodes the states are linear in time, which is exact for the field's piecewise-linear
  (constant-velocity) evolution. Velocity, its spatial gradient and its local time
  derivative are analytic.
* ``CURRENT_TAYLOR`` (2): any other field, as a first-order Taylor expansion about a point
  and time, ``taylor`` = (Vx, Vy, ∂Vx/∂x, ∂Vx/∂y, ∂Vy/∂x, ∂Vy/∂y, ∂Vx/∂t, ∂Vy/∂t, x0, y0, t0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvsim.vehicle.guidance_kernels import G_PROGRESS, G_YE, follow_path, project_on_path

__all__ = [
    "CURRENT_TAYLOR",
    "CURRENT_UNIFORM",
    "CURRENT_VORTEX",
    "N_AUX",
    "N_KERNEL_PARAMS",
    "current_at",
    "finish_interval",
    "guide_and_predict",
    "hull_acceleration",
    "predict_interval",
    "project_on_path",
    "sampled_nodes",
    "step_force",
]

CURRENT_UNIFORM = 0
CURRENT_VORTEX = 1
CURRENT_TAYLOR = 2

# Indices into the kernel parameter vector (built by HullParams.kernel_vector()).
P_RHO = 0
P_M11 = 1
P_M22 = 2
P_M33 = 3
P_XUU = 4  # ½ ρ π b² Cd   [kg/m]
P_D11 = 5  # M11 / T_surge  [kg/s]
P_D22 = 6  # M22 / T_sway   [kg/s]
P_D33 = 7  # M33 / T_yaw    [kg m²/s]
P_FADE = 8  # linear surge/sway damping fades as exp(-FADE U_r)  [s/m]
P_CF = 9  # ½ ρ D Cd_2D (cross-flow drag per metre of hull per (m/s)²)  [kg/m²]
P_L = 10
P_NSTRIP = 11
P_RUD = 12  # ½ ρ A_r CL_δ  [kg/m]
P_XR = 13  # rudder x [m]
P_DPROP = 14
P_TDED = 15
P_WAKE = 16
P_KT0 = 17
P_KQ0 = 18
P_KTMAX = 19
P_KQMAX = 20
P_JMAX = 21
P_MUNK = 22  # 1 to keep the Munk moment (m22 - m11) u_r v_r, 0 to drop it (Fossen's REMUS)
P_TAU_RUD = 23
P_TAU_RPM = 24
N_KERNEL_PARAMS = 25

# aux output slots
A_CX = 0  # current at the hull, world x [m/s]
A_CY = 1  # current at the hull, world y [m/s]
A_ENERGY = 2  # accumulated shaft energy [J] (incremented)
A_UR = 3  # water-relative surge [m/s]
A_VR = 4  # water-relative sway [m/s]
A_POWER = 5  # shaft power at the last evaluation [W]
N_AUX = 6

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _vortex_sum(x, y, st, rate, uniform, out):
    """Sum of Lamb-Oseen vortices at (x, y): velocity, gradient and ∂/∂t into ``out`` (8,).

    ``st`` (V, 6) states, ``rate`` (V, 6) their time derivatives. For one vortex
    v = k(q) (-dy, dx) with q = dx² + dy², k = Γ f(q) / 2π, f = (1 - e^{-q/δ²}) / q; the
    local time derivative is -(ċ·∇)v + (∂v/∂Γ) Γ̇ + (∂v/∂δ) δ̇ with ∂f/∂δ = -2 e^{-q/δ²}/δ³.
    """
    vx = uniform[0]
    vy = uniform[1]
    gxx = 0.0
    gxy = 0.0
    gyx = 0.0
    gyy = 0.0
    tx = 0.0
    ty = 0.0
    for j in range(st.shape[0]):
        dx = x - st[j, 0]
        dy = y - st[j, 1]
        gam = st[j, 4]
        de = st[j, 5]
        d2 = de * de
        q = dx * dx + dy * dy
        s = q / d2
        e = math.exp(-s)
        if s < 1e-6:
            # Series about the centre: f = (1 - s/2 + s²/6)/δ², f' = (-1/2 + s/3)/δ⁴.
            f = (1.0 - 0.5 * s + s * s / 6.0) / d2
            fp = (-0.5 + s / 3.0) / (d2 * d2)
        else:
            om = -math.expm1(-s)
            f = om / q
            fp = (s * e - om) / (q * q)
        k = gam * f / _TWO_PI
        kp = gam * fp / _TWO_PI
        ux = -k * dy
        uy = k * dx
        a_xx = -2.0 * kp * dx * dy
        a_xy = -k - 2.0 * kp * dy * dy
        a_yx = k + 2.0 * kp * dx * dx
        a_yy = 2.0 * kp * dx * dy
        vx += ux
        vy += uy
        gxx += a_xx
        gxy += a_xy
        gyx += a_yx
        gyy += a_yy
        cx = rate[j, 0]
        cy = rate[j, 1]
        # strength and core-radius rates act through k
        dk = (rate[j, 4] * f + gam * (-2.0 * e / (d2 * de)) * rate[j, 5]) / _TWO_PI
        tx += -(a_xx * cx + a_xy * cy) - dk * dy
        ty += -(a_yx * cx + a_yy * cy) + dk * dx
    out[0] = vx
    out[1] = vy
    out[2] = gxx
    out[3] = gxy
    out[4] = gyx
    out[5] = gyy
    out[6] = tx
    out[7] = ty


@njit(cache=True)
def current_at(x, y, k, frac, dt, kind, nodes, uniform, taylor, out):
    """Current at (x, y) at the time ``t_k + frac dt`` of physics step ``k`` -> ``out`` (8,).

    ``out`` = (Vx, Vy, ∂Vx/∂x, ∂Vx/∂y, ∂Vy/∂x, ∂Vy/∂y, ∂Vx/∂t, ∂Vy/∂t) in SI units.
    """
    if kind == CURRENT_UNIFORM:
        out[0] = uniform[0]
        out[1] = uniform[1]
        for i in range(2, 8):
            out[i] = 0.0
    elif kind == CURRENT_VORTEX:
        nv = nodes.shape[1]
        st = np.empty((nv, 6))
        rate = np.empty((nv, 6))
        a = nodes[k]
        b = nodes[k + 1]
        for j in range(nv):
            for c in range(6):
                rate[j, c] = (b[j, c] - a[j, c]) / dt
                st[j, c] = a[j, c] + frac * (b[j, c] - a[j, c])
        _vortex_sum(x, y, st, rate, uniform, out)
    else:
        ddx = x - taylor[8]
        ddy = y - taylor[9]
        tau = k * dt + frac * dt
        out[0] = taylor[0] + taylor[2] * ddx + taylor[3] * ddy + taylor[6] * tau
        out[1] = taylor[1] + taylor[4] * ddx + taylor[5] * ddy + taylor[7] * tau
        for i in range(2, 8):
            out[i] = taylor[i]


@njit(cache=True)
def hull_acceleration(x, y, psi, xd, yd, r, delta, rpm, cur, p, acc, aux):
    """World-frame joint accelerations (ẍ, ÿ, ψ̈) of the 3-DOF hull -> ``acc`` (3,).

    Fossen's relative-velocity form M ν̇_r + C(ν_r) ν_r + D(ν_r) ν_r = τ with
    ν_r = ν - ν_c, ν̇ = ν̇_c + M⁻¹(τ - C ν_r - D ν_r) and ν̇_c the body-frame fluid
    acceleration (material derivative ∂V/∂t + (V·∇)V rotated into the body, plus the
    rotating-frame term (r v_c, -r u_c)). ``cur`` is the output of :func:`current_at`.
    Also writes the current, ν_r and the shaft power into ``aux``.
    """
    c = math.cos(psi)
    s = math.sin(psi)
    u = c * xd + s * yd
    v = -s * xd + c * yd
    vcx = cur[0]
    vcy = cur[1]
    afx = cur[6] + cur[2] * vcx + cur[3] * vcy
    afy = cur[7] + cur[4] * vcx + cur[5] * vcy
    uc = c * vcx + s * vcy
    vc = -s * vcx + c * vcy
    ur = u - uc
    vr = v - vc
    ucd = c * afx + s * afy + r * vc
    vcd = -s * afx + c * afy - r * uc
    ur2 = ur * ur + vr * vr
    urel = math.sqrt(ur2)
    fade = math.exp(-p[P_FADE] * urel)

    X = -p[P_XUU] * ur * abs(ur) - p[P_D11] * fade * ur
    Y = -p[P_D22] * fade * vr
    N = -p[P_D33] * r
    # Cross-flow drag by strip theory: midpoints of n equal strips over the hull length.
    L = p[P_L]
    ns = int(p[P_NSTRIP])
    dxs = L / ns
    yc = 0.0
    nc = 0.0
    for i in range(ns):
        xi = -0.5 * L + (i + 0.5) * dxs
        w = vr + xi * r
        qd = w * abs(w)
        yc -= qd
        nc -= xi * qd
    Y += p[P_CF] * yc * dxs
    N += p[P_CF] * nc * dxs
    # Rudder: lift -½ρU²A CLδ δ at x_r (positive δ turns the hull counter-clockwise),
    # induced drag ½ρU²A CLδ δ².
    qr = p[P_RUD] * ur2
    y_r = -qr * delta
    X += -qr * delta * delta
    Y += y_r
    N += p[P_XR] * y_r
    # Propeller (Wageningen B fit, linear in the advance ratio), advance speed from the
    # water-relative surge.
    n = rpm / 60.0
    dp = p[P_DPROP]
    va = (1.0 - p[P_WAKE]) * ur
    d4 = p[P_RHO] * dp * dp * dp * dp
    if n > 0.0:
        thrust = d4 * (p[P_KT0] * n * n + (p[P_KTMAX] - p[P_KT0]) / p[P_JMAX] * (va / dp) * n)
        torque = d4 * dp * (p[P_KQ0] * n * n + (p[P_KQMAX] - p[P_KQ0]) / p[P_JMAX] * (va / dp) * n)
    else:
        thrust = d4 * p[P_KT0] * abs(n) * n
        torque = d4 * dp * p[P_KQ0] * abs(n) * n
    X += (1.0 - p[P_TDED]) * thrust
    m11 = p[P_M11]
    m22 = p[P_M22]
    N -= p[P_MUNK] * (m22 - m11) * ur * vr

    ud = ucd + (X + m22 * vr * r) / m11
    vd = vcd + (Y - m11 * ur * r) / m22
    rd = N / p[P_M33]
    acc[0] = c * (ud - r * v) - s * (vd + r * u)
    acc[1] = s * (ud - r * v) + c * (vd + r * u)
    acc[2] = rd
    power = _TWO_PI * n * torque
    aux[A_CX] = vcx
    aux[A_CY] = vcy
    aux[A_UR] = ur
    aux[A_VR] = vr
    aux[A_POWER] = power if power > 0.0 else 0.0


@njit(cache=True)
def step_force(qpos, qvel, act, k, dt, kind, nodes, uniform, taylor, p, mdiag, qfrc, aux):
    """Compensated effort for one physics step: ``qfrc = M_mj q̈_fossen`` (qfrc_bias is 0).

    Also adds the step's shaft energy P dt to ``aux[A_ENERGY]``.
    """
    cur = np.empty(8)
    acc = np.empty(3)
    current_at(qpos[0], qpos[1], k, 0.0, dt, kind, nodes, uniform, taylor, cur)
    hull_acceleration(
        qpos[0], qpos[1], qpos[2], qvel[0], qvel[1], qvel[2], act[0], act[1], cur, p, acc, aux
    )
    for i in range(3):
        qfrc[i] = mdiag[i] * acc[i]
    aux[A_ENERGY] += aux[A_POWER] * dt


@njit(cache=True)
def predict_interval(
    qpos, qvel, act, ctrl, nsub, dt, kind, nodes, uniform, taylor, p, hold, acc_mean, aux
):
    """Integrate ``nsub`` physics steps the way MuJoCo does and return the held acceleration.

    Replicates MuJoCo's semi-implicit Euler (v += dt a; q += dt v) and the actuators'
    ``filterexact`` lag (act += (ctrl - act)(1 - e^{-dt/τ})) with the per-step forces of
    :func:`hull_acceleration`. ``hold`` = 0: ``acc_mean`` is the interval mean of the per-step
    accelerations (so MuJoCo, applying it for ``nsub`` steps, ends the interval with the same
    velocity as per-step forces would give); ``hold`` = 1: the acceleration at the start of
    the interval (zero-order hold, for error measurements). Adds the energy to ``aux``.
    """
    x = qpos[0]
    y = qpos[1]
    psi = qpos[2]
    xd = qvel[0]
    yd = qvel[1]
    r = qvel[2]
    dl = act[0]
    rp = act[1]
    a_rud = 1.0 - math.exp(-dt / p[P_TAU_RUD])
    a_rpm = 1.0 - math.exp(-dt / p[P_TAU_RPM])
    cur = np.empty(8)
    acc = np.empty(3)
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for k in range(nsub):
        current_at(x, y, k, 0.0, dt, kind, nodes, uniform, taylor, cur)
        hull_acceleration(x, y, psi, xd, yd, r, dl, rp, cur, p, acc, aux)
        aux[A_ENERGY] += aux[A_POWER] * dt
        if k == 0:
            f0 = acc[0]
            f1 = acc[1]
            f2 = acc[2]
        s0 += acc[0]
        s1 += acc[1]
        s2 += acc[2]
        xd += dt * acc[0]
        yd += dt * acc[1]
        r += dt * acc[2]
        x += dt * xd
        y += dt * yd
        psi += dt * r
        dl += (ctrl[0] - dl) * a_rud
        rp += (ctrl[1] - rp) * a_rpm
    if hold == 1:
        acc_mean[0] = f0
        acc_mean[1] = f1
        acc_mean[2] = f2
    else:
        acc_mean[0] = s0 / nsub
        acc_mean[1] = s1 / nsub
        acc_mean[2] = s2 / nsub


@njit(cache=True)
def cv_nodes(states0, t_rel, offsets, out):
    """Constant-velocity vortex states at times t0 + t_rel + offsets -> ``out`` (K+1, V, 6).

    Exact for a single-sample MovingVortexField (Eq. 11: centres x0 + v t, Γ, δ held).
    """
    for k in range(offsets.shape[0]):
        tau = t_rel + offsets[k]
        for j in range(states0.shape[0]):
            for c in range(6):
                out[k, j, c] = states0[j, c]
            out[k, j, 0] += states0[j, 2] * tau
            out[k, j, 1] += states0[j, 3] * tau


@njit(cache=True)
def sampled_nodes(times, states, t0, offsets, out):
    """Vortex states of a sampled MovingVortexField at times t0 + offsets -> ``out`` (K+1, V, 6).

    The same arithmetic as ``MovingVortexField.states_at`` for an array of times (so the
    result is identical to the last bit): linear interpolation between the samples
    ``states`` (T, V, 6) at ``times`` (T,), clamped to the sampled span, then constant-velocity
    drift of the centres for the time outside it (Eq. 11). The hull asks for K + 1 = 11
    times every control period; in numpy that call cost about a third of the mission's
    physics time, most of it in per-call overhead.
    """
    n_t = times.shape[0]
    for k in range(offsets.shape[0]):
        t = t0 + offsets[k]
        # searchsorted(times, t, side="right") - 1, clipped to [0, T - 2]
        lo, hi = 0, n_t
        while lo < hi:
            mid = (lo + hi) // 2
            if times[mid] <= t:
                lo = mid + 1
            else:
                hi = mid
        i = lo - 1
        i = 0 if i < 0 else (n_t - 2 if i > n_t - 2 else i)
        w = (t - times[i]) / (times[i + 1] - times[i])
        w = 0.0 if w < 0.0 else (1.0 if w > 1.0 else w)
        tc = times[0] if t < times[0] else (times[n_t - 1] if t > times[n_t - 1] else t)
        dt = t - tc
        for j in range(states.shape[1]):
            for c in range(6):
                out[k, j, c] = states[i, j, c] * (1.0 - w) + states[i + 1, j, c] * w
            out[k, j, 0] += out[k, j, 2] * dt
            out[k, j, 1] += out[k, j, 3] * dt


# -- one control interval of the hull loop, fused (auvsim.vehicle.simulator.VehicleSimulator._run)
#: Columns of a trajectory row written by :func:`finish_interval`
#: (auvsim.vehicle.trajectory.Trajectory).
N_ROW = 17
#: Status codes of :func:`finish_interval`.
STATUS_OK = 0
STATUS_DIVERGED = 1


@njit(cache=True)
def guide_and_predict(
    g, gs, table, qpos, qvel, act, ctrl, cmd, nsub, dt, kind, nodes, uniform, taylor, p, hold,
    acc, aux, mdiag, qfrc,
):  # fmt: skip
    """Guidance commands for the interval, then its held force -> False on a bad command.

    :func:`auvsim.vehicle.guidance_kernels.follow_path` on the navigation state (``g``, ``gs`` the
    follower's state and settings, its path table), its commands into ``cmd`` (2,) and
    ``ctrl``, then
    :func:`predict_interval` and the compensated effort ``qfrc = diag(M) q̈`` for
    ``mj_step(m, d, nsub)``. One compiled call instead of a Python guidance step and two
    kernel calls (the loop's cost was a Python round trip per piece). Returns False, with
    ``ctrl`` untouched, when a command is not finite (MuJoCo would silently reset).
    """
    follow_path(g, gs, table, qpos[0], qpos[1], qpos[2], qvel[2], aux[A_UR], qvel[0], qvel[1],
                nsub * dt, cmd)  # fmt: skip
    if not (math.isfinite(cmd[0]) and math.isfinite(cmd[1])):
        return False
    ctrl[0] = cmd[0]
    ctrl[1] = cmd[1]
    predict_interval(qpos, qvel, act, ctrl, nsub, dt, kind, nodes, uniform, taylor, p, hold,
                     acc, aux)  # fmt: skip
    qfrc[0] = mdiag[0] * acc[0]
    qfrc[1] = mdiag[1] * acc[1]
    qfrc[2] = mdiag[2] * acc[2]
    return True


@njit(cache=True)
def finish_interval(
    qpos, qvel, act, k, frac, dt, kind, nodes, uniform, taylor, curbuf, aux, g, t_s,
    max_speed_mps, max_yaw_rate, rows, row,
):  # fmt: skip
    """After ``mj_step``: the current at the hull, the sanity bounds and one trajectory row.

    Evaluates the current at the end of the interval (step ``k``, fraction ``frac``) into
    ``curbuf`` and the aux slots (current, water-relative surge u_r), checks that the state is
    finite, the speed over ground below ``max_speed_mps`` and the yaw rate below
    ``max_yaw_rate``, and writes ``rows[row]`` in the column order of
    :class:`auvsim.vehicle.trajectory.Trajectory` (``g`` the follower state, None-free: zeros when
    the
    loop flies open loop). Returns :data:`STATUS_OK` or :data:`STATUS_DIVERGED` (row unwritten).
    """
    x = qpos[0]
    y = qpos[1]
    current_at(x, y, k, frac, dt, kind, nodes, uniform, taylor, curbuf)
    psi = qpos[2]
    vx = qvel[0]
    vy = qvel[1]
    r = qvel[2]
    cx = curbuf[0]
    cy = curbuf[1]
    if not (
        math.isfinite(x + y + psi + vx + vy + r + cx + cy + aux[A_ENERGY])
        and vx * vx + vy * vy < max_speed_mps * max_speed_mps
        and abs(r) < max_yaw_rate
    ):
        return STATUS_DIVERGED
    c = math.cos(psi)
    s = math.sin(psi)
    aux[A_CX] = cx
    aux[A_CY] = cy
    aux[A_UR] = c * (vx - cx) + s * (vy - cy)
    out = rows[row]
    out[0] = t_s
    out[1] = x
    out[2] = y
    out[3] = psi
    out[4] = c * vx + s * vy
    out[5] = -s * vx + c * vy
    out[6] = r
    out[7] = vx
    out[8] = vy
    out[9] = cx
    out[10] = cy
    out[11] = aux[A_UR]
    out[12] = g[G_YE]
    out[13] = aux[A_ENERGY]
    out[14] = act[1]
    out[15] = act[0]
    out[16] = g[G_PROGRESS]
    return STATUS_OK
