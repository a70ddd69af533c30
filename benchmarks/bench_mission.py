"""Mission benchmark: the luxi main job, first and warm, and the split of its time, in one run.

Prints one JSON object (seconds unless named otherwise):

* ``first_run_wall_s``: ``python -m auvsim.run scenario=luxi quiet=true`` in a fresh process
  with an empty numba cache (``NUMBA_CACHE_DIR`` = a new directory): what the first run after
  an install costs, compilation included; ``first_run_compile_s`` is its ``compile_s``;
* ``luxi_wall_s``: the same command again (kernels now load from that cache; the mean of the
  recorded runs of the ABBA below), the warm main job as a user meets it (imports, config, world, warm-up, mission, files);
  ``luxi_compile_s`` its ``compile_s`` (loading the cached kernels);
  ``luxi_wall_no_recording_s``: the same with ``mission.record=false``, run in ABBA order
  with a second recorded run (``--rounds`` CLI pairs), and ``cli_recording_cost_ratio`` the
  ratio of their means: what recording costs the main job;
* ``import_s``: ``import auvsim.mission.runner`` in a fresh process, less an empty interpreter;
* in this process, after :func:`auvsim.mission.warmup.warm_up` and ``import rerun`` (timed as
  ``rerun_import_s``), the mission with and without recording in ABBA order over
  ``--rounds`` (recorded, bare, bare, recorded, ...: warm caches and a drifting machine load
  weigh on both arms alike), mean wall times: ``mission_wall_s`` /
  ``mission_wall_no_recording_s`` (``run_mission``: the loop plus building the mission, the
  recorder and writing the files) and their ratio ``recording_cost_ratio``. With a second
  core the recorder runs in a child process (``auvsim.recording.process``), which imports
  Rerun and the planner classes itself (about a second) for every mission: in this process
  that start-up is paid in full by each recorded mission, where the CLI also pays importing
  Rerun in-process without it;
* ``split_s``, the mean over the recorded missions: the loop's timed parts (physics +
  guidance, sensing + tracking, planning, recording: the mission's own share, pickling each
  call for the child), ``loop_other`` (the rest of the loop: clearance, threat and goal
  checks, bookkeeping) and ``outside_loop`` (building the mission and the recorder, waiting
  for the recorder to finish the file, writing the files); ``split_share`` the same over
  ``mission_wall_s`` (their mean wall time); ``rtf`` simulated seconds per wall second of
  the recorded mission.

``cpu_probe_s``: a fixed pure-Python loop timed before and after the benchmark (about 0.5 s
on this machine when it is quiet), to tell a slow run from a loaded machine.

Usage: ``python benchmarks/bench_mission.py [--seed 0] [--rounds 2]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _cli(seed: int, run_dir: Path, env: dict, record: bool = True) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "auvsim.run", "scenario=luxi", f"seed={seed}", "quiet=true",
           f"hydra.run.dir={run_dir}", f"mission.record={str(record).lower()}"]  # fmt: skip
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env)
    wall = time.perf_counter() - t0
    return wall, json.loads((run_dir / "metrics.json").read_text())


def _cpu_probe() -> float:
    """Wall seconds of a fixed pure-Python loop: how fast one core is right now (about 0.5 s
    on this project's machine when it is quiet; more when other work shares it)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def _python_wall(code: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - t0


def _mission(seed: int, run_dir: Path | None, record: bool):
    from auvsim.mission.runner import run_mission
    from auvsim.run import prepare

    over = ["scenario=luxi", f"seed={seed}", f"mission.record={str(record).lower()}"]
    cfg, world, _ = prepare(over)
    t0 = time.perf_counter()
    m = run_mission(cfg, world, run_dir)
    return m, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=2)  # 2 = one ABBA block
    args = ap.parse_args()
    probe_before = _cpu_probe()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "numba-cache")}
        first_wall, first = _cli(args.seed, tmp / "first", env)
        warm_wall, warm = _cli(args.seed, tmp / "warm", env)
        cli_walls: dict[bool, list[float]] = {True: [warm_wall], False: []}
        for k in range(2 * args.rounds - 1):  # warm (recorded) first: A B B A A B ...
            record = (k % 4) in (2, 3)
            cli_walls[record].append(_cli(args.seed, tmp / f"cli{k}", env, record)[0])
        import_s = _python_wall("import auvsim.mission.runner") - _python_wall("pass")

        from auvsim.mission.warmup import warm_up

        warm_up()
        t0 = time.perf_counter()
        import rerun  # noqa: F401

        rerun_import_s = time.perf_counter() - t0
        walls: dict[bool, list[float]] = {True: [], False: []}
        runs = {}
        splits: list[dict[str, float]] = []  # of each recorded mission
        for k in range(args.rounds):
            for record in (True, False) if k % 2 == 0 else (False, True):  # ABBA
                run_dir = tmp / f"rec{k}" if record else None
                runs[record] = _mission(args.seed, run_dir, record=record)
                walls[record].append(runs[record][1])
                if record:
                    m, wall = runs[record]
                    one = dict(m.timing)
                    one["loop_other"] = m.metrics["wall_s"] - sum(m.timing.values())
                    one["outside_loop"] = wall - m.metrics["wall_s"]
                    splits.append(one)
    rec, bare = runs[True][0], runs[False][0]
    rec_wall = sum(walls[True]) / len(walls[True])
    bare_wall = sum(walls[False]) / len(walls[False])
    # The split of the recorded missions, averaged over the rounds (one mission alone moves
    # by a few per cent with the machine's load), and its share of their mean wall time.
    split = {k: round(sum(s[k] for s in splits) / len(splits), 3) for k in splits[0]}
    sim = rec.metrics["sim_time_s"]
    out = {
        "first_run_wall_s": round(first_wall, 2),
        "first_run_compile_s": round(first["compile_s"], 2),
        "luxi_wall_s": round(sum(cli_walls[True]) / len(cli_walls[True]), 2),
        "luxi_compile_s": round(warm["compile_s"], 2),
        "luxi_wall_no_recording_s": round(sum(cli_walls[False]) / len(cli_walls[False]), 2),
        "cli_recording_cost_ratio": round(
            (sum(cli_walls[True]) / len(cli_walls[True]))
            / (sum(cli_walls[False]) / len(cli_walls[False])),
            3,
        ),
        "import_s": round(import_s, 2),
        "rerun_import_s": round(rerun_import_s, 2),
        "mission_wall_s": round(rec_wall, 3),
        "mission_wall_no_recording_s": round(bare_wall, 3),
        "recording_cost_ratio": round(rec_wall / bare_wall, 3),
        "rtf": round(sim / rec_wall, 1),
        "rtf_no_recording": round(bare.metrics["sim_time_s"] / bare_wall, 1),
        "sim_time_s": sim,
        "reached_goal": rec.metrics["reached_goal"],
        "replans": rec.metrics["replans"],
        "planning_cpu_s": round(rec.metrics["planning_cpu_s"], 3),
        "split_s": split,
        "split_share": {k: round(v / rec_wall, 3) for k, v in split.items()},
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_probe_s": [round(probe_before, 3), round(_cpu_probe(), 3)],
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
