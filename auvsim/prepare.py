"""Run preparation: the composed config and its truth world, and the run's ``config.yaml``.

Shared by the CLI (:mod:`auvsim.run`) and the experiments' entry point
(:func:`auvsim.mission.run_from_overrides`), so neither imports the other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from auvsim.config import ConfigError, compose

__all__ = ["plain_config", "prepare", "write_config"]


def prepare(overrides: list[str]):
    """Compose the config and build the world; raise ConfigError on any user error.

    Returns ``(cfg, world, run_dir)``; nothing has been written yet.
    """
    from auvsim.world import TruthWorld, build_chart

    cfg = compose(overrides, with_hydra=True)
    run_dir = Path(cfg.hydra.run.dir)
    target = OmegaConf.select(cfg, "planner._target_", default=None)
    if target:  # a user's planner must import before anything is written
        from auvsim.onboard import load_planner_target

        try:
            load_planner_target(str(target))
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    sc = cfg.scenario
    try:
        chart = build_chart(sc)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"scenario.chart {sc.chart!r}: {str(exc).splitlines()[0]}") from None
    for name in ("start", "goal"):
        p = np.asarray(sc[name], float)
        if not bool(chart.is_free(p)):
            raise ConfigError(f"scenario.{name} {list(sc[name])} is on land or a no-go area")
    world = TruthWorld.generate(
        sc,
        int(cfg.seed),
        env_seed=cfg.env_seed,
        chart=chart,
    )
    return cfg, world, run_dir


def plain_config(cfg) -> dict:
    """The resolved config without Hydra's own section (what ``config.yaml`` holds)."""
    keys = [k for k in cfg if k != "hydra"]
    return {
        k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k]
        for k in keys
    }


def write_config(cfg, run_dir: Path) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(plain_config(cfg)))
