"""The run figures on a luxi run directory: ``python -m auvsim.figures RUN_DIR``, warm.

Flies the luxi main job once (``quiet=true``, no recording) into a temporary directory, then
draws its figures ``--rounds`` times with the CLI, each in a fresh interpreter (a warm run: the
matplotlib font cache and the numba cache exist, nothing is compiled), and once in-process
split into its parts. Prints one JSON object:

* ``cli_wall_s`` / ``cli_cpu_s``: each CLI round's wall and CPU time (the child's user + sys),
  and their medians; the target is 3 s warm;
* ``parts_cpu_s``: CPU time in-process of importing matplotlib, reading the run directory,
  drawing and saving the map, drawing and saving the timeline;
* ``cpu_probe_s``: a fixed pure-Python loop timed before and after (about 0.5 s on this
  machine when it is quiet), to tell a slow run from a loaded machine.

Usage: ``python benchmarks/bench_figures.py [--seed 0] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _cpu_probe() -> float:
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _cli_round(run_dir: Path) -> tuple[float, float]:
    cpu0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run([sys.executable, "-m", "auvsim.figures", str(run_dir)], check=True,
                   stdout=subprocess.DEVNULL)  # fmt: skip
    return time.perf_counter() - t0, _children_cpu() - cpu0


def _parts(run_dir: Path) -> dict[str, float]:
    c = time.process_time
    t0 = c()
    import matplotlib.figure  # noqa: F401

    t1 = c()
    import auvsim.figures as figs

    run = figs.load_run(run_dir)
    _ = run.chart
    t2 = c()
    figs.save_png(figs.draw_map(run), run_dir / "map.png")
    t3 = c()
    figs.save_png(figs.draw_timeline(run), run_dir / "timeline.png")
    t4 = c()
    return {"import_matplotlib": t1 - t0, "read_run": t2 - t1, "map": t3 - t2,
            "timeline": t4 - t3}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    probe_before = _cpu_probe()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "luxi"
        subprocess.run(
            [sys.executable, "-m", "auvsim.run", "scenario=luxi", f"seed={args.seed}",
             "quiet=true", "mission.record=false", f"hydra.run.dir={run_dir}"],
            check=True, stdout=subprocess.DEVNULL, env=os.environ,
        )  # fmt: skip
        rounds = [_cli_round(run_dir) for _ in range(args.rounds)]
        parts = _parts(run_dir)
    walls, cpus = [w for w, _ in rounds], [c for _, c in rounds]
    print(json.dumps({
        "cli_wall_s": walls, "cli_cpu_s": cpus,
        "cli_wall_median_s": statistics.median(walls), "cli_cpu_median_s": statistics.median(cpus),
        "target_s": 3.0, "parts_cpu_s": parts,
        "cpu_probe_s": [probe_before, _cpu_probe()], "load_average": os.getloadavg(),
    }, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()
