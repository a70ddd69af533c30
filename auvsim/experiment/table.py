"""``results.csv``: one row per run, the task columns, the grid columns, then the metrics."""

from __future__ import annotations

import csv
import json
import os
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from auvsim.mission.metrics import METRIC_KEYS
from auvsim.mission.write_faults import writing

#: Columns the harness adds before the metrics.
TASK_COLUMNS = ("run_id", "arm", "world", "execution", "env_seed", "status", "error", "overrides")
#: ``plans`` is summarised into these columns.
PLAN_COLUMNS = ("n_plans", "plans_cpu_s", "plan_triggers")
#: Columns that measure time on the machine and so differ between otherwise identical runs.
TIMING_COLUMNS = ("wall_s", "planning_cpu_s", "plans_cpu_s", "harness_wall_s", "compile_s")


def grid_cell_text(v: Any) -> Any:
    """A grid value as a results.csv cell: scalars as they are, lists as compact JSON."""
    return json.dumps(v, separators=(",", ":")) if isinstance(v, (list, tuple)) else v


def flatten_record(rec: Mapping[str, Any]) -> dict[str, Any]:
    """One results.csv row: task columns, the metrics.json keys (``plans`` summarised as
    ``n_plans``, ``plans_cpu_s``, ``plan_triggers``), extra scalar keys, ``harness_wall_s``.

    Grid sweeps add ``cell`` and one column per grid key after the task columns.
    A run whose function raised has ``reached_goal = False`` and ``failure`` = its reason.
    """
    m = dict(rec.get("metrics") or {})
    row: dict[str, Any] = {
        "run_id": rec["run_id"],
        "arm": rec["arm"],
        "world": rec["world"],
        "execution": rec["execution"],
        "env_seed": rec.get("env_seed"),
        "status": rec.get("status"),
        "error": rec.get("error"),
        "overrides": " ".join(rec.get("overrides", ())),
    }
    grid = rec.get("grid") or []
    if grid:  # grid sweeps: the cell and one column per grid key, named by the key
        row["cell"] = rec.get("cell")
        for k, v in grid:
            row[k] = grid_cell_text(v)
    for k in METRIC_KEYS:
        if k == "plans":
            continue
        row[k] = m.get(k)
    row["scenario"] = m.get("scenario", rec.get("scenario"))
    row["planner"] = m.get("planner", rec.get("planner"))
    row["seed"] = m.get("seed", rec.get("seed"))
    if rec.get("status") != "ok":
        row["reached_goal"] = False
        row["failure"] = rec.get("error")
    plans = m.get("plans") or []
    row["n_plans"] = len(plans) if rec.get("status") == "ok" else None
    cpu = [p.get("cpu_s") for p in plans if isinstance(p, Mapping)]
    row["plans_cpu_s"] = float(sum(c for c in cpu if c is not None)) if plans else None
    trig = Counter(str(p.get("trigger")) for p in plans if isinstance(p, Mapping))
    row["plan_triggers"] = ";".join(f"{k}:{v}" for k, v in sorted(trig.items())) or None
    for k in sorted(set(m) - set(METRIC_KEYS)):
        v = m[k]
        row[k] = json.dumps(v, sort_keys=True) if isinstance(v, (list, dict)) else v
    row["harness_wall_s"] = rec.get("harness_wall_s")
    return row


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)  # round-trips exactly
    return str(v)


def write_results_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Write rows (union of their columns, first-seen order) atomically; return the columns."""
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    # Keep the harness timing column last whatever extra keys a mission adds.
    if "harness_wall_s" in cols:
        cols.remove("harness_wall_s")
        cols.append("harness_wall_s")
    if not cols:
        cols = [*TASK_COLUMNS, *(k for k in METRIC_KEYS if k != "plans"), *PLAN_COLUMNS]
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with writing(path, tmp):  # a full disk: the previous results.csv stays, no .tmp is left
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for r in rows:
                w.writerow([_csv_cell(r.get(c)) for c in cols])
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    return cols
