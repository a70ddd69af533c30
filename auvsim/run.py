"""The main job: ``python -m auvsim.run scenario=luxi`` (Hydra override syntax).

Composes and validates the configuration, generates the seeded truth world, builds the mission
and only then writes the run directory: ``config.yaml`` (resolved), ``metrics.json``,
``trajectory.csv`` and ``recording.rrd``. The conventions (issues 14 and 15):

* bad input -> one line on stderr, exit status 2, nothing written; this covers every key of the
  schema (``auvsim.config.validation``), the chart file, the run directory (a file in its way, not
  writable, or already holding files: refused unless ``overwrite=true``);
* a run that fails (timeout, collision, ``divergence``, ``left_region``, ...) writes its files
  and exits 0: the failure is the result, in ``metrics.json``; an internal error inside the
  mission is recorded there the same way (``internal error: ...``) and exits 1;
* SIGINT/SIGTERM -> ``metrics.json`` with ``failure: "interrupted"``, the trajectory flown so
  far, a closed recording, exit 130;
* ``quiet=true`` prints only the run directory; ``figures=true`` also draws ``map.png`` and
  ``timeline.png`` (:mod:`auvsim.figures`) from the run's files;
* Hydra's own flags work: ``-m``/``--multirun`` sweeps (comma lists, ``range(...)``) into
  ``multirun/<date>/<time>/<n>-<scenario>-<planner>-seed<seed>`` with Hydra's launcher
  (``hydra/launcher=joblib`` or ``ray`` when those plugins are installed); ``--cfg job|hydra|all``,
  ``--info``, ``--help`` (config groups and their options), ``--hydra-help``. Every combination
  of a sweep is validated before its first job starts.

Examples::

    python -m auvsim.run scenario=luxi
    python -m auvsim.run scenario=open_water planner=scp seed=7 hydra.run.dir=runs/mine
    python -m auvsim.run -m scenario=open_water planner=ocip,fcp seed=0,1 quiet=true
    python -m auvsim.run --cfg job scenario=replanning
"""

from __future__ import annotations

import itertools
import os
import sys
import tempfile
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from auvsim.config.prepare import (
    OUTPUT_FILES,
    build_world,
    check_planner_target,
    plain_config,
    prepare,
    write_config,
)
from auvsim.config.schema import compose
from auvsim.errors import ConfigError, first_line, one_line
from auvsim.mission.write_faults import EXIT_WRITE_FAULT, WriteFault, is_machine_fault, writing

__all__ = ["OUTPUT_FILES", "build_world", "check_run_dir", "main", "prepare"]

#: Hydra's command-line flags that take a value (the next argument) / that do not.
_HYDRA_FLAGS_WITH_VALUE = {"--cfg", "-c", "--package", "-p", "--info", "-i"}
#: Hydra flags that would run another configuration than the one validated here.
_UNSUPPORTED_FLAGS = {
    "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd",
    "--experimental-rerun", "--shell-completion", "-sc",
}  # fmt: skip
_HYDRA_FLAGS = {"--help", "-h", "--hydra-help", "--version", "--resolve", "--multirun", "-m"}
_INFO_TOPICS = {"all", "config", "defaults", "defaults-tree", "plugins", "searchpath"}
#: Exit status of the last Hydra job(s) (the decorated task cannot return one).
_job_status: list[int] = []


# --------------------------------------------------------------------------- preparation
# build_world, prepare, plain_config and write_config live in auvsim/config/prepare.py (shared with
# the experiments and the env); the CLI re-exports them.


def _current_parts(current) -> list[str]:
    """The current's part names (imported here: the CLI answers bad input before numpy/scipy)."""
    from auvsim.world.current_parts import resolve_parts

    return resolve_parts(current)


def build_mission(cfg: DictConfig, world, progress: bool):
    """The :class:`auvsim.mission.loop.Mission` (no recorder, nothing written); ConfigError if the
    configuration cannot build one."""
    from auvsim.mission.loop import Mission

    try:
        return Mission(cfg, world, recorder=None, progress=progress)
    except (ValueError, TypeError) as exc:
        raise ConfigError(
            f"the configuration cannot build the mission: {first_line(exc)}"
        ) from None


