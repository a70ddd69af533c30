"""How much a busy second core slows one env loop: the machine's part of two-process scaling.

Prints one JSON object. ``bench_env.py`` splits a two-process throughput ratio into
2 x stepping efficiency (the software's part) x step speed (the two processes' step time
against one process's); this benchmark says how much of that step speed this machine takes
whatever the neighbour does. In interleaved rounds, one env loop (``auvsim/Scenario-v0``,
greedy policy, from ``reset(seed=0)``, resets included) is timed inside its ``step`` calls:

* ``alone``: nothing else running;
* ``beside_spinner``: another process runs a pure-Python loop that touches almost no memory
  (it shares nothing with the env but the machine: the second core, its clock, the host);
* ``beside_env``: another process runs the same env loop (two independent env processes,
  ``bench_env.py``'s ``independent`` row);
* ``beside_memory``: another process streams a 32 MB numpy array (more than the 2 MiB of L2,
  a share of the L3) over and over.

Per neighbour: ``step_ms`` per round and ``speed_vs_alone``, each round's alone step time over
its own (paired, the same seconds), with the median. 1.0: the neighbour costs nothing; if
``beside_spinner`` is as low as ``beside_env``, the loss is the machine's and not the two
envs' shared caches.

Usage: ``python benchmarks/bench_neighbour.py [--rounds 8] [--steps 300]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import time
import warnings

from bench_env import _loop_times, cpu_probe_s

NEIGHBOURS = ("alone", "beside_spinner", "beside_env", "beside_memory")


def _spinner(stop) -> None:
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def _memory_streamer(stop) -> None:
    import numpy as np

    a = np.random.default_rng(0).random(4_000_000)  # 32 MB
    while not stop.is_set():
        a *= 1.0000001


def _env_neighbour(stop, steps: int) -> None:
    while not stop.is_set():
        _loop_times("open_water", 5.0, steps, 1)


def _step_ms(steps: int) -> float:
    """Mean wall ms inside ``env.step`` over ``steps`` steps of one env loop."""
    _, _, stepping = _loop_times("open_water", 5.0, steps, 0)
    return 1e3 * stepping / steps


def main() -> None:
    warnings.filterwarnings("ignore")
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args()
    if args.rounds < 1 or args.steps < 10:
        ap.error("--rounds must be >= 1 and --steps >= 10")
    ctx = mp.get_context("fork")
    probe_before = cpu_probe_s()
    _step_ms(20)  # warm-up: numba's compiled EM loaded, first imports done
    rows: dict[str, list[float]] = {k: [] for k in NEIGHBOURS}
    for _ in range(args.rounds):
        for name in NEIGHBOURS:
            stop = ctx.Event()
            proc = None
            if name != "alone":
                target, extra = {
                    "beside_spinner": (_spinner, ()),
                    "beside_env": (_env_neighbour, (50,)),
                    "beside_memory": (_memory_streamer, ()),
                }[name]
                proc = ctx.Process(target=target, args=(stop, *extra), daemon=True)
                proc.start()
                time.sleep(1.0)  # the neighbour is up and busy
            try:
                rows[name].append(round(_step_ms(args.steps), 3))
            finally:
                if proc is not None:
                    stop.set()
                    proc.join(timeout=30)
                    if proc.is_alive():
                        proc.terminate()
    alone = rows["alone"]
    out: dict = {"scenario": "open_water", "decision_period_s": 5.0, "steps": args.steps}
    out["rounds"] = args.rounds
    for name in NEIGHBOURS:
        speed = [round(a / b, 3) for a, b in zip(alone, rows[name], strict=True)]
        out[name] = {
            "step_ms": rows[name],
            "speed_vs_alone": speed,
            "median_speed_vs_alone": round(statistics.median(speed), 3),
        }
    out["load_average_1min"] = round(os.getloadavg()[0], 2)
    out["cpu_probe_s"] = [probe_before, cpu_probe_s()]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
