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
6. the goal is reached within ``mission.goal_radius_m``; or the run fails with a reason.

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
import csv
import json
import math
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from auvsim import safeguards
from auvsim.current_sensing import CurrentSensing
from auvsim.metrics import METRIC_KEYS
from auvsim.planner_config import planner_settings
from auvsim.resense import ResenseTrigger
from auvsim.sensors import HADCP, HADCPSettings, Sonar, SonarSettings
from auvsim.vehicle import SimulationDiverged, Trajectory, VehicleSimulator
from auvsim.world import RandomStreams, TruthWorld
from planner.chart import Chart
from planner.environment import ForecastMaps
from planner.evaluate import path_travel_times
from planner.forecast import (
    ForecastSettings,
    kalman_forecast,
    oracle_forecast,
    replan_trigger,
    static_snapshot,
)
from planner.planners import PlanResult, canonical_planner, plan_path
from planner.tracking import ObstacleTracker, TrackerSettings, VortexTracker

__all__ = ["METRIC_KEYS", "Mission", "run_and_report", "run_from_overrides", "run_mission"]

TICK_S = 1.0
RECORD_WORLD_S = 5  # the recording logs truth and estimates every 5 s ...
RECORD_CURRENT_S = 50  # ... and the true current field every 50 s (one map interval)
EMERGENCY_MAX_S = 30.0  # longest evasive run; the sensors work throughout it
LEAD_IN_M = 15.0  # a re-plan's fixed first control point, this far ahead on the heading
#: Which forecast each planner plans against by default (planner.forecast=auto).
FORECAST_OF = {"ocip": "static", "scp": "static", "fcp": "kalman"}
TRAJECTORY_COLUMNS = (
    "t_s",
    "x",
    "y",
    "psi",
    "u",
    "v",
    "r",
    "vg_x",
    "vg_y",
    "current_x",
    "current_y",
    "cross_track_m",
    "energy_j",
    "rpm",
    "rudder_rad",
)


@dataclass
class PlanLog:
    t_s: float
    cpu_s: float
    expected_time_s: float
    trigger: str
    feasible: bool
    path: np.ndarray = field(repr=False)


def _inflate(chart: Chart, margin_m: float) -> Chart:
    """The chart with land grown so that its water is at least ``margin_m`` from land.

    (The earlier test ``clearance(centre) > margin`` on centre distances removed no cell at
    all for a margin below the cell size: with 5 m cells the 3 m margin did nothing, and
    paths near the optimum grazed cages.)
    """
    return chart.with_margin(margin_m)


