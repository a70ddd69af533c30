"""Mission benchmark: wall time of the luxi main job and its split, in one run.

Prints one JSON object: ``luxi_wall_s`` (the CLI's whole run: config, world, mission, files),
``mission_wall_s`` (the loop alone), ``rtf`` (simulated seconds per wall second of the loop),
the split of the loop's wall time (physics + guidance, sensing + tracking, planning,
recording) as seconds and shares, and the same mission with recording off (the ratio shows
what the recording costs). The two arms run in ABBA order (recorded, bare, bare, recorded)
and report mean wall times; the split is that of the last recorded run.
Usage: ``python benchmarks/bench_mission.py [--seed 0]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _mission(seed: int, run_dir: Path | None, record: bool):
    from auvsim.mission import run_mission
    from auvsim.prepare import prepare

    over = ["scenario=luxi", f"seed={seed}", f"mission.record={str(record).lower()}"]
    cfg, world, _ = prepare(over)
    t0 = time.perf_counter()
    m = run_mission(cfg, world, run_dir)
    return m, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "auvsim.run",
                "scenario=luxi",
                f"seed={args.seed}",
                "quiet=true",
                f"hydra.run.dir={tmp}/cli",
            ],
            check=True,
        )
        cli_wall = time.perf_counter() - t0
        # ABBA order: each arm runs once before and once after the other, so warm caches and
        # a drifting machine load weigh on both alike; each arm reports its mean wall time.
        walls: dict[bool, list[float]] = {True: [], False: []}
        runs = {}
        for i, record in enumerate((True, False, False, True)):
            run_dir = Path(tmp) / f"rec{i}" if record else None
            runs[record] = _mission(args.seed, run_dir, record=record)
            walls[record].append(runs[record][1])
        (rec, rec_last_wall), (bare, _) = runs[True], runs[False]
        rec_wall = sum(walls[True]) / len(walls[True])
        bare_wall = sum(walls[False]) / len(walls[False])
    sim = rec.metrics["sim_time_s"]
    split = {k: round(v, 3) for k, v in rec.timing.items()}
    other = rec_last_wall - sum(rec.timing.values())  # the split is of the last recorded run
    out = {
        "luxi_wall_s": round(cli_wall, 2),
        "mission_wall_s": round(rec_wall, 3),
        "rtf": round(sim / rec_wall, 1),
        "sim_time_s": sim,
        "reached_goal": rec.metrics["reached_goal"],
        "replans": rec.metrics["replans"],
        "split_s": {**split, "loop_other": round(other, 3)},
        "split_share": {k: round(v / rec_last_wall, 3) for k, v in rec.timing.items()},
        "mission_wall_no_recording_s": round(bare_wall, 3),
        "recording_cost_ratio": round(rec_wall / bare_wall, 3),
        "rtf_no_recording": round(bare.metrics["sim_time_s"] / bare_wall, 1),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
