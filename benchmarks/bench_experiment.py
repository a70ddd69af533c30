"""Wall time of one Monte Carlo sweep: process pool at workers=1 vs 2, and Ray at workers=2.

Prints ONE JSON object. The three sweeps run side by side in this one process (the machine is
shared and noisy, so only their ratios mean much). The real mission is used when it imports
and a probe run succeeds; otherwise the synthetic stand-in (``synthetic.work_s`` CPU seconds
per run) is used and ``"mission": "synthetic"`` says so, with the probe's error.

    python benchmarks/bench_experiment.py                       # table2, 30 worlds (90 runs)
    python benchmarks/bench_experiment.py --runs 4 --synthetic  # harness only
    python benchmarks/bench_experiment.py --paper --no-sweeps   # experiment=paper, paper sizes
    python benchmarks/bench_experiment.py --paper --paper-runs 2 --synthetic --no-sweeps

``--paper`` adds ``paper_wall_s``: the wall time of ``python -m auvsim.experiment
experiment=paper workers=2`` (all four experiments at the paper's sizes unless ``--paper-runs``
shrinks every part), with ``paper_runs`` (missions flown) and ``paper_mission``.

``--med-eddies`` adds ``med_eddies_wall_s``: the wall time of ``experiment=med_eddies``
(issue 27, the long-range run function, process pool, 2 workers; ``--med-eddies-runs``
departures, default the experiment's), with ``med_eddies_runs`` and ``med_eddies_errors``
and a CPU probe (``med_eddies_cpu_probe_s``: a fixed pure-Python loop before and after).

    python benchmarks/bench_experiment.py --med-eddies --no-sweeps
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from auvsim import experiment as ex

# The synthetic stand-in lives with the tests (it is not part of the product).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "helpers"))
from synthetic_mission import synthetic_run  # noqa: E402


def _rows(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="", encoding="utf-8") as fh:
        return [
            {k: v for k, v in r.items() if k not in ex.TIMING_COLUMNS} for r in csv.DictReader(fh)
        ]


def _probe(spec: ex.ExperimentSpec) -> str | None:
    """None if the real mission runs the sweep's first task, else the reason it does not."""
    try:
        run_fn = ex.resolve_run_fn(None)
    except ValueError as e:
        return str(e)
    task = ex.plan_runs(spec.with_sizes(runs=1))[0]
    rec = ex.execute_task(run_fn, task)
    return None if rec["status"] == "ok" else rec["error"]


