"""Manoeuvring obstacles in the truth (issue 24): coordinated turns on their circles, the
switching chain's sojourn statistics, seeding, and the configuration's checks."""

import numpy as np
import pytest

from auvsim.config.schema import ConfigError, compose
from auvsim.world.obstacle_motion import (
    constant_turn_rates,
    simulate_turning,
    switching_turn_rates,
)
from auvsim.world.truth import TruthWorld, simulate_cv
from planner.tracking.imm import ct_step


def _scenario(*overrides):
    return compose(["scenario=open_water", "scenario.current.kind=none", *overrides]).scenario


def test_a_turn_without_noise_stays_on_its_circle():
    """v = 0.2 m/s, ω = +0.01 rad/s: a counter-clockwise circle of radius 20 m about the
    point 20 m to the left of the heading; the onboard CT step (planner.tracking.imm) agrees."""
    x0 = np.array([[100.0, 50.0, 0.2, 0.0]])
    rates = np.full((700, 1), 0.01)
    track = simulate_turning(x0, rates, 0.0, 1.0, np.random.default_rng(0))
    centre = np.array([100.0, 70.0])
    np.testing.assert_allclose(np.hypot(*(track[:, 0, :2] - centre).T), 20.0, atol=1e-9)
    t = np.arange(701.0)
    np.testing.assert_allclose(track[:, 0, 0], 100.0 + 20.0 * np.sin(0.01 * t), atol=1e-9)
    np.testing.assert_allclose(track[:, 0, 1], 70.0 - 20.0 * np.cos(0.01 * t), atol=1e-9)
    onboard = ct_step(np.append(x0[0], 0.01), 700.0)
    np.testing.assert_allclose(onboard[:4], track[-1, 0], atol=1e-9)


def test_turning_noise_is_drawn_as_the_cv_noise():
    """With ω = 0 the turning simulator is the CV simulator, draw for draw."""
    x0 = np.array([[0.0, 0.0, 0.1, 0.05], [5.0, 5.0, -0.1, 0.0]])
    cv = simulate_cv(x0, 0.01, 1.0, 50, np.random.default_rng(4))
    turn = simulate_turning(x0, np.zeros((50, 2)), 0.01, 1.0, np.random.default_rng(4))
    np.testing.assert_allclose(turn, cv, atol=1e-12)


def _runs(column: np.ndarray) -> tuple[list[int], list[int]]:
    """Lengths of the straight (ω = 0) and turning runs of one obstacle, ends cut off."""
    change = np.flatnonzero(np.diff(column != 0.0)) + 1
    edges = np.concatenate([[0], change, [column.size]])
    straight, turn = [], []
    for a, b in zip(edges[1:-2], edges[2:-1], strict=True):  # whole runs only
        (turn if column[a] != 0.0 else straight).append(b - a)
    return straight, turn


def test_switching_sojourns_and_rates_follow_the_chain():
    """200 boats over 5000 s: exponential sojourns with the given means (150 s straight,
    100 s turning), rates in ±[0.005, 0.02], both signs, and the stationary share of turning."""
    rngs = np.random.default_rng(11).spawn(200)
    rates = switching_turn_rates(rngs, 5000, 1.0, 150.0, 100.0, (0.005, 0.02))
    straight, turn = [], []
    for k in range(rates.shape[1]):
        s, t = _runs(rates[:, k])
        straight += s
        turn += t
    # About 4000 runs each: the mean of an exponential has a standard error of mean/sqrt(n).
    assert np.mean(straight) == pytest.approx(150.0, rel=0.05)
    assert np.mean(turn) == pytest.approx(100.0, rel=0.05)
    assert np.std(straight) == pytest.approx(150.0, rel=0.08)  # exponential: std = mean
    assert np.mean(rates != 0.0) == pytest.approx(0.4, abs=0.02)
    on = np.abs(rates[rates != 0.0])
    assert on.min() >= 0.005 and on.max() <= 0.02
    assert np.mean(on) == pytest.approx(0.0125, rel=0.03)
    assert np.mean(rates[rates != 0.0] > 0) == pytest.approx(0.5, abs=0.05)


