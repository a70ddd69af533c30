"""compose_seeded gives the config Hydra composes, seeds and Hydra's section included."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf

from auvsim.config import composer
from auvsim.config.schema import ConfigError, compose

CASES = [
    ["scenario=replanning", "planner=fcp", "seed=3", "env_seed=3001", "mission.replan.mode=none"],
    ["scenario=replanning", "planner=fcp", "seed=4", "env_seed=4002", "mission.replan.mode=none"],
    ["env_seed=null", "scenario=open_water", "seed=0", "planner=scp"],
    ["scenario=luxi", "planner=sep", "seed=9"],
    [
        "scenario=dynamic_obstacles",
        "planner.optimizer=paper",
        "seed=1",
        "mission.safety_distance_m=0",
    ],
]


def plain(cfg):
    return OmegaConf.to_container(cfg, resolve=False)


@pytest.mark.parametrize("with_hydra", [False, True])
def test_cached_compose_equals_hydra_compose(with_hydra):
    composer._BASES.clear()
    for over in CASES + CASES:  # the second pass reads the cache
        got = composer.compose_seeded(over, with_hydra=with_hydra)
        want = compose(over, with_hydra=with_hydra)
        assert plain(got) == plain(want), over
    assert len(composer._BASES) == 4  # the two replanning runs share one base


def test_copies_are_independent_and_bad_input_is_the_same_error():
    composer._BASES.clear()
    a = composer.compose_seeded(CASES[0])
    a.scenario.speed_mps = 2.0
    b = composer.compose_seeded(CASES[1])
    assert b.scenario.speed_mps == compose(CASES[1]).scenario.speed_mps and b.seed == 4
    for bad in (["seed=abc"], ["seed=-1"], ["seed=0,1"], ["planner=astar", "seed=2"]):
        with pytest.raises(ConfigError) as cached:
            composer.compose_seeded(bad)
        with pytest.raises(ConfigError) as direct:
            compose(bad)
        assert str(cached.value) == str(direct.value)
