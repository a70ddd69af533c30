"""The summary of a sweep: run counts, means with t intervals beside the paper's figures,
paired comparisons, the safety-rate curve (Fig. 10), and per grid cell the same comparisons
with the cells where the saving is significant; ``summary.json`` and ``summary.md``.

Every summary names the run function that produced its rows, so a summary of a stand-in
(a test's synthetic mission) can never pass for one of the testbed's.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from auvsim.experiment import stats as stats
from auvsim.experiment.spec import ExperimentSpec
from auvsim.experiment.table import grid_cell_text

#: The run function of the testbed itself (``auvsim.mission.runner.run_from_overrides``).
MISSION_RUN_FN = "auvsim.mission.runner:run_from_overrides"
#: The paper's headline metric is energy ("reduce the AUV energy consumption by at least
#: 4.6 %") but it reports times, taking energy as a constant multiple of time; every summary
#: sets the shaft energy (``energy_j``, J) beside each execution-time comparison.
ENERGY_METRIC = "energy_j"
TIME_METRIC = "execution_time_s"
#: Below this gap between the energy and the time saving (percentage points, the printed
#: digit) the two are called equal even when rounding makes the interval exclude zero.
ENERGY_GAP_PRINTED_PCT = 0.01


def _num(v: Any) -> float:
    if v is None or isinstance(v, bool):
        return float("nan") if v is None else float(v)
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _nan_to_none(v: float | None) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def per_world(
    spec: ExperimentSpec,
    rows: Sequence[Mapping[str, Any]],
    metric: str,
    reached_only: bool | None = None,
) -> dict[str, np.ndarray]:
    """``{arm: (runs,) array}``: per-world mean of ``metric`` over that world's executions.

    Only ``ok`` runs with a finite value count (and, if ``reached_only``, that reached the goal);
    a world with none is NaN, which drops it from that arm's mean and from its pairs.
    """
    reached_only = spec.reached_only if reached_only is None else reached_only
    acc: dict[str, list[list[float]]] = {a: [[] for _ in range(spec.runs)] for a in spec.arm_names}
    for r in rows:
        if r.get("status") != "ok" or r["arm"] not in acc or not 0 <= r["world"] < spec.runs:
            continue
        if reached_only and r.get("reached_goal") is not True:
            continue
        v = _num(r.get(metric))
        if math.isfinite(v):
            acc[r["arm"]][r["world"]].append(v)
    return {
        a: np.array([np.mean(v) if v else np.nan for v in ws], dtype=float) for a, ws in acc.items()
    }


def _failure_kind(reason: Any) -> str:
    """A mission's failure reason without its particulars, for counting: the text before any
    parenthesis or colon, numbers replaced by '#' ("no feasible path from (120, 40)" and
    "... (310, 95)" are one kind)."""
    text = re.split(r"\s*[(:]", str(reason), maxsplit=1)[0]
    return re.sub(r"[-+]?\d+(?:\.\d+)?", "#", text).strip() or str(reason)


def summarise(
    spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]], run_fn: str = MISSION_RUN_FN
) -> dict[str, Any]:
    """The summary of a sweep (JSON-able): run counts, means with t intervals beside the paper's
    figures, paired comparisons, the safety-rate table/curve (Fig. 10) if configured, and for a
    grid sweep one entry per cell (:func:`summarise_cells`). ``run_fn`` names the function that
    produced the rows ("module:function")."""
    out = _summarise_flat(replace(spec, grid=(), figures=()), rows)
    if spec.grid:  # pooling cells would average different oceans: per cell only
        out["means"], out["comparisons"], out["energy"] = [], [], []
    out["run_fn"] = run_fn
    out["grid"] = {a.key: list(a.values) for a in spec.grid}
    out["cells"] = summarise_cells(spec, rows) if spec.grid else []
    return out


def comparison_significant(c: Mapping[str, Any]) -> bool:
    """A paired comparison is significant when its interval of the difference excludes 0."""
    lo, hi = c.get("diff_lo"), c.get("diff_hi")
    return lo is not None and hi is not None and (lo > 0.0 or hi < 0.0)


def summarise_cells(spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]]) -> list[dict]:
    """Per grid cell: its values, run counts, means and paired comparisons (each flagged
    ``significant`` when the difference's interval excludes zero). Worlds are paired inside a
    cell (the same seeds in every cell, so cells are also paired with each other)."""
    flat = replace(spec, grid=(), figures=())
    cells = []
    for c, cell in enumerate(spec.cells):
        s = _summarise_flat(flat, [r for r in rows if r.get("cell") == c])
        for comp in s["comparisons"]:
            comp["significant"] = comparison_significant(comp)
        cells.append(
            {
                "cell": c,
                "values": {k: v for k, v in cell},
                "runs": s["runs"],
                "means": s["means"],
                "comparisons": s["comparisons"],
                "energy": s["energy"],
            }
        )
    return cells


def _summarise_flat(spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    runs_tab = []
    n_cells = len({r.get("cell", 0) for r in rows}) or 1
    for arm in spec.arm_names:
        rs = [r for r in rows if r["arm"] == arm]
        fails = Counter(
            _failure_kind(r["failure"]) for r in rs if r.get("status") == "ok" and r.get("failure")
        )
        # Runs that could not report for themselves (the run raised, its worker was killed or
        # ran out of memory), counted apart from the missions' own failures.
        failed_runs = Counter(_failure_kind(r.get("error")) for r in rs if r.get("status") != "ok")
        runs_tab.append(
            {
                "arm": arm,
                "planner": ", ".join(sorted({str(r["planner"]) for r in rs if r.get("planner")})),
                "planned": spec.runs * spec.executions * n_cells,
                "done": len(rs),
                "ok": sum(r.get("status") == "ok" for r in rs),
                "reached": sum(r.get("reached_goal") is True for r in rs),
                "errors": sum(r.get("status") != "ok" for r in rs),
                "failures": dict(sorted(fails.items())),
                "failed_runs": dict(sorted(failed_runs.items())),
            }
        )
    metrics = list(dict.fromkeys([*spec.metrics, *(c.metric for c in spec.comparisons)]))
    world_vals = {m: per_world(spec, rows, m) for m in metrics}
    means = []
    for m in spec.metrics:
        for arm in spec.arm_names:
            ci = stats.mean_ci(world_vals[m][arm], spec.level)
            means.append(
                {
                    "metric": m,
                    "arm": arm,
                    "n": ci.n,
                    "mean": _nan_to_none(ci.mean),
                    "lo": _nan_to_none(ci.lo),
                    "hi": _nan_to_none(ci.hi),
                    "paper": spec.paper_means.get(arm, {}).get(m),
                }
            )
    comps = []
    for c in spec.comparisons:
        pdiff = stats.paired_difference(
            world_vals[c.metric][c.reference], world_vals[c.metric][c.treatment], spec.level
        )
        comps.append(
            {
                "metric": c.metric,
                "treatment": c.treatment,
                "reference": c.reference,
                "n": pdiff.n,
                "reference_mean": _nan_to_none(pdiff.reference_mean),
                "treatment_mean": _nan_to_none(pdiff.treatment_mean),
                "diff_mean": _nan_to_none(pdiff.diff.mean),
                "diff_lo": _nan_to_none(pdiff.diff.lo),
                "diff_hi": _nan_to_none(pdiff.diff.hi),
                "saving_pct": _nan_to_none(pdiff.saving_pct),
                "saving_lo_pct": _nan_to_none(pdiff.saving_lo_pct),
                "saving_hi_pct": _nan_to_none(pdiff.saving_hi_pct),
                "ratio": _nan_to_none(pdiff.ratio),
                "paper_saving_pct": c.paper_saving_pct,
                "paper_ratio": c.paper_ratio,
            }
        )
    safety = None
    if spec.safety_distances_m:
        dist = np.asarray(spec.safety_distances_m, dtype=float)
        curves, table = {}, []
        for arm in spec.arm_names:
            clear = [
                _num(r.get("min_obstacle_clearance_m"))
                for r in rows
                if r["arm"] == arm and r.get("status") == "ok"
            ]
            rate, k = stats.safety_rate(clear, dist)
            n = int(np.sum(~np.isnan(np.asarray(clear, dtype=float)))) if clear else 0
            curves[arm] = {"n": n, "rate": [_nan_to_none(float(x)) for x in rate], "k": k.tolist()}
            for d in spec.safety_table_m or spec.safety_distances_m:
                kk = int(stats.safety_rate(clear, [d])[1][0]) if n else 0
                p = stats.wilson_interval(kk, n, spec.level)
                table.append(
                    {
                        "distance_m": float(d),
                        "arm": arm,
                        "n": n,
                        "k": kk,
                        "rate_pct": _nan_to_none(100 * p.rate),
                        "lo_pct": _nan_to_none(100 * p.lo),
                        "hi_pct": _nan_to_none(100 * p.hi),
                        "paper_pct": spec.paper_safety.get(arm, {}).get(float(d)),
                    }
                )
        safety = {"distances_m": dist.tolist(), "curves": curves, "table": table}
    return {
        **_flat_report(spec, runs_tab, means, comps, safety),
        "energy": energy_beside_time(spec, rows),
    }


def _flat_report(spec, runs_tab, means, comps, safety) -> dict[str, Any]:
    return {
        "experiment": spec.name,
        "title": spec.title,
        "scenario": spec.scenario,
        "worlds": spec.runs,
        "executions": spec.executions,
        "level": spec.level,
        "reached_only": spec.reached_only,
        "runs": runs_tab,
        "means": means,
        "comparisons": comps,
        "safety": safety,
    }


def energy_beside_time(
    spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """For every execution-time comparison of ``spec``: the same pair on shaft energy.

    Each entry has both arms' energy means [J] with intervals, the paired energy saving % and
    its interval, the time saving %, and ``energy_minus_time_pct``: the energy saving minus
    the time saving [percentage points] with a paired interval. It is the mean over worlds of
    ``d_w = (E_ref,w - E_trt,w) / mean(E_ref) - (T_ref,w - T_trt,w) / mean(T_ref)`` (x100), whose
    mean is exactly the difference of the two savings. Zero when energy is a constant multiple
    of time (the paper's assumption); its sign says which saving is larger; ``differs`` when
    its interval excludes zero and it reaches :data:`ENERGY_GAP_PRINTED_PCT`.
    """
    energy = per_world(spec, rows, ENERGY_METRIC)
    time_ = per_world(spec, rows, TIME_METRIC)
    out = []
    for c in spec.comparisons:
        if c.metric != TIME_METRIC:
            continue
        e_ref, e_trt = energy[c.reference], energy[c.treatment]
        t_ref, t_trt = time_[c.reference], time_[c.treatment]
        keep = np.isfinite(e_ref) & np.isfinite(e_trt) & np.isfinite(t_ref) & np.isfinite(t_trt)
        pe = stats.paired_difference(e_ref[keep], e_trt[keep], spec.level)
        pt = stats.paired_difference(t_ref[keep], t_trt[keep], spec.level)
        with np.errstate(divide="ignore", invalid="ignore"):
            d_w = 100.0 * (
                (e_ref[keep] - e_trt[keep]) / pe.reference_mean
                - (t_ref[keep] - t_trt[keep]) / pt.reference_mean
            )
        gap = stats.mean_ci(d_w, spec.level)
        ref_ci = stats.mean_ci(e_ref[keep], spec.level)
        trt_ci = stats.mean_ci(e_trt[keep], spec.level)
        out.append(
            {
                "treatment": c.treatment,
                "reference": c.reference,
                "n": pe.n,
                "reference_energy_j": _nan_to_none(ref_ci.mean),
                "reference_energy_lo_j": _nan_to_none(ref_ci.lo),
                "reference_energy_hi_j": _nan_to_none(ref_ci.hi),
                "treatment_energy_j": _nan_to_none(trt_ci.mean),
                "treatment_energy_lo_j": _nan_to_none(trt_ci.lo),
                "treatment_energy_hi_j": _nan_to_none(trt_ci.hi),
                "energy_saving_pct": _nan_to_none(pe.saving_pct),
                "energy_saving_lo_pct": _nan_to_none(pe.saving_lo_pct),
                "energy_saving_hi_pct": _nan_to_none(pe.saving_hi_pct),
                "time_saving_pct": _nan_to_none(pt.saving_pct),
                "energy_minus_time_pct": _nan_to_none(gap.mean),
                "energy_minus_time_lo_pct": _nan_to_none(gap.lo),
                "energy_minus_time_hi_pct": _nan_to_none(gap.hi),
                "differs": bool(
                    comparison_significant(
                        {"diff_lo": _nan_to_none(gap.lo), "diff_hi": _nan_to_none(gap.hi)}
                    )
                    and abs(gap.mean) >= ENERGY_GAP_PRINTED_PCT
                ),
            }
        )
    return out


def render_energy(
    energy: Sequence[Mapping[str, Any]], level: float = 0.95, heading: str = "##"
) -> list[str]:
    """Markdown: energy beside time for every execution-time comparison
    (:func:`energy_beside_time`'s entries; ``level`` of their intervals)."""
    if not energy:
        return []
    lvl = int(round(100 * level))
    out = [
        "",
        f"{heading} Energy beside time",
        "",
        "Shaft energy (kJ) per arm, the paired energy saving and the execution-time saving of "
        "the same worlds. The paper takes energy as a constant multiple of time; the last "
        "column (energy saving − time saving, percentage points, paired interval) is zero "
        "then. It is not here because the 30 s emergency penalty counts in the time but not "
        "in the energy, and the shaft power is not constant (turns, speed changes, re-plans).",
        "",
        f"| treatment vs reference | pairs | reference kJ [{lvl} % CI] | treatment kJ "
        f"[{lvl} % CI] | energy saving % [{lvl} % CI] | time saving % | energy − time "
        f"(points) [{lvl} % CI] | differs |",
        "|---|---:|---|---|---|---:|---|---|",
    ]

    def kj(v):
        return None if v is None else v / 1000.0

    for r in energy:
        out.append(
            f"| {r['treatment']} vs {r['reference']} | {r['n']} | "
            f"{_f(kj(r['reference_energy_j']), 2)} [{_f(kj(r['reference_energy_lo_j']), 2)}, "
            f"{_f(kj(r['reference_energy_hi_j']), 2)}] | {_f(kj(r['treatment_energy_j']), 2)} "
            f"[{_f(kj(r['treatment_energy_lo_j']), 2)}, {_f(kj(r['treatment_energy_hi_j']), 2)}]"
            f" | {_f(r['energy_saving_pct'])} [{_f(r['energy_saving_lo_pct'])}, "
            f"{_f(r['energy_saving_hi_pct'])}] | {_f(r['time_saving_pct'])} | "
            f"{_f(r['energy_minus_time_pct'], 2)} [{_f(r['energy_minus_time_lo_pct'], 2)}, "
            f"{_f(r['energy_minus_time_hi_pct'], 2)}] | {'yes' if r['differs'] else 'no'} |"
        )
    return out


def _f(v: Any, nd: int = 1) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{nd}f}"


def _nd(metric: str) -> int:
    return 2 if "cpu" in metric else 1


def render_markdown(spec: ExperimentSpec, summary: Mapping[str, Any]) -> str:
    """summary.md: the tables of :func:`summarise` with the paper's figures beside ours."""
    lvl = int(round(100 * spec.level))
    out = [f"# {spec.title or spec.name}", ""]
    if spec.fixed_layout:
        seeds = (
            f"one fixed layout (seed {spec.base_seed}), sample i varying only the truth noise"
            f" (env_seed = {1000 * spec.base_seed} + i)"
        )
    else:
        seeds = f"seeds {spec.base_seed}..{spec.base_seed + spec.runs - 1}"
    cells = f" in each of {len(spec.cells)} grid cells" if spec.grid else ""
    out.append(
        f"Experiment `{spec.name}`, scenario `{spec.scenario}`: {spec.runs} worlds × "
        f"{spec.executions} execution(s) per arm{cells}, {seeds}"
        " (the same for every arm). Means are over worlds"
        + (" (each world: the mean of its executions)" if spec.executions > 1 else "")
        + (", using runs that reached the goal" if spec.reached_only else "")
        + f"; intervals are two-sided {lvl} % Student-t."
    )
    fn = summary.get("run_fn", MISSION_RUN_FN)
    if fn == MISSION_RUN_FN:
        out += ["", f"Run function: `{fn}` (the testbed's mission)."]
    else:
        out += [
            "",
            f"**Run function: `{fn}`, not the testbed's mission (`{MISSION_RUN_FN}`): these "
            "numbers say nothing about the planners.**",
        ]
    if spec.notes:
        out += ["", spec.notes.strip()]
    out += ["", "## Runs", ""]
    out.append("| arm | planner | planned | done | ok | reached goal | errors | failures |")
    out.append("|---|---|---:|---:|---:|---:|---:|---|")
    for r in summary["runs"]:
        fails = ", ".join(f"{k} ×{v}" for k, v in r["failures"].items()) or "—"
        failed = ", ".join(f"{k} ×{v}" for k, v in r.get("failed_runs", {}).items())
        out.append(
            f"| {r['arm']} | {r.get('planner') or '—'} | {r['planned']} | {r['done']} | "
            f"{r['ok']} | {r['reached']} | {r['errors']}{f' ({failed})' if failed else ''} | "
            f"{fails} |"
        )
    if summary["means"]:
        out += ["", "## Means", "", f"| metric | arm | n | mean | {lvl} % CI | paper |"]
        out.append("|---|---|---:|---:|---|---:|")
        for r in summary["means"]:
            nd = _nd(r["metric"])
            out.append(
                f"| {r['metric']} | {r['arm']} | {r['n']} | {_f(r['mean'], nd)} | "
                f"[{_f(r['lo'], nd)}, {_f(r['hi'], nd)}] | {_f(r['paper'], nd)} |"
            )
    if summary["comparisons"]:
        out += [
            "",
            "## Paired comparisons",
            "",
            "Difference = reference − treatment over the worlds both finished (positive: the "
            "treatment saves); saving = difference / reference mean; ratio = treatment mean / "
            "reference mean.",
            "",
            f"| metric | treatment vs reference | pairs | reference | treatment | difference | "
            f"{lvl} % CI | saving % | {lvl} % CI | paper saving % | ratio | paper ratio |",
            "|---|---|---:|---:|---:|---:|---|---:|---|---:|---:|---:|",
        ]
        for r in summary["comparisons"]:
            nd = _nd(r["metric"])
            out.append(
                f"| {r['metric']} | {r['treatment']} vs {r['reference']} | {r['n']} | "
                f"{_f(r['reference_mean'], nd)} | {_f(r['treatment_mean'], nd)} | "
                f"{_f(r['diff_mean'], nd)} | [{_f(r['diff_lo'], nd)}, {_f(r['diff_hi'], nd)}] | "
                f"{_f(r['saving_pct'])} | [{_f(r['saving_lo_pct'])}, {_f(r['saving_hi_pct'])}] | "
                f"{_f(r['paper_saving_pct'])} | {_f(r['ratio'], 2)} | {_f(r['paper_ratio'], 2)} |"
            )
    out += render_energy(summary.get("energy") or [], spec.level)
    if summary.get("safety"):
        out += [
            "",
            "## Safety rate (Fig. 10)",
            "",
            "Share of runs never threatened: minimum obstacle clearance > safety distance d. "
            f"Intervals: {lvl} % Wilson.",
            "",
            f"| d (m) | arm | safe / runs | safety rate % | {lvl} % CI | paper % |",
            "|---:|---|---:|---:|---|---:|",
        ]
        for r in summary["safety"]["table"]:
            out.append(
                f"| {_f(r['distance_m'])} | {r['arm']} | {r['k']}/{r['n']} | {_f(r['rate_pct'])} | "
                f"[{_f(r['lo_pct'])}, {_f(r['hi_pct'])}] | {_f(r['paper_pct'], 0)} |"
            )
    if summary.get("cells"):
        out += render_grid(spec, summary["cells"])
    figs = [f.file for f in spec.figures]
    if figs:
        out += ["", "Figures: " + ", ".join(f"`{f}`" for f in figs)]
    return "\n".join(out) + "\n"


def significant_cells(cells: Sequence[Mapping[str, Any]], index: int) -> list[dict[str, Any]]:
    """The values of the cells where comparison ``index`` is significant."""
    return [c["values"] for c in cells if c["comparisons"][index].get("significant")]


def _cell_name(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k.rsplit('.', 1)[-1]}={grid_cell_text(v)}" for k, v in values.items())


def render_grid(spec: ExperimentSpec, cells: Sequence[Mapping[str, Any]]) -> list[str]:
    """Markdown: one table per comparison over the grid cells, and the significant cells."""
    lvl = int(round(100 * spec.level))
    keys = [a.key for a in spec.grid]
    axes = " × ".join(f"`{a.key}` {list(a.values)}" for a in spec.grid)
    out = ["", "## Grid", "", f"Cells: {axes}. Every cell flies the same seeded worlds."]
    for i, comp in enumerate(spec.comparisons):
        out += [
            "",
            f"### {comp.metric}: {comp.treatment} vs {comp.reference}",
            "",
            "| cell | "
            + " | ".join(k.rsplit(".", 1)[-1] for k in keys)
            + f" | pairs | difference | saving % | {lvl} % CI | significant |",
            "|---:|" + "---|" * len(keys) + "---:|---:|---:|---|---|",
        ]
        nd = _nd(comp.metric)
        for c in cells:
            r = c["comparisons"][i]
            vals = " | ".join(str(grid_cell_text(c["values"][k])) for k in keys)
            out.append(
                f"| {c['cell']} | {vals} | {r['n']} | {_f(r['diff_mean'], nd)} | "
                f"{_f(r['saving_pct'])} | [{_f(r['saving_lo_pct'])}, {_f(r['saving_hi_pct'])}] | "
                f"{'yes' if r['significant'] else 'no'} |"
            )
        sig = significant_cells(cells, i)
        out += [
            "",
            f"Significant at {lvl} % ({len(sig)} of {len(cells)} cells): "
            + ("; ".join(_cell_name(v) for v in sig) if sig else "none") + ".",
        ]  # fmt: skip
        if comp.paper_saving_pct is not None:
            held = paper_saving_cells(cells, i, comp.paper_saving_pct)
            out += [
                "",
                f"The paper's saving ({comp.paper_saving_pct:g} %) lies inside the {lvl} % "
                f"interval of {len(held)} of {len(cells)} cells: "
                + ("; ".join(_cell_name(v) for v in held) if held else "none") + ".",
            ]  # fmt: skip
    return out


def paper_saving_cells(
    cells: Sequence[Mapping[str, Any]], index: int, paper_pct: float
) -> list[dict[str, Any]]:
    """The values of the cells whose saving interval of comparison ``index`` holds the
    paper's figure: where on the grid the paper's result would be met."""
    out = []
    for c in cells:
        r = c["comparisons"][index]
        lo, hi = r.get("saving_lo_pct"), r.get("saving_hi_pct")
        if lo is not None and hi is not None and lo <= paper_pct <= hi:
            out.append(c["values"])
    return out
