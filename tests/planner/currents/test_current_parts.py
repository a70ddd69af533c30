"""Issue 11: background, tidal and gridded current fields, the netCDF reader, the mean-flow filter."""

import numpy as np
import pytest

from planner.currents.fields import (
    GriddedCurrent,
    LinearCurrent,
    MovingVortexField,
    ScalarGrid,
    SumCurrent,
    TidalConstituent,
    TidalCurrent,
)
from planner.currents.gridded import GriddedDataError, check_coverage, load_netcdf_current
from planner.forecast.maps import ForecastMaps
from planner.path.evaluate import (
    EvaluatorSettings,
    path_travel_time_reference,
    path_travel_times,
)
from planner.path.evaluate_kernel import vortex_table
from planner.tracking.background import MeanFlowFilter, MeanFlowSettings

xr = pytest.importorskip("xarray")


# ----------------------------------------------------------------------------- analytic fields
def test_linear_current_is_v0_plus_gradient_plus_trend():
    f = LinearCurrent((0.2, -0.1), ((1e-3, 2e-4), (-5e-4, 0.0)), (100.0, 50.0), (1e-4, 0.0), 10.0)
    v = f.velocity(np.array([[300.0, 150.0], [100.0, 50.0]]), np.array([110.0, 10.0]))
    # Hand computation: d = (200, 100): u = 0.2 + 0.2 + 0.02 + 1e-4*100, v = -0.1 - 0.1 + 0
    np.testing.assert_allclose(v[0], [0.43, -0.2], atol=1e-12)
    np.testing.assert_allclose(v[1], [0.2, -0.1], atol=1e-12)


def test_tidal_constituent_period_direction_phase():
    m2 = TidalConstituent.named("M2", 0.5, direction_deg=30.0, phase_deg=90.0)
    assert m2.period_s == pytest.approx(12.4206012 * 3600.0)
    tide = TidalCurrent((m2,))
    t_max = m2.period_s / 4.0  # φ = 90°: maximum flood a quarter period after t = 0
    v = tide.velocity(np.zeros(2), t_max)
    np.testing.assert_allclose(
        v, 0.5 * np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)]), atol=1e-12
    )
    np.testing.assert_allclose(tide.velocity(np.zeros(2), t_max + m2.period_s / 2), -v, atol=1e-12)
    np.testing.assert_allclose(tide.velocity(np.zeros(2), 0.0), 0.0, atol=1e-12)  # slack water
    with pytest.raises(ValueError, match="amplitude must be >= 0"):
        TidalConstituent.named("S2", -0.1)
    with pytest.raises(ValueError, match="unknown tidal constituent"):
        TidalConstituent.named("Z9", 0.1)


def test_tidal_sum_of_m2_and_s2_beats_at_the_spring_neap_period():
    m2 = TidalConstituent.named("M2", 0.3)
    s2 = TidalConstituent.named("S2", 0.1)
    tide = TidalCurrent((m2, s2))
    # Spring tide at t = 0 (both in phase): 0.4 m/s; half a beat period later: neap, 0.2 m/s.
    beat = 1.0 / (1.0 / s2.period_s - 1.0 / m2.period_s)
    assert tide.velocity(np.zeros(2), 0.0)[0] == pytest.approx(0.4)
    t = np.linspace(beat / 2 - 7 * 3600, beat / 2 + 7 * 3600, 20001)
    assert np.abs(tide.velocity(np.zeros((t.size, 2)), t)[:, 0]).max() == pytest.approx(
        0.2, abs=2e-3
    )


def test_tidal_shape_scales_the_stream():
    shape = ScalarGrid(
        np.array([0.0, 100.0]), np.array([0.0, 100.0]), np.array([[0.0, 1.0], [0.0, 1.0]])
    )
    tide = TidalCurrent((TidalConstituent.named("M2", 0.4),), shape)
    v = tide.velocity(np.array([[0.0, 50.0], [25.0, 50.0], [100.0, 0.0]]), 0.0)
    np.testing.assert_allclose(v[:, 0], [0.0, 0.1, 0.4], atol=1e-12)


