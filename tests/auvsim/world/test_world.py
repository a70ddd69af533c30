"""Truth world: CV motion, Eq. 7 process noise statistics, determinism, the current cap."""

import numpy as np
import pytest

from auvsim.config.schema import compose
from auvsim.world.truth import TRUTH_HORIZON_S, RandomStreams, TruthWorld, simulate_cv
from planner.currents.fields import max_speed_on_grid
from planner.tracking.tracks import cv_process_noise, cv_transition


def _scenario(*overrides):
    return compose(["scenario=open_water", *overrides]).scenario


def test_centres_move_as_x0_plus_vt_without_noise():
    sc = _scenario(
        "scenario.current.vortices=[{x:100,y:200,vx:0.1,vy:-0.05,gamma:150,delta:50}]",
        "scenario.current.q_centre=0",
        "scenario.current.q_gamma=0",
        "scenario.current.q_delta=0",
        "scenario.obstacles.explicit=[{x:300,y:100,vx:-0.08,vy:0.06,radius:5}]",
        "scenario.obstacles.q=0",
    )
    world = TruthWorld.generate(sc, seed=1)
    for t in (0.0, 0.5, 123.4, 600.0, 700.0):  # 700 s: CV extrapolation past the horizon
        v = world.vortex_states(t)[0]
        np.testing.assert_allclose(v[:2], [100 + 0.1 * t, 200 - 0.05 * t], atol=1e-9)
        np.testing.assert_allclose(v[4:], [150, 50])
        o = world.obstacle_states(t)[0]
        np.testing.assert_allclose(o[:2], [300 - 0.08 * t, 100 + 0.06 * t], atol=1e-9)
    # The field is the Lamb-Oseen vortex at the moved centre: zero at the centre.
    np.testing.assert_allclose(
        world.current.velocity(np.array([160.0, 170.0]), 600.0), 0, atol=1e-12
    )


def test_process_noise_covariance_matches_eq7():
    """Empirical covariance of n CV steps equals sum_i F^i Q F^iT (Eq. 7, 23)."""
    q, dt, n, k = 0.02, 1.0, 20, 40000
    rng = np.random.default_rng(0)
    x = simulate_cv(np.zeros((k, 4)), q, dt, n, rng)[-1]
    f, qm = cv_transition(dt), cv_process_noise(dt, q)
    expected = sum(
        np.linalg.matrix_power(f, i) @ qm @ np.linalg.matrix_power(f, i).T for i in range(n)
    )
    emp = np.cov(x.T)
    # Standard error of a variance estimate ~ sqrt(2/k) relative: 0.7 %; allow 4 %.
    np.testing.assert_allclose(np.diag(emp), np.diag(expected), rtol=0.04)
    assert abs(emp[0, 2] - expected[0, 2]) < 0.04 * expected[0, 2]
    assert abs(emp[0, 1]) < 0.02 * expected[0, 0]  # axes independent


def test_world_noise_over_seeds_matches_eq7():
    """Over many seeds of the whole world, the obstacle's position spread matches Eq. 7."""
    sc = _scenario(
        "scenario.current.kind=none",
        "scenario.obstacles.explicit=[{x:250,y:250,vx:0.05,vy:0,radius:5}]",
        "scenario.obstacles.q=0.01",
    )
    t = 50
    pos = np.array([TruthWorld.generate(sc, s).obstacle_states(t)[0] for s in range(400)])
    f, qm = cv_transition(1.0), cv_process_noise(1.0, 0.01)
    expected = sum(
        np.linalg.matrix_power(f, i) @ qm @ np.linalg.matrix_power(f, i).T for i in range(t)
    )
    np.testing.assert_allclose(
        pos[:, :2].mean(0), [250 + 0.05 * t, 250], atol=4 * np.sqrt(expected[0, 0] / 400)
    )
    # 400 samples: relative standard error of a variance ~7 %; allow 25 %.
    np.testing.assert_allclose(pos[:, :2].var(0), [expected[0, 0], expected[1, 1]], rtol=0.25)


def test_same_seed_same_truth_and_env_seed_varies_noise_only():
    sc = compose(["scenario=dynamic_obstacles"]).scenario
    a = TruthWorld.generate(sc, 3)
    b = TruthWorld.generate(sc, 3)
    np.testing.assert_array_equal(a.vortex_track, b.vortex_track)
    np.testing.assert_array_equal(a.obstacle_track, b.obstacle_track)
    c = TruthWorld.generate(sc, 3, env_seed=99)
    np.testing.assert_array_equal(a.obstacle_track[0], c.obstacle_track[0])  # same layout
    assert np.abs(a.obstacle_track[-1] - c.obstacle_track[-1]).max() > 1e-3  # other noise
    d = TruthWorld.generate(sc, 4)
    assert np.abs(a.obstacle_track[0] - d.obstacle_track[0]).max() > 1.0


def test_streams_are_independent_and_reproducible():
    s = RandomStreams(5)
    assert s.generator("sonar").random() == RandomStreams(5).generator("sonar").random()
    assert s.generator("sonar").random() != s.generator("hadcp").random()
    with pytest.raises(ValueError, match="unknown RNG stream"):
        s.generator("nope")


@pytest.mark.parametrize("seed", range(5))
def test_random_vortices_respect_the_speed_cap_and_drift(seed):
    sc = _scenario()
    world = TruthWorld.generate(sc, seed)
    for t in (0.0, 500.0, 1000.0):
        assert max_speed_on_grid(world.current, (0, 0), (500, 500), t, n=151) < 0.6
    v0 = world.vortex_states(0.0)
    np.testing.assert_allclose(np.hypot(v0[:, 2], v0[:, 3]), 0.1, rtol=1e-12)
    assert world.n_vortices == 4


