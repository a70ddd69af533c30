"""Wall time of one Monte Carlo sweep: process pool at workers=1 vs 2, and Ray at workers=2.

Prints ONE JSON object. The three sweeps run side by side in this one process (the machine is
shared and noisy, so only their ratios mean much). The real mission is used when it imports
and a probe run succeeds; otherwise the synthetic stand-in (``synthetic.work_s`` CPU seconds
per run) is used and ``"mission": "synthetic"`` says so, with the probe's error.

    python benchmarks/bench_experiment.py                       # table2, 30 worlds (90 runs)
    python benchmarks/bench_experiment.py --runs 4 --synthetic  # harness only
    python benchmarks/bench_experiment.py --paper --no-sweeps   # experiment=paper, paper sizes
    python benchmarks/bench_experiment.py --paper --paper-runs 2 --synthetic --no-sweeps

``--profile K`` adds ``profile``: CPU seconds (process time, so other tenants' load does not
count) per part of a mission (config, world generation, onboard set-up, pre-departure sensing,
planning, in-flight sensing, flying, the rest), measured serially on K worlds x every arm x one
execution of each paper part and scaled to the part's size at the paper's sizes, with
``cpu_probe_s`` before and after.

    python benchmarks/bench_experiment.py --no-sweeps --profile 3

``--paper`` adds ``paper_wall_s``: the wall time of ``python -m auvsim.experiment
experiment=paper workers=2`` (all four experiments at the paper's sizes unless ``--paper-runs``
shrinks every part), with ``paper_runs`` (missions flown) and ``paper_mission``.

``--med-eddies`` adds ``med_eddies_wall_s``: the wall time of ``experiment=med_eddies``
(issue 27, the long-range run function, process pool, 2 workers; ``--med-eddies-runs``
departures, default the experiment's), with ``med_eddies_runs`` and ``med_eddies_errors``
and a CPU probe (``med_eddies_cpu_probe_s``: a fixed pure-Python loop before and after).

    python benchmarks/bench_experiment.py --med-eddies --no-sweeps [--med-eddies-out DIR]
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


def _cpu_probe() -> float:
    """Wall seconds of a fixed pure-Python loop (as benchmarks/bench_mission.py)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


PARTS = ("config", "world", "onboard", "presense", "planning", "sensing_in_flight")


def _instrument(cpu: dict[str, float]):
    """Wrap the mission's parts so each adds its process time to ``cpu``; returns undo()."""
    from auvsim.config import prepare
    from auvsim.mission import loop

    targets = [
        (prepare, "compose_seeded", "config"),
        (prepare, "build_world", "world"),
        (loop.Mission, "__init__", "onboard"),
        (loop.Mission, "_presense", "presense"),
        (loop.Mission, "_plan", "planning"),
        (loop.Mission, "_sense", "sensing_in_flight"),
        (loop.Mission, "run", "mission_run"),
        (loop, "run_from_overrides", "total"),
    ]
    saved = []
    for owner, name, part in targets:
        fn = getattr(owner, name)
        saved.append((owner, name, fn))

        def timed(*a, _fn=fn, _part=part, **k):
            t0 = time.process_time()
            try:
                return _fn(*a, **k)
            finally:
                cpu[_part] += time.process_time() - t0

        setattr(owner, name, timed)

    def undo():
        for owner, name, fn in saved:
            setattr(owner, name, fn)

    return undo


def _profile(worlds: int) -> dict:
    """CPU seconds per mission part of each paper part, scaled to the paper's sizes."""
    from omegaconf import OmegaConf

    from auvsim.experiment import paper
    from auvsim.mission import loop

    exp = OmegaConf.to_container(OmegaConf.load(ex.spec.EXPERIMENT_DIR / "paper.yaml"))
    out: dict = {"cpu_probe_s": [round(_cpu_probe(), 3)], "worlds_measured": worlds, "parts": {}}
    for full in paper.suite_specs(exp):
        spec = full.with_sizes(runs=worlds, executions=1)
        tasks = ex.plan_runs(spec)
        cpu = dict.fromkeys((*PARTS, "mission_run", "total"), 0.0)
        undo = _instrument(cpu)
        try:
            for t in tasks:
                loop.run_from_overrides(list(t.overrides))
        finally:
            undo()
        cpu["flying"] = cpu.pop("mission_run") - (
            cpu["presense"] + cpu["planning"] + cpu["sensing_in_flight"]
        )
        total = cpu.pop("total")
        cpu["other"] = total - sum(cpu.values())
        scale = len(ex.plan_runs(full)) / len(tasks)
        out["parts"][full.name] = {
            "runs_measured": len(tasks),
            "cpu_s_per_run": round(total / len(tasks), 3),
            "paper_cpu_s": {k: round(v * scale, 1) for k, v in cpu.items()},
            "paper_cpu_s_total": round(total * scale, 1),
        }
    out["paper_cpu_s_total"] = round(sum(p["paper_cpu_s_total"] for p in out["parts"].values()), 1)
    out["cpu_probe_s"].append(round(_cpu_probe(), 3))
    return out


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
    ap.add_argument("--profile", type=int, default=0, help="CPU per mission part on K worlds")
    ap.add_argument("--med-eddies", action="store_true", help="also time experiment=med_eddies")
    ap.add_argument("--med-eddies-runs", type=int, default=None, help="departures")
    ap.add_argument(
        "--med-eddies-out", type=Path, default=None,
        help="keep experiment=med_eddies's sweep (results.csv, summary.md) in this directory",
    )  # fmt: skip
    args = ap.parse_args()
    if args.profile:
        return print(json.dumps({"profile": _profile(args.profile)}))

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
            where = args.med_eddies_out or Path(tmp) / "med_eddies"
            out.update(_med_eddies(where, args.med_eddies_runs))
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
