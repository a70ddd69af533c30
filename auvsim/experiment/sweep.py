"""A sweep: fly every run of an experiment that its directory does not hold yet, then rebuild
``results.csv``, ``summary.md``/``summary.json`` and the figures from the stored results.

Re-running into the same directory (``out_dir=`` or ``resume=``) runs only the missing runs,
and redoes damaged records (with a warning naming them). A run whose function raises is an
``error`` row with the one-line reason and the sweep goes on, and so is a run whose worker
died (``worker killed by signal 9 ...``) or ran out of memory; ``KeyboardInterrupt`` and
``SystemExit`` stop it (what a user's Ctrl-C means), and so does a write fault
(:class:`auvsim.mission.write_faults.WriteFault`: the disk is full, the directory read-only or
removed), after which every record stored before is intact and a resume flies the rest. The
outputs are rebuilt at the end of every session, even an interrupted one (as far as the disk
allows). The directory is locked for the session.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvsim.experiment import backends
from auvsim.experiment.figures import cell_geometry, draw_figures
from auvsim.experiment.runfns import DEFAULT_RUN_FN, RunFn, resolve_run_fn, run_fn_name
from auvsim.experiment.spec import ExperimentSpec, RunTask, plan_runs
from auvsim.experiment.store import (
    ResultStore,
    SweepLock,
    log,
    prepare_out_dir,
    write_json_atomic,
    write_text_atomic,
)
from auvsim.experiment.summary import render_markdown, summarise
from auvsim.experiment.table import flatten_record, write_results_csv
from auvsim.mission.write_faults import WriteFault


@dataclass(frozen=True)
class SweepResult:
    """What a sweep session did: the tasks planned, those run now, and every stored record."""

    out_dir: Path
    tasks: tuple[RunTask, ...]
    executed: tuple[str, ...]
    records: Mapping[str, Mapping[str, Any]]
    summary: Mapping[str, Any]
    damaged: tuple[str, ...] = ()


def _check_compatible(done: Mapping[str, Mapping], tasks: Sequence[RunTask], out_dir: Path) -> None:
    by_id = {t.run_id: t for t in tasks}
    for rid, rec in done.items():
        t = by_id.get(rid)
        if t is not None and list(rec.get("overrides", ())) != list(t.overrides):
            raise ValueError(
                f"{out_dir} holds run {rid} flown with {rec.get('overrides')!r}, but this sweep "
                f"would fly it with {list(t.overrides)!r}; use another out_dir"
            )


def run_sweep(
    spec: ExperimentSpec,
    out_dir: Path | str,
    *,
    run_fn: RunFn | None = None,
    backend: str = "process",
    workers: int = 1,
    ray_address: str | None = None,
    extra_overrides: Sequence[str] = (),
    save_runs: bool = False,
    retry_errors: bool = False,
    progress: bool = True,
    mp_start: str = "spawn",
    figures: bool = True,
    announce: Callable[[str], None] | None = None,
) -> SweepResult:
    """Fly every run of ``spec`` that ``out_dir`` does not hold yet, then write the outputs.

    Args:
        spec: the experiment.
        out_dir: sweep directory; an existing one is resumed (its finished runs are kept).
        run_fn: ``run_fn(overrides: list[str], run_dir: Path | None) -> metrics dict``; a
            picklable module-level function (or ``functools.partial`` of one) for the process
            and ray backends. ``None`` -> ``auvsim.mission.runner.run_from_overrides``.
        backend: ``process``, ``ray`` or ``serial``.
        workers: processes (process) or CPUs of a local Ray instance (ray).
        ray_address: an existing Ray cluster (``"auto"``, ``"ray://host:10001"``); None = local.
        extra_overrides: appended to every run's overrides (part of each run's identity).
        save_runs: give each mission ``<out_dir>/runs/<run_id>/`` (metrics.json, recording...);
            otherwise ``run_dir=None``.
        retry_errors: also redo stored runs whose function raised.
        progress: show a tqdm progress bar.
        mp_start: multiprocessing start method of the process backend (spawn or forkserver).
        figures: draw the PNG figures.
        announce: called with a one-line plan of the session once the directory is locked and
            found compatible (the CLI prints it), before any run.

    Raises:
        ValueError: one line: bad backend/workers; ``out_dir`` a file, under a file or not
            writable; ``out_dir`` locked by another sweep (naming its pid, host and start) or
            holding a different sweep's runs; an unreachable ``ray_address``. The grid's keys
            are checked against the app config by the CLI (:func:`check_grid_config`).
        KeyboardInterrupt, SystemExit: from the run function or the user; finished runs are
            stored and the outputs rebuilt before re-raising.
        WriteFault: a file of the sweep (or a run's own file) could not be written: the disk
            is full, the directory read-only or removed; every record stored before is intact,
            no temporary file is left, and a resume flies the rest.
    """
    if backend not in backends.BACKENDS:
        raise ValueError(f"backend must be one of {backends.BACKENDS}, got {backend!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if mp_start not in ("spawn", "forkserver"):
        raise ValueError(f"mp_start must be 'spawn' or 'forkserver', got {mp_start!r}")
    run_fn = run_fn if run_fn is not None else resolve_run_fn(None)
    out_dir = Path(out_dir)
    prepare_out_dir(out_dir)
    with SweepLock(out_dir):
        return _run_locked(
            spec, out_dir, run_fn, backend, workers, ray_address, extra_overrides, save_runs,
            retry_errors, progress, mp_start, figures, announce,
        )  # fmt: skip


def _run_locked(
    spec, out_dir, run_fn, backend, workers, ray_address, extra_overrides, save_runs,
    retry_errors, progress, mp_start, figures, announce,
) -> SweepResult:  # fmt: skip
    store = ResultStore(out_dir)
    tasks = plan_runs(spec, extra_overrides)
    done, damaged = store.scan()
    _check_compatible(done, tasks, out_dir)
    if announce is not None:
        cells = f" × {len(spec.cells)} cells" if spec.grid else ""
        announce(
            f"experiment {spec.name}: {spec.runs} worlds × {spec.executions} × "
            f"{len(spec.arms)} arms{cells} -> {out_dir}"
        )
    if damaged:
        names = ", ".join(f"{n} ({why})" for n, why in damaged.items())
        msg = f"damaged result records, flown again: {names}"
        print(f"auvsim.experiment: warning: {msg}", file=sys.stderr)
        log(out_dir, msg)
    fn_name = run_fn_name(run_fn)
    write_json_atomic(
        out_dir / "sweep.json",
        {
            "experiment": spec.to_mapping(),
            "extra_overrides": list(extra_overrides),
            "run_fn": fn_name,
            "n_runs": len(tasks),
        },
    )
    todo = [
        t
        for t in tasks
        if t.run_id not in done or (retry_errors and done[t.run_id].get("status") == "error")
    ]
    n_have = len(tasks) - len(todo)
    log(out_dir, f"{backend} workers={workers}: {n_have}/{len(tasks)} stored, running {len(todo)}")

    def run_dir(t: RunTask) -> str | None:
        return str(out_dir / "runs" / t.run_id) if save_runs else None

    executed: list[str] = []
    bar = _progress(len(tasks), n_have, spec.name, progress)
    n_err = 0

    def record(rec: Mapping[str, Any]) -> None:
        nonlocal n_err
        if rec.get("write_fault"):  # the run could not write its files: not a result
            raise WriteFault(*rec["write_fault"])
        store.write(rec)
        executed.append(rec["run_id"])
        n_err += rec.get("status") != "ok"
        bar.update(1)
        if n_err:
            bar.set_postfix(errors=n_err, refresh=False)

    stop: BaseException | None = None  # an interrupt, or a write fault (a full disk, ...)
    try:
        _fly(backend, run_fn, todo, run_dir, workers, mp_start, ray_address, record)
    except BaseException as exc:  # the outputs are rebuilt from what is stored, then re-raised
        stop = exc
    bar.close()
    records = store.load()
    summary: dict[str, Any] = {}
    try:
        summary = finalize(spec, out_dir, tasks, records, figures=figures, run_fn=fn_name)
        log(out_dir, f"session ended: ran {len(executed)}, {len(records)}/{len(tasks)} stored")
    except WriteFault as fault:  # the first stop is the one to report; the records are safe
        stop = stop or fault
    if stop is not None:
        raise stop
    return SweepResult(
        out_dir, tuple(tasks), tuple(executed), records, summary, tuple(sorted(damaged))
    )


def _fly(backend, run_fn, todo, run_dir, workers, mp_start, ray_address, record) -> None:
    """Fly the runs ``todo`` on ``backend``, handing each record to ``record``."""
    if not todo:
        return
    if backend == "serial":
        for t in todo:
            record(backends.execute_task(run_fn, t, run_dir(t)))
    elif backend == "process":
        backends.run_process(run_fn, todo, run_dir, workers, mp_start, record)
    else:
        backends.run_ray(run_fn, todo, run_dir, workers, ray_address, record)


class _NoBar:
    def update(self, n=1):
        pass

    def set_postfix(self, **kw):
        pass

    def close(self):
        pass


def _progress(total: int, initial: int, desc: str, enabled: bool):
    if not enabled:
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit="run", dynamic_ncols=True)


def finalize(
    spec: ExperimentSpec,
    out_dir: Path,
    tasks: Sequence[RunTask],
    records: Mapping[str, Mapping[str, Any]],
    *,
    figures: bool = True,
    run_fn: str = DEFAULT_RUN_FN,
) -> dict[str, Any]:
    """Assemble results.csv (planned runs, in plan order), summary.md/json and the figures.

    ``run_fn`` ("module:function") is named in the summary."""
    out_dir = Path(out_dir)
    rows = [flatten_record(records[t.run_id]) for t in tasks if t.run_id in records]
    write_results_csv(out_dir / "results.csv", rows)
    summary = summarise(spec, rows, run_fn=run_fn)
    if any(f.kind == "saving_vs_displacement" for f in spec.figures):
        summary["geometry"] = cell_geometry(spec)
    write_json_atomic(out_dir / "summary.json", summary)
    write_text_atomic(out_dir / "summary.md", render_markdown(spec, summary))
    if figures:
        draw_figures(spec, rows, summary, out_dir)
    return summary
