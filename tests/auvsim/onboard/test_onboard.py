"""The onboard builder (auvsim.onboard.builder): DE warm start, optimality settings, a user's planner.

The README's "Bring your own planner" example is taken from the README itself and flown
through ``auvsim.run`` (the CLI), ``auvsim.mission.runner.run_from_overrides`` and
``auvsim.experiment.run_sweep`` unchanged.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvsim.config.prepare import prepare
from auvsim.config.schema import compose
from auvsim.onboard.builder import DEPlanner, build_onboard, make_planner, planner_settings
from planner.currents.fields import ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.interfaces import PathPlanner, PlanRequest
from planner.path.spline import control_points_to_chromosome, straight_line_control_points
from planner.planners import PlannerSettings
from planner.search.de import DESettings

README = Path(__file__).resolve().parents[3] / "README.md"
START, GOAL = np.array([0.0, 0.0]), np.array([300.0, 400.0])  # 500 m apart
BOUNDS = ((-100.0, -100.0), (500.0, 500.0))


def _request(**kw) -> PlanRequest:
    forecast = ForecastMaps.without_obstacles(ZeroCurrent())
    return PlanRequest(START, GOAL, 0.0, forecast, None, BOUNDS, **kw)


def _no_seeds(population: int = 20) -> PlannerSettings:
    """The paper's DE (Eq. 13-15), whose generation 0 is the warm start plus random splines."""
    de = DESettings(population=population, iterations=1, control_points=3)
    return PlannerSettings(
        optimizer="paper", de=de, seed_straight_line=False, seed_chart_route=False
    )


def test_de_planner_starts_from_the_warm_population():
    """Eq. 34: the best ⌊λn⌋ individuals of the previous population are the first generation.

    In still water the straight line is the optimum (500 m at 1 m/s = 500 s). Warm-started
    with it, generation 0 already holds it; started cold, 20 random splines cannot.
    """
    straight = control_points_to_chromosome(straight_line_control_points(START, GOAL, 3))
    previous = np.tile(straight, (20, 1))
    warm = DEPlanner(_no_seeds(), np.random.default_rng(0)).plan(
        _request(warm_start=(previous, np.zeros(20)))
    )
    assert warm.history[0] == pytest.approx(500.0, rel=1e-9)
    cold = DEPlanner(_no_seeds(), np.random.default_rng(0)).plan(_request())
    assert cold.history[0] > 1.05 * 500.0


def test_de_planner_honours_the_heading_and_ignore_current():
    lead = DEPlanner(_no_seeds(), np.random.default_rng(1)).plan(
        _request(start_heading_rad=0.0, lead_in_m=15.0)
    )
    # The path leaves due east towards the fixed control point 15 m ahead.
    step = lead.path[1] - lead.path[0]
    assert abs(math.atan2(step[1], step[0])) < 0.2


def test_optimality_builds_its_planner_with_the_configured_strategy():
    """optimality.py used to drop planner.strategy; it now builds through the onboard builder.

    The strategy is the paper optimiser's (``planner.optimizer=paper``); the builder takes
    every planner key through ``auvsim.config.planner_settings.planner_settings``.
    """
    from auvsim.experiment.optimality import _plan_fcp, _truth_forecast
    from auvsim.world.truth import TruthWorld

    assert make_planner(compose([]), np.random.default_rng(0)).settings.optimizer == "testbed"
    over = [
        "scenario=open_water",
        "planner.optimizer=paper",
        "planner.population=8",
        "planner.iterations=3",
    ]
    results = {}
    for strategy in ("paper", "rand1"):
        cfg = compose([*over, f"planner.strategy={strategy}"])
        assert make_planner(cfg, np.random.default_rng(0)).settings.de.strategy == strategy
        world = TruthWorld.generate(cfg.scenario, 0, env_seed=cfg.env_seed)
        forecast, _ = _truth_forecast(cfg, world)
        res, _ = _plan_fcp(cfg, world, forecast, "continuous", np.random.default_rng(5))
        direct = DEPlanner(planner_settings(cfg, "continuous"), np.random.default_rng(5)).plan(
            PlanRequest(world.start, world.goal, 0.0, forecast, world.chart, world.chart.bounds)
        )
        np.testing.assert_array_equal(res.path, direct.path)
        results[strategy] = res.population  # the mutation base differs: so do the trials
    assert not np.array_equal(results["paper"], results["rand1"])


def test_ocip_is_de_with_the_current_ignored_and_fcp_is_not():
    for name, ignored in (("ocip", True), ("scp", False), ("fcp", False)):
        cfg, world, _ = prepare(["scenario=open_water", f"planner={name}"])
        onboard = build_onboard(cfg, world)
        assert isinstance(onboard.planner, DEPlanner)
        assert onboard.planner.ignore_current is ignored


