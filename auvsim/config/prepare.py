"""Run preparation: the composed config and its truth world, and the run's ``config.yaml``.

Shared by the CLI (:mod:`auvsim.run`), the experiments' entry point
(:func:`auvsim.mission.runner.run_from_overrides`) and the Gymnasium env, so none imports another.
Every user error is a :class:`auvsim.config.schema.ConfigError` with one line, raised before
anything is written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from auvsim.config.composer import compose_seeded
from auvsim.errors import ConfigError, first_line

__all__ = [
    "OUTPUT_FILES",
    "build_world",
    "check_planner_target",
    "plain_config",
    "prepare",
    "write_config",
]

#: The files a run writes into its directory.
OUTPUT_FILES = (
    "config.yaml", "metrics.json", "trajectory.csv", "recording.rrd",
    "plans.json", "truth.json", "map.png", "timeline.png",
)  # fmt: skip


def build_world(cfg: DictConfig):
    """The chart and the seeded truth world of a validated config; ConfigError on bad input."""
    from auvsim.world.truth import TruthWorld, build_chart

    sc = cfg.scenario
    try:
        chart = build_chart(sc)
    except MemoryError:
        raise ConfigError(
            f"scenario.chart {sc.chart!r}: the chart does not fit in memory"
        ) from None
    except Exception as exc:  # noqa: BLE001 - a user's chart file can fail in any way
        why = first_line(exc)
        if not isinstance(exc, OSError | ValueError):
            why = f"not a readable chart ({type(exc).__name__}: {why})"
        raise ConfigError(f"scenario.chart {sc.chart!r}: {why}") from None
    for name in ("start", "goal"):
        p = np.asarray(sc[name], float)
        if not bool(chart.is_free(p)):
            raise ConfigError(f"scenario.{name} {list(sc[name])} is on land or a no-go area")
    try:
        return TruthWorld.generate(sc, int(cfg.seed), env_seed=cfg.env_seed, chart=chart)
    except ValueError as exc:  # e.g. obstacles that cannot be placed in their spawn box
        raise ConfigError(f"scenario: {first_line(exc)}") from None


def prepare(overrides: list[str]):
    """Compose the config and build the world; raise ConfigError on any user error.

    Returns ``(cfg, world, run_dir)``; nothing has been written yet. The runs of a sweep
    differ only in their seeds, so the rest is composed once per process
    (:func:`auvsim.config.composer.compose_seeded`).
    """
    cfg = compose_seeded(overrides, with_hydra=True)
    check_planner_target(cfg)
    return cfg, build_world(cfg), Path(cfg.hydra.run.dir)


def check_planner_target(cfg: DictConfig) -> None:
    """A user's ``planner._target_`` must import before anything is written (ConfigError)."""
    target = OmegaConf.select(cfg, "planner._target_", default=None)
    if target:
        from auvsim.onboard.builder import load_planner_target

        try:
            load_planner_target(str(target))
        except ValueError as exc:
            raise ConfigError(str(exc)) from None


def plain_config(cfg: DictConfig) -> dict:
    """The resolved config without Hydra's own section (what ``config.yaml`` holds)."""
    keys = [k for k in cfg if k != "hydra"]
    return {
        k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k]
        for k in keys
    }


def write_config(cfg: DictConfig, run_dir: Path) -> None:
    """Write ``config.yaml`` (with ``overwrite=true``, first remove the old run's files)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    if cfg.get("overwrite", False):
        for name in OUTPUT_FILES:
            (run_dir / name).unlink(missing_ok=True)
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(plain_config(cfg)))