def test_constant_turns_draw_one_rate_per_obstacle():
    rates = constant_turn_rates(np.random.default_rng(2).spawn(50), 30, (0.005, 0.02))
    assert np.all(rates == rates[0])
    assert np.all((np.abs(rates[0]) >= 0.005) & (np.abs(rates[0]) <= 0.02))
    assert 10 < np.sum(rates[0] > 0) < 40


def test_worlds_share_layout_and_noise_across_motions_and_repeat_per_seed():
    base = [
        "scenario.obstacles.random.speeds_mps=[0.2,0.2,0.15]",
        "scenario.obstacles.random.spawn_box=[150,150,400,400]",
    ]
    cv = TruthWorld.generate(_scenario(*base), seed=3)
    sw = TruthWorld.generate(_scenario(*base, "scenario.obstacles.motion=switching"), seed=3)
    again = TruthWorld.generate(_scenario(*base, "scenario.obstacles.motion=switching"), seed=3)
    np.testing.assert_array_equal(cv.obstacle_track[0], sw.obstacle_track[0])  # same layout
    np.testing.assert_array_equal(sw.obstacle_track, again.obstacle_track)
    assert not np.allclose(cv.obstacle_track[-1], sw.obstacle_track[-1])
    # A CV world ignores the manoeuvre keys (it draws nothing from their stream).
    cv2 = TruthWorld.generate(
        _scenario(*base, "scenario.obstacles.turn_rate_range_rad_s=[0.1,0.2]"), seed=3
    )
    np.testing.assert_array_equal(cv.obstacle_track, cv2.obstacle_track)
    speed = np.hypot(*sw.obstacle_track[..., 2:4].T)
    assert np.all(np.abs(speed - np.array([0.2, 0.2, 0.15])[:, None]) < 0.05)  # turns keep speed


def test_explicit_ct_obstacle_turns_at_its_own_rate():
    sc = _scenario(
        "scenario.obstacles.motion=ct",
        "scenario.obstacles.q=0",
        "scenario.obstacles.explicit=[{x:250,y:250,vx:0.2,vy:0,radius:5,turn_rate_rad_s:-0.01}]",
    )
    w = TruthWorld.generate(sc, seed=0)
    quarter = 0.5 * np.pi / 0.01
    np.testing.assert_allclose(
        w.obstacle_states(quarter)[0], [270, 230, 0, -0.2], atol=1e-3
    )  # (linear between 1 s samples)


def test_the_manoeuvring_scenario_switches():
    w = TruthWorld.generate(compose(["scenario=manoeuvring_obstacles"]).scenario, seed=0)
    heading = np.unwrap(np.arctan2(w.obstacle_track[..., 3], w.obstacle_track[..., 2]), axis=0)
    rate = np.diff(heading, axis=0)  # rad per 1 s step (plus the Eq. 7 noise's wiggle)
    turning = np.abs(rate) > 0.004
    assert 0.2 < turning.mean() < 0.6
    assert np.all(np.abs(np.diff(turning.astype(int), axis=0)).sum(axis=0) >= 6)


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("scenario.obstacles.motion=zigzag", "accepted: cv, ct, switching"),
        ("scenario.obstacles.turn_rate_range_rad_s=[0.02,0.01]", "low <= high"),
        ("scenario.obstacles.mean_turn_s=0", "scenario.obstacles.mean_turn_s"),
        ("tracker.obstacle_model=kalman", "accepted: cv, imm"),
    ],
)
def test_bad_manoeuvre_and_tracker_keys_are_one_clear_line(override, needle):
    with pytest.raises(ConfigError) as err:
        compose(["scenario=manoeuvring_obstacles", override])
    assert needle in str(err.value) and "\n" not in str(err.value)
