"""What a mission leaves behind: metrics, files, the recording and the summary table.

* :func:`mission_metrics`: the ``metrics.json`` record of a run the loop ended, through the one
  builder of every ending (:mod:`auvsim.mission.metrics`; definitions in
  :mod:`auvsim.mission.loop`; a run stopped early gets
  :func:`auvsim.mission.safeguards.record_stop`'s);
* :func:`write_trajectory_csv`, :func:`write_metrics`: the run directory's files, each
  written to a temporary file, flushed to disk and renamed, so an interrupted run never
  leaves half a file;
* :class:`RecordingTap`: the mission's calls into the Rerun recorder (no-ops without one),
  with the wall time they cost;
* :func:`summary_table`: the CLI's closing table.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from auvsim.mission.metrics import finite_or_none, metrics_record
from auvsim.mission.write_faults import writing
from auvsim.vehicle.trajectory import Trajectory

__all__ = [
    "TRAJECTORY_COLUMNS",
    "RecordingTap",
    "atomic_write",
    "current_at_instant",
    "ending_of",
    "finite_or_none",
    "mission_metrics",
    "summary_table",
    "write_metrics",
    "write_trajectory_csv",
]

RECORD_WORLD_S = 5  # the recording logs truth and estimates every 5 s ...
RECORD_CURRENT_S = 50  # ... and the true current field every 50 s (one map interval)
TRAJECTORY_COLUMNS = (
    "t_s",
    "x",
    "y",
    "psi",
    "u",
    "v",
    "r",
    "vg_x",
    "vg_y",
    "current_x",
    "current_y",
    "cross_track_m",
    "energy_j",
    "rpm",
    "rudder_rad",
)


# ---------------------------------------------------------------------- metrics
def ending_of(failure: str | None) -> str:
    """The :data:`auvsim.mission.metrics.ENDINGS` entry of a run the loop itself ended."""
    if failure is None:
        return "finished"
    if failure.startswith("stalled"):
        return "stalled"
    if failure.startswith("divergence"):
        return "diverged"
    return "failed"


def mission_metrics(
    cfg,
    *,
    plans: Sequence,
    trajectory: Trajectory | None,
    threats,
    energy_j: float,
    reached: bool,
    arrival_t_s: float,
    end_t_s: float,
    failure: str | None,
    wall_s: float,
) -> dict:
    """The ``metrics.json`` record of a run the mission loop ended (goal or a failure it
    detected): :func:`auvsim.mission.metrics.metrics_record` of the loop's parts.

    Args:
        plans: the mission's ``PlanLog`` entries, departure first.
        trajectory: every 10 Hz row flown, or None.
        threats: the mission's :class:`~auvsim.mission.threats.ThreatMonitor`.
        reached, arrival_t_s: whether and when [s] the goal radius was reached.
        end_t_s: the vehicle's clock at the end [s] (the sim time of a run that did not
            arrive).
    """
    return metrics_record(
        cfg,
        ending=ending_of(failure),
        plans=plans,
        trajectory=trajectory,
        threats=threats,
        energy_j=energy_j,
        end_t_s=end_t_s,
        failure=failure,
        arrival_t_s=arrival_t_s if reached else None,
        wall_s=wall_s,
    )


# ---------------------------------------------------------------------- files
def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a flushed temporary file and a rename.

    Raises:
        WriteFault: the disk is full, the directory read-only or gone, ...; the temporary
            file is removed and ``path`` is as it was.
    """
    tmp = path.with_suffix(path.suffix + ".tmp")
    with writing(path, tmp):
        with open(tmp, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)


def write_metrics(metrics: dict, path: Path) -> None:
    atomic_write(path, json.dumps(metrics, indent=2) + "\n")