class Mission:
    """One run of the paper's strategy in the testbed. See the module docstring."""

    def __init__(self, cfg, world: TruthWorld, recorder=None, progress: bool = False) -> None:
        self.cfg = cfg
        self.world = world
        self.recorder = recorder
        self.progress = progress
        sc, pl, ms = cfg.scenario, cfg.planner, cfg.mission
        # Plain dataclass copy of the mission settings: the loop reads them every tick, and
        # OmegaConf attribute access costs microseconds each.
        self.ms = OmegaConf.to_object(ms)
        streams = RandomStreams(int(cfg.seed), cfg.env_seed)
        self.mode = canonical_planner(pl.name)
        # The config's sensor sections carry the sensors' own settings by name.
        son, had = sc.sensors.sonar, sc.sensors.hadcp
        self.sonar = Sonar(SonarSettings(**OmegaConf.to_container(son)), streams.generator("sonar"))
        hadcp_kw = OmegaConf.to_container(had)
        hadcp_kw.pop("presense_bearings")  # the mission's, not the sensor's
        self.hadcp = HADCP(HADCPSettings(**hadcp_kw), streams.generator("hadcp"))
        # Issue 11: mean flow, beam model and sensed-water map (auvsim/current_sensing.py).
        self.currents = CurrentSensing(cfg, world, self.hadcp, streams)
        self.resense = ResenseTrigger.from_config(cfg, float(had.range_m))
        # The trackers' models match the truth's (Eq. 7 intensities) and the sensors' noise.
        self.obstacle_tracker = ObstacleTracker(
            TrackerSettings(
                q=float(sc.obstacles.q),
                measurement_std=(float(son.sigma_m), float(son.sigma_m)),
                p_detect=float(son.p_detect),
                clutter_density=max(self.sonar.settings.clutter_density, 1e-12),
            )
        )
        self.vortex_tracker = VortexTracker(
            replace(
                TrackerSettings.vortices(),
                q=float(sc.current.q_centre),
                random_walk_q=(float(sc.current.q_gamma), float(sc.current.q_delta)),
                measurement_std=tuple(
                    math.sqrt(max(v, 1e-12))
                    for v in (had.centre_var_m2, had.centre_var_m2, had.gamma_var, had.delta_var)
                ),
            )
        )
        self.forecast_settings = ForecastSettings(
            interval_s=float(pl.interval_s),
            n_maps=int(pl.n_maps),
            eta=float(pl.eta),
            radius_method=str(pl.radius_method),
            safety_margin_m=float(pl.safety_margin_m),
            obstacle_radius_m=_typical_obstacle_radius(sc),
            max_uncertainty_radius_m=float(pl.max_uncertainty_radius_m),
        )
        self.forecast_kind = pl.forecast if pl.forecast != "auto" else FORECAST_OF[self.mode]
        self.planner_settings = planner_settings(pl, float(sc.speed_mps))
        self.planner_rng = streams.generator("planner")
        self.planning_chart = _inflate(world.chart, float(pl.safety_margin_m))
        self.replan_mode = ms.replan.mode
        if self.replan_mode == "auto":
            self.replan_mode = "trigger" if sc.replanning else "none"

        start = np.asarray(sc.start, float)
        goal = np.asarray(sc.goal, float)
        heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
        self.vehicle = VehicleSimulator(
            world.current,
            start,
            heading,
            t0_s=0.0,
            physics_dt_s=float(ms.physics_dt_s),
            control_dt_s=float(ms.control_dt_s),
            start_speed_mps=float(sc.speed_mps),
        )
        self.start, self.goal = start, goal
        self.plans: list[PlanLog] = []
        self.trajectory: list[Trajectory] = []
        self.events: list[tuple[float, str]] = []
        self._last_plan: PlanResult | None = None
        self._last_forecast: ForecastMaps | None = None
        self._last_plan_t = 0.0
        self._last_plan_expected_arrival = math.inf
        self._current_path: np.ndarray | None = None
        #: Wall time [s] spent per part of the loop (for benchmarks/bench_mission.py).
        self.timing = dict.fromkeys(
            ("physics_guidance", "sensing_tracking", "planning", "recording"), 0.0
        )

    @contextlib.contextmanager
    def _timed(self, part: str):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timing[part] += time.perf_counter() - t0

    # ------------------------------------------------------------------ sensing
    def _sense(self, t_s: float, xy: np.ndarray, heading: float) -> None:
        """One tick of the sensors that are due (Sec. 3.2): scans go to the trackers."""
        w = self.world
        if self.sonar.due(t_s):
            det = self.sonar.scan(xy, heading, w.obstacle_states(t_s)[:, :2])
            self.obstacle_tracker.step(
                t_s, det, in_view=lambda x: self.sonar.covers(xy, heading, x[:, :2])
            )
        if self.hadcp.due(t_s):
            z = self.currents.vortex_scan(t_s, xy, heading, self.vortex_tracker.tracks)
            self.vortex_tracker.step(
                t_s,
                z,
                in_view=lambda x: self.hadcp.senses(xy, heading, x),
                measurement_covs=self.currents.last_measurement_covs,
            )

    def _presense(self) -> None:
        """Pre-departure sensing at the start (t < 0) for ``mission.presense_s``.

        The vehicle holds station and turns its H-ADCP beam over ``presense_bearings``
        bearings during each H-ADCP period; the vortices seen on any bearing form that
        period's scan (one measurement per vortex), so every vortex within reach is measured
        every period and the Kalman estimates converge before departure (paper Sec. 5.1).
        """
        n_bear = max(1, int(self.cfg.scenario.sensors.hadcp.presense_bearings))
        heading0 = self.vehicle.heading_rad
        bearings = heading0 + 2.0 * math.pi * np.arange(n_bear) / n_bear
        xy = self.start
        t = -float(self.cfg.mission.presense_s)
        bar = safeguards.presense_progress(-t, self.progress)
        while t < 0.0:
            if bar is not None:
                bar.update(TICK_S)
            if self.sonar.due(t):
                det = self.sonar.scan(xy, heading0, self.world.obstacle_states(t)[:, :2])
                self.obstacle_tracker.step(
                    t, det, in_view=lambda x: self.sonar.covers(xy, heading0, x[:, :2])
                )
            if self.hadcp.due(t):
                scan = self.currents.vortex_scan(t, xy, bearings, self.vortex_tracker.tracks)

                def seen(x, xy=xy):
                    return np.any([self.hadcp.senses(xy, b, x) for b in bearings], axis=0)

                self.vortex_tracker.step(
                    t, scan, in_view=seen, measurement_covs=self.currents.last_measurement_covs
                )
            t += TICK_S
        if bar is not None:
            bar.close()

    # ------------------------------------------------------------------ planning
    def _forecast(self, t_s: float) -> ForecastMaps:
        """The forecast maps this planner plans against (``planner.forecast``)."""
        tracks_o = self.obstacle_tracker.tracks
        tracks_v = self.vortex_tracker.tracks
        bg = self.currents.forecast_background(t_s, frozen=self.forecast_kind == "static")
        if self.forecast_kind == "kalman":
            return kalman_forecast(tracks_o, tracks_v, t_s, self.forecast_settings, background=bg)
        if self.forecast_kind == "static":
            return static_snapshot(tracks_o, tracks_v, t_s, self.forecast_settings, background=bg)
        # oracle: the truth (ablations: what a perfect forecast would give)
        return oracle_forecast(
            self.world.current,
            self.world.obstacle_states,
            self.world.obstacle_radii,
            t_s,
            self.forecast_settings,
        )

    def _remaining_path(self) -> np.ndarray | None:
        """The rest of the path being flown, from the vehicle's position -> (n, 2), or None."""
        path = self._current_path
        if path is None or len(path) < 2:
            return None
        seg = np.hypot(*np.diff(path, axis=0).T)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        s0 = min(self.vehicle.progress_m, s[-1])
        if s[-1] - s0 < 1.0:
            return None
        q = np.concatenate(([s0], s[s > s0]))
        rest = np.column_stack((np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1])))
        rest[0] = self.vehicle.position
        return rest

    def _remaining_control_points(self, skip_m: float) -> np.ndarray | None:
        """r points spread along the rest of the path being flown (a re-plan's seed)."""
        path = self._current_path
        if path is None or len(path) < 2:
            return None
        seg = np.hypot(*np.diff(path, axis=0).T)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        s0 = min(self.vehicle.progress_m + skip_m, s[-1])
        r = int(self.cfg.planner.control_points)
        q = s0 + (s[-1] - s0) * np.arange(1, r + 1) / (r + 1)
        return np.stack((np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1])), -1)[None]

    def _plan(self, t_s: float, trigger: str) -> PlanResult:
        """Forecast, then DE from here to the goal; the vehicle takes the path if feasible.

        A re-plan leaves along the current heading (a fixed control point ``LEAD_IN_M``
        ahead: the hull cannot turn on the spot, and the turning-radius check then covers the
        turn from the current heading), is warm-started from the previous population (Eq. 34)
        and is also seeded with the rest of the current path, so it never does worse than
        carrying on.
        """
        xy = self.vehicle.position
        with self._timed("planning"):
            forecast = self._forecast(t_s)
        chart = self.planning_chart
        if not bool(chart.is_free(xy)):  # inside the margin (after a manoeuvre): raw chart
            chart = self.world.chart
        heading = None
        seed = None
        if self.plans:  # in flight: leave along the current heading, seed with the rest
            heading = self.vehicle.heading_rad
            seed = self._remaining_control_points(LEAD_IN_M)
        warm = None
        if self._last_plan is not None and self._last_plan.population is not None:
            warm = (self._last_plan.population, self._last_plan.costs)
        with self._timed("planning"):
            result = self._plan_path(xy, t_s, forecast, chart, warm, seed, heading)
        expected = result.expected_time_s
        path = result.path
        if self.plans and self._current_path is not None:
            # Keep the current path when, on the new forecast, carrying on is at least as good:
            # the re-plan is then the better of {the DE path, carrying on}.
            rest = self._remaining_path()
            # Only a planned path (one that ends at the goal) can be kept, not an evasive one.
            if rest is not None and np.hypot(*(rest[-1] - self.goal)) < 1e-6:
                with self._timed("planning"):
                    t_rest = float(
                        path_travel_times(
                            rest[None], t_s, forecast, chart, self.planner_settings.evaluator
                        )[0]
                    )
                if math.isfinite(t_rest) and t_rest <= expected:
                    result = replace(result, feasible=True, expected_time_s=t_rest, path=rest)
                    expected, path, trigger = t_rest, rest, f"{trigger}:kept"
        log = PlanLog(t_s, result.cpu_s, expected, trigger, result.feasible, path)
        self.plans.append(log)
        if self.recorder is not None:
            self._record_plan(t_s, path if result.feasible else None, trigger, expected, forecast)
        if result.feasible:
            self._last_plan_expected_arrival = t_s + expected
            self._last_plan = result
            self._last_forecast = forecast
            self._last_plan_t = t_s
            if not trigger.endswith(":kept"):
                self._current_path = path
                self.vehicle.set_path(path)
        return result

    def _plan_path(self, start, t_plan, forecast, chart, warm, seed, heading) -> PlanResult:
        return plan_path(
            start,
            self.goal,
            t_plan,
            forecast,
            chart,
            self.world.chart.bounds,
            self.planner_settings,
            self.planner_rng,
            warm_start=warm,
            ignore_current=self.mode == "ocip",
            seed_control_points=seed,
            start_heading_rad=heading,
            lead_in_m=LEAD_IN_M,
        )

    def _record_plan(self, t_s, path, trigger, expected, forecast) -> None:
        with self._timed("recording"):
            i = len(self.plans) - 1
            self.recorder.log_plan(t_s, i, path, trigger, expected)
            self.recorder.log_forecast(
                i,
                forecast,
                self.world.chart.bounds,
                vortex_tracks=self.vortex_tracker.tracks,  # the forecast's 2-sigma circles
                obstacle_tracks=self.obstacle_tracker.tracks,
                truth_obstacle_xy=self.world.obstacle_states(t_s)[:, :2],  # track names
            )
            self.recorder.log_planning_time(t_s, self.plans[-1].cpu_s)

    def _replan_due(self, t_s: float) -> bool:
        rp = self.ms.replan
        if self.replan_mode == "none" or self.n_replans >= rp.max_replans:
            return False
        if self._last_plan_expected_arrival - t_s < rp.min_remaining_s:
            return False  # nearly there: a re-plan cannot gain, and a late turn can lose much
        if self.replan_mode == "interval":
            return t_s - self._last_plan_t >= rp.interval_s
        if self.resense.due(  # issue 11: unexplored water ahead, or an old plan
            t_s, self._last_plan_t, self._remaining_path(), self.currents.coverage
        ):
            return True
        # trigger: trace of the predicted covariance of any track exceeds S (Eq. 35)
        return self._trace_trigger(t_s, float(rp.trigger_trace_m2))

    def _trace_trigger(self, t_s: float, threshold: float) -> bool:
        """Eq. 35 on the tracks that re-sensing can correct.

        trace P(t|k) of the position block of each confirmed track, predicted to now, is
        compared with S. Only tracks whose predicted position lies within the sensor's range
        of the vehicle count: re-sensing cannot shrink the covariance of a target out of
        reach, so triggering on it would re-plan every sensing period without new
        information.
        """
        xy = self.vehicle.position
        for tracks, reach in (
            (self.obstacle_tracker.tracks, float(self.sonar.settings.range_m)),
            (self.vortex_tracker.tracks, float(self.hadcp.settings.range_m)),
        ):
            if not tracks:
                continue
            near = [tr for tr in tracks if np.hypot(*(tr.position - xy)) <= reach]
            if near and replan_trigger(near, t_s, threshold):
                return True
        return False

    @property
    def n_replans(self) -> int:
        return max(0, len(self.plans) - 1)

    # ------------------------------------------------------------------ threats
    def _obstacle_clearance(self, traj: Trajectory) -> np.ndarray:
        """(n, K) clearance of the trajectory rows to each obstacle surface [m]."""
        w = self.world
        if w.n_obstacles == 0 or len(traj.t_s) == 0:
            return np.full((len(traj.t_s), 0), np.inf)
        obs = w.obstacle_states_many(traj.t_s)[..., :2]  # (n, K, 2)
        xy = np.stack((traj.x, traj.y), axis=-1)[:, None, :]
        return np.linalg.norm(obs - xy, axis=-1) - w.obstacle_radii[None, :]

    def _evasive_path(self, t_s: float, k: int) -> np.ndarray:
        """A short evasive path away from obstacle ``k`` (brake-and-yaw manoeuvre)."""
        xy = self.vehicle.position
        obs = self.world.obstacle_states(t_s)[k]
        away = xy - obs[:2]
        away /= max(np.linalg.norm(away), 1e-6)
        head = np.array([math.cos(self.vehicle.heading_rad), math.sin(self.vehicle.heading_rad)])
        # Turn to the side that opens the distance fastest, keeping way on (a 15 m radius hull
        # cannot reverse): blend of "away" and the current heading.
        d = away + 0.5 * head
        d /= max(np.linalg.norm(d), 1e-6)
        pts = xy[None, :] + np.linspace(0.0, 40.0, 9)[:, None] * d[None, :]
        if not bool(self.world.chart.path_free(pts)):
            side = np.array([-head[1], head[0]]) * np.sign(np.cross(head, away) or 1.0)
            pts = xy[None, :] + np.linspace(0.0, 40.0, 9)[:, None] * side[None, :]
        return pts

    # ------------------------------------------------------------------ main loop
    def run(self) -> dict:
        cfg, ms = self.cfg, self.ms
        wall0 = time.perf_counter()
        failure: str | None = None
        reached = False
        arrival_t = math.nan
        penalty = 0.0
        collisions = 0
        manoeuvres = 0
        in_contact: set[int] = set()
        cooldown: set[int] = set()
        emergency_until = -1.0
        emergency_obstacle = -1
        sensing_until = -np.inf
        replan_at: float | None = None
        replan_trigger_name = ""
        min_obs = np.inf
        min_land = np.inf
        safety = float(ms.safety_distance_m)
        rec = self.recorder
        if rec is not None:
            with self._timed("recording"):
                rec.log_setup(self.world.chart, self.start, self.goal)

        with self._timed("sensing_tracking"):
            self._presense()
        first = self._plan(0.0, "departure")
        if rec is not None:
            self._record_world(0.0, with_current=True)
        if not first.feasible:
            failure = f"no feasible path at departure ({first.message})"
        t = 0.0
        bar = None
        if self.progress and failure is None:
            from tqdm import tqdm

            bar = tqdm(total=float(ms.max_time_s), unit="sim s", leave=False, mininterval=0.5)
        stall = safeguards.StallGuard()
        try:
            while failure is None:
                if t >= ms.max_time_s:
                    failure = f"timeout after {ms.max_time_s:g} s"
                    break
                with self._timed("physics_guidance"):
                    traj = self.vehicle.advance(TICK_S)
                    if len(traj.t_s) == 0:  # path finished exactly: nothing flown this tick
                        traj = self.vehicle.advance(TICK_S)
                self.trajectory.append(traj)
                t = self.vehicle.t_s
                failure = stall.check(t)
                if failure is not None:
                    break
                if bar is not None:
                    bar.update(TICK_S)
                xy = self.vehicle.position
                if rec is not None and round(t) % RECORD_WORLD_S == 0:
                    self._record_world(t, with_current=round(t) % RECORD_CURRENT_S == 0)
                if rec is not None and len(traj.t_s):
                    t_rec = time.perf_counter()
                    speed = np.hypot(traj.vg[:, 0], traj.vg[:, 1])
                    rec.log_vehicle(
                        traj.t_s,
                        np.stack((traj.x, traj.y), -1),
                        traj.psi,
                        speed,
                        traj.cross_track_m,
                        traj.energy_j,
                    )
                    self.timing["recording"] += time.perf_counter() - t_rec
                # Land: clearance along the tick's rows; a land cell under the hull ends the run.
                if len(traj.t_s):
                    failure = safeguards.left_region(
                        traj.x, traj.y, traj.t_s, self.world.chart.bounds
                    )
                    if failure is not None:
                        break
                    rows = np.stack((traj.x, traj.y), -1)
                    if not bool(np.all(self.world.chart.is_free(rows))):
                        failure = "collision with land or a no-go area"
                        break
                    min_land = min(min_land, float(self.world.chart.clearance(rows).min()))
                # Obstacles: clearance, collisions (per contact), threats (Sec. 5.2).
                clear = self._obstacle_clearance(traj)
                if clear.size:
                    min_obs = min(min_obs, float(clear.min()))
                    worst = clear.min(axis=0)
                    for k in np.flatnonzero(worst < 0.0):
                        if k not in in_contact:
                            collisions += 1
                            in_contact.add(int(k))
                            self._event(t, f"collision with obstacle {k}", "WARN")
                    in_contact &= set(np.flatnonzero(worst < 0.0).tolist())
                    cooldown -= set(np.flatnonzero(worst > safety + 10.0).tolist())
                    if safety > 0 and emergency_until < t:
                        threats = [
                            int(k) for k in np.flatnonzero(worst <= safety) if k not in cooldown
                        ]
                        if threats:
                            k = threats[int(np.argmin(worst[threats]))]
                            manoeuvres += 1
                            penalty += float(ms.emergency_penalty_s)
                            cooldown.add(k)
                            emergency_obstacle = k
                            emergency_until = t + EMERGENCY_MAX_S
                            evasive = self._evasive_path(t, k)
                            self._current_path = evasive
                            self.vehicle.set_path(evasive)
                            sensing_until = max(sensing_until, emergency_until)
                            self._event(t, f"emergency manoeuvre: obstacle {k} within {safety} m")
                if len(traj.t_s):
                    d_goal = np.hypot(traj.x - self.goal[0], traj.y - self.goal[1])
                    inside = np.flatnonzero(d_goal <= ms.goal_radius_m)
                    if inside.size:  # arrival: the first 10 Hz row inside the goal radius
                        reached = True
                        arrival_t = float(traj.t_s[inside[0]])
                        break
                # The emergency ends when the obstacle is clear again: re-plan from here.
                if emergency_obstacle >= 0:
                    far = clear.size == 0 or clear[-1, emergency_obstacle] > safety + 10.0
                    if far or t >= emergency_until:
                        emergency_obstacle = -1
                        emergency_until = t
                        replan_at, replan_trigger_name = t, "after_emergency"
                # Sensing duty cycle: scans only while the sensors are awake.
                if t <= sensing_until:
                    with self._timed("sensing_tracking"):
                        self._sense(t, xy, self.vehicle.heading_rad)
                if replan_at is None and emergency_obstacle < 0:
                    if self._replan_due(t):
                        sensing_until = t + float(ms.replan.sensing_s)
                        replan_at = sensing_until
                        replan_trigger_name = self.replan_mode
                    elif self.vehicle.path_done:
                        replan_at, replan_trigger_name = t, "path_end"
                if replan_at is not None and t >= replan_at and emergency_obstacle < 0:
                    replan_at = None
                    result = self._plan(t, replan_trigger_name)
                    if not result.feasible:
                        self._event(t, f"re-plan found no feasible path: {result.message}", "WARN")
                        if self.vehicle.path_done:
                            failure = f"no feasible path from ({xy[0]:.0f}, {xy[1]:.0f})"
        except SimulationDiverged as exc:
            failure = f"divergence: {exc}"
        finally:
            if bar is not None:
                bar.close()

        traj_all = Trajectory.concatenate(self.trajectory) if self.trajectory else None
        last = self.plans[-1] if self.plans else None
        feasible_plans = [p for p in self.plans if p.feasible]
        latest = feasible_plans[-1] if feasible_plans else last
        expected = (latest.t_s + latest.expected_time_s) if latest is not None else math.inf
        path_len = 0.0
        if traj_all is not None and len(traj_all.t_s) > 1:
            path_len = float(np.hypot(np.diff(traj_all.x), np.diff(traj_all.y)).sum())
        sim_time = arrival_t if reached else float(self.vehicle.t_s)
        metrics = {
            "scenario": str(cfg.scenario.name),
            "planner": str(cfg.planner.name),
            "seed": int(cfg.seed),
            "reached_goal": bool(reached),
            "failure": failure,
            "expected_time_s": _finite_or_none(expected),
            "execution_time_s": sim_time + penalty,
            "sim_time_s": sim_time,
            "penalty_time_s": penalty,
            "energy_j": float(self.vehicle.energy_j),
            "path_length_m": path_len,
            "min_obstacle_clearance_m": _finite_or_none(min_obs),
            "min_land_clearance_m": _finite_or_none(min_land),
            "collisions": collisions,
            "emergency_maneuvers": manoeuvres,
            "replans": self.n_replans,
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
            "wall_s": time.perf_counter() - wall0,
            "sim_steps": int(round(sim_time / float(ms.physics_dt_s))),
        }
        self.metrics = metrics
        self.trajectory_all = traj_all
        return metrics

    def _record_world(self, t_s: float, with_current: bool) -> None:
        """Truth and estimates for the recording: vortices, obstacles, tracks, no-fly disks."""
        rec, w = self.recorder, self.world
        with self._timed("recording"):
            if with_current:
                rec.log_current(t_s, w.current, w.chart.bounds)
            vt = self.vortex_tracker.tracks
            rec.log_vortices(
                t_s,
                w.vortex_states(t_s),
                np.array([tr.position for tr in vt]).reshape(-1, 2),
                np.array([tr.position_cov for tr in vt]).reshape(-1, 2, 2),
            )
            ot = self.obstacle_tracker.tracks
            if self._last_forecast is not None:
                centres, radii = self._last_forecast.no_fly_at(t_s)
            else:
                centres, radii = np.zeros((0, 2)), np.zeros(0)
            rec.log_obstacles(
                t_s,
                w.obstacle_states(t_s),
                w.obstacle_radii,
                np.array([tr.id for tr in ot], dtype=int),
                np.array([tr.position for tr in ot]).reshape(-1, 2),
                np.array([tr.position_cov for tr in ot]).reshape(-1, 2, 2),
                centres,
                radii,
            )

    def _event(self, t_s: float, text: str, level: str = "INFO") -> None:
        self.events.append((t_s, text))
        if self.recorder is not None:
            self.recorder.log_event(t_s, text, level)


