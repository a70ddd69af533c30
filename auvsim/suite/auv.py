"""Domain ``auv``: the testbed's missions as dm_control tasks.

Each task is one scenario (``auvsim/conf/scenario/*.yaml``). An episode is one mission:
:class:`MissionTask` drives the testbed's own mission tick through the Gymnasium env's public
API (:class:`auvsim.envs.AUVOceanEnv`: ``reset(seed=)`` and ``step(action)``, which step
:class:`auvsim.envs.loop.SteppedMission`), so the sensing, tracking, threats, re-planning, RNG
streams, actions, observations and reward are the Gymnasium env's to the bit, and follow it
when the mission loop changes. The scene (:class:`auvsim.suite.physics.AUVPhysics`) is posed
from the mission after every step.

Seeding as the suite's tasks: ``random`` an integer s makes the first episode the world of
``python -m auvsim.run seed=s`` and draws the later episodes' seeds from
``numpy.random.RandomState(s)``; a ``RandomState`` (or None: a fresh one) draws every seed.

Ending: ``get_termination`` is 0.0 (terminal) on arrival, land, leaving the region, divergence
or no path left, and 1.0 (a truncation: the episode ends, the value does not) at
``mission.max_time_s``. The physics' ``time()`` is the mission time [s]. A step is one
decision period (``decision_period_s``, 5 s by default) or less: as in the Gymnasium env it
ends early when the reference plan changes or an emergency ends.
"""

from __future__ import annotations

import inspect
from collections import OrderedDict

import numpy as np
from dm_control.suite import base

from auvsim.envs import spaces as env_spaces
from auvsim.errors import ConfigError
from auvsim.suite.arena import build_arena, top_view_option
from auvsim.suite.physics import AUVPhysics

__all__ = ["SUITE", "TASK_SCENARIOS", "MissionTask", "make_environment", "plan_in_force"]

#: Task name -> scenario; the first four are the paper's (Sec. 5.1-5.4).
TASK_SCENARIOS = OrderedDict(
    open_water="open_water",
    dynamic_obstacles="dynamic_obstacles",
    replanning="replanning",
    luxi="luxi",
    tidal_vortices="tidal_vortices",
    gridded_example="gridded_example",
)
#: The tasks of ``BENCHMARKING`` (the paper's scenarios).
BENCHMARK_TASKS = ("open_water", "dynamic_obstacles", "replanning", "luxi")
SUITE = {name: None for name in TASK_SCENARIOS}  # filled below with their constructors


def plan_in_force(plans) -> np.ndarray | None:
    """The path (n, 2) [m] of the latest feasible plan of a mission's ``plans`` (its
    ``PlanLog`` list; a re-plan that kept the rest of the path logs that rest), or None."""
    for log in reversed(plans):
        if log.feasible and log.path is not None and len(log.path) >= 2:
            return np.asarray(log.path, float)
    return None


