"""The Rerun recording of a mission: written from synthetic data, read back from the file.

Everything is checked against what was logged: positions to float32 (Rerun's storage
type), times to the nanosecond (the duration timeline's unit), map times of the forecast
(t_j = t_0 + j T_s), the 2-sigma covariance ellipses (Mahalanobis distance 2) and the
placement of the chart image in world metres.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.recording import (
    ENTITY_PATHS,
    TIMELINE,
    MissionRecorder,
    covariance_ellipses,
    entity_paths,
    plan_indices,
    read_entity_rows,
    read_trajectory,
)
from planner.chart.grid import Chart
from planner.currents.fields import MovingVortexField, UniformCurrent
from planner.forecast.maps import ForecastMaps

N_MAPS = 14
MAX_MAPS = 10
INTERVAL_S = 5.0
PLAN_T = (0.0, 7.0, 14.0)
PLAN_CPU = (0.5, 0.7, 0.9)
FORECAST_V = (0.2, -0.1)
CHUNK = 50
N_ROWS = 200


def _chart() -> Chart:
    return Chart.empty(600.0, 400.0, 10.0).with_disks(np.array([[300.0, 200.0]]), 50.0)


def _forecast(t0: float) -> ForecastMaps:
    j = np.arange(N_MAPS)[:, None]
    base = np.array([[100.0, 300.0], [500.0, 100.0]])
    vel = np.array([[1.0, 0.0], [0.0, 0.5]])
    xy = base[None] + vel[None] * (j[..., None] * INTERVAL_S)
    radius = 20.0 + np.broadcast_to(j, (N_MAPS, 2)).astype(float)
    return ForecastMaps(
        UniformCurrent(FORECAST_V), t0, INTERVAL_S, xy, np.broadcast_to(vel, xy.shape), radius
    )


def _trajectory():
    t = np.arange(N_ROWS) * 0.1
    xy = np.column_stack((50.0 + 2.5 * t * 10, 50.0 + 40.0 * np.sin(0.3 * t)))
    psi = np.arctan2(np.gradient(xy[:, 1]), np.gradient(xy[:, 0]))
    speed = 1.5 + 0.1 * np.cos(t)
    xte = 0.3 * np.sin(t)
    energy = 40.0 * t
    return t, xy, psi, speed, xte, energy


def _track_cov(k: float) -> np.ndarray:
    a = 0.4 + 0.1 * k
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return rot @ np.diag([9.0 + k, 2.0]) @ rot.T


VORTEX = np.array([[150.0, 250.0, 0.05, -0.02, 60.0, 40.0]])


def _write(path, chart, **kwargs) -> MissionRecorder:
    rec = MissionRecorder(path, recording_name="test", **kwargs)
    rec.log_setup(chart, (50.0, 50.0), (550.0, 350.0))
    truth = MovingVortexField.constant_velocity(VORTEX)
    for i, (tp, cpu) in enumerate(zip(PLAN_T, PLAN_CPU, strict=True)):
        rec.log_forecast(i, _forecast(tp), chart.bounds, grid_n=12, max_maps=MAX_MAPS)
        path_i = np.array([[50.0, 50.0], [300.0 + 10 * i, 320.0], [550.0, 350.0]])
        rec.log_plan(tp, i, path_i, "initial" if i == 0 else "interval", 400.0 - 10 * i)
        rec.log_planning_time(tp, cpu)
    t, xy, psi, speed, xte, energy = _trajectory()
    for c in range(N_ROWS // CHUNK):
        s = slice(c * CHUNK, (c + 1) * CHUNK)
        rec.log_vehicle(t[s], xy[s], psi[s], speed[s], xte[s], energy[s])
        tc = float(t[s][0])
        rec.log_current(tc, truth, chart.bounds)
        est = truth.states_at(tc)[:, :2] + 1.0
        rec.log_vortices(tc, truth.states_at(tc), est, np.eye(2)[None] * (4.0 + c))
        obs = np.array([[100.0 + tc, 300.0, 1.0, 0.0], [500.0, 100.0 + 0.5 * tc, 0.0, 0.5]])
        covs = np.stack([_track_cov(c), _track_cov(c + 1)])
        rec.log_obstacles(
            tc, obs, np.array([5.0, 6.0]), np.array([3, 7]), obs[:, :2] + 0.5, covs,
            obs[:, :2], np.array([25.0, 26.0]),
        )  # fmt: skip
        rec.log_event(tc, f"chunk {c}", level="DEBUG")
    rec.close()
    return rec


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "recording.rrd"
    chart = _chart()
    _write(path, chart)
    return path, chart


def _f32(a) -> np.ndarray:
    return np.asarray(a, float).astype(np.float32).astype(float)


def test_every_entity_is_present(recorded):
    path, _ = recorded
    found = entity_paths(path)
    # The forecast's 2-sigma ellipses need tracks and vortices: test_forecast_motion_*.
    conditional = {"forecast_vortex_cov", "forecast_obstacle_cov"}
    expected = {
        p.format(i=i) for k, p in ENTITY_PATHS.items() if k not in conditional for i in range(3)
    }
    assert expected <= found, sorted(expected - found)


def test_trajectory_reads_back_as_logged(recorded):
    path, _ = recorded
    t, xy, *_ = _trajectory()
    got = read_trajectory(path)
    assert got.shape == (N_ROWS, 3)
    # Times: a duration timeline in integer nanoseconds.
    np.testing.assert_allclose(got[:, 0], t, rtol=0, atol=1e-9)
    # Positions: Rerun stores Vec2D as float32, so the round trip is the float32 cast.
    np.testing.assert_array_equal(got[:, 1:], _f32(xy))
    assert np.max(np.abs(got[:, 1:] - xy)) < 600.0 * 2.0**-23


def test_three_plan_entities_with_their_paths(recorded):
    path, _ = recorded
    assert plan_indices(entity_paths(path)) == [0, 1, 2]
    for i, tp in enumerate(PLAN_T):
        times, rows = read_entity_rows(path, f"plan/{i}/path", "LineStrips2D:strips")
        np.testing.assert_array_equal(times, [tp])
        expected = np.array([[50.0, 50.0], [300.0 + 10 * i, 320.0], [550.0, 350.0]])
        np.testing.assert_array_equal(np.array(rows[0][0]), _f32(expected))
    times, vals = read_entity_rows(path, ENTITY_PATHS["plan_expected_time"], "Scalars:scalars")
    np.testing.assert_array_equal(times, PLAN_T)
    np.testing.assert_array_equal([v[0] for v in vals], [400.0, 390.0, 380.0])


def test_forecast_maps_at_their_map_times(recorded):
    path, _ = recorded
    fm = _forecast(PLAN_T[2])
    times, vecs = read_entity_rows(path, "plan/2/forecast/current", "Arrows2D:vectors")
    # The first MAX_MAPS of N_MAPS maps, at t_j = t_0 + j T_s.
    np.testing.assert_allclose(times, PLAN_T[2] + INTERVAL_S * np.arange(MAX_MAPS), atol=1e-9)
    for v in vecs:
        v = np.array(v)
        # A uniform current: every arrow the same, along (0.2, -0.1).
        np.testing.assert_allclose(v / v[0], 1.0, rtol=1e-6)
        assert v[0, 1] / v[0, 0] == pytest.approx(FORECAST_V[1] / FORECAST_V[0], rel=1e-6)
    t_nf, centres = read_entity_rows(path, "plan/2/forecast/no_fly", "Ellipses2D:centers")
    _, halves = read_entity_rows(path, "plan/2/forecast/no_fly", "Ellipses2D:half_sizes")
    np.testing.assert_allclose(t_nf, times, atol=1e-9)
    for j in range(MAX_MAPS):
        np.testing.assert_array_equal(np.array(centres[j]), _f32(fm.obstacle_xy[j]))
        r = fm.no_fly_radius[j]
        np.testing.assert_array_equal(np.array(halves[j]), np.column_stack((r, r)))


def test_older_forecasts_are_cleared_from_the_next_plan_on(recorded):
    path, _ = recorded
    # Plan 1 starts at 7 s: plan 0 is cleared at 7 s and at its own later map times
    # (0, 5, ..., 45 s -> 10, 15, ..., 45 s), so its later maps never show again.
    # Every entity of the forecast gets a flat clear (recursive clears are deprecated).
    for sub in ("current", "no_fly", "vortices", "obstacles", "note"):
        t0, flags = read_entity_rows(path, f"plan/0/forecast/{sub}", "Clear:is_recursive")
        np.testing.assert_allclose(t0, [7.0, *np.arange(10.0, 46.0, 5.0)], atol=1e-9)
        assert all(f == [False] for f in flags)
        t1, _ = read_entity_rows(path, f"plan/1/forecast/{sub}", "Clear:is_recursive")
        np.testing.assert_allclose(t1, [14.0, *np.arange(17.0, 53.0, 5.0)], atol=1e-9)
        t2, _ = read_entity_rows(path, f"plan/2/forecast/{sub}", "Clear:is_recursive")
        assert t2.size == 0


def test_track_ellipses_are_two_sigma(recorded):
    path, _ = recorded
    times, strips = read_entity_rows(
        path, ENTITY_PATHS["obstacles_track_cov"], "LineStrips2D:strips"
    )
    _, means = read_entity_rows(path, ENTITY_PATHS["obstacles_tracks"], "Points2D:positions")
    _, labels = read_entity_rows(path, ENTITY_PATHS["obstacles_tracks"], "Points2D:labels")
    assert len(strips) == N_ROWS // CHUNK
    # Each track sits 0.5 m from a true obstacle: it is named after it (TruthNames).
    assert labels[0] == ["obstacle 0", "obstacle 1"]
    for c, (row, m) in enumerate(zip(strips, means, strict=True)):
        for k, (strip, mk) in enumerate(zip(row, m, strict=True)):
            d = np.array(strip) - np.array(mk)
            p_inv = np.linalg.inv(_track_cov(c + k))
            d2 = np.einsum("ni,ij,nj->n", d, p_inv, d)
            np.testing.assert_allclose(d2, 4.0, rtol=2e-5)


def test_vortex_truth_and_estimate(recorded):
    path, _ = recorded
    truth = MovingVortexField.constant_velocity(VORTEX)
    times, pos = read_entity_rows(path, ENTITY_PATHS["vortices_truth"], "Points2D:positions")
    np.testing.assert_allclose(times, [0.0, 5.0, 10.0, 15.0], atol=1e-9)
    for t, p in zip(times, pos, strict=True):
        np.testing.assert_array_equal(np.array(p), _f32(truth.states_at(t)[:, :2]))
    _, strips = read_entity_rows(path, ENTITY_PATHS["vortices_estimate_cov"], "LineStrips2D:strips")
    _, est = read_entity_rows(path, ENTITY_PATHS["vortices_estimate"], "Points2D:positions")
    for c in range(4):
        # Isotropic P = (4 + c) I: a circle of radius 2 sqrt(4 + c).
        radius = np.hypot(*(np.array(strips[c][0]) - np.array(est[c][0])).T)
        np.testing.assert_allclose(radius, 2.0 * np.sqrt(4.0 + c), rtol=1e-5)


def test_scalars_and_pose(recorded):
    path, _ = recorded
    t, _, psi, speed, xte, energy = _trajectory()
    for key, want in (("speed", speed), ("cross_track", xte), ("energy", energy)):
        times, vals = read_entity_rows(path, ENTITY_PATHS[key], "Scalars:scalars")
        np.testing.assert_allclose(times, t, atol=1e-9)
        np.testing.assert_array_equal([v[0] for v in vals], want)  # float64 scalars
    times, vals = read_entity_rows(path, ENTITY_PATHS["planning_cpu"], "Scalars:scalars")
    np.testing.assert_array_equal(times, PLAN_T)
    np.testing.assert_array_equal([v[0] for v in vals], PLAN_CPU)
    # One pose per log_vehicle call, at its last row, pointing along psi.
    last = np.arange(CHUNK - 1, N_ROWS, CHUNK)
    times, vecs = read_entity_rows(path, ENTITY_PATHS["pose"], "Arrows2D:vectors")
    np.testing.assert_allclose(times, t[last], atol=1e-9)
    ang = np.array([np.arctan2(v[0][1], v[0][0]) for v in vecs])
    np.testing.assert_allclose(ang, psi[last], atol=1e-6)
    _, origins = read_entity_rows(path, ENTITY_PATHS["pose"], "Arrows2D:origins")
    np.testing.assert_array_equal(np.array([o[0] for o in origins]), _f32(_trajectory()[1][last]))
    times, text = read_entity_rows(path, ENTITY_PATHS["events"], "TextLog:text")
    at_10 = [row for tt, row in zip(times, text, strict=True) if tt == 10.0]
    assert at_10 == [["chunk 2"]]


def test_chart_image_is_placed_in_world_metres(recorded):
    path, chart = recorded
    _, buf = read_entity_rows(path, ENTITY_PATHS["chart_image"], "Image:buffer")
    _, fmt = read_entity_rows(path, ENTITY_PATHS["chart_image"], "Image:format")
    ny, nx = chart.water.shape
    assert (fmt[0][0]["width"], fmt[0][0]["height"]) == (nx, ny)
    img = np.array(buf[0][0], dtype=np.uint8).reshape(ny, nx, 3)
    # Row 0 of the image is the southern row of the chart (the y mirror is at "world").
    land = np.all(img == img[ny // 2, nx // 2], axis=-1)  # the disk centre is land
    np.testing.assert_array_equal(land, ~chart.water)
    assert 0 < land.sum() < land.size
    _, tr = read_entity_rows(path, ENTITY_PATHS["chart_image"], "Transform3D:translation")
    _, sc = read_entity_rows(path, ENTITY_PATHS["chart_image"], "Transform3D:scale")
    np.testing.assert_array_equal(tr[0][0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(sc[0][0], [10.0, 10.0, 1.0])
    for root in ("world", "plan", "vehicle"):
        _, mirror = read_entity_rows(path, root, "Transform3D:scale")
        np.testing.assert_array_equal(mirror[0][0], [1.0, -1.0, 1.0])


def test_truth_arrows_skip_land_and_share_one_scale(recorded):
    path, chart = recorded
    _, origins = read_entity_rows(path, ENTITY_PATHS["current_truth"], "Arrows2D:origins")
    times, vecs = read_entity_rows(path, ENTITY_PATHS["current_truth"], "Arrows2D:vectors")
    k = (np.arange(15) + 0.5) / 15
    gx, gy = np.meshgrid(600.0 * k, 400.0 * k)
    grid = np.column_stack((gx.ravel(), gy.ravel()))
    free = grid[chart.is_free(grid)]
    assert 0 < len(free) < 225
    # The grid is the same at every time: origins once, vectors at each of the 4 times.
    assert len(origins) == 1
    np.testing.assert_array_equal(np.array(origins[0]), _f32(free))
    np.testing.assert_allclose(times, [0.0, 5.0, 10.0, 15.0], atol=1e-9)
    # Display scale fixed by the first field logged (plan 0's forecast, 12 x 12 grid on
    # 600 m x 400 m, uniform |v| = |(0.2, -0.1)|): 80 % of a 400/12 m cell per max speed.
    scale = 0.8 * (400.0 / 12) / np.hypot(*FORECAST_V)
    truth = MovingVortexField.constant_velocity(VORTEX)
    for t, v in zip(times, vecs, strict=True):
        np.testing.assert_allclose(
            np.array(v), scale * truth.velocity(free, t), rtol=1e-5, atol=1e-6
        )


def test_blueprint_is_in_the_file(recorded):
    from rerun.chunk import RrdReader

    path, _ = recorded
    reader = RrdReader(str(path))
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) == 1


def test_vehicle_rows_are_batched_into_few_chunks(tmp_path):
    from rerun.chunk import RrdReader

    counts = {}
    for rows in (50, 1000):
        path = tmp_path / f"r{rows}.rrd"
        _write(path, _chart(), vehicle_flush_rows=rows)
        chunks = [
            c
            for c in RrdReader(str(path)).stream()
            if c.entity_path == "/" + ENTITY_PATHS["trajectory"]
        ]
        counts[rows] = (len(chunks), sum(c.num_rows for c in chunks))
        np.testing.assert_array_equal(read_trajectory(path)[:, 1:], _f32(_trajectory()[1]))
    # A flush every 50 rows: one chunk per call; every 1000 rows: one chunk at close.
    assert counts == {50: (4, N_ROWS), 1000: (1, N_ROWS)}


def test_two_recorders_in_one_process_do_not_mix(tmp_path):
    a = MissionRecorder(tmp_path / "a.rrd")
    b = MissionRecorder(tmp_path / "b.rrd")
    t = np.arange(30) * 0.1
    z = np.zeros(30)
    a.log_vehicle(t, np.column_stack((t, z)), z, z, z, z)
    b.log_vehicle(t + 100.0, np.column_stack((z, -t)), z, z, z, z)
    a.log_event(1.0, "only in a")
    a.close()
    b.close()
    ra, rb = read_trajectory(tmp_path / "a.rrd"), read_trajectory(tmp_path / "b.rrd")
    np.testing.assert_allclose(ra[:, 0], t, atol=1e-9)
    np.testing.assert_allclose(rb[:, 0], t + 100.0, atol=1e-9)
    np.testing.assert_array_equal(ra[:, 1:], _f32(np.column_stack((t, z))))
    np.testing.assert_array_equal(rb[:, 1:], _f32(np.column_stack((z, -t))))
    assert "events" in entity_paths(tmp_path / "a.rrd")
    assert "events" not in entity_paths(tmp_path / "b.rrd")


def test_recording_off_is_a_no_op_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    chart = _chart()
    rec = MissionRecorder(None)
    assert not rec.enabled
    rec.log_setup(chart, (0.0, 0.0), (1.0, 1.0))
    rec.log_current(0.0, UniformCurrent((0.1, 0.0)), chart.bounds)
    rec.log_forecast(0, _forecast(0.0), chart.bounds)
    rec.log_vortices(0.0, VORTEX, VORTEX[:, :2], np.eye(2)[None])
    rec.log_obstacles(0.0, np.zeros((1, 4)), [1.0], [0], np.zeros((1, 2)), np.eye(2)[None],
                      np.zeros((1, 2)), [2.0])  # fmt: skip
    rec.log_plan(0.0, 0, np.zeros((2, 2)), "initial", 1.0)
    t, xy, psi, speed, xte, energy = _trajectory()
    rec.log_vehicle(t, xy, psi, speed, xte, energy)
    rec.log_planning_time(0.0, 0.1)
    rec.log_event(0.0, "x")
    rec.close()
    rec.close()
    assert rec._rec is None
    assert list(tmp_path.iterdir()) == []


def test_close_is_idempotent(tmp_path):
    path = tmp_path / "r.rrd"
    rec = MissionRecorder(path)
    rec.log_event(0.0, "a")
    rec.close()
    size = path.stat().st_size
    rec.close()
    rec.log_event(1.0, "after close is ignored")
    assert path.stat().st_size == size
    _, text = read_entity_rows(path, "events", "TextLog:text")
    assert text == [["a"]]


def test_covariance_ellipse_extents_closed_form():
    # The k-sigma ellipse of P has half-widths k sqrt(P_xx) and k sqrt(P_yy) along x and y.
    p = _track_cov(2.0)
    m = np.array([[10.0, -5.0]])
    pts = covariance_ellipses(m, p[None], n_sigma=2.0, n_points=4001)[0]
    assert pts.shape == (4001, 2)
    np.testing.assert_allclose(pts[0], pts[-1])
    half = 0.5 * (pts.max(axis=0) - pts.min(axis=0))
    np.testing.assert_allclose(half, 2.0 * np.sqrt(np.diag(p)), rtol=1e-6)
    np.testing.assert_allclose(0.5 * (pts.max(axis=0) + pts.min(axis=0)), m[0], atol=1e-6)
    # The enclosed area is pi k² sqrt(det P) (shoelace on the outline).
    x, y = pts.T
    area = 0.5 * abs(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]))
    assert area == pytest.approx(np.pi * 4.0 * np.sqrt(np.linalg.det(p)), rel=1e-5)


def test_bad_inputs_raise(tmp_path):
    rec = MissionRecorder(tmp_path / "r.rrd")
    z = np.zeros(5)
    with pytest.raises(ValueError, match="every column needs 5 rows"):
        rec.log_vehicle(z, np.zeros((4, 2)), z, z, z, z)
    with pytest.raises(ValueError, match="level must be one of"):
        rec.log_event(0.0, "x", level="LOUD")
    with pytest.raises(ValueError, match="max > min"):
        rec.log_current(0.0, UniformCurrent(), ((10.0, 0.0), (0.0, 10.0)))
    with pytest.raises(ValueError, match="finite"):
        rec.log_planning_time(float("nan"), 1.0)
    with pytest.raises(ValueError, match=r"path must have shape \(n, 2\)"):
        rec.log_plan(0.0, 0, np.zeros((3, 3)), "initial", 1.0)
    rec.log_plan(0.0, 1, None, "infeasible", float("inf"))  # no path: allowed
    with pytest.raises(ValueError, match="vehicle_flush_rows"):
        MissionRecorder(None, vehicle_flush_rows=0)
    rec.close()
    assert TIMELINE == "sim_time"


def test_recording_off_does_not_even_import_rerun():
    # Experiments turn recording off; they should not pay rerun's import (about a second).
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from auvsim.recording import MissionRecorder\n"
        "r = MissionRecorder(None)\n"
        "r.log_vehicle(np.zeros(3), np.zeros((3, 2)), *([np.zeros(3)] * 4))\n"
        "r.log_event(0.0, 'x'); r.close()\n"
        "print(int('rerun' in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0"


def test_current_at_instant_draws_the_same_field_without_its_history():
    """The recorder gets the truth's vortices as one sample at the drawing time (not their
    whole track): the same velocities to the bit, inside, before and after the samples."""
    import pickle

    from auvsim.mission.outputs import current_at_instant
    from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent

    rng = np.random.default_rng(3)
    times = np.arange(0.0, 3000.0, 1.0)
    states = np.empty((times.size, 4, 6))
    states[..., :2] = rng.uniform(0, 1000, (4, 2)) + np.cumsum(
        rng.normal(0, 0.1, (times.size, 4, 2)), 0
    )
    states[..., 2:4] = rng.normal(0, 0.1, (times.size, 4, 2))
    states[..., 4] = rng.uniform(-250, 250, 4)
    states[..., 5] = rng.uniform(60, 90, 4)
    truth = SumCurrent((MovingVortexField(times, states), UniformCurrent((0.05, -0.02))))
    pts = rng.uniform(0, 1000, (225, 2))
    for t in (0.0, 123.4, 1500.0, 2999.0, 3300.5):
        light = current_at_instant(truth, t)
        np.testing.assert_array_equal(light.velocity(pts, t), truth.velocity(pts, t))
        assert len(pickle.dumps(light)) < len(pickle.dumps(truth)) / 100
    plain = UniformCurrent((0.1, 0.0))
    assert current_at_instant(plain, 5.0) is plain