def _paper(out_dir: Path, run_fn, extra, mission: str, runs: int | None) -> dict:
    """Wall time of the paper suite (workers=2, process pool), timed around the whole call."""
    from omegaconf import OmegaConf

    from auvsim.experiment import paper

    exp = OmegaConf.to_container(OmegaConf.load(ex.spec.EXPERIMENT_DIR / "paper.yaml"))
    t0 = time.perf_counter()
    rep = paper.run_paper(
        exp, out_dir, run_fn=run_fn, workers=2, runs=runs, extra_overrides=extra,
        progress=False,
    )  # fmt: skip
    return {
        "paper_wall_s": round(time.perf_counter() - t0, 3),
        "paper_runs": sum(e["runs"] for e in rep["experiments"]),
        "paper_sizes": {
            e["experiment"]: [e["worlds"], e["executions"]] for e in rep["experiments"]
        },
        "paper_mission": mission,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiment", default="table2")
    ap.add_argument("--runs", type=int, default=30, help="Monte Carlo worlds")
    ap.add_argument("--synthetic", action="store_true", help="skip the real mission")
    ap.add_argument("--work-s", type=float, default=0.5, help="CPU s per synthetic run")
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--no-sweeps", action="store_true", help="skip the backend comparison")
    ap.add_argument("--paper", action="store_true", help="also time experiment=paper")
    ap.add_argument("--paper-runs", type=int, default=None, help="worlds per part (smoke)")
    ap.add_argument("--med-eddies", action="store_true", help="also time experiment=med_eddies")
    ap.add_argument("--med-eddies-runs", type=int, default=None, help="departures")
    args = ap.parse_args()

    spec = ex.load_experiment(args.experiment).with_sizes(runs=args.runs)
    reason = "--synthetic given" if args.synthetic else _probe(spec)
    if reason is None:
        run_fn, extra, mission = ex.resolve_run_fn(None), [], "real"
    else:
        run_fn, extra, mission = synthetic_run, [f"synthetic.work_s={args.work_s}"], "synthetic"

    out: dict = {
        "experiment": spec.name,
        "worlds": spec.runs,
        "runs": len(ex.plan_runs(spec)),
        "mission": mission,
        "cpu_count": os.cpu_count(),
    }
    if reason is not None:
        out["why_synthetic"] = reason
        out["synthetic_work_s"] = args.work_s
    tables = {}
    with tempfile.TemporaryDirectory(prefix="bench_experiment_") as tmp:
        configs = [("process", 1), ("process", 2)] + ([] if args.no_ray else [("ray", 2)])
        if args.no_sweeps:
            configs = []
        if args.paper:
            out.update(_paper(Path(tmp) / "paper", run_fn, extra, mission, args.paper_runs))
        if args.med_eddies:
            out.update(_med_eddies(Path(tmp) / "med_eddies", args.med_eddies_runs))
        for backend, workers in configs:
            key = f"{backend}_w{workers}"
            d = Path(tmp) / key
            if backend == "ray":
                try:
                    import ray
                except ImportError:
                    out["ray"] = "not installed"
                    continue
                t0 = time.perf_counter()
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
                out["ray_init_s"] = round(time.perf_counter() - t0, 3)
            t0 = time.perf_counter()
            res = ex.run_sweep(
                spec,
                d,
                run_fn=run_fn,
                backend=backend,
                workers=workers,
                extra_overrides=extra,
                progress=False,
                figures=False,
            )
            out[f"{key}_wall_s"] = round(time.perf_counter() - t0, 3)
            if backend == "ray":
                ray.shutdown()
            out[f"{key}_errors"] = sum(r["status"] != "ok" for r in res.records.values())
            tables[key] = _rows(d)
    if "process_w1_wall_s" in out and "process_w2_wall_s" in out:
        out["speedup_process_w2_vs_w1"] = round(
            out["process_w1_wall_s"] / out["process_w2_wall_s"], 3
        )
    if "ray_w2_wall_s" in out:
        out["ray_w2_over_process_w2"] = round(out["ray_w2_wall_s"] / out["process_w2_wall_s"], 3)
        out["speedup_ray_w2_vs_process_w1"] = round(
            out["process_w1_wall_s"] / out["ray_w2_wall_s"], 3
        )
    if tables:
        first = next(iter(tables.values()))
        out["identical_results_apart_from_timing"] = all(t == first for t in tables.values())
    print(json.dumps(out))


def _cpu_probe() -> float:
    """Wall seconds of a fixed pure-Python loop (about 0.5 s when the machine is quiet)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def _med_eddies(out_dir: Path, runs: int | None) -> dict:
    """Wall time of experiment=med_eddies on the process pool, 2 workers (issue 27)."""
    spec = ex.load_experiment("med_eddies")
    if runs is not None:
        spec = spec.with_sizes(runs=runs)
    probe0 = _cpu_probe()
    t0 = time.perf_counter()
    res = ex.run_sweep(
        spec, out_dir, run_fn=ex.resolve_run_fn("long_range"), backend="process", workers=2,
        progress=False, figures=False,
    )  # fmt: skip
    return {
        "med_eddies_wall_s": round(time.perf_counter() - t0, 1),
        "med_eddies_runs": len(ex.plan_runs(spec)),
        "med_eddies_errors": sum(r["status"] != "ok" for r in res.records.values()),
        "med_eddies_cpu_probe_s": [round(probe0, 3), round(_cpu_probe(), 3)],
    }


if __name__ == "__main__":
    main()
