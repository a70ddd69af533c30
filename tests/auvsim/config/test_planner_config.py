"""The planner section of the config maps onto PlannerSettings (every key honoured)."""

import subprocess
import sys

import pytest

from auvsim.config.planner_settings import planner_settings
from auvsim.config.schema import ConfigError, compose


def test_defaults_are_the_testbed_optimiser_and_table_1():
    cfg = compose([])
    s = planner_settings(cfg.planner, 1.0)
    assert s.optimizer == "testbed"
    assert (s.de.population, s.de.iterations, s.de.scale_f, s.de.crossover) == (50, 100, 0.5, 0.6)
    assert s.de.control_points == 5 and s.de.reuse_rate == 0.3
    assert s.testbed.de.population == 30 and s.testbed.de.iterations == 60
    assert s.testbed.polish.iterations == 25 and s.testbed.lattice_spacing_m == 20.0


def test_every_key_reaches_the_settings():
    cfg = compose(
        [
            "planner.optimizer=paper",
            "planner.strategy=rand1",
            "planner.population=20",
            "planner.iterations=7",
            "planner.testbed_population=12",
            "planner.testbed_iterations=9",
            "planner.polish_iterations=3",
            "planner.lattice_spacing_m=15",
            "planner.time_mode=continuous",
        ]
    )
    s = planner_settings(cfg.planner, 1.5)
    assert s.optimizer == "paper" and s.de.strategy == "rand1"
    assert (s.de.population, s.de.iterations) == (20, 7)
    assert (s.testbed.de.population, s.testbed.de.iterations) == (12, 9)
    assert s.testbed.polish.iterations == 3 and s.testbed.lattice_spacing_m == 15.0
    assert s.evaluator.time_mode == "continuous" and s.evaluator.speed_mps == 1.5
    assert planner_settings(cfg.planner, 1.0, time_mode="piecewise").evaluator.piecewise


@pytest.mark.parametrize(
    "override, word",
    [
        ("planner.optimizer=cmaes", "testbed, paper"),
        ("planner.testbed_population=0", "testbed_population"),
        ("planner.testbed_iterations=-1", "testbed_iterations"),
        ("planner.polish_iterations=-1", "polish_iterations"),
        ("planner.lattice_spacing_m=0", "lattice_spacing_m"),
    ],
)
def test_bad_optimizer_settings_are_one_line(override, word):
    with pytest.raises(ConfigError, match=word) as err:
        compose([override])
    assert "\n" not in str(err.value)


def test_bad_optimizer_through_the_cli_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "auvsim.run", "planner.optimizer=cmaes", f"hydra.run.dir={out}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "testbed, paper" in proc.stderr
    assert not out.exists()
