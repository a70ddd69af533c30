"""``AUVPhysics``: the MJCF scene of :mod:`auvsim.suite.arena` as a ``dm_control`` Physics.

The hull's dynamics are the testbed's (:mod:`auvsim.vehicle`: its own MuJoCo model, the
hydrodynamic forces on the water-relative velocity, the guidance), stepped by the mission's
tick. This Physics holds the *scene* of that mission and is posed from it after every tick
(:meth:`AUVPhysics.pose_hull`, :meth:`AUVPhysics.pose_world`, :meth:`AUVPhysics.pose_plan`), so
that ``named`` data, the accessors and the cameras show the state the mission is in. Its
``step`` therefore integrates nothing: it recomputes the scene's kinematics (``mj_forward``).

State, all in MjData (so ``physics.get_state()`` and copies carry it):

* ``qpos`` of the hull's planar joints ``th_b050r/surge_x``, ``sway_y``, ``yaw``: x, y [m],
  heading ψ [rad, unwrapped];
* ``qvel`` of the same joints: velocity over ground (east, north) [m/s], yaw rate [rad/s];
* ``userdata[0:2]``: the water velocity at the hull (east, north) [m/s];
* ``time``: mission time since departure [s];
* ``mocap_pos`` of ``obstacle_k`` / ``vortex_k``: their true centres (the vortex discs' radius,
  δ, is written into ``geom_size``).
"""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control import mjcf

from auvsim.suite.arena import HULL_MODEL, PARKED_Z, frame_top_camera

__all__ = ["AUVPhysics"]

_JOINTS = tuple(f"{HULL_MODEL}/{j}" for j in ("surge_x", "sway_y", "yaw"))


class AUVPhysics(mjcf.Physics):
    """The scene of one world, posed from the mission (see the module docstring)."""

    @classmethod
    def from_arena(cls, arena) -> AUVPhysics:
        """Compile an arena of :func:`auvsim.suite.arena.build_arena`."""
        return cls.from_mjcf_model(arena)

    def _reload_from_data(self, data) -> None:
        # dm_control's hook on every (re)load and copy: index the scene's named parts here.
        super()._reload_from_data(data)
        self._index_scene()

    def _index_scene(self) -> None:
        model = self.model
        frame_top_camera(self)
        jnt = [_id(model, j, mujoco.mjtObj.mjOBJ_JOINT) for j in _JOINTS]
        self._qpos_adr = model.jnt_qposadr[jnt].copy()
        self._dof_adr = model.jnt_dofadr[jnt].copy()

        def numbered(prefix: str, kind) -> list[int]:
            ids: list[int] = []
            while (i := _id(model, f"{prefix}_{len(ids)}", kind, missing_ok=True)) >= 0:
                ids.append(i)
            return ids

        body, geom, site = (
            mujoco.mjtObj.mjOBJ_BODY,
            mujoco.mjtObj.mjOBJ_GEOM,
            mujoco.mjtObj.mjOBJ_SITE,
        )
        self._obstacle_mocap = model.body_mocapid[numbered("obstacle", body)].copy()
        self._vortex_mocap = model.body_mocapid[numbered("vortex", body)].copy()
        self._vortex_geoms = np.array(
            [_id(model, f"vortex_{k}_core", geom) for k in range(len(self._vortex_mocap))], int
        )
        self._plan_sites = np.array(numbered("plan", site), int)

    @property
    def n_obstacles(self) -> int:
        return len(self._obstacle_mocap)

    @property
    def n_vortices(self) -> int:
        return len(self._vortex_mocap)

    # ------------------------------------------------------------------ accessors
    def hull_position(self) -> np.ndarray:
        """The hull's centre (x east, y north) [m] -> (2,)."""
        return self.data.qpos[self._qpos_adr[:2]].copy()

    def heading(self) -> float:
        """The hull's heading ψ [rad], wrapped to (-π, π] (ENU, counter-clockwise from east)."""
        psi = float(self.data.qpos[self._qpos_adr[2]])
        return float(np.pi - (np.pi - psi) % (2.0 * np.pi))

    def water_velocity(self) -> np.ndarray:
        """The true water velocity at the hull (east, north) [m/s] -> (2,)."""
        return self.data.userdata[:2].copy()

    def ground_velocity(self) -> np.ndarray:
        """The hull's velocity over ground (east, north) [m/s] -> (2,)."""
        return self.data.qvel[self._dof_adr[:2]].copy()

    def speed_over_ground(self) -> float:
        """|velocity over ground| [m/s]."""
        return float(np.hypot(*self.ground_velocity()))

    # ------------------------------------------------------------------ posing
    def pose_hull(self, t_s, xy, psi, ground_velocity, yaw_rate, water_velocity) -> None:
        """The hull at mission time ``t_s`` [s]: position (2,) [m], heading [rad], velocity
        over ground (2,) [m/s], yaw rate [rad/s], water velocity at the hull (2,) [m/s]."""
        d = self.data
        d.time = float(t_s)
        d.qpos[self._qpos_adr] = (float(xy[0]), float(xy[1]), float(psi))
        d.qvel[self._dof_adr] = (float(ground_velocity[0]), float(ground_velocity[1]), yaw_rate)
        d.userdata[:2] = np.asarray(water_velocity, float)[:2]

    def pose_world(self, world, t_s: float) -> None:
        """Obstacles and vortex cores where the truth ``world`` has them at ``t_s`` [s]."""
        d, m = self.data, self.model
        if self.n_obstacles:
            ob = world.obstacle_states(t_s)  # (K, 4)
            d.mocap_pos[self._obstacle_mocap, :2] = ob[:, :2]
            d.mocap_pos[self._obstacle_mocap, 2] = 0.0
        if self.n_vortices:
            v = world.vortex_states(t_s)  # (V, 6): x, y, vx, vy, Γ, δ
            d.mocap_pos[self._vortex_mocap, :2] = v[:, :2]
            d.mocap_pos[self._vortex_mocap, 2] = 0.0
            m.geom_size[self._vortex_geoms, 0] = np.maximum(v[:, 5], 1.0)
            ccw = v[:, 4] > 0
            m.geom_rgba[self._vortex_geoms] = np.where(
                ccw[:, None], (0.3, 0.6, 1.0, 0.35), (1.0, 0.55, 0.2, 0.35)
            )

    def pose_plan(self, path_xy: np.ndarray | None) -> None:
        """The plan in force, an (n, 2) polyline [m], as sites spread evenly along it (parked
        out of sight without one)."""
        sites = self.model.site_pos[self._plan_sites]
        if path_xy is None or len(path_xy) < 2:
            sites[:, 2] = PARKED_Z
        else:
            p = np.asarray(path_xy, float)
            s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
            q = np.linspace(0.0, s[-1], len(sites))
            sites[:, 0] = np.interp(q, s, p[:, 0])
            sites[:, 1] = np.interp(q, s, p[:, 1])
            sites[:, 2] = 0.0
        self.model.site_pos[self._plan_sites] = sites

    def step(self, nstep: int = 1) -> None:
        """The scene is posed, not integrated: recompute its kinematics only."""
        self.forward()


def _id(model, name: str, kind, missing_ok: bool = False) -> int:
    i = mujoco.mj_name2id(model.ptr, kind, name)
    if i < 0 and not missing_ok:
        raise ValueError(f"the scene has no {kind.name[6:].lower()} named {name!r}")
    return int(i)
