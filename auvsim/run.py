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

from auvsim.config import ConfigError
from auvsim.prepare import prepare, write_config

__all__ = ["main", "prepare"]


def summary_lines(cfg, world) -> list[str]:
    sc = cfg.scenario
    (x0, y0), (x1, y1) = world.chart.bounds
    lines = [
        f"scenario   {sc.name}: {sc.description}",
        f"region     {x1 - x0:g} m x {y1 - y0:g} m, chart {sc.chart or 'none (open water)'}, "
        f"water {100 * world.chart.water_fraction:.1f} %",
        f"start      ({sc.start[0]:g}, {sc.start[1]:g}) -> goal ({sc.goal[0]:g}, {sc.goal[1]:g}), "
        f"speed {sc.speed_mps:g} m/s",
        f"current    {sc.current.kind}, {world.n_vortices} vortices",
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
    from auvsim.mission import run_and_report

    if not cfg.quiet:
        print("\n".join(summary_lines(cfg, world)))
    write_config(cfg, run_dir)
    return run_and_report(cfg, world, run_dir)


if __name__ == "__main__":
    sys.exit(main())
