"""The Gymnasium environment (issue 16): API, seeding, reward, observations, baselines."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "helpers"))
from acceptance import worlds  # noqa: E402

gym = pytest.importorskip("gymnasium")

import auvsim.envs  # noqa: E402, F401  (registers the ids)
from auvsim.config.schema import ConfigError, known_scenarios  # noqa: E402
from auvsim.envs import GreedyHeadingPolicy, PlanFollowingPolicy  # noqa: E402
from auvsim.envs.loop import PlanCursor  # noqa: E402
from auvsim.mission.metrics import METRIC_KEYS  # noqa: E402
from auvsim.vehicle.guidance import PathFollower  # noqa: E402
from planner.currents.fields import lamb_oseen_velocity  # noqa: E402
from planner.forecast.providers import current_estimate_field  # noqa: E402

STILL = ["scenario.current.kind=uniform", "scenario.current.velocity=[0.0,0.0]"]


def _episode(env, policy, seed, max_steps=10_000):
    obs, info = env.reset(seed=seed)
    rewards, observations = [], [obs]
    for _ in range(max_steps):
        obs, r, term, trunc, info = env.step(policy(obs))
        rewards.append(r)
        observations.append(obs)
        if term or trunc:
            return rewards, observations, info, term, trunc
    raise AssertionError("episode did not end")


# check_env over every registered id: tests/test_registry.py (read from the gym registry).


def test_bad_arguments_raise_one_clear_error():
    with pytest.raises(ConfigError) as exc:
        gym.make("auvsim/Scenario-v0", scenario="atlantis")
    msg = str(exc.value)
    assert "\n" not in msg and "atlantis" in msg and "open_water" in msg  # names the choices
    with pytest.raises(ConfigError) as exc:
        gym.make("auvsim/OpenWater-v0", overrides=["mission.no_such_key=1"])
    assert "\n" not in str(exc.value) and "no_such_key" in str(exc.value)
    with pytest.raises(ConfigError) as exc:
        gym.make("auvsim/OpenWater-v0", overrides=["mission.max_time_s=-5"])
    assert "max_time_s" in str(exc.value)
    with pytest.raises(ConfigError, match="course, course_speed, waypoint, line"):
        gym.make("auvsim/OpenWater-v0", action="rudder")
    with pytest.raises(ConfigError, match="decision_period_s"):
        gym.make("auvsim/OpenWater-v0", decision_period_s=2.5)
    with pytest.raises(ConfigError, match="overrides"):
        gym.make("auvsim/OpenWater-v0", overrides="seed=3")


def test_same_seed_same_observations_and_rewards_and_the_world_of_auvsim_run():
    from auvsim.config.prepare import prepare

    env = gym.make("auvsim/DynamicObstacles-v0")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        env.action_space.seed(3)
        seq, rew = [obs], []
        for _ in range(12):
            obs, r, *_ = env.step(env.action_space.sample())
            seq.append(obs)
            rew.append(r)
        runs.append((seq, rew))
    for a, b in zip(runs[0][0], runs[1][0], strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    assert runs[0][1] == runs[1][1]
    # The world is `python -m auvsim.run scenario=dynamic_obstacles seed=7`'s.
    _, world, _ = prepare(["scenario=dynamic_obstacles", "seed=7"])
    mine = env.unwrapped.mission.world
    for t in (0.0, 123.0):
        np.testing.assert_array_equal(mine.vortex_states(t), world.vortex_states(t))
        np.testing.assert_array_equal(mine.obstacle_states(t), world.obstacle_states(t))
    # Another seed, another world.
    env.reset(seed=8)
    assert not np.array_equal(
        env.unwrapped.mission.world.vortex_states(0.0), world.vortex_states(0.0)
    )


def test_reward_sums_to_minus_execution_time_plus_bonus_and_info_has_the_metrics():
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL, goal_bonus=1000.0)
    rewards, obs, info, term, trunc = _episode(env, GreedyHeadingPolicy(env.action_space), 0)
    assert term and not trunc and info["reached_goal"]
    assert set(METRIC_KEYS) <= set(info)
    assert info["emergency_maneuvers"] == 0 and info["collisions"] == 0
    assert sum(rewards) == pytest.approx(1000.0 - info["execution_time_s"], abs=1e-9)
    # Still water, straight line of |goal - start| = 531.5 m at 1 m/s: about 530 s.
    straight = math.hypot(400.0, 350.0) - 2.0
    assert straight / 1.02 < info["sim_time_s"] < straight / 0.97
    assert info["path_length_m"] == pytest.approx(straight, rel=0.01)
    # Every step but the last lasts the decision period; time is in the observation.
    assert all(r == pytest.approx(-5.0) for r in rewards[:-1])
    assert obs[-2]["time"][0] == pytest.approx(5.0 * (len(rewards) - 1))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, np.float32))


def test_land_ends_the_run_with_the_land_penalty_and_time_limit_truncates():
    env = gym.make("auvsim/Luxi-v0", land_penalty=3000.0, goal_bonus=1000.0)
    rewards, obs, info, term, trunc = _episode(env, GreedyHeadingPolicy(env.action_space), 0)
    assert term and not trunc and not info["reached_goal"]
    assert info["failure"] == "collision with land or a no-go area"
    assert sum(rewards) == pytest.approx(
        -3000.0 - info["execution_time_s"] - 300.0 * info["collisions"], abs=1e-9
    )
    assert obs[-2]["land_clearance"][0] < 30.0  # the clearance fell before the hit
    env = gym.make("auvsim/OpenWater-v0", overrides=["mission.max_time_s=50"])
    rewards, _, info, term, trunc = _episode(env, GreedyHeadingPolicy(env.action_space), 0)
    assert trunc and not term and len(rewards) == 10 and rewards == [-5.0] * 10
    assert info["failure"] == "timeout after 50 s" and info["sim_time_s"] == pytest.approx(50.0)


def test_leaving_the_region_ends_the_run_with_the_land_penalty():
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL, land_penalty=3000.0)
    env.reset(seed=0)
    total, term = 0.0, False
    for _ in range(100):
        _, r, term, trunc, info = env.step(np.array([-math.pi / 2], np.float32))  # due south
        total += r
        if term or trunc:
            break
    assert term and info["failure"].startswith("left_region: at t = ")
    assert info["failure"].endswith("outside [0, 500] x [0, 500]")
    assert total == pytest.approx(-3000.0 - info["execution_time_s"], abs=1e-9)
    assert 50.0 < info["sim_time_s"] < 120.0  # 50 m south of the start, after turning round


def test_emergency_manoeuvre_costs_30_s_and_overrides_the_action():
    obstacle = ["scenario.obstacles.explicit=[{x:250.0,y:225.0,radius:5.0}]"]
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL + obstacle, collision_penalty=300.0)
    policy = GreedyHeadingPolicy(env.action_space)
    rewards, obs, info, term, _ = _episode(env, policy, 0)
    assert info["emergency_maneuvers"] >= 1
    assert info["penalty_time_s"] == pytest.approx(30.0 * info["emergency_maneuvers"])
    expected = 1000.0 * info["reached_goal"] - info["execution_time_s"] - 300.0 * info["collisions"]
    assert sum(rewards) == pytest.approx(expected, abs=1e-9)
    flags = [int(o["emergency"][0]) for o in obs]
    assert 1 in flags
    # The greedy course points at the goal, yet during the manoeuvre the hull turns away.
    first = flags.index(1)
    o = obs[first + 2]
    assert o["emergency"][0] == 1
    goal_bearing = math.atan2(o["goal"][1], o["goal"][0])
    off = abs((o["pose"][2] - goal_bearing + math.pi) % (2 * math.pi) - math.pi)
    assert off > math.radians(20)


def test_course_action_is_the_course_over_ground_even_in_a_cross_current():
    over = ["scenario.current.kind=uniform", "scenario.current.velocity=[0.3,0.0]"]
    env = gym.make("auvsim/OpenWater-v0", overrides=over, action="course")
    env.reset(seed=0)
    chi = math.pi / 2  # north, across the 0.3 m/s eastward current
    for _ in range(16):
        obs, *_ = env.step(np.array([chi], np.float32))
    vg = obs["velocity"][:2]
    assert math.atan2(vg[1], vg[0]) == pytest.approx(chi, abs=0.03)
    # Course LOS crabs into the current: the heading points upstream of north by asin(0.3/1.0).
    assert obs["pose"][2] == pytest.approx(chi + math.asin(0.3), abs=0.05)
    assert np.hypot(*vg) == pytest.approx(math.sqrt(1.0 - 0.3**2), rel=0.03)


def test_waypoint_and_speed_actions():
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL, action="waypoint")
    *_, info, term, _ = _episode(env, GreedyHeadingPolicy(env.action_space), 0)
    assert term and info["reached_goal"]
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL, action="course_speed")
    env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(np.array([0.0, 1.4], np.float32))
    assert obs["velocity"][0] == pytest.approx(1.4, rel=0.03)  # due east at 1.4 m/s


def test_current_observation_is_the_lamb_oseen_field_of_the_tracks_and_near_the_truth():
    env = gym.make("auvsim/OpenWater-v0", grid_size=3, grid_spacing_m=40.0)
    obs, _ = env.reset(seed=2)
    ms = env.unwrapped.mission
    tracks = ms.onboard.vortex_tracker.tracks
    assert len(tracks) == 4  # four vortices, all confirmed after pre-departure sensing
    xy = obs["pose"][:2].astype(float)
    pts = xy + np.array([[dx, dy] for dy in (-40.0, 0.0, 40.0) for dx in (-40.0, 0.0, 40.0)])
    # Centres drift on at their estimated velocity from the last scan (t < 0) to now (t = 0).
    ref = sum(
        lamb_oseen_velocity(pts, tr.x[:2] - tr.t_s * tr.x[2:4], tr.x[4], tr.x[5]) for tr in tracks
    )
    np.testing.assert_allclose(obs["current_grid"].reshape(-1, 2), ref, atol=1e-6)
    np.testing.assert_allclose(obs["current_grid"][1, 1], obs["current"], atol=1e-7)
    truth = ms.world.current.velocity(pts, 0.0)
    assert np.abs(obs["current_grid"].reshape(-1, 2) - truth).max() < 0.05  # converged estimate


def test_obstacle_observation_is_the_nearest_tracks_masked():
    env = gym.make("auvsim/DynamicObstacles-v0", n_obstacles=8)
    obs, _ = env.reset(seed=0)
    ms = env.unwrapped.mission
    truth = ms.world.obstacle_states(0.0)
    n = int(obs["obstacle_mask"].sum())
    assert 1 <= n <= len(truth) < 8
    assert not obs["obstacles"][n:].any() and not obs["obstacle_cov"][n:].any()
    rel = obs["obstacles"][:n, :2]
    d = np.hypot(rel[:, 0], rel[:, 1])
    assert np.all(np.diff(d) >= 0)  # nearest first
    xy = obs["pose"][:2]
    for row, cov in zip(obs["obstacles"][:n], obs["obstacle_cov"][:n], strict=True):
        err = np.hypot(*(truth[:, :2] - (xy + row[:2])).T).min()
        sd = math.sqrt(np.linalg.eigvalsh(cov.astype(float)).max())
        assert err < 4.0 * sd + 1.0  # each track sits on a true obstacle
        assert np.all(np.linalg.eigvalsh(cov.astype(float)) > 0)


def test_sensing_duty_cycle_keeps_the_pre_departure_estimates_continuous_updates_them():
    last_scan = {}
    for sensing in ("duty_cycle", "continuous"):
        env = gym.make("auvsim/OpenWater-v0", sensing=sensing)
        env.reset(seed=1)
        for _ in range(6):
            obs, *_ = env.step(np.array([0.7], np.float32))
        last_scan[sensing] = max(
            tr.t_s for tr in env.unwrapped.mission.onboard.vortex_tracker.tracks
        )
    assert last_scan["duty_cycle"] < 0.0  # the last H-ADCP scan was before departure
    assert last_scan["continuous"] >= 20.0  # 10 s H-ADCP period: scans at 20 s and 30 s
    with pytest.raises(ConfigError, match="duty_cycle, continuous"):
        gym.make("auvsim/OpenWater-v0", sensing="sometimes")


def test_plan_cursor_progress_points_and_rest():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    c = PlanCursor(path, lookahead_m=15.0, end_tolerance_m=1.0)
    assert c.update(np.array([4.0, 1.0])) == pytest.approx(4.0)
    np.testing.assert_allclose(c.point_at(c.progress_m + 8.0), [10.0, 2.0])
    np.testing.assert_allclose(c.point_at(99.0), [10.0, 10.0])
    rest = c.rest(np.array([4.0, 1.0]))
    np.testing.assert_allclose(rest, [[4.0, 1.0], [10.0, 0.0], [10.0, 10.0]])
    assert not c.done
    c.update(np.array([10.5, 9.5]))
    assert c.done and c.progress_m == pytest.approx(19.5)
    np.testing.assert_allclose(c.control_points(0.0, 1), [[[10.0, 9.75]]])


def test_path_follower_continue_from_keeps_the_autopilot_state():
    old = PathFollower(np.array([[0.0, 0.0], [100.0, 0.0]]))
    for _ in range(50):
        old.update(0.0, 5.0, 0.3, 0.01, 0.9, 0.9, 0.2, 0.1)
    new = PathFollower(np.array([[0.0, 5.0], [0.0, 100.0]]))
    new.continue_from(old)
    assert new.heading_ref == old.heading_ref and new._crab == old._crab != 0.0
    assert new._u_int == old._u_int != 0.0 and new.yaw_rate_cmd == old.yaw_rate_cmd


def test_policies_accept_batched_observations():
    from gymnasium import spaces

    obs = {
        "goal": np.array([[10.0, 0.0], [0.0, 10.0]]),
        "plan": np.array([[[0.0, -2.0], [5.0, -2.0]], [[0.0, 0.0], [0.0, 5.0]]]),
        "plan_valid": np.array([[1], [0]], np.int8),
    }
    course = spaces.Box(-np.pi, np.pi, (1,), np.float32)
    chi = PlanFollowingPolicy(course)(obs)
    # Row 0: the line runs east 2 m to the right of the hull: LOS turns right by atan(2/15).
    assert chi[0, 0] == pytest.approx(-math.atan(2.0 / 15.0), abs=1e-6)
    assert chi[1, 0] == pytest.approx(math.pi / 2)  # no plan: head for the goal
    assert GreedyHeadingPolicy(course)(obs)[:, 0] == pytest.approx([0.0, math.pi / 2])


@pytest.mark.slow
@pytest.mark.parametrize("scenario,seed", [("open_water", 0), ("dynamic_obstacles", 0)])
def test_plan_following_reproduces_the_mission_within_one_percent(scenario, seed):
    from auvsim.mission.runner import run_from_overrides

    mission = run_from_overrides([f"scenario={scenario}", f"seed={seed}", "planner=fcp"])
    env = gym.make("auvsim/Scenario-v0", scenario=scenario, planner="fcp", action="line")
    _, _, info, term, _ = _episode(env, PlanFollowingPolicy(env.action_space), seed)
    assert term and info["reached_goal"] and mission["reached_goal"]
    # Acceptance: within 1 %. Measured: within 0.1 % on seeds 0-4 of three scenarios; 0.5 %
    # catches a plan tangent taken 5 m too far ahead (-0.95 % on dynamic_obstacles seed 0).
    assert info["execution_time_s"] == pytest.approx(mission["execution_time_s"], rel=0.005)
    # Same world, same sensing and the same planner stream: the same departure plan.
    assert info["plans"][0]["expected_time_s"] == pytest.approx(
        mission["plans"][0]["expected_time_s"], rel=1e-9
    )
    assert info["replans"] == mission["replans"]


def _without_timing(metrics: dict) -> dict:
    out = {k: v for k, v in metrics.items() if k not in ("wall_s", "compile_s", "planning_cpu_s")}
    out["plans"] = [{k: v for k, v in p.items() if k != "cpu_s"} for p in out["plans"]]
    return out


def _plan_steered_episode(scenario: str, seed: int) -> dict:
    """An episode whose plan is flown (``steering="plan"``): the mission's own tick."""
    env = gym.make("auvsim/Scenario-v0", scenario=scenario, planner="fcp", steering="plan")
    env.reset(seed=seed)
    while True:
        *_, term, trunc, info = env.step(env.action_space.sample())
        if term or trunc:
            env.close()
            return {k: info[k] for k in METRIC_KEYS}


