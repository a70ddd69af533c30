"""Monte Carlo experiments over the mission runner (paper Section 5: Table 2, Fig. 10, 12, 15).

An *experiment* (``auvsim/conf/experiment/<name>.yaml``) names a scenario, the *arms* to compare
(a planner plus extra overrides each), the number of Monte Carlo worlds and the paper's figures
to print beside ours. A *sweep* flies every arm on the same seeded worlds (a paired comparison:
world ``i`` has ``seed = base_seed + i`` for every arm) and stores one result per run.

Command line (Hydra override syntax)::

    python -m auvsim.experiment experiment=table2 runs=30 workers=2 backend=process
    python -m auvsim.experiment experiment=luxi backend=ray ray_address=auto
    python -m auvsim.experiment resume=runs/experiments/table2/20240101-120000

Several executions per plan ("random variation of the environment", Section 5.3): when an
experiment has ``executions: k > 1``, world ``i`` is flown ``k`` times per arm with the same
planning seed and ``env_seed = 1000 * seed + j`` (j = 0..k-1), an override that the mission uses
to vary the truth environment's noise. Per-world figures are the mean over those executions
(the paper's "tested time cost is the average of 30 tests"), and intervals are taken over worlds,
since executions of one world are not independent.

Robustness: each finished run is written to ``results/<run_id>.json`` through a temporary file,
``fsync`` and an atomic rename, so a killed sweep loses at most the runs in flight; re-running
into the same directory (``out_dir=`` or ``resume=``) runs only the missing ones. A run whose
function raises is recorded as an ``error`` row with the one-line reason and the sweep goes on;
``KeyboardInterrupt``/``SystemExit`` stop the sweep (what a user's Ctrl-C means).
``results.csv``, ``summary.md``, ``summary.json`` and the figures are rebuilt from the stored
results at the end of every session, even an interrupted one.

Backends: ``process`` (a local ``ProcessPoolExecutor`` with the ``spawn`` start method, since
MuJoCo, JAX and numba do not survive ``fork`` reliably) and ``ray`` (the same task function as a
``ray.remote`` task; local Ray by default or an existing cluster by address). Both call the same
pure function per run, so they give identical results apart from the timing columns
(:data:`TIMING_COLUMNS`). ``serial`` runs in the calling process (debugging).
"""

from __future__ import annotations

import csv
import datetime as _dt
import functools
import importlib
import json
import math
import multiprocessing
import os
import re
import sys
import textwrap
import time
import zlib
from collections import Counter, deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvsim import stats
from auvsim.metrics import METRIC_KEYS

__all__ = [
    "METRIC_KEYS",
    "TIMING_COLUMNS",
    "Arm",
    "Comparison",
    "ExperimentSpec",
    "FigureSpec",
    "RunTask",
    "SweepResult",
    "draw_figures",
    "execute_task",
    "finalize",
    "flatten_record",
    "known_experiments",
    "load_experiment",
    "main",
    "plan_runs",
    "render_markdown",
    "resolve_run_fn",
    "run_sweep",
    "summarise",
    "synthetic_run",
]

CONF_DIR = Path(__file__).resolve().parent / "conf"
EXPERIMENT_DIR = CONF_DIR / "experiment"

#: Columns the harness adds before the metrics.
TASK_COLUMNS = ("run_id", "arm", "world", "execution", "env_seed", "status", "error", "overrides")
#: ``plans`` is summarised into these columns.
PLAN_COLUMNS = ("n_plans", "plans_cpu_s", "plan_triggers")
#: Columns that measure time on the machine and so differ between otherwise identical runs.
TIMING_COLUMNS = ("wall_s", "planning_cpu_s", "plans_cpu_s", "harness_wall_s", "compile_s")
BACKENDS = ("process", "ray", "serial")
DEFAULT_RUN_FN = "auvsim.mission:run_from_overrides"
#: Executions per world are numbered inside a block of this size (env_seed = block * seed + j).
ENV_SEED_BLOCK = 1000

RunFn = Callable[..., Mapping[str, Any]]


# --------------------------------------------------------------------------------------------
# Experiment specification
# --------------------------------------------------------------------------------------------


def _as_float_or_none(v: Any, what: str) -> float | None:
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number, got {v!r}") from None


@dataclass(frozen=True)
class Arm:
    """One arm of an experiment: a planner and the overrides that make this arm differ."""

    name: str
    planner: str
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Comparison:
    """A paired comparison ``reference - treatment`` of one metric (positive = treatment saves).

    ``paper_saving_pct`` / ``paper_ratio`` are the paper's figures for the same comparison.
    """

    treatment: str
    reference: str
    metric: str
    paper_saving_pct: float | None = None
    paper_ratio: float | None = None


@dataclass(frozen=True)
class FigureSpec:
    """A figure to draw: ``kind`` is ``box`` (Fig. 12 / Fig. 15) or ``safety_rate`` (Fig. 10)."""

    kind: str
    file: str
    title: str = ""
    metrics: tuple[str, ...] = ()