def _typical_obstacle_radius(sc) -> float:
    """The obstacle radius the planner assumes (the sonar measures positions, not sizes)."""
    if sc.obstacles.explicit:
        return float(max(o.radius for o in sc.obstacles.explicit))
    return float(sc.obstacles.random.radius_m)


def _finite_or_none(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


# ---------------------------------------------------------------------- files
def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def write_trajectory_csv(traj: Trajectory | None, path: Path) -> None:
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(TRAJECTORY_COLUMNS)
    if traj is not None:
        cols = [
            traj.t_s,
            traj.x,
            traj.y,
            traj.psi,
            traj.u,
            traj.v,
            traj.r,
            traj.vg[:, 0],
            traj.vg[:, 1],
            traj.current[:, 0],
            traj.current[:, 1],
            traj.cross_track_m,
            traj.energy_j,
            traj.rpm,
            traj.rudder_rad,
        ]
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.6f}" for v in row])
    _atomic_write(path, buf.getvalue())


def run_mission(
    cfg,
    world: TruthWorld,
    run_dir: Path | None = None,
    progress: bool = False,
    mission: Mission | None = None,
):
    """Fly one mission; with ``run_dir`` write metrics.json, trajectory.csv, recording.rrd.

    Returns the :class:`Mission` (``.metrics``, ``.trajectory_all``, ``.plans``). A failure inside
    the run is recorded in ``metrics["failure"]``; files written so far are never lost. The CLI
    passes a ``mission`` it built before writing anything (a setup error is then bad input).
    On SIGINT/SIGTERM (``KeyboardInterrupt``) the files are written with failure
    ``interrupted`` and the interruption is re-raised.
    """
    if mission is None:
        mission = Mission(cfg, world, recorder=None, progress=progress)
    recorder = None
    stop: BaseException | None = None  # an internal error, or SIGINT/SIGTERM
    compile_s = None
    run_dir = None if run_dir is None else Path(run_dir)
    try:  # from here on, whatever stops the run, its files are written
        from auvsim.warmup import warm_up

        compile_s = warm_up()  # numba kernels compiled or loaded before any timed part
        if run_dir is not None:
            run_dir.mkdir(parents=True, exist_ok=True)
            if cfg.mission.record or cfg.get("viewer", False):
                from auvsim.recording import MissionRecorder

                recorder = MissionRecorder(
                    run_dir / "recording.rrd" if cfg.mission.record else None,
                    recording_name=f"auvsim {cfg.scenario.name} {cfg.planner.name} seed {cfg.seed}",
                    spawn_viewer=bool(cfg.get("viewer", False)),
                )
        mission.recorder = recorder
        mission.run()
    except (Exception, KeyboardInterrupt) as exc:  # record, never lose what was flown
        stop = exc
    with safeguards.signals_deferred():
        if stop is not None:
            safeguards.record_stop(mission, stop)
        if recorder is not None:
            recorder.close()
        mission.metrics["compile_s"] = compile_s
        if run_dir is not None:
            write_trajectory_csv(mission.trajectory_all, run_dir / "trajectory.csv")
            _atomic_write(run_dir / "metrics.json", json.dumps(mission.metrics, indent=2) + "\n")
    if isinstance(stop, KeyboardInterrupt):
        raise stop
    return mission


