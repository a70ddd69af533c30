"""The testbed's missions in dm_control's own form: ``auvsim.suite.load("auv", task)``.

>>> from auvsim import suite
>>> env = suite.load("auv", "luxi", task_kwargs={"random": 3, "planner": "fcp", "action": "line"})
>>> timestep = env.reset()          # the world of `python -m auvsim.run scenario=luxi seed=3`
>>> env.physics.hull_position()     # (2,) [m]

One domain, ``auv`` (:mod:`auvsim.suite.auv`), one task per scenario (:data:`ALL_TASKS`; any
other scenario name works as a task name too, and ``task_kwargs={"overrides": [...]}`` takes
Hydra overrides). The environment is a ``dm_control.rl.control.Environment``; its physics an
:class:`auvsim.suite.physics.AUVPhysics` (a ``dm_control.mujoco.Physics``: the MJCF scene of
:mod:`auvsim.suite.arena`, posed from the mission); its task a
:class:`auvsim.suite.auv.MissionTask` (a ``dm_control.suite.base.Task`` stepping the
testbed's mission tick). Actions and observations are the Gymnasium env's
(:mod:`auvsim.envs.spaces`, one definition for both), the reward is in seconds as there.
``task_kwargs={"pixels": True}`` adds a rendered ``pixels`` observation (headless: MUJOCO_GL
defaults to ``egl`` here; ``osmesa`` works too where it is installed).

Nothing of dm_control is imported by the main job (``python -m auvsim.run``): only this package
and :mod:`auvsim.render` import it.
"""

from __future__ import annotations

import os

# Headless by default: EGL renders without a display (and, through Mesa, without a GPU). Set
# MUJOCO_GL yourself (glfw, osmesa) before importing this package to choose another backend.
os.environ.setdefault("MUJOCO_GL", "egl")

from auvsim.errors import ConfigError  # noqa: E402
from auvsim.suite import auv  # noqa: E402
from auvsim.suite.auv import BENCHMARK_TASKS, TASK_SCENARIOS, MissionTask  # noqa: E402
from auvsim.suite.physics import AUVPhysics  # noqa: E402

__all__ = [
    "ALL_TASKS",
    "BENCHMARKING",
    "DOMAIN",
    "TASKS_BY_DOMAIN",
    "AUVPhysics",
    "MissionTask",
    "load",
]

DOMAIN = "auv"
#: Every (domain, task) pair, as ``dm_control.suite.ALL_TASKS``.
ALL_TASKS = tuple((DOMAIN, task) for task in TASK_SCENARIOS)
#: The paper's four scenarios (Sec. 5.1-5.4), as ``dm_control.suite.BENCHMARKING``.
BENCHMARKING = tuple((DOMAIN, task) for task in BENCHMARK_TASKS)
TASKS_BY_DOMAIN = {DOMAIN: tuple(TASK_SCENARIOS)}


def load(domain_name: str = DOMAIN, task_name: str = "open_water", task_kwargs=None,
         environment_kwargs=None):  # fmt: skip
    """A ``dm_control.rl.control.Environment`` of ``task_name`` (a scenario) in domain ``auv``.

    Args:
        domain_name: ``"auv"``.
        task_name: a task of :data:`ALL_TASKS`, or any scenario name.
        task_kwargs: :class:`auvsim.suite.auv.MissionTask`'s keywords: ``random`` (the seed),
            ``pixels``, ``pixel_size``, ``camera``, ``overrides`` and the Gymnasium env's
            (``action``, ``planner``, ``decision_period_s``, ``sensing``, ...).
        environment_kwargs: ``dm_control.rl.control.Environment``'s keywords.
    """
    if domain_name != DOMAIN:
        raise ConfigError(f"domain_name must be {DOMAIN!r}; got {domain_name!r}")
    constructor = auv.SUITE.get(task_name)
    if constructor is None:  # any scenario of auvsim/conf/scenario (ConfigError if unknown)
        return auv.make_environment(task_name, task_kwargs, environment_kwargs)
    return constructor(task_kwargs, environment_kwargs)