@dataclass(frozen=True)
class ExperimentSpec:
    """A Monte Carlo experiment (see the module docstring and ``conf/experiment/*.yaml``).

    ``runs`` is the number of Monte Carlo worlds; each is flown ``executions`` times per arm.
    ``paper_means[arm][metric]`` and ``paper_safety[arm][distance_m]`` (percent) are the paper's
    figures printed beside ours. ``reached_only`` restricts the metric means to runs that reached
    the goal (a failed run has no meaningful travel time); the safety curve uses every run.
    """

    name: str
    scenario: str
    arms: tuple[Arm, ...]
    runs: int
    title: str = ""
    executions: int = 1
    base_seed: int = 0
    overrides: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ("expected_time_s", "execution_time_s", "planning_cpu_s")
    comparisons: tuple[Comparison, ...] = ()
    paper_means: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    safety_distances_m: tuple[float, ...] = ()
    safety_table_m: tuple[float, ...] = ()
    paper_safety: Mapping[str, Mapping[float, float]] = field(default_factory=dict)
    figures: tuple[FigureSpec, ...] = ()
    reached_only: bool = True
    level: float = 0.95
    notes: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("experiment needs a name")
        if not self.arms:
            raise ValueError(f"experiment {self.name!r} has no arms")
        names = [a.name for a in self.arms]
        if len(set(names)) != len(names):
            raise ValueError(f"experiment {self.name!r}: duplicate arm names {names!r}")
        if not (isinstance(self.runs, int) and self.runs >= 1):
            raise ValueError(
                f"experiment {self.name!r}: runs must be an integer >= 1, got {self.runs!r}"
            )
        if not (isinstance(self.executions, int) and 1 <= self.executions <= ENV_SEED_BLOCK):
            raise ValueError(
                f"experiment {self.name!r}: executions must be an integer in 1..{ENV_SEED_BLOCK},"
                f" got {self.executions!r}"
            )
        for c in self.comparisons:
            for a in (c.treatment, c.reference):
                if a not in names:
                    raise ValueError(
                        f"experiment {self.name!r}: comparison names unknown arm {a!r}"
                        f" (arms: {names})"
                    )
        for f in self.figures:
            if f.kind not in ("box", "safety_rate"):
                raise ValueError(f"experiment {self.name!r}: unknown figure kind {f.kind!r}")
        if any(f.kind == "safety_rate" for f in self.figures) and not self.safety_distances_m:
            raise ValueError(
                f"experiment {self.name!r}: a safety_rate figure needs safety distances"
            )

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.arms)

    def with_sizes(self, runs: int | None = None, executions: int | None = None) -> ExperimentSpec:
        """A copy with another number of worlds and/or executions per world."""
        d = self.to_mapping()
        if runs is not None:
            d["runs"] = runs
        if executions is not None:
            d["executions"] = executions
        return ExperimentSpec.from_mapping(d)

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> ExperimentSpec:
        """Build and validate a spec from the YAML mapping (unknown keys are errors)."""
        d = dict(d)
        known = {
            "name", "title", "scenario", "arms", "runs", "executions", "base_seed", "overrides",
            "metrics", "comparisons", "paper", "safety", "figures", "reached_only", "level",
            "notes",
        }  # fmt: skip
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(
                f"experiment {d.get('name')!r}: unknown keys {unknown} (known: {sorted(known)})"
            )
        arms = []
        for a in d.get("arms") or ():
            a = dict(a)
            if "name" not in a and "planner" not in a:
                raise ValueError(f"an arm needs a name or a planner, got {a!r}")
            arms.append(
                Arm(
                    name=str(a.get("name", a.get("planner"))),
                    planner=str(a.get("planner", a.get("name"))),
                    overrides=tuple(str(o) for o in a.get("overrides") or ()),
                )
            )
        comparisons = tuple(
            Comparison(
                treatment=str(c["treatment"]),
                reference=str(c["reference"]),
                metric=str(c.get("metric", "execution_time_s")),
                paper_saving_pct=_as_float_or_none(c.get("paper_saving_pct"), "paper_saving_pct"),
                paper_ratio=_as_float_or_none(c.get("paper_ratio"), "paper_ratio"),
            )
            for c in d.get("comparisons") or ()
        )
        paper = dict(d.get("paper") or {})
        safety = dict(d.get("safety") or {})
        dist = safety.get("distances_m")
        if isinstance(dist, Mapping):  # {start, stop, step}: inclusive grid
            n = int(round((float(dist["stop"]) - float(dist["start"])) / float(dist["step"])))
            dist = [float(dist["start"]) + i * float(dist["step"]) for i in range(n + 1)]
        figures = tuple(
            FigureSpec(
                kind=str(f["kind"]),
                file=str(f.get("file", f"{f['kind']}.png")),
                title=str(f.get("title", "")),
                metrics=tuple(str(m) for m in f.get("metrics") or ()),
            )
            for f in d.get("figures") or ()
        )
        return cls(
            name=str(d.get("name", "")),
            title=str(d.get("title", "")),
            scenario=str(d.get("scenario", "")),
            arms=tuple(arms),
            runs=d.get("runs", 1),
            executions=d.get("executions", 1),
            base_seed=int(d.get("base_seed", 0)),
            overrides=tuple(str(o) for o in d.get("overrides") or ()),
            metrics=tuple(str(m) for m in d.get("metrics") or cls.metrics),
            comparisons=comparisons,
            paper_means={
                str(a): {str(m): float(v) for m, v in (ms or {}).items()}
                for a, ms in (paper.get("means") or {}).items()
            },
            safety_distances_m=tuple(round(float(x), 9) for x in dist or ()),
            safety_table_m=tuple(float(x) for x in safety.get("table_m") or ()),
            paper_safety={
                str(a): {float(k): float(v) for k, v in (ps or {}).items()}
                for a, ps in (paper.get("safety_pct") or {}).items()
            },
            figures=figures,
            reached_only=bool(d.get("reached_only", True)),
            level=float(d.get("level", 0.95)),
            notes=str(d.get("notes", "")),
        )

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping` (JSON-able; stored in ``sweep.json``)."""
        return {
            "name": self.name,
            "title": self.title,
            "scenario": self.scenario,
            "arms": [
                {"name": a.name, "planner": a.planner, "overrides": list(a.overrides)}
                for a in self.arms
            ],
            "runs": self.runs,
            "executions": self.executions,
            "base_seed": self.base_seed,
            "overrides": list(self.overrides),
            "metrics": list(self.metrics),
            "comparisons": [
                {
                    "treatment": c.treatment,
                    "reference": c.reference,
                    "metric": c.metric,
                    "paper_saving_pct": c.paper_saving_pct,
                    "paper_ratio": c.paper_ratio,
                }
                for c in self.comparisons
            ],
            "paper": {
                "means": {a: dict(m) for a, m in self.paper_means.items()},
                "safety_pct": {a: dict(m) for a, m in self.paper_safety.items()},
            },
            "safety": {
                "distances_m": list(self.safety_distances_m),
                "table_m": list(self.safety_table_m),
            },
            "figures": [
                {"kind": f.kind, "file": f.file, "title": f.title, "metrics": list(f.metrics)}
                for f in self.figures
            ],
            "reached_only": self.reached_only,
            "level": self.level,
            "notes": self.notes,
        }


def known_experiments() -> list[str]:
    """Names of the experiments shipped in ``auvsim/conf/experiment/``."""
    return sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml"))


def load_experiment(name: str) -> ExperimentSpec:
    """Load ``conf/experiment/<name>.yaml`` (without Hydra; used by scripts and tests)."""
    from omegaconf import OmegaConf

    names = known_experiments()
    if name not in names:
        raise ValueError(f"unknown experiment {name!r}; known experiments: {', '.join(names)}")
    cfg = OmegaConf.load(EXPERIMENT_DIR / f"{name}.yaml")
    return ExperimentSpec.from_mapping(OmegaConf.to_container(cfg, resolve=True))


# --------------------------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunTask:
    """One mission of a sweep: world ``world`` (seed ``seed``), execution ``execution``, arm."""

    run_id: str
    arm: str
    planner: str
    scenario: str
    world: int
    execution: int
    seed: int
    env_seed: int | None
    overrides: tuple[str, ...]


def plan_runs(spec: ExperimentSpec, extra_overrides: Sequence[str] = ()) -> list[RunTask]:
    """Every run of a sweep, world-major so that an interrupted sweep holds complete pairs.

    Every arm gets the same ``seed`` (and ``env_seed``) for world ``i``: the paired design.
    Override order: scenario, planner, seed, [env_seed], experiment-wide, arm, ``extra``.
    """
    tasks = []
    for w in range(spec.runs):
        seed = spec.base_seed + w
        for j in range(spec.executions):
            env_seed = ENV_SEED_BLOCK * seed + j if spec.executions > 1 else None
            for arm in spec.arms:
                ov = [f"scenario={spec.scenario}", f"planner={arm.planner}", f"seed={seed}"]
                if env_seed is not None:
                    ov.append(f"env_seed={env_seed}")
                ov += [*spec.overrides, *arm.overrides, *extra_overrides]
                tasks.append(
                    RunTask(
                        run_id=f"w{w:04d}-e{j:02d}-{arm.name}",
                        arm=arm.name,
                        planner=arm.planner,
                        scenario=spec.scenario,
                        world=w,
                        execution=j,
                        seed=seed,
                        env_seed=env_seed,
                        overrides=tuple(ov),
                    )
                )
    return tasks


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split())
    return f"{type(e).__name__}: {msg}" if msg else type(e).__name__


def _task_record(task: RunTask) -> dict[str, Any]:
    return {
        "run_id": task.run_id,
        "arm": task.arm,
        "planner": task.planner,
        "scenario": task.scenario,
        "world": task.world,
        "execution": task.execution,
        "seed": task.seed,
        "env_seed": task.env_seed,
        "overrides": list(task.overrides),
    }


def execute_task(run_fn: RunFn, task: RunTask, run_dir: str | None = None) -> dict[str, Any]:
    """Run one mission and return its record; the task function of every backend.

    A run that raises an ``Exception`` becomes ``status = "error"`` with the one-line reason;
    ``KeyboardInterrupt`` and ``SystemExit`` propagate (they stop the sweep).
    """
    rec = _task_record(task)
    t0 = time.perf_counter()
    try:
        rd = None
        if run_dir is not None:
            rd = Path(run_dir)
            rd.mkdir(parents=True, exist_ok=True)
        metrics = run_fn(list(task.overrides), rd)
        if not isinstance(metrics, Mapping):
            raise TypeError(f"run function returned {type(metrics).__name__}, not a mapping")
        rec.update(status="ok", error=None, metrics=_jsonable(dict(metrics)))
    except Exception as e:  # noqa: BLE001 - any failure of one run is data, not a crash
        rec.update(status="error", error=_one_line(e), metrics=None)
    rec["harness_wall_s"] = time.perf_counter() - t0
    return rec


def _jsonable(o: Any) -> Any:
    """Plain Python types (numpy scalars and arrays, tuples, Paths converted) for JSON."""
    if isinstance(o, Mapping):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    return o


def resolve_run_fn(spec: str | None) -> RunFn:
    """``"module:function"`` -> the function (``None`` -> the mission runner)."""
    spec = spec or DEFAULT_RUN_FN
    mod, sep, fn = spec.partition(":")
    if not sep or not mod or not fn:
        raise ValueError(f"run_fn must look like 'package.module:function', got {spec!r}")
    try:
        module = importlib.import_module(mod)
    except ImportError as e:
        hint = ""
        if spec == DEFAULT_RUN_FN:
            hint = (
                "; the mission runner is not available here (use "
                "run_fn=auvsim.experiment:synthetic_run to exercise the harness)"
            )
        raise ValueError(f"cannot import {mod!r} for run_fn ({_one_line(e)}){hint}") from None
    try:
        return getattr(module, fn)
    except AttributeError:
        raise ValueError(f"module {mod!r} has no function {fn!r} (run_fn={spec!r})") from None


def _fn_name(run_fn: RunFn) -> str:
    f = run_fn.func if isinstance(run_fn, functools.partial) else run_fn
    return f"{getattr(f, '__module__', '?')}:{getattr(f, '__qualname__', repr(f))}"


# --------------------------------------------------------------------------------------------
# Storage: one atomically renamed JSON file per finished run
# --------------------------------------------------------------------------------------------


class ResultStore:
    """Per-run JSON files in ``<out_dir>/results/``, each written by tmp + fsync + rename."""

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self.dir = self.out_dir / "results"
        self.dir.mkdir(parents=True, exist_ok=True)

    def path(self, run_id: str) -> Path:
        return self.dir / f"{run_id}.json"

    def write(self, record: Mapping[str, Any]) -> None:
        final = self.path(record["run_id"])
        tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(_jsonable(record), fh, sort_keys=True)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        # The rename is durable only once the directory entry is on disk too.
        try:
            fd = os.open(self.dir, os.O_RDONLY)
        except OSError:  # pragma: no cover - platforms without directory fds
            return
        try:
            os.fsync(fd)
        except OSError:  # pragma: no cover
            pass
        finally:
            os.close(fd)

    def load(self) -> dict[str, dict[str, Any]]:
        """All stored records by run id (leftover temporary files are ignored)."""
        out = {}
        for p in sorted(self.dir.glob("*.json")):
            try:
                rec = json.loads(p.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError):
                continue  # cannot happen with atomic renames; such a run is simply redone
            out[rec["run_id"]] = rec
        return out


# --------------------------------------------------------------------------------------------
# Sweep
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """What a sweep session did: the tasks planned, those run now, and every stored record."""

    out_dir: Path
    tasks: tuple[RunTask, ...]
    executed: tuple[str, ...]
    records: Mapping[str, Mapping[str, Any]]
    summary: Mapping[str, Any]


def default_out_dir(name: str, root: Path | str = "runs/experiments") -> Path:
    """``runs/experiments/<name>/<YYYYmmdd-HHMMSS>``."""
    return Path(root) / name / _dt.datetime.now().strftime("%Y%m%d-%H%M%S")


def _check_compatible(done: Mapping[str, Mapping], tasks: Sequence[RunTask], out_dir: Path) -> None:
    by_id = {t.run_id: t for t in tasks}
    for rid, rec in done.items():
        t = by_id.get(rid)
        if t is not None and list(rec.get("overrides", ())) != list(t.overrides):
            raise ValueError(
                f"{out_dir} holds run {rid} flown with {rec.get('overrides')!r}, but this sweep "
                f"would fly it with {list(t.overrides)!r}; use another out_dir"
            )


@functools.lru_cache(maxsize=1)
def _ray_task():
    import ray

    # max_retries: a worker that dies (segfault) is retried once, then reported as an error.
    return ray.remote(num_cpus=1, max_retries=1)(execute_task)


def _error_record(task: RunTask, reason: str) -> dict[str, Any]:
    rec = _task_record(task)
    rec.update(status="error", error=reason, metrics=None, harness_wall_s=float("nan"))
    return rec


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
) -> SweepResult:
    """Fly every run of ``spec`` that ``out_dir`` does not hold yet, then write the outputs.

    Args:
        spec: the experiment.
        out_dir: sweep directory; an existing one is resumed (its finished runs are kept).
        run_fn: ``run_fn(overrides: list[str], run_dir: Path | None) -> metrics dict``; a
            picklable module-level function (or ``functools.partial`` of one) for the process
            and ray backends. ``None`` -> ``auvsim.mission.run_from_overrides``.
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

    Raises:
        ValueError: bad backend/workers, or ``out_dir`` holding a different sweep.
        KeyboardInterrupt, SystemExit: from the run function or the user; finished runs are
            stored and the outputs rebuilt before re-raising.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if mp_start not in ("spawn", "forkserver"):
        raise ValueError(f"mp_start must be 'spawn' or 'forkserver', got {mp_start!r}")
    run_fn = run_fn if run_fn is not None else resolve_run_fn(None)
    out_dir = Path(out_dir)
    store = ResultStore(out_dir)
    tasks = plan_runs(spec, extra_overrides)
    done = store.load()
    _check_compatible(done, tasks, out_dir)
    _write_json_atomic(
        out_dir / "sweep.json",
        {
            "experiment": spec.to_mapping(),
            "extra_overrides": list(extra_overrides),
            "run_fn": _fn_name(run_fn),
            "n_runs": len(tasks),
        },
    )
    todo = [
        t
        for t in tasks
        if t.run_id not in done or (retry_errors and done[t.run_id].get("status") == "error")
    ]
    n_have = len(tasks) - len(todo)
    _log(out_dir, f"{backend} workers={workers}: {n_have}/{len(tasks)} stored, running {len(todo)}")

    def run_dir(t: RunTask) -> str | None:
        return str(out_dir / "runs" / t.run_id) if save_runs else None

    executed: list[str] = []
    bar = _progress(len(tasks), n_have, spec.name, progress)
    n_err = 0

    def record(rec: Mapping[str, Any]) -> None:
        nonlocal n_err
        store.write(rec)
        executed.append(rec["run_id"])
        n_err += rec.get("status") != "ok"
        bar.update(1)
        if n_err:
            bar.set_postfix(errors=n_err, refresh=False)

    try:
        if not todo:
            pass
        elif backend == "serial":
            for t in todo:
                record(execute_task(run_fn, t, run_dir(t)))
        elif backend == "process":
            _run_process(run_fn, todo, run_dir, workers, mp_start, record)
        else:
            _run_ray(run_fn, todo, run_dir, workers, ray_address, record)
    finally:
        bar.close()
        records = store.load()
        summary = finalize(spec, out_dir, tasks, records, figures=figures)
        _log(out_dir, f"session ended: ran {len(executed)}, {len(records)}/{len(tasks)} stored")
    return SweepResult(out_dir, tuple(tasks), tuple(executed), records, summary)


def _single_thread_env() -> dict[str, str | None]:
    """Ask the numeric libraries of spawned workers for one thread each (workers are the
    parallelism; oversubscribing 2 cores with BLAS threads only slows them down)."""
    saved = {}
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        saved[k] = os.environ.get(k)
        os.environ.setdefault(k, "1")
    return saved


def _restore_env(saved: Mapping[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _run_process(run_fn, todo, run_dir, workers, mp_start, record) -> None:
    """Process pool with at most ``workers`` runs submitted at a time.

    Keeping the window to the number of processes means a pool broken by a dying worker
    (a segfault, ``os._exit``) implicates only the runs in flight; those are retried one at a
    time in a pool of their own, where a second death is attributable and recorded as an error
    row, and the sweep goes on.
    """
    ctx = multiprocessing.get_context(mp_start)
    queue = deque(todo)
    suspects: list[RunTask] = []
    saved = _single_thread_env()
    try:
        while queue or suspects:
            if suspects:
                t = suspects.pop(0)
                solo = ProcessPoolExecutor(max_workers=1, mp_context=ctx)
                try:
                    f = solo.submit(execute_task, run_fn, t, run_dir(t))
                    exc = f.exception()  # waits; KeyboardInterrupt here propagates
                    if isinstance(exc, BrokenProcessPool):
                        record(_error_record(t, "BrokenProcessPool: the worker process died"))
                    elif exc is not None:
                        raise exc
                    else:
                        record(f.result())
                finally:
                    solo.shutdown(wait=True, cancel_futures=True)
                continue
            pool = ProcessPoolExecutor(max_workers=min(workers, len(queue)), mp_context=ctx)
            inflight: dict = {}
            try:
                while queue or inflight:
                    while queue and len(inflight) < workers:
                        t = queue.popleft()
                        inflight[pool.submit(execute_task, run_fn, t, run_dir(t))] = t
                    finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                    if any(isinstance(f.exception(), BrokenProcessPool) for f in finished):
                        finished, _ = wait(inflight)  # the others fail (or finished) at once
                    stop: BaseException | None = None
                    for f in finished:
                        t = inflight.pop(f)
                        exc = f.exception()
                        if isinstance(exc, BrokenProcessPool):
                            suspects.append(t)
                        elif exc is not None:
                            stop = exc  # an interrupt: store the other finished runs first
                        else:
                            record(f.result())
                    if stop is not None:
                        raise stop
                    if suspects:
                        break
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                _terminate_pool(pool)
                raise
            pool.shutdown(wait=True)
    finally:
        _restore_env(saved)


def _terminate_pool(pool: ProcessPoolExecutor) -> None:
    # On an interrupt, runs in flight are abandoned (they are redone on resume); without this
    # the interpreter would wait for them at exit.
    procs = getattr(pool, "_processes", None) or {}
    for p in list(procs.values()):
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass


def _run_ray(run_fn, todo, run_dir, workers, address, record) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError("backend=ray needs Ray: pip install 'auvsim[ray]'") from None
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kw)
        else:
            ray.init(num_cpus=workers, **kw)
    try:
        task_fn = _ray_task()
        fn_ref = ray.put(run_fn)
        refs = {task_fn.remote(fn_ref, t, run_dir(t)): t for t in todo}
        try:
            while refs:
                finished, _ = ray.wait(list(refs), num_returns=1)
                for r in finished:
                    t = refs.pop(r)
                    try:
                        rec = ray.get(r)
                    except ray.exceptions.RayTaskError as e:
                        cause = getattr(e, "cause", None)
                        if isinstance(cause, (KeyboardInterrupt, SystemExit)):
                            raise cause from None
                        rec = _error_record(t, _one_line(cause or e))
                    except ray.exceptions.RayError as e:  # worker died, object lost, ...
                        rec = _error_record(t, f"{type(e).__name__}: the Ray task failed")
                    record(rec)
        except BaseException:
            for r in refs:
                ray.cancel(r, force=True)
            raise
    finally:
        if started:
            ray.shutdown()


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


def _write_json_atomic(path: Path, obj: Any) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(_jsonable(obj), indent=2, sort_keys=True), encoding="utf-8")
    os.replace(tmp, path)


def _write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _log(out_dir: Path, msg: str) -> None:
    stamp = _dt.datetime.now().isoformat(timespec="seconds")
    with open(Path(out_dir) / "sweep.log", "a", encoding="utf-8") as fh:
        fh.write(f"{stamp} {msg}\n")


# --------------------------------------------------------------------------------------------
# Results table
# --------------------------------------------------------------------------------------------


def flatten_record(rec: Mapping[str, Any]) -> dict[str, Any]:
    """One results.csv row: task columns, the metrics.json keys (``plans`` summarised as
    ``n_plans``, ``plans_cpu_s``, ``plan_triggers``), extra scalar keys, ``harness_wall_s``.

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
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_csv_cell(r.get(c)) for c in cols])
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return cols


# --------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------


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
    acc = {a: [[] for _ in range(spec.runs)] for a in spec.arm_names}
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


def summarise(spec: ExperimentSpec, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The summary of a sweep (JSON-able): run counts, means with t intervals beside the paper's
    figures, paired comparisons, and the safety-rate table/curve (Fig. 10) if configured."""
    runs_tab = []
    for arm in spec.arm_names:
        rs = [r for r in rows if r["arm"] == arm]
        fails = Counter(
            _failure_kind(r["failure"]) for r in rs if r.get("status") == "ok" and r.get("failure")
        )
        runs_tab.append(
            {
                "arm": arm,
                "planned": spec.runs * spec.executions,
                "done": len(rs),
                "ok": sum(r.get("status") == "ok" for r in rs),
                "reached": sum(r.get("reached_goal") is True for r in rs),
                "errors": sum(r.get("status") != "ok" for r in rs),
                "failures": dict(sorted(fails.items())),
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
    out.append(
        f"Experiment `{spec.name}`, scenario `{spec.scenario}`: {spec.runs} worlds × "
        f"{spec.executions} execution(s) per arm, seeds "
        f"{spec.base_seed}..{spec.base_seed + spec.runs - 1}"
        " (the same for every arm). Means are over worlds"
        + (" (each world: the mean of its executions)" if spec.executions > 1 else "")
        + (", using runs that reached the goal" if spec.reached_only else "")
        + f"; intervals are two-sided {lvl} % Student-t."
    )
    if spec.notes:
        out += ["", spec.notes.strip()]
    out += ["", "## Runs", "", "| arm | planned | done | ok | reached goal | errors | failures |"]
    out.append("|---|---:|---:|---:|---:|---:|---|")
    for r in summary["runs"]:
        fails = ", ".join(f"{k} ×{v}" for k, v in r["failures"].items()) or "—"
        out.append(
            f"| {r['arm']} | {r['planned']} | {r['done']} | {r['ok']} | {r['reached']} | "
            f"{r['errors']} | {fails} |"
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
    figs = [f.file for f in spec.figures]
    if figs:
        out += ["", "Figures: " + ", ".join(f"`{f}`" for f in figs)]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------
# Figures (matplotlib's object API on the Agg canvas: no pyplot, no display)
# --------------------------------------------------------------------------------------------


_UNITS = {"s": "s", "m": "m", "j": "J", "mps": "m/s"}


def _label(metric: str) -> tuple[str, str]:
    """``"execution_time_s"`` -> ``("execution time", "s")``."""
    head, _, tail = metric.rpartition("_")
    if head and tail in _UNITS:
        return head.replace("_", " "), _UNITS[tail]
    return metric.replace("_", " "), ""


def draw_figures(
    spec: ExperimentSpec,
    rows: Sequence[Mapping[str, Any]],
    summary: Mapping[str, Any],
    out_dir: Path,
) -> list[Path]:
    """Draw the experiment's figures into ``out_dir``; return their paths."""
    from matplotlib.figure import Figure

    paths = []
    for fs in spec.figures:
        if fs.kind == "box":
            ms = fs.metrics or spec.metrics
            fig = Figure(figsize=(max(6.0, 3.2 * len(ms) + 1.0), 4.2), layout="constrained")
            axes = fig.subplots(1, len(ms), squeeze=False)[0]
            for ax, m in zip(axes, ms, strict=True):
                vals = per_world(spec, rows, m)
                data = [v[np.isfinite(v)] for v in vals.values()]
                pos = np.arange(1, len(data) + 1)
                keep = [i for i, d in enumerate(data) if d.size]
                if keep:
                    # Whiskers to the most extreme point within 1.5 IQR, outliers as 'o' (Fig. 12).
                    ax.boxplot(
                        [data[i] for i in keep],
                        positions=pos[keep],
                        whis=1.5,
                        widths=0.5,
                        flierprops={"marker": "o", "markerfacecolor": "none"},
                    )
                paper = [spec.paper_means.get(a, {}).get(m) for a in vals]
                px = [p for p, v in zip(pos, paper, strict=True) if v is not None]
                py = [v for v in paper if v is not None]
                if py:
                    ax.plot(px, py, "rx", ms=8, mew=2, label="paper mean")
                    ax.legend(loc="best", fontsize="small")
                ax.set_xticks(pos, list(vals))
                ax.set_xlim(0.4, len(data) + 0.6)
                name, unit = _label(m)
                ax.set_title(name)
                ax.set_ylabel(f"{name} ({unit})" if unit else name)
                ax.grid(axis="y", alpha=0.3)
            fig.suptitle(textwrap.fill(fs.title or spec.title or spec.name, 70), fontsize="medium")
        else:
            saf = summary.get("safety") or {}
            fig = Figure(figsize=(5.5, 4.0), layout="constrained")
            ax = fig.subplots()
            d = np.asarray(saf.get("distances_m", []), dtype=float)
            markers = "os^vD<>"
            for i, (arm, cur) in enumerate((saf.get("curves") or {}).items()):
                rate = np.array([np.nan if x is None else x for x in cur["rate"]], dtype=float)
                ax.plot(
                    d, 100 * rate, marker=markers[i % len(markers)], ms=4,
                    label=f"{arm} (n={cur['n']})",
                )  # fmt: skip
                paper = spec.paper_safety.get(arm, {})
                if paper:
                    ax.plot(
                        list(paper), list(paper.values()), linestyle="none",
                        marker=markers[i % len(markers)], ms=10, mfc="none", mec="red",
                        label=f"{arm}, paper (read off Fig. 10)",
                    )  # fmt: skip
            ax.set_xlabel("safety distance (m)")
            ax.set_ylabel("safety rate (%)")
            ax.set_ylim(-2, 102)
            ax.grid(alpha=0.3)
            ax.legend(loc="lower left", fontsize="small")
            ax.set_title(textwrap.fill(fs.title or "Safety rate", 60), fontsize="medium")
        p = Path(out_dir) / fs.file
        fig.savefig(p, dpi=120)
        paths.append(p)
    return paths


def finalize(
    spec: ExperimentSpec,
    out_dir: Path,
    tasks: Sequence[RunTask],
    records: Mapping[str, Mapping[str, Any]],
    *,
    figures: bool = True,
) -> dict[str, Any]:
    """Assemble results.csv (planned runs, in plan order), summary.md/json and the figures."""
    out_dir = Path(out_dir)
    rows = [flatten_record(records[t.run_id]) for t in tasks if t.run_id in records]
    write_results_csv(out_dir / "results.csv", rows)
    summary = summarise(spec, rows)
    _write_json_atomic(out_dir / "summary.json", summary)
    _write_text_atomic(out_dir / "summary.md", render_markdown(spec, summary))
    if figures:
        draw_figures(spec, rows, summary, out_dir)
    return summary


# --------------------------------------------------------------------------------------------
# A synthetic stand-in for the mission (tests, benchmarks, trying the harness)
# --------------------------------------------------------------------------------------------

# Table 2 and Fig. 12/15 magnitudes, so that a synthetic sweep prints plausible tables:
# (expected time factor, execution time factor, CPU s, clearance mean m) per planner.
_SYNTH_PLANNERS = {
    "ocip": (0.93, 1.12, 1.6, 4.0),
    "scp": (0.95, 1.07, 2.6, 4.0),
    "sep": (0.95, 1.07, 2.6, 4.0),
    "fcp": (1.0, 1.0, 3.0, 9.0),
    "fep": (1.0, 1.0, 3.0, 9.0),
}


def _parse_overrides(overrides: Sequence[str]) -> dict[str, str]:
    out = {}
    for o in overrides:
        k, sep, v = str(o).lstrip("+~").partition("=")
        if not sep:
            raise ValueError(f"override must look like key=value, got {o!r}")
        out[k] = v
    return out


def _int_set(s: str | None) -> set[int]:
    return (
        {int(x) for x in str(s).strip("[]").replace(";", ",").split(",") if x.strip()}
        if s
        else set()
    )


def synthetic_run(
    overrides: Sequence[str],
    run_dir: Path | None = None,
    *,
    interrupt_after: int | None = None,
    counter_dir: str | None = None,
    fail_seeds: Sequence[int] = (),
) -> dict[str, Any]:
    """A deterministic stand-in for ``auvsim.mission.run_from_overrides`` (no physics).

    Returns the metrics.json keys with travel times shaped like Table 2 (the world's seed sets a
    base time ~ 571 s; planners scale it; ``env_seed`` adds execution noise; ``mission.replan.*``
    overrides shorten the execution and multiply CPU time). Knobs, as overrides:
    ``synthetic.work_s`` (busy CPU seconds per run, for benchmarks), ``synthetic.fail_seeds``
    (comma list: raise ``ValueError`` like an impossible world), ``synthetic.crash_seeds``
    (the process dies: ``os._exit``), ``synthetic.unreached_seeds`` (mission fails: timeout).
    ``interrupt_after``/``counter_dir``: count calls in files under ``counter_dir`` and raise
    ``KeyboardInterrupt`` once ``interrupt_after`` runs have started (a kill mid-sweep).
    ``fail_seeds``: like ``synthetic.fail_seeds`` but outside the run's identity (overrides).
    With a ``run_dir`` it writes ``metrics.json`` there, as the mission does.
    """
    if counter_dir is not None:
        cdir = Path(counter_dir)
        cdir.mkdir(parents=True, exist_ok=True)
        n_started = len(list(cdir.iterdir()))
        if interrupt_after is not None and n_started >= interrupt_after:
            raise KeyboardInterrupt(f"synthetic interrupt after {interrupt_after} runs")
        (cdir / f"{os.getpid()}-{time.perf_counter_ns()}").touch()
    o = _parse_overrides(overrides)
    scenario = o.get("scenario", "open_water")
    planner = o.get("planner", "fcp")
    seed = int(o.get("seed", "0"))
    env_seed = int(o.get("env_seed", "-1"))
    if seed in _int_set(o.get("synthetic.fail_seeds")) | set(fail_seeds):
        raise ValueError(f"impossible world: seed {seed} puts the goal on land")
    if seed in _int_set(o.get("synthetic.crash_seeds")):
        os._exit(3)
    work_s = float(o.get("synthetic.work_s", "0"))
    t_end = time.process_time() + work_s
    x = 0.0
    while time.process_time() < t_end:  # CPU-bound on purpose: benchmarks measure parallelism
        x += sum(i * i for i in range(2000)) * 1e-12
    if planner not in _SYNTH_PLANNERS:
        raise ValueError(f"unknown planner {planner!r} (known: {sorted(_SYNTH_PLANNERS)})")
    f_exp, f_exe, cpu, clear_mean = _SYNTH_PLANNERS[planner]
    pid = zlib.crc32(planner.encode())  # stable across processes, unlike hash()
    world = np.random.default_rng([seed, 7])
    base = 571.7 * (1.0 + 0.05 * world.standard_normal())
    plan_rng = np.random.default_rng([seed, pid, 1])
    expected = base * f_exp * (1.0 + 0.01 * plan_rng.standard_normal())
    env = np.random.default_rng([seed, pid, 2, env_seed + 1])
    mode = o.get("mission.replan.mode", "none")
    n_replans = 0 if mode == "none" else int(o.get("mission.replan.max_replans", "2"))
    execution = base * f_exe * (1.0 - 0.03 * n_replans) * (1.0 + 0.02 * env.standard_normal())
    clearance = float(np.abs(clear_mean + 3.0 * env.standard_normal()))
    reached = seed not in _int_set(o.get("synthetic.unreached_seeds"))
    plans = [
        {"t_s": 0.0, "cpu_s": cpu, "expected_time_s": expected, "trigger": "initial"},
        *(
            {"t_s": 150.0 * (i + 1), "cpu_s": cpu, "expected_time_s": expected, "trigger": mode}
            for i in range(n_replans)
        ),
    ]
    metrics = {
        "scenario": scenario,
        "planner": planner,
        "seed": seed,
        "reached_goal": reached,
        "failure": None if reached else "timeout",
        "expected_time_s": float(expected),
        "execution_time_s": float(execution) if reached else None,
        "sim_time_s": float(execution),
        "penalty_time_s": 0.0,
        "energy_j": float(60.0 * execution),
        "path_length_m": float(execution * 0.95),
        "min_obstacle_clearance_m": clearance,
        "min_land_clearance_m": 25.0,
        "collisions": 0,
        "emergency_maneuvers": 0,
        "replans": n_replans,
        "planning_cpu_s": cpu * (1 + n_replans) + 0.0 * x,
        "plans": plans,
        "wall_s": work_s,
        "sim_steps": int(execution / 0.01),
    }
    if run_dir is not None:
        (Path(run_dir) / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------


def _fail(msg: str) -> int:
    print(f"auvsim.experiment: {msg}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m auvsim.experiment experiment=<name> runs=N workers=W backend=process|ray``.

    Keys (``conf/experiment_main.yaml``): ``experiment``, ``runs``, ``executions``, ``workers``,
    ``backend``, ``ray_address``, ``out_dir``, ``resume``, ``run_fn``, ``extra`` (overrides
    for every run, e.g. ``'extra=["mission.dt=0.05"]'``), ``save_runs``, ``retry_errors``,
    ``progress``, ``figures``. Exit status: 0 done, 2 bad arguments,
    130 interrupted (a run that raises is data, not an error
    of the sweep).
    """
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    argv = list(sys.argv[1:] if argv is None else argv)
    names = known_experiments()
    for a in argv:
        if a.startswith("experiment="):
            name = a.partition("=")[2]
            if name not in names:
                return _fail(f"unknown experiment {name!r}; known experiments: {', '.join(names)}")
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
            cfg = compose(config_name="experiment_main", overrides=argv)
    except (HydraException, OmegaConfBaseException, ValueError) as e:
        return _fail(_one_line(e))
    try:
        if cfg.resume:
            out_dir = Path(cfg.resume)
            saved_path = out_dir / "sweep.json"
            if not saved_path.exists():
                return _fail(f"resume={cfg.resume!r}: no sweep.json there")
            saved = json.loads(saved_path.read_text(encoding="utf-8"))
            spec = ExperimentSpec.from_mapping(saved["experiment"])
            extra = saved.get("extra_overrides", [])
            run_fn_name = cfg.run_fn or saved.get("run_fn")
        else:
            spec = ExperimentSpec.from_mapping(OmegaConf.to_container(cfg.experiment, resolve=True))
            extra = [str(x) for x in cfg.extra or ()]
            out_dir = Path(cfg.out_dir) if cfg.out_dir else default_out_dir(spec.name)
            run_fn_name = cfg.run_fn
        spec = spec.with_sizes(
            runs=None if cfg.runs is None else int(cfg.runs),
            executions=None if cfg.executions is None else int(cfg.executions),
        )
        run_fn = resolve_run_fn(run_fn_name)
        if cfg.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {cfg.backend!r}")
        workers = int(cfg.workers)
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
    except (ValueError, TypeError, KeyError, json.JSONDecodeError) as e:
        return _fail(_one_line(e))
    print(
        f"experiment {spec.name}: {spec.runs} worlds × {spec.executions} × {len(spec.arms)} arms "
        f"-> {out_dir}",
        file=sys.stderr,
    )
    try:
        res = run_sweep(
            spec,
            out_dir,
            run_fn=run_fn,
            backend=str(cfg.backend),
            workers=workers,
            ray_address=cfg.ray_address or None,
            extra_overrides=extra,
            save_runs=bool(cfg.save_runs),
            retry_errors=bool(cfg.retry_errors),
            progress=bool(cfg.progress),
            figures=bool(cfg.figures),
        )
    except KeyboardInterrupt:
        print(
            f"interrupted; finish with: python -m auvsim.experiment resume={out_dir}",
            file=sys.stderr,
        )
        return 130
    except ValueError as e:
        return _fail(_one_line(e))
    print((out_dir / "summary.md").read_text(encoding="utf-8"))
    print(f"results: {out_dir / 'results.csv'}  summary: {out_dir / 'summary.md'}")
    n_err = sum(r.get("status") != "ok" for r in res.records.values())
    if n_err:
        print(f"{n_err} run(s) raised; see the error column of results.csv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
