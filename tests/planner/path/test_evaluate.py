"""Tests of planner.path.evaluate (Algorithm 1, Eq. 26-31) against closed forms and the reference."""

from dataclasses import dataclass

import numpy as np
import pytest

from planner.chart.grid import Chart
from planner.currents.fields import MovingVortexField, UniformCurrent, ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.path.evaluate import (
    EvaluatorSettings,
    evaluate_paths,
    path_travel_time_reference,
    path_travel_times,
)
from planner.path.spline import sample_paths


@dataclass(frozen=True)
class BoxChart:
    """A stand-in chart: axis-aligned land boxes ((xmin, ymin, xmax, ymax), ...)."""

    boxes: tuple

    def segment_free(self, a, b):
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        d = b - a
        free = np.ones(a.shape[:-1], bool)
        for x0, y0, x1, y1 in self.boxes:  # Liang-Barsky clipping, vectorised
            t0, t1 = np.zeros(free.shape), np.ones(free.shape)
            hit = np.ones(free.shape, bool)
            for p, q in ((-d[..., 0], a[..., 0] - x0), (d[..., 0], x1 - a[..., 0]),
                         (-d[..., 1], a[..., 1] - y0), (d[..., 1], y1 - a[..., 1])):  # fmt: skip
                with np.errstate(divide="ignore", invalid="ignore"):
                    r = q / p
                hit &= ~((p == 0) & (q < 0))
                t0 = np.where(p < 0, np.maximum(t0, r), t0)
                t1 = np.where(p > 0, np.minimum(t1, r), t1)
            free &= ~(hit & (t0 <= t1))
        return free


