"""Contract tests over the registries, as dm_control's ``suite_test`` does over its suite.

The lists come from where the product keeps them, never from a hand list here: the scenario
files in ``auvsim/conf/scenario/``, the planner names of :mod:`planner.settings` and the
environment ids registered with Gymnasium. A new scenario, planner or env id is tested the day
it is added.
"""

from __future__ import annotations

import math

import pytest

from auvsim.config.prepare import prepare
from auvsim.config.schema import known_scenarios
from planner.settings import PLANNER_NAMES

#: Keys that measure the machine, not the run.
TIMING_KEYS = ("wall_s", "compile_s", "planning_cpu_s")
#: A contract flight is capped: the contract is that the whole chain runs and repeats itself,
#: not that every long scenario reaches its goal here (the scenario tests do that).
CAP = ["mission.max_time_s=240", "mission.record=false", "quiet=true"]


def _without_timing(metrics: dict) -> dict:
    out = {k: v for k, v in metrics.items() if k not in TIMING_KEYS}
    out["plans"] = [{k: v for k, v in p.items() if k != "cpu_s"} for p in out.get("plans") or []]
    return out


def test_the_registry_is_read_from_the_scenario_directory():
    names = known_scenarios()
    for paper_scenario in ("open_water", "dynamic_obstacles", "replanning", "luxi"):
        assert paper_scenario in names
    assert set(PLANNER_NAMES) >= {"ocip", "scp", "fcp"}


@pytest.mark.parametrize("scenario", known_scenarios())
def test_every_scenario_composes_and_builds_its_world(scenario):
    cfg, world, _ = prepare([f"scenario={scenario}", *CAP])
    assert cfg.scenario.name == scenario
    (x0, y0), (x1, y1) = world.chart.bounds
    for name in ("start", "goal"):
        x, y = cfg.scenario[name]
        assert x0 <= x <= x1 and y0 <= y <= y1
        assert bool(world.chart.is_free([x, y]))


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize("scenario", known_scenarios())
def test_every_scenario_flies_seed_0_with_every_planner_deterministically(scenario, planner):
    run_from_overrides = _run_fn_of(scenario)
    over = [f"scenario={scenario}", f"planner={planner}", "seed=0", *CAP]
    first = run_from_overrides(over)
    if planner == "fcp":
        # Determinism is held here once per scenario, with the planner that uses every
        # stream (tracks, forecast, re-plans); OCIP's and SCP's (SEP's) numbers are held to
        # the bit on the paper's scenarios by the pinned experiment
        # (tests/auvsim/experiment/test_pinned_paper.py).
        second = run_from_overrides(over)
        assert _without_timing(first) == _without_timing(second)
    assert first["plans"], "no plan at departure"
    assert first["reached_goal"] or first["failure"] is not None
    assert first["sim_time_s"] > 0 and math.isfinite(first["execution_time_s"])


def _long_range(scenario: str) -> bool:
    from auvsim.config.schema import compose

    lr = compose([f"scenario={scenario}"]).scenario.get("long_range")
    return bool(lr is not None and lr.get("enabled", False))


def _run_fn_of(scenario: str):
    """The experiments' run function for the scenario: the mission, or the long-range
    mission for a scenario that flies days through altimetry maps."""
    from auvsim.experiment.runfns import resolve_run_fn

    return resolve_run_fn("long_range" if _long_range(scenario) else "mission")


def _env_ids() -> list[str]:
    import gymnasium

    import auvsim.envs  # noqa: F401  (registers the ids)

    return sorted(k for k in gymnasium.registry if k.startswith("auvsim/"))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", _env_ids())
# The checker's advice (a normalised Box action, finite observation bounds) is a UserWarning;
# the spaces are physical units on purpose (ocean_env's docstring). Errors still fail.
@pytest.mark.filterwarnings("ignore:.*WARN.*:UserWarning:gymnasium")
def test_every_registered_env_id_passes_check_env(env_id):
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    spec = gym.spec(env_id)
    kwargs = {} if "scenario" in spec.kwargs else {"scenario": "dynamic_obstacles"}
    env = gym.make(env_id, overrides=["mission.presense_s=20"], **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
