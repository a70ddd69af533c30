"""Entry points that fly one mission and write its run directory.

* :func:`run_mission`: warm-up, recording, the mission, and every file written whatever stops
  the run (``auvsim.run`` and the experiments);
* :func:`run_and_report`: the CLI's end (files, summary table, where they are);
* :func:`run_from_overrides`: one mission from Hydra-style overrides -> its metrics (the
  experiments' default run function).
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from auvsim.mission import safeguards as safeguards
from auvsim.mission.loop import Mission
from auvsim.mission.outputs import summary_table, write_metrics, write_trajectory_csv
from auvsim.mission.plan_record import write_plan_files
from auvsim.onboard.builder import Onboard
from auvsim.world.truth import TruthWorld

__all__ = ["run_and_report", "run_from_overrides", "run_mission"]


def run_mission(
    cfg: DictConfig,
    world: TruthWorld,
    run_dir: Path | None = None,
    progress: bool = False,
    onboard: Onboard | None = None,
    mission: Mission | None = None,
) -> Mission:
    """Fly one mission; with ``run_dir`` write metrics.json, trajectory.csv, recording.rrd.

    Returns the :class:`Mission` (``.metrics``, ``.trajectory_all``, ``.plans``). A failure inside
    the run is recorded in ``metrics["failure"]``; files written so far are never lost. The CLI
    passes a ``mission`` it built before writing anything (a setup error is then bad input);
    otherwise one is built here with ``onboard`` (None: from ``cfg``). On SIGINT/SIGTERM
    (``KeyboardInterrupt``) the files are written with failure ``interrupted`` and the
    interruption is re-raised.
    """
    if mission is None:
        mission = Mission(cfg, world, recorder=None, progress=progress, onboard=onboard)
    recorder = None
    stop: BaseException | None = None  # an internal error, or SIGINT/SIGTERM
    compile_s = None
    run_dir = None if run_dir is None else Path(run_dir)
    try:  # from here on, whatever stops the run, its files are written
        from auvsim.mission.warmup import warm_up

        if run_dir is not None:
            run_dir.mkdir(parents=True, exist_ok=True)
        compile_s = warm_up()  # numba kernels compiled or loaded before any timed part
        if run_dir is not None and (cfg.mission.record or cfg.get("viewer", False)):
            from auvsim.recording.process import open_recorder

            # After the warm-up: a recorder child starting up meanwhile (Rerun's import,
            # about 0.5 s of CPU) took a core from a first run's compilation (first luxi run
            # 5.8-6.0 s against 5.5-5.7 s); during the mission the second core is idle, and
            # the child catches up with the messages queued while it starts.
            recorder = open_recorder(
                run_dir / "recording.rrd" if cfg.mission.record else None,
                recording_name=f"auvsim {cfg.scenario.name} {cfg.planner.name} seed {cfg.seed}",
                spawn_viewer=bool(cfg.get("viewer", False)),
            )
        mission.recorder = recorder
        mission.run()
    except (Exception, KeyboardInterrupt) as exc:  # record, never lose what was flown
        stop = exc
    with safeguards.signals_deferred():
        if stop is not None:
            safeguards.record_stop(mission, stop)
        if recorder is not None:
            recorder.close()
        mission.metrics["compile_s"] = compile_s
        if run_dir is not None:
            write_trajectory_csv(mission.trajectory_all, run_dir / "trajectory.csv")
            write_metrics(mission.metrics, run_dir / "metrics.json")
            write_plan_files(mission, run_dir)
    if isinstance(stop, KeyboardInterrupt):
        raise stop
    return mission


def run_and_report(cfg: DictConfig, world: TruthWorld, run_dir: Path) -> int:
    """The CLI's end: fly, write the files, print the summary table and where the files are."""
    mission = run_mission(cfg, world, run_dir, progress=not cfg.quiet)
    if not cfg.quiet:
        print(summary_table(mission.metrics))
        print(f"run directory: {run_dir}")
        for name in ("config.yaml", "metrics.json", "trajectory.csv", "recording.rrd"):
            if (run_dir / name).exists():
                print(f"  {name}")
        if (run_dir / "recording.rrd").exists():
            print(f"view the recording: rerun {run_dir / 'recording.rrd'}")
    return 0


def run_from_overrides(overrides: list[str], run_dir: Path | None = None) -> dict:
    """Run one mission from Hydra-style overrides (the experiments' entry point) -> metrics."""
    from auvsim.config.prepare import prepare, write_config

    over = list(overrides)
    if run_dir is None and not any(o.startswith("mission.record=") for o in over):
        over.append("mission.record=false")
    cfg, world, _ = prepare(over)
    if run_dir is not None:
        write_config(cfg, Path(run_dir))
    return run_mission(cfg, world, run_dir).metrics
