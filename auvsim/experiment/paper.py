"""``experiment=paper``: all four experiments of the paper's Section 5 and one report.

Runs ``table2`` (30 worlds), ``safety`` (100), ``replanning`` (50 x 5) and ``luxi`` (10 x 5) —
the sizes of ``conf/experiment/paper.yaml`` — each as an ordinary sweep in
``<out_dir>/<experiment>/`` (so each resumes on its own), then writes ``paper.md`` and
``paper.json``: every figure the paper gives beside ours with its interval, the PNG figures, the
wall time. With ``with_variants`` the readings of Section 5.1 (issue 12, item 3) run too, and a
table says which of them, if any, brings back Table 2's combination.

Table 2's combination (paper figures from its Table 2):

- OCIP executed / expected = 641.2 / 532.0 = 1.205 (the current costs OCIP 20 %);
- SCP executed / expected = 612.1 / 540.8 = 1.132 (the snapshot goes stale);
- FCP saves 6.6 % of the execution time against SCP;
- FCP expected / OCIP expected = 571.7 / 532.0 = 1.075 (FCP expects 7.5 % more than the
  still-water line, since it plans against the currents it forecasts).

A figure "reproduces" when the paper's value lies inside our 95 % interval.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvsim.errors import bad_input
from auvsim.experiment import stats as stats
from auvsim.experiment.runfns import RunFn, resolve_run_fn, run_fn_name
from auvsim.experiment.spec import ExperimentSpec, load_experiment
from auvsim.experiment.store import (
    SweepLock,
    default_out_dir,
    prepare_out_dir,
    write_json_atomic,
    write_text_atomic,
)
from auvsim.experiment.summary import MISSION_RUN_FN, per_world, render_energy
from auvsim.experiment.sweep import run_sweep
from auvsim.experiment.table import flatten_record

#: Table 2 (paper Sec. 5.1): (name, paper value, how we measure it).
TABLE2_COMBINATION = (
    ("OCIP executed / expected", 641.2 / 532.0),
    ("SCP executed / expected", 612.1 / 540.8),
    ("FCP saving vs SCP, execution (%)", 6.6),
    ("FCP expected / OCIP expected", 571.7 / 532.0),
)


def cpu_probe_s() -> float:
    """Wall seconds of a fixed pure-Python loop: how fast one core is right now (about 0.5 s on
    the project's 2-core machine when it is quiet; more when other work shares it)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def provenance() -> dict[str, Any]:
    """Which code produced a report, and where: the git commit (and whether the tree had
    changes besides ``docs/results/``), the machine, its cores and a CPU probe."""
    root = Path(__file__).resolve().parents[2]

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(
                ["git", *args], cwd=root, capture_output=True, text=True, timeout=10
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    status = git("status", "--porcelain", "--untracked-files=no")
    changed = (
        None if status is None else [ln for ln in status.splitlines() if "docs/results/" not in ln]
    )
    cpu_model = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "commit": git("rev-parse", "HEAD"),
        "uncommitted_changes": None if changed is None else bool(changed),
        "machine": platform.node(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_model": cpu_model or platform.processor() or None,
        "cpu_count": os.cpu_count(),
    }


def suite_specs(
    experiment: Mapping[str, Any],
    runs: int | None = None,
    executions: int | None = None,
    with_variants: bool | None = None,
) -> list[ExperimentSpec]:
    """The specs of the paper suite at its sizes (or all at ``runs``/``executions``)."""
    parts = list(experiment.get("suite") or ())
    if with_variants if with_variants is not None else bool(experiment.get("with_variants")):
        parts += list(experiment.get("variants") or ())
    specs = []
    for p in parts:
        spec = load_experiment(str(p["experiment"]))
        specs.append(
            spec.with_sizes(
                runs=runs if runs is not None else p.get("runs"),
                executions=executions if executions is not None else p.get("executions"),
            )
        )
    return specs


def run_paper(
    experiment: Mapping[str, Any],
    out_dir: Path,
    *,
    run_fn: RunFn | None = None,
    backend: str = "process",
    workers: int = 2,
    ray_address: str | None = None,
    runs: int | None = None,
    executions: int | None = None,
    with_variants: bool | None = None,
    extra_overrides: Sequence[str] = (),
    progress: bool = True,
    figures: bool = True,
) -> dict[str, Any]:
    """Run the suite into ``out_dir``; write ``paper.md`` and ``paper.json``; return the latter.

    ``wall_s`` is this session's wall time (a resumed session counts only what it ran).
    """
    run_fn = run_fn if run_fn is not None else resolve_run_fn(None)
    out_dir = Path(out_dir)
    prepare_out_dir(out_dir)
    specs = suite_specs(experiment, runs, executions, with_variants)
    parts: list[dict[str, Any]] = []
    origin = provenance()
    probe_before = cpu_probe_s()
    with SweepLock(out_dir):
        t_all = time.perf_counter()
        for spec in specs:
            t0 = time.perf_counter()
            res = run_sweep(
                spec,
                out_dir / spec.name,
                run_fn=run_fn,
                backend=backend,
                workers=workers,
                ray_address=ray_address,
                extra_overrides=extra_overrides,
                progress=progress,
                figures=figures,
            )
            rows = [
                flatten_record(res.records[t.run_id]) for t in res.tasks if t.run_id in res.records
            ]
            parts.append(
                {
                    "experiment": spec.name,
                    "spec": spec,
                    "summary": dict(res.summary),
                    "rows": rows,
                    "wall_s": time.perf_counter() - t0,
                    "ran": len(res.executed),
                }
            )
        wall = time.perf_counter() - t_all
    origin["cpu_probe_s"] = [round(probe_before, 3), round(cpu_probe_s(), 3)]
    report = {
        "title": str(experiment.get("title", "paper")),
        "provenance": origin,
        "extra_overrides": list(extra_overrides),
        "run_fn": run_fn_name(run_fn),
        "backend": backend,
        "workers": workers,
        "wall_s": wall,
        "experiments": [part_report(p, out_dir) for p in parts],
        "table2_readings": [
            table2_reading(p["spec"], p["rows"], p["summary"])
            for p in parts
            if set(p["spec"].arm_names) >= {"ocip", "scp", "fcp"}
        ],
    }
    write_json_atomic(out_dir / "paper.json", report)
    write_text_atomic(out_dir / "paper.md", render_paper(report))
    return report


def part_report(part: Mapping[str, Any], out_dir: Path | None = None) -> dict[str, Any]:
    """One part's entry of ``paper.json``: sizes, wall time, figures, the paper's figures beside
    ours, energy beside time and the part's summary (what ``scripts/readme_tables.py`` reads).
    With ``out_dir``, only the figures drawn there (a path map needs missions: none for
    another run function)."""
    spec, summary = part["spec"], part["summary"]
    figures = [f"{part['experiment']}/{f.file}" for f in spec.figures]
    if out_dir is not None:
        figures = [f for f in figures if (Path(out_dir) / f).is_file()]
    return {
        "experiment": part["experiment"],
        "worlds": spec.runs,
        "executions": spec.executions,
        "runs": len(part["rows"]),
        "ran": part["ran"],
        "wall_s": part["wall_s"],
        "figures": figures,
        "paper_figures": paper_figures(spec, summary),
        "energy": summary.get("energy") or [],
        "summary": {
            k: summary.get(k) for k in ("runs", "means", "comparisons", "safety", "energy", "cells")
        },
    }


def paper_figures(spec: ExperimentSpec, summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every figure the paper gives for ``spec`` beside ours: means, savings, ratios, rates."""
    out = []
    for r in summary.get("means", []):
        if r.get("paper") is not None:
            out.append(
                {
                    "what": f"{r['metric']}, {r['arm']}",
                    "paper": r["paper"],
                    "ours": r["mean"],
                    "lo": r["lo"],
                    "hi": r["hi"],
                    "n": r["n"],
                }
            )
    for c in summary.get("comparisons", []):
        what = f"{c['metric']}, {c['treatment']} vs {c['reference']}"
        if c.get("paper_saving_pct") is not None:
            out.append(
                {
                    "what": f"{what}: saving %",
                    "paper": c["paper_saving_pct"],
                    "ours": c["saving_pct"],
                    "lo": c["saving_lo_pct"],
                    "hi": c["saving_hi_pct"],
                    "n": c["n"],
                }
            )
        if c.get("paper_ratio") is not None:
            # The ratio of means has no t interval of its own; the saving's interval gives one:
            # ratio = 1 - saving / 100.
            lo, hi = c.get("saving_hi_pct"), c.get("saving_lo_pct")
            out.append(
                {
                    "what": f"{what}: ratio",
                    "paper": c["paper_ratio"],
                    "ours": c["ratio"],
                    "lo": None if lo is None else 1 - lo / 100,
                    "hi": None if hi is None else 1 - hi / 100,
                    "n": c["n"],
                }
            )
    for r in (summary.get("safety") or {}).get("table", []):
        if r.get("paper_pct") is not None:
            out.append(
                {
                    "what": f"safety rate % at {r['distance_m']:g} m, {r['arm']}",
                    "paper": r["paper_pct"],
                    "ours": r["rate_pct"],
                    "lo": r["lo_pct"],
                    "hi": r["hi_pct"],
                    "n": r["n"],
                }
            )
    for f in out:
        f["inside"] = _inside(f)
    return out


def _inside(f: Mapping[str, Any]) -> bool | None:
    if f.get("lo") is None or f.get("hi") is None or f.get("paper") is None:
        return None
    return bool(f["lo"] <= f["paper"] <= f["hi"])


def _ratio_ci(spec, rows, num: tuple[str, str], den: tuple[str, str]) -> stats.MeanCI:
    """Mean over worlds of ``metric_a[arm_a] / metric_b[arm_b]`` per world, with t interval."""
    a = per_world(spec, rows, num[1])[num[0]]
    b = per_world(spec, rows, den[1])[den[0]]
    with np.errstate(divide="ignore", invalid="ignore"):
        return stats.mean_ci(a / b, spec.level)


def table2_reading(
    spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]
) -> dict[str, Any]:
    """Table 2's four figures (:data:`TABLE2_COMBINATION`) measured on one sweep."""
    ocip = _ratio_ci(spec, rows, ("ocip", "execution_time_s"), ("ocip", "expected_time_s"))
    scp = _ratio_ci(spec, rows, ("scp", "execution_time_s"), ("scp", "expected_time_s"))
    fcp_exp = _ratio_ci(spec, rows, ("fcp", "expected_time_s"), ("ocip", "expected_time_s"))
    comp = next(
        (
            c
            for c in summary.get("comparisons", [])
            if (c["treatment"], c["reference"], c["metric"]) == ("fcp", "scp", "execution_time_s")
        ),
        None,
    )
    ours = [
        (ocip.mean, ocip.lo, ocip.hi),
        (scp.mean, scp.lo, scp.hi),
        (None, None, None)
        if comp is None
        else (comp["saving_pct"], comp["saving_lo_pct"], comp["saving_hi_pct"]),
        (fcp_exp.mean, fcp_exp.lo, fcp_exp.hi),
    ]
    figs = []
    for (what, paper), (m, lo, hi) in zip(TABLE2_COMBINATION, ours, strict=True):
        f = {"what": what, "paper": paper, "ours": _fin(m), "lo": _fin(lo), "hi": _fin(hi)}
        f["inside"] = _inside(f)
        figs.append(f)
    return {
        "experiment": spec.name,
        "title": spec.title,
        "figures": figs,
        "combination": all(f["inside"] for f in figs),
    }


def _fin(v: Any) -> float | None:
    return None if v is None or not np.isfinite(v) else float(v)


def _f(v: Any, nd: int = 2) -> str:
    return "—" if v is None else f"{v:.{nd}f}"


def _yes(v: bool | None) -> str:
    return "—" if v is None else ("yes" if v else "no")


def render_paper(report: Mapping[str, Any]) -> str:
    """``paper.md`` from :func:`run_paper`'s report."""
    out = [f"# {report['title']}", ""]
    fn = report["run_fn"]
    out.append(
        f"Run function `{fn}`"
        + (
            " (the testbed's mission)"
            if fn == MISSION_RUN_FN
            else f" — **not the testbed's mission (`{MISSION_RUN_FN}`): no planner result here**"
        )
        + f"; backend {report['backend']}, workers={report['workers']}; wall time of this "
        f"session {report['wall_s']:.1f} s ({report['wall_s'] / 60:.1f} min)."
    )
    out += _provenance_lines(report.get("provenance"), report.get("extra_overrides"))
    out += [
        "",
        "Intervals: 95 % Student-t over worlds (Wilson for rates); 'inside' = the "
        "paper's figure lies in our interval.",
        "",
    ]
    out += [
        "| experiment | worlds × executions | runs | ran now | wall s |",
        "|---|---|---:|---:|---:|",
    ]
    for e in report["experiments"]:
        out.append(
            f"| {e['experiment']} | {e['worlds']} × {e['executions']} | {e['runs']} | "
            f"{e['ran']} | {e['wall_s']:.1f} |"
        )
    for e in report["experiments"]:
        out += [
            "",
            f"## {e['experiment']}",
            "",
            f"Details: `{e['experiment']}/summary.md`.",
            "",
            "| figure | paper | ours | 95 % CI | n | inside |",
            "|---|---:|---:|---|---:|---|",
        ]
        for f in e["paper_figures"]:
            out.append(
                f"| {f['what']} | {_f(f['paper'])} | {_f(f['ours'])} | "
                f"[{_f(f['lo'])}, {_f(f['hi'])}] | {f['n']} | {_yes(f['inside'])} |"
            )
        out += render_energy(e.get("energy") or [], heading="###")
        if e["figures"]:
            out += [""] + [f"![{p}]({p})" for p in e["figures"]]
    readings = report.get("table2_readings") or []
    if readings:
        names = [w for w, _ in TABLE2_COMBINATION]
        out += [
            "",
            "## Table 2's combination under each reading",
            "",
            "| reading | " + " | ".join(names) + " | all inside |",
            "|---|" + "---|" * len(names) + "---|",
            "| paper | " + " | ".join(_f(p) for _, p in TABLE2_COMBINATION) + " | |",
        ]
        for r in readings:
            cells = [
                f"{_f(f['ours'])} [{_f(f['lo'])}, {_f(f['hi'])}] {_yes(f['inside'])}"
                for f in r["figures"]
            ]
            out.append(
                f"| {r['experiment']} | " + " | ".join(cells) + f" | {_yes(r['combination'])} |"
            )
        back = [r["experiment"] for r in readings if r["combination"]]
        out += [
            "",
            "Readings that bring the whole combination back: "
            + (", ".join(back) if back else "none")
            + ".",
        ]
    return "\n".join(out) + "\n"


def _provenance_lines(origin: Mapping[str, Any] | None, extra) -> list[str]:
    if not origin:
        return []
    dirty = " (with uncommitted changes)" if origin.get("uncommitted_changes") else ""
    probe = origin.get("cpu_probe_s") or []
    lines = [
        "",
        f"Commit `{origin.get('commit')}`{dirty}; machine `{origin.get('machine')}` "
        f"({origin.get('cpu_model')}, {origin.get('cpu_count')} cores, {origin.get('platform')}, "
        f"Python {origin.get('python')}); CPU probe before/after "
        + " / ".join(f"{x:.2f} s" for x in probe)
        + " (0.5 s on the quiet 2-core machine: larger means other work shared it).",
    ]
    if extra:
        lines.append(f"Overrides on every run: `{' '.join(extra)}`.")
    return lines


def main(cfg, experiment: Mapping[str, Any], *, workers: int, runs, grid) -> int:
    """The CLI's ``experiment=paper`` branch (arguments already checked by the caller)."""
    if grid is not None:
        return bad_input(
            "auvsim.experiment",
            "experiment=paper takes no grid (run a grid on one experiment instead)",
        )
    try:
        run_fn = resolve_run_fn(cfg.run_fn)
        executions = cfg.executions
        specs = suite_specs(experiment, runs, executions)  # validates every part's sizes
        out_dir = Path(cfg.out_dir) if cfg.out_dir else default_out_dir("paper")
        prepare_out_dir(out_dir)
    except ValueError as e:
        return bad_input("auvsim.experiment", " ".join(str(e).split()))
    print(f"experiment paper: {', '.join(s.name for s in specs)} -> {out_dir}", file=sys.stderr)
    try:
        report = run_paper(
            experiment,
            out_dir,
            run_fn=run_fn,
            backend=str(cfg.backend),
            workers=workers,
            ray_address=cfg.ray_address or None,
            runs=runs,
            executions=executions,
            extra_overrides=[str(x) for x in cfg.extra or ()],
            progress=bool(cfg.progress),
            figures=bool(cfg.figures),
        )
    except KeyboardInterrupt:
        print(f"interrupted; finish with the same command and out_dir={out_dir}", file=sys.stderr)
        return 130
    except ValueError as e:
        return bad_input("auvsim.experiment", " ".join(str(e).split()))
    print((out_dir / "paper.md").read_text(encoding="utf-8"))
    print(f"report: {out_dir / 'paper.md'}  wall time {report['wall_s']:.1f} s")
    return 0
