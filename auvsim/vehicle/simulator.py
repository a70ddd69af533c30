"""The TH-B050R stand-in hull in MuJoCo, pushed by a spatiotemporal current.

The hull (``models/th_b050r/scene.xml``) sits on planar joints (slide x, slide y, hinge
yaw) with MuJoCo's fluid model off. Each physics step the hydrodynamic forces of a
Fossen-style 3-DOF model are computed on the velocity relative to the local current
V_c(x, y, t) of any :class:`planner.currents.fields.CurrentField` and written into
``qfrc_applied`` as *compensated effort*,

    qfrc_applied = M_mj q̈_fossen + qfrc_bias         (qfrc_bias = 0 for this model)

so that MuJoCo, which only knows the rigid-body mass, produces exactly the acceleration of
the model with added mass (why MuJoCo's own fluid model cannot be used: the "Physics and
numerics notes" of ``docs/architecture.md``). The model
(:func:`auvsim.vehicle.hydro_kernels.hull_acceleration`):

    ν_r = ν - ν_c,   M ν̇_r + C(ν_r) ν_r + D(ν_r) ν_r = τ_rudder + τ_propeller,
    ν̇ = ν̇_c + M⁻¹(τ - C ν_r - D ν_r)

with M = M_RB + M_A (surge, sway, yaw), C the rigid-body + added-mass Coriolis matrix (the
Munk moment dropped as in Fossen's REMUS model), D linear (fading with speed) + quadratic
axial + strip-theory cross-flow drag, rudder lift and induced drag, and propeller thrust and
torque with first-order rudder (0.1 s) and rpm (1 s) lags (MuJoCo ``filterexact``
actuators). ν̇_c is the fluid acceleration ∂V/∂t + (V·∇)V at the hull in body axes (a
deliberate choice over the local ∂V/∂t alone: a neutrally buoyant body released in any
flow then moves with the water). Energy is ∫ max(2π n Q, 0) dt [J] (no regeneration).

Force timing (``force_hold``):

* ``"per_step"``: forces evaluated at every physics step (reference, Python per step).
* ``"interval_mean"`` (default): a numba routine integrates the same per-step forces over
  the control interval exactly as MuJoCo integrates (semi-implicit Euler, filterexact
  lags), and the interval mean of q̈ is held for ``mj_step(m, d, nsub)``. MuJoCo then ends
  every control interval with the velocity per-step forces give; positions differ by
  second-order terms (``benchmarks/bench_vehicle.py`` measures the difference against
  ``"per_step"``).
* ``"zoh"``: the force of the interval's first step held (measured for comparison only).
"""

from __future__ import annotations

import math

import numpy as np

from auvsim.vehicle import guidance_kernels as gk
from auvsim.vehicle import hydro_kernels as hk
from auvsim.vehicle.current_adapter import CurrentAdapter
from auvsim.vehicle.guidance import GuidanceSettings, PathFollower, wrap_angle
from auvsim.vehicle.hull import MODEL_DIR, NAMED_ELEMENTS, HullParams, lamb_added_mass, load_physics
from auvsim.vehicle.trajectory import Trajectory
from planner.currents.fields import CurrentField

__all__ = [
    "MODEL_DIR",
    "NAMED_ELEMENTS",
    "HullParams",
    "SimulationDiverged",
    "Trajectory",
    "VehicleSimulator",
    "fly_path",
    "lamb_added_mass",
    "load_physics",
]

FORCE_HOLDS = ("per_step", "interval_mean", "zoh")


class SimulationDiverged(RuntimeError):
    """The hull state became NaN/inf or ran away (speed or yaw rate beyond physical bounds)."""


#: MuJoCo's warnings that mean the state is no longer physical. On a bad acceleration MuJoCo
#: resets the state to the model's (0, 0) pose and carries on, so without this check a blow-up
#: looks like a hull sitting at the origin (issue 14: "divergence reported as a timeout").
_BAD_STATE_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL")
#: MuJoCo warning texts of this process, newest last (captured instead of MuJoCo's default,
#: which prints them and appends them to MUJOCO_LOG.TXT in the working directory).
MUJOCO_WARNINGS: list[str] = []


def _capture_mujoco_warnings(mujoco) -> None:
    def keep(text: str) -> None:
        MUJOCO_WARNINGS.append(str(text).strip())
        del MUJOCO_WARNINGS[:-20]

    mujoco.set_mju_user_warning(keep)


