"""The files of a long-range run (issue 27): config, metrics, trajectory and its map figure.

``python -m auvsim.run scenario=med_eddies seed=D planner=fcp`` writes into its run
directory ``config.yaml``, ``metrics.json`` (the main loop's keys plus those of
:mod:`auvsim.mission.long_range`), ``trajectory.csv`` (t [s], x, y [m] on the tangent
plane, lon, lat [deg]) and ``map.png``: the flown track and the departure plan on the ADT map
of the departure day, with the geostrophic current as arrows.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["draw_map", "run_from_overrides", "run_long_range_cli", "write_long_range_files"]


def draw_map(world, flight, metrics: dict, path: Path) -> None:
    """The track (and the departure plan) on the departure day's ADT and current."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps, k = world.maps, world.local(world.departure_day)
    km = 1e-3
    fig, ax = plt.subplots(figsize=(8, 6), dpi=110)
    mesh = ax.pcolormesh(maps.x_m * km, maps.y_m * km, maps.adt[k], cmap="RdBu_r", shading="auto")
    fig.colorbar(mesh, ax=ax, label="ADT [m]")
    step = 2
    ax.quiver(
        maps.x_m[::step] * km, maps.y_m[::step] * km, maps.u[k][::step, ::step],
        maps.v[k][::step, ::step], scale=8.0, width=0.002, color="0.2",
    )  # fmt: skip
    w, h = world.region
    ax.plot([0, w * km, w * km, 0, 0], [0, 0, h * km, h * km, 0], "k--", lw=0.8)
    if flight.paths:
        ax.plot(flight.paths[0][:, 0] * km, flight.paths[0][:, 1] * km, "c-", lw=1, label="plan")
    xy = np.asarray(flight.xy)
    ax.plot(xy[:, 0] * km, xy[:, 1] * km, "k-", lw=1.8, label="flown")
    ax.plot(*world.start_xy * km, "go", ms=7, label="start")
    ax.plot(*world.goal_xy * km, "r*", ms=11, label="goal")
    ax.set_xlabel("x east [km]")
    ax.set_ylabel("y north [km]")
    ax.set_aspect("equal")
    took = metrics["sim_time_s"] / 86400.0
    ax.set_title(
        f"{metrics['planner']} departing {metrics['departure_date']} at "
        f"{metrics['speed_mps']:g} m/s, route {metrics.get('route', 0)}: {took:.2f} days"
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_long_range_files(run_dir: Path, metrics: dict, flight, world) -> None:
    """metrics.json, trajectory.csv and map.png of one run."""
    from auvsim.mission.outputs import atomic_write
    from planner.currents.altimetry import tangent_plane_to_lonlat

    xy = np.asarray(flight.xy)
    lonlat = tangent_plane_to_lonlat(xy, world.maps.origin_lonlat)
    buf = io.StringIO()
    out = csv.writer(buf)
    out.writerow(["t_s", "x_m", "y_m", "lon_deg", "lat_deg"])
    for t, p, q in zip(flight.t, xy, lonlat, strict=True):
        out.writerow([f"{t:.1f}", f"{p[0]:.1f}", f"{p[1]:.1f}", f"{q[0]:.5f}", f"{q[1]:.5f}"])
    atomic_write(run_dir / "trajectory.csv", buf.getvalue())
    clean = {k: v for k, v in metrics.items() if not k.startswith("_")}
    clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
             for k, v in clean.items()}  # fmt: skip
    atomic_write(run_dir / "metrics.json", json.dumps(clean, indent=2, default=float) + "\n")
    draw_map(world, flight, metrics, run_dir / "map.png")


def run_long_range_cli(cfg, run_dir: Path) -> int:
    """The CLI's long-range run: bad input -> exit 2 with one line; else fly and write."""
    from auvsim.config.prepare import write_config
    from auvsim.mission.long_range import build_med_world, run_long_range

    try:
        world = build_med_world(cfg)
    except (ValueError, OSError) as exc:
        print(f"error: scenario.long_range: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    try:
        write_config(cfg, run_dir)
    except OSError as exc:
        print(f"error: cannot write the run directory {run_dir}: {exc.strerror}", file=sys.stderr)
        return 2
    metrics = run_long_range(cfg, world)
    write_long_range_files(run_dir, metrics, metrics["_flight"], world)
    if cfg.quiet:
        print(run_dir)
        return 0
    reached = "yes" if metrics["reached_goal"] else f"no ({metrics['failure']})"
    print(f"reached goal    {reached}")
    print(f"expected time   {metrics['expected_time_s'] / 3600:.2f} h (departure plan)")
    print(f"flown time      {metrics['sim_time_s'] / 3600:.2f} h")
    print(f"energy          {metrics['energy_j'] / 1e6:.2f} MJ")
    print(f"re-plans        {metrics['replans']} (one per new daily map)")
    print(f"planning CPU    {metrics['planning_cpu_s']:.1f} s")
    print(f"run directory: {run_dir}")
    for name in ("config.yaml", "metrics.json", "trajectory.csv", "map.png"):
        print(f"  {name}")
    return 0


def run_from_overrides(overrides: list[str], run_dir: Path | None = None) -> dict:
    """One long-range mission from override strings (the experiments' run function
    ``run_fn=long_range``) -> its metrics; with ``run_dir`` its files too."""
    from auvsim.config.composer import compose_seeded
    from auvsim.config.prepare import write_config
    from auvsim.mission.long_range import build_med_world, run_long_range

    # A sweep's runs differ in their seeds: the rest is composed once per process (0.45 s
    # a run otherwise, a tenth of a warm 1 m/s mission).
    cfg = compose_seeded(list(overrides), with_hydra=False)
    world = build_med_world(cfg)
    metrics = run_long_range(cfg, world)
    flight = metrics.pop("_flight")
    if run_dir is not None:
        write_config(cfg, Path(run_dir))
        write_long_range_files(Path(run_dir), metrics, flight, world)
    return metrics
