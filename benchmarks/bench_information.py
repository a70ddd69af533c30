"""Does better information fly faster? Luxi, planning on the truth vs on the Kalman forecast.

With a near-optimal planner, planning on the true current and true obstacle states (the
``planner.forecast=oracle`` ablation) should never fly slower than planning on the onboard
Kalman forecast: any such pair is optimiser noise, not information (issue 10's target). For
luxi seeds 0..N-1 (default 10) this runs the main job's mission (FEP, re-planning on, no
recording) with both forecasts, for the testbed and the paper optimiser, and prints one JSON
object: the executed times per seed (``<opt>_oracle_s``, ``<opt>_kalman_s``), the pairs where
the oracle flew slower by more than ``--tolerance`` (default 0.5 %: the vehicle's own
execution noise between two different paths), and the wall time of each arm.

Run: ``python benchmarks/bench_information.py [--seeds 10] [--optimisers testbed paper]``.
"""

from __future__ import annotations

import argparse
import json
import time

from auvsim.mission.runner import run_from_overrides

OPTIMISERS = ("testbed", "paper")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--tolerance", type=float, default=0.005)
    ap.add_argument("--optimisers", nargs="+", default=list(OPTIMISERS), choices=OPTIMISERS)
    args = ap.parse_args()
    out: dict = {"scenario": "luxi", "seeds": list(range(args.seeds))}
    for opt in args.optimisers:
        times = {"oracle": [], "kalman": []}
        wall = {"oracle": 0.0, "kalman": 0.0}
        for seed in range(args.seeds):
            for forecast in ("oracle", "kalman"):
                t0 = time.perf_counter()
                m = run_from_overrides(
                    [
                        "scenario=luxi",
                        f"seed={seed}",
                        f"planner.optimizer={opt}",
                        f"planner.forecast={forecast}",
                        "mission.record=false",
                    ]
                )
                wall[forecast] += time.perf_counter() - t0
                t = m["execution_time_s"] if m["reached_goal"] else float("inf")
                times[forecast].append(round(float(t), 1))
        slower = [
            s
            for s, (o, k) in enumerate(zip(times["oracle"], times["kalman"], strict=True))
            if o > k * (1 + args.tolerance)
        ]
        out[f"{opt}_oracle_s"] = times["oracle"]
        out[f"{opt}_kalman_s"] = times["kalman"]
        out[f"{opt}_oracle_slower_seeds"] = slower
        out[f"{opt}_oracle_slower_count"] = len(slower)
        out[f"{opt}_wall_s"] = round(wall["oracle"] + wall["kalman"], 1)
    out["tolerance"] = args.tolerance
    print(json.dumps(out))


if __name__ == "__main__":
    main()
