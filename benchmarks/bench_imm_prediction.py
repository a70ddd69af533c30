"""Prediction error and consistency of the obstacle tracks, CV vs IMM (issue 24).

On ``manoeuvring_obstacles`` (boats switching between straight runs and coordinated turns),
a fixed sonar at the region's centre (the scenario's sonar: 650 m, Pd 0.9, σ 1 m, clutter)
scans every 2 s and both trackers, the CV (the paper's) and the IMM (CV + CT on filterpy),
track the same scans. At each of ``T0_S`` the confirmed track nearest to each boat (within
10 m) is predicted ``HORIZONS_S`` ahead (``planner.forecast.providers.predict_tracks``: exact
CV, or the IMM's mixture) and compared with the truth at that time:

* RMSE of the predicted position [m];
* mean NEES ``eᵀ P⁻¹ e`` of the position error (2 dof), with the two-sided 95 % chi-square
  band of the mean of N samples, ``[χ²(0.025; 2N)/N, χ²(0.975; 2N)/N]``. The prediction
  times are 600 s apart (longer than the chain's mean cycle of 250 s), so the samples of one
  boat are nearly independent.

    python benchmarks/bench_imm_prediction.py [n_seeds] [first_seed] [turn_rate_q]

Worlds 0-19 are the reported ones; worlds 100-119 (``20 100``) are the calibration worlds on
which ``planner.tracking.imm.DEFAULT_TURN_RATE_Q`` was chosen (``20 100 1e-3`` etc.: the
IMM with ``tracker.imm_turn_rate_q`` set to another value).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

HORIZONS_S = (50.0, 100.0, 200.0, 500.0)
T0_S = (300.0, 900.0, 1500.0)
SCAN_S = 2.0


def cpu_probe_s() -> float:
    """A fixed pure-Python loop: its time tells a loaded machine from a slow run."""
    t0 = time.perf_counter()
    acc = 0
    for i in range(2_000_000):
        acc += i % 7
    return time.perf_counter() - t0


def _trackers(cfg, clutter_density: float):
    from auvsim.onboard.builder import imm_settings
    from planner.tracking.imm import IMMObstacleTracker
    from planner.tracking.tracks import ObstacleTracker, TrackerSettings

    obs = cfg.scenario.obstacles
    son = cfg.scenario.sensors.sonar
    s = TrackerSettings(
        q=float(obs.q),
        measurement_std=(float(son.sigma_m),) * 2,
        p_detect=float(son.p_detect),
        clutter_density=clutter_density,
    )
    return {"cv": ObstacleTracker(s), "imm": IMMObstacleTracker(s, imm_settings(cfg))}


def run_seed(
    seed: int, turn_rate_q: float | None = None
) -> dict[str, list[tuple[float, float, float]]]:
    """(horizon, squared error, NEES) samples of one world, per tracker."""
    from auvsim.config.schema import compose
    from auvsim.onboard.sensors import Sonar, SonarSettings
    from auvsim.world.truth import RandomStreams, TruthWorld
    from planner.forecast.providers import predict_tracks

    overrides = ["scenario=manoeuvring_obstacles", f"seed={seed}"]
    if turn_rate_q is not None:
        overrides.append(f"tracker.imm_turn_rate_q={turn_rate_q}")
    cfg = compose(overrides)
    world = TruthWorld.generate(cfg.scenario, seed)
    son = cfg.scenario.sensors.sonar
    keys = ("range_m", "p_detect", "sigma_m", "clutter_rate")
    settings = SonarSettings(**{k: float(son[k]) for k in keys})
    sonar = Sonar(settings, RandomStreams(seed).generator("sonar"))
    centre = np.asarray(cfg.scenario.region, float) / 2.0
    trackers = _trackers(cfg, settings.clutter_density)
    out: dict[str, list[tuple[float, float, float]]] = {k: [] for k in trackers}
    t_end = max(T0_S) + 1.0
    for t in np.arange(SCAN_S, t_end, SCAN_S):
        z = sonar.scan(centre, 0.0, world.obstacle_states(float(t))[:, :2])
        for trk in trackers.values():
            trk.step(float(t), z)
        if float(t) not in T0_S:
            continue
        truth_now = world.obstacle_states(float(t))
        for name, trk in trackers.items():
            tracks = trk.tracks
            if not tracks:
                continue
            pos = np.array([tr.position for tr in tracks])
            for k in range(truth_now.shape[0]):
                d = np.hypot(*(pos - truth_now[k, :2]).T)
                if d.min() > 10.0:
                    continue
                tr = tracks[int(np.argmin(d))]
                for h in HORIZONS_S:
                    x, P = predict_tracks([tr], float(t) + h)
                    e = world.obstacle_states(float(t) + h)[k, :2] - x[0, :2]
                    nees = float(e @ np.linalg.solve(P[0, :2, :2], e))
                    out[name].append((h, float(e @ e), nees))
    return out


def summarise(samples: dict[str, list[tuple[float, float, float]]]) -> dict:
    from scipy.stats import chi2

    table: dict = {}
    for name, rows in samples.items():
        arr = np.array(rows)
        for h in HORIZONS_S:
            sel = arr[arr[:, 0] == h]
            n = len(sel)
            lo, hi = chi2.ppf([0.025, 0.975], 2 * n) / n
            nees = float(sel[:, 2].mean())
            table.setdefault(f"{int(h)}s", {})[name] = {
                "rmse_m": round(float(np.sqrt(sel[:, 1].mean())), 2),
                "nees": round(nees, 2),
                "nees_band": [round(float(lo), 2), round(float(hi), 2)],
                "nees_inside_band": bool(lo <= nees <= hi),
                "nees_median": round(float(np.median(sel[:, 2])), 2),
                "nees_max": round(float(sel[:, 2].max()), 1),
                "nees_over_20": int((sel[:, 2] > 20.0).sum()),
                "samples": n,
            }
    return table


def main() -> None:
    n_seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    first_seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    turn_rate_q = float(sys.argv[3]) if len(sys.argv) > 3 else None
    probe0 = cpu_probe_s()
    t0 = time.perf_counter()
    samples: dict[str, list] = {"cv": [], "imm": []}
    for seed in range(first_seed, first_seed + n_seeds):
        for name, rows in run_seed(seed, turn_rate_q).items():
            samples[name].extend(rows)
    wall = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "scenario": "manoeuvring_obstacles",
                "seeds": [first_seed, first_seed + n_seeds - 1],
                "imm_turn_rate_q": turn_rate_q,
                "predictions": summarise(samples),
                "wall_s": round(wall, 1),
                "cpu_probe_s": [round(probe0, 3), round(cpu_probe_s(), 3)],
            }
        )
    )


if __name__ == "__main__":
    main()
