"""The README's result tables, generated from the committed reproduction's ``paper.json``.

    python scripts/readme_tables.py            # rewrite the README's generated blocks
    python scripts/readme_tables.py --check    # exit 1 (naming the blocks) when they disagree

Each block sits between ``<!-- paper.json:NAME -->`` and ``<!-- /paper.json:NAME -->`` in
README.md and is rebuilt whole from ``docs/results/paper/paper.json`` (:data:`BLOCKS`): the
provenance line (commit, sizes, wall time, machine), Table 2, Fig. 10, Fig. 12 and Fig. 15,
each with shaft energy beside time, Table 2's combination under the readings of Sec. 5.1,
and the list of what reproduces and what does not.
Nothing between the markers is written by hand; ``tests/auvsim/experiment/
test_readme_tables.py`` fails when the README and the JSON disagree.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAPER_JSON = ROOT / "docs" / "results" / "paper" / "paper.json"
MARK = re.compile(
    r"(<!-- paper\.json:(?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)(<!-- /paper\.json:(?P=name) -->)",
    re.S,
)


def _f(v: Any, nd: int = 1) -> str:
    return "—" if v is None else f"{v:.{nd}f}"


def _ci(m: Mapping[str, Any], nd: int = 1, key=("mean", "lo", "hi"), scale: float = 1.0) -> str:
    mean, lo, hi = (None if m.get(k) is None else m[k] * scale for k in key)
    if lo is None or hi is None:
        return _f(mean, nd)
    return f"{_f(mean, nd)} [{_f(lo, nd)}, {_f(hi, nd)}]"


def _part(report: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    for e in report["experiments"]:
        if e["experiment"] == name:
            return e
    raise KeyError(f"paper.json has no part {name!r}")


def _mean(part, metric: str, arm: str) -> Mapping[str, Any]:
    for m in part["summary"]["means"]:
        if (m["metric"], m["arm"]) == (metric, arm):
            return m
    return {}


def _comp(part, treatment: str, reference: str, metric: str) -> Mapping[str, Any]:
    for c in part["summary"]["comparisons"]:
        if (c["treatment"], c["reference"], c["metric"]) == (treatment, reference, metric):
            return c
    return {}


def _energy(part, treatment: str, reference: str) -> Mapping[str, Any]:
    for e in part["summary"]["energy"]:
        if (e["treatment"], e["reference"]) == (treatment, reference):
            return e
    return {}


SAVING = ("saving_pct", "saving_lo_pct", "saving_hi_pct")
E_SAVING = ("energy_saving_pct", "energy_saving_lo_pct", "energy_saving_hi_pct")
E_GAP = ("energy_minus_time_pct", "energy_minus_time_lo_pct", "energy_minus_time_hi_pct")


def _arm_table(part, arms: list[str], rows: list[tuple[str, str, int, float]]) -> list[str]:
    """Rows (label, metric, digits, scale) x arms: mean [95 % CI] (paper mean beside)."""
    out = ["| | " + " | ".join(a.upper() for a in arms) + " |", "|---|" + "---:|" * len(arms)]
    for label, metric, nd, scale in rows:
        cells = [_ci(_mean(part, metric, a), nd, scale=scale) for a in arms]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
        paper = [_mean(part, metric, a).get("paper") for a in arms]
        if any(p is not None for p in paper):
            out.append(f"| {label}, paper | " + " | ".join(_f(p, nd) for p in paper) + " |")
    return out


def _savings(part, pairs: list[tuple[str, str]]) -> list[str]:
    out = [
        "| treatment vs reference | pairs | time saving % | paper % | energy saving % | "
        "energy − time (points) |",
        "|---|---:|---|---:|---|---|",
    ]
    for t, r in pairs:
        c = _comp(part, t, r, "execution_time_s")
        e = _energy(part, t, r)
        out.append(
            f"| {t.upper()} vs {r.upper()} | {c.get('n')} | {_ci(c, key=SAVING)} | "
            f"{_f(c.get('paper_saving_pct'))} | {_ci(e, key=E_SAVING)} | {_ci(e, 2, E_GAP)} |"
        )
    return out


def block_provenance(report) -> list[str]:
    o = report.get("provenance") or {}
    sizes = ", ".join(
        f"{e['experiment']} {e['worlds']} x {e['executions']}" for e in report["experiments"]
    )
    dirty = " with uncommitted changes" if o.get("uncommitted_changes") else ""
    probe = " / ".join(f"{x:.2f}" for x in o.get("cpu_probe_s") or [])
    return [
        f"Generated from `docs/results/paper/paper.json`: commit `{str(o.get('commit'))[:10]}`"
        f"{dirty}, {sizes} (worlds x executions), wall time {report['wall_s']:.0f} s with "
        f"workers={report['workers']} on `{o.get('machine')}` ({o.get('cpu_model')}, "
        f"{o.get('cpu_count')} cores; CPU probe {probe} s, 0.5 s when quiet)."
    ]


def block_table2(report) -> list[str]:
    part = _part(report, "table2")
    rows = [
        ("expected time (s)", "expected_time_s", 1, 1.0),
        ("executed time (s)", "execution_time_s", 1, 1.0),
        ("shaft energy (kJ)", "energy_j", 2, 1e-3),
        ("planning CPU (s)", "planning_cpu_s", 2, 1.0),
    ]
    return (
        _arm_table(part, ["ocip", "scp", "fcp"], rows)
        + [""]
        + _savings(part, [("fcp", "ocip"), ("fcp", "scp")])
    )


def block_safety(report) -> list[str]:
    part = _part(report, "safety")
    table = part["summary"]["safety"]["table"]
    dists = sorted({r["distance_m"] for r in table})
    out = ["| d | " + " | ".join(f"{d:g} m" for d in dists) + " |", "|---|" + "---:|" * len(dists)]
    for arm in ("sep", "fep"):
        cells = []
        for d in dists:
            r = next(x for x in table if x["arm"] == arm and x["distance_m"] == d)
            cells.append(_ci(r, 0, ("rate_pct", "lo_pct", "hi_pct")) + " %")
        out.append(f"| {arm.upper()} | " + " | ".join(cells) + " |")
    paper = {(r["arm"], r["distance_m"]): r.get("paper_pct") for r in table}
    cells = [
        " / ".join(f"{a.upper()} {paper[(a, d)]:g} %" for a in ("sep", "fep") if paper[(a, d)])
        for d in dists
    ]
    out.append("| paper | " + " | ".join(cells) + " |")
    return out


def block_replanning(report) -> list[str]:
    part = _part(report, "replanning")
    arms = [r["arm"] for r in part["summary"]["runs"]]
    rows = [
        ("executed time (s)", "execution_time_s", 1, 1.0),
        ("shaft energy (kJ)", "energy_j", 2, 1e-3),
        ("planning CPU (s)", "planning_cpu_s", 2, 1.0),
        ("re-plans", "replans", 2, 1.0),
    ]
    cpu = [
        f"{t.upper()}: {_f(_comp(part, t, 'none', 'planning_cpu_s').get('ratio'), 2)}x"
        for t in arms
        if _comp(part, t, "none", "planning_cpu_s")
    ]
    return (
        _arm_table(part, arms, rows)
        + [""]
        + _savings(part, [(a, "none") for a in arms if a != "none"])
        + ["", "Planning CPU against NONE: " + ", ".join(cpu) + " (paper: about 3x)."]
    )


def block_luxi(report) -> list[str]:
    part = _part(report, "luxi")
    rows = [
        ("executed time (s)", "execution_time_s", 1, 1.0),
        ("shaft energy (kJ)", "energy_j", 2, 1e-3),
        ("emergency manoeuvres", "emergency_maneuvers", 2, 1.0),
        ("planning CPU (s)", "planning_cpu_s", 2, 1.0),
    ]
    return _arm_table(part, ["sep", "fep"], rows) + [""] + _savings(part, [("fep", "sep")])


#: Table 2's combination (Sec. 5.1) and the readings of the text run as variants of table2.
READINGS = [
    ("table2", "as specified (the default)"),
    ("table2_hadcp300", "H-ADCP 300 m for all, no full-region sensing"),
    ("table2_scp_departure", "SCP's snapshot from the departure point only"),
    ("table2_fixed_layout", "one vortex layout, only the noise varying"),
]


def _ratio(part, num: tuple[str, str], den: tuple[str, str]) -> str:
    a, b = _mean(part, *num).get("mean"), _mean(part, *den).get("mean")
    return "—" if a is None or not b else f"{a / b:.3f}"


def block_variants(report) -> list[str]:
    """Table 2's combination under each reading of Sec. 5.1 in the report (ratios of means)."""
    out = [
        "| reading | OCIP executed / expected | SCP executed / expected | FCP saving vs SCP % "
        "| FCP expected / OCIP expected |",
        "|---|---:|---:|---:|---:|",
        "| the paper's Table 2 | 1.205 | 1.132 | 6.6 | 1.075 |",
    ]
    names = {e["experiment"] for e in report["experiments"]}
    for name, what in READINGS:
        if name not in names:
            out.append(f"| `{name}`: {what} | not in this reproduction (`--variants`) | | | |")
            continue
        part = _part(report, name)
        ex, et = "execution_time_s", "expected_time_s"
        c = _comp(part, "fcp", "scp", ex)
        out.append(
            f"| `{name}`: {what} | {_ratio(part, (ex, 'ocip'), (et, 'ocip'))} | "
            f"{_ratio(part, (ex, 'scp'), (et, 'scp'))} | {_ci(c, key=SAVING)} | "
            f"{_ratio(part, (et, 'fcp'), (et, 'ocip'))} |"
        )
    return out