def _tick_scenarios() -> list[str]:
    """Every scenario flown by the mission tick (the long-range mission through altimetry
    maps, days at a time, has its own runner and no env)."""
    from auvsim.config.schema import compose

    out = []
    for name in known_scenarios():
        lr = compose([f"scenario={name}"]).scenario.get("long_range")
        if not (lr is not None and lr.get("enabled", False)):
            out.append(name)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("seed", worlds(full=5, default=1))
@pytest.mark.parametrize("scenario", _tick_scenarios())
def test_the_plan_steered_env_is_the_mission_to_the_tick(scenario, seed):
    """One tick for both: the env's plan-following run gives ``auvsim.run planner=fcp``'s
    metrics.json exactly (timing keys aside), emergencies included (seeds 0-4 with
    ``AUVSIM_ACCEPTANCE=full``, see tests/helpers/acceptance.py)."""
    from auvsim.mission.runner import run_from_overrides

    mission = run_from_overrides([f"scenario={scenario}", f"seed={seed}", "planner=fcp"])
    assert _without_timing(_plan_steered_episode(scenario, seed)) == _without_timing(mission)


@pytest.mark.slow
def test_async_vector_env_matches_single_envs():
    from gymnasium.vector import AsyncVectorEnv

    def make():
        return gym.make("auvsim/OpenWater-v0", overrides=STILL)

    venv = AsyncVectorEnv([make, make])
    try:
        obs, _ = venv.reset(seed=[3, 4])
        policy = GreedyHeadingPolicy(venv.single_action_space)
        rewards = []
        for _ in range(5):
            obs, r, *_ = venv.step(policy(obs))
            rewards.append(r)
    finally:
        venv.close()
    single = gym.make("auvsim/OpenWater-v0", overrides=STILL)
    o, _ = single.reset(seed=4)
    for _ in range(5):
        o, *_ = single.step(policy(o))
    np.testing.assert_array_equal(obs["pose"][1], o["pose"])
    assert np.allclose(np.array(rewards), -5.0)


