"""How long the pieces of a prepared reset are, against the same work done at once.

Prints one JSON object. A vector env's waiting worker builds its envs' next episodes with
``AUVOceanEnv.prepare_reset``, one slice per call, and a command that arrives during a slice
waits for its end (``auvsim/envs/vector.py``). Measured side by side in interleaved rounds:

* ``slices``: each call of ``prepare_reset`` over whole preparations (open_water, 5 s
  decision period), by what it worked on (``config``, ``world`` pieces, ``onboard``,
  ``mission``, pre-departure ``sensing`` seconds and the pauses inside their H-ADCP sweeps):
  max and 99th percentile [ms]; ``mean_wait_ms`` is E[L^2] / 2 E[L] over all slices, the mean
  wait of a command that lands at a random moment of the preparing (``mean_wait_at_once_ms``:
  the same over the work done at once, below);
* ``at_once``: the same work without the pieces, the slices the preparation had before they
  were cut: the world generated in one call, each pre-departure second with its whole sweep
  (the sum of its pieces), the mission with its onboard system;
* ``config_copy``: the episode config unpickled from the env's snapshot against OmegaConf's
  deep ``copy()`` of the env's config [ms], and their ratio;
* ``turning_world``: a world with turning obstacles (``dynamic_obstacles``,
  ``obstacles.motion=ct``) generated at once against its longest piece [ms];
* ``row_writer``: a grouped worker's observation write (numpy views made once) against
  Gymnasium's ``write_to_shared_memory`` [us], and their ratio.

Usage: ``python benchmarks/bench_prepare.py [--rounds 5]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

import numpy as np
from bench_env import _make, cpu_probe_s


def _ms(f) -> float:
    t0 = time.perf_counter()
    f()
    return 1e3 * (time.perf_counter() - t0)


def _prepare_slices(u) -> dict[str, list[float]]:
    """One whole preparation of ``u``'s next episode, call by call -> ms per kind of slice
    (the kind read from the prepared episode's state before each call)."""
    out: dict[str, list[float]] = {}
    u._next = None
    more, second = True, 0.0
    while more:
        nxt, before = u._next, u.prepared_seconds
        kind = (
            "config" if nxt is None
            else "world" if nxt.world is None
            else "onboard" if nxt.onboard is None
            else "mission" if nxt.mission is None
            else None
        )  # fmt: skip
        t0 = time.perf_counter()
        more = u.prepare_reset()
        dt = 1e3 * (time.perf_counter() - t0)
        if kind is None:
            kind = "sensing" if u.prepared_seconds == before + 1 else "pause"
            second += dt
            if kind == "sensing" or not more:
                out.setdefault("second_at_once", []).append(second)
                second = 0.0
        out.setdefault(kind, []).append(dt)
    return out


def _deep_copy_config(cfg, seed: int):
    """The episode config as it was made before the snapshot: OmegaConf's deep ``copy()``."""
    from omegaconf import OmegaConf

    out = cfg.copy()
    OmegaConf.set_readonly(out, None)  # the env's own config is read-only now
    OmegaConf.update(out, "seed", seed)
    return out


def _stats(xs: list[float]) -> dict[str, float]:
    a = np.asarray(xs)
    return {"max": round(float(a.max()), 2), "p99": round(float(np.percentile(a, 99)), 2)}


def main() -> None:
    warnings.filterwarnings("ignore")
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if args.rounds < 1:
        ap.error("--rounds must be >= 1")
    from gymnasium.vector.utils import create_shared_memory, write_to_shared_memory

    from auvsim.config.schema import compose
    from auvsim.envs.vector import _row_writer
    from auvsim.onboard.builder import build_onboard
    from auvsim.world.truth import TruthWorld

    probe_before = cpu_probe_s()
    env = _make("open_water", 5.0, None)
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    space = env.observation_space
    turning = compose(["scenario=dynamic_obstacles", "scenario.obstacles.motion=ct"]).scenario
    TruthWorld.generate(turning, 99)  # warm-up: the first generation pays one-off costs
    u._world(u._episode_config(98), 98)
    slices: dict[str, list[float]] = {}
    at_once: dict[str, list[float]] = {"world": [], "mission": []}
    copies: dict[str, list[float]] = {"snapshot": [], "deep_copy": []}
    turning_rows: dict[str, list[float]] = {"at_once": [], "longest_piece": []}
    writes: dict[str, list[float]] = {"views": [], "gymnasium": []}
    for r in range(args.rounds):
        for kind, xs in _prepare_slices(u).items():
            slices.setdefault(kind, []).extend(xs)
        seed = 1000 + r  # a world no cache holds
        cfg = u._episode_config(seed)
        at_once["world"].append(_ms(lambda: u._world(cfg, seed)))  # noqa: B023
        world = u._world_cache[seed]
        at_once["mission"].append(
            _ms(lambda: u._new_mission(cfg, world, None, build_onboard(cfg, world)))  # noqa: B023
        )
        copies["snapshot"].append(_ms(lambda: u._episode_config(seed)))  # noqa: B023
        copies["deep_copy"].append(_ms(lambda: _deep_copy_config(u.cfg, seed)))  # noqa: B023
        turning_rows["at_once"].append(_ms(lambda: TruthWorld.generate(turning, seed)))  # noqa: B023
        pieces, longest = TruthWorld.generate_steps(turning, seed), 0.0
        while True:
            t0 = time.perf_counter()
            try:
                next(pieces)
            except StopIteration:
                longest = max(longest, 1e3 * (time.perf_counter() - t0))
                break
            longest = max(longest, 1e3 * (time.perf_counter() - t0))
        turning_rows["longest_piece"].append(longest)
        ours, theirs = (create_shared_memory(space, n=2) for _ in range(2))
        put = _row_writer(space, ours, 0, 2)
        n = 500
        writes["views"].append(1e3 * _ms(lambda: [put(1, obs) for _ in range(n)]) / n)  # noqa: B023
        writes["gymnasium"].append(
            1e3 * _ms(lambda: [write_to_shared_memory(space, 1, obs, theirs) for _ in range(n)]) / n  # noqa: B023
        )
    env.close()
    every = np.concatenate([np.asarray(v) for k, v in slices.items() if k != "second_at_once"])
    # The preparation as it was before the pieces: per round a deep copy, the world, the
    # mission and each second whole.
    whole = np.concatenate(
        [copies["deep_copy"], at_once["world"], at_once["mission"], slices["second_at_once"]]
    )
    med = statistics.median
    out = {
        "scenario": "open_water",
        "rounds": args.rounds,
        "slices": {k: _stats(v) for k, v in slices.items() if k != "second_at_once"},
        "slices_per_preparation": round(len(every) / args.rounds, 1),
        "mean_wait_ms": round(float((every**2).sum() / (2.0 * every.sum())), 3),
        "mean_wait_at_once_ms": round(float((whole**2).sum() / (2.0 * whole.sum())), 3),
        "at_once": {
            "world": _stats(at_once["world"]),
            "mission_with_onboard": _stats(at_once["mission"]),
            "sensing_second": _stats(slices["second_at_once"]),
        },
        "config_copy_ms": {
            "snapshot_median": round(med(copies["snapshot"]), 2),
            "deep_copy_median": round(med(copies["deep_copy"]), 2),
            "deep_copy_over_snapshot": round(med(copies["deep_copy"]) / med(copies["snapshot"]), 2),
            "deep_copy_max": round(max(copies["deep_copy"]), 2),
            "snapshot_max": round(max(copies["snapshot"]), 2),
        },
        "turning_world_ms": {
            "at_once_median": round(med(turning_rows["at_once"]), 2),
            "longest_piece_median": round(med(turning_rows["longest_piece"]), 2),
        },
        "row_writer_us": {
            "views_median": round(med(writes["views"]), 2),
            "gymnasium_median": round(med(writes["gymnasium"]), 2),
            "gymnasium_over_views": round(med(writes["gymnasium"]) / med(writes["views"]), 1),
        },
        "cpu_probe_s": [probe_before, cpu_probe_s()],
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
