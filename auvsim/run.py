"""The main job: ``python -m auvsim.run scenario=luxi`` (Hydra override syntax).

Composes and validates the configuration, generates the seeded truth world, flies the mission
(``auvsim.mission``) and writes the run directory: ``config.yaml`` (resolved),
``metrics.json``, ``trajectory.csv`` and ``recording.rrd``. A rejected configuration prints
one line and exits with status 2 before anything is written.

Examples::

    python -m auvsim.run scenario=luxi
    python -m auvsim.run scenario=open_water planner=scp seed=7 hydra.run.dir=runs/mine
    python -m auvsim.run scenario=open_water scenario.current.kind=uniform \\
        scenario.current.velocity=[0.3,0.1]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from auvsim.config import ConfigError, compose
from auvsim.current_parts import resolve_parts

__all__ = ["main", "prepare"]


def prepare(overrides: list[str]):
    """Compose the config and build the world; raise ConfigError on any user error.

    Returns ``(cfg, world, run_dir)``; nothing has been written yet.
    """
    from auvsim.world import TruthWorld, build_chart

    cfg = compose(overrides, with_hydra=True)
    run_dir = Path(cfg.hydra.run.dir)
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
        horizon_s=float(cfg.mission.max_time_s) + 100.0,
        chart=chart,
    )
    return cfg, world, run_dir


def summary_lines(cfg, world) -> list[str]:
    sc = cfg.scenario
    (x0, y0), (x1, y1) = world.chart.bounds
    lines = [
        f"scenario   {sc.name}: {sc.description}",
        f"region     {x1 - x0:g} m x {y1 - y0:g} m, chart {sc.chart or 'none (open water)'}, "
        f"water {100 * world.chart.water_fraction:.1f} %",
        f"start      ({sc.start[0]:g}, {sc.start[1]:g}) -> goal ({sc.goal[0]:g}, {sc.goal[1]:g}), "
        f"speed {sc.speed_mps:g} m/s",
        f"current    {' + '.join(resolve_parts(sc.current)) or 'none'}, "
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
    lines.append(f"planner    {cfg.planner.name}, seed {cfg.seed}")
    return lines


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


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    try:
        cfg, world, run_dir = prepare(argv)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        from auvsim import mission
    except ImportError:  # the mission loop is not built yet: summary only
        mission = None
    if not cfg.quiet:
        print("\n".join(summary_lines(cfg, world)))
    write_config(cfg, run_dir)
    if mission is None:
        print(f"wrote {run_dir / 'config.yaml'}")
        return 0
    return mission.run_and_report(cfg, world, run_dir)


if __name__ == "__main__":
    sys.exit(main())