@pytest.mark.slow
def test_plan_following_through_an_emergency_manoeuvre_matches_the_mission():
    from auvsim.mission.runner import run_from_overrides

    # An obstacle crossing the straight route: SCP plans on its snapshot at departure and
    # meets it near (250, 225) at about 270 s.
    over = STILL + ["scenario.obstacles.explicit=[{x:250.0,y:172.0,vx:0.0,vy:0.2,radius:5.0}]"]
    mission = run_from_overrides(["scenario=open_water", "planner=scp", "seed=0", *over])
    env = gym.make("auvsim/OpenWater-v0", overrides=over, planner="scp", action="line")
    _, _, info, term, _ = _episode(env, PlanFollowingPolicy(env.action_space), 0)
    assert mission["emergency_maneuvers"] == info["emergency_maneuvers"] == 1
    # The re-plan after the manoeuvre starts from the evasive path, as in the mission.
    assert [p["trigger"] for p in info["plans"]] == ["departure", "after_emergency"]
    assert [p["trigger"] for p in mission["plans"]] == ["departure", "after_emergency"]
    assert info["plans"][1]["t_s"] == mission["plans"][1]["t_s"]
    assert info["execution_time_s"] == pytest.approx(mission["execution_time_s"], rel=0.005)


def test_unseeded_resets_start_at_the_configured_seed_then_draw_reproducibly():
    seeds = []
    for _ in range(2):
        env = gym.make("auvsim/OpenWater-v0", overrides=["seed=5", "mission.presense_s=10"])
        _, first = env.reset()
        _, second = env.reset()
        seeds.append((first["world_seed"], second["world_seed"]))
    assert seeds[0][0] == 5 and seeds[0][1] != 5  # then a draw from the env's generator
    assert seeds[0] == seeds[1]
    with pytest.raises(ValueError, match=r"finite array of shape \(1,\)"):
        env.step(np.array([np.nan], np.float32))


