"""The mission's 1-s tick, driven from outside: what the Gymnasium environment steps.

:class:`SteppedMission` runs the same world, hull, guidance, sensors and trackers as
:meth:`auvsim.mission.loop.Mission.run` (it builds them with the ``Mission`` constructor, so the RNG
streams of :class:`auvsim.world.truth.RandomStreams` are the mission's: ``sonar``, ``hadcp``,
``planner``), and replays the mission's tick in the same order:

1. timeout check, then the hull flies ``TICK_S`` = 1 s along the path it was given;
2. leaving the charted region or land under the hull ends the run; land clearance;
3. the mission's threat monitor (:class:`auvsim.mission.threats.ThreatMonitor`): obstacle clearance,
   collisions (per contact), threats within ``mission.safety_distance_m`` -> an emergency
   manoeuvre (:func:`auvsim.mission.threats.evasive_path` overrides the commanded path, 30 s penalty);
4. arrival: the first 10 Hz row inside ``mission.goal_radius_m``;
5. end of the emergency (obstacle clear again, or 30 s);
6. sensing: the due sensors scan and the trackers absorb the scans (Sec. 3.2);
7. with a *reference planner*: the paper's re-planning schedule (Eq. 35 trigger with a
   sensing period before it, the end of an emergency, the end of the path).

The difference to the mission is who steers. The mission hands the planned path to the
guidance; here :meth:`SteppedMission.command_path` takes any path (the environment's action),
and the reference plan, when one is kept, is only offered (:meth:`plan_lookahead_point`).
Its progress is measured by projecting the hull onto it, as the guidance would.

What it takes from :mod:`auvsim.mission.loop`: the ``Mission`` constructor, which builds the
onboard components with :func:`auvsim.onboard.builder.build_onboard` (``m.onboard``: sensors,
trackers, forecast provider, path planner, planning chart, evaluator settings; ``m.currents``
and ``m.resense``: the current sensing and re-sensing trigger) plus ``vehicle``, ``threats``,
``replan_rule``, ``ms``, ``goal``; its steps ``_presense``, ``_sense``; ``TICK_S`` and
``PlanLog``. Re-plans follow the same rules (:mod:`auvsim.mission.replanning`: when one is due, its
:class:`~planner.interfaces.PlanRequest`, keeping the rest of the plan when no slower) and go
through the same :class:`planner.interfaces.PathPlanner` as :meth:`Mission._plan`. The slow test
``test_plan_following_reproduces_the_mission_within_one_percent`` fails if the two loops
drift apart.

Sensing: ``"duty_cycle"`` is the mission's (pre-departure, then only before a re-plan and
during an emergency); ``"continuous"`` keeps the sensors on all the time (what a learned
policy that reads the estimates needs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from auvsim.mission.loop import TICK_S, Mission, PlanLog
from auvsim.mission.metrics import METRIC_KEYS
from auvsim.mission.replanning import LEAD_IN_M, PathRest, plan_from_here
from auvsim.mission.threats import evasive_path
from auvsim.vehicle import guidance_kernels as gk
from auvsim.vehicle.guidance import PathFollower
from auvsim.vehicle.simulator import SimulationDiverged, Trajectory
from auvsim.world.truth import TruthWorld
from planner.forecast.providers import predict_tracks

__all__ = ["SENSING_MODES", "PlanCursor", "SteppedMission", "TickEvents", "left_region"]

SENSING_MODES = ("duty_cycle", "continuous")


def left_region(x: np.ndarray, y: np.ndarray, t_s: np.ndarray, bounds) -> str | None:
    """The ``left_region`` failure of the first trajectory row outside ``bounds``, or None.

    The mission's own rule (:func:`auvsim.mission.safeguards.left_region`): rows (n,) [m, m, s],
    bounds ((xmin, ymin), (xmax, ymax)) [m].
    """
    from auvsim.mission.safeguards import left_region as mission_rule

    return mission_rule(x, y, t_s, bounds)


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


@dataclass
class TickEvents:
    """What happened in one tick (the environment turns it into reward and termination)."""

    elapsed_s: float = 0.0  # simulated time flown in the tick (to the arrival row at the goal)
    new_manoeuvres: int = 0
    new_collisions: int = 0
    reached_goal: bool = False
    failure: str | None = None  # land, divergence, timeout, no feasible path
    emergency_ended: bool = False
    plan_changed: bool = False


class SteppedMission:
    """The mission loop one tick at a time, with the path to fly given from outside.

    Args:
        cfg: the composed config (``auvsim.config.schema.compose``); ``cfg.seed`` is the world's.
        world: the truth world for that seed.
        reference_planner: keep the configured planner's plan up to date on the mission's
            schedule (departure, re-plan triggers, after emergencies, at the path end).
        sensing: one of :data:`SENSING_MODES`.
    """

    def __init__(self, cfg, world: TruthWorld, *, reference_planner: bool, sensing: str) -> None:
        if sensing not in SENSING_MODES:
            raise ValueError(f"sensing must be one of {SENSING_MODES}; got {sensing!r}")
        # The Mission constructor is the builder of the onboard components: the same sensors,
        # trackers, forecast and planner settings and RNG streams as `python -m auvsim.run`.
        self.m = Mission(cfg, world)
        self.cfg, self.world, self.ms = cfg, world, self.m.ms
        self.vehicle = self.m.vehicle
        self.goal = self.m.goal
        #: The mission's threat monitor: clearances, collisions, the emergency state machine.
        self.threats = self.m.threats
        self.reference_planner = reference_planner
        self.sensing = sensing
        self.t_s = 0.0
        self.failure: str | None = None
        self.reached = False
        self.arrival_t = math.nan
        self.sensing_until = -math.inf
        self._replan_at: float | None = None
        self._replan_trigger = ""
        self.trajectory: list[Trajectory] = []
        self.plans: list[PlanLog] = []
        self.cursor: PlanCursor | None = None
        self._last_plan = None
        self._last_plan_t = 0.0
        self._last_expected_arrival = math.inf
        g = self.vehicle.guidance
        self._lookahead_m, self._end_tol = float(g.lookahead_m), float(g.end_tolerance_m)

    # ------------------------------------------------------------------ start
    def start(self) -> None:
        """Pre-departure sensing, then (with a reference planner) the departure plan."""
        self.m._presense()
        heading = self.vehicle.heading_rad
        far = self.vehicle.position + 1e4 * np.array([math.cos(heading), math.sin(heading)])
        self.vehicle.set_path(np.stack((self.vehicle.position, far)))  # until the first action
        if self.reference_planner:
            first = self._plan(0.0, "departure")
            if not first.feasible:
                self.failure = f"no feasible path at departure ({first.message})"

    @property
    def done(self) -> bool:
        return self.reached or self.failure is not None

    @property
    def in_emergency(self) -> bool:
        return self.threats.in_emergency

    @property
    def collisions(self) -> int:
        return self.threats.collisions

    @property
    def manoeuvres(self) -> int:
        return self.threats.manoeuvres

    @property
    def penalty_s(self) -> float:
        return self.threats.penalty_total_s

    # ------------------------------------------------------------------ steering
    def command_path(self, path_xy: np.ndarray, speed_mps: float | None = None) -> None:
        """Fly ``path_xy`` (n, 2) [m] from now on (ignored during an emergency manoeuvre).

        The autopilot's state carries over (:meth:`PathFollower.continue_from`), so the heading
        reference and crab estimate do not restart at every action.
        """
        if self.in_emergency:
            return
        v = self.vehicle
        if speed_mps is not None and abs(speed_mps - v.guidance.speed_mps) > 1e-12:
            v.guidance = replace(v.guidance, speed_mps=float(speed_mps))
        follower = PathFollower(path_xy, v.guidance)
        if v.follower is not None:
            follower.continue_from(v.follower)
        v.follower = follower

    def plan_points(self, lookahead_m: float) -> np.ndarray | None:
        """The reference plan's points at the hull's progress and ``lookahead_m`` beyond it
        -> (2, 2) [m], or None without a plan."""
        if self.cursor is None:
            return None
        s = self.cursor.progress_m
        return np.stack((self.cursor.point_at(s), self.cursor.point_at(s + lookahead_m)))

    # ------------------------------------------------------------------ the tick
    def tick(self) -> TickEvents:
        """One mission tick (``TICK_S``); see the module docstring for the order."""
        ev = TickEvents()
        if self.done:
            return ev
        ms, m, w = self.ms, self.m, self.world
        t_before = self.t_s
        if self.t_s >= ms.max_time_s:
            self.failure = ev.failure = f"timeout after {ms.max_time_s:g} s"
            return ev
        try:
            traj = self.vehicle.advance(TICK_S)
            if len(traj.t_s) == 0:
                traj = self.vehicle.advance(TICK_S)
        except SimulationDiverged as exc:
            self.failure = ev.failure = f"divergence: {exc}"
            return ev
        self.trajectory.append(traj)
        t = self.t_s = self.vehicle.t_s
        ev.elapsed_s = t - t_before
        xy = self.vehicle.position
        if self.cursor is not None:
            self.cursor.update(xy)
        if len(traj.t_s):
            outside = left_region(traj.x, traj.y, traj.t_s, w.chart.bounds)
            if outside is not None:
                self.failure = ev.failure = outside
                return ev
        threats = self.threats
        if threats.hits_land(traj):  # also tracks the land clearance
            self.failure = ev.failure = "collision with land or a no-go area"
            return ev
        collisions_before = threats.collisions
        k = threats.check(t, traj, m._event)
        ev.new_collisions = threats.collisions - collisions_before
        if k is not None:
            ev.new_manoeuvres = 1
            evasive = evasive_path(
                w, self.vehicle.position, self.vehicle.heading_rad, w.obstacle_states(t)[k, :2]
            )
            self.vehicle.set_path(evasive)
            if self.reference_planner:
                # As in the mission, the evasive path becomes the path being flown: the
                # re-plan after it is seeded from it and cannot keep it (no goal).
                self.cursor = PlanCursor(evasive, self._lookahead_m, self._end_tol)
            self.sensing_until = max(self.sensing_until, threats.emergency_until_s)
        if len(traj.t_s):
            d_goal = np.hypot(traj.x - self.goal[0], traj.y - self.goal[1])
            inside = np.flatnonzero(d_goal <= ms.goal_radius_m)
            if inside.size:
                self.reached = ev.reached_goal = True
                self.arrival_t = float(traj.t_s[inside[0]])
                ev.elapsed_s = self.arrival_t - t_before
                return ev
        if threats.emergency_ends(t):  # the obstacle is clear, or the manoeuvre's time is up
            ev.emergency_ended = True
            if self.reference_planner:
                self._replan_at, self._replan_trigger = t, "after_emergency"
        if self.sensing == "continuous" or t <= self.sensing_until:
            m._sense(t, xy, self.vehicle.heading_rad)
        if self.reference_planner:
            self._replanning(t, ev)
        if not self.done and t >= ms.max_time_s:
            # The mission notices at the start of its next tick; nothing happens in between,
            # so ending now gives the same metrics and no empty last step.
            self.failure = ev.failure = f"timeout after {ms.max_time_s:g} s"
        return ev

    # ------------------------------------------------------------------ reference plan
    def _replanning(self, t: float, ev: TickEvents) -> None:
        """The mission's re-plan schedule (triggers, sensing before a re-plan, path end)."""
        if self._replan_at is None and not self.in_emergency:
            if self._replan_due(t):
                self.sensing_until = t + float(self.ms.replan.sensing_s)
                self._replan_at = self.sensing_until
                self._replan_trigger = self.m.replan_rule.mode
            elif self.cursor is not None and self.cursor.done:
                self._replan_at, self._replan_trigger = t, "path_end"
        if self._replan_at is not None and t >= self._replan_at and not self.in_emergency:
            self._replan_at = None
            before = self.cursor
            result = self._plan(t, self._replan_trigger)
            ev.plan_changed = self.cursor is not before
            if not result.feasible and (self.cursor is None or self.cursor.done):
                xy = self.vehicle.position
                self.failure = ev.failure = f"no feasible path from ({xy[0]:.0f}, {xy[1]:.0f})"

    def _replan_due(self, t_s: float) -> bool:
        ob = self.m.onboard
        xy = self.vehicle.position
        return self.m.replan_rule.due(
            t_s,
            n_replans=len(self.plans) - 1,
            last_plan_t_s=self._last_plan_t,
            expected_arrival_s=self._last_expected_arrival,
            rest=lambda: None if self.cursor is None else self.cursor.rest(xy),
            xy=xy,
            obstacle_tracks=ob.obstacle_tracker.tracks,
            vortex_tracks=ob.vortex_tracker.tracks,
            coverage=self.m.currents.coverage,
        )

    def _plan(self, t_s: float, trigger: str):
        """Forecast and plan from here to the goal with the mission's rules
        (:mod:`auvsim.mission.replanning`): lead-in along the heading, warm start (Eq. 34), the rest
        of the current plan as a seed, and kept when no slower."""
        xy = self.vehicle.position
        cursor = self.cursor if self.plans else None  # in flight: the plan being followed
        result, trigger, _ = plan_from_here(
            self.m.onboard, raw_chart=self.world.chart, goal_xy=self.goal, t_s=t_s, xy=xy,
            trigger=trigger, last_plan=self._last_plan,
            heading_rad=self.vehicle.heading_rad if self.plans else None,
            seed_control_points=None if cursor is None else cursor.control_points(
                LEAD_IN_M, int(self.cfg.planner.control_points)),
            rest=None if cursor is None else cursor.rest(xy),
        )  # fmt: skip
        path, expected = result.path, result.expected_time_s
        self.plans.append(PlanLog(t_s, result.cpu_s, expected, trigger, result.feasible, path))
        if result.feasible:
            self._last_expected_arrival = t_s + expected
            self._last_plan = result
            self._last_plan_t = t_s
            if not trigger.endswith(":kept"):
                self.cursor = PlanCursor(path, self._lookahead_m, self._end_tol)
                self.cursor.update(xy)
        return result

    # ------------------------------------------------------------------ estimates
    def current_estimate(self, xy: np.ndarray) -> np.ndarray:
        """Onboard current estimate at points (P, 2) [m] -> (P, 2) [m/s].

        The Lamb-Oseen field (Eq. 10) of the confirmed vortex tracks predicted to now (CV
        centres, held Γ and δ), the field the FCP forecast starts from; zero with no track.
        """
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        tracks = self.m.onboard.vortex_tracker.tracks
        if not tracks:
            return np.zeros_like(pts)
        states, _ = predict_tracks(tracks, self.t_s)  # (V, 6): x, y, vx, vy, Γ, δ
        d = pts[:, None, :] - states[None, :, 0:2]  # (P, V, 2)
        r2 = np.maximum((d**2).sum(-1), 1e-12)
        delta = np.maximum(states[None, :, 5], 1e-3)
        k = states[None, :, 4] / (2.0 * np.pi * r2) * (-np.expm1(-r2 / delta**2))
        return np.stack(((-k * d[..., 1]).sum(1), (k * d[..., 0]).sum(1)), -1)

    def obstacle_estimates(self) -> tuple[np.ndarray, np.ndarray]:
        """Confirmed obstacle tracks predicted to now -> states (K, 4) [m, m/s], P (K, 4, 4)."""
        return predict_tracks(self.m.onboard.obstacle_tracker.tracks, self.t_s)

    # ------------------------------------------------------------------ metrics
    def metrics(self, planner_name: str, wall_s: float) -> dict:
        """The ``metrics.json`` fields (definitions in :mod:`auvsim.mission.loop`).

        Keys of :data:`auvsim.mission.metrics.METRIC_KEYS` this loop does not measure are None.
        """
        traj = Trajectory.concatenate(self.trajectory) if self.trajectory else None
        feasible = [p for p in self.plans if p.feasible]
        latest = feasible[-1] if feasible else (self.plans[-1] if self.plans else None)
        expected = (latest.t_s + latest.expected_time_s) if latest is not None else math.inf
        path_len = 0.0
        if traj is not None and len(traj.t_s) > 1:
            path_len = float(np.hypot(np.diff(traj.x), np.diff(traj.y)).sum())
        sim_time = self.arrival_t if self.reached else float(self.vehicle.t_s)
        values = {
            "scenario": str(self.cfg.scenario.name),
            "planner": planner_name,
            "seed": int(self.cfg.seed),
            "reached_goal": bool(self.reached),
            "failure": self.failure,
            "expected_time_s": _finite_or_none(expected),
            "execution_time_s": sim_time + self.penalty_s,
            "sim_time_s": sim_time,
            "penalty_time_s": self.penalty_s,
            "energy_j": float(self.vehicle.energy_j),
            "path_length_m": path_len,
            "min_obstacle_clearance_m": _finite_or_none(self.threats.min_obstacle_clearance_m),
            "min_land_clearance_m": _finite_or_none(self.threats.min_land_clearance_m),
            "collisions": self.collisions,
            "emergency_maneuvers": self.manoeuvres,
            "replans": max(0, len(self.plans) - 1),
            "planning_cpu_s": float(sum(p.cpu_s for p in self.plans)),
            "plans": [
                {
                    "t_s": p.t_s,
                    "cpu_s": p.cpu_s,
                    "expected_time_s": _finite_or_none(p.expected_time_s),
                    "trigger": p.trigger,
                }
                for p in self.plans
            ],
            "wall_s": wall_s,
            "sim_steps": int(round(sim_time / float(self.ms.physics_dt_s))),
        }
        out = dict.fromkeys(METRIC_KEYS)
        out.update((k, v) for k, v in values.items() if k in out)
        return out


def _finite_or_none(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None