def block_verdicts(report) -> list[str]:
    """What reproduces and what does not: every figure the paper gives (its CPU seconds only as
    ratios), ours beside it, and whether the paper's value lies inside our 95 % interval."""
    yes, no, open_ = [], [], []
    for e in report["experiments"]:
        for f in e["paper_figures"]:
            if "cpu" in f["what"] and not f["what"].endswith("ratio"):
                continue  # MATLAB on an i7-8700 against Python here: only ratios compare
            text = (
                f"{e['experiment']}: {f['what']}: ours {_ci(f, 2, ('ours', 'lo', 'hi'))} "
                f"against the paper's {_f(f['paper'], 2)}"
            )
            (yes if f["inside"] else open_ if f["inside"] is None else no).append(text)
    out = ["Reproduces (the paper's figure inside our 95 % interval):", ""]
    out += [f"- {t}" for t in yes] or ["- none"]
    out += ["", "Does not reproduce (outside our interval):", ""]
    out += [f"- {t}" for t in no] or ["- none"]
    if open_:
        out += ["", "Not decided (no interval):", ""] + [f"- {t}" for t in open_]
    return out


BLOCKS: dict[str, Callable[[Mapping[str, Any]], list[str]]] = {
    "provenance": block_provenance,
    "table2": block_table2,
    "safety": block_safety,
    "replanning": block_replanning,
    "luxi": block_luxi,
    "variants": block_variants,
    "verdicts": block_verdicts,
}


