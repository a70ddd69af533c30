"""``python -m auvsim.run scenario=med_eddies``: bad departure days and a full 2-day mission."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvsim.run import main


def test_a_seed_that_is_not_a_departure_day_is_bad_input(tmp_path, capsys):
    run_dir = tmp_path / "run"
    rc = main(["scenario=med_eddies", "seed=77", f"hydra.run.dir={run_dir}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert (
        len(err) == 1
        and "accepted 0..76" in err[0]
        and "2005-06-22" in err[0]
        and err[0].startswith("error: ")
    )
    assert not run_dir.exists()


def test_an_out_of_range_long_range_key_is_refused(tmp_path, capsys):
    rc = main(["scenario=med_eddies", "scenario.long_range.step_s=0",
               f"hydra.run.dir={tmp_path / 'run'}"])  # fmt: skip
    assert rc == 2
    assert "scenario.long_range.step_s" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("scenario.long_range.route=2", "route 2 is not a route; accepted: 0..1"),
        ("scenario.long_range.routes=[[4.25,37.48,5.95]]", "routes[0] must be [start lon"),
        ("scenario.long_range.routes=[]", "routes is empty"),
        ("scenario.long_range.routes=[[4.25,37.48,9.5,38.47]]", "goal is at"),
        ("scenario.long_range.routes=[[4,37.48,5.95,38.47]]", "write it as a decimal number"),
    ],
)
def test_a_route_that_is_not_there_is_refused(tmp_path, capsys, override, expected):
    run_dir = tmp_path / "run"
    rc = main(["scenario=med_eddies", override, f"hydra.run.dir={run_dir}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and expected in err[0], err
    assert not run_dir.exists()


def test_the_route_picks_the_start_and_goal():
    from auvsim.config.schema import compose
    from auvsim.mission.long_range import build_med_world

    worlds = [
        build_med_world(compose(["scenario=med_eddies", f"scenario.long_range.route={r}"]))
        for r in (0, 1)
    ]
    # route 0 starts in the south-west, route 1 in the north-west, both end in the east
    assert worlds[0].start_xy[1] < 40e3 < 110e3 < worlds[1].start_xy[1]
    assert worlds[0].goal_xy[1] > 110e3 > 40e3 > worlds[1].goal_xy[1]
    assert worlds[0].start_xy[0] == pytest.approx(worlds[1].start_xy[0], rel=0.02)  # 4.25 E


@pytest.mark.slow
def test_fcp_flies_to_the_goal_and_expects_its_time(tmp_path):
    run_dir = tmp_path / "run"
    rc = main(["scenario=med_eddies", "seed=24", "planner=fcp", "quiet=true",
               f"hydra.run.dir={run_dir}"])  # fmt: skip
    assert rc == 0
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["reached_goal"] and m["failure"] is None
    assert m["departure_date"] == "2005-05-01"
    assert 1.5 * 86400 < m["sim_time_s"] < 2.5 * 86400  # 185 km at 1 m/s through eddies
    assert abs(m["expected_time_s"] / m["sim_time_s"] - 1.0) < 0.05
    assert m["replans"] >= 1  # the map of departure day arrives en route
    for name in ("config.yaml", "trajectory.csv", "map.png"):
        assert (run_dir / name).stat().st_size > 0


@pytest.mark.slow
def test_a_replan_with_nothing_feasible_keeps_the_path_it_flies():
    """2005-05-21 at 0.4 m/s: SCP's path runs along the region's south edge, where the eddy
    current is stronger than the vehicle; the first daily re-plan finds no feasible path, so
    the vehicle keeps its path (as the short-range mission does) until the current pushes it
    off the region, which ends the run."""
    from auvsim.config.schema import compose
    from auvsim.mission.long_range import run_long_range

    cfg = compose(["scenario=med_eddies", "seed=44", "planner=scp", "scenario.speed_mps=0.4"])
    m = run_long_range(cfg)
    first, second = m["plans"][:2]
    assert first["feasible"] and first["trigger"] == "departure"
    assert not second["feasible"] and second["trigger"] == "new_map:kept"
    assert second["expected_time_s"] is None and second["t_s"] == 86400.0
    assert m["failure"].startswith("left_region") and m["execution_time_s"] > 86400.0
    assert np.isfinite(m["expected_time_last_s"])  # from the last feasible plan
