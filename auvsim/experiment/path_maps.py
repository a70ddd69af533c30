"""Path maps of a sweep (``kind: paths``): the arms' runs of one world drawn side by side.

The sweep's store keeps one metrics record per run, not its trajectory and plans, so the
chosen world is flown again, arm by arm, with the run's own overrides (the runs are
deterministic: one seed, independent streams, so the re-flight is the run of
``results.csv``; its executed time is checked against the stored one and a mismatch is
named in the figure's title). A sweep with ``save_runs`` already holds the run directories
and nothing is flown. The re-flown run directories stay in ``<out_dir>/maps/<run_id>/``,
where ``python -m auvsim.figures`` draws any of them alone.

Which world: ``world: <index>``, or ``"median"``: the world whose paired saving in the first
comparison (reference - treatment of its metric, :func:`auvsim.experiment.summary.per_world`)
is the median over the worlds with both arms, so the figure shows a typical world, not the
best one. Path maps are drawn only for sweeps flown by the mission (the default run
function); a sweep of another run function has no missions to fly again.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvsim.experiment.runfns import DEFAULT_RUN_FN
from auvsim.experiment.spec import ExperimentSpec, FigureSpec, RunTask, plan_runs
from auvsim.experiment.summary import per_world

__all__ = ["MAPS_DIR", "choose_world", "draw_paths", "run_dirs_for_world"]

#: Sub-directory of the sweep's out_dir holding the re-flown runs.
MAPS_DIR = "maps"


def choose_world(spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]], fs: FigureSpec) -> int:
    """The world a ``paths`` figure shows (see the module docstring)."""
    if fs.world != "median":
        return int(fs.world)
    if spec.comparisons:
        c = spec.comparisons[0]
        vals = per_world(spec, rows, c.metric)
        score = vals[c.reference] - vals[c.treatment]
    else:
        vals = per_world(spec, rows, "execution_time_s")
        score = np.nanmean(np.vstack(list(vals.values())), axis=0)
    ok = np.flatnonzero(np.isfinite(score))
    if not ok.size:
        return 0
    order = ok[np.argsort(score[ok], kind="stable")]
    return int(order[(len(order) - 1) // 2])


def run_dirs_for_world(
    spec: ExperimentSpec, out_dir: Path, world: int, arms: Sequence[str],
    extra_overrides: Sequence[str] = (),
) -> list[tuple[str, Path, RunTask]]:  # fmt: skip
    """(arm, run directory, task) of execution 0 of ``world`` (grid cell 0) for each arm; a
    run without a directory holding its plans is flown into ``<out_dir>/maps/<run_id>``."""
    from auvsim.mission.runner import run_from_overrides

    tasks = {
        t.arm: t
        for t in plan_runs(spec, extra_overrides)
        if t.world == world and t.execution == 0 and t.cell == 0
    }
    out = []
    for arm in arms:
        task = tasks[arm]
        saved = Path(out_dir) / "runs" / task.run_id
        run_dir = (
            saved if (saved / "plans.json").is_file() else Path(out_dir) / MAPS_DIR / task.run_id
        )
        if not (run_dir / "plans.json").is_file():
            run_from_overrides([*task.overrides, "mission.record=false"], run_dir)
        out.append((arm, run_dir, task))
    return out


def _sweep_extras(out_dir: Path) -> tuple[list[str], str]:
    """The sweep's extra overrides and run function (``sweep.json``; none when absent)."""
    try:
        sweep = json.loads((Path(out_dir) / "sweep.json").read_text())
    except (OSError, ValueError):
        return [], DEFAULT_RUN_FN
    return list(sweep.get("extra_overrides") or []), str(sweep.get("run_fn") or DEFAULT_RUN_FN)


def draw_paths(
    spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]], fs: FigureSpec, out_dir: Path
):
    """The ``paths`` figure of a sweep -> a Figure, or None when the sweep was not flown by
    the mission (nothing to fly again)."""
    from auvsim.figures import load_run
    from auvsim.figures.compare import draw_paths_figure

    extra, run_fn = _sweep_extras(out_dir)
    if run_fn != DEFAULT_RUN_FN:
        return None
    world = choose_world(spec, rows, fs)
    arms = fs.arms or spec.arm_names
    stored = {r["run_id"]: r for r in rows}
    runs, mismatch = [], []
    for arm, run_dir, task in run_dirs_for_world(spec, out_dir, world, arms, extra):
        run = load_run(run_dir)
        runs.append((arm, run))
        row = stored.get(task.run_id)
        if row is not None and not _same(row.get("execution_time_s"), run.metrics):
            mismatch.append(arm)
    seed = runs[0][1].metrics["seed"]
    title = fs.title or spec.title or spec.name
    title += f"\n{spec.scenario}, world {world} (seed {seed})"
    title += " (median paired saving)" if fs.world == "median" else ""
    if mismatch:
        title += f"; re-flown {', '.join(mismatch)} differ from results.csv"
    return draw_paths_figure(runs, title)


def _same(stored: Any, metrics: Mapping[str, Any]) -> bool:
    try:
        return math.isclose(float(stored), float(metrics["execution_time_s"]), rel_tol=1e-9)
    except (TypeError, ValueError):
        return False
