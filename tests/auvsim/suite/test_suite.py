"""The dm_control suite (issue 26): dm_env contract, seeding, specs, plan following, physics."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "helpers"))
from acceptance import worlds  # noqa: E402

pytest.importorskip("dm_control")
gym = pytest.importorskip("gymnasium")

import dm_env  # noqa: E402
from absl.testing import absltest  # noqa: E402
from dm_env import test_utils  # noqa: E402

from auvsim import suite  # noqa: E402
from auvsim.envs import AUVOceanEnv, PlanFollowingPolicy  # noqa: E402
from auvsim.envs.spaces import ACTION_KINDS  # noqa: E402
from auvsim.errors import ConfigError  # noqa: E402

#: Short missions: a 20 s pre-departure sensing and a 60 s limit end every episode quickly
#: (by truncation), so the mixin's longer action sequence meets a LAST step.
SHORT = ["mission.presense_s=20", "mission.max_time_s=60"]


def _load(task, **task_kwargs):
    task_kwargs.setdefault("overrides", SHORT)
    return suite.load("auv", task, task_kwargs=task_kwargs)


def _assert_same_timestep(a, b):
    assert a.step_type == b.step_type and a.reward == b.reward and a.discount == b.discount
    assert list(a.observation) == list(b.observation)
    for key in a.observation:
        np.testing.assert_array_equal(a.observation[key], b.observation[key], err_msg=key)


def _mixin_case(task: str, **task_kwargs):
    class Case(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return _load(task, random=0, **task_kwargs)

        def make_action_sequence(self):
            for _ in range(14):  # 14 x 5 s > 60 s: the episode is truncated within it
                yield self.make_action()

    Case.__name__ = Case.__qualname__ = f"TestEnvironmentContract_{task}"
    return Case


for _domain, _task in suite.ALL_TASKS:
    globals()[f"TestEnvironmentContract_{_task}"] = _mixin_case(_task)
TestEnvironmentContract_luxi_chase_pixels = _mixin_case(
    "luxi", pixels=True, pixel_size=(48, 64), camera="chase", action="line", planner="fcp"
)


def test_all_tasks_and_benchmarking_are_the_suite_tuples():
    assert suite.BENCHMARKING == tuple(
        ("auv", t) for t in ("open_water", "dynamic_obstacles", "replanning", "luxi")
    )
    assert set(suite.BENCHMARKING) <= set(suite.ALL_TASKS)
    assert all(d == "auv" for d, _ in suite.ALL_TASKS)
    env = _load("open_water")
    from dm_control.mujoco import Physics
    from dm_control.rl import control
    from dm_control.suite import base

    assert isinstance(env, control.Environment)
    assert isinstance(env.physics, Physics) and isinstance(env.physics, suite.AUVPhysics)
    assert isinstance(env.task, base.Task)
    with pytest.raises(ConfigError, match="'auv'"):
        suite.load("cartpole", "swingup")


def test_bad_task_arguments_are_one_clear_line():
    for task, kwargs, words in (
        ("atlantis", {}, ("atlantis", "open_water")),  # names the choices
        ("open_water", {"camera": "side"}, ("camera", "'top' or 'chase'")),
        ("open_water", {"pixel_size": (0, 10)}, ("pixel_size",)),
        ("open_water", {"action": "rudder"}, ("course, course_speed, waypoint, line",)),
        ("open_water", {"overrides": ["mission.max_time_s=-5"]}, ("max_time_s",)),
    ):
        with pytest.raises(ConfigError) as exc:
            suite.load("auv", task, task_kwargs=kwargs)
        assert "\n" not in str(exc.value) and all(w in str(exc.value) for w in words), exc.value


def test_any_scenario_with_overrides_is_a_task():
    env = _load("open_water", overrides=[*SHORT, "scenario.start=[100.0,80.0]"])
    env.reset()
    np.testing.assert_array_equal(env.physics.hull_position(), [100.0, 80.0])
    assert env.task.env.scenario == "open_water"


@pytest.mark.parametrize("kind", ACTION_KINDS)
def test_the_specs_are_the_gymnasium_spaces(kind):
    """One definition for both APIs: same shapes, dtypes and bounds to the bit."""
    kw = {"action": kind, "waypoint_range_m": 70.0, "speed_range_mps": (0.7, 1.3)}
    env = _load("dynamic_obstacles", n_obstacles=3, grid_size=4, **kw)
    gym_env = AUVOceanEnv("dynamic_obstacles", SHORT, n_obstacles=3, grid_size=4, **kw)
    spec, box = env.action_spec(), gym_env.action_space
    assert spec.shape == box.shape and spec.dtype == box.dtype
    np.testing.assert_array_equal(np.broadcast_to(spec.minimum, spec.shape), box.low)
    np.testing.assert_array_equal(np.broadcast_to(spec.maximum, spec.shape), box.high)
    obs_spec = env.observation_spec()
    assert sorted(obs_spec) == sorted(gym_env.observation_space.spaces)  # Dict sorts its keys
    for key, space in gym_env.observation_space.spaces.items():
        s = obs_spec[key]
        assert s.shape == space.shape and s.dtype == space.dtype, key
        low = getattr(space, "low", np.zeros(space.shape, space.dtype))
        high = getattr(space, "high", np.ones(space.shape, space.dtype))
        np.testing.assert_array_equal(np.broadcast_to(s.minimum, s.shape), low, err_msg=key)
        np.testing.assert_array_equal(np.broadcast_to(s.maximum, s.shape), high, err_msg=key)


def test_the_seed_is_the_world_of_auvsim_run_and_the_gymnasium_reset():
    """random=s: the first episode is seed s's world (obs equal to the Gymnasium env's reset);
    the next episode's seed comes from RandomState(s); another s gives another world."""
    env = _load("dynamic_obstacles", random=3)
    first = env.reset()
    assert env.task.info["world_seed"] == 3
    gym_obs, _ = AUVOceanEnv("dynamic_obstacles", SHORT).reset(seed=3)
    for key, value in gym_obs.items():
        np.testing.assert_array_equal(first.observation[key], value, err_msg=key)
    env.reset()
    assert env.task.info["world_seed"] == np.random.RandomState(3).randint(2**31 - 1)
    other = _load("dynamic_obstacles", random=4).reset()
    assert not np.array_equal(other.observation["obstacles"], first.observation["obstacles"])