class MissionTask(base.Task):
    """One scenario's mission as a ``dm_control.suite.base.Task``.

    Args:
        scenario: the scenario name; ``overrides``: Hydra overrides as for ``auvsim.run``.
        random: an int seed, a ``numpy.random.RandomState`` or None (module docstring).
        pixels: add ``observation["pixels"]``, the ``camera`` view (uint8, H x W x 3).
        pixel_size: (height, width) of the pixels [px]; camera: ``"top"`` or ``"chase"``.
        **env_kwargs: the :class:`auvsim.envs.AUVOceanEnv` keywords (``action``, ``planner``,
            ``decision_period_s``, ``sensing``, ``n_obstacles``, ...), with its defaults.
    """

    def __init__(
        self,
        scenario: str,
        overrides=(),
        *,
        random=None,
        pixels: bool = False,
        pixel_size: tuple[int, int] = (240, 320),
        camera: str = "top",
        **env_kwargs,
    ) -> None:
        from auvsim.envs.ocean_env import AUVOceanEnv

        if camera not in ("top", "chase"):
            raise ConfigError(f"camera must be 'top' or 'chase'; got {camera!r}")
        height, width = (int(v) for v in pixel_size)
        if not (1 <= height <= 1080 and 1 <= width <= 1920):
            raise ConfigError(
                f"pixel_size must be (height, width) up to 1080 x 1920; got {pixel_size}"
            )
        self._first_seed = int(random) if isinstance(random, int | np.integer) else None
        super().__init__(random=random)
        self.env = AUVOceanEnv(scenario, overrides, **env_kwargs)
        args = inspect.signature(AUVOceanEnv).bind(scenario, overrides, **env_kwargs)
        args.apply_defaults()
        a = args.arguments
        self._action_spec = env_spaces.dm_action_spec(
            a["action"], a["speed_range_mps"], a["waypoint_range_m"]
        )
        self._observation_spec = env_spaces.dm_observation_spec(a["n_obstacles"], a["grid_size"])
        self.pixels = bool(pixels)
        self.pixel_size = (height, width)
        self.camera = camera
        if self.pixels:
            from dm_env import specs

            self._observation_spec["pixels"] = specs.BoundedArray(
                (height, width, 3), np.uint8, 0, 255, name="pixels"
            )
        self._episodes = 0
        self._arena_key: tuple | None = None
        self._observation: dict = {}
        self._reward = 0.0
        self._terminated = self._truncated = False
        self.info: dict = {}

    # ------------------------------------------------------------------ scene
    def arena_for(self, world):
        """The MJCF scene of ``world`` (framed for this task's pixel aspect ratio)."""
        zones = self.env.cfg.scenario.get("static_zones", None) or ()
        height, width = self.pixel_size
        return build_arena(world, zones, top_aspect=width / height)

    def _scene_key(self, world) -> tuple:
        """What the scene's geometry depends on: the chart and the bodies' numbers and sizes."""
        radii = tuple(np.round(np.asarray(world.obstacle_radii, float), 6))
        return (hash(world.chart), tuple(world.start), tuple(world.goal), radii, world.n_vortices)

    def _pose(self, physics: AUVPhysics) -> None:
        """Pose the scene from the mission: the hull at the trajectory's last row (the state
        the step ended in), the truth's obstacles and vortices at the mission time, the
        reference plan in force."""
        ms = self.env.mission
        assert ms is not None, "the episode's mission is built by env.reset()"
        t_s = max(float(ms.t_s), 0.0)
        rows = ms.trajectory[-1] if ms.trajectory else None
        if rows is not None and len(rows.t_s):
            k = len(rows.t_s) - 1
            physics.pose_hull(
                t_s, (rows.x[k], rows.y[k]), rows.psi[k], rows.vg[k], rows.r[k], rows.current[k]
            )
        else:  # before departure: the hull's own state, in the true current at the start
            v = ms.vehicle
            water = ms.world.current.velocity(v.position, t_s)
            physics.pose_hull(t_s, v.position, v.heading_rad, v.ground_velocity, v.yaw_rate, water)
        physics.pose_world(ms.world, t_s)
        physics.pose_plan(plan_in_force(ms.plans))
        # No mj_forward here: the Environment's reset context and physics.step() follow.

    # ------------------------------------------------------------------ dm_control Task API
    def action_spec(self, physics):
        return self._action_spec

    def observation_spec(self, physics):
        return self._observation_spec

    def initialize_episode(self, physics: AUVPhysics) -> None:
        if self._episodes == 0 and self._first_seed is not None:
            seed = self._first_seed
        else:
            seed = int(self.random.randint(2**31 - 1))
        self._episodes += 1
        self._observation, self.info = self.env.reset(seed=seed)
        self._reward, self._terminated, self._truncated = 0.0, False, False
        assert self.env.mission is not None
        world = self.env.mission.world
        key = self._scene_key(world)
        if key != self._arena_key:  # a world of another layout: its own scene
            if self._arena_key is not None:
                physics.reload_from_mjcf_model(self.arena_for(world))
            self._arena_key = key
        self._pose(physics)

    def before_step(self, action, physics: AUVPhysics) -> None:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._observation, self._reward, self.info = obs, reward, info
        self._terminated, self._truncated = terminated, truncated
        self._pose(physics)

    def get_observation(self, physics: AUVPhysics) -> OrderedDict:
        obs = OrderedDict(
            (k, self._observation[k]) for k in self._observation_spec if k in self._observation
        )
        if self.pixels:
            height, width = self.pixel_size
            option = top_view_option() if self.camera == "top" else None
            camera = "top" if self.camera == "top" else "th_b050r/chase"
            obs["pixels"] = physics.render(height, width, camera_id=camera, scene_option=option)
        return obs

    def get_reward(self, physics) -> float:
        return float(self._reward)

    def get_termination(self, physics) -> float | None:
        if self._terminated:
            return 0.0
        if self._truncated:
            return 1.0
        return None


def make_environment(scenario: str, task_kwargs=None, environment_kwargs=None):
    """A ``dm_control.rl.control.Environment`` of ``scenario``'s mission.

    ``task_kwargs`` go to :class:`MissionTask` (``random``, ``pixels``, ``overrides``, the
    Gymnasium env's keywords); ``environment_kwargs`` to the Environment (``time_limit`` [s]
    defaults to infinity: the mission's own ``mission.max_time_s`` ends the episode).
    """
    from dm_control.rl import control

    from auvsim.config.prepare import build_world

    task = MissionTask(scenario, **dict(task_kwargs or {}))
    world = build_world(task.env.cfg)  # the configured seed's world: the first scene
    physics = AUVPhysics.from_arena(task.arena_for(world))
    task._arena_key = task._scene_key(world)
    env_kwargs = dict(environment_kwargs or {})
    env_kwargs.setdefault("control_timestep", task.env.decision_period_s)
    return control.Environment(physics, task, **env_kwargs)


def _task_constructor(scenario: str):
    def make(task_kwargs=None, environment_kwargs=None):
        return make_environment(scenario, task_kwargs, environment_kwargs)

    make.__name__ = scenario
    make.__doc__ = f"The ``{scenario}`` mission (auvsim/conf/scenario/{scenario}.yaml)."
    return make


SUITE.update((name, _task_constructor(scenario)) for name, scenario in TASK_SCENARIOS.items())
