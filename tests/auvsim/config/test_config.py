"""Scenarios load and validate; every bad input is one line and exit status 2 (issue 2)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests" / "helpers"))
from sweep_helpers import assert_cli_rejects  # noqa: E402

from auvsim.config.schema import ConfigError, compose, known_scenarios
from auvsim.run import prepare

SCENARIOS = ["open_water", "dynamic_obstacles", "replanning", "luxi"]


def test_the_four_paper_scenarios_are_registered():
    assert set(SCENARIOS) <= set(known_scenarios())


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_loads_validates_and_start_goal_on_water(name, tmp_path):
    cfg, world, run_dir = prepare([f"scenario={name}", f"hydra.run.dir={tmp_path / 'r'}"])
    assert cfg.scenario.name == name
    assert bool(world.chart.is_free(np.asarray(cfg.scenario.start)))
    assert bool(world.chart.is_free(np.asarray(cfg.scenario.goal)))
    assert not run_dir.exists()  # prepare writes nothing
    for o in world.obstacle_states(0.0):
        assert bool(world.chart.is_free(o[:2]))


def test_paper_values_of_the_scenarios():
    ow = compose(["scenario=open_water"]).scenario
    assert list(ow.region) == [500, 500] and list(ow.start) == [50, 50]
    assert list(ow.goal) == [450, 400] and ow.current.random.count == 4
    dyn = compose(["scenario=dynamic_obstacles"]).scenario
    assert (
        list(dyn.obstacles.random.speeds_mps) == [0.08, 0.08, 0.06] and len(dyn.static_zones) == 1
    )
    lx = compose(["scenario=luxi"]).scenario
    assert len(lx.obstacles.random.speeds_mps) == 5 and list(lx.goal) == [850, 500]


def test_planner_aliases():
    assert compose(["planner=sep"]).planner.name == "scp"
    assert compose(["planner=fep"]).planner.name == "fcp"


def test_user_can_pose_any_case_by_overrides():
    cfg = compose(
        [
            "scenario=open_water",
            "scenario.current.kind=uniform",
            "scenario.current.velocity=[0.3,0.1]",
            "scenario.obstacles.explicit=[{x:200,y:200,vx:0.1,vy:0,radius:4}]",
        ]
    )
    assert list(cfg.scenario.current.velocity) == [0.3, 0.1]
    assert cfg.scenario.obstacles.explicit[0].radius == 4


BAD = [
    (
        ["scenario=nowhere"],
        "unknown scenario 'nowhere'; known: dynamic_obstacles, gridded_example, luxi",
    ),
    (["scenario.speedd=1"], "unknown config key 'scenario.speedd'"),
    (["scenario.speed_mps=fast"], "wrong type for scenario.speed_mps"),
    (["scenario.speed_mps=0"], "scenario.speed_mps must be in (0, 2.5]"),
    (["scenario=open_water", "scenario.start=[-5,20]"], "scenario.start [-5.0, 20.0] is outside"),
    (["scenario=open_water", "scenario.goal=[450,900]"], "scenario.goal [450.0, 900.0] is outside"),
    (["scenario=luxi", "scenario.start=[1400,1100]"], "scenario.start [1400.0, 1100.0] is on land"),
    (
        ["scenario=open_water", "scenario.chart=/no/such/chart.png"],
        "scenario.chart '/no/such/chart.png'",
    ),
    (["planner=astar"], "unknown planner 'astar'; known: fcp, fep, ocip, scp, sep"),
    (
        ["scenario=open_water", "scenario.current.kind=tidal"],
        "scenario.current.kind 'tidal' unknown",
    ),
]


@pytest.mark.parametrize(("overrides", "expected"), BAD)
def test_bad_input_raises_one_line_config_error(overrides, expected):
    with pytest.raises(ConfigError) as info:
        prepare(overrides)
    assert expected in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("overrides", "expected"), [BAD[0], BAD[2], BAD[6], BAD[7]])
def test_cli_bad_input_exit_2_one_line_nothing_written(overrides, expected, tmp_path):
    assert_cli_rejects(overrides, expected, tmp_path / "run")
