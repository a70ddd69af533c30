"""Online collision avoidance: the threat monitor and the evasive manoeuvre (paper Sec. 5.2, 5.4).

Every loop tick the mission hands the monitor the trajectory rows just flown. The monitor

* measures the clearance to land and to every obstacle surface (centre distance - radius);
* counts a collision once per contact (a contact lasts while the hull is inside the obstacle);
* declares a threat when an obstacle comes within the safety distance: the vehicle then flies
  an evasive manoeuvre (at most ``EMERGENCY_MAX_S``), the paper's penalty (30 s) is added to
  the execution time, and the obstacle is ignored until it is ``REARM_MARGIN_M`` beyond the
  safety distance again (one encounter, one manoeuvre);
* ends the emergency when the obstacle is clear (or the manoeuvre's time is up), after which
  the mission re-plans.

Units: SI (metres, seconds), ENU frame, headings counter-clockwise from east [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvsim.vehicle.trajectory import Trajectory
from auvsim.world.truth import TruthWorld

__all__ = ["EMERGENCY_MAX_S", "LAND_FAILURE", "REARM_MARGIN_M", "ThreatMonitor", "evasive_path"]

EMERGENCY_MAX_S = 30.0  # longest evasive run [s]; the sensors work throughout it
#: An obstacle this far [m] beyond the safety distance is clear: the emergency ends, and the
#: obstacle can trigger a new manoeuvre when it comes close again.
REARM_MARGIN_M = 10.0
EVASIVE_LENGTH_M = 40.0  # length of the evasive straight run [m] ...
EVASIVE_POINTS = 9  # ... sampled at this many points (5 m apart)
#: Weight of the current heading in the evasive direction: the hull keeps way on (a 15 m
#: turning radius cannot reverse), so it turns towards "away from the obstacle", not onto it.
HEADING_WEIGHT = 0.5
#: A cell whose centre is more than this many cell sizes (√2, the diagonal, with a rounding
#: allowance) from the nearest land-cell centre has eight water neighbours.
_ALL_NEIGHBOURS_WATER = math.sqrt(2.0) * (1.0 + 1e-9)

#: The failure of a run whose hull meets land or a no-go area (ends the run).
LAND_FAILURE = "collision with land or a no-go area"


def evasive_path(
    world: TruthWorld, xy: np.ndarray, heading_rad: float, obstacle_xy: np.ndarray
) -> np.ndarray:
    """A short straight run (EVASIVE_POINTS, 2) [m] away from an obstacle (brake-and-yaw).

    The direction blends "away from the obstacle" with the current heading (the side that
    opens the distance fastest while keeping way on); if that run crosses land, the vehicle
    turns square to its heading instead, on the side away from the obstacle.
    """
    away = xy - obstacle_xy
    away /= max(np.linalg.norm(away), 1e-6)
    head = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    d = away + HEADING_WEIGHT * head
    d /= max(np.linalg.norm(d), 1e-6)
    run = np.linspace(0.0, EVASIVE_LENGTH_M, EVASIVE_POINTS)[:, None]
    pts = xy[None, :] + run * d[None, :]
    if not bool(world.chart.path_free(pts)):
        side = np.array([-head[1], head[0]]) * np.sign(np.cross(head, away) or 1.0)
        pts = xy[None, :] + run * side[None, :]
    return pts


@dataclass
class ThreatMonitor:
    """Clearances, collisions and the emergency state machine of one mission.

    Attributes:
        world: the truth (obstacle states and radii, the chart).
        safety_distance_m: threat threshold on the clearance [m]; 0 switches avoidance off.
        penalty_s: time added per emergency manoeuvre [s] (paper: 30 s).
    """

    world: TruthWorld
    safety_distance_m: float
    penalty_s: float
    collisions: int = 0
    manoeuvres: int = 0
    penalty_total_s: float = 0.0
    min_obstacle_clearance_m: float = math.inf
    min_land_clearance_m: float = math.inf
    #: The obstacle being evaded (-1: none) and when the manoeuvre must end at the latest.
    evading: int = -1
    emergency_until_s: float = -1.0
    _in_contact: set[int] = field(default_factory=set)
    _cooldown: set[int] = field(default_factory=set)
    _last_clearance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def in_emergency(self) -> bool:
        return self.evading >= 0

    def hits_land(self, traj: Trajectory) -> bool:
        """Track the land clearance of the rows; True if a land cell is under the hull."""
        if len(traj.t_s) == 0:
            return False
        chart = self.world.chart
        rows = np.stack((traj.x, traj.y), -1)
        nearest = float(chart.clearance(rows).min())
        # The clearance is the distance between cell centres, so a point whose cell is more
        # than a cell diagonal from land has only water cells around it: it is free, and the
        # exact (and dearer) test is needed only near land.
        if nearest <= _ALL_NEIGHBOURS_WATER * chart.resolution_m and not bool(
            np.all(chart.is_free(rows))
        ):
            return True
        self.min_land_clearance_m = min(self.min_land_clearance_m, nearest)
        return False

    def obstacle_clearance(self, traj: Trajectory) -> np.ndarray:
        """(n, K) clearance of the trajectory rows to each obstacle surface [m]."""
        w = self.world
        if w.n_obstacles == 0 or len(traj.t_s) == 0:
            return np.full((len(traj.t_s), 0), np.inf)
        obs = w.obstacle_states_many(traj.t_s)  # (n, K, 4)
        dx = obs[..., 0] - traj.x[:, None]
        dy = obs[..., 1] - traj.y[:, None]
        return np.hypot(dx, dy) - w.obstacle_radii[None, :]

    def check(self, t_s: float, traj: Trajectory, log_event) -> int | None:
        """Clearances, collisions and threats of one tick's rows (Sec. 5.2).

        Returns the obstacle to evade when a new emergency starts now (its manoeuvre and
        penalty are counted), else None. ``log_event(t_s, text, level)`` gets the collisions.
        """
        clear = self.obstacle_clearance(traj)
        self._last_clearance = clear
        if not clear.size:
            return None
        safety = self.safety_distance_m
        worst = clear.min(axis=0)
        nearest = float(worst.min())
        self.min_obstacle_clearance_m = min(self.min_obstacle_clearance_m, nearest)
        if nearest > max(safety, 0.0) + REARM_MARGIN_M:
            # Every obstacle is past the re-arm distance (most ticks): nothing touches,
            # nothing threatens, every cooldown ends; the same as the sets below, cheaper.
            self._in_contact = set()
            self._cooldown.clear()
            return None
        touching = set(np.flatnonzero(worst < 0.0).tolist())
        for k in sorted(touching - self._in_contact):
            self.collisions += 1
            log_event(t_s, f"collision with obstacle {k}", "WARN")
        self._in_contact = touching
        self._cooldown -= set(np.flatnonzero(worst > safety + REARM_MARGIN_M).tolist())
        if safety <= 0 or self.emergency_until_s >= t_s:
            return None
        threats = [int(k) for k in np.flatnonzero(worst <= safety) if k not in self._cooldown]
        if not threats:
            return None
        k = threats[int(np.argmin(worst[threats]))]
        self.manoeuvres += 1
        self.penalty_total_s += self.penalty_s
        self._cooldown.add(k)
        self.evading = k
        self.emergency_until_s = t_s + EMERGENCY_MAX_S
        return k

    def emergency_ends(self, t_s: float) -> bool:
        """True once when the evaded obstacle is clear again or the manoeuvre's time is up."""
        if self.evading < 0:
            return False
        clear = self._last_clearance
        safety = self.safety_distance_m
        far = clear.size == 0 or clear[-1, self.evading] > safety + REARM_MARGIN_M
        if far or t_s >= self.emergency_until_s:
            self.evading = -1
            self.emergency_until_s = t_s
            return True
        return False
