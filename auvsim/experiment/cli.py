"""``python -m auvsim.experiment``: the command line of the Monte Carlo experiments.

Examples (Hydra override syntax)::

    python -m auvsim.experiment experiment=table2 runs=30 workers=2 backend=process
    python -m auvsim.experiment experiment=table2 runs=20 \\
        'grid={scenario.current.random.drift_speed_mps:[0.05,0.1,0.2,0.3,0.4]}'
    python -m auvsim.experiment experiment=sensitivity workers=2
    python -m auvsim.experiment experiment=paper workers=2
    python -m auvsim.experiment experiment=luxi backend=ray ray_address=auto
    python -m auvsim.experiment resume=runs/experiments/table2/20240101-120000

Every rejected argument is one line on stderr and exit status 2, before anything is written.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from auvsim.errors import bad_input
from auvsim.experiment.backends import BACKENDS, connect_ray
from auvsim.experiment.runfns import resolve_run_fn, run_fn_for_resume
from auvsim.experiment.spec import CONF_DIR, ExperimentSpec, GridAxis, known_experiments
from auvsim.experiment.store import default_out_dir, one_line, prepare_out_dir
from auvsim.experiment.sweep import run_sweep
from auvsim.mission.write_faults import EXIT_WRITE_FAULT, WriteFault, is_machine_fault

if TYPE_CHECKING:  # omegaconf: for the annotations only
    from omegaconf import DictConfig

PROG = "auvsim.experiment"


def _fail(msg: str) -> int:
    return bad_input(PROG, msg)


def _write_fault(fault: WriteFault, out_dir: Path | None) -> int:
    """One line for a sweep stopped by a write fault: the file, the cause, what is kept and
    how to finish; exit status :data:`EXIT_WRITE_FAULT`."""
    kept = ""
    if out_dir is not None:
        n = len(list((out_dir / "results").glob("*.json")))
        kept = (
            f"; the {n} run(s) stored in {out_dir / 'results'} are kept: free space and "
            f"finish with: python -m auvsim.experiment resume={out_dir}"
        )
    print(f"auvsim.experiment: error: {fault.line()}{kept}", file=sys.stderr)
    return EXIT_WRITE_FAULT


def check_grid_config(spec: ExperimentSpec) -> None:
    """Compose the app config of every grid cell (with the first arm, and every arm with the
    first cell), so an unknown key or a value of the wrong type is caught before any run.

    Raises:
        ValueError: ``grid cell <values>: <the config's one-line reason>``.
    """
    if not spec.grid:
        return
    from auvsim.config.schema import ConfigError, compose

    cells = spec.cells
    checks = [(cell, spec.arms[0]) for cell in cells] + [(cells[0], a) for a in spec.arms[1:]]
    for cell, arm in checks:
        over = [f"scenario={spec.scenario}", f"planner={arm.planner}", *spec.overrides]
        over += [*arm.overrides, *(GridAxis(k, ()).override(v) for k, v in cell)]
        try:
            compose(over)
        except ConfigError as e:
            values = ", ".join(f"{k}={GridAxis(k, ()).override(v).partition('=')[2]}"
                               for k, v in cell)  # fmt: skip
            raise ValueError(f"bad grid: cell {values}: {e}") from None


def _positive_int(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError(f"{name} must be a whole number >= 1, got {v!r}")
    return v


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m auvsim.experiment experiment=<name> runs=N workers=W backend=process|ray``.

    Keys (``conf/experiment_main.yaml``): ``experiment``, ``runs``, ``executions``, ``grid``
    (``{key: [values]}``, replaces the experiment's grid), ``workers``, ``backend``,
    ``ray_address``, ``out_dir``, ``resume``, ``run_fn`` (a registry name or
    ``module:function``), ``extra`` (overrides for every run), ``save_runs``,
    ``retry_errors``, ``progress``, ``figures``. Exit status: 0 done, 2 bad arguments (or an
    ``out_dir`` another sweep holds), 74 a write fault (disk full, quota, read-only, the
    directory removed: one line, the stored runs kept), 130 interrupted. A run that raises,
    or whose worker dies, is data, not an error of the sweep.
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
        grid = cfg.grid
        if OmegaConf.is_config(grid):
            grid = OmegaConf.to_container(grid, resolve=True)
    except (HydraException, OmegaConfBaseException, ValueError) as e:
        return _fail(one_line(e))
    try:
        if cfg.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {cfg.backend!r}")
        workers = _positive_int("workers", cfg.workers)
        runs = None if cfg.runs is None else _positive_int("runs", cfg.runs)
        executions = None if cfg.executions is None else _positive_int("executions", cfg.executions)
        composed = OmegaConf.to_container(cfg.experiment, resolve=True)
        if not isinstance(composed, dict):
            raise ValueError(f"experiment must be a mapping, got {type(composed).__name__}")
        experiment = {str(k): v for k, v in composed.items()}
        if not cfg.resume and "suite" in experiment:
            from auvsim.experiment import paper

            try:
                return paper.main(cfg, experiment, workers=workers, runs=runs, grid=grid)
            except WriteFault as fault:
                return _write_fault(fault, None)
        if cfg.resume:
            out_dir = Path(cfg.resume)
            saved_path = out_dir / "sweep.json"
            if not saved_path.is_file():
                raise ValueError(f"resume={cfg.resume!r}: no sweep.json there")
            saved = json.loads(saved_path.read_text(encoding="utf-8"))
            if not isinstance(saved, dict) or "experiment" not in saved:
                raise ValueError(f"resume={cfg.resume!r}: sweep.json is not a sweep's record")
            spec = ExperimentSpec.from_mapping(saved["experiment"])
            extra = [str(x) for x in saved.get("extra_overrides", [])]
            run_fn = run_fn_for_resume(cfg.run_fn, saved.get("run_fn"))
        else:
            spec = ExperimentSpec.from_mapping(experiment)
            extra = [str(x) for x in cfg.extra or ()]
            out_dir = Path(cfg.out_dir) if cfg.out_dir else default_out_dir(spec.name)
            run_fn = resolve_run_fn(cfg.run_fn)
        if grid is not None:
            try:
                spec = spec.with_grid(grid)
            except ValueError as e:
                raise ValueError(f"bad grid: {e}") from None
        spec = spec.with_sizes(runs=runs, executions=executions)
        check_grid_config(spec)
        if cfg.backend == "ray" and cfg.ray_address:
            connect_ray(str(cfg.ray_address), workers)  # fails in seconds, before any write
        prepare_out_dir(out_dir)
    except (ValueError, TypeError, KeyError, json.JSONDecodeError, UnicodeDecodeError) as e:
        return _fail(" ".join(str(e).split()) if isinstance(e, ValueError) else one_line(e))
    return _sweep(cfg, spec, out_dir, run_fn, workers, extra)


def _sweep(
    cfg: DictConfig, spec: ExperimentSpec, out_dir: Path, run_fn, workers: int, extra
) -> int:
    """Run the checked sweep and print its summary -> the exit status (see :func:`main`)."""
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
            announce=lambda msg: print(msg, file=sys.stderr),
        )
    except KeyboardInterrupt:
        print(
            f"interrupted; finish with: python -m auvsim.experiment resume={out_dir}",
            file=sys.stderr,
        )
        return 130
    except OSError as e:  # a WriteFault, or a machine's fault outside our own writers
        if not is_machine_fault(e):
            raise
        return _write_fault(WriteFault.of(e), out_dir)
    except ValueError as e:
        return _fail(" ".join(str(e).split()))
    print((out_dir / "summary.md").read_text(encoding="utf-8"))
    print(f"results: {out_dir / 'results.csv'}  summary: {out_dir / 'summary.md'}")
    n_err = sum(r.get("status") != "ok" for r in res.records.values())
    if n_err:
        print(f"{n_err} run(s) raised or lost their worker; see the error column of results.csv",
              file=sys.stderr)  # fmt: skip
    return 0