def test_same_seed_gives_identical_timesteps():
    def run(seed):
        env = _load("dynamic_obstacles", random=seed, action="waypoint")
        rng = np.random.default_rng(11)
        steps = [env.reset()]
        while not steps[-1].last():
            steps.append(env.step(rng.uniform(-80, 80, 2).astype(np.float32)))
        steps.append(env.reset())  # the second episode's seed is drawn from random too
        steps.append(env.step(np.float32([50.0, 10.0])))
        return steps

    a, b = run(7), run(7)
    assert len(a) == len(b) > 5
    for x, y in zip(a, b, strict=True):
        _assert_same_timestep(x, y)
    c = run(8)
    assert not np.array_equal(c[1].observation["pose"], a[1].observation["pose"])


def test_a_step_poses_the_scene_at_the_trajectorys_last_row():
    env = _load("dynamic_obstacles", random=1, action="course", overrides=SHORT)
    ts = env.reset()
    ms = env.task.env.mission
    np.testing.assert_array_equal(env.physics.hull_position(), ms.vehicle.position)
    for chi in (0.3, 1.2, -2.0):
        ts = env.step(np.float32([chi]))
        rows = ms.trajectory[-1]
        p = env.physics
        np.testing.assert_array_equal(p.hull_position(), [rows.x[-1], rows.y[-1]])
        np.testing.assert_allclose(p.hull_position(), ts.observation["pose"][:2], atol=1e-4)
        assert p.heading() == pytest.approx(float(ts.observation["pose"][2]), abs=1e-6)
        np.testing.assert_array_equal(p.ground_velocity(), rows.vg[-1])
        assert p.speed_over_ground() == pytest.approx(float(np.hypot(*rows.vg[-1])), rel=1e-12)
        np.testing.assert_array_equal(p.water_velocity(), rows.current[-1])
        # ... which is the true current at the hull there and then.
        truth = ms.world.current.velocity(np.array([rows.x[-1], rows.y[-1]]), rows.t_s[-1])
        np.testing.assert_allclose(p.water_velocity(), truth, atol=1e-9)
        assert p.time() == pytest.approx(ms.t_s)
        ob = ms.world.obstacle_states(ms.t_s)
        for k in range(len(ob)):
            np.testing.assert_allclose(p.named.data.mocap_pos[f"obstacle_{k}"][:2], ob[k, :2])


def test_pixels_are_an_observation():
    env = _load("open_water", random=0, pixels=True, pixel_size=(96, 128))
    spec = env.observation_spec()["pixels"]
    assert spec.shape == (96, 128, 3) and spec.dtype == np.uint8
    a = env.reset().observation["pixels"]
    spec.validate(a)
    b = env.step(np.float32([0.0])).observation["pixels"]
    assert a.std() > 1.0  # not a blank frame
    assert not np.array_equal(a, b)  # the hull marker moved


def test_dm_controls_pixels_wrapper_renders_the_top_camera_too():
    from dm_control.suite.wrappers import pixels

    env = pixels.Wrapper(
        _load("open_water", random=0),
        pixels_only=False,
        render_kwargs={"height": 60, "width": 80, "camera_id": "top"},
    )
    ts = env.reset()
    assert ts.observation["pixels"].shape == (60, 80, 3) and "pose" in ts.observation
    assert ts.observation["pixels"].std() > 1.0


