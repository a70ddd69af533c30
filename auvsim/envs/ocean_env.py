"""``auvsim/*-v0``: the testbed's missions as a Gymnasium environment.

One episode is one mission of :mod:`auvsim.mission.loop`: the same seeded truth world
(:class:`auvsim.world.truth.TruthWorld`), MuJoCo hull, course-LOS guidance, sonar + H-ADCP and
PMHT/Kalman trackers, stepped one decision period (``decision_period_s``, default 5 s) at a
time. Inside a step the mission's 1-s tick runs (:class:`auvsim.envs.loop.SteppedMission`).

Action (``action=``):

* ``"course"``: ``Box([-π], [π])``, the commanded course over ground χ [rad, ENU, counter-
  clockwise from east]; the hull follows the straight line from its position along χ;
* ``"course_speed"``: ``Box([-π, v_min], [π, v_max])``, course [rad] and water speed [m/s];
* ``"waypoint"``: ``Box(-R, R, (2,))``, a waypoint offset (east, north) [m] from the hull;
  it flies the line through the waypoint and on along it;
* ``"line"``: ``Box(-R, R, (2, 2))``, two offsets a, b [m]: it flies the line from a through b
  and on (course LOS measures the cross-track error to that line). Fed ``obs["plan"]`` it
  follows the reference plan as the mission's guidance does.

During an emergency manoeuvre (an obstacle within ``mission.safety_distance_m``) the
evasive manoeuvre overrides the action, as in the mission.

Observation (a ``Dict``; float32; ENU axes; relative vectors point from the hull):

========================  ===========  ==================================================
key                       shape        meaning [unit]
========================  ===========  ==================================================
``pose``                  (3,)         x, y [m], heading ψ [rad, (-π, π]]
``velocity``              (3,)         velocity over ground east, north [m/s], yaw rate [rad/s]
``goal``                  (2,)         goal - position [m]
``current``               (2,)         onboard current estimate at the hull [m/s]
``current_grid``          (G, G, 2)    the estimate on a G x G grid centred on the hull,
                                       spacing ``grid_spacing_m``; [i, j] is at offset
                                       ((j - (G-1)/2)·h east, (i - (G-1)/2)·h north) [m/s]
``obstacles``             (K, 4)       nearest confirmed obstacle tracks predicted to now:
                                       relative position [m], velocity [m/s]; zeros if masked
``obstacle_cov``          (K, 2, 2)    their position covariance P_xy [m²]
``obstacle_mask``         (K,)         1 for a real track, 0 for padding
``land_clearance``        (1,)         distance to the nearest land cell [m], capped at 1000
``plan``                  (2, 2)       reference plan's point at the hull's progress along
                                       it and the one ``plan_lookahead_m`` further, minus the
                                       position [m] (the plan's local tangent); zeros if none
``plan_valid``            (1,)         1 when the env keeps a reference plan (``planner=``)
``emergency``             (1,)         1 while an emergency manoeuvre overrides the action
``time``                  (1,)         mission time since departure [s]
========================  ===========  ==================================================

The estimates are the onboard ones (tracks, never the truth): the current is the field the
FCP forecast starts from (:func:`planner.forecast.providers.current_estimate_field`: the
Lamb-Oseen field, Eq. 10, of the vortex tracks predicted to now, plus the onboard prior and
mean-flow estimate), the obstacles the Kalman tracks predicted to now (Eq. 6-7).

Reward, in seconds of mission time (so that minus the return is the paper's execution time
plus the penalties): ``-elapsed`` each step, ``-emergency_penalty_s`` (30 s) per emergency
manoeuvre, ``-collision_penalty`` per new obstacle contact, ``-land_penalty`` on hitting land
or leaving the charted region (either ends the run), ``+goal_bonus`` on arrival.
``terminated``: goal reached, land hit, region left, or the simulation diverged / no path
left; ``truncated``: ``mission.max_time_s`` reached. On the last step ``info`` carries every
``metrics.json`` field (:data:`auvsim.mission.metrics.METRIC_KEYS`).

Tracking: the env runs the trackers' PMHT EM compiled (``tracker.compiled_em=true``, numba,
compiled once per install when the first env is built), where ``python -m auvsim.run`` runs
its numpy reference by default; the weights agree to 1e-9 and only decide the hard
assignment, so an episode is the mission of ``auvsim.run ... tracker.compiled_em=true`` to the
tick, and that of plain ``auvsim.run`` unless two sources' weights tie within 1e-9.

Seeding: ``reset(seed=s)`` builds the world of ``python -m auvsim.run seed=s`` (same
overrides); ``reset()`` with no seed uses ``cfg.seed`` on the first call and then seeds drawn
from the environment's generator.

Preparing resets: :meth:`OceanEnv.prepare_reset` does the next unseeded reset's work ahead of
time, a slice per call (the world, the mission, then one pre-departure second of sensing),
and that reset then finishes it; the episode is the same to the bit. A vector env's worker
calls it while it waits for the other workers (:mod:`auvsim.envs.vector`).
"""

