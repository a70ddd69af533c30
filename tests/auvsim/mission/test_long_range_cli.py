"""``python -m auvsim.run scenario=med_eddies``: bad departure days and a full 2-day mission."""

from __future__ import annotations

import json

import pytest

from auvsim.run import main


def test_a_seed_that_is_not_a_departure_day_is_bad_input(tmp_path, capsys):
    run_dir = tmp_path / "run"
    rc = main(["scenario=med_eddies", "seed=90", f"hydra.run.dir={run_dir}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and "accepted 6..82" in err[0] and err[0].startswith("error: ")
    assert not run_dir.exists()


def test_an_out_of_range_long_range_key_is_refused(tmp_path, capsys):
    rc = main(["scenario=med_eddies", "scenario.long_range.step_s=0",
               f"hydra.run.dir={tmp_path / 'run'}"])  # fmt: skip
    assert rc == 2
    assert "scenario.long_range.step_s" in capsys.readouterr().err


@pytest.mark.slow
def test_fcp_flies_to_the_goal_and_expects_its_time(tmp_path):
    run_dir = tmp_path / "run"
    rc = main(["scenario=med_eddies", "seed=30", "planner=fcp", "quiet=true",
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
