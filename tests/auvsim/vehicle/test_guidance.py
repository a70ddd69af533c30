"""Guidance: geometry against hand computations, the rate cap, progress and end detection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.vehicle.guidance import GuidanceSettings, PathFollower, wrap_angle


def test_cross_track_sign_and_value():
    # Path at 30°, vehicle 2 m to its left: y_e = -(dx) sin π_p + (dy) cos π_p = +2.
    ang = math.radians(30)
    path = np.array([[0.0, 0.0], [100 * math.cos(ang), 100 * math.sin(ang)]])
    f = PathFollower(path)
    px, py = 40 * math.cos(ang) - 2 * math.sin(ang), 40 * math.sin(ang) + 2 * math.cos(ang)
    f.update(px, py, ang, 0.0, 1.0, math.cos(ang), math.sin(ang), 0.1)
    assert f.cross_track_m == pytest.approx(2.0, abs=1e-12)
    assert f.progress_m == pytest.approx(40.0, abs=1e-12)
    assert f.path_angle == pytest.approx(ang)


def test_los_heading_command_and_rate_cap():
    path = np.array([[0.0, 0.0], [500.0, 0.0]])
    st = GuidanceSettings(law="los")
    f = PathFollower(path, st)
    # 10 m right of the path, heading along it: ψ_d = atan(10/15) = 33.7°, but the reference
    # moves only r_max dt = 0.1/15 rad per step.
    f.update(50.0, -10.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.1)
    assert f.heading_ref == pytest.approx(0.1 / 15.0)
    assert f.yaw_rate_ref == pytest.approx(1.0 / 15.0)
    for _ in range(200):
        f.update(50.0, -10.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.1)
    assert f.heading_ref == pytest.approx(math.atan(10.0 / 15.0), abs=1e-9)
    assert abs(f.yaw_rate_cmd) <= st.yaw_rate_max + 1e-15


def test_crab_compensation_steers_into_the_current():
    # Ground velocity drifting left of the heading by 17.46° (0.3 m/s cross current).
    path = np.array([[0.0, 0.0], [500.0, 0.0]])
    f = PathFollower(path, GuidanceSettings(law="clos", crab_filter_s=0.1))
    beta = math.asin(0.3)
    for _ in range(100):
        f.update(10.0, 0.0, -beta, 0.0, 1.0, math.cos(beta) * 1.0, 0.0, 0.1)
    # χ = 0, ψ = -β: crab angle β_c = +β, so ψ_d = -β (already aligned).
    assert f._crab == pytest.approx(beta, abs=1e-9)
    assert f.heading_ref == pytest.approx(-beta, abs=1e-6)


def test_progress_is_monotone_and_end_is_detected():
    s = np.linspace(0, 2 * math.pi, 200)
    path = np.stack((30 * np.cos(s), 30 * np.sin(s)), -1)  # a closed circle: start == end
    f = PathFollower(path)
    prog = []
    for th in np.linspace(0.01, 2 * math.pi - 0.001, 400):
        f.update(30 * math.cos(th), 30 * math.sin(th), th + math.pi / 2, 0.0, 1.0, 0, 0, 0.1)
        prog.append(f.progress_m)
    assert np.all(np.diff(prog) >= 0)  # the start of the loop never captures the projection
    assert f.done and f.length_m == pytest.approx(2 * math.pi * 30, rel=1e-3)


def test_angle_wrap():
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(-0.5) == -0.5


def test_bad_settings_and_paths():
    with pytest.raises(ValueError, match="law"):
        GuidanceSettings(law="pure_pursuit")
    with pytest.raises(ValueError, match="0.385"):
        GuidanceSettings(lookahead_m=4.0)
    with pytest.raises(ValueError, match="shape"):
        PathFollower(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="distinct"):
        PathFollower(np.zeros((3, 2)))
