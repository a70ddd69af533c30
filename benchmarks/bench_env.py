"""Gymnasium environment benchmark: steps per second and simulated seconds per wall second.

Prints one JSON object, measured side by side in one run on the same scenario and seeds:

* ``single``: one env (no reference planner, continuous sensing, greedy policy), steps/s and
  ``rtf`` = simulated seconds per wall second at the decision period (target >= 1000);
* ``single_sensors_duty_cycle``: the same with the mission's sensing duty cycle (sensors on
  before departure and in emergencies only);
* ``single_fcp_plan_following``: the duty cycle with the FCP reference plan and the
  plan-following policy (the baseline's setting; planning time included);
* ``physics_only``: the hull and guidance alone flying the same world (no sensing, no
  observation): the ceiling of any environment step, and the single env's share of it;
* ``vector_2proc``: ``gymnasium.vector.AsyncVectorEnv`` with two processes (steps/s counts
  the steps of both envs), and its ratio to ``single``; ``vector_2proc_spawn_1thread``: the
  same with spawned workers whose BLAS/OpenMP/numba pools are held to one thread (environment
  variables set before the workers start), so two workers cannot oversubscribe two cores;
  ``vector_over_single_with_resets`` compares like with like: the vector env's steps include
  its auto-resets, so the single env's figure here includes its resets too;
* ``dm_control_single`` / ``dm_control_fcp_plan_following``: the same two settings through
  ``auvsim.suite.load("auv", scenario)`` (dm_env TimeSteps, the scene posed every step, no
  pixels), and their ratio to the Gymnasium rows (target: >= 1000x per CPU second).

``rtf_cpu`` divides by this process's CPU time instead of wall time: on a shared machine it
is the figure that does not depend on what else runs (the vector env's children are not in
it, so it has wall-time figures only). Only ``step`` calls are timed (the vector env's
include its auto-resets); ``reset_s`` is the mean time of a reset (world, hull, 200 s of
pre-departure sensing).

``cpu_probe_s``: a fixed pure-Python loop timed before and after (bench_mission.py's), to
tell a slow run from a loaded machine.

Usage: ``python benchmarks/bench_env.py [--scenario open_water] [--steps 400] [--period 5]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings


def cpu_probe_s() -> float:
    """Wall seconds of a fixed pure-Python loop (as bench_mission.py's): about 0.5 s when the
    machine is quiet, more when other work shares the core."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return round(time.perf_counter() - t0, 3)


def _make(scenario: str, period: float, planner: str | None, sensing: str | None = None):
    import gymnasium as gym

    import auvsim.envs  # noqa: F401

    return gym.make(
        "auvsim/Scenario-v0",
        scenario=scenario,
        decision_period_s=period,
        planner=planner,
        sensing=sensing,
    )


def _single(scenario, period, steps, planner, policy_cls, sensing=None):
    env = _make(scenario, period, planner, sensing)
    policy = policy_cls(env.action_space)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(policy(obs))  # warm-up (numba, first plan)
    sim, wall, cpu, resets = 0.0, 0.0, 0.0, []
    seed = 1
    for _ in range(steps):
        t_sim = env.unwrapped.mission.t_s
        t0, c0 = time.perf_counter(), time.process_time()
        obs, _, term, trunc, _ = env.step(policy(obs))
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += env.unwrapped.mission.t_s - t_sim
        if term or trunc:
            t0 = time.perf_counter()
            obs, _ = env.reset(seed=seed)
            resets.append(time.perf_counter() - t0)
            seed += 1
    return _figures(steps, sim, wall, cpu, resets)


def _figures(steps, sim, wall, cpu, resets):
    return {
        "steps_per_s": round(steps / wall, 1),
        "rtf": round(sim / wall, 1),
        "rtf_cpu": round(sim / cpu, 1),
        "wall_s": round(wall, 2),
        "reset_s": round(sum(resets) / len(resets), 3) if resets else None,
        "steps_per_s_with_resets": round(steps / (wall + sum(resets)), 1),
    }


def _dm_control(scenario, period, steps, planner, policy_cls, sensing=None):
    """The same loop through ``auvsim.suite.load`` (dm_env TimeSteps; resets timed apart)."""
    from auvsim import suite

    kwargs = {"random": 0, "decision_period_s": period, "planner": planner, "sensing": sensing}
    env = suite.load("auv", scenario, task_kwargs=kwargs)
    policy = policy_cls(env.task.env.action_space)
    ts = env.reset()
    ts = env.step(policy(ts.observation))  # warm-up
    sim, wall, cpu, resets = 0.0, 0.0, 0.0, []
    for _ in range(steps):
        t_sim = env.physics.time()
        t0, c0 = time.perf_counter(), time.process_time()
        ts = env.step(policy(ts.observation))
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += env.physics.time() - t_sim
        if ts.last():
            t0 = time.perf_counter()
            ts = env.reset()
            resets.append(time.perf_counter() - t0)
    return _figures(steps, sim, wall, cpu, resets)


def _physics_only(scenario, period, steps):
    """The hull and guidance alone in the same world (the ceiling of any env step)."""
    import numpy as np

    env = _make(scenario, period, None)
    env.reset(seed=0)
    vehicle = env.unwrapped.mission.vehicle
    xy = vehicle.position
    vehicle.set_path(np.stack((xy, xy + [1e4, 1e4])))
    vehicle.advance(period)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        for _ in range(int(period)):
            vehicle.advance(1.0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = steps * period
    return {"rtf": round(sim / wall, 1), "rtf_cpu": round(sim / cpu, 1), "wall_s": round(wall, 2)}


#: The thread pools a worker process could start (BLAS, OpenMP, numba's parallel layer).
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)


def _vector(scenario, period, steps, n, spawn_one_thread=False):
    from functools import partial

    from gymnasium.vector import AsyncVectorEnv

    from auvsim.envs import GreedyHeadingPolicy

    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    if spawn_one_thread:  # read by the spawned workers' numpy/numba at their import
        os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    make = partial(_make, scenario, period, None)
    try:
        venv = AsyncVectorEnv([make] * n, context="spawn" if spawn_one_thread else None)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        policy = GreedyHeadingPolicy(venv.single_action_space)
        obs, _ = venv.reset(seed=list(range(n)))
        obs, *_ = venv.step(policy(obs))
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, *_ = venv.step(policy(obs))
        wall = time.perf_counter() - t0
    finally:
        venv.close()
    total = steps * n
    return {
        "steps_per_s": round(total / wall, 1),
        "rtf": round(total * period / wall, 1),
        "wall_s": round(wall, 2),
    }


def main() -> None:
    warnings.filterwarnings("ignore")
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="open_water")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--period", type=float, default=5.0)
    args = ap.parse_args()
    from auvsim.envs import GreedyHeadingPolicy, PlanFollowingPolicy

    probe_before = cpu_probe_s()
    single = _single(args.scenario, args.period, args.steps, None, GreedyHeadingPolicy)
    quiet = _single(
        args.scenario, args.period, args.steps, None, GreedyHeadingPolicy, sensing="duty_cycle"
    )
    duty = _single(args.scenario, args.period, args.steps, "fcp", PlanFollowingPolicy)
    dm_single = _dm_control(args.scenario, args.period, args.steps, None, GreedyHeadingPolicy)
    dm_duty = _dm_control(args.scenario, args.period, args.steps, "fcp", PlanFollowingPolicy)
    vec = _vector(args.scenario, args.period, args.steps // 2, 2)
    vec_spawn = _vector(args.scenario, args.period, args.steps // 2, 2, spawn_one_thread=True)
    physics = _physics_only(args.scenario, args.period, args.steps)
    out = {
        "scenario": args.scenario,
        "decision_period_s": args.period,
        "single": single,
        "single_sensors_duty_cycle": quiet,
        "single_fcp_plan_following": duty,
        "vector_2proc": vec,
        "vector_over_single": round(vec["steps_per_s"] / single["steps_per_s"], 2),
        "vector_over_single_with_resets": round(
            vec["steps_per_s"] / single["steps_per_s_with_resets"], 2
        ),
        "vector_2proc_spawn_1thread": vec_spawn,
        "vector_spawn_1thread_over_single_with_resets": round(
            vec_spawn["steps_per_s"] / single["steps_per_s_with_resets"], 2
        ),
        "dm_control_single": dm_single,
        "dm_control_fcp_plan_following": dm_duty,
        "dm_control_over_gymnasium_cpu": round(dm_single["rtf_cpu"] / single["rtf_cpu"], 3),
        "dm_control_over_gymnasium_fcp_cpu": round(dm_duty["rtf_cpu"] / duty["rtf_cpu"], 3),
        "dm_control_fcp_meets_target_cpu": dm_duty["rtf_cpu"] >= 1000.0,
        "physics_only": physics,
        "single_over_physics_only_cpu": round(single["rtf_cpu"] / physics["rtf_cpu"], 2),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_probe_s": [probe_before, cpu_probe_s()],
        "target_rtf": 1000.0,
        "single_meets_target_cpu": single["rtf_cpu"] >= 1000.0,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
