"""Resets prepared ahead (AUVOceanEnv.prepare_reset) and the preparing vector-env worker
(auvsim.envs.vector): the episodes are those of plain resets, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import auvsim.envs  # noqa: E402, F401  (registers the ids)
from auvsim.envs import GreedyHeadingPolicy  # noqa: E402
from auvsim.envs.vector import make_vector_env, preparing_worker  # noqa: E402

SHORT = ["mission.max_time_s=40"]  # episodes of 8 decision periods: resets come quickly


def _episodes(env, steps, prepare_slices):
    """Observations, rewards and world seeds over ``steps`` steps with auto-resets;
    ``prepare_slices(i)`` slices of the next episode prepared before step i."""
    policy = GreedyHeadingPolicy(env.action_space)
    obs, info = env.reset(seed=5)
    out, seeds, used = [], [info["world_seed"]], 0
    for i in range(steps):
        for _ in range(prepare_slices(i)):
            env.unwrapped.prepare_reset()
        obs, reward, term, trunc, info = env.step(policy(obs))
        out.append(
            (obs["pose"].copy(), obs["obstacles"].copy(), obs["current_grid"].copy(), reward)
        )
        if term or trunc:
            prepared = env.unwrapped._next
            obs, info = env.reset()
            seeds.append(info["world_seed"])
            used += prepared is not None and env.unwrapped.mission is prepared.mission
    return out, seeds, used


def test_a_prepared_reset_gives_the_episode_of_a_plain_one():
    plain = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    ahead = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    a, seeds_a, used_a = _episodes(plain, 30, lambda i: 0)
    # all of the next episode prepared at once on some steps, a few slices or none on others
    b, seeds_b, used_b = _episodes(ahead, 30, lambda i: 400 if i % 3 == 0 else i % 5)
    assert used_a == 0 and used_b >= 2  # the prepared episodes were flown
    assert seeds_a == seeds_b and len(set(seeds_a)) == len(seeds_a) >= 3
    for (pa, oa, ca, ra), (pb, ob, cb, rb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(pa, pb)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ca, cb)
        assert ra == rb


def test_preparation_runs_in_slices_and_a_seeded_reset_discards_it():
    env = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    u = env.unwrapped
    assert u.prepare_reset() is False  # nothing before the first reset
    env.reset(seed=1)
    slices = 0
    while u.prepare_reset():
        slices += 1
    # config, world, mission, then one slice per pre-departure second (presense_s = 200 s)
    assert slices == 3 + int(u.cfg.mission.presense_s)
    assert u.prepare_reset() is False  # done: nothing left until the next reset
    predicted = u._next.seed
    # An explicit seed other than the prepared one: that world, exactly as without preparing.
    _, info = env.reset(seed=2)
    assert info["world_seed"] == 2 != predicted and u._next is None
    fresh = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    fresh.reset(seed=1)
    o2, _ = fresh.reset(seed=2)
    np.testing.assert_array_equal(env.unwrapped._observation()["obstacles"], o2["obstacles"])


def test_a_recording_env_prepares_nothing(tmp_path):
    env = gym.make("auvsim/OpenWater-v0", overrides=SHORT, record=str(tmp_path))
    env.reset(seed=0)
    assert env.unwrapped.prepare_reset() is False
    env.close()


def test_make_vector_env_rejects_a_bad_count():
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        make_vector_env(0)


@pytest.mark.slow
def test_the_preparing_worker_gives_the_plain_workers_episodes_and_prepares():
    def run(prepare):
        venv = make_vector_env(2, "open_water", prepare_resets=prepare, overrides=SHORT)
        try:
            policy = GreedyHeadingPolicy(venv.single_action_space)
            obs, _ = venv.reset(seed=[7, 8])
            poses, rewards, progress = [], [], []
            for _ in range(30):  # three or four episodes per env, auto-reset
                obs, r, term, trunc, _ = venv.step(policy(obs))
                poses.append(obs["pose"].copy())
                rewards.append(r.copy())
                progress.append(venv.get_attr("prepared_seconds"))
            return np.array(poses), np.array(rewards), progress
        finally:
            venv.close()

    poses_a, rewards_a, progress_a = run(False)
    poses_b, rewards_b, progress_b = run(True)
    np.testing.assert_array_equal(poses_a, poses_b)
    np.testing.assert_array_equal(rewards_a, rewards_b)
    assert all(p == (0, 0) for p in progress_a)  # Gymnasium's worker prepares nothing
    assert max(max(p) for p in progress_b) > 0  # ours prepared while it waited


def test_the_preparing_worker_has_the_signature_asyncvectorenv_requires():
    import inspect

    from gymnasium.vector.async_vector_env import _async_worker

    assert len(inspect.signature(preparing_worker).parameters) == len(
        inspect.signature(_async_worker).parameters
    )


def test_the_env_runs_the_compiled_em_the_mission_the_numpy_one():
    from auvsim.config.prepare import prepare
    from auvsim.onboard.builder import build_onboard

    env = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    env.reset(seed=0)
    onboard = env.unwrapped.mission.onboard
    assert onboard.obstacle_tracker.compiled and onboard.vortex_tracker.compiled
    off = gym.make("auvsim/OpenWater-v0", overrides=[*SHORT, "tracker.compiled_em=false"])
    off.reset(seed=0)
    assert not off.unwrapped.mission.onboard.obstacle_tracker.compiled
    cfg, world, _ = prepare(["scenario=open_water", "mission.record=false"])
    mission_onboard = build_onboard(cfg, world)
    assert not mission_onboard.obstacle_tracker.compiled
    assert not mission_onboard.vortex_tracker.compiled