# ----------------------------------------------------------------------------- gridded field
def _grid(rng):
    x = np.array([0.0, 100.0, 250.0, 400.0])
    y = np.array([-50.0, 60.0, 200.0])
    t = np.array([0.0, 600.0, 1800.0])
    u = rng.normal(size=(3, 3, 4))
    v = rng.normal(size=(3, 3, 4))
    return GriddedCurrent(x, y, t, u, v)


def test_gridded_exact_on_nodes_and_linear_between():
    g = _grid(np.random.default_rng(1))
    T, Y, X = np.meshgrid(g.t_s, g.y_m, g.x_m, indexing="ij")
    v = g.velocity(np.stack((X, Y), -1), T)
    np.testing.assert_allclose(v[..., 0], g.u, atol=1e-12)
    np.testing.assert_allclose(v[..., 1], g.v, atol=1e-12)
    # Between nodes: trilinear, computed by hand for one cell at fractions (0.3, 0.6, 0.25).
    wx, wy, wt = 0.3, 0.6, 0.25
    p = np.array([100.0 + wx * 150.0, 60.0 + wy * 140.0])
    tt = 600.0 + wt * 1200.0
    c = g.u[1:3, 1:3, 1:3]
    cx = c[..., 0] * (1 - wx) + c[..., 1] * wx
    cy = cx[:, 0] * (1 - wy) + cx[:, 1] * wy
    expected = cy[0] * (1 - wt) + cy[1] * wt
    assert g.velocity(p, tt)[0] == pytest.approx(expected, abs=1e-12)
    # Outside: the edge value is held (space and time).
    np.testing.assert_allclose(
        g.velocity(np.array([-500.0, -500.0]), -100.0), [g.u[0, 0, 0], g.v[0, 0, 0]]
    )
    np.testing.assert_allclose(
        g.velocity(np.array([900.0, 900.0]), 9e9), [g.u[-1, -1, -1], g.v[-1, -1, -1]]
    )


def test_gridded_matches_scipy_regular_grid_interpolator():
    from scipy.interpolate import RegularGridInterpolator

    g = _grid(np.random.default_rng(7))
    rgi = RegularGridInterpolator((g.t_s, g.y_m, g.x_m), np.stack((g.u, g.v), -1))
    rng = np.random.default_rng(8)
    pts = np.column_stack(
        (rng.uniform(0, 1800, 5000), rng.uniform(-50, 200, 5000), rng.uniform(0, 400, 5000))
    )
    ours = g.velocity(pts[:, [2, 1]], pts[:, 0])
    np.testing.assert_allclose(ours, rgi(pts), atol=1e-12)


def test_gridded_field_through_the_generic_evaluator_matches_the_reference():
    g = _grid(np.random.default_rng(2))
    g = GriddedCurrent(g.x_m, g.y_m, g.t_s, 0.2 * g.u, 0.2 * g.v)
    maps = ForecastMaps.without_obstacles(g, 0.0, 50.0, 30)
    rng = np.random.default_rng(3)
    paths = np.cumsum(rng.uniform(5, 40, size=(6, 12, 2)), axis=1)
    settings = EvaluatorSettings(speed_mps=1.0)
    fast = path_travel_times(paths, 0.0, maps, None, settings)
    ref = [path_travel_time_reference(p, 0.0, maps, None, settings) for p in paths]
    np.testing.assert_allclose(fast, ref, rtol=1e-9)