def test_the_env_runs_the_missions_stall_guard():
    """One tick for both: a hull whose clock stops ends the episode as ``stalled``."""
    env = gym.make("auvsim/OpenWater-v0", overrides=STILL + ["mission.presense_s=0"])
    env.reset(seed=0)
    mission = env.unwrapped.mission
    vehicle = mission.vehicle
    empty = vehicle.advance(0.0)  # no rows: simulated time does not move
    vehicle.advance = lambda dt: empty
    for _ in range(20):
        *_, term, trunc, info = env.step(env.action_space.sample())
        if term or trunc:
            break
    assert term and info["failure"].startswith("stalled")


def test_the_current_observation_is_the_forecasts_field_background_included():
    """``obs["current"]`` is the field the FCP forecast starts from: vortex tracks plus the
    onboard prior (the gridded forecast the vehicle carries) and the mean-flow estimate."""
    env = gym.make("auvsim/Scenario-v0", scenario="gridded_example", planner="fcp")
    obs, _ = env.reset(seed=0)
    m = env.unwrapped.mission
    ob = m.onboard
    maps = ob.forecast(ob.obstacle_tracker.tracks, ob.vortex_tracker.tracks, m.t_s)
    xy = np.array(obs["pose"][:2], dtype=float)[None]
    expected = maps.current.velocity(m.vehicle.position[None], m.t_s)[0]
    np.testing.assert_allclose(obs["current"], expected, rtol=1e-5, atol=1e-6)
    # The prior is not small here, so a vortex-only estimate would miss it: the observation is
    # the vortex tracks' field plus the background, each computed here on its own.
    background = m.currents.forecast_background(m.t_s).velocity(m.vehicle.position[None], m.t_s)
    assert np.hypot(*background[0]) > 0.05
    vortices = current_estimate_field(ob.vortex_tracker.tracks, m.t_s).velocity(
        m.vehicle.position[None], m.t_s
    )
    np.testing.assert_allclose(
        np.asarray(obs["current"]).reshape(-1, 2)[0],
        (vortices + background)[0],
        rtol=1e-5,
        atol=1e-6,
    )
    assert xy.shape == (1, 2)
    env.close()


