"""A hand-made run directory whose every figure layer is known in closed form.

The dynamic_obstacles scenario's configuration (a 500 m square, one static zone (300, 180)
r 40 m) with: a straight flight from (50, 50) east at 1 m/s for 300 s with a constant 0.2 m/s
following current (so the speed over ground is 1.2 m/s), one obstacle of radius 5 m resting at
(200, 60) (clearance on the row at x: hypot(x - 200, 10) - 5), one vortex drifting north at
0.1 m/s, three plans (departure, a trigger re-plan, a kept rest) with known tracks and CPU,
and one emergency manoeuvre.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from auvsim.config.prepare import plain_config
from auvsim.config.schema import compose
from auvsim.mission.outputs import TRAJECTORY_COLUMNS

N_ROWS = 3001  # 300 s at 10 Hz
OBSTACLE_XY = (200.0, 60.0)
OBSTACLE_R = 5.0
PLAN_TIMES = (0.0, 100.0, 200.0)
PLAN_CPU = (0.25, 0.5, 0.125)
PLAN_EXPECTED = (330.0, 220.0, 100.0)
TRIGGERS = ("departure", "trigger", "trigger:kept")
ARRIVAL_S = 300.0
#: Plan 0's obstacle track: position and covariance at the plan time.
TRACK_XY = (201.0, 59.0)
TRACK_COV = ((9.0, 2.0), (2.0, 4.0))


def _plan(k: int) -> dict:
    t = PLAN_TIMES[k]
    x0 = 50.0 + t
    path = np.column_stack((np.linspace(x0, 450.0, 11), np.linspace(50.0, 400.0, 11)))
    return {
        "index": k,
        "t_s": t,
        "start_xy": [x0, 50.0],
        "trigger": TRIGGERS[k],
        "feasible": True,
        "expected_time_s": PLAN_EXPECTED[k],
        "cpu_s": PLAN_CPU[k],
        "path": path.tolist(),
        "forecast": {
            "kind": "kalman",
            "vortex_tracks": [
                {
                    "id": 0,
                    "confirmed": True,
                    "x": [250.0, 300.0 + 0.1 * t, 0.0, 0.1, 200.0, 50.0],
                    "position_cov": [[25.0, 0.0], [0.0, 16.0]],
                }
            ],  # fmt: skip
            "obstacle_tracks": [
                {
                    "id": 3,
                    "confirmed": True,
                    "x": [*TRACK_XY, 0.0, 0.0],
                    "position_cov": [list(r) for r in TRACK_COV],
                }
            ],  # fmt: skip
            "no_fly_xy": [list(TRACK_XY)],
            "no_fly_radius_m": [12.0],
        },
    }


def write_run_dir(run_dir: Path) -> Path:
    """Write the hand-made run into ``run_dir`` (created) -> ``run_dir``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    cfg = compose(["scenario=dynamic_obstacles", "planner=fcp", "seed=0"])
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(plain_config(cfg)))
    t = np.linspace(0.0, ARRIVAL_S, N_ROWS)
    cols = dict.fromkeys(TRAJECTORY_COLUMNS, np.zeros(N_ROWS))
    cols.update(t_s=t, x=50.0 + 1.2 * t, y=np.full(N_ROWS, 50.0), u=np.ones(N_ROWS),
                vg_x=np.full(N_ROWS, 1.2), current_x=np.full(N_ROWS, 0.2))  # fmt: skip
    rows = np.column_stack([cols[c] for c in TRAJECTORY_COLUMNS])
    np.savetxt(run_dir / "trajectory.csv", rows, delimiter=",", fmt="%.6f",
               header=",".join(TRAJECTORY_COLUMNS), comments="")  # fmt: skip
    metrics = {
        "scenario": "dynamic_obstacles", "planner": "fcp", "seed": 0, "reached_goal": True,
        "failure": None, "expected_time_s": 300.0, "execution_time_s": 330.0,
        "sim_time_s": ARRIVAL_S, "replans": 2, "emergency_maneuvers": 1,
    }  # fmt: skip
    (run_dir / "metrics.json").write_text(json.dumps(metrics))
    emergency = {"t_s": 120.0, "xy": [194.0, 50.0], "obstacle": 0,
                 "path": [[194.0, 50.0], [214.0, 40.0], [234.0, 30.0]]}  # fmt: skip
    record = {"plans": [_plan(k) for k in range(3)], "emergencies": [emergency]}
    (run_dir / "plans.json").write_text(json.dumps(record))
    times = np.arange(0.0, ARRIVAL_S + 1.0, 2.0)
    vort = np.zeros((len(times), 1, 6))
    vort[:, 0] = [250.0, 300.0, 0.0, 0.1, 200.0, 50.0]
    vort[:, 0, 1] += 0.1 * times
    obst = np.zeros((len(times), 1, 4))
    obst[:, 0, :2] = OBSTACLE_XY
    xs = np.arange(12) * 500.0 / 12 + 500.0 / 24
    truth = {
        "times_s": times.tolist(),
        "vortices": vort.tolist(),
        "obstacles": obst.tolist(),
        "obstacle_radii_m": [OBSTACLE_R],
        "current_at_departure": {
            "t_s": 0.0, "x_m": xs.tolist(), "y_m": xs.tolist(),
            "u_mps": np.full((12, 12), 0.2).tolist(),
            "v_mps": (np.zeros((12, 12)) + 0.01 * np.arange(12)[None, :]).tolist(),
        },
    }  # fmt: skip
    (run_dir / "truth.json").write_text(json.dumps(truth))
    return run_dir
