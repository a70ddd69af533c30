"""What each arm of the long-range mission knows, and when (NRT latency, daily maps)."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.mission.long_range import (
    DAY_S,
    FCPKnowledge,
    MedWorld,
    arm_knowledge,
    newest_known_day,
)
from planner.currents.fields import lamb_oseen_velocity
from planner.currents.gridded import AltimetryMaps

X = np.arange(-40e3, 250e3 + 1, 5e3)
Y = np.arange(-40e3, 190e3 + 1, 5e3)
PTS = np.stack(np.meshgrid(X, Y), -1)
N_DAYS = 12


def _world(departure: int = 6, corrupt_day: int | None = None) -> MedWorld:
    """Synthetic daily maps: one cyclone drifting 5 km/day west; day ``corrupt_day`` swapped
    for a strong uniform stream (a map the arm must not have seen)."""
    t = (np.arange(N_DAYS) - departure) * DAY_S
    u = np.zeros((N_DAYS,) + PTS.shape[:2])
    v = np.zeros_like(u)
    for k in range(N_DAYS):
        vel = lamb_oseen_velocity(PTS, np.array([150e3 - 5e3 * k, 80e3]), 6e4, 25e3)
        if k == corrupt_day:
            vel = np.broadcast_to([0.4, -0.3], vel.shape)
        u[k], v[k] = vel[..., 0], vel[..., 1]
    dates = np.datetime64("2005-04-01") + np.arange(N_DAYS).astype("timedelta64[D]")
    maps = AltimetryMaps(X, Y, t, np.zeros_like(u), u, v, dates, (4.0, 37.3))
    return MedWorld(maps, 0, departure, np.array([20e3, 20e3]), np.array([170e3, 130e3]),
                    (210e3, 150e3))  # fmt: skip


def test_newest_map_is_yesterdays_until_midnight():
    assert newest_known_day(6, 0.0, 1) == 5
    assert newest_known_day(6, DAY_S - 1.0, 1) == 5
    assert newest_known_day(6, DAY_S, 1) == 6
    assert newest_known_day(6, 2.5 * DAY_S, 2) == 6


def _fcp_field(world: MedWorld, t_s: float = 0.0) -> np.ndarray:
    fcp = FCPKnowledge(world, "synthetic", 21600.0, 8)
    return arm_knowledge("fcp", world, t_s, 1, fcp).velocity(PTS, t_s)


def test_fcp_at_departure_never_sees_the_departure_days_map():
    clean = _fcp_field(_world())
    np.testing.assert_array_equal(_fcp_field(_world(corrupt_day=6)), clean)
    assert not np.allclose(_fcp_field(_world(corrupt_day=5)), clean)  # yesterday's map counts
    # A day later the map of departure day arrives (the daily re-plan sees it).
    assert not np.allclose(_fcp_field(_world(corrupt_day=6), DAY_S), _fcp_field(_world(), DAY_S))


def test_scp_freezes_yesterdays_map_and_oracle_knows_the_future():
    world = _world()
    scp = arm_knowledge("scp", world, 0.0, 1)
    for t in (0.0, 3 * DAY_S):
        np.testing.assert_allclose(scp.velocity(PTS, t)[..., 0], world.maps.u[5], atol=1e-12)
    oracle = arm_knowledge("oracle", world, 0.0, 1)
    np.testing.assert_allclose(oracle.velocity(PTS, 2 * DAY_S)[..., 1], world.maps.v[8], atol=1e-12)
    np.testing.assert_allclose(arm_knowledge("ocip", world, 0.0, 1).velocity(PTS, 0.0), 0.0)


def test_fcp_moves_the_eddy_where_persistence_holds_it():
    world = _world()
    t = 2 * DAY_S  # the maps of days 0..5 are known; the truth is day 8's
    fcp = _fcp_field(world, 0.0)  # tabulated at 6 h steps from t = 0: index 8 is t = 2 days
    field = FCPKnowledge(world, "synthetic", 21600.0, 9)
    forecast = arm_knowledge("fcp", world, 0.0, 1, field).velocity(PTS, t)
    truth = np.stack((world.maps.u[8], world.maps.v[8]), -1)
    persistence = np.stack((world.maps.u[5], world.maps.v[5]), -1)
    err_fc = np.sqrt(np.mean((forecast - truth) ** 2))
    err_persist = np.sqrt(np.mean((persistence - truth) ** 2))
    assert fcp.shape == truth.shape
    assert err_fc < 0.3 * err_persist


def test_bad_arm_is_named():
    with pytest.raises(ValueError, match="accepted: ocip, scp, fcp, oracle"):
        arm_knowledge("magic", _world(), 0.0, 1)


def test_hadcp_correction_is_the_measured_error_at_the_hull_and_fades():
    from auvsim.mission.long_range import CORRECTION_LENGTH_M, CORRECTION_TIME_S, LocalCorrection

    c = LocalCorrection((1000.0, 2000.0), (0.1, -0.05), 3600.0)
    np.testing.assert_allclose(c.velocity(np.array([1000.0, 2000.0]), 3600.0), [0.1, -0.05])
    far = np.array([1000.0 + CORRECTION_LENGTH_M, 2000.0])
    np.testing.assert_allclose(c.velocity(far, 3600.0), np.array([0.1, -0.05]) / np.e)
    later = c.velocity(np.array([1000.0, 2000.0]), 3600.0 + CORRECTION_TIME_S)
    np.testing.assert_allclose(later, np.array([0.1, -0.05]) / np.e)
    np.testing.assert_allclose(c.velocity(np.array([1000.0, 2000.0]), 0.0), 0.0)  # not before


def _uniform_world(u_mps: float, v_mps: float) -> MedWorld:
    """Every daily map the same uniform stream [m/s]."""
    world = _world()
    maps = world.maps
    u, v = np.full_like(maps.u, u_mps), np.full_like(maps.v, v_mps)
    flat = AltimetryMaps(
        maps.x_m, maps.y_m, maps.t_s, maps.adt, u, v, maps.dates, maps.origin_lonlat
    )
    return MedWorld(flat, 0, 6, world.start_xy, world.goal_xy, world.region)


def test_a_current_stronger_than_the_vehicle_pushes_it_off_the_region_and_ends_the_run():
    """A 0.4 m/s vehicle planning for still water in a 0.6 m/s southward stream: the run ends
    at the first position south of the region (as the short-range mission's left_region),
    not after 8 days of drifting outside the planner's chart."""
    from auvsim.config.schema import compose
    from auvsim.mission.long_range import run_long_range

    cfg = compose(["scenario=med_eddies", "seed=6", "planner=ocip", "scenario.speed_mps=0.4"])
    m = run_long_range(cfg, _uniform_world(0.0, -0.6))
    xy = np.asarray(m["_flight"].xy)
    assert not m["reached_goal"] and m["failure"].startswith("left_region: at t = ")
    assert xy[-1, 1] < 0.0 and (xy[:-1, 1] >= 0.0).all()  # ends at the first point outside
    # 20 km north of the edge, closing at 0.6 m/s less what the vehicle's heading takes off
    assert 20e3 / 0.6 < m["execution_time_s"] < 20e3 / 0.2
    assert m["execution_time_s"] == m["_flight"].t[-1]