def _dm_episode(task, seed, steering):
    """A dm_control plan-following episode of one seed -> its last info and its return.
    ``steering="agent"``: the plan-following policy's actions steer; ``"plan"``: the plan
    itself is flown (the action is checked, not used)."""
    kw = {"planner": "fcp", "action": "line", "steering": steering}
    env = suite.load("auv", task, task_kwargs={"random": seed, **kw})
    policy = PlanFollowingPolicy(env.task.env.action_space)
    ts = env.reset()
    returns = 0.0
    while not ts.last():
        ts = env.step(policy(ts.observation))
        returns += ts.reward
    return env.task.info, returns


def _gym_episode(task, seed, steering):
    """The same episode through the Gymnasium env -> its last info."""
    kw = {"planner": "fcp", "action": "line", "steering": steering}
    gym_env = AUVOceanEnv(task, **kw)
    policy = PlanFollowingPolicy(gym_env.action_space)
    obs, info = gym_env.reset(seed=seed)
    done = False
    while not done:
        obs, r, term, trunc, info = gym_env.step(policy(obs))
        done = term or trunc
    return info


def _plan_following(task, seed, steering="agent"):
    """dm_control and Gymnasium plan-following episodes of one seed -> their last infos and
    the dm_control return."""
    dm_info, returns = _dm_episode(task, seed, steering)
    return dm_info, _gym_episode(task, seed, steering), returns


# The Gymnasium env's plan-steered episode equals `auvsim.run planner=fcp` on seeds 0-4 of
# every scenario (tests/auvsim/envs/test_envs.py, to the tick), so here the suite's
# plan-steered episode is held to the mission (seeds 0-2 in the full acceptance), and the agent-steered episodes of
# the two APIs to each other on seed 0 (the policy's actions through each API's spec).
@pytest.mark.slow
@pytest.mark.parametrize("seed", worlds(full=3, default=1))
@pytest.mark.parametrize("task", [t for _, t in suite.ALL_TASKS])
def test_plan_following_execution_time_equals_gymnasium_and_auvsim_run(task, seed):
    """Flying the plan through the suite is `auvsim.run planner=fcp` to the bit (seeds 0-2
    with ``AUVSIM_ACCEPTANCE=full``)."""
    from auvsim.mission import run_from_overrides

    dm_info, _ = _dm_episode(task, seed, steering="plan")
    mission = run_from_overrides([f"scenario={task}", "planner=fcp", f"seed={seed}"])
    assert dm_info["execution_time_s"] == mission["execution_time_s"]
    assert dm_info["reached_goal"] == mission["reached_goal"]
    assert dm_info["replans"] == mission["replans"]


@pytest.mark.slow
@pytest.mark.parametrize("task", [t for _, t in suite.ALL_TASKS])
def test_the_policy_steered_episode_is_the_gymnasium_envs(task):
    """The plan-following policy's episode through the suite is the Gymnasium env's."""
    dm_info, _ = _dm_episode(task, 0, steering="agent")
    gym_info = _gym_episode(task, 0, steering="agent")
    assert dm_info["execution_time_s"] == gym_info["execution_time_s"]
    assert dm_info["replans"] == gym_info["replans"]


def test_plan_following_short_episode_equals_gymnasium_and_the_mission():
    """The fast version of the slow test above: open_water seed 0, whole episodes."""
    from auvsim.mission import run_from_overrides

    dm_info, gym_info, returns = _plan_following("open_water", 0, steering="plan")
    mission = run_from_overrides(["scenario=open_water", "planner=fcp", "seed=0"])
    assert dm_info["execution_time_s"] == gym_info["execution_time_s"]
    assert dm_info["execution_time_s"] == mission["execution_time_s"]
    assert returns == pytest.approx(1000.0 - dm_info["execution_time_s"], abs=1e-6)
    dm_info, gym_info, returns = _plan_following("open_water", 0, steering="agent")
    assert dm_info["execution_time_s"] == gym_info["execution_time_s"]
    assert returns == pytest.approx(1000.0 - dm_info["execution_time_s"], abs=1e-6)


def test_a_truncated_episode_ends_with_discount_one_and_a_terminal_one_with_zero():
    env = _load("open_water", random=0)
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.float32([0.0]))
    assert ts.discount == 1.0 and env.task.info["failure"].startswith("timeout")
    env = _load("open_water", random=0, overrides=["mission.presense_s=20"])
    ts = env.reset()
    policy = PlanFollowingPolicy(env.task.env.action_space)
    while not ts.last():
        ts = env.step(policy(ts.observation))
    assert ts.step_type == dm_env.StepType.LAST and ts.discount == 0.0
    assert env.task.info["reached_goal"]
