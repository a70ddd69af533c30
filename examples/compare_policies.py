"""Compare policies on the same seeded worlds through the Gymnasium API.

Runs the FCP plan-following baseline and the greedy heading-to-goal baseline (and, with
``--mission``, ``python -m auvsim.run planner=fcp`` itself) on the same seeds and prints one
row per seed and policy: reached goal, execution time, emergency manoeuvres, collisions and
the episode return. A learned policy slots in as any callable ``obs -> action``.

    python examples/compare_policies.py --scenario dynamic_obstacles --seeds 0 1 2 --mission
"""

from __future__ import annotations

import argparse
import warnings

import gymnasium as gym

import auvsim.envs  # noqa: F401  (registers auvsim/*-v0)
from auvsim.envs import GreedyHeadingPolicy, PlanFollowingPolicy


def run_episode(env, policy, seed: int) -> tuple[float, dict]:
    """One episode -> (return, the final info with the metrics.json fields)."""
    obs, info = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        done = terminated or truncated
    return total, info


def main() -> None:
    warnings.filterwarnings("ignore", module="gymnasium")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="open_water")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--mission", action="store_true", help="also run auvsim.run planner=fcp")
    args = ap.parse_args()

    # The plan-following baseline needs the reference plan; the greedy one runs without it.
    follow = gym.make("auvsim/Scenario-v0", scenario=args.scenario, planner="fcp", action="line")
    greedy = gym.make("auvsim/Scenario-v0", scenario=args.scenario, action="course")
    policies = [
        ("fcp-follow", follow, PlanFollowingPolicy(follow.action_space)),
        ("greedy", greedy, GreedyHeadingPolicy(greedy.action_space)),
    ]
    head = ("seed", "policy", "goal", "exec s", "manoeuv", "coll", "return")
    print("{:>4}  {:<11} {:<5} {:>8} {:>7} {:>4} {:>9}".format(*head))
    for seed in args.seeds:
        for name, env, policy in policies:
            ret, m = run_episode(env, policy, seed)
            print(
                f"{seed:>4}  {name:<11} {str(m['reached_goal']):<5} {m['execution_time_s']:>8.1f}"
                f" {m['emergency_maneuvers']:>7} {m['collisions']:>4} {ret:>9.1f}"
            )
        if args.mission:
            from auvsim.mission.runner import run_from_overrides

            m = run_from_overrides([f"scenario={args.scenario}", f"seed={seed}", "planner=fcp"])
            print(
                f"{seed:>4}  {'auvsim.run':<11} {str(m['reached_goal']):<5}"
                f" {m['execution_time_s']:>8.1f} {m['emergency_maneuvers']:>7} {m['collisions']:>4}"
            )


if __name__ == "__main__":
    main()