def test_forecast_background_fast_path_matches_the_reference():
    """Uniform + trend + vortices (the mean-flow forecast) gives the reference times."""
    st = np.array([[200.0, 150.0, 0.05, 0.0, 200.0, 50.0]])
    field = SumCurrent(
        (
            MovingVortexField(np.array([0.0, 2000.0]), np.stack([st, st + [[100, 0, 0, 0, 0, 0]]])),
            LinearCurrent((0.2, -0.1), rate_mps2=(1e-4, 5e-5), t_ref_s=0.0),
        )
    )
    assert vortex_table(field) is not None  # the compiled path takes it
    maps = ForecastMaps.without_obstacles(field, 0.0, 50.0, 30)
    rng = np.random.default_rng(4)
    paths = np.cumsum(rng.uniform(5, 40, size=(5, 15, 2)), axis=1)
    for mode in ("piecewise", "continuous"):
        settings = EvaluatorSettings(speed_mps=1.0, time_mode=mode)
        fast = path_travel_times(paths, 10.0, maps, None, settings)
        ref = [path_travel_time_reference(p, 10.0, maps, None, settings) for p in paths]
        np.testing.assert_allclose(fast, ref, rtol=1e-9)


# ----------------------------------------------------------------------------- netCDF reader
def _write(path, **kw):
    ds = xr.Dataset(kw.pop("data_vars"), coords=kw.pop("coords"))
    for name, attrs in kw.pop("attrs", {}).items():
        ds[name].attrs.update(attrs)
    ds.to_netcdf(path, engine="netcdf4")
    return path


def test_reads_xy_metres_hycom_names(tmp_path):
    x = np.array([0.0, 200.0, 400.0])
    y = np.array([0.0, 300.0])
    u = np.arange(6.0).reshape(2, 3) / 10
    f = _write(
        tmp_path / "a.nc",
        data_vars={"water_u": (("y", "x"), u), "water_v": (("y", "x"), -u)},
        coords={"x": x, "y": y},
        attrs={
            "water_u": {"units": "m/s"},
            "water_v": {"units": "m/s"},
            "x": {"units": "m"},
            "y": {"units": "m"},
        },
    )
    g = load_netcdf_current(f)
    np.testing.assert_allclose(g.velocity(np.array([200.0, 300.0]), 123.0), [0.4, -0.4])
    np.testing.assert_allclose(g.velocity(np.array([100.0, 150.0]), 0.0), [0.2, -0.2])  # linear


def test_reads_copernicus_lonlat_descending_time_and_depth(tmp_path):
    lon = np.array([121.0, 121.01, 121.02])
    lat = np.array([28.01, 28.0])  # north to south
    times = np.array(["2011-07-01T00:00", "2011-07-01T01:00"], dtype="datetime64[ns]")
    depth = np.array([0.5, 10.0])
    u = np.zeros((2, 2, 2, 3))
    u[1, 0, 1, 2] = 0.5  # t = 1 h, surface, lat 28.0 (south row), lon 121.02
    u[1, 1] = 9.0  # deeper level, never read
    f = _write(
        tmp_path / "c.nc",
        data_vars={
            "uo": (("time", "depth", "latitude", "longitude"), 100 * u),
            "vo": (("time", "depth", "latitude", "longitude"), 0 * u),
        },
        coords={"time": times, "depth": depth, "latitude": lat, "longitude": lon},
        attrs={"uo": {"units": "cm s-1"}, "vo": {"units": "cm/s"}},
    )
    g = load_netcdf_current(f, origin_lonlat=(121.0, 28.0), start_time="2011-07-01T00:30")
    assert g.t_s.tolist() == [-1800.0, 1800.0]
    assert g.y_m[0] == pytest.approx(0.0) and g.y_m[1] == pytest.approx(1109.0, rel=0.01)
    assert g.x_m[2] == pytest.approx(2 * 983.0, rel=0.01)  # 0.01° of longitude at 28° N
    node = np.array([g.x_m[2], 0.0])
    np.testing.assert_allclose(g.velocity(node, 1800.0), [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(g.velocity(node, 0.0), [0.25, 0.0], atol=1e-12)  # halfway in time


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("missing", "does not exist"),
        ("novar", "no current variables; accepted pairs: uo/vo, ugos/vgos, water_u/water_v, u/v"),
        ("units", "has units 'knots'; accepted: m s-1"),
        ("coords", "no horizontal coordinates"),
    ],
)
def test_reader_errors_are_one_line(tmp_path, case, message):
    x = np.array([0.0, 100.0])
    coords = {"x": x, "y": x}
    attrs = {"x": {"units": "m"}, "y": {"units": "m"}}
    z = np.zeros((2, 2))
    f = tmp_path / "bad.nc"
    if case == "novar":
        _write(f, data_vars={"temp": (("y", "x"), z)}, coords=coords, attrs=attrs)
    elif case == "units":
        _write(f, data_vars={"u": (("y", "x"), z), "v": (("y", "x"), z)}, coords=coords,
               attrs={**attrs, "u": {"units": "knots"}, "v": {"units": "knots"}})  # fmt: skip
    elif case == "coords":
        _write(f, data_vars={"u": (("a", "b"), z), "v": (("a", "b"), z)}, coords={"a": x, "b": x},
               attrs={"u": {"units": "m s-1"}, "v": {"units": "m s-1"}})  # fmt: skip
    with pytest.raises(GriddedDataError) as info:
        load_netcdf_current(f)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_coverage_check_names_the_missing_span():
    g = GriddedCurrent(np.array([0.0, 400.0]), np.array([0.0, 500.0]), np.array([0.0, 3600.0]),
                       np.zeros((2, 2, 2)), np.zeros((2, 2, 2)))  # fmt: skip
    check_coverage(g, (0.0, 0.0), (400.0, 500.0), 0.0, 3600.0)
    with pytest.raises(
        GriddedDataError, match=r"spans x \[0, 400\] m, the region needs \[0, 500\]"
    ):
        check_coverage(g, (0.0, 0.0), (500.0, 500.0), 0.0, 100.0)
    with pytest.raises(GriddedDataError, match="spans t"):
        check_coverage(g, (0.0, 0.0), (400.0, 500.0), -200.0, 3000.0)


