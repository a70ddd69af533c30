"""tracker.obstacle_model (issue 24): the builder's choice of obstacle tracker and its IMM
settings, taken from the scenario's manoeuvre model as the CV tracker's q is."""

import numpy as np
import pytest

from auvsim.config.schema import compose
from auvsim.onboard.builder import build_onboard
from auvsim.world.truth import TruthWorld
from planner.tracking.tracks import ObstacleTracker


def _onboard(*overrides):
    cfg = compose(["scenario=manoeuvring_obstacles", "mission.record=false", *overrides])
    return build_onboard(cfg, TruthWorld.generate(cfg.scenario, int(cfg.seed)))


def test_the_default_is_the_papers_cv_tracker():
    assert type(_onboard().obstacle_tracker) is ObstacleTracker


def test_imm_takes_the_scenarios_chain_and_turn_rate_prior():
    from planner.tracking.imm import IMMObstacleTracker

    trk = _onboard(
        "tracker.obstacle_model=imm",
        "scenario.obstacles.mean_straight_s=80",
        "scenario.obstacles.turn_rate_range_rad_s=[0.01,0.03]",
    ).obstacle_tracker
    assert isinstance(trk, IMMObstacleTracker)
    s = trk.imm_settings
    assert (s.mean_straight_s, s.mean_turn_s) == (80.0, 100.0)
    # E[ω²] of a rate uniform in ±[0.01, 0.03]: (0.01² + 0.01·0.03 + 0.03²) / 3.
    assert s.turn_rate_std_rad_s == pytest.approx(np.sqrt(13e-4 / 3), rel=1e-12)
    assert trk.settings.q == pytest.approx(3e-4)
