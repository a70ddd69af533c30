"""Tests of the optimality-gap command (issue 5, "Optimality gap" acceptance)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "helpers"))
from acceptance import worlds  # noqa: E402

from auvsim.experiment.optimality import _split_args

pytest.importorskip("hj_reachability")


def test_split_args_keeps_hydra_overrides():
    own, rest = _split_args(["scenario=open_water", "grid_n=101", "seed=3", "seeds=2"])
    assert own == {"grid_n": "101", "seeds": "2"}
    assert rest == ["scenario=open_water", "seed=3"]


def test_bad_own_argument_exits_2(capsys):
    from auvsim.experiment.optimality import main

    assert main(["scenario=open_water", "grid_n=abc"]) == 2
    assert "grid_n" in capsys.readouterr().err


@pytest.mark.slow
def test_uniform_current_gap_against_zermelo():
    """A uniform current: T* is the closed form, and FCP (a straight spline) reaches it."""
    from auvsim.config.schema import compose
    from auvsim.experiment.optimality import optimality_gap
    from auvsim.world.truth import TruthWorld
    from planner.optimal import zermelo_uniform_time

    cfg = compose(
        [
            "scenario=open_water",
            "scenario.current.kind=uniform",
            "scenario.current.velocity=[0.3,-0.2]",
        ]
    )
    world = TruthWorld.generate(cfg.scenario, 0)
    r = optimality_gap(cfg, world, grid_n=101)
    closed = zermelo_uniform_time(world.start, world.goal, (0.3, -0.2), world.speed_mps)
    assert r.level_set_time_s == pytest.approx(closed, rel=0.005)
    assert r.fcp_expected_time_s == pytest.approx(closed, rel=0.005)
    assert r.fcp_true_time_s == pytest.approx(r.fcp_expected_time_s, rel=1e-6)


@pytest.mark.slow
def test_median_gap_on_seeded_open_water_worlds(capsys):
    """Issue 5: the median of T_FCP / T* over 10 seeded open_water worlds is <= 1.03 (2 worlds
    unless ``AUVSIM_ACCEPTANCE=full``: 30 s of level sets each)."""
    from auvsim.experiment.optimality import main

    n = len(worlds(full=10, default=2))
    assert main(["scenario=open_water", "seed=0", f"seeds={n}", "grid_n=151"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines() if x.startswith("{")]
    per_world = [x for x in lines if "ratio" in x]
    summary = lines[-1]
    assert len(per_world) == n
    ratios = np.array([w["ratio"] for w in per_world])
    # T* is a lower bound of every feasible path's time, up to the grid error (< 0.5 % here).
    assert ratios.min() > 0.995
    assert summary["median_ratio"] == pytest.approx(np.median(ratios))
    assert summary["median_ratio"] <= 1.03