def check_run_dir(run_dir: Path, overwrite: bool, key: str = "hydra.run.dir") -> None:
    """Refuse a run directory that cannot be written or that already holds files.

    Nothing is left behind: writability is probed with a temporary directory, removed at once.
    """
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError(f"{key} {run_dir} is a file, not a directory")
    existing = run_dir
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{key} {run_dir}: {existing} is a file, not a directory")
    try:
        if not os.access(existing, os.W_OK | os.X_OK):
            raise PermissionError(13, "Permission denied")
        os.rmdir(tempfile.mkdtemp(prefix=".auvsim-probe-", dir=existing))
    except OSError as exc:
        raise ConfigError(f"{key} {run_dir} is not writable ({exc.strerror or exc})") from None
    if run_dir.is_dir() and any(run_dir.iterdir()) and not overwrite:
        raise ConfigError(
            f"run directory {run_dir} already exists and holds files; choose another "
            f"{key} or pass overwrite=true"
        )


def summary_lines(cfg: DictConfig, world) -> list[str]:
    sc = cfg.scenario
    (x0, y0), (x1, y1) = world.chart.bounds
    lines = [
        f"scenario   {sc.name}: {sc.description}",
        f"region     {x1 - x0:g} m x {y1 - y0:g} m, chart {sc.chart or 'none (open water)'}, "
        f"water {100 * world.chart.water_fraction:.1f} %",
        f"start      ({sc.start[0]:g}, {sc.start[1]:g}) -> goal ({sc.goal[0]:g}, {sc.goal[1]:g}), "
        f"speed {sc.speed_mps:g} m/s",
        f"current    {' + '.join(_current_parts(sc.current)) or 'none'}, "
        f"{world.n_vortices} vortices",
    ]
    for i, v in enumerate(world.vortex_states(0.0)):
        lines.append(
            f"  vortex {i}  centre ({v[0]:7.1f}, {v[1]:7.1f}) m"
            f"  drift ({v[2]:+.3f}, {v[3]:+.3f}) m/s"
            f"  gamma {v[4]:+7.1f} m2/s  delta {v[5]:5.1f} m"
        )
    lines.append(f"obstacles  {world.n_obstacles} moving, {len(sc.static_zones)} static zones")
    for i, (o, r) in enumerate(zip(world.obstacle_states(0.0), world.obstacle_radii, strict=True)):
        lines.append(
            f"  obstacle {i}  at ({o[0]:7.1f}, {o[1]:7.1f}) m  v ({o[2]:+.3f}, {o[3]:+.3f}) m/s"
            f"  radius {r:.1f} m"
        )
    from auvsim.mission.metrics import planner_label

    lines.append(f"planner    {planner_label(cfg)}, seed {cfg.seed}")
    return lines


# --------------------------------------------------------------------------- one run
def _fly(cfg: DictConfig, world, mission, run_dir: Path) -> int:
    """Write the config, fly, report. Exit status 0 (a result, failed or not) or 1 (crash)."""
    from auvsim.mission.outputs import summary_table
    from auvsim.mission.runner import run_mission
    from auvsim.mission.safeguards import OUT_OF_MEMORY

    try:
        try:
            config = run_dir / "config.yaml"
            with writing(config, config):  # written straight to its name: no half file kept
                write_config(cfg, run_dir)
            m = run_mission(cfg, world, run_dir, progress=not cfg.quiet, mission=mission).metrics
        except WriteFault as fault:
            return _report_write_fault(fault, run_dir, mission)
        if getattr(mission.recorder, "write_fault", None) is not None:
            # The recorder said so in one line ("recording: cannot write ..."); the other
            # files are written: a write fault all the same.
            return EXIT_WRITE_FAULT
    except KeyboardInterrupt as exc:  # the files are written: say where, then stop (exit 130)
        if not (run_dir / "metrics.json").exists():  # stopped before the mission began
            _write_interrupted_before_start(mission, run_dir)
        # No recording when the stop came before the mission (the recorder opens after the
        # warm-up).
        recording = " and the closed recording" if (run_dir / "recording.rrd").exists() else ""
        print(
            f'interrupted ({exc or "SIGINT"}): metrics.json (failure "interrupted"), the '
            f"trajectory flown so far{recording} are in {run_dir}",
            file=sys.stderr,
        )
        setattr(exc, "reported", True)  # noqa: B010 - main() then prints nothing more
        raise
    figures_status = _draw_figures(run_dir) if cfg.get("figures", False) else 0
    crashed = str(m.get("failure") or "").startswith(("internal error", OUT_OF_MEMORY))
    if crashed:
        print(f"error: the mission stopped: {m['failure']} (recorded in metrics.json)",
              file=sys.stderr)  # fmt: skip
    if cfg.quiet:
        print(run_dir)
    else:
        print(summary_table(m))
        print(f"run directory: {run_dir}")
        for name in OUTPUT_FILES:
            if (run_dir / name).exists():
                print(f"  {name}")
        if (run_dir / "recording.rrd").exists():
            print(f"view the recording: rerun {run_dir / 'recording.rrd'}")
    return 1 if crashed else figures_status