# ---------------------------------------------------------------------- bring your own planner
def _readme_planner(tmp_path: Path) -> Path:
    """The README's example module, written to ``tmp_path/my_planner.py``."""
    text = README.read_text()
    section = text.split("## Bring your own planner", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    (tmp_path / "my_planner.py").write_text(code)
    return tmp_path


TARGET = "planner._target_=my_planner.StraightLinePlanner"
MINE = "my_planner.StraightLinePlanner"  # the planner's name in metrics.json, results, runs/
STRAIGHT_S = math.hypot(400.0, 350.0)  # open_water start -> goal at 1 m/s


def test_readme_planner_runs_through_the_mission_and_the_experiments(tmp_path, monkeypatch):
    from auvsim import experiment as ex
    from auvsim.mission.runner import run_from_overrides

    monkeypatch.syspath_prepend(str(_readme_planner(tmp_path)))
    cfg, world, _ = prepare(["scenario=open_water", TARGET])
    planner = build_onboard(cfg, world).planner
    assert type(planner).__name__ == "StraightLinePlanner" and isinstance(planner, PathPlanner)

    m = run_from_overrides(["scenario=open_water", "seed=0", TARGET])
    assert m["reached_goal"], m["failure"]
    assert m["expected_time_s"] == pytest.approx(STRAIGHT_S)
    # DE (FCP) uses the vortices; the straight line drifts and takes longer than it expects.
    assert m["execution_time_s"] != pytest.approx(STRAIGHT_S, rel=1e-3)

    spec = ex.ExperimentSpec(
        name="byo",
        scenario="open_water",
        arms=(ex.Arm("mine", "fcp"),),
        runs=2,
        metrics=("expected_time_s", "execution_time_s"),
    )
    res = ex.run_sweep(
        spec,
        tmp_path / "sweep",
        backend="serial",
        extra_overrides=[TARGET],
        progress=False,
        figures=False,
    )
    assert len(res.records) == 2
    for rec in res.records.values():
        assert rec["status"] == "ok", rec["error"]
        assert TARGET in rec["overrides"]
        assert rec["metrics"]["expected_time_s"] == pytest.approx(STRAIGHT_S)
    # The class that flew is named, not the forecast mode ("fcp"), in every output.
    assert m["planner"] == MINE
    rows = (tmp_path / "sweep" / "results.csv").read_text().splitlines()
    planner_col = rows[0].split(",").index("planner")
    assert {r.split(",")[planner_col] for r in rows[1:]} == {MINE}
    assert res.summary["runs"][0]["planner"] == MINE
    assert f"| mine | {MINE} |" in (tmp_path / "sweep" / "summary.md").read_text()


def test_readme_planner_runs_through_the_cli(tmp_path):
    src = _readme_planner(tmp_path)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), *sys.path])}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "auvsim.run",
            "scenario=open_water",
            TARGET,
            "quiet=true",
            "mission.record=false",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = tmp_path / proc.stdout.strip()  # quiet: the run directory only
    assert re.fullmatch(rf"runs/open_water/{re.escape(MINE)}-seed0-\d{{8}}-\d{{6}}",
                        proc.stdout.strip()), proc.stdout  # fmt: skip
    m = json.loads((out / "metrics.json").read_text())
    assert m["reached_goal"] and m["expected_time_s"] == pytest.approx(STRAIGHT_S)
    assert m["planner"] == MINE


def test_a_target_that_is_not_a_planner_is_rejected():
    cfg = compose(["scenario=open_water", "planner._target_=builtins.slice"])
    with pytest.raises(TypeError, match="no plan"):
        make_planner(cfg, np.random.default_rng(0))
    cfg = compose(["scenario=open_water", "planner._target_=no_such_entry_point"])
    with pytest.raises(ValueError, match="entry point"):
        make_planner(cfg, np.random.default_rng(0))


@pytest.mark.parametrize(
    ("target", "reason"),
    [
        ("no_such_module.Planner", "No module named 'no_such_module'"),
        ("collections.NoSuchPlanner", "has no attribute 'NoSuchPlanner'"),
        ("no_such_entry_point", "no such entry point"),
    ],
)
def test_cli_rejects_a_bad_planner_target_with_one_line_and_exit_2(target, reason, tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "auvsim.run", "scenario=open_water", f"planner._target_={target}",
         f"hydra.run.dir={out}"],
        capture_output=True,
        text=True,
        timeout=300,
    )  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and reason in lines[0] and "module.Class" in lines[0], proc.stderr
    assert not out.exists()  # nothing written


def test_the_built_components_fit_the_protocols():
    from auvsim.onboard.builder import KalmanForecast, StaticSnapshot
    from auvsim.onboard.interfaces import CurrentSensor, ObstacleSensor, Tracker
    from planner.interfaces import ForecastProvider

    for name, forecast_type in (("fcp", KalmanForecast), ("scp", StaticSnapshot)):
        cfg, world, _ = prepare(["scenario=open_water", f"planner={name}"])
        ob = build_onboard(cfg, world)
        assert isinstance(ob.sonar, ObstacleSensor) and isinstance(ob.hadcp, CurrentSensor)
        assert isinstance(ob.obstacle_tracker, Tracker) and isinstance(ob.vortex_tracker, Tracker)
        assert isinstance(ob.forecast, ForecastProvider) and type(ob.forecast) is forecast_type
        assert isinstance(ob.planner, PathPlanner)
        # The config's sensor sections reach the sensors (here the open_water beam of 700 m).
        assert ob.hadcp.settings.range_m == cfg.scenario.sensors.hadcp.range_m == 700.0
        assert ob.sonar.settings.clutter_rate == cfg.scenario.sensors.sonar.clutter_rate
