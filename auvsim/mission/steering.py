"""Who supplies the path the hull flies: the mission's one seam between planning and steering.

The mission tick (:meth:`auvsim.mission.loop.Mission.tick`) never asks who steers; it hands
every new plan and every evasive manoeuvre to a *steering* object and asks it how far along the
path being flown (or followed as a reference) the hull is:

* :class:`PlanSteering` (``python -m auvsim.run``, the environments' plan-following mode): the
  hull's guidance flies the plan itself; progress and the end of the path are the path
  follower's own;
* :class:`AgentSteering` (the Gymnasium and dm_control environments with an agent): the agent
  commands its own paths (:meth:`AgentSteering.command`); the plan, when the mission keeps one,
  is a reference, and the hull's progress along it is measured by projecting the hull onto it
  (:class:`PlanCursor`) as the guidance would. Evasive manoeuvres still override the agent.

Both answer the same questions (``progress_m``, ``done``, ``rest``, ``control_points``), so the
re-plan rules of :mod:`auvsim.mission.replanning` (Eq. 34 warm start seeded from the rest of the
current path, keeping it when no slower) read the same numbers in both.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from auvsim.mission.replanning import PathRest
from auvsim.vehicle import guidance_kernels as gk
from auvsim.vehicle.guidance import PathFollower
from auvsim.vehicle.simulator import VehicleSimulator

__all__ = ["STEERING_MODES", "AgentSteering", "PlanCursor", "PlanSteering"]

#: ``plan``: the guidance flies the plan; ``agent``: an agent's commands steer.
STEERING_MODES = ("plan", "agent")


class PlanCursor:
    """Progress of the hull along a planned polyline (n, 2) [m].

    The projection is the guidance's own (:func:`auvsim.vehicle.guidance_kernels.project_on_path`,
    in a window ahead of the last segment), so progress is monotone and equals what the path
    follower reports when flying this path.
    """

    def __init__(self, path_xy: np.ndarray, lookahead_m: float, end_tolerance_m: float) -> None:
        path = np.asarray(path_xy, dtype=float)
        seg_len = np.hypot(*np.diff(path, axis=0).T)
        path = path[np.concatenate(([True], seg_len > 1e-9))]
        self.path = path
        self._table = gk.path_table(path) if len(path) >= 2 else None
        self._s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
        self.length_m = float(self._s[-1])
        self._rest = PathRest(path)
        self._settings = np.zeros(gk.N_SETTINGS)
        self._settings[gk.S_WINDOW] = 3.0 * lookahead_m + 5.0
        self._settings[gk.S_END_TOLERANCE] = end_tolerance_m
        self._state = gk.new_state(0.0)
        self.progress_m = 0.0
        self.done = False

    def update(self, xy: np.ndarray) -> float:
        """Project the position (2,) [m]; returns the arc-length progress [m]."""
        if self._table is None:
            self.done = True
            return 0.0
        g = self._state
        gk.project_on_path(g, self._settings, self._table, float(xy[0]), float(xy[1]))
        self.progress_m = float(g[gk.G_PROGRESS])
        self.done = self.done or bool(g[gk.G_DONE])
        return self.progress_m

    def point_at(self, s_m: float) -> np.ndarray:
        """The point of the polyline at arc length ``s_m`` (clamped to its ends) (2,) [m]."""
        s = min(max(s_m, 0.0), self.length_m)
        return np.array(
            [np.interp(s, self._s, self.path[:, 0]), np.interp(s, self._s, self.path[:, 1])]
        )

    def rest(self, from_xy: np.ndarray) -> np.ndarray | None:
        """The path still ahead, starting at ``from_xy`` -> (m, 2), or None when < 1 m is left."""
        return self._rest.rest(self.progress_m, from_xy)

    def control_points(self, skip_m: float, r: int) -> np.ndarray:
        """``r`` points spread along the path beyond progress + ``skip_m`` -> (1, r, 2)."""
        return self._rest.control_points(self.progress_m, skip_m, r)


class PlanSteering:
    """The hull's guidance flies the plan (and the evasive manoeuvres): the mission's steering."""

    mode = "plan"

    def __init__(self, vehicle: VehicleSimulator) -> None:
        self.vehicle = vehicle
        self._path: PathRest | None = None  # the planned or evasive path being flown

    def start(self) -> None:
        """Nothing to fly before the departure plan: the guidance waits for it."""

    def fly_plan(self, path: np.ndarray) -> None:
        """A new plan (n, 2) [m]: the guidance flies it from now on."""
        self._fly(path)

    def fly_evasive(self, path: np.ndarray) -> None:
        """An evasive manoeuvre (n, 2) [m]: flown, and the re-plan after it is seeded from it."""
        self._fly(path)

    def _fly(self, path: np.ndarray) -> None:
        self._path = PathRest(path)
        self.vehicle.set_path(path)

    def update(self, xy: np.ndarray) -> None:
        """After a tick: the guidance keeps its own progress."""

    @property
    def has_path(self) -> bool:
        return self._path is not None

    @property
    def progress_m(self) -> float:
        return float(self.vehicle.progress_m)

    @property
    def done(self) -> bool:
        """The end of the path being flown is reached (a re-plan from here is due)."""
        return bool(self.vehicle.path_done)

    def rest(self, xy: np.ndarray) -> np.ndarray | None:
        """The rest of the path being flown from ``xy`` (2,) -> (m, 2) [m], or None."""
        if self._path is None:
            return None
        return self._path.rest(self.vehicle.progress_m, xy)

    def control_points(self, skip_m: float, r: int) -> np.ndarray | None:
        """``r`` points along the path beyond progress + ``skip_m`` -> (1, r, 2), or None."""
        if self._path is None:
            return None
        return self._path.control_points(self.vehicle.progress_m, skip_m, r)

    def reference_points(self, lookahead_m: float) -> np.ndarray | None:
        """The path's point at the hull's progress and ``lookahead_m`` beyond -> (2, 2) [m]."""
        if self._path is None:
            return None
        s = self.progress_m
        return np.stack((self._path.point_at(s), self._path.point_at(s + lookahead_m)))


class AgentSteering:
    """An agent steers; a plan, when the mission keeps one, is only a reference.

    Before the agent's first command the hull holds its heading along a 10 km straight line.
    """

    mode = "agent"

    def __init__(self, vehicle: VehicleSimulator) -> None:
        self.vehicle = vehicle
        g = vehicle.guidance
        self._lookahead_m, self._end_tol = float(g.lookahead_m), float(g.end_tolerance_m)
        self.cursor: PlanCursor | None = None

    def start(self) -> None:
        v = self.vehicle
        far = v.position + 1e4 * np.array([np.cos(v.heading_rad), np.sin(v.heading_rad)])
        v.set_path(np.stack((v.position, far)))  # until the first action

    def command(self, path_xy: np.ndarray, speed_mps: float | None = None) -> None:
        """Fly ``path_xy`` (n, 2) [m] from now on (the caller skips it during an emergency).

        The autopilot's state carries over (:meth:`PathFollower.continue_from`), so the heading
        reference and crab estimate do not restart at every action.
        """
        v = self.vehicle
        if speed_mps is not None and abs(speed_mps - v.guidance.speed_mps) > 1e-12:
            v.guidance = replace(v.guidance, speed_mps=float(speed_mps))
        follower = PathFollower(path_xy, v.guidance)
        if v.follower is not None:
            follower.continue_from(v.follower)
        v.follower = follower

    def fly_plan(self, path: np.ndarray) -> None:
        """A new reference plan: tracked by projection, not flown."""
        self.cursor = PlanCursor(path, self._lookahead_m, self._end_tol)
        self.cursor.update(self.vehicle.position)

    def fly_evasive(self, path: np.ndarray) -> None:
        """An evasive manoeuvre overrides the agent; it is the path the re-plan starts from."""
        self.vehicle.set_path(path)
        self.cursor = PlanCursor(path, self._lookahead_m, self._end_tol)

    def update(self, xy: np.ndarray) -> None:
        if self.cursor is not None:
            self.cursor.update(xy)

    @property
    def has_path(self) -> bool:
        return self.cursor is not None

    @property
    def progress_m(self) -> float:
        return 0.0 if self.cursor is None else self.cursor.progress_m

    @property
    def done(self) -> bool:
        return self.cursor is not None and self.cursor.done

    def rest(self, xy: np.ndarray) -> np.ndarray | None:
        return None if self.cursor is None else self.cursor.rest(xy)

    def control_points(self, skip_m: float, r: int) -> np.ndarray | None:
        return None if self.cursor is None else self.cursor.control_points(skip_m, r)

    def reference_points(self, lookahead_m: float) -> np.ndarray | None:
        if self.cursor is None:
            return None
        s = self.cursor.progress_m
        return np.stack((self.cursor.point_at(s), self.cursor.point_at(s + lookahead_m)))
