"""Geostrophy from altimetry vs the DUACS product's own ugos/vgos, closed forms, the plane."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.resources import models_dir
from planner.currents.altimetry import (
    EARTH_RADIUS_M,
    GRAVITY_MPS2,
    OMEGA_RAD_S,
    east_north_to_plane,
    geostrophic_velocity,
    lonlat_to_tangent_plane,
    resample_to_tangent_plane,
    tangent_plane_to_lonlat,
)
from planner.currents.gridded import load_netcdf_current

xr = pytest.importorskip("xarray")
DATA = models_dir() / "currents" / "med_2005"
BLACK_SEA = DATA / "dt_blacksea_allsat_phy_l4_20160707_20200801.nc"
GLOBAL = DATA / "nrt_global_allsat_phy_l4_20190223_20190226.nc"


def _against_product(path, min_abs_lat: float = 0.0) -> tuple[float, float, int]:
    """RMS difference [m/s] and correlation of (u, v) against the file's ugos/vgos."""
    with xr.open_dataset(path) as ds:
        lon = ds.longitude.values.astype(float)
        lat = ds.latitude.values.astype(float)
        u, v = geostrophic_velocity(ds.adt.values[0], lon, lat)
        ug, vg = ds.ugos.values[0], ds.vgos.values[0]
    keep = np.isfinite(u) & np.isfinite(v) & np.isfinite(ug) & np.isfinite(vg)
    keep &= np.abs(lat)[:, None] >= min_abs_lat
    ours = np.concatenate((u[keep], v[keep]))
    theirs = np.concatenate((ug[keep], vg[keep]))
    rms = float(np.sqrt(np.mean((ours - theirs) ** 2)))
    return rms, float(np.corrcoef(ours, theirs)[0, 1]), int(keep.sum())


def test_black_sea_day_matches_the_products_geostrophy():
    rms, corr, n = _against_product(BLACK_SEA)
    assert n > 2500  # the water nodes with both stencils complete
    assert rms <= 0.0080  # measured 0.0077 m/s
    assert corr >= 0.9963  # measured 0.9966


def test_global_day_matches_away_from_the_equator():
    rms, corr, n = _against_product(GLOBAL, min_abs_lat=5.0)
    assert n > 500_000
    assert rms <= 0.0175  # measured 0.0173 m/s
    assert corr >= 0.9933  # measured 0.9936


def test_a_meridional_slope_gives_the_closed_form_per_row():
    """η = a φ (a in m/rad): u = -g a / (R f(φ)) on every row, v = 0."""
    lat = np.array([20.0, 30.0, 40.0, 50.0, 60.0])
    lon = np.array([0.0, 1.0, 2.0, 3.0])
    a = 0.5  # m per radian of latitude
    eta = a * np.radians(lat)[:, None] * np.ones((1, lon.size))
    u, v = geostrophic_velocity(eta, lon, lat)
    f = 2.0 * OMEGA_RAD_S * np.sin(np.radians(lat[1:-1]))
    expected = -GRAVITY_MPS2 * a / (EARTH_RADIUS_M * f)
    np.testing.assert_allclose(u[1:-1, 1:-1], expected[:, None] * np.ones((1, 2)), rtol=1e-12)
    np.testing.assert_allclose(v[1:-1, 1:-1], 0.0, atol=1e-15)
    assert np.isnan(u[0]).all() and np.isnan(v[:, 0]).all()  # no one-sided edge values


def test_a_zonal_slope_gives_northward_flow_scaled_by_cos_lat():
    """η = b λ (b in m/rad): v = g b / (f R cos φ) > 0 in the north, u = 0."""
    lat = np.array([30.0, 35.0, 40.0, 45.0])
    lon = np.linspace(10.0, 14.0, 5)
    b = 0.2
    eta = b * np.radians(lon)[None, :] * np.ones((lat.size, 1))
    u, v = geostrophic_velocity(eta, lon, lat)
    phi = np.radians(lat[1:-1])
    expected = GRAVITY_MPS2 * b / (2 * OMEGA_RAD_S * np.sin(phi) * EARTH_RADIUS_M * np.cos(phi))
    np.testing.assert_allclose(v[1:-1, 1:-1], expected[:, None] * np.ones((1, 3)), rtol=1e-12)
    np.testing.assert_allclose(u[1:-1, 1:-1], 0.0, atol=1e-15)