def write_trajectory_csv(traj: Trajectory | None, path: Path) -> None:
    """The 10 Hz rows of the flight, one column per :data:`TRAJECTORY_COLUMNS` entry."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(TRAJECTORY_COLUMNS)
    if traj is not None:
        cols = [
            traj.t_s,
            traj.x,
            traj.y,
            traj.psi,
            traj.u,
            traj.v,
            traj.r,
            traj.vg[:, 0],
            traj.vg[:, 1],
            traj.current[:, 0],
            traj.current[:, 1],
            traj.cross_track_m,
            traj.energy_j,
            traj.rpm,
            traj.rudder_rad,
        ]
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.6f}" for v in row])
    atomic_write(path, buf.getvalue())


def summary_table(m: dict) -> str:
    """The metrics as the CLI prints them at the end of a run."""

    def f(x, fmt="{:.1f}"):
        return "-" if x is None else fmt.format(x)

    rows = [
        ("reached goal", "yes" if m["reached_goal"] else f"no ({m['failure']})"),
        ("expected time", f(m["expected_time_s"]) + " s"),
        ("executed time", f(m["execution_time_s"]) + f" s (penalty {m['penalty_time_s']:.0f} s)"),
        ("energy", f(m["energy_j"] / 1000.0, "{:.2f}") + " kJ"),
        ("path length", f(m["path_length_m"]) + " m"),
        ("re-plans", str(m["replans"])),
        ("manoeuvres", f"{m['emergency_maneuvers']} (collisions {m['collisions']})"),
        ("planning CPU", f(m["planning_cpu_s"], "{:.2f}") + " s"),
        ("wall time", f(m["wall_s"], "{:.1f}") + " s"),
        ("compile", f(m.get("compile_s"), "{:.1f}") + " s (numba, before the mission)"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


# ---------------------------------------------------------------------- recording
def current_at_instant(field, t_s: float):
    """A field equal to ``field`` at the instant ``t_s``, without its time history.

    The recorder draws a field at one time only, but the truth's vortices carry their whole
    sampled track (on luxi 0.8 MB, pickled to the recorder's child 16 times a mission): a
    :class:`planner.currents.fields.MovingVortexField` becomes a single sample of its states at
    ``t_s`` (at ``t_s`` the same velocities to the bit: the drift term is multiplied by
    zero), a :class:`planner.currents.fields.SumCurrent` is rebuilt part by part, and any other
    field is returned as it is.
    """
    from planner.currents.fields import MovingVortexField, SumCurrent

    if isinstance(field, MovingVortexField) and field.times_s.shape[0] > 1:
        return MovingVortexField(np.array([float(t_s)]), field.states_at(float(t_s))[None])
    if isinstance(field, SumCurrent):
        return SumCurrent(tuple(current_at_instant(f, t_s) for f in field.fields))
    return field


class RecordingTap:
    """The mission's view of the Rerun recorder: every call a no-op without a recorder.

    ``timing["recording"]`` accumulates the wall time [s] spent in the recorder.
    """

    def __init__(self, recorder, timing: dict[str, float]) -> None:
        self.recorder = recorder
        self.timing = timing

    def _add(self, t0: float) -> None:
        self.timing["recording"] += time.perf_counter() - t0

    def setup(self, chart, start, goal) -> None:
        if self.recorder is not None:
            t0 = time.perf_counter()
            self.recorder.log_setup(chart, start, goal)
            self._add(t0)

    def tick(self, t_s: float, traj: Trajectory, world, onboard, forecast) -> None:
        """The rows just flown; the world and the estimates every RECORD_WORLD_S."""
        if self.recorder is None:
            return
        if round(t_s) % RECORD_WORLD_S == 0:
            self.world(t_s, world, onboard, forecast, round(t_s) % RECORD_CURRENT_S == 0)
        if len(traj.t_s):
            t0 = time.perf_counter()
            speed = np.hypot(traj.vg[:, 0], traj.vg[:, 1])
            self.recorder.log_vehicle(
                traj.t_s,
                np.stack((traj.x, traj.y), -1),
                traj.psi,
                speed,
                traj.cross_track_m,
                traj.energy_j,
            )
            self._add(t0)

    def world(self, t_s: float, world, onboard, forecast, with_current: bool) -> None:
        """Truth and estimates: vortices, obstacles, tracks, the forecast's no-fly disks."""
        rec = self.recorder
        if rec is None:
            return
        t0 = time.perf_counter()
        if with_current:
            rec.log_current(t_s, current_at_instant(world.current, t_s), world.chart.bounds)
        vt = onboard.vortex_tracker.tracks
        rec.log_vortices(
            t_s,
            world.vortex_states(t_s),
            np.array([tr.position for tr in vt]).reshape(-1, 2),
            np.array([tr.position_cov for tr in vt]).reshape(-1, 2, 2),
        )
        ot = onboard.obstacle_tracker.tracks
        if forecast is not None:
            centres, radii = forecast.no_fly_at(t_s)
        else:
            centres, radii = np.zeros((0, 2)), np.zeros(0)
        rec.log_obstacles(
            t_s,
            world.obstacle_states(t_s),
            world.obstacle_radii,
            np.array([tr.id for tr in ot], dtype=int),
            np.array([tr.position for tr in ot]).reshape(-1, 2),
            np.array([tr.position_cov for tr in ot]).reshape(-1, 2, 2),
            centres,
            radii,
        )
        self._add(t0)

    def plan(
        self,
        t_s,
        index,
        path,
        trigger,
        expected,
        forecast,
        bounds,
        cpu_s,
        vortex_tracks=None,
        obstacle_tracks=None,
        truth_obstacle_xy=None,
    ) -> None:
        """One plan and its forecast; the tracks draw the forecast's predicted positions
        with 2-sigma circles, and the true obstacle positions (K, 2) name the tracks."""
        if self.recorder is None:
            return
        t0 = time.perf_counter()
        self.recorder.log_plan(t_s, index, path, trigger, expected)
        self.recorder.log_forecast(
            index,
            forecast,
            bounds,
            vortex_tracks=vortex_tracks,
            obstacle_tracks=obstacle_tracks,
            truth_obstacle_xy=truth_obstacle_xy,
        )
        self.recorder.log_planning_time(t_s, cpu_s)
        self._add(t0)

    def event(self, t_s: float, text: str, level: str) -> None:
        if self.recorder is not None:
            self.recorder.log_event(t_s, text, level)