# ----------------------------------------------------------------------------- mean-flow filter
def test_mean_flow_filter_recovers_a_constant_flow_with_the_closed_form_variance():
    rng = np.random.default_rng(5)
    truth = np.array([0.3, -0.15])
    sd = 0.02
    n = 40
    errs = []
    for _ in range(200):
        f = MeanFlowFilter(MeanFlowSettings(q=0.0, prior_trend_std_mps2=0.0))
        for k in range(n):
            f.update(10.0 * k, truth + rng.normal(0, sd, 2), np.eye(2) * sd * sd)
        errs.append(f.x[:2] - truth)
    errs = np.array(errs)
    # Zero trend, diffuse prior: the estimate is the sample mean, variance sd² / n per axis.
    expected_var = 1.0 / (1.0 / 1.0 + n / sd**2)
    assert np.var(errs, axis=0) == pytest.approx([expected_var] * 2, rel=0.25)
    assert f.velocity_std(f.t_s)[0] == pytest.approx(np.sqrt(expected_var), rel=1e-9)


def test_mean_flow_filter_tracks_a_trend_and_forecasts_it_linearly():
    rng = np.random.default_rng(6)
    f = MeanFlowFilter(MeanFlowSettings(q=1e-7, prior_trend_std_mps2=1e-3))
    rate = np.array([2e-4, -1e-4])
    for k in range(60):
        t = 10.0 * k
        f.update(t, np.array([0.1, 0.2]) + rate * t + rng.normal(0, 0.005, 2), np.eye(2) * 0.005**2)
    x, _ = f.predicted(590.0)
    np.testing.assert_allclose(x[2:], rate, atol=2e-5)
    fc = f.forecast_field(590.0)
    v0, v1 = fc.velocity(np.zeros(2), 590.0), fc.velocity(np.zeros(2), 1590.0)
    np.testing.assert_allclose(v1 - v0, 1000.0 * x[2:], atol=1e-12)
    frozen = f.forecast_field(590.0, with_trend=False)
    np.testing.assert_allclose(frozen.velocity(np.zeros(2), 1590.0), v0, atol=1e-12)
