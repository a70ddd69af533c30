"""Benchmark of the tracking chain: time per tracker scan and per 30-map forecast series.

Scenario: 5 CV obstacles inside a 300 m sonar disk, Pd 0.9, 10 clutter points per scan,
2 s scans; after a 50-scan warm-up the tracker is timed over 200 scans. The forecast
series is 30 maps (T_s = 50 s) of the 5 confirmed obstacle tracks plus 4 vortex tracks,
exact no-fly radius. The single-scan association (pmht_window = 1) is timed side by side
in the same run, as the ratio ``scan_ms / scan_ms_window1``. ``scan_ms`` runs the EM compiled
(:mod:`planner.tracking.pmht_kernel`); ``scan_ms_numpy_em`` is the same tracker on its numpy
reference (``compiled=False``), interleaved with it in three rounds (medians).

Issue 24: ``imm_scan_ms`` is the IMM tracker (filterpy's IMM of a CV Kalman filter and a
coordinated-turn UKF per track, ``planner.tracking.imm``) on the same scans in the same run
(target: <= 2 x ``scan_ms``). ``cv_filter_us`` / ``cv_filter_filterpy_us`` time one CV
predict + update of a track with the tracker's own arrays and with filterpy's
``KalmanFilter``, and ``filterpy_cv_extra_share`` is what filterpy would add to a scan of
``confirmed_tracks`` tracks, as a share of ``scan_ms``. ``cpu_probe_s``: a fixed pure-Python
loop before and after (a loaded machine shows there).

    python benchmarks/bench_tracking.py
"""

from __future__ import annotations

import json
import time

import numpy as np

from planner.forecast.providers import ForecastSettings, kalman_forecast
from planner.tracking.motion_model import cv_process_noise, cv_transition, kalman_update
from planner.tracking.tracks import ObstacleTracker, Track, TrackerSettings


def _scans(seed: int, n: int, dt: float = 2.0):
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-150, 150, (5, 2))
    v = rng.normal(0, 0.5, (5, 2))
    out = []
    for k in range(n):
        pos = x0 + v * k * dt
        det = pos[rng.random(5) < 0.9]
        det = det + rng.normal(size=det.shape)
        c = rng.poisson(10)
        ang, rad = rng.uniform(0, 2 * np.pi, c), 300 * np.sqrt(rng.random(c))
        z = np.concatenate([det, np.c_[rad * np.cos(ang), rad * np.sin(ang)]])
        out.append((k * dt, z[rng.permutation(len(z))]))
    return out


def cpu_probe_s() -> float:
    """Wall seconds of a fixed pure-Python loop (how fast one core is right now)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def time_scans(
    window: int, warm: int = 50, n: int = 200, model: str = "cv", compiled: bool = True
) -> tuple[float, int]:
    s = TrackerSettings(clutter_density=10.0 / (np.pi * 300.0**2), pmht_window=window)
    if model == "imm":
        from planner.tracking.imm import IMMObstacleTracker

        trk = IMMObstacleTracker(s)
    else:
        trk = ObstacleTracker(s, compiled=compiled)
    scans = _scans(0, warm + n)
    for t, z in scans[:warm]:
        trk.step(t, z)
    t0 = time.perf_counter()
    for t, z in scans[warm:]:
        trk.step(t, z)
    return (time.perf_counter() - t0) / n * 1e3, len(trk.tracks)


def time_forecast(reps: int = 200) -> float:
    s = TrackerSettings(clutter_density=10.0 / (np.pi * 300.0**2))
    trk = ObstacleTracker(s)
    for t, z in _scans(1, 60):
        trk.step(t, z)
    obs = trk.tracks
    vort = [
        Track(
            100 + i,
            118.0,
            np.array([100.0 * i, 50.0, 0.1, 0.0, 200.0, 50.0]),
            np.eye(6),
            True,
            10,
            0,
            10,
            5e-4,
            (0.05, 0.01),
        )
        for i in range(4)
    ]
    fs = ForecastSettings(n_maps=30)
    kalman_forecast(obs, vort, 120.0, fs)
    t0 = time.perf_counter()
    for _ in range(reps):
        kalman_forecast(obs, vort, 120.0, fs)
    return (time.perf_counter() - t0) / reps * 1e3


def time_cv_filter(reps: int = 2000) -> tuple[float, float]:
    """One CV predict + update [us]: the tracker's arrays, and filterpy's KalmanFilter."""
    from filterpy.kalman import KalmanFilter

    x, P, z = np.array([1.0, 2.0, 0.3, 0.1]), np.eye(4), np.array([1.5, 2.1])
    H, R, dt, q = np.eye(2, 4), np.eye(2), 2.0, 1e-3
    t0 = time.perf_counter()
    for _ in range(reps):
        F, Q = cv_transition(dt), cv_process_noise(dt, q)
        xp, Pp = F @ x, F @ P @ F.T + Q
        kalman_update(xp, Pp, z, H, R)
    hand = (time.perf_counter() - t0) / reps * 1e6
    kf = KalmanFilter(dim_x=4, dim_z=2)
    kf.H, kf.R = H, R
    t0 = time.perf_counter()
    for _ in range(reps):
        kf.x, kf.P = x.copy(), P.copy()
        kf.predict(F=cv_transition(dt), Q=cv_process_noise(dt, q))
        kf.update(z)
    return hand, (time.perf_counter() - t0) / reps * 1e6


def main() -> None:
    import statistics

    probe0 = cpu_probe_s()
    time_scans(window=4, warm=5, n=5)  # compile / load the EM kernel outside the timing
    rounds = [
        (time_scans(window=4), time_scans(window=4, compiled=False), time_scans(4, model="imm"))
        for _ in range(3)
    ]  # interleaved: the three trackers' scan times in the same minutes, medians below
    scan_ms = statistics.median(r[0][0] for r in rounds)
    numpy_ms = statistics.median(r[1][0] for r in rounds)
    imm_ms = statistics.median(r[2][0] for r in rounds)
    n_tracks, imm_tracks = rounds[0][0][1], rounds[0][2][1]
    scan1_ms, _ = time_scans(window=1)
    forecast_ms = time_forecast()
    hand_us, filterpy_us = time_cv_filter()
    extra = n_tracks * (filterpy_us - hand_us) * 1e-3 / scan_ms
    print(
        json.dumps(
            {
                "scan_ms_numpy_em": round(numpy_ms, 3),
                "compiled_em_speedup": round(numpy_ms / scan_ms, 2),
                "scan_ms": round(scan_ms, 3),
                "imm_scan_ms": round(imm_ms, 3),
                "imm_over_cv": round(imm_ms / scan_ms, 2),
                "scan_ms_window1": round(scan1_ms, 3),
                "window4_over_window1": round(scan_ms / scan1_ms, 2),
                "forecast_ms": round(forecast_ms, 3),
                "confirmed_tracks": n_tracks,
                "imm_confirmed_tracks": imm_tracks,
                "cv_filter_us": round(hand_us, 1),
                "cv_filter_filterpy_us": round(filterpy_us, 1),
                "filterpy_cv_extra_share": round(extra, 3),
                "cpu_probe_s": [round(probe0, 3), round(cpu_probe_s(), 3)],
                "targets": {"scan_ms": 5.0, "forecast_ms": 10.0, "imm_over_cv": 2.0},
            }
        )
    )


if __name__ == "__main__":
    main()
