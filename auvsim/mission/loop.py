"""The closed-loop mission: sense, forecast, plan, fly, re-plan, avoid (paper Fig. 1, Sec. 4-5).

This is the one module that wires the onboard algorithms (``planner``) to the simulated world
(``auvsim``). The loop in :meth:`Mission.run` reads like the paper's Fig. 1:

1. pre-departure sensing (sonar + H-ADCP for ``mission.presense_s``) so the estimates converge;
2. forecast (Kalman N-step prediction -> forecast maps M_1..M_N; or the static snapshot for
   SCP/SEP; the current ignored for OCIP) and the first DE plan;
3. fly the path with the MuJoCo hull and LOS guidance in the true, evolving world;
4. sensing is duty-cycled (Sec. 4.1): off in flight until a re-plan is due; a re-plan is
   triggered at a fixed interval or when trace P(k+i|k) > S (Eq. 35); the sensors then work for
   ``replan.sensing_s``, the Kalman filters absorb the new scans (Eq. 32-33), and DE re-plans
   from the current position with a warm start (Eq. 34);
5. online collision avoidance (Sec. 5.2/5.4): an obstacle within the safety distance triggers an
   emergency manoeuvre flown by the hull, the paper's 30 s penalty, then a re-plan;
6. the goal is reached within ``mission.goal_radius_m``; or the run fails with a reason
   (land, ``left_region``, ``stalled``, ``divergence``, timeout, no feasible path; a run
   stopped by an exception or a signal gets :func:`auvsim.mission.safeguards.record_stop`'s record).

Sensing of the current goes through :class:`auvsim.onboard.current_sensing.CurrentSensing` (the
H-ADCP's scan model with its measurement covariances, the mean flow, the sensed-water map),
and :class:`auvsim.onboard.resense.ResenseTrigger` adds a re-plan rule for unexplored water.

Clocks (nested, explicit): physics step (``physics_dt_s``, inside the vehicle), control period
(``control_dt_s``, inside the vehicle), the loop tick (``TICK_S`` = 1 s: sensing, threat checks,
triggers), the forecast-map interval T_s (``planner.interval_s``).

Metric definitions (``metrics.json``, SI units):

* ``expected_time_s``: arrival time the planner expects, measured from departure: the start time
  of the last plan plus its expected travel time (equal to the first plan's estimate when
  there is no re-plan);
* ``sim_time_s``: simulated time from departure to arrival (or to the end of the run);
* ``execution_time_s``: ``sim_time_s + penalty_time_s`` (30 s per emergency manoeuvre);
* clearances: vehicle position to obstacle surface (centre distance - obstacle radius), and to
  the nearest land/no-go cell; ``null`` when there is nothing to clear;
* ``energy_j``: shaft energy integrated by the hull model.
"""

from __future__ import annotations

import contextlib
import functools
import math
import time
from collections.abc import Iterator
from typing import cast

import numpy as np
from omegaconf import DictConfig, OmegaConf

from auvsim.config.schema import MissionConfig
from auvsim.mission import safeguards as safeguards
from auvsim.mission.metrics import METRIC_KEYS
from auvsim.mission.outputs import RecordingTap, mission_metrics
from auvsim.mission.plan_record import PlanRecord
from auvsim.mission.records import (
    SENSING_MODES,
    TICK_S,
    DutyCycle,
    NoProgressBar,
    PlanLog,
    TickEvents,
)
from auvsim.mission.replanning import LEAD_IN_M, ReplanRule, plan_from_here
from auvsim.mission.steering import STEERING_MODES, AgentSteering, PlanSteering
from auvsim.mission.threats import EMERGENCY_MAX_S, LAND_FAILURE, ThreatMonitor, evasive_path
from auvsim.onboard.builder import Onboard, build_onboard
from auvsim.onboard.current_sensing import CurrentSensing
from auvsim.onboard.resense import ResenseTrigger
from auvsim.onboard.sensors import HADCP
from auvsim.vehicle.simulator import SimulationDiverged, Trajectory, VehicleSimulator
from auvsim.world.truth import RandomStreams, TruthWorld
from planner.forecast.maps import ForecastMaps
from planner.forecast.providers import current_estimate_field, predict_tracks
from planner.interfaces import PlanResult

__all__ = [
    "EMERGENCY_MAX_S",
    "METRIC_KEYS",
    "SENSING_MODES",
    "TICK_S",
    "Mission",
    "PlanLog",
    "TickEvents",
]