def _report_write_fault(fault, run_dir: Path, mission=None) -> int:
    """One line on stderr for a run stopped by a write fault: the file, the cause and the
    complete files kept; exit status :data:`auvsim.mission.write_faults.EXIT_WRITE_FAULT`.
    (A recording cut short by the same fault was reported by the recorder, on its own line.)"""
    incomplete = set()
    if getattr(getattr(mission, "recorder", None), "write_fault", None) is not None:
        incomplete.add("recording.rrd")
    kept = [n for n in OUTPUT_FILES if (run_dir / n).is_file() and n not in incomplete]
    tail = f"; kept in {run_dir}: {', '.join(kept)}" if kept else "; nothing of the run is kept"
    print(f"error: {fault.line()}{tail}", file=sys.stderr)
    return EXIT_WRITE_FAULT


def _draw_figures(run_dir: Path) -> int:
    """``figures=true``: map.png and timeline.png of the run just flown (auvsim.figures).

    A figure that cannot be written (disk full, read-only) is a write fault like any other:
    one line naming the file and the cause, exit status ``EXIT_WRITE_FAULT``, the run's other
    files kept. Any other failure of a figure says so in one line and costs the run nothing.
    """
    from auvsim.figures import draw_run_figures

    try:
        draw_run_figures(run_dir)
    except OSError as exc:  # a WriteFault, or a machine's fault the figure met
        fault = WriteFault.of(exc)
        print(f"error: {fault.line()}; the run's other files are kept in {run_dir}",
              file=sys.stderr)  # fmt: skip
        return EXIT_WRITE_FAULT
    except Exception as exc:  # a figure never costs the run its result
        print(f"figures: {one_line(exc)}", file=sys.stderr)
    return 0


def _write_interrupted_before_start(mission, run_dir: Path) -> None:
    """metrics.json (failure interrupted) and an empty trajectory.csv of a run stopped between
    writing its config and starting the mission."""
    from auvsim.mission.outputs import write_metrics, write_trajectory_csv
    from auvsim.mission.safeguards import INTERRUPTED, partial_metrics, signals_deferred

    with signals_deferred():
        run_dir.mkdir(parents=True, exist_ok=True)
        write_trajectory_csv(None, run_dir / "trajectory.csv")
        write_metrics(partial_metrics(mission, INTERRUPTED), run_dir / "metrics.json")


