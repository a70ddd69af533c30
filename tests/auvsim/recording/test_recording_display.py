"""What the viewer shows (issue 15 item 7): names, labels, CPU bars, the forecast's motion
with its 2-sigma circles, and the default playback speed. Written from synthetic data and
read back from the file; the expected numbers are computed by hand from the models."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.recording import (
    ENTITY_PATHS,
    MissionRecorder,
    TruthNames,
    playback_speed,
    read_entity_rows,
)
from planner.chart.grid import Chart
from planner.forecast.providers import ForecastSettings, kalman_forecast, static_snapshot
from planner.tracking.tracks import Track

pytest.importorskip("rerun")

T_PLAN = 20.0
SETTINGS = ForecastSettings(interval_s=50.0, n_maps=6, obstacle_radius_m=5.0)


def _tracks():
    vortex = Track(
        id=4, t_s=10.0, x=np.array([200.0, 150.0, 0.1, -0.05, 40.0, 30.0]),
        P=np.diag([25.0, 16.0, 1e-3, 1e-3, 4.0, 1.0]), confirmed=True, hits=9, misses=0,
        n_scans=9, q=0.01, random_walk_q=(0.01, 0.01),
    )  # fmt: skip
    obstacle = Track(
        id=7, t_s=15.0, x=np.array([400.0, 100.0, -0.2, 0.1]),
        P=np.diag([4.0, 9.0, 1e-2, 1e-2]), confirmed=True, hits=12, misses=0, n_scans=12,
        q=0.02,
    )  # fmt: skip
    return [vortex], [obstacle]


def _record(path, forecast, vt, ot, truth_xy):
    rec = MissionRecorder(path)
    chart = Chart.empty(600.0, 400.0, 10.0)
    rec.log_setup(chart, (50.0, 50.0), (550.0, 350.0))
    rec.log_forecast(
        0, forecast, chart.bounds, vortex_tracks=vt, obstacle_tracks=ot, truth_obstacle_xy=truth_xy
    )
    rec.log_planning_time(T_PLAN, 0.25)
    rec.log_planning_time(300.0, 0.5)
    t = np.arange(0.0, 840.0, 1.0)
    xy = np.column_stack((50.0 + 0.5 * t, 50.0 + 0.3 * t))
    rec.log_vehicle(t, xy, np.zeros_like(t), np.ones_like(t), np.zeros_like(t), t)
    rec.close()


def _d2(points, mean, cov):
    d = np.asarray(points, float) - mean
    return np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d)


def test_kalman_forecast_moves_and_its_two_sigma_circles_grow(tmp_path):
    vt, ot = _tracks()
    fm = kalman_forecast(ot, vt, T_PLAN, SETTINGS)
    path = tmp_path / "rec.rrd"
    _record(path, fm, vt, ot, np.array([[401.0, 99.0]]))
    times, centres = read_entity_rows(path, "plan/0/forecast/vortices", "Points2D:positions")
    np.testing.assert_allclose(times, T_PLAN + 50.0 * np.arange(6), atol=1e-9)
    _, strips = read_entity_rows(path, "plan/0/forecast/vortex_cov", "LineStrips2D:strips")
    _, ostrips = read_entity_rows(path, "plan/0/forecast/obstacle_cov", "LineStrips2D:strips")
    _, ocentres = read_entity_rows(path, "plan/0/forecast/obstacles", "Points2D:positions")
    v = vt[0].x
    o = ot[0].x
    areas = []
    for j, t in enumerate(times):
        # Constant-velocity drift from the track's own time (Eq. 11 / Eq. 20).
        np.testing.assert_allclose(centres[j][0], v[:2] + v[2:4] * (t - 10.0), atol=1e-3)
        np.testing.assert_allclose(ocentres[j][0], o[:2] + o[2:4] * (t - 15.0), atol=1e-3)
        # 2-sigma: every outline point at squared Mahalanobis distance 4 under P(t|k), with
        # P(t|k) = F P F^T + Q written out for the CV model (Eq. 7, 22).
        for strip, mean, track, t_track in (
            (strips[j][0], centres[j][0], vt[0], 10.0),
            (ostrips[j][0], ocentres[j][0], ot[0], 15.0),
        ):
            dt = t - t_track
            f = np.array([[1.0, 0, dt, 0], [0, 1.0, 0, dt], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
            q = track.q**2 * np.array(
                [[dt**3 / 3, 0, dt**2 / 2, 0], [0, dt**3 / 3, 0, dt**2 / 2],
                 [dt**2 / 2, 0, dt, 0], [0, dt**2 / 2, 0, dt]]
            )  # fmt: skip
            p = (f @ track.P[:4, :4] @ f.T + q)[:2, :2]
            np.testing.assert_allclose(_d2(strip, np.asarray(mean), p), 4.0, rtol=2e-4)
        pts = np.array(strips[j][0])
        areas.append(0.5 * abs(np.dot(pts[:-1, 0], pts[1:, 1]) - np.dot(pts[1:, 0], pts[:-1, 1])))
    assert np.all(np.diff(areas) > 0)  # the circles grow along the timeline
    # The obstacle track is named after the true obstacle it follows, consistently.
    _, names = read_entity_rows(path, "plan/0/forecast/obstacles", "Points2D:labels")
    assert names == [["obstacle 0"]] * 6


def test_static_snapshot_stands_still_with_fixed_circles(tmp_path):
    vt, ot = _tracks()
    fm = static_snapshot(ot, vt, T_PLAN, SETTINGS)
    path = tmp_path / "rec.rrd"
    _record(path, fm, vt, ot, None)
    _, centres = read_entity_rows(path, "plan/0/forecast/vortices", "Points2D:positions")
    _, strips = read_entity_rows(path, "plan/0/forecast/vortex_cov", "LineStrips2D:strips")
    for j in range(6):
        np.testing.assert_allclose(centres[j], centres[0])
        np.testing.assert_allclose(strips[j], strips[0])
    _, names = read_entity_rows(path, "plan/0/forecast/obstacles", "Points2D:labels")
    assert names[0] == ["track 7"]  # no truth given: the track's own number


def test_a_forecast_without_vortices_says_its_current_is_zero(tmp_path):
    _, ot = _tracks()
    fm = kalman_forecast(ot, [], T_PLAN, SETTINGS)
    path = tmp_path / "rec.rrd"
    _record(path, fm, [], ot, None)
    _, note = read_entity_rows(path, ENTITY_PATHS["forecast_note"].format(i=0), "Points2D:labels")
    assert note == [["plan 0: the forecast knows no vortex, its current is zero"]]
    _, events = read_entity_rows(path, "events", "TextLog:text")
    assert ["plan 0: the forecast knows no vortex, its current is zero"] in events


def test_planning_cpu_is_a_bar_per_plan_and_an_event(tmp_path):
    vt, ot = _tracks()
    path = tmp_path / "rec.rrd"
    _record(path, kalman_forecast(ot, vt, T_PLAN, SETTINGS), vt, ot, None)
    times, bars = read_entity_rows(path, ENTITY_PATHS["planning_cpu_bars"], "BarChart:values")
    np.testing.assert_allclose(times, [T_PLAN, 300.0])
    assert [b[0]["buffer"] for b in bars] == [[0.25], [0.25, 0.5]]
    _, events = read_entity_rows(path, "events", "TextLog:text")
    assert ["plan 1: planning CPU 0.500 s"] in events


def test_start_and_goal_labels_sit_clear_of_their_markers(tmp_path):
    vt, ot = _tracks()
    path = tmp_path / "rec.rrd"
    _record(path, kalman_forecast(ot, vt, T_PLAN, SETTINGS), vt, ot, None)
    marker = 0.01 * np.hypot(600.0, 400.0)
    for key, xy, text in (("start", (50.0, 50.0), "start"), ("goal", (550.0, 350.0), "goal")):
        _, pos = read_entity_rows(path, ENTITY_PATHS[f"{key}_label"], "Points2D:positions")
        _, lab = read_entity_rows(path, ENTITY_PATHS[f"{key}_label"], "Points2D:labels")
        assert lab == [[text]]
        assert pos[0][0][1] - xy[1] == pytest.approx(2.5 * marker)  # beyond the marker radius


def test_blueprint_plays_the_mission_in_about_a_minute(tmp_path):
    from rerun.chunk import RrdReader

    vt, ot = _tracks()
    path = tmp_path / "rec.rrd"
    _record(path, kalman_forecast(ot, vt, T_PLAN, SETTINGS), vt, ot, None)
    reader = RrdReader(str(path))
    (bp,) = reader.blueprints()
    speeds = [
        row["TimePanelBlueprint:playback_speed"]
        for ch in reader.stream(store=bp)
        if ch.entity_path == "/time_panel"
        for row in ch.to_record_batch().to_pylist()
    ]
    # The vehicle's rows span 839 s (not the forecast maps): 839 / 60 -> 14x, 59.9 s.
    assert speeds == [[14.0]]


def test_playback_speed_and_names_by_hand():
    assert playback_speed(815.0) == 14.0 and playback_speed(20.0) == 1.0
    assert playback_speed(float("nan")) == 1.0
    names = TruthNames("obstacle")
    truth = np.array([[0.0, 0.0], [100.0, 0.0]])
    cov = np.eye(2)[None] * 4.0  # sigma 2 m: gate 9.21 -> within 6.07 m
    assert names.names([5], [[98.0, 1.0]], cov, truth) == ["obstacle 1"]
    assert names.names([6], [[50.0, 0.0]], cov, truth) == ["track 6"]  # near neither
    # Sticky: track 5 keeps its name even when it drifts next to obstacle 0.
    assert names.names([5, 6], [[1.0, 0.0], [2.0, 0.0]], np.repeat(cov, 2, 0), truth) == [
        "obstacle 1",
        "obstacle 0",
    ]


def test_forecast_maps_stop_at_the_plans_expected_arrival(tmp_path):
    vt, ot = _tracks()
    fm = kalman_forecast(ot, vt, T_PLAN, SETTINGS)  # 6 maps, 50 s apart
    rec = MissionRecorder(tmp_path / "rec.rrd")
    chart = Chart.empty(600.0, 400.0, 10.0)
    rec.log_setup(chart, (50.0, 50.0), (550.0, 350.0))
    rec.log_plan(T_PLAN, 0, np.array([[50.0, 50.0], [550.0, 350.0]]), "departure", 120.0)
    rec.log_forecast(0, fm, chart.bounds, vortex_tracks=vt, obstacle_tracks=ot)
    rec.close()
    times, _ = read_entity_rows(
        tmp_path / "rec.rrd", "plan/0/forecast/vortices", "Points2D:positions"
    )
    # Arrival expected at 20 + 120 = 140 s: the maps of 20, 70 and 120 s, not 170 s onwards.
    np.testing.assert_allclose(times, [20.0, 70.0, 120.0])