def summary_table(m: dict) -> str:
    def f(x, fmt="{:.1f}"):
        return "-" if x is None else fmt.format(x)

    rows = [
        ("reached goal", "yes" if m["reached_goal"] else f"no ({m['failure']})"),
        ("expected time", f(m["expected_time_s"]) + " s"),
        ("executed time", f(m["execution_time_s"]) + f" s (penalty {m['penalty_time_s']:.0f} s)"),
        ("energy", f(m["energy_j"] / 1000.0, "{:.2f}") + " kJ"),
        ("path length", f(m["path_length_m"]) + " m"),
        ("re-plans", str(m["replans"])),
        ("manoeuvres", f"{m['emergency_maneuvers']} (collisions {m['collisions']})"),
        ("planning CPU", f(m["planning_cpu_s"], "{:.2f}") + " s"),
        ("wall time", f(m["wall_s"], "{:.1f}") + " s"),
        ("compile", f(m.get("compile_s"), "{:.1f}") + " s (numba, before the mission)"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


def run_and_report(cfg, world: TruthWorld, run_dir: Path) -> int:
    """The CLI's end: fly, write the files, print the summary table and where the files are."""
    mission = run_mission(cfg, world, run_dir, progress=not cfg.quiet)
    m = mission.metrics
    if not cfg.quiet:
        print(summary_table(m))
        print(f"run directory: {run_dir}")
        for name in ("config.yaml", "metrics.json", "trajectory.csv", "recording.rrd"):
            if (run_dir / name).exists():
                print(f"  {name}")
        if (run_dir / "recording.rrd").exists():
            print(f"view the recording: rerun {run_dir / 'recording.rrd'}")
    return 0


def run_from_overrides(overrides: list[str], run_dir: Path | None = None) -> dict:
    """Run one mission from Hydra-style overrides (the experiments' entry point) -> metrics."""
    from auvsim.run import prepare, write_config

    over = list(overrides)
    if run_dir is None and not any(o.startswith("mission.record=") for o in over):
        over.append("mission.record=false")
    cfg, world, default_dir = prepare(over)
    if run_dir is not None:
        write_config(cfg, Path(run_dir))
    mission = run_mission(cfg, world, run_dir)
    return mission.metrics