def run_one(overrides: list[str]) -> int:
    """``python -m auvsim.run key=value ...`` without Hydra flags."""
    try:
        cfg = compose(overrides, with_hydra=True)
        check_planner_target(cfg)
        name_the_planner_in_run_dir(cfg, overrides)
        run_dir = Path(cfg.hydra.run.dir)
        check_run_dir(run_dir, bool(cfg.overwrite))
        if cfg.scenario.long_range.enabled:  # issue 27: days through altimetry maps
            from auvsim.mission.long_range_outputs import run_long_range_cli

            return run_long_range_cli(cfg, run_dir)
        # The configuration is good: on a first run the hull kernels start compiling in a
        # child now, alongside the world and mission set-up (auvsim.mission.warmup).
        from auvsim.mission.warmup import start_hull_compiler_early

        start_hull_compiler_early()
        if not cfg.quiet and _many_movers(cfg) > SLOW_WORLD_MOVERS:
            from auvsim.world.truth import TRUTH_HORIZON_S

            print(f"generating the truth world: {_many_movers(cfg)} vortices and obstacles "
                  f"over {TRUTH_HORIZON_S:g} s ...", flush=True)  # fmt: skip
        world = build_world(cfg)
        mission = build_mission(cfg, world, progress=not cfg.quiet)
    except ConfigError as exc:
        from auvsim.mission.warmup import stop_hull_compiler_early

        stop_hull_compiler_early()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not cfg.quiet:
        print("\n".join(summary_lines(cfg, world)))
        from auvsim.mission.warmup import kernels_cached

        if not kernels_cached():  # else the first run would sit silent for seconds here
            print(FIRST_RUN_NOTICE, flush=True)
    return _fly(cfg, world, mission, run_dir)


def _planner_pattern(pattern: str, cfg) -> str:
    """``pattern`` (a ``hydra.run.dir`` or ``hydra.sweep.subdir`` template) with the
    planner's name (``${planner.name}``) replaced by the user's planner class, if one flies."""
    from auvsim.mission.metrics import planner_label

    if not OmegaConf.select(cfg, "planner._target_", default=None):
        return pattern
    return pattern.replace("${planner.name}", planner_label(cfg))


def _unresolved(cfg: DictConfig, node: str, leaf: str) -> str:
    """The text of ``node.leaf`` before interpolation (``runs/${scenario.name}/...``)."""
    raw = OmegaConf.to_container(OmegaConf.select(cfg, node), resolve=False)
    return str(raw[leaf]) if isinstance(raw, dict) else ""


def name_the_planner_in_run_dir(
    cfg: DictConfig, overrides: list[str], key: str = "hydra.run.dir"
) -> None:
    """A run flown by ``planner._target_=my_planner.StraightLinePlanner`` goes into
    ``runs/<scenario>/my_planner.StraightLinePlanner-seed<seed>-<time>``, not ``fcp-...``
    (``planner.name`` then only picks the forecast); a directory the user gave is kept."""
    if any(o.lstrip("+~").startswith(f"{key}=") for o in overrides):
        return
    node, _, leaf = key.rpartition(".")
    pattern = _unresolved(cfg, node, leaf)
    named = _planner_pattern(pattern, cfg)
    if named != pattern:
        OmegaConf.update(cfg, key, named, merge=False)


#: Printed (unless quiet) before a run whose numba kernels are not in the disk cache yet.
FIRST_RUN_NOTICE = (
    "compiling the numba kernels (the first run after an install or an upgrade, a few "
    "seconds; later runs load them from the cache) ..."
)


#: Above this many vortices + obstacles the world generation takes seconds (the speed cap is
#: checked on a 101² grid over the horizon): the CLI says what it is doing.
SLOW_WORLD_MOVERS = 100


def _many_movers(cfg: DictConfig) -> int:
    cur, obs = cfg.scenario.current, cfg.scenario.obstacles
    n_vort = 0
    if cur.kind == "vortices":
        n_vort = len(cur.vortices) if cur.vortices else int(cur.random.count)
    return n_vort + (len(obs.explicit) if obs.explicit else len(obs.random.speeds_mps))


