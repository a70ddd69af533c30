"""A run directory read back for its figures: what was planned, flown and really there.

:func:`load_run` reads ``config.yaml``, ``metrics.json``, ``trajectory.csv``, ``plans.json``
and ``truth.json`` (written by :mod:`auvsim.mission.plan_record`) into a :class:`RunData`, and
derives what the figures plot: speed over ground, the clearance to the nearest obstacle on
every trajectory row, the chart (rebuilt from the configuration: the shipped Luxi raster loads
in milliseconds) and the layers drawn apart from the land (cage polygons, static zones).

Units: SI, ENU frame (x east, y north) [m], times from departure [s].
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

if TYPE_CHECKING:  # omegaconf loads only with a run (load_run)
    from omegaconf import DictConfig

__all__ = ["REQUIRED_FILES", "RunData", "RunFilesError", "load_run", "nearest_clearance"]

#: The files a run directory must hold for its figures.
REQUIRED_FILES = ("config.yaml", "metrics.json", "trajectory.csv", "plans.json", "truth.json")


class RunFilesError(ValueError):
    """The run directory lacks a file the figures need, or one cannot be read."""


@dataclass
class RunData:
    """One run as the figures see it (see the module docstring).

    Attributes:
        run_dir: the directory read.
        cfg: the resolved configuration (``config.yaml``, an OmegaConf DictConfig).
        metrics: ``metrics.json``.
        traj: the ``trajectory.csv`` columns by name, each (n,) (10 Hz rows).
        plans: ``plans.json``'s plans (departure first), emergencies its manoeuvres.
        truth: ``truth.json`` as arrays: ``times_s`` (T,), ``vortices`` (T, V, 6),
            ``obstacles`` (T, K, 4), ``obstacle_radii_m`` (K,), ``current_at_departure``.
    """

    run_dir: Path
    cfg: DictConfig
    metrics: dict
    traj: dict[str, np.ndarray]
    plans: list[dict]
    emergencies: list[dict]
    truth: dict
    _chart: object = field(default=None, repr=False)

    @property
    def start(self) -> np.ndarray:
        return np.asarray(self.cfg.scenario.start, float)

    @property
    def goal(self) -> np.ndarray:
        return np.asarray(self.cfg.scenario.goal, float)

    @property
    def label(self) -> str:
        """``"luxi fcp seed 0"``."""
        m = self.metrics
        return f"{m['scenario']} {m['planner']} seed {m['seed']}"

    @property
    def speed_over_ground(self) -> np.ndarray:
        """|V_g| on every trajectory row (n,) [m/s]."""
        return np.hypot(self.traj["vg_x"], self.traj["vg_y"])

    @property
    def chart(self):
        """The run's truth chart (land, cages and static zones as no-go cells), rebuilt from
        the configuration once."""
        if self._chart is None:
            from auvsim.world.truth import build_chart

            self._chart = build_chart(self.cfg.scenario)
        return self._chart

    def cage_polygons(self) -> list[np.ndarray]:
        """The luxi chart's cage outlines (n, 2) [m] in the local frame; none elsewhere."""
        if str(self.cfg.scenario.chart or "").strip().lower() != "luxi":
            return []
        from auvsim.world.charts import LUXI_CAGES_FILE, LUXI_ORIGIN_LONLAT
        from planner.chart.files import read_geojson_polygons
        from planner.chart.lonlat import lonlat_to_local

        return [
            lonlat_to_local(outer, LUXI_ORIGIN_LONLAT)
            for outer, _ in read_geojson_polygons(LUXI_CAGES_FILE)
        ]

    def static_zones(self) -> np.ndarray:
        """(Z, 3) static no-fly zones ``[x, y, radius]`` [m]."""
        zones = list(self.cfg.scenario.static_zones or [])
        return np.array([[z.x, z.y, z.radius] for z in zones], float).reshape(-1, 3)

    def obstacle_clearance(self) -> np.ndarray:
        """(n,) clearance [m] to the nearest true obstacle surface on every trajectory row
        (inf without obstacles); see :func:`nearest_clearance`."""
        t = self.truth
        return nearest_clearance(
            self.traj["t_s"], self.traj["x"], self.traj["y"],
            t["times_s"], t["obstacles"], t["obstacle_radii_m"],
        )  # fmt: skip

    @property
    def arrival_s(self) -> float:
        """Simulated time [s] of the end of the run (the arrival, when it arrived)."""
        return float(self.metrics["sim_time_s"])