def test_the_world_of_a_seed_does_not_depend_on_the_mission_length():
    """A pure function of (scenario, seed): the run (max_time_s + 100 s) and the optimality
    command used to draw different worlds for the same seed."""
    from auvsim.config.prepare import prepare

    short, world_short, _ = prepare(["scenario=replanning", "seed=2", "mission.max_time_s=500"])
    _, world_long, _ = prepare(["scenario=replanning", "seed=2", "mission.max_time_s=5000"])
    direct = TruthWorld.generate(short.scenario, 2)
    for w in (world_long, direct):
        for t in (0.0, 250.0, 499.0, 3000.0):
            np.testing.assert_array_equal(w.vortex_states(t), world_short.vortex_states(t))
            np.testing.assert_array_equal(w.obstacle_states(t), world_short.obstacle_states(t))
    # Past the sampled horizon the truth carries on at constant velocity.
    t_end = TRUTH_HORIZON_S
    v_end = world_long.obstacle_states(t_end)
    np.testing.assert_allclose(
        world_long.obstacle_states(t_end + 100.0)[:, :2], v_end[:, :2] + 100.0 * v_end[:, 2:]
    )


@pytest.mark.parametrize(
    "overrides",
    [
        ["scenario=open_water"],  # drawn vortices under the speed cap, random obstacles
        ["scenario=dynamic_obstacles", "scenario.obstacles.motion=ct"],  # turning obstacles
        ["scenario=luxi"],  # a chart, tide-drifting eddies
    ],
)
def test_a_world_generated_in_pieces_is_the_world_generated_at_once(overrides):
    from auvsim.world.obstacle_motion import TURNING_STEPS_PER_SLICE
    from auvsim.world.truth import STEPS_PER_SLICE, drain, simulate_cv_steps

    sc = compose(overrides).scenario
    pieces = TruthWorld.generate_steps(sc, 3, env_seed=8)
    other = TruthWorld.generate_steps(sc, 4)  # interleaved: the pieces share no state
    n_pauses = 0
    while True:
        try:
            next(pieces)
        except StopIteration as done:
            world = done.value
            break
        n_pauses += 1
        next(other, None)
    whole = TruthWorld.generate(sc, 3, env_seed=8)
    for name in ("times_s", "vortex_track", "obstacle_track", "obstacle_radii", "start", "goal"):
        np.testing.assert_array_equal(getattr(world, name), getattr(whole, name))
    xy = np.array([[100.0, 150.0], [400.0, 250.0]])
    np.testing.assert_array_equal(
        world.current.velocity(xy, 321.0), whole.current.velocity(xy, 321.0)
    )
    # the vortices' simulation pauses at least every 250 of its steps (STEPS_PER_SLICE), a
    # turning obstacles' every 50 (TURNING_STEPS_PER_SLICE): pieces of about a millisecond
    assert STEPS_PER_SLICE <= 250 and TURNING_STEPS_PER_SLICE <= 50
    n_steps = int(np.ceil(TRUTH_HORIZON_S / float(sc.current.truth_dt_s)))
    expected = n_steps // 250
    if sc.obstacles.motion != "cv":
        n_obstacle_steps = int(np.ceil(TRUTH_HORIZON_S / float(sc.obstacles.truth_dt_s)))
        expected += n_obstacle_steps // 50
    assert n_pauses >= expected
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    x0 = np.array([[0.0, 0.0, 0.3, -0.1]])
    steps = simulate_cv_steps(x0, 0.01, 1.0, 2 * STEPS_PER_SLICE + 7, rng_a)
    assert sum(1 for _ in iter(lambda: next(steps, "end"), "end")) == 2
    np.testing.assert_array_equal(
        drain(simulate_cv_steps(x0, 0.01, 1.0, 2 * STEPS_PER_SLICE + 7, rng_b)),
        simulate_cv(x0, 0.01, 1.0, 2 * STEPS_PER_SLICE + 7, np.random.default_rng(0)),
    )


def test_the_worlds_of_seed_0_are_the_worlds_every_committed_result_was_made_in():
    """A fingerprint of two worlds (values to 1e-9, taken when they were last checked to be
    the earlier code's to the bit): a change to how worlds are drawn or simulated, in one
    piece or resumable, would change every committed result and must fail here first."""
    w = TruthWorld.generate(_scenario(), 0)
    np.testing.assert_allclose(
        w.vortex_track[[1, 1000, -1], 0, :],
        [
            [427.163533068, 176.633619765, -0.012246043, 0.098716274, -127.46271647, 57.733813765],
            [418.374073166, 269.074004019, -0.010969688, 0.084954194, -128.078888305, 58.148413394],
            [402.61137338, 470.907553307, -0.000971012, 0.078892938, -129.204615522, 58.709781563],
        ],
        rtol=1e-9,
        atol=1e-9,
    )
    sc = compose(["scenario=dynamic_obstacles", "scenario.obstacles.motion=ct"]).scenario
    np.testing.assert_allclose(
        TruthWorld.generate(sc, 0).obstacle_track[[1, 1000, -1], 0, :],
        [
            [268.73086326, 267.725520169, 0.013485381, 0.078818612],
            [268.380186962, 261.336897334, 0.055463878, 0.061750147],
            [259.77589956, 265.253214217, 0.051762638, 0.015164394],
        ],
        rtol=1e-9,
        atol=1e-9,
    )