# --------------------------------------------------------------------------- Hydra flags
def split_arguments(argv: list[str]) -> tuple[list[str], list[str]]:
    """(Hydra flags with their values, overrides) of a command line."""
    flags, overrides = [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        name = a.split("=", 1)[0] if a.startswith("-") else a
        if name in _UNSUPPORTED_FLAGS:
            raise ConfigError(
                f"{name} is not supported by auvsim.run: the configuration is always "
                "auvsim/conf/config.yaml (choose scenario=, planner= and key=value overrides)"
            )
        if name in _HYDRA_FLAGS_WITH_VALUE:
            flags.append(a)
            value = a.split("=", 1)[1] if "=" in a else None
            if value is None and i + 1 < len(argv) and not argv[i + 1].startswith("-"):
                if name not in ("--info", "-i") or argv[i + 1] in _INFO_TOPICS:
                    value = argv[i + 1]  # --info's topic is optional
                    flags.append(value)
                    i += 1
            if name in ("--cfg", "-c") and value not in ("job", "hydra", "all"):
                raise ConfigError(f"{name} needs job, hydra or all; got {value!r}")
            if name in ("--package", "-p") and not value:
                raise ConfigError(f"{name} needs a package name (e.g. --cfg job -p scenario)")
        elif name in _HYDRA_FLAGS:
            flags.append(a)
        elif a.startswith("-") and "=" not in a:
            raise ConfigError(
                f"unknown option {a!r}; accepted: key=value overrides and Hydra's flags "
                "(--help, --hydra-help, -m/--multirun, --cfg job|hydra|all, -p PACKAGE, --info "
                "[TOPIC], --resolve, --version)"
            )
        else:
            overrides.append(a)
        i += 1
    return flags, overrides


def sweep_combinations(overrides: list[str]) -> list[list[str]]:
    """Every job of a multirun: the Cartesian product of the sweep overrides (Hydra's syntax,
    as its basic sweeper expands it)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:  # noqa: BLE001 - Hydra's parser errors are many types
        raise ConfigError(f"bad override: {first_line(exc)}") from None
    choices = []
    for o in parsed:
        key = o.get_key_element()
        if o.is_sweep_override():
            choices.append([f"{key}={v}" for v in o.sweep_string_iterator()])
        else:
            choices.append([str(o.input_line)])
    return [list(c) for c in itertools.product(*choices)]


def _hydra_task(cfg: DictConfig) -> None:
    """One job of Hydra's launcher (``-m``): the same run as without Hydra flags."""
    from hydra.core.hydra_config import HydraConfig

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        check_planner_target(cfg)
        world = build_world(cfg)
        mission = build_mission(cfg, world, progress=not cfg.quiet)
    except ConfigError as exc:  # validated before launch; a job still fails cleanly
        print(f"error: {exc}", file=sys.stderr)
        _job_status.append(2)
        return
    _job_status.append(_fly(cfg, world, mission, run_dir))


def app_help(overrides: list[str]) -> str:
    """``--help``: usage, the config groups with their options, the composed config.

    (Hydra's ``$APP_CONFIG_GROUPS`` would also list the schema nodes registered in its config
    store, ``scenario_schema`` and ``planner_schema``, which are not options.)
    """
    from auvsim.config.schema import CONF_DIR, known_planners, known_scenarios

    experiments = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))
    cfg = compose(overrides)
    usage = __doc__.split("Examples::")[1].strip("\n")
    return "\n".join(
        [
            "python -m auvsim.run: fly one AUV mission (sense, forecast, plan, fly, re-plan) in a",
            "simulated ocean and write its run directory (config.yaml, metrics.json,",
            "trajectory.csv, recording.rrd).",
            "",
            "Usage: python -m auvsim.run [group=option ...] [key=value ...] [Hydra flags]",
            usage,
            "",
            "Bad input: one line on stderr, exit 2, nothing written. An existing run directory",
            "is refused unless overwrite=true; quiet=true prints only the run directory.",
            "Hydra flags: -m/--multirun, --cfg job|hydra|all, --info, --resolve, --hydra-help.",
            "",
            "== Config groups (group=option) ==",
            f"scenario: {', '.join(known_scenarios())}   (default luxi)",
            f"planner: {', '.join(known_planners())}   (default fcp; fep = fcp, sep = scp)",
            f"experiment: {', '.join(experiments)}   (sweeps: python -m auvsim.experiment)",
            "",
            "== Config (override anything: key=value) ==",
            OmegaConf.to_yaml(plain_config(cfg)).rstrip(),
            "",
            "Every key with its unit: auvsim/config/schema.py; "
            "accepted ranges: auvsim/config/validation.py.",
        ]
    )