def render(report: Mapping[str, Any]) -> dict[str, str]:
    """``{block name: markdown}`` from a paper report."""
    return {name: "\n".join(fn(report)) + "\n" for name, fn in BLOCKS.items()}


def update(text: str, blocks: Mapping[str, str]) -> tuple[str, list[str]]:
    """README text with every known block replaced; also the names whose text changed.

    Raises:
        ValueError: a block of :data:`BLOCKS` has no markers in the text.
    """
    found = {m.group("name") for m in MARK.finditer(text)}
    missing = sorted(set(blocks) - found)
    if missing:
        raise ValueError(f"README has no markers for block(s): {', '.join(missing)}")
    changed = []

    def sub(m: re.Match) -> str:
        name = m.group("name")
        if name not in blocks:
            return m.group(0)
        if m.group("body") != blocks[name]:
            changed.append(name)
        return m.group(1) + blocks[name] + m.group(4)

    return MARK.sub(sub, text), changed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only compare; exit 1 on a difference")
    ap.add_argument("--json", type=Path, default=PAPER_JSON)
    ap.add_argument("--readme", type=Path, default=README)
    args = ap.parse_args(argv)
    try:
        report = json.loads(args.json.read_text(encoding="utf-8"))
        text = args.readme.read_text(encoding="utf-8")
        new, changed = update(text, render(report))
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    if args.check:
        if changed:
            print(f"README disagrees with {args.json} in: {', '.join(changed)}", file=sys.stderr)
            return 1
        return 0
    if changed:
        args.readme.write_text(new, encoding="utf-8")
    print(f"README blocks rewritten: {', '.join(changed) or 'none'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
