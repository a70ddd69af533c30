"""Gymnasium environments of the testbed (optional extra ``auvsim[rl]``).

``import auvsim.envs`` registers::

    auvsim/OpenWater-v0          scenario open_water (paper 5.1)
    auvsim/DynamicObstacles-v0   scenario dynamic_obstacles (paper 5.2)
    auvsim/Luxi-v0               scenario luxi (paper 5.4)
    auvsim/Scenario-v0           any scenario: gym.make(..., scenario="...", overrides=[...])

>>> import gymnasium as gym, auvsim.envs
>>> env = gym.make("auvsim/OpenWater-v0", planner="fcp")
>>> obs, info = env.reset(seed=0)

See :mod:`auvsim.envs.ocean_env` for the spaces, reward and seeding, and
:mod:`auvsim.envs.policies` for the baselines.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - depends on the install
    raise ImportError(
        "auvsim.envs needs gymnasium: pip install 'auvsim[rl]' (or pip install gymnasium)"
    ) from exc

from auvsim.envs.ocean_env import ACTION_KINDS, AUVOceanEnv
from auvsim.envs.policies import GreedyHeadingPolicy, PlanFollowingPolicy

__all__ = ["ACTION_KINDS", "ENV_IDS", "AUVOceanEnv", "GreedyHeadingPolicy", "PlanFollowingPolicy"]

_ENTRY = "auvsim.envs.ocean_env:AUVOceanEnv"
#: Registered id -> the scenario it fixes (None: given as ``scenario=``).
ENV_IDS = {
    "auvsim/OpenWater-v0": "open_water",
    "auvsim/DynamicObstacles-v0": "dynamic_obstacles",
    "auvsim/Luxi-v0": "luxi",
    "auvsim/Scenario-v0": None,
}

for _id, _scenario in ENV_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point=_ENTRY,
            kwargs={} if _scenario is None else {"scenario": _scenario},
            disable_env_checker=False,
        )