class VehicleSimulator:
    """The hull in MuJoCo flying sampled paths through a current field.

    Args:
        current: any CurrentField, evaluated at absolute time t0_s + elapsed.
        start_xy: initial position (2,) [m]; start_heading_rad: initial heading [rad].
        t0_s: absolute start time [s].
        params: hull parameters; guidance: guidance settings.
        physics_dt_s: MuJoCo timestep [s]; control_dt_s: guidance period [s] (a multiple).
        start_speed_mps: initial surge speed through the water [m/s] (shaft speed set to
            the matching cruise rpm so the hull starts in equilibrium).
        force_hold: "interval_mean" (default), "per_step" or "zoh" (module docstring).
        start_ground_velocity: if given, the initial velocity over ground (2,) [m/s]
            instead of "moving with the water plus start_speed_mps of surge" (e.g. a hull
            released at rest in a current).
    """

    def __init__(
        self,
        current: CurrentField,
        start_xy,
        start_heading_rad: float,
        t0_s: float = 0.0,
        *,
        params: HullParams | None = None,
        guidance: GuidanceSettings | None = None,
        physics_dt_s: float = 0.01,
        control_dt_s: float = 0.1,
        start_speed_mps: float = 1.0,
        force_hold: str = "interval_mean",
        start_ground_velocity=None,
    ) -> None:
        start = np.asarray(start_xy, dtype=float)
        if start.shape != (2,) or not np.all(np.isfinite(start)):
            raise ValueError(f"start_xy must be a finite (2,) point; got {start_xy!r}")
        if not physics_dt_s > 0 or not control_dt_s > 0:
            raise ValueError(f"time steps must be > 0; got {physics_dt_s}, {control_dt_s}")
        nsub = round(control_dt_s / physics_dt_s)
        if nsub < 1 or abs(nsub * physics_dt_s - control_dt_s) > 1e-9 * control_dt_s:
            raise ValueError(
                f"control_dt_s={control_dt_s} must be a whole multiple of physics_dt_s="
                f"{physics_dt_s}"
            )
        if force_hold not in FORCE_HOLDS:
            raise ValueError(f"force_hold must be one of {FORCE_HOLDS}; got {force_hold!r}")
        if not math.isfinite(start_heading_rad) or not math.isfinite(t0_s):
            raise ValueError(f"bad start heading/time: {start_heading_rad}, {t0_s}")
        import mujoco

        self._mj = mujoco
        self.params = params or HullParams.remus100()
        self.guidance = guidance or GuidanceSettings()
        self.model, self.data = load_physics(self.params, physics_dt_s)
        _capture_mujoco_warnings(mujoco)
        self.physics_dt_s = float(physics_dt_s)
        self.control_dt_s = float(control_dt_s)
        self.nsub = int(nsub)
        self.force_hold = force_hold
        self._hold_code = 1 if force_hold == "zoh" else 0
        self.t0_s = float(t0_s)
        self._k = 0  # physics steps since t0 (time = t0 + k dt, no drift)
        self._p = self.params.kernel_vector()
        self._cur = CurrentAdapter(current)
        self._offsets = self.physics_dt_s * np.arange(self.nsub + 1)
        self._cur.bind(self._offsets.shape[0])

        mujoco.mj_forward(self.model, self.data)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        if not np.allclose(full, np.diag(np.diag(full)), atol=1e-12):
            raise ValueError(f"hull mass matrix must be diagonal (CoM on the yaw axis); got {full}")
        self._mdiag = np.ascontiguousarray(np.diag(full))
        # Index of each joint/actuator, looked up by name once.
        self._iq = [int(self.model.joint(j).qposadr[0]) for j in ("surge_x", "sway_y", "yaw")]
        if self._iq != [0, 1, 2]:
            raise ValueError(f"unexpected joint layout {self._iq}")
        self._ia_rud = self.model.actuator("rudder").id
        self._ia_rpm = self.model.actuator("propeller").id
        if (self._ia_rud, self._ia_rpm) != (0, 1):
            raise ValueError("actuator order must be (rudder, propeller)")

        psi0 = float(start_heading_rad)
        rpm0 = self.guidance.rpm_per_mps * start_speed_mps
        self.data.qpos[:] = (start[0], start[1], psi0)
        # Start moving with the water plus start_speed_mps of surge through it.
        c0 = self._current_now(start[0], start[1], self.t0_s)
        if start_ground_velocity is None:
            vg0 = c0 + start_speed_mps * np.array([math.cos(psi0), math.sin(psi0)])
        else:
            vg0 = np.asarray(start_ground_velocity, dtype=float)
            if vg0.shape != (2,) or not np.all(np.isfinite(vg0)):
                raise ValueError(f"start_ground_velocity must be finite (2,); got {vg0!r}")
        self.data.qvel[:] = (vg0[0], vg0[1], 0.0)
        self.data.act[:] = (0.0, rpm0)
        self.data.ctrl[:] = (0.0, rpm0)
        mujoco.mj_forward(self.model, self.data)
        # Views into MjData (the arena does not move), reused in the hot loop.
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        self._act = self.data.act
        self._ctrl = self.data.ctrl
        self._qfrc = self.data.qfrc_applied
        self._aux = np.zeros(hk.N_AUX)
        self._aux[hk.A_CX], self._aux[hk.A_CY] = c0
        self._aux[hk.A_UR] = math.cos(psi0) * (vg0[0] - c0[0]) + math.sin(psi0) * (vg0[1] - c0[1])
        self._acc = np.zeros(3)
        self._curbuf = np.zeros(8)
        self.follower: PathFollower | None = None
        # Live view of MuJoCo's warning counters, and the indices of the bad-state ones.
        self._warning_counts = self.data.warning.number
        self._bad_warning_ids = tuple(
            int(getattr(mujoco.mjtWarning, name)) for name in _BAD_STATE_WARNINGS
        )

    def _raise_mujoco_bad_state(self, state_before: tuple[float, ...]) -> None:
        """Raise :class:`SimulationDiverged` naming MuJoCo's warning, the time and the values."""
        for name, i in zip(_BAD_STATE_WARNINGS, self._bad_warning_ids, strict=True):
            if self._warning_counts[i]:
                acc = ", ".join(f"{a:.3g}" for a in self._acc)
                x, y, vx, vy = state_before
                raise SimulationDiverged(
                    f"MuJoCo found a NaN, inf or huge value in {name[len('mjWARN_BAD') :]} (DOF "
                    f"{self.data.warning[i].lastinfo}) at t = {self.t_s:.2f} s and reset the "
                    f"state; applied acceleration ({acc}) [m/s2, m/s2, rad/s2], hull before the "
                    f"step at ({x:.1f}, {y:.1f}) m moving ({vx:.3g}, {vy:.3g}) m/s, energy "
                    f"{self._aux[hk.A_ENERGY]:.3g} J"
                )

    # -- state ----------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Absolute time [s]."""
        return self.t0_s + self._k * self.physics_dt_s

    @property
    def position(self) -> np.ndarray:
        return np.array(self._qpos[:2])

    @property
    def heading_rad(self) -> float:
        """Heading wrapped to [-π, π) [rad]."""
        return wrap_angle(float(self._qpos[2]))

    @property
    def ground_velocity(self) -> np.ndarray:
        return np.array(self._qvel[:2])

    @property
    def yaw_rate(self) -> float:
        return float(self._qvel[2])

    @property
    def water_speed_mps(self) -> float:
        """Water-relative surge u_r at the last evaluation [m/s]."""
        return float(self._aux[hk.A_UR])

    @property
    def energy_j(self) -> float:
        return float(self._aux[hk.A_ENERGY])

    @property
    def rudder_rad(self) -> float:
        return float(self._act[0])

    @property
    def rpm(self) -> float:
        return float(self._act[1])

    @property
    def path_done(self) -> bool:
        return self.follower is not None and self.follower.done

    @property
    def cross_track_m(self) -> float:
        return 0.0 if self.follower is None else self.follower.cross_track_m

    @property
    def progress_m(self) -> float:
        return 0.0 if self.follower is None else self.follower.progress_m

    def _current_now(self, x: float, y: float, t: float) -> np.ndarray:
        return np.asarray(self._cur.field.velocity(np.array([x, y]), t), dtype=float)

    # -- control --------------------------------------------------------------------------
    def set_path(self, path_xy: np.ndarray, guidance: GuidanceSettings | None = None) -> None:
        """Follow a new sampled path (n, 2) [m]; resets path progress and guidance state.

        The heading reference restarts from the present heading, so a swap never jumps.
        """
        if guidance is not None:
            self.guidance = guidance
        self.follower = PathFollower(path_xy, self.guidance)

    def advance(self, duration_s: float) -> Trajectory:
        """Fly the current path for ``duration_s`` (rounded to whole control periods).

        Stops early when the path end is reached. Returns the rows of this call only.
        """
        if self.follower is None:
            raise ValueError("set_path(...) must be called before advance()")
        if not duration_s >= 0 or not math.isfinite(duration_s):
            raise ValueError(f"duration_s must be finite and >= 0; got {duration_s}")
        n = int(round(duration_s / self.control_dt_s))
        return self._run(n, self._guidance_commands)

    def advance_open_loop(self, duration_s: float, rudder_rad: float, rpm: float) -> Trajectory:
        """Hold fixed actuator commands (no guidance) for ``duration_s`` [s] (tests, trials)."""
        n = int(round(duration_s / self.control_dt_s))
        cmd = (float(rudder_rad), float(rpm))
        return self._run(n, lambda: cmd, stop_at_end=False)

    def _guidance_commands(self) -> tuple[float, float]:
        q = self._qpos
        v = self._qvel
        assert self.follower is not None, "no path to follow: set_path first"
        return self.follower.update(
            q[0], q[1], q[2], v[2], self._aux[hk.A_UR], v[0], v[1], self.control_dt_s
        )

    def _run(self, n: int, commands, stop_at_end: bool = True) -> Trajectory:
        """Fly ``n`` control intervals -> their trajectory rows.

        The common case (the path follower's commands, a vortex or uniform current, the
        interval-mean force) runs as two compiled calls around ``mj_step`` per interval
        (:func:`~auvsim.vehicle.hydro_kernels.guide_and_predict`, then
        :func:`~auvsim.vehicle.hydro_kernels.finish_interval`); open-loop commands, per-step forces
        and generic (Taylor-expanded) currents take the general branch, which calls the same
        kernels piece by piece.
        """
        mj = self._mj
        m, d = self.model, self.data
        dt = self.physics_dt_s
        nsub = self.nsub
        qpos, qvel, act, ctrl, qfrc, aux = (
            self._qpos, self._qvel, self._act, self._ctrl, self._qfrc, self._aux
        )  # fmt: skip
        cur = self._cur
        kind = cur.kind
        p = self._p
        mdiag = self._mdiag
        acc = self._acc
        curbuf = self._curbuf
        rows = np.empty((n, hk.N_ROW))  # the Trajectory columns, in the order unpacked below
        hold = self._hold_code
        per_step = self.force_hold == "per_step"
        generic = kind == hk.CURRENT_TAYLOR
        fol = self.follower
        fast = commands == self._guidance_commands and not per_step and not generic
        if fast:
            assert fol is not None  # the guidance's own commands need its follower
            g, gs, cmd, table = fol.state, fol.settings_vector, np.zeros(2), fol.table
        g_row = fol.state if fol is not None else gk.new_state(0.0)  # zeros in the row
        wc = self._warning_counts
        w0, w1, w2, w3 = self._bad_warning_ids
        vmax, rmax = self.params.max_speed_mps, self.params.max_yaw_rate
        # The current at the end of an interval: its last physics step's end, or, for a
        # Taylor expansion, the expansion about that point.
        end_k, end_frac = (0, 0.0) if generic else (nsub - 1, 1.0)
        start_state = (qpos[0], qpos[1], qvel[0], qvel[1])  # for the bad-state message
        watch_end = stop_at_end and fol is not None
        vortex = kind == hk.CURRENT_VORTEX
        offsets = self._offsets
        nodes, uniform, taylor = cur.nodes, cur.uniform, cur.taylor  # bound once (adapter)
        t0 = self.t0_s
        count = 0
        for _ in range(n):
            if watch_end and g_row[gk.G_DONE]:
                break
            t_start = t0 + self._k * dt
            if vortex:
                cur.prepare(t_start, offsets)
            if fast:
                ok = hk.guide_and_predict(
                    g, gs, table, qpos, qvel, act, ctrl, cmd, nsub, dt, kind, nodes, uniform,
                    taylor, p, hold, acc, aux, mdiag, qfrc,
                )  # fmt: skip
                if not ok:
                    self._raise_bad_command(cmd[0], cmd[1])
                mj.mj_step(m, d, nsub)
            else:
                rud, rpm = commands()
                if not (math.isfinite(rud) and math.isfinite(rpm)):
                    self._raise_bad_command(rud, rpm)
                ctrl[0] = rud
                ctrl[1] = rpm
                if per_step:
                    for k in range(nsub):
                        if generic:
                            cur.expand(qpos[0], qpos[1], t_start + k * dt)
                        hk.step_force(qpos, qvel, act, 0 if generic else k, dt, kind, nodes,
                                      uniform, taylor, p, mdiag, qfrc, aux)  # fmt: skip
                        mj.mj_step(m, d)
                else:
                    if generic:
                        cur.expand(qpos[0], qpos[1], t_start)
                    hk.predict_interval(qpos, qvel, act, ctrl, nsub, dt, kind, nodes, uniform,
                                        taylor, p, hold, acc, aux)  # fmt: skip
                    qfrc[0] = mdiag[0] * acc[0]
                    qfrc[1] = mdiag[1] * acc[1]
                    qfrc[2] = mdiag[2] * acc[2]
                    mj.mj_step(m, d, nsub)
            self._k += nsub
            t_end = t0 + self._k * dt
            if wc[w0] or wc[w1] or wc[w2] or wc[w3]:  # MuJoCo reset a bad state: name the
                # last good one (x, y, vx, vy), the previous row or the start
                last = rows[count - 1] if count else None
                good = start_state if last is None else (last[1], last[2], last[7], last[8])
                self._raise_mujoco_bad_state(good)
            if generic:
                cur.expand(qpos[0], qpos[1], t_end)
            status = hk.finish_interval(qpos, qvel, act, end_k, end_frac, dt, kind, nodes, uniform,
                                        taylor, curbuf, aux, g_row, t_end, vmax, rmax, rows,
                                        count)  # fmt: skip
            if status != hk.STATUS_OK:
                raise SimulationDiverged(
                    f"hull state diverged at t = {t_end:.2f} s: pos ({qpos[0]}, {qpos[1]}), "
                    f"psi {qpos[2]}, ground velocity ({qvel[0]}, {qvel[1]}), yaw rate {qvel[2]}"
                )
            count += 1
        rows = rows[:count]
        done = self.follower is not None and self.follower.done
        return Trajectory(
            t_s=rows[:, 0].copy(),
            x=rows[:, 1].copy(),
            y=rows[:, 2].copy(),
            psi=rows[:, 3].copy(),
            u=rows[:, 4].copy(),
            v=rows[:, 5].copy(),
            r=rows[:, 6].copy(),
            vg=rows[:, 7:9].copy(),
            current=rows[:, 9:11].copy(),
            u_r=rows[:, 11].copy(),
            cross_track_m=rows[:, 12].copy(),
            energy_j=rows[:, 13].copy(),
            rpm=rows[:, 14].copy(),
            rudder_rad=rows[:, 15].copy(),
            progress_m=rows[:, 16].copy(),
            reached_end=done,
        )

    def _raise_bad_command(self, rud: float, rpm: float) -> None:
        # MuJoCo would silently reset the state on a NaN control; fail loudly instead.
        aux = self._aux
        raise SimulationDiverged(
            f"non-finite actuator command at t = {self.t_s:.2f} s: rudder {rud}, rpm {rpm}"
            f" (current at the hull {aux[hk.A_CX]}, {aux[hk.A_CY]})"
        )


def fly_path(
    path_xy: np.ndarray,
    current: CurrentField,
    *,
    t0_s: float = 0.0,
    max_time_s: float | None = None,
    start_xy=None,
    start_heading_rad: float | None = None,
    **kwargs,
) -> Trajectory:
    """Fly ``path_xy`` (n, 2) [m] through ``current`` from its first point, heading along it.

    ``max_time_s`` defaults to 3 × (path length / commanded speed) + 60 s. Other keyword
    arguments go to :class:`VehicleSimulator`.
    """
    path = np.asarray(path_xy, dtype=float)
    if path.ndim != 2 or path.shape[0] < 2 or path.shape[1] != 2:
        raise ValueError(f"path_xy must have shape (n >= 2, 2); got {path.shape}")
    d0 = path[1] - path[0]
    heading = math.atan2(d0[1], d0[0]) if start_heading_rad is None else start_heading_rad
    sim = VehicleSimulator(
        current, path[0] if start_xy is None else start_xy, heading, t0_s, **kwargs
    )
    sim.set_path(path)
    if max_time_s is None:
        length = float(np.hypot(*np.diff(path, axis=0).T).sum())
        max_time_s = 3.0 * length / sim.guidance.speed_mps + 60.0
    return sim.advance(max_time_s)
