"""The long-range hull mode: crab closed forms, Zermelo times, and the full hull on a leg."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.vehicle.long_range import (
    compare_with_full_hull,
    crab_water_velocity,
    fly_path_long_range,
    point_sampler,
)
from planner.currents.fields import GriddedCurrent, UniformCurrent


def test_crab_velocity_holds_speed_and_cancels_the_cross_current():
    d = np.array([0.6, 0.8])
    c = np.array([0.3, -0.2])
    w = crab_water_velocity(d, c, 1.0)
    assert np.hypot(*w) == pytest.approx(1.0, abs=1e-12)
    g = w + c
    assert g[0] * d[1] - g[1] * d[0] == pytest.approx(0.0, abs=1e-12)  # ground track along d
    # Too strong a cross-current: the hull heads straight against it at full speed.
    w = crab_water_velocity(np.array([1.0, 0.0]), np.array([0.0, 0.7]), 0.5)
    np.testing.assert_allclose(w, [0.0, -0.5], atol=1e-12)


@pytest.mark.parametrize("current", [(0.3, 0.1), (-0.45, 0.2), (0.0, -0.5)])
def test_straight_leg_in_uniform_current_takes_the_zermelo_time(current):
    a, b = np.array([0.0, 0.0]), np.array([40e3, 30e3])
    d = (b - a) / np.hypot(*(b - a))
    c = np.asarray(current)
    along = c @ d
    perp = c - along * d
    ground = along + np.sqrt(1.0 - perp @ perp)
    track = fly_path_long_range(
        np.linspace(a, b, 51), UniformCurrent(tuple(current)), speed_mps=1.0,
        goal_xy=b, goal_radius_m=1.0,
    )  # fmt: skip
    assert track.arrival_t_s == pytest.approx((50e3 - 1.0) / ground, rel=1e-9)
    assert np.abs(track.cross_track_m).max() < 1e-6


def test_point_sampler_equals_the_gridded_field():
    rng = np.random.default_rng(3)
    g = GriddedCurrent(
        np.linspace(0, 10e3, 6), np.linspace(0, 5e3, 4), np.array([0.0, 3600.0, 7200.0]),
        rng.normal(size=(3, 4, 6)), rng.normal(size=(3, 4, 6)),
    )  # fmt: skip
    f = point_sampler(g)
    for _ in range(50):  # inside and outside the grid and its time span
        x, y, t = rng.uniform(-2e3, 12e3), rng.uniform(-1e3, 6e3), rng.uniform(-600, 8000)
        np.testing.assert_allclose(f(x, y, t), g.velocity(np.array([x, y]), t), atol=1e-12)


@pytest.mark.slow
def test_full_hull_and_long_range_mode_agree_on_a_leg_through_real_eddies():
    from auvsim.resources import models_dir
    from planner.currents.gridded import load_altimetry_maps

    maps = load_altimetry_maps(
        models_dir() / "currents" / "med_2005" / "dt_med_allsat_phy_l4_2005T2.nc",
        (4.0, 37.3), (60e3, 40e3), (140e3, 120e3), 5000.0, start_time="2005-04-10",
    )  # fmt: skip
    path = np.linspace([100e3, 80e3], [102.5e3, 82.5e3], 41)  # 3.5 km through an eddy's rim
    row = compare_with_full_hull(path, maps.current(), 1.0, step_s=60.0, lookahead_m=1000.0)
    assert row["along_track_max_pct"] < 1.0 and row["cross_track_max_pct"] < 1.0
    assert row["time_long_range_s"] == pytest.approx(row["time_full_s"], rel=0.01)
    assert row["energy_long_range_j"] == pytest.approx(row["energy_full_j"], rel=0.02)


def test_the_compiled_projection_is_the_numpy_one_to_the_bit():
    """_Polyline.project (a numba loop) against project_numpy on random polylines with
    zero-length segments and s_min anywhere, past the end included."""
    from auvsim.vehicle.long_range import _Polyline

    rng = np.random.default_rng(7)
    for trial in range(40):
        pts = np.cumsum(rng.normal(0.0, 500.0, size=(int(rng.integers(2, 200)), 2)), axis=0)
        if trial % 4 == 0:
            pts[len(pts) // 2] = pts[len(pts) // 2 - 1]
        line = _Polyline(pts)
        for _ in range(25):
            xy = rng.normal(pts.mean(0), 3000.0, 2)
            s_min = float(rng.uniform(-100.0, 1.1 * line.length))
            assert line.project(xy, s_min) == line.project_numpy(xy, s_min)


def test_the_compiled_flight_is_the_python_loop_to_the_bit():
    """fly_path_long_range through a GriddedCurrent (the numba loop) against compiled=False
    (the Python loop): steady and time-varying grids, with and without the goal circle."""
    rng = np.random.default_rng(11)
    x, y = np.linspace(-5e3, 3e4, 30), np.linspace(-5e3, 2e4, 25)
    for trial in range(8):
        nt = 1 if trial % 3 == 0 else 4
        field = GriddedCurrent(
            x, y, np.arange(nt) * 20000.0,
            0.4 * rng.normal(size=(nt, 25, 30)), 0.4 * rng.normal(size=(nt, 25, 30)),
        )  # fmt: skip
        path = np.cumsum(rng.uniform(-200.0, 1500.0, size=(30, 2)), axis=0)
        kwargs = dict(
            speed_mps=(1.0, 0.4)[trial % 2], t0_s=float(rng.uniform(0.0, 5000.0)), step_s=60.0,
            lookahead_m=1000.0, goal_xy=path[-1] if trial % 4 < 2 else None, goal_radius_m=500.0,
        )  # fmt: skip
        fast = fly_path_long_range(path, field, **kwargs)
        slow = fly_path_long_range(path, field, compiled=False, **kwargs)
        for name in ("t_s", "xy", "water_velocity", "progress_m", "cross_track_m"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), (trial, name)
        assert fast.reached_end == slow.reached_end
        assert np.array_equal(fast.arrival_t_s, slow.arrival_t_s, equal_nan=True)