@pytest.mark.slow
def test_a_recorded_episode_is_the_recording_auvsim_run_writes(tmp_path):
    """``record=DIR``: the env's recording holds the same entities and the same flown rows as
    ``auvsim.run``'s for the same mission (the plan flown)."""
    from auvsim.mission.runner import run_from_overrides
    from auvsim.recording import entity_paths, read_trajectory

    run_dir = tmp_path / "run"
    run_from_overrides(["scenario=open_water", "seed=1", "planner=fcp"], run_dir=run_dir)
    env = gym.make(
        "auvsim/OpenWater-v0", planner="fcp", steering="plan", record=str(tmp_path / "env")
    )
    env.reset(seed=1)
    while True:
        *_, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    env.close()
    mine = tmp_path / "env" / "episode-seed1.rrd"
    theirs = run_dir / "recording.rrd"
    assert entity_paths(mine) == entity_paths(theirs)
    np.testing.assert_array_equal(read_trajectory(mine), read_trajectory(theirs))


def test_the_envs_config_is_read_only_and_each_episode_gets_a_writable_copy_with_its_seed():
    from omegaconf import OmegaConf
    from omegaconf.errors import ReadonlyConfigError

    env = gym.make("auvsim/OpenWater-v0", overrides=["seed=5", "mission.presense_s=10"])
    u = env.unwrapped
    with pytest.raises(ReadonlyConfigError):
        u.cfg.mission.presense_s = 20.0  # a changed config is a new env
    _, info = env.reset(seed=7)
    episode = u.mission.cfg
    assert info["world_seed"] == 7 and episode.seed == 7 and u.cfg.seed == 5
    assert not OmegaConf.is_readonly(episode) and OmegaConf.is_struct(episode)
    # Everything but the seed is the env's config, typed as the schema types it.
    assert OmegaConf.masked_copy(episode, [k for k in episode if k != "seed"]) == (
        OmegaConf.masked_copy(u.cfg, [k for k in u.cfg if k != "seed"])
    )
    assert type(OmegaConf.to_object(episode.mission)).__name__ == "MissionConfig"
    episode.mission.presense_s = 30.0  # the episode's copy is its own
    assert u._episode_config(8).mission.presense_s == 10.0
    # A config assigned in the env's place is the one the next episodes copy.
    replaced = OmegaConf.merge(u.cfg, {"mission": {"presense_s": 12.0}})
    u.cfg = replaced
    assert u._episode_config(9).mission.presense_s == 12.0