def run_hydra(flags: list[str], overrides: list[str]) -> int:
    """Hydra's flags (``-m``, ``--cfg``, ``--info``, ``--help``, ...) after our validation."""
    import hydra

    if any(f in ("--help", "-h") for f in flags):
        print(app_help(overrides))
        return 0
    multirun = any(f in ("-m", "--multirun") for f in flags)
    jobs = sweep_combinations(overrides) if multirun else [overrides]
    shows_only = any(
        f.split("=")[0] in ("--help", "-h", "--hydra-help", "--version") for f in flags
    )
    if not shows_only:
        sweep_dir = None
        for job in jobs:
            mode = ["hydra.mode=MULTIRUN"] if multirun else []
            cfg = compose(job + mode, with_hydra=True)
            if multirun:
                check_planner_target(cfg)
                build_world(cfg)  # start/goal on land, chart files, obstacle placement
                sweep_dir = Path(cfg.hydra.sweep.dir)
        if multirun and sweep_dir is not None and "--cfg" not in flags and "-c" not in flags:
            check_run_dir(sweep_dir, bool(cfg.overwrite), key="hydra.sweep.dir")
        if multirun:
            overrides = [*overrides, *_sweep_subdir_naming_the_planner(jobs, overrides)]
    task = hydra.main(config_path="conf", config_name="config", version_base="1.3")(_hydra_task)
    _job_status.clear()
    saved = sys.argv
    sys.argv = [saved[0] if saved else "auvsim.run", *flags, *overrides]
    try:
        task()
    finally:
        sys.argv = saved
    return max(_job_status, default=0)


def _sweep_subdir_naming_the_planner(jobs: list[list[str]], overrides: list[str]) -> list[str]:
    """The ``hydra.sweep.subdir`` override that names a user's planner class in every job's
    directory (as :func:`name_the_planner_in_run_dir` for one run); none when the user set
    the subdir, when no job flies a user's planner, or when the jobs fly different ones."""
    if any(o.lstrip("+~").startswith("hydra.sweep.subdir=") for o in overrides):
        return []
    named = set()
    for job in jobs:
        cfg = compose([*job, "hydra.mode=MULTIRUN"], with_hydra=True)
        pattern = _unresolved(cfg, "hydra.sweep", "subdir")
        named.add((pattern, _planner_pattern(pattern, cfg)))
    if len(named) != 1:
        return []
    pattern, new = named.pop()
    return [] if new == pattern else [f"hydra.sweep.subdir={new}"]


def main(argv: list[str] | None = None) -> int:
    from auvsim.mission.safeguards import EXIT_INTERRUPTED, interrupt_signals

    argv = list(sys.argv[1:] if argv is None else argv)
    with interrupt_signals():
        try:
            flags, overrides = split_arguments(argv)
            if flags:
                return run_hydra(flags, overrides)
            return run_one(overrides)
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except WriteFault as fault:  # e.g. writing an interrupted run's files on a full disk
            print(f"error: {fault.line()}", file=sys.stderr)
            return EXIT_WRITE_FAULT
        except KeyboardInterrupt as exc:
            if not getattr(exc, "reported", False):
                print(f"interrupted ({exc or 'SIGINT'})", file=sys.stderr)
            return EXIT_INTERRUPTED
        except MemoryError:
            print("error: out of memory (the estimate of auvsim.config.validation missed this run)",
                  file=sys.stderr)  # fmt: skip
            return 1
        except Exception as exc:  # noqa: BLE001 - a bug: one line, not a traceback
            if isinstance(exc, OSError) and is_machine_fault(exc):  # a full disk, elsewhere
                print(f"error: {WriteFault.of(exc).line()}", file=sys.stderr)
                return EXIT_WRITE_FAULT
            if os.environ.get("AUVSIM_TRACEBACK"):
                raise
            print(
                f"error: internal error: {type(exc).__name__}: {first_line(exc)} "
                "(AUVSIM_TRACEBACK=1 shows the traceback)",
                file=sys.stderr,
            )
            return 1


def cli() -> None:
    """The console entry point (``auvsim`` and ``python -m auvsim.run``): :func:`main`, then exit.

    ``gc.freeze()`` before exiting: the interpreter's last cyclic collections would otherwise
    walk every object the imports, numba and LLVM made (about 0.2 s of a 3 s main job) only to
    free memory the operating system frees anyway. Every output file is closed by then and
    ``atexit`` handlers still run; only unreachable cycles are left to the OS.
    """
    status = main()
    import gc

    gc.freeze()
    sys.exit(status)


if __name__ == "__main__":
    cli()