@dataclass(frozen=True)
class StepCurrent:
    """Still water before ``t_step_s``, then a uniform current (test stub)."""

    t_step_s: float
    after: tuple

    def velocity(self, xy, t_s=0.0):
        xy = np.asarray(xy, float)
        on = np.asarray(np.asarray(t_s) >= self.t_step_s, float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        return np.broadcast_to(on[..., None] * np.asarray(self.after), shape + (2,)).copy()


BACKENDS = ("numpy", "compiled")
VORTICES = np.array(
    [
        [150.0, 300.0, 0.07, -0.07, 40.0, 40.0],
        [350.0, 150.0, -0.1, 0.0, -45.0, 40.0],
        [300.0, 350.0, 0.0, 0.1, 35.0, 35.0],
        [100.0, 100.0, 0.05, 0.08, -40.0, 40.0],
    ]
)


def moving_obstacle_maps(current, n_maps=30, interval=50.0, radius=20.0):
    t = np.arange(n_maps) * interval
    xy0 = np.array([[200.0, 200.0], [300.0, 100.0], [100.0, 400.0]])
    v = np.array([[0.08, 0.0], [0.0, 0.08], [0.06, 0.0]])
    return ForecastMaps(
        current,
        0.0,
        interval,
        xy0[None] + v[None] * t[:, None, None],
        np.broadcast_to(v, (n_maps, 3, 2)).copy(),
        np.full((n_maps, 3), radius) + 0.01 * t[:, None],
    )


def straight(a, b, n=51):
    return np.asarray(a, float) + np.linspace(0, 1, n)[:, None] * (np.subtract(b, a))


@pytest.mark.parametrize("backend", BACKENDS)
def test_uniform_current_straight_line_closed_form(backend):
    c, a, b = np.array([0.5, -0.3]), np.array([50.0, 50.0]), np.array([450.0, 400.0])
    fm = ForecastMaps.without_obstacles(UniformCurrent(tuple(c)))
    d = b - a
    # Zermelo, uniform current (docs/architecture.md, "The minimum-time reference"): 525.948 s for this case.
    closed = (-(c @ d) + np.sqrt((c @ d) ** 2 + (1 - c @ c) * (d @ d))) / (1 - c @ c)
    assert closed == pytest.approx(525.948, abs=1e-3)
    t = path_travel_times(straight(a, b)[None], 0.0, fm, backend=backend)
    np.testing.assert_allclose(t, [closed], rtol=1e-6)
    assert path_travel_time_reference(straight(a, b), 0.0, fm) == pytest.approx(closed, rel=1e-6)


def test_speed_over_ground_examples_of_hydrodynamics_md():
    # (c_t, c_n) = (0, 0.3) -> 0.954 m/s over ground; (-0.5, 0.9) -> infeasible.
    fm = ForecastMaps.without_obstacles(UniformCurrent((0.0, 0.3)))
    t = path_travel_times(straight((0, 0), (100, 0), 3)[None], 0.0, fm)
    assert 100.0 / t[0] == pytest.approx(np.sqrt(1 - 0.09), rel=1e-12)
    fm = ForecastMaps.without_obstacles(UniformCurrent((-0.5, 0.9)))
    assert np.isinf(path_travel_times(straight((0, 0), (100, 0), 3)[None], 0.0, fm)[0])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("current", [(-1.2, 0.0), (0.0, 1.1), (-0.9, 0.5)])
def test_current_the_vehicle_cannot_beat_is_infeasible(backend, current):
    fm = ForecastMaps.without_obstacles(UniformCurrent(current))
    ev = evaluate_paths(straight((0, 0), (100, 0), 11)[None], 0.0, fm, backend=backend)
    assert np.isinf(ev.time_s[0]) and ev.violation_m[0] == pytest.approx(100.0)
    assert np.isinf(path_travel_time_reference(straight((0, 0), (100, 0), 11), 0.0, fm))
    # Just beatable: head-on 0.99 m/s -> 1 % of the speed over ground.
    fm = ForecastMaps.without_obstacles(UniformCurrent((-0.99, 0.0)))
    t = path_travel_times(straight((0, 0), (100, 0), 11)[None], 0.0, fm, backend=backend)
    assert t[0] == pytest.approx(100.0 / 0.01, rel=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_path_through_a_land_cell_is_infeasible(backend):
    water = np.ones((100, 100), bool)
    water[50, 60] = False  # the cell [300, 305] x [250, 255]
    chart = Chart(water, (0.0, 0.0), 5.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    through = straight((100, 252), (500 - 1e-9, 252), 41)
    beside = straight((100, 257), (499, 257), 41)
    ev = evaluate_paths(np.stack((through, beside)), 0.0, fm, chart, backend=backend)
    assert np.isinf(ev.time_s[0]) and ev.time_s[1] == pytest.approx(399.0)
    # Exactly one 10 m segment crosses the cell -> graded violation of 10 m.
    assert ev.violation_m[0] == pytest.approx(10.0) and ev.violation_m[1] == 0
    assert np.isinf(path_travel_time_reference(through, 0.0, fm, chart))
    # The stand-in chart (duck-typed) gives the same verdicts.
    box = BoxChart(((300.0, 250.0, 305.0, 255.0),))
    ev2 = evaluate_paths(np.stack((through, beside)), 0.0, fm, box, backend=backend)
    np.testing.assert_array_equal(ev2.segment_ok, ev.segment_ok)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mode", ["piecewise", "continuous"])
def test_no_fly_disk_only_where_the_vehicle_is_not(backend, mode):
    # East along y = 0 at 1 m/s from x = 0; a disk of 10 m radius crossing the path
    # northwards at 1 m/s: at x = 200 m it is on the path at t = 0 (the vehicle is far)
    # and 200 m north when the vehicle passes (t = 200 s) -> feasible.
    n, T = 20, 50.0
    t = np.arange(n) * T
    v = np.array([[0.0, 1.0]])
    fm = ForecastMaps(
        ZeroCurrent(), 0.0, T, np.array([[200.0, 0.0]]) + v * t[:, None, None],
        np.broadcast_to(v, (n, 1, 2)).copy(), np.full((n, 1), 10.0),
    )  # fmt: skip
    settings = EvaluatorSettings(time_mode=mode)
    path = straight((0, 0), (400, 0), 81)
    assert path_travel_times(path[None], 0.0, fm, settings=settings, backend=backend)[0] == (
        pytest.approx(400.0)
    )
    # Starting 200 s later the disk is 400 m north at t = 200 s: still fine. The same disk
    # placed to arrive when the vehicle does (on the path at t = 200 s) -> infeasible.
    fm_hit = ForecastMaps(
        ZeroCurrent(), 0.0, T, np.array([[200.0, -200.0]]) + v * t[:, None, None],
        np.broadcast_to(v, (n, 1, 2)).copy(), np.full((n, 1), 10.0),
    )  # fmt: skip
    ev = evaluate_paths(path[None], 0.0, fm_hit, settings=settings, backend=backend)
    assert np.isinf(ev.time_s[0])
    assert np.isinf(path_travel_time_reference(path, 0.0, fm_hit, settings=settings))
    assert 0 < ev.violation_m[0] <= 40.0  # a few 5 m segments near x = 200 m


def test_map_index_advances_at_multiples_of_ts():
    # A time-step current is not a vortex field, so this runs the numpy evaluator; the
    # compiled one is held to the same reference on moving vortices below.
    backend = "numpy"
    # 100 m east in 10 m segments; current 1 m/s tailwind from t = 50 s on (so in maps whose
    # time is >= 50 s). Hand computation: segments entered before the first map time >= 50 s
    # take 10 s, later ones 5 s.
    path = straight((0, 0), (100, 0), 11)[None]
    cur = StepCurrent(50.0, (1.0, 0.0))
    for interval, t0, expected in ((50.0, 0.0, 75.0), (25.0, 0.0, 75.0), (60.0, 0.0, 80.0),
                                   (50.0, 30.0, 60.0), (40.0, 0.0, 90.0)):  # fmt: skip
        # T_s = 40: maps at 0, 40, 80 s; the entries at 0..70 s fall in maps 0 and 1 (map
        # times 0 and 40 s: still water), the entries at 80 and 85 s in map 2 (80 s: current
        # on), so 8 x 10 s + 2 x 5 s = 90 s (not the 70 s of continuous time).
        fm = ForecastMaps.without_obstacles(cur, interval_s=interval, n_maps=10)
        ev = evaluate_paths(path, t0, fm, backend=backend)
        ref = path_travel_time_reference(path[0], t0, fm)
        assert ev.time_s[0] == pytest.approx(ref, rel=1e-12)
        assert ev.time_s[0] == pytest.approx(expected, rel=1e-12)
        # The map in force at each entry is floor((t - t_map0) / T_s) (Eq. 28).
        j = np.floor(ev.entry_time_s[0] / interval)
        c = np.where(j * interval >= 50.0, 1.0, 0.0)
        np.testing.assert_allclose(ev.segment_time_s[0], 10.0 / (1.0 + c))
    # Continuous time: the current switches at exactly t = 50 s.
    fm = ForecastMaps.without_obstacles(cur, interval_s=60.0, n_maps=10)
    st = EvaluatorSettings(time_mode="continuous")
    assert path_travel_times(path, 0.0, fm, settings=st, backend="numpy")[0] == pytest.approx(75.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mode", ["piecewise", "continuous"])
@pytest.mark.parametrize("sample", ["midpoint", "start"])
def test_population_evaluator_matches_the_reference(backend, mode, sample):
    rng = np.random.default_rng(7)
    cur = MovingVortexField.constant_velocity(VORTICES)
    fm = moving_obstacle_maps(cur)
    water = np.ones((100, 100), bool)
    water[40:46, 10:20] = False
    water[60:62, 70:80] = False
    chart = Chart(water, (0.0, 0.0), 5.0)
    cps = np.concatenate(
        (rng.uniform(0, 500, (40, 5, 2)), 250 + rng.normal(0, 60, (40, 5, 2))), axis=0
    )
    paths = sample_paths((50, 50), (450, 400), np.clip(cps, 0, 500), n_samples=61).points
    st = EvaluatorSettings(time_mode=mode, current_sample=sample)
    fast = path_travel_times(paths, 12.5, fm, chart, st, backend=backend)
    ref = np.array([path_travel_time_reference(p, 12.5, fm, chart, st) for p in paths])
    np.testing.assert_array_equal(np.isfinite(fast), np.isfinite(ref))
    ok = np.isfinite(ref)
    assert ok.sum() >= 10 and (~ok).sum() >= 10  # both kinds are exercised
    np.testing.assert_allclose(fast[ok], ref[ok], rtol=1e-9)


def test_backends_agree_on_violation_and_segment_times():
    rng = np.random.default_rng(3)
    fm = moving_obstacle_maps(MovingVortexField.constant_velocity(VORTICES))
    chart = BoxChart(((200.0, 200.0, 260.0, 240.0),))
    paths = sample_paths((50, 50), (450, 400), rng.uniform(0, 500, (30, 5, 2))).points
    a = evaluate_paths(paths, 0.0, fm, chart, backend="numpy")
    b = evaluate_paths(paths, 0.0, fm, chart, backend="compiled")
    np.testing.assert_array_equal(a.segment_ok, b.segment_ok)
    np.testing.assert_allclose(a.violation_m, b.violation_m, rtol=1e-12)
    np.testing.assert_allclose(a.segment_time_s, b.segment_time_s, rtol=1e-10)
    assert np.all((a.violation_m > 0) == np.isinf(a.time_s))


def test_bad_settings_and_shapes():
    with pytest.raises(ValueError, match="time_mode"):
        EvaluatorSettings(time_mode="sometimes")
    with pytest.raises(ValueError, match="speed_mps"):
        EvaluatorSettings(speed_mps=0.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    with pytest.raises(ValueError, match="paths must have shape"):
        evaluate_paths(np.zeros((3, 1, 2)), 0.0, fm)