def nearest_clearance(t_s, x, y, times_s, obstacles, radii) -> np.ndarray:
    """min over obstacles k of (|p(t) - c_k(t)| - r_k) at each row (n,) [m].

    ``obstacles`` (T, K, 4) are sampled at ``times_s`` (T,); their centres are interpolated
    linearly to the rows' times ``t_s`` (n,). Without obstacles every clearance is inf.
    """
    t_s = np.asarray(t_s, float)
    obstacles = np.asarray(obstacles, float).reshape(len(times_s), -1, 4)
    if obstacles.shape[1] == 0 or t_s.size == 0:
        return np.full(t_s.shape, np.inf)
    cx = np.stack([np.interp(t_s, times_s, obstacles[:, k, 0]) for k in range(obstacles.shape[1])])
    cy = np.stack([np.interp(t_s, times_s, obstacles[:, k, 1]) for k in range(obstacles.shape[1])])
    d = np.hypot(cx - np.asarray(x)[None], cy - np.asarray(y)[None]) - np.asarray(radii)[:, None]
    return d.min(axis=0)


def _read_trajectory(path: Path) -> dict[str, np.ndarray]:
    """The columns of ``trajectory.csv`` by name (a run stopped before its first row: empty)."""
    lines = path.read_text().splitlines()
    names = lines[0].strip().split(",") if lines else []
    if len(lines) < 2:
        return {n: np.zeros(0) for n in names}
    rows = np.loadtxt(lines[1:], delimiter=",", ndmin=2).reshape(-1, len(names))
    return {n: rows[:, i] for i, n in enumerate(names)}


def _as_arrays(truth: dict) -> dict:
    out = dict(truth)
    n = len(truth["times_s"])
    out["times_s"] = np.asarray(truth["times_s"], float)
    out["vortices"] = np.asarray(truth["vortices"], float).reshape(n, -1, 6)
    out["obstacles"] = np.asarray(truth["obstacles"], float).reshape(n, -1, 4)
    out["obstacle_radii_m"] = np.asarray(truth["obstacle_radii_m"], float).reshape(-1)
    return out


def load_run(run_dir: str | Path) -> RunData:
    """Read a run directory (see the module docstring).

    Raises:
        RunFilesError: a file is missing or unreadable (one line naming it).
    """
    from omegaconf import DictConfig, OmegaConf

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFilesError(f"{run_dir} is not a run directory")
    missing = [n for n in REQUIRED_FILES if not (run_dir / n).is_file()]
    if missing:
        raise RunFilesError(
            f"{run_dir} lacks {', '.join(missing)}: the figures need a run directory written "
            f"by python -m auvsim.run ({', '.join(REQUIRED_FILES)})"
        )
    name = ""
    try:
        name = "config.yaml"
        cfg = cast(DictConfig, OmegaConf.load(run_dir / name))  # auvsim.run writes a mapping
        name = "metrics.json"
        metrics = json.loads((run_dir / name).read_text())
        name = "plans.json"
        record = json.loads((run_dir / name).read_text())
        name = "truth.json"
        truth = _as_arrays(json.loads((run_dir / name).read_text()))
        name = "trajectory.csv"
        traj = _read_trajectory(run_dir / name)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        msg = " ".join(str(exc).split())[:200]
        raise RunFilesError(f"cannot read {run_dir / name}: {type(exc).__name__}: {msg}") from None
    return RunData(
        run_dir, cfg, metrics, traj, record["plans"], record.get("emergencies", []), truth
    )