def test_land_masks_the_coast_nodes():
    lat = np.linspace(40.0, 41.0, 6)
    lon = np.linspace(5.0, 6.0, 6)
    eta = np.linspace(0, 0.1, 36).reshape(6, 6)
    eta[3, 3] = np.nan
    u, v = geostrophic_velocity(eta, lon, lat)
    assert np.isnan(u[2, 3]) and np.isnan(u[4, 3]) and np.isfinite(u[2, 2])
    assert np.isnan(v[3, 2]) and np.isnan(v[3, 4]) and np.isfinite(v[2, 2])


def test_reader_takes_ugos_vgos_as_they_come_and_adt_through_geostrophy(tmp_path):
    origin = (27.0, 40.0)
    product = load_netcdf_current(BLACK_SEA, origin_lonlat=origin)
    with xr.open_dataset(BLACK_SEA) as ds:
        ug = np.nan_to_num(ds.ugos.values[0])
        lon = ds.longitude.values.astype(float)
        lat = ds.latitude.values.astype(float)
        u_ours, _ = geostrophic_velocity(ds.adt.values[0], lon, lat)
        ds[["adt"]].to_netcdf(tmp_path / "adt_only.nc")
    np.testing.assert_array_equal(product.u[0], ug)  # exactly at the nodes
    from_adt = load_netcdf_current(tmp_path / "adt_only.nc", origin_lonlat=origin)
    np.testing.assert_allclose(from_adt.u[0], np.nan_to_num(u_ours), atol=1e-15)
    assert from_adt.x_m.size == lon.size and from_adt.y_m.size == lat.size


def test_tangent_plane_round_trip_and_distances():
    origin = (5.0, 37.5)
    pts = np.array([[5.0, 37.5], [6.5, 37.5], [5.0, 38.8], [7.0, 36.4]])
    xy = lonlat_to_tangent_plane(pts, origin)
    np.testing.assert_allclose(xy[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(tangent_plane_to_lonlat(xy, origin), pts, atol=1e-10)
    # Great-circle distance from the origin vs the plane's radius: orthographic r = R sin(c).
    lat0, lon0 = np.radians(origin[1]), np.radians(origin[0])
    la, lo = np.radians(pts[1:, 1]), np.radians(pts[1:, 0])
    c = np.arccos(np.sin(lat0) * np.sin(la) + np.cos(lat0) * np.cos(la) * np.cos(lo - lon0))
    np.testing.assert_allclose(np.hypot(*xy[1:].T), EARTH_RADIUS_M * np.sin(c), rtol=1e-10)
    assert np.all(np.abs(np.sin(c) / c - 1.0) < 1e-3)  # < 0.1 % scale error within 200 km


def test_rotation_into_the_plane_follows_the_meridian_convergence():
    origin = (5.0, 37.5)
    east, north = east_north_to_plane(np.array([1.0]), np.array([0.0]), [[5.0, 37.5]], origin)
    np.testing.assert_allclose([east[0], north[0]], [1.0, 0.0], atol=1e-12)
    # 2 deg east of the origin the meridian leans toward the pole (up and west in the plane),
    # so the local east turns counter-clockwise by about Δλ sin φ.
    east, north = east_north_to_plane(np.array([1.0]), np.array([0.0]), [[7.0, 37.5]], origin)
    angle = np.degrees(np.arctan2(north[0], east[0]))
    assert angle == pytest.approx(2.0 * np.sin(np.radians(37.5)), rel=0.02)
    assert np.hypot(east[0], north[0]) == pytest.approx(1.0, abs=1e-3)


def test_resampling_is_exact_on_a_field_linear_in_lon_lat():
    lat = np.linspace(36.0, 39.0, 25)
    lon = np.linspace(3.0, 7.0, 33)
    origin = (5.0, 37.5)
    eta = (0.1 * lon[None, :] + 0.05 * lat[:, None])[None]
    x = np.linspace(-50e3, 50e3, 5)
    out = resample_to_tangent_plane({"adt": eta}, lon, lat, origin, x, x)
    gx, gy = np.meshgrid(x, x)
    ll = tangent_plane_to_lonlat(np.stack((gx, gy), -1), origin)
    np.testing.assert_allclose(out["adt"][0], 0.1 * ll[..., 0] + 0.05 * ll[..., 1], atol=1e-12)