from __future__ import annotations

import copy
import math
import pickle
import time
from collections.abc import Generator, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np
from omegaconf import DictConfig, OmegaConf

from auvsim.config.schema import ConfigError
from auvsim.envs import spaces as env_spaces
from auvsim.envs.loop import SENSING_MODES, STEERING_MODES, SteppedMission
from auvsim.envs.spaces import ACTION_KINDS, LAND_CLEARANCE_CAP_M
from auvsim.mission.safeguards import LEFT_REGION
from auvsim.mission.threats import LAND_FAILURE

if TYPE_CHECKING:
    from auvsim.onboard.builder import Onboard
    from auvsim.world.truth import TruthWorld

__all__ = ["ACTION_KINDS", "AUVOceanEnv"]

#: Failures that cost ``land_penalty``: land or a no-go area under the hull, or leaving the
#: charted region (the world is not defined outside it).
LAND_FAILURES = (LAND_FAILURE, LEFT_REGION)


def _fail(message: str) -> None:
    raise ConfigError(message)


class AUVOceanEnv(gym.Env):
    """A mission of the testbed as a Gymnasium environment (see the module docstring).

    Args:
        scenario: a scenario name (``auvsim/conf/scenario/*.yaml``).
        overrides: further Hydra overrides, as for ``python -m auvsim.run``.
        decision_period_s: simulated time per step [s] (a whole number of 1-s ticks).
        action: one of :data:`ACTION_KINDS`.
        planner: keep this planner's plan as a reference (``"fcp"``, ``"scp"``, ... as
            ``planner=``), offered in ``obs["plan"]``; ``None`` for none (faster).
        sensing: ``"duty_cycle"`` (the mission's: before departure, before each re-plan of
            the reference planner and during emergencies; without a planner the estimates
            are then the pre-departure ones predicted on) or ``"continuous"``; default: the
            mission's with a reference planner, continuous without.
        n_obstacles: K, the tracked obstacles in the observation.
        grid_size, grid_spacing_m: G and h of ``current_grid``.
        plan_lookahead_m: how far ahead along the reference plan ``obs["plan"]`` points [m].
        speed_range_mps: (v_min, v_max) of the ``course_speed`` action [m/s].
        waypoint_range_m: R of the ``waypoint`` action [m].
        collision_penalty, land_penalty, goal_bonus: reward terms [s].
        steering: ``"agent"`` (the action steers; the default) or ``"plan"`` (the reference
            plan is flown and the action ignored: the episode is ``auvsim.run``'s mission
            tick for tick; needs ``planner``).
        record: a directory: each episode writes ``episode-seed<seed>.rrd`` there (the Rerun
            recording ``auvsim.run`` writes); None: no recording.
    """

    action_space: gym.spaces.Box  # set in __init__ (env_spaces.gym_action_space)

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "open_water",
        overrides: list[str] | tuple[str, ...] = (),
        *,
        decision_period_s: float = 5.0,
        action: str = "course",
        planner: str | None = None,
        sensing: str | None = None,
        n_obstacles: int = 4,
        grid_size: int = 5,
        grid_spacing_m: float = 50.0,
        plan_lookahead_m: float = 5.0,
        speed_range_mps: tuple[float, float] = (0.5, 1.5),
        waypoint_range_m: float = 100.0,
        collision_penalty: float = 300.0,
        land_penalty: float = 3000.0,
        goal_bonus: float = 1000.0,
        render_mode: str | None = None,
        steering: str = "agent",
        record: str | None = None,
    ) -> None:
        from auvsim.config.prepare import prepare

        if not isinstance(scenario, str) or not scenario:
            _fail(f"scenario must be a scenario name; got {scenario!r}")
        if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
            _fail(f"overrides must be a list of 'key=value' strings; got {overrides!r}")
        overrides = list(overrides)
        for o in overrides:
            if o.split("=", 1)[0].lstrip("+~") in ("scenario", "planner"):
                _fail(f"override {o!r}: give the scenario and planner as arguments, not overrides")
        if not (decision_period_s >= 1.0 and float(decision_period_s).is_integer()):
            _fail(
                f"decision_period_s must be a whole number of seconds >= 1; got {decision_period_s}"
            )
        if action not in ACTION_KINDS:
            _fail(f"action must be one of {', '.join(ACTION_KINDS)}; got {action!r}")
        if steering not in STEERING_MODES:
            _fail(f"steering must be one of {', '.join(STEERING_MODES)}; got {steering!r}")
        if steering == "plan" and planner is None:
            _fail("steering='plan' flies the reference plan: it needs planner= (e.g. 'fcp')")
        if sensing is not None and sensing not in SENSING_MODES:
            _fail(f"sensing must be one of {', '.join(SENSING_MODES)}; got {sensing!r}")
        for name, value in (("n_obstacles", n_obstacles), ("grid_size", grid_size)):
            if not (isinstance(value, int | np.integer) and value >= 1):
                _fail(f"{name} must be an integer >= 1; got {value!r}")
        lo, hi = (float(v) for v in speed_range_mps)
        if not 0.0 < lo < hi:
            _fail(
                f"speed_range_mps must be (v_min, v_max), 0 < v_min < v_max; got {speed_range_mps}"
            )
        for name, length_m in (
            ("grid_spacing_m", grid_spacing_m),
            ("plan_lookahead_m", plan_lookahead_m),
            ("waypoint_range_m", waypoint_range_m),
        ):
            if not (math.isfinite(length_m) and length_m > 0):
                _fail(f"{name} must be a finite number > 0; got {length_m!r}")
        if render_mode is not None:
            _fail(
                f"render_mode must be None (record with python -m auvsim.run); got {render_mode!r}"
            )
        # The compiled PMHT EM (tracker.compiled_em; the mission's default is the numpy one):
        # an env is for throughput; `tracker.compiled_em=false` in overrides turns it off.
        over = [
            f"scenario={scenario}", "mission.record=false", "quiet=true",
            "tracker.compiled_em=true", *overrides,
        ]  # fmt: skip
        if planner is not None:
            over.append(f"planner={planner}")
        cfg, world, _ = prepare(over)  # raises ConfigError: unknown scenario, bad override
        if cfg.tracker.compiled_em:  # compile (once per install) or load it now, not mid-episode
            from auvsim.mission.warmup import warm_tracker

            warm_tracker()
        # The episodes' configs are copies of this snapshot (_episode_config); the env's own
        # config is read-only from here on (a changed config is a new env).
        self._cfg_snapshot = _frozen_snapshot(cfg)
        self.cfg = cfg
        self._chart = world.chart
        self._world_cache = {int(cfg.seed): world}
        self.scenario = str(cfg.scenario.name)
        self.decision_period_s = float(decision_period_s)
        self.action_kind = action
        self.planner = None if planner is None else str(cfg.planner.name)
        self.steering = steering
        self.record = None if record is None else str(record)
        self.sensing = sensing or ("duty_cycle" if planner is not None else "continuous")
        self.n_obstacles = int(n_obstacles)
        self.grid_size = int(grid_size)
        self.grid_spacing_m = float(grid_spacing_m)
        self.plan_lookahead_m = float(plan_lookahead_m)
        self.collision_penalty = float(collision_penalty)
        self.land_penalty = float(land_penalty)
        self.goal_bonus = float(goal_bonus)
        self.render_mode = None
        self.emergency_penalty_s = float(cfg.mission.emergency_penalty_s)
        g = self.grid_size
        offsets = self.grid_spacing_m * (np.arange(g) - (g - 1) / 2.0)
        ex, ny = np.meshgrid(offsets, offsets)  # [i, j] -> (east offset j, north offset i)
        self._grid_offsets = np.stack((ex, ny), -1).reshape(-1, 2)
        self._line_m = 3.0 * self.decision_period_s * hi + 100.0  # never ends within a step

        # One definition of the spaces for Gymnasium and dm_env (auvsim.envs.spaces).
        self.action_space = env_spaces.gym_action_space(action, (lo, hi), waypoint_range_m)
        self.observation_space = env_spaces.gym_observation_space(self.n_obstacles, g)
        self.mission: SteppedMission | None = None
        self._seeded = False
        self._next: _PreparedEpisode | None = None  # the next episode, built ahead
        self._world_seed = int(self.cfg.seed)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None and not self._seeded:
            seed = int(self.cfg.seed)  # the first unseeded reset is the configured world
        super().reset(seed=seed)
        self._seeded = True
        world_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
        self._close_recorder()
        prepared, self._next = self._next, None
        if prepared is not None and prepared.seed == world_seed and prepared.mission is not None:
            # Built ahead by prepare_reset for this very seed: finish its departure.
            mission = prepared.mission
            t0 = time.perf_counter()
            for _ in prepared.pre_departure:
                pass
            mission._wall0 = t0 - prepared.busy_s  # the mission's wall time: its own work
        else:
            cfg = self._episode_config(world_seed)
            world = self._world(cfg, world_seed)
            mission = self._new_mission(cfg, world, self._open_recorder(cfg, world_seed))
            mission.start()
        self.mission = mission
        self._world_seed = world_seed  # for info (a config lookup costs 50 us a step)
        self._ended = False
        return self._observation(), self._info(final=mission.done)

    def step(self, action):
        ms = self.mission
        if ms is None:
            raise RuntimeError("call reset() before step()")
        if self._ended:
            raise RuntimeError("the episode has ended: call reset()")
        self._apply(action)
        reward = 0.0
        n_ticks = int(self.decision_period_s)
        for _ in range(n_ticks):
            ev = ms.tick()
            reward -= ev.elapsed_s
            reward -= self.emergency_penalty_s * ev.new_manoeuvres
            reward -= self.collision_penalty * ev.new_collisions
            if ev.reached_goal:
                reward += self.goal_bonus
            if ev.failure is not None and ev.failure.startswith(LAND_FAILURES):
                reward -= self.land_penalty
            # The policy takes over again at once when the onboard situation changes.
            if ms.done or ev.emergency_ended or ev.plan_changed:
                break
        truncated = ms.failure is not None and ms.failure.startswith("timeout")
        terminated = ms.done and not truncated
        self._ended = terminated or truncated
        return self._observation(), float(reward), terminated, truncated, self._info(self._ended)

    def prepare_reset(self) -> bool:
        """One slice of the next unseeded reset's work, done ahead -> whether work is left.

        The next ``reset()`` without a seed (a vector env's auto-reset) starts the world of
        the seed this env's generator will draw next. The first call draws that seed from a
        copy of the generator and copies the config; the next ones build the world a piece
        at a time (``TruthWorld.generate_steps``); two build the mission (its onboard
        system, then the rest); each further call runs a pre-departure sensing second or a
        piece of one (an H-ADCP sweep is cut in pieces). The slices are about a millisecond
        (the config's and the mission's two, the longest, a few ms:
        ``benchmarks/bench_prepare.py`` times them), so a waiting worker answers a command
        soon after it arrives. The reset then finishes what is left (with a reference
        planner, the departure plan) and the episode is the one an unprepared reset gives,
        bit for bit: a prepared episode is used only for the seed it was built for, and any
        reset discards it. Envs that record each episode (``record=``) prepare nothing.
        """
        if self.record is not None or not self._seeded:
            return False
        t0 = time.perf_counter()
        nxt = self._next
        if nxt is None:
            seed = int(copy.deepcopy(self.np_random).integers(2**31 - 1))
            self._next = nxt = _PreparedEpisode(seed, self._episode_config(seed))
        elif nxt.world is None:
            if nxt.world_steps is None:
                nxt.world_steps = self._world_steps(nxt.cfg, nxt.seed)
            try:
                next(nxt.world_steps)
            except StopIteration as done:
                nxt.world = done.value
        elif nxt.onboard is None:  # the sensors, trackers and planner: half the mission
            from auvsim.onboard.builder import build_onboard

            nxt.onboard = build_onboard(nxt.cfg, nxt.world)
        elif nxt.mission is None:
            nxt.mission = self._new_mission(nxt.cfg, nxt.world, None, nxt.onboard)
            nxt.steps = nxt.mission.start_steps()
        elif nxt.presensing:
            # True after each sensing second, None at a pause inside one; False: only the
            # departure is left.
            went = next(nxt.pre_departure, False)
            if went is not None:
                nxt.presensing = bool(went)
                nxt.seconds += nxt.presensing
        nxt.busy_s += time.perf_counter() - t0
        return nxt.presensing

    @property
    def prepared_seconds(self) -> int:
        """Pre-departure seconds of the next episode already run by :meth:`prepare_reset`
        (0: nothing prepared)."""
        return 0 if self._next is None else self._next.seconds

    # ------------------------------------------------------------------ internals
    def _episode_config(self, world_seed: int) -> DictConfig:
        """The env's configuration with ``seed`` = the episode's world seed: a fresh, writable
        copy of :attr:`cfg` unpickled from a snapshot of it (a fifth of the time of
        OmegaConf's deep ``copy()``, ``benchmarks/bench_prepare.py``). :attr:`cfg` is
        read-only, so the snapshot cannot go stale; one assigned in its place is snapshot
        anew."""
        snap = self._cfg_snapshot
        if snap[0] is not self.cfg:
            self._cfg_snapshot = snap = _frozen_snapshot(self.cfg)
        cfg = pickle.loads(snap[1])
        OmegaConf.update(cfg, "seed", world_seed)
        return cfg

    def _new_mission(self, cfg: DictConfig, world, recorder, onboard=None) -> SteppedMission:
        """The episode's mission (not started); ``onboard`` built for it when None."""
        return SteppedMission(
            cfg,
            world,
            reference_planner=self.planner is not None,
            sensing=self.sensing,
            steering=self.steering,
            recorder=recorder,
            onboard=onboard,
        )

    def _live(self) -> SteppedMission:
        if self.mission is None:
            raise RuntimeError("call reset() before step()")
        return self.mission

    def _world(self, cfg: DictConfig, seed: int) -> TruthWorld:
        from auvsim.world.resumable import drain

        return drain(self._world_steps(cfg, seed))

    def _world_steps(self, cfg: DictConfig, seed: int) -> Generator[None, None, TruthWorld]:
        """The world of `python -m auvsim.run ... seed=<seed>` (fixed truth horizon), built
        in pieces of about a millisecond (``TruthWorld.generate_steps``)."""
        world = self._world_cache.get(seed)
        if world is None:
            from auvsim.world.truth import TruthWorld

            world = yield from TruthWorld.generate_steps(
                cfg.scenario, seed, env_seed=cfg.env_seed, chart=self._chart
            )
            self._world_cache = {seed: world}  # keep one: a repeated seed skips regeneration
        return world

    def _apply(self, action) -> None:
        a = np.asarray(action, dtype=float)
        if a.size == int(np.prod(self.action_space.shape)):
            a = a.reshape(self.action_space.shape)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise ValueError(
                f"action must be a finite array of shape {self.action_space.shape}; got {action!r}"
            )
        a = np.clip(a, self.action_space.low, self.action_space.high)
        ms = self._live()
        if self.steering == "plan":  # the plan is flown: the action is checked, not used
            return
        xy = ms.vehicle.position
        speed = None
        if self.action_kind == "line":
            d = a[1] - a[0]
            dist = float(np.hypot(d[0], d[1]))
            if dist < 1e-6:
                d = np.array([math.cos(ms.vehicle.heading_rad), math.sin(ms.vehicle.heading_rad)])
                dist = 1.0
            unit = d / dist
            path = np.stack((xy + a[0], xy + a[1], xy + a[1] + self._line_m * unit))
        elif self.action_kind == "waypoint":
            dist = float(np.hypot(a[0], a[1]))
            if dist < 1e-6:  # no offset: hold the present heading
                a = np.array([math.cos(ms.vehicle.heading_rad), math.sin(ms.vehicle.heading_rad)])
                dist = 1.0
            unit = a[:2] / dist
            path = np.stack((xy, xy + a[:2], xy + a[:2] + self._line_m * unit))
        else:
            chi = float(a[0])
            if self.action_kind == "course_speed":
                speed = float(a[1])
            path = np.stack((xy, xy + self._line_m * np.array([math.cos(chi), math.sin(chi)])))
        ms.command_path(path, speed)

    def _observation(self) -> dict:
        ms = self._live()
        v = ms.vehicle
        xy = v.position
        vg = v.ground_velocity
        k = self.n_obstacles
        states, P = ms.obstacle_estimates()
        obstacles = np.zeros((k, 4))
        cov = np.zeros((k, 2, 2))
        mask = np.zeros(k, np.int8)
        if len(states):
            order = np.argsort(np.hypot(*(states[:, :2] - xy).T), kind="stable")[:k]
            n = len(order)
            obstacles[:n, :2] = states[order, :2] - xy
            obstacles[:n, 2:] = states[order, 2:4]
            cov[:n] = P[order, :2, :2]
            mask[:n] = 1
        pts = np.vstack((xy[None], xy + self._grid_offsets))
        cur = ms.current_estimate(pts)
        g = self.grid_size
        plan_points = ms.plan_points(self.plan_lookahead_m)
        land = float(self._chart.clearance(xy))
        f32 = np.float32
        return {
            "pose": np.array([xy[0], xy[1], v.heading_rad], f32),
            "velocity": np.array([vg[0], vg[1], v.yaw_rate], f32),
            "goal": (ms.goal - xy).astype(f32),
            "current": cur[0].astype(f32),
            "current_grid": cur[1:].reshape(g, g, 2).astype(f32),
            "obstacles": obstacles.astype(f32),
            "obstacle_cov": cov.astype(f32),
            "obstacle_mask": mask,
            "land_clearance": np.array([min(land, LAND_CLEARANCE_CAP_M)], f32),
            "plan": (np.zeros((2, 2)) if plan_points is None else plan_points - xy).astype(f32),
            "plan_valid": np.array([plan_points is not None], np.int8),
            "emergency": np.array([ms.in_emergency], np.int8),
            "time": np.array([max(ms.t_s, 0.0)], f32),
        }

    def _info(self, final: bool) -> dict:
        ms = self._live()
        info = {
            "t_s": ms.t_s,
            "emergency": ms.in_emergency,
            "replans": max(0, len(ms.plans) - 1),
            "world_seed": self._world_seed,
        }
        if final:
            name = self.planner if self.planner is not None else "policy"
            info.update(ms.metrics_record(name))
            self._close_recorder()
        return info

    # ------------------------------------------------------------------ recording
    def _open_recorder(self, cfg: DictConfig, seed: int):
        """``record=DIR``: each episode writes ``DIR/episode-seed<seed>.rrd``, the recording
        ``python -m auvsim.run`` writes for the same mission."""
        if self.record is None:
            return None
        from pathlib import Path

        from auvsim.recording.process import open_recorder

        out = Path(self.record)
        out.mkdir(parents=True, exist_ok=True)
        self._recorder = open_recorder(
            out / f"episode-seed{seed}.rrd",
            recording_name=f"auvsim {cfg.scenario.name} {cfg.planner.name} seed {seed}",
        )
        return self._recorder

    def _close_recorder(self) -> None:
        rec = getattr(self, "_recorder", None)
        if rec is not None:
            self._recorder = None
            rec.close()

    def close(self) -> None:
        self._close_recorder()
        super().close()


def _frozen_snapshot(cfg: DictConfig) -> tuple[DictConfig, bytes]:
    """``(cfg, its pickle)`` with ``cfg`` made read-only; the pickle unpickles writable."""
    OmegaConf.set_readonly(cfg, None)
    blob = pickle.dumps(cfg)
    OmegaConf.set_readonly(cfg, True)
    return cfg, blob


@dataclass
class _PreparedEpisode:
    """The next episode as :meth:`OceanEnv.prepare_reset` builds it ahead."""

    seed: int
    cfg: DictConfig
    world: TruthWorld | None = None
    world_steps: Generator[None, None, TruthWorld] | None = None  # the world, resumable
    onboard: Onboard | None = None
    mission: SteppedMission | None = None
    steps: Iterator[bool | None] | None = None  # the mission's departure, resumable
    presensing: bool = True
    seconds: int = 0  # pre-departure sensing seconds run
    busy_s: float = 0.0  # wall seconds of the slices (the mission's own work)

    @property
    def pre_departure(self) -> Iterator[bool | None]:
        assert self.steps is not None
        return self.steps
