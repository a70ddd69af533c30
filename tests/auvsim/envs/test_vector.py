"""Resets prepared ahead (AUVOceanEnv.prepare_reset), the preparing vector-env worker and the
grouped vector env (auvsim.envs.vector): the episodes are those of plain resets and of a
SyncVectorEnv, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import auvsim.envs  # noqa: E402, F401  (registers the ids)
from auvsim.envs import GreedyHeadingPolicy  # noqa: E402
from auvsim.envs.vector import GroupedVectorEnv, make_vector_env, preparing_worker  # noqa: E402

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
    phases: list[str] = []  # what each call worked on
    more = True
    while more:
        nxt, before = u._next, u.prepared_seconds
        if nxt is None or nxt.world is None or nxt.onboard is None or nxt.mission is None:
            phases.append(
                "config" if nxt is None
                else "world" if nxt.world is None
                else "onboard" if nxt.onboard is None
                else "mission"
            )  # fmt: skip
            more = u.prepare_reset()
        else:
            more = u.prepare_reset()
            advanced = u.prepared_seconds == before + 1
            phases.append("second" if advanced else "pause" if more else "sensed")
    # the config, the world in pieces, the onboard system, the rest of the mission, then the
    # pre-departure seconds (presense_s = 200 s), each H-ADCP second's sweep (every 10 s, 36
    # bearings) cut in pieces of 8 bearings: 4 of measuring, 4 of marking the coverage map
    # and the tracker's update after the last; then the call that finds the sensing over
    n_world = phases.count("world")
    assert (
        phases[0] == "config" and n_world >= 10 and phases[1 : 1 + n_world] == ["world"] * n_world
    )
    assert phases[1 + n_world : 3 + n_world] == ["onboard", "mission"]
    rest = phases[3 + n_world :]
    assert rest.count("second") == int(u.cfg.mission.presense_s) and rest[-1] == "sensed"
    sweeps = int(u.cfg.mission.presense_s / u.cfg.scenario.sensors.hadcp.period_s)
    assert rest.count("pause") == sweeps * (4 + 4 + 1)
    assert u.prepared_seconds == int(u.cfg.mission.presense_s)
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
    with pytest.raises(
        ValueError, match=r"envs_per_worker must be an integer in \[1, num_envs=4\]"
    ):
        make_vector_env(4, envs_per_worker=0)
    with pytest.raises(
        ValueError, match=r"num_envs \(4\) must be a multiple of envs_per_worker \(3\)"
    ):
        make_vector_env(4, envs_per_worker=3)


#: The metrics of an episode's last step measured in wall or CPU time (they differ run to run).
WALL_TIME_KEYS = {"wall_s", "planning_cpu_s", "compile_s"}


def _sync(n):
    from functools import partial

    from auvsim.envs.vector import _make_env

    return gym.vector.SyncVectorEnv([partial(_make_env, "open_water", {"overrides": SHORT})] * n)


@pytest.mark.slow
@pytest.mark.parametrize("prepare", [True, False])
def test_the_grouped_vector_env_gives_a_sync_vector_envs_results(prepare):
    """4 envs, 2 per worker, against SyncVectorEnv: observations, rewards, flags and infos over
    25 steps with auto-resets (8-step episodes) are equal; a kept observation is not
    overwritten by the next step; the workers prepared the next episodes (or did not).
    (Mutations: the auto-reset flag never cleared -> a second reset, reward 0; one shared
    observation buffer -> the kept one changes; no preparing -> prepared_seconds all 0.)"""
    grouped = make_vector_env(
        4, "open_water", envs_per_worker=2, prepare_resets=prepare, overrides=SHORT
    )
    sync = _sync(4)
    try:
        assert isinstance(grouped, GroupedVectorEnv) and grouped.num_envs == 4
        assert grouped.observation_space == sync.observation_space
        assert grouped.action_space == sync.action_space
        policy = GreedyHeadingPolicy(grouped.single_action_space)
        og, ig = grouped.reset(seed=3)
        os_, is_ = sync.reset(seed=3)
        assert list(ig["world_seed"]) == [3, 4, 5, 6] == list(is_["world_seed"])
        resets, prepared, kept = 0, 0, None
        for i in range(25):
            action = policy(og)
            og, rg, tg, trg, ig = grouped.step(action)
            os_, rs, ts, trs, is_ = sync.step(action)
            for key in os_:
                np.testing.assert_array_equal(og[key], os_[key], err_msg=f"{key}, step {i}")
            np.testing.assert_array_equal(rg, rs)
            np.testing.assert_array_equal(tg, ts)
            np.testing.assert_array_equal(trg, trs)
            assert sorted(ig) == sorted(is_)
            for key in is_:
                if key.lstrip("_") not in WALL_TIME_KEYS:
                    np.testing.assert_array_equal(ig[key], is_[key], err_msg=f"info {key}")
            resets += int(np.sum(tg | trg))
            prepared = max(prepared, *grouped.get_attr("prepared_seconds"))
            if i == 3:
                kept = (og["pose"], og["pose"].copy())
        assert resets >= 8  # two or three episodes per env
        np.testing.assert_array_equal(kept[0], kept[1])
        assert (prepared > 0) is prepare
    finally:
        grouped.close()
        sync.close()


def test_a_grouped_workers_error_is_raised_in_the_parent_with_its_reason():
    grouped = make_vector_env(2, "open_water", envs_per_worker=2, overrides=SHORT)
    try:
        grouped.reset(seed=0)
        bad = np.full(grouped.action_space.shape, np.nan, np.float32)
        with pytest.raises(
            RuntimeError, match="worker failed: ValueError: action must be a finite"
        ):
            grouped.step(bad)
        assert grouped.closed
        with pytest.raises(RuntimeError, match="closed GroupedVectorEnv"):
            grouped.step(bad)
    finally:
        grouped.close()


@pytest.mark.parametrize("prepare", [False, True])
def test_worker_timings_account_for_a_pause_of_the_parent(prepare):
    """The parent sleeps 0.3 s between two steps: each worker's waiting (or preparing) grows
    by at least that, its stepping by the step, and the parts fit in the elapsed time; a
    worker that prepares nothing has preparing_s 0. (Mutations: the recv's time booked as
    stepping -> the waiting bound fails; preparing counted without preparers -> nonzero.)"""
    import time

    grouped = make_vector_env(
        4, "open_water", envs_per_worker=2, prepare_resets=prepare, overrides=SHORT
    )
    try:
        obs, _ = grouped.reset(seed=0)
        policy = GreedyHeadingPolicy(grouped.single_action_space)
        obs, *_ = grouped.step(policy(obs))
        before = grouped.worker_timings()
        time.sleep(0.3)
        obs, *_ = grouped.step(policy(obs))
        after = grouped.worker_timings()
        assert len(before) == len(after) == 2
        for a, b in zip(before, after, strict=True):
            d = {k: b[k] - a[k] for k in a}
            assert d["waiting_s"] + d["preparing_s"] >= 0.3
            assert 0.0 < d["stepping_s"] < d["elapsed_s"]
            parts = ("waiting_s", "preparing_s", "stepping_s", "resetting_s")
            assert sum(d[k] for k in parts) <= d["elapsed_s"]
            if not prepare:
                assert b["preparing_s"] == 0.0 and d["waiting_s"] >= 0.3
    finally:
        grouped.close()


def test_worker_timings_book_the_auto_resets_apart_from_the_steps():
    """8-step episodes: within 12 vector steps every env auto-resets once, and that time is
    resetting_s, not stepping_s (unprepared resets: 200 s of pre-departure sensing each, so
    the resets' share is a large one). (Mutation: the auto-reset booked as stepping ->
    resetting_s stays 0.)"""
    grouped = make_vector_env(
        4, "open_water", envs_per_worker=2, prepare_resets=False, overrides=SHORT
    )
    try:
        obs, _ = grouped.reset(seed=0)
        policy = GreedyHeadingPolicy(grouped.single_action_space)
        before = grouped.worker_timings()
        resets = np.zeros(4, int)
        for _ in range(12):
            obs, _, term, trunc, _ = grouped.step(policy(obs))
            resets += term | trunc
        after = grouped.worker_timings()
        assert (resets >= 1).all()  # every env's episode ended, so each worker auto-reset
        for a, b in zip(before, after, strict=True):
            reset_s, step_s = b["resetting_s"] - a["resetting_s"], b["stepping_s"] - a["stepping_s"]
            assert reset_s > 0.0 and step_s > 0.0
            assert reset_s > 0.1 * step_s  # a 200 s pre-sensing reset against 8 quick steps
    finally:
        grouped.close()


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


def test_a_grouped_worker_that_dies_is_named_with_its_exit_code():
    """A worker killed between steps (SIGKILL, as the out-of-memory killer does): the next step
    raises with the worker and its exit code, and the vector env is closed, nothing hangs.
    (Mutation: the send to the dead worker not caught -> a bare BrokenPipeError.)"""
    import os
    import signal

    grouped = make_vector_env(4, "open_water", envs_per_worker=2, overrides=SHORT)
    try:
        obs, _ = grouped.reset(seed=0)
        assert len(grouped.processes) == 2 and all(p.is_alive() for p in grouped.processes)
        victim = grouped.processes[1]
        os.kill(victim.pid, signal.SIGKILL)
        victim.join(timeout=5.0)
        policy = GreedyHeadingPolicy(grouped.single_action_space)
        with pytest.raises(RuntimeError, match=r"worker 1 died \(exit code -9\)"):
            grouped.step(policy(obs))
        assert grouped.closed
    finally:
        grouped.close()


def test_a_grouped_workers_row_writer_writes_what_gymnasiums_writer_writes():
    from gymnasium import spaces
    from gymnasium.vector.utils import (
        batch_space,
        create_shared_memory,
        iterate,
        read_from_shared_memory,
        write_to_shared_memory,
    )

    from auvsim.envs.vector import _row_writer

    env = gym.make("auvsim/OpenWater-v0", overrides=SHORT)
    obs, _ = env.reset(seed=3)
    other = spaces.Tuple((spaces.Box(-1.0, 1.0, (2,)), spaces.Discrete(3)))  # the fallback
    for space, value in ((env.observation_space, obs), (other, (np.array([0.5, -0.25]), 2))):
        ours, theirs = create_shared_memory(space, n=4), create_shared_memory(space, n=4)
        _row_writer(space, ours, 2, 4)(1, value)  # env 1 of the worker whose rows start at 2
        write_to_shared_memory(space, 3, value, theirs)
        batched = batch_space(space, 4)
        rows = [
            [
                spaces.flatten(space, r)
                for r in iterate(batched, read_from_shared_memory(space, m, 4))
            ]
            for m in (ours, theirs)
        ]
        for a, b in zip(*rows, strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(rows[0][3], spaces.flatten(space, value))
        assert np.any(rows[0][3] != rows[0][0])  # the row was written, the others were not