class Mission:
    """One run of the paper's strategy in the testbed. See the module docstring.

    ``run()`` is ``depart(); while not done: tick(); finish()``; the environments call the same
    three steps one at a time.

    Args:
        cfg: the composed config (``auvsim.config.schema.compose``); ``cfg.seed`` is the world's.
        world: the truth world for that seed.
        recorder: a Rerun recorder (``auvsim.recording``) or None; ``run_mission`` sets it.
        progress: a progress bar on the terminal.
        onboard: replaces the components built from ``cfg``
            (:func:`auvsim.onboard.builder.build_onboard`), e.g. a stub planner in a test.
        steering: who supplies the path (:data:`auvsim.mission.steering.STEERING_MODES`):
            ``"plan"`` (the guidance flies the plan) or ``"agent"`` (an agent's commands, the
            plan only a reference).
        planning: keep the configured planner's plan (departure, re-plan triggers, after
            emergencies, at the path end); False: no plan at all (an agent alone).
        sensing: :data:`SENSING_MODES`: ``"duty_cycle"`` (Sec. 4.1: before departure, before a
            re-plan and during an emergency) or ``"continuous"``.
    """

    def __init__(
        self,
        cfg: DictConfig,
        world: TruthWorld,
        recorder=None,
        progress: bool = False,
        onboard: Onboard | None = None,
        *,
        steering: str = "plan",
        planning: bool = True,
        sensing: str = "duty_cycle",
    ) -> None:
        if steering not in STEERING_MODES:
            raise ValueError(f"steering must be one of {STEERING_MODES}; got {steering!r}")
        if sensing not in SENSING_MODES:
            raise ValueError(f"sensing must be one of {SENSING_MODES}; got {sensing!r}")
        if steering == "plan" and not planning:
            raise ValueError("steering='plan' needs planning=True (nothing else supplies a path)")
        self.cfg = cfg
        self.world = world
        self.progress = progress
        self.planning, self.sensing = planning, sensing
        sc = cfg.scenario
        # Plain dataclass copy of the mission settings: the loop reads them every tick, and
        # OmegaConf attribute access costs microseconds each.
        self.ms = cast(MissionConfig, OmegaConf.to_object(cfg.mission))
        self.onboard = onboard if onboard is not None else build_onboard(cfg, world)
        # Issue 11: the H-ADCP's scan model, mean flow and sensed-water map; the re-sensing
        # trigger (unexplored water ahead, or an old plan) reads its coverage map.
        currents = self.onboard.currents
        if currents is None:  # a hand-built Onboard: the default around its H-ADCP
            streams = RandomStreams(int(cfg.seed), cfg.env_seed)
            currents = CurrentSensing(cfg, world, cast(HADCP, self.onboard.hadcp), streams)
        self.currents: CurrentSensing = currents
        self.resense = ResenseTrigger.from_config(cfg, float(cfg.scenario.sensors.hadcp.range_m))
        self.replan_mode = self.ms.replan.mode
        if self.replan_mode == "auto":
            self.replan_mode = "trigger" if sc.replanning else "none"
        ob = self.onboard
        self.replan_rule = ReplanRule(
            self.replan_mode, self.ms.replan, self.resense,
            ob.sonar.settings.range_m, ob.hadcp.settings.range_m,
        )  # fmt: skip
        self.start_xy = np.asarray(sc.start, float)
        self.goal = np.asarray(sc.goal, float)
        self.vehicle = self._vehicle_at_start(world, float(sc.speed_mps))
        self.steering = (PlanSteering if steering == "plan" else AgentSteering)(self.vehicle)
        self.threats = ThreatMonitor(
            world, float(self.ms.safety_distance_m), float(self.ms.emergency_penalty_s)
        )
        self.duty = DutyCycle()
        self.plans: list[PlanLog] = []
        self.trajectory: list[Trajectory] = []
        self.trajectory_all: Trajectory | None = None
        self.events: list[tuple[float, str]] = []
        self.metrics: dict = {}
        self.failure: str | None = None
        self.reached = False
        self.arrival_t_s = math.nan
        self.last_plan: PlanResult | None = None
        self.last_forecast: ForecastMaps | None = None
        self._last_plan_t = 0.0
        self._last_plan_expected_arrival = math.inf
        self._wall0 = time.perf_counter()
        self._bar: NoProgressBar = NoProgressBar()
        self._stall = safeguards.StallGuard()  # simulated time that stopped moving ends a run
        #: Wall time [s] spent per part of the loop (for benchmarks/bench_mission.py).
        self.timing = dict.fromkeys(
            ("physics_guidance", "sensing_tracking", "planning", "recording"), 0.0
        )
        self.tap = RecordingTap(recorder, self.timing)

    def _vehicle_at_start(self, world: TruthWorld, speed_mps: float) -> VehicleSimulator:
        """The hull at the start, heading for the goal, in the true current."""
        d = self.goal - self.start_xy
        return VehicleSimulator(
            world.current,
            self.start_xy,
            math.atan2(d[1], d[0]),
            t0_s=0.0,
            physics_dt_s=float(self.ms.physics_dt_s),
            control_dt_s=float(self.ms.control_dt_s),
            start_speed_mps=speed_mps,
        )

    @functools.cached_property
    def plan_record(self) -> PlanRecord:
        """plans.json: every plan and manoeuvre, what the run's figures draw."""
        return PlanRecord()

    @property
    def recorder(self):
        """The Rerun recorder (None: no recording); ``run_mission`` sets it after building."""
        return self.tap.recorder

    @recorder.setter
    def recorder(self, recorder) -> None:
        self.tap.recorder = recorder

    @contextlib.contextmanager
    def _timed(self, part: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timing[part] += time.perf_counter() - t0

    # ------------------------------------------------------------------ the loop
    @property
    def done(self) -> bool:
        """The goal is reached or the run has failed."""
        return self.reached or self.failure is not None

    @property
    def t_s(self) -> float:
        """Mission time since departure [s] (the vehicle's clock)."""
        return float(self.vehicle.t_s)

    def run(self) -> dict:
        """Paper Fig. 1: sense, forecast and plan; then each tick fly, check threats, sense,
        re-plan when due, until the goal, a failure or the time limit -> ``metrics``."""
        self.depart()
        try:
            while not self.done:
                self.tick()
        finally:
            self._bar.close()
        return self.finish()

    def depart(self) -> None:
        """Pre-departure sensing, then (when planning) the departure plan."""
        for _ in self.depart_steps():
            pass

    def depart_steps(self) -> Iterator[bool | None]:
        """:meth:`depart` in pieces of about a millisecond: yields True after each
        pre-departure sensing tick, None at a pause inside one (an H-ADCP tick's 36-bearing
        sweep is some 5 ms of work) and False once the sensing is over, before the departure
        (the plan), so a caller may spread the work (the vector env's waiting worker prepares
        its next episode with it, :mod:`auvsim.envs.vector`); exhausting it is
        :meth:`depart`."""
        self._wall0 = time.perf_counter()
        self.tap.setup(self.world.chart, self.start_xy, self.goal)
        yield from self._presense_steps()
        yield False
        self.steering.start()
        if self.planning:
            first = self._plan(0.0, "departure")
            if not first.feasible:
                self.failure = f"no feasible path at departure ({first.message})"
        self.tap.world(0.0, self.world, self.onboard, self.last_forecast, with_current=True)
        self._bar = self._progress_bar(enabled=self.failure is None)

    def tick(self) -> TickEvents:
        """One loop tick (``TICK_S``) -> what happened in it. In order: timeout; the hull flies;
        stall; leaving the region; land; obstacles (clearance, collisions, an emergency
        manoeuvre); arrival; the end of an emergency; sensing; re-planning."""
        ev = TickEvents()
        if self.done:
            return ev
        t_before = self.vehicle.t_s
        if t_before >= self.ms.max_time_s:
            return self._fail(ev, f"timeout after {self.ms.max_time_s:g} s")
        try:
            traj = self._fly_tick()
        except SimulationDiverged as exc:
            return self._fail(ev, f"divergence: {exc}")
        t = self.vehicle.t_s
        ev.elapsed_s = t - t_before
        stalled = self._stall.check(t)
        if stalled is not None:
            return self._fail(ev, stalled)
        self._bar.update(TICK_S)
        self.tap.tick(t, traj, self.world, self.onboard, self.last_forecast)
        self.steering.update(self.vehicle.position)
        if len(traj.t_s):  # outside the charted region: nothing there is known
            outside = safeguards.left_region(traj.x, traj.y, traj.t_s, self.world.chart.bounds)
            if outside is not None:
                return self._fail(ev, outside)
        if self.threats.hits_land(traj):  # also tracks the land clearance
            return self._fail(ev, LAND_FAILURE)
        self._avoid_obstacles(t, traj, ev)
        arrival_t = self._arrival_time(traj)
        if arrival_t is not None:
            self.reached = ev.reached_goal = True
            self.arrival_t_s = arrival_t
            ev.elapsed_s = arrival_t - t_before
            return ev
        if self.threats.emergency_ends(t):  # the obstacle is clear: re-plan from here
            ev.emergency_ended = True
            if self.planning:
                self.duty.replan_at(t, "after_emergency")
        if self.sensing == "continuous" or self.duty.awake(t):
            with self._timed("sensing_tracking"):
                self._sense(t, self.vehicle.position, self.vehicle.heading_rad)
        if self.planning:
            self._replan_if_due(t, ev)
        if not self.done and t >= self.ms.max_time_s:
            # Nothing happens before the next tick would notice, so ending now gives the same
            # metrics and an environment no empty last step.
            self._fail(ev, f"timeout after {self.ms.max_time_s:g} s")
        return ev

    def _fail(self, ev: TickEvents, reason: str) -> TickEvents:
        self.failure = ev.failure = reason
        return ev

    def finish(self) -> dict:
        """The flown trajectory and ``metrics`` of the run (``metrics.json``)."""
        self._bar.close()
        self.trajectory_all = Trajectory.concatenate(self.trajectory) if self.trajectory else None
        self.metrics = mission_metrics(
            self.cfg,
            plans=self.plans,
            trajectory=self.trajectory_all,
            threats=self.threats,
            energy_j=self.vehicle.energy_j,
            reached=self.reached,
            arrival_t_s=self.arrival_t_s,
            end_t_s=self.vehicle.t_s,
            failure=self.failure,
            wall_s=time.perf_counter() - self._wall0,
        )
        return self.metrics

    def _progress_bar(self, enabled: bool):
        if not (self.progress and enabled):
            return NoProgressBar()
        from tqdm import tqdm

        return tqdm(total=float(self.ms.max_time_s), unit="sim s", leave=False, mininterval=0.5)

    # ------------------------------------------------------------------ fly
    def _fly_tick(self) -> Trajectory:
        """One loop tick of the hull and its guidance in the true current -> the rows flown."""
        with self._timed("physics_guidance"):
            traj = self.vehicle.advance(TICK_S)
            if len(traj.t_s) == 0:  # path finished exactly: nothing flown this tick
                traj = self.vehicle.advance(TICK_S)
        self.trajectory.append(traj)
        return traj

    def _arrival_time(self, traj: Trajectory) -> float | None:
        """The time [s] of the first 10 Hz row inside the goal radius, or None."""
        if not len(traj.t_s):
            return None
        d_goal = np.hypot(traj.x - self.goal[0], traj.y - self.goal[1])
        inside = np.flatnonzero(d_goal <= self.ms.goal_radius_m)
        return float(traj.t_s[inside[0]]) if inside.size else None

    def command_path(self, path_xy: np.ndarray, speed_mps: float | None = None) -> None:
        """An agent's path (n, 2) [m] (``steering="agent"``); ignored during an emergency."""
        if not isinstance(self.steering, AgentSteering):
            raise RuntimeError("command_path needs steering='agent'")
        if not self.threats.in_emergency:
            self.steering.command(path_xy, speed_mps)

    # ------------------------------------------------------------------ threats
    def _avoid_obstacles(self, t_s: float, traj: Trajectory, ev: TickEvents) -> None:
        """Sec. 5.2: an obstacle within the safety distance -> fly an evasive manoeuvre."""
        collisions_before = self.threats.collisions
        k = self.threats.check(t_s, traj, self._event)
        ev.new_collisions = self.threats.collisions - collisions_before
        if k is None:
            return
        ev.new_manoeuvres = 1
        obstacle_xy = self.world.obstacle_states(t_s)[k, :2]
        evasive = evasive_path(
            self.world, self.vehicle.position, self.vehicle.heading_rad, obstacle_xy
        )
        self.steering.fly_evasive(evasive)
        self.plan_record.add_emergency(t_s, self.vehicle.position, k, evasive)
        self.duty.sensing_until_s = max(self.duty.sensing_until_s, self.threats.emergency_until_s)
        safety = self.threats.safety_distance_m
        self._event(t_s, f"emergency manoeuvre: obstacle {k} within {safety} m")

    # ------------------------------------------------------------------ sensing
    def _scan_obstacles(self, t_s: float, xy: np.ndarray, heading: float) -> None:
        sonar = self.onboard.sonar
        det = sonar.scan(xy, heading, self.world.obstacle_states(t_s)[:, :2])
        self.onboard.obstacle_tracker.step(
            t_s, det, in_view=lambda x: sonar.covers(xy, heading, x[:, :2])
        )

    def _sense(self, t_s: float, xy: np.ndarray, heading: float) -> None:
        """One tick of the sensors that are due (Sec. 3.2): scans go to the trackers."""
        ob = self.onboard
        if ob.sonar.due(t_s):
            self._scan_obstacles(t_s, xy, heading)
        if ob.hadcp.due(t_s):
            # The scan model (vortex parameters or fitted beam bins) and its covariances.
            z = self.currents.vortex_scan(t_s, xy, heading, ob.vortex_tracker.tracks)
            ob.vortex_tracker.step(
                t_s,
                z,
                in_view=lambda x: ob.hadcp.senses(xy, heading, x),
                measurement_covs=self.currents.last_measurement_covs,
            )

    def _presense(self) -> None:
        """Pre-departure sensing at the start (t < 0) for ``mission.presense_s``
        (:meth:`_presense_steps` run to the end)."""
        for _ in self._presense_steps():
            pass

    def _presense_steps(self) -> Iterator[bool | None]:
        """Pre-departure sensing at the start (t < 0) for ``mission.presense_s``, yielding
        True after each tick and None at the pauses inside an H-ADCP tick (after each piece
        of its sweep; each tick's work timed as ``sensing_tracking``, the pauses not).

        The vehicle holds station and turns its H-ADCP beam over ``presense_bearings``
        bearings during each H-ADCP period; the vortices seen on any bearing form that
        period's scan (one measurement per vortex), so every vortex within reach is measured
        every period and the Kalman estimates converge before departure (paper Sec. 5.1).
        """
        ob = self.onboard
        n_bear = max(1, int(self.cfg.scenario.sensors.hadcp.presense_bearings))
        heading0 = self.vehicle.heading_rad
        bearings = heading0 + 2.0 * math.pi * np.arange(n_bear) / n_bear
        xy = self.start_xy

        def seen(x):
            return np.any([ob.hadcp.senses(xy, b, x) for b in bearings], axis=0)

        t = -float(self.ms.presense_s)
        bar = safeguards.presense_progress(-t, self.progress)
        while t < 0.0:
            with self._timed("sensing_tracking"):
                if bar is not None:
                    bar.update(TICK_S)
                if ob.sonar.due(t):
                    self._scan_obstacles(t, xy, heading0)
                sweep = None
                if ob.hadcp.due(t):
                    # One row per vortex seen on any bearing (CurrentSensing.vortex_scan).
                    sweep = self.currents.vortex_scan_steps(
                        t, xy, bearings, ob.vortex_tracker.tracks
                    )
            if sweep is not None:  # the sweep in pieces, with a pause (None) after each
                scan = None
                while scan is None:
                    with self._timed("sensing_tracking"):
                        try:
                            next(sweep)
                        except StopIteration as done:
                            scan = done.value
                    yield None
                with self._timed("sensing_tracking"):
                    ob.vortex_tracker.step(
                        t, scan, seen, measurement_covs=self.currents.last_measurement_covs
                    )
            t += TICK_S
            yield True
        if bar is not None:
            bar.close()

    # ------------------------------------------------------------------ estimates
    def current_estimate(self, xy: np.ndarray) -> np.ndarray:
        """The onboard current estimate at points (P, 2) [m] -> (P, 2) [m/s].

        The field the forecast provider starts from at the present time
        (:func:`planner.forecast.providers.current_estimate_field`): the Lamb-Oseen field
        (Eq. 10) of the confirmed vortex tracks predicted to now, plus the background the
        vehicle knows or has estimated (prior, mean flow; :class:`CurrentSensing`).
        """
        t = self.t_s
        background = self.currents.forecast_background(t)
        field = current_estimate_field(self.onboard.vortex_tracker.tracks, t, background)
        return field.velocity(np.asarray(xy, dtype=float).reshape(-1, 2), t)

    def obstacle_estimates(self) -> tuple[np.ndarray, np.ndarray]:
        """Confirmed obstacle tracks predicted to now -> states (K, 4) [m, m/s], P (K, 4, 4)."""
        return predict_tracks(self.onboard.obstacle_tracker.tracks, self.t_s)

    # ------------------------------------------------------------------ re-planning
    def _replan_if_due(self, t_s: float, ev: TickEvents) -> None:
        """Schedule and run re-plans (Sec. 4.1, Eq. 35); a run left with no path fails.

        A due re-plan first wakes the sensors for ``replan.sensing_s`` and runs when that
        re-sensing is over; a finished path re-plans at once. None during an emergency.
        """
        if self.threats.in_emergency:
            return
        duty = self.duty
        if duty.replan_at_s is None:
            if self._replan_due(t_s):
                duty.sensing_until_s = t_s + float(self.ms.replan.sensing_s)
                duty.replan_at(duty.sensing_until_s, self.replan_mode)
            elif self.steering.done:
                duty.replan_at(t_s, "path_end")
        if duty.replan_at_s is None or t_s < duty.replan_at_s:
            return
        duty.replan_at_s = None
        result = self._plan(t_s, duty.reason)
        ev.plan_changed = result.feasible and not self.plans[-1].trigger.endswith(":kept")
        if result.feasible:
            return
        self._event(t_s, f"re-plan found no feasible path: {result.message}", "WARN")
        if not self.steering.has_path or self.steering.done:
            xy = self.vehicle.position
            self._fail(ev, f"no feasible path from ({xy[0]:.0f}, {xy[1]:.0f})")

    def _replan_due(self, t_s: float) -> bool:
        ob = self.onboard
        return self.replan_rule.due(
            t_s,
            n_replans=self.n_replans,
            last_plan_t_s=self._last_plan_t,
            expected_arrival_s=self._last_plan_expected_arrival,
            rest=self._remaining_path,
            xy=self.vehicle.position,
            obstacle_tracks=ob.obstacle_tracker.tracks,
            vortex_tracks=ob.vortex_tracker.tracks,
            coverage=self.currents.coverage,
        )

    @property
    def n_replans(self) -> int:
        return max(0, len(self.plans) - 1)

    def _remaining_path(self) -> np.ndarray | None:
        """The rest of the path being flown, from the vehicle's position -> (n, 2), or None."""
        return self.steering.rest(self.vehicle.position)

    def reference_points(self, lookahead_m: float) -> np.ndarray | None:
        """The plan's point at the hull's progress and ``lookahead_m`` further -> (2, 2) [m],
        or None without a plan."""
        return self.steering.reference_points(lookahead_m) if self.plans else None

    def _plan(self, t_s: float, trigger: str) -> PlanResult:
        """Forecast, then plan from here to the goal; the vehicle takes the path if feasible.

        In flight (:mod:`auvsim.mission.replanning`) the plan leaves along the current heading, is
        warm-started from the previous population (Eq. 34) and seeded with the rest of the
        current path, and that rest is kept when it is no slower, so a re-plan never does
        worse than carrying on.
        """
        ob = self.onboard
        v = self.vehicle
        in_flight = bool(self.plans)  # in flight: the path being flown seeds the search
        with self._timed("planning"):
            result, trigger, forecast = plan_from_here(
                ob, raw_chart=self.world.chart, goal_xy=self.goal, t_s=t_s, xy=v.position,
                trigger=trigger, last_plan=self.last_plan,
                heading_rad=v.heading_rad if in_flight else None,
                seed_control_points=self.steering.control_points(
                    LEAD_IN_M, int(self.cfg.planner.control_points)) if in_flight else None,
                rest=self._remaining_path(),
            )  # fmt: skip
        log = PlanLog(
            t_s, result.cpu_s, result.expected_time_s, trigger, result.feasible, result.path
        )
        self.plans.append(log)
        self.plan_record.add_plan(
            t_s, v.position, result, trigger, forecast,
            ob.vortex_tracker.tracks, ob.obstacle_tracker.tracks,
        )  # fmt: skip
        self.tap.plan(
            t_s,
            len(self.plans) - 1,
            result.path if result.feasible else None,
            trigger,
            result.expected_time_s,
            forecast,
            self.world.chart.bounds,
            log.cpu_s,
            vortex_tracks=ob.vortex_tracker.tracks,  # the forecast's 2-sigma circles
            obstacle_tracks=ob.obstacle_tracker.tracks,
            truth_obstacle_xy=self.world.obstacle_states(t_s)[:, :2],  # track names
        )
        if result.feasible:
            self._last_plan_expected_arrival = t_s + result.expected_time_s
            self.last_plan = result
            self.last_forecast = forecast
            self._last_plan_t = t_s
            if not trigger.endswith(":kept"):
                self.steering.fly_plan(result.path)
        return result

    def _event(self, t_s: float, text: str, level: str = "INFO") -> None:
        self.events.append((t_s, text))
        self.tap.event(t_s, text, level)
