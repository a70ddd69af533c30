"""Eddy detection, the Lamb-Oseen fit, tracking over daily maps and the drifted forecast."""

from __future__ import annotations

import numpy as np
import pytest

from planner.currents.fields import GriddedCurrent, lamb_oseen_velocity
from planner.tracking.eddies import (
    EddyTracker,
    detect_eddies,
    eddy_forecast_current,
    okubo_weiss,
)

DAY = 86400.0
X = np.arange(0.0, 300e3 + 1, 5e3)
Y = np.arange(0.0, 200e3 + 1, 5e3)
GX, GY = np.meshgrid(X, Y)
PTS = np.stack((GX, GY), -1)
#: Two eddies [x, y, vx, vy, Γ, δ]: a cyclone drifting west-south-west at 5 km/day and an
#: anticyclone drifting north at 3 km/day, in a uniform 5 cm/s eastward stream.
EDDIES = np.array([
    [180e3, 100e3, -5e3 / DAY, -1e3 / DAY, 6.0e4, 25e3],
    [80e3, 70e3, 0.0, 3e3 / DAY, -4.0e4, 20e3],
])  # fmt: skip
STREAM = np.array([0.05, 0.0])


def _truth(t_s: float) -> tuple[np.ndarray, np.ndarray]:
    vel = np.broadcast_to(STREAM, PTS.shape).copy()
    for x, y, vx, vy, gamma, delta in EDDIES:
        vel += lamb_oseen_velocity(PTS, np.array([x + vx * t_s, y + vy * t_s]), gamma, delta)
    return vel[..., 0], vel[..., 1]


def test_okubo_weiss_of_solid_body_rotation_and_pure_strain():
    u, v = -1e-5 * GY, 1e-5 * GX  # rotation at ω = 2e-5: W = -ω²
    w, omega = okubo_weiss(u, v, 5e3, 5e3)
    np.testing.assert_allclose(w[1:-1, 1:-1], -4e-10, rtol=1e-9)
    np.testing.assert_allclose(omega[1:-1, 1:-1], 2e-5, rtol=1e-9)
    w, _ = okubo_weiss(1e-5 * GX, -1e-5 * GY, 5e3, 5e3)  # strain s_n = 2e-5: W = s_n²
    np.testing.assert_allclose(w[1:-1, 1:-1], 4e-10, rtol=1e-9)


def test_detection_recovers_centre_strength_and_radius():
    rows = detect_eddies(X, Y, *_truth(0.0))
    assert rows.shape[0] == 2
    for x, y, _, _, gamma, delta in EDDIES:
        k = int(np.argmin(np.hypot(rows[:, 0] - x, rows[:, 1] - y)))
        assert np.hypot(rows[k, 0] - x, rows[k, 1] - y) < 500.0  # metres, on a 5 km grid
        assert rows[k, 2] == pytest.approx(gamma, rel=0.02)
        assert rows[k, 3] == pytest.approx(delta, rel=0.02)
        assert rows[k, 6] > 0.9  # R² 0.95-0.97: the neighbour's far field is not uniform


def _tracked(days: int = 6) -> EddyTracker:
    tracker = EddyTracker()
    for d in range(days):
        tracker.add_map(d * DAY, X, Y, *_truth(d * DAY))
    return tracker


def test_tracks_estimate_the_drift_of_each_eddy():
    states = _tracked().confirmed_states()
    assert states.shape[0] == 2
    for x, y, vx, vy, gamma, _ in EDDIES:
        k = int(np.argmin(np.hypot(states[:, 0] - (x + 5 * DAY * vx), states[:, 1] - y)))
        np.testing.assert_allclose(states[k, 2:4] * DAY, [vx * DAY, vy * DAY], atol=800.0)
        assert np.sign(states[k, 4]) == np.sign(gamma)


def test_forecast_moves_the_eddies_and_beats_persistence():
    tracker = _tracked()
    t_map = 5 * DAY
    last = GriddedCurrent(X, Y, np.zeros(1), *_truth(t_map))
    forecast = eddy_forecast_current(last, tracker.confirmed_states(), t_map)
    np.testing.assert_allclose(forecast.velocity(PTS, t_map), last.velocity(PTS, 0.0), atol=1e-12)
    t = t_map + 3 * DAY
    truth = np.stack(_truth(t), -1)
    err_fc = np.sqrt(np.mean((forecast.velocity(PTS, t) - truth) ** 2))
    err_persist = np.sqrt(np.mean((last.velocity(PTS, t) - truth) ** 2))
    assert err_fc < 0.25 * err_persist  # measured about 0.1
    assert err_fc < 0.004  # m/s; persistence 0.02 m/s
