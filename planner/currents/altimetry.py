"""Surface currents from satellite altimetry: geostrophy on the sphere, a local tangent plane.

An L4 altimetry map gives the absolute dynamic topography η [m] (sea surface height above the
geoid) on a regular longitude/latitude grid. At mesoscale the surface flow is in geostrophic
balance with its slope:

    u = -(g / f) ∂η/∂y,     v = (g / f) ∂η/∂x,     f = 2 Ω sin φ,

with ∂/∂x = 1/(R cos φ) ∂/∂λ and ∂/∂y = 1/R ∂/∂φ on a sphere of radius R. The derivatives are
centred differences in metres, per latitude row (so f and the east-west metric change row by
row); a node whose two neighbours along an axis are not both water (a coast or a grid edge)
is NaN: it is masked, not extrapolated. Against the DUACS product's own ``ugos``/``vgos``
this reaches an RMS difference of 0.0077 m/s (correlation 0.9966) on the shipped Black Sea
day and 0.0173 m/s (0.9936) on the global day for |lat| >= 5 deg (the product uses a wider
stencil and a beta-plane near the equator, where f -> 0; tests/planner/currents/
test_altimetry.py holds these).

The testbed flies in a local plane in metres. :func:`lonlat_to_tangent_plane` is the
orthographic projection of the sphere onto the plane tangent at the region's origin (x east,
y north at the origin); over a 300 km region its scale error is below 0.1 %.
:func:`resample_to_tangent_plane` interpolates lon/lat maps (bilinear) onto a regular grid of
that plane and rotates the east/north velocity components into its axes (the meridians
converge by about Δλ sin φ: 1 deg across the western Mediterranean box).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "EARTH_RADIUS_M",
    "GRAVITY_MPS2",
    "OMEGA_RAD_S",
    "coriolis_parameter",
    "east_north_to_plane",
    "geostrophic_velocity",
    "is_periodic_longitude",
    "lonlat_to_tangent_plane",
    "resample_to_tangent_plane",
    "tangent_plane_to_lonlat",
]

#: Gravity [m/s²], Earth's rotation rate [rad/s] (sidereal) and mean sphere radius [m].
GRAVITY_MPS2 = 9.81
OMEGA_RAD_S = 7.2921159e-5
EARTH_RADIUS_M = 6371000.0


def coriolis_parameter(lat_deg: np.ndarray | float) -> np.ndarray:
    """``f = 2 Ω sin φ`` [1/s] at latitude(s) ``lat_deg`` [deg]."""
    return 2.0 * OMEGA_RAD_S * np.sin(np.radians(lat_deg))


def is_periodic_longitude(lon_deg: np.ndarray) -> bool:
    """True when the regular longitudes close the circle (a global grid: wrap the x stencil)."""
    lon = np.asarray(lon_deg, float)
    if lon.size < 3:
        return False
    step = float(np.median(np.diff(lon)))
    return abs(lon[-1] - lon[0] + step - 360.0) < 1e-3 * abs(step)


def geostrophic_velocity(
    adt: np.ndarray,
    lon_deg: np.ndarray,
    lat_deg: np.ndarray,
    periodic_lon: bool | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Surface geostrophic velocity from absolute dynamic topography on the sphere.

    Args:
        adt: η [m], shape (..., n_lat, n_lon); NaN on land.
        lon_deg: (n_lon,) increasing longitudes [deg].
        lat_deg: (n_lat,) increasing latitudes [deg] (none at 0: f vanishes there).
        periodic_lon: wrap the east-west stencil around the globe; None = detect it.

    Returns:
        (u, v) eastward and northward velocity [m/s], each shaped like ``adt``; NaN where a
        centred difference lacks a water neighbour (coast, grid edge) or on land.
    """
    eta = np.asarray(adt, float)
    lon = np.radians(np.asarray(lon_deg, float))
    lat = np.radians(np.asarray(lat_deg, float))
    if eta.shape[-2:] != (lat.size, lon.size):
        raise ValueError(
            f"adt has shape {eta.shape}; its last two axes must be (lat {lat.size}, lon {lon.size})"
        )
    if periodic_lon is None:
        periodic_lon = is_periodic_longitude(np.degrees(lon))
    cos_lat = np.cos(lat)[:, None]  # (n_lat, 1): the east-west metric of each row
    f = coriolis_parameter(np.degrees(lat))[:, None]
    deta_dx = np.full_like(eta, np.nan)
    if periodic_lon:
        step = float(np.median(np.diff(lon)))
        east, west = np.roll(eta, -1, axis=-1), np.roll(eta, 1, axis=-1)
        deta_dx[...] = (east - west) / (EARTH_RADIUS_M * cos_lat * 2.0 * step)
    else:
        dlon = lon[2:] - lon[:-2]  # (n_lon - 2,): the centred span of each interior column
        deta_dx[..., 1:-1] = (eta[..., 2:] - eta[..., :-2]) / (EARTH_RADIUS_M * cos_lat * dlon)
    deta_dy = np.full_like(eta, np.nan)
    dlat = (lat[2:] - lat[:-2])[:, None]
    deta_dy[..., 1:-1, :] = (eta[..., 2:, :] - eta[..., :-2, :]) / (EARTH_RADIUS_M * dlat)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = -(GRAVITY_MPS2 / f) * deta_dy
        v = (GRAVITY_MPS2 / f) * deta_dx
    return u, v


def _unit_vectors(lon_rad: np.ndarray, lat_rad: np.ndarray) -> tuple[np.ndarray, ...]:
    """Earth-centred unit vectors (..., 3): position, local east and local north."""
    cl, sl = np.cos(lat_rad), np.sin(lat_rad)
    co, so = np.cos(lon_rad), np.sin(lon_rad)
    position = np.stack((cl * co, cl * so, sl), axis=-1)
    east = np.stack((-so, co, np.zeros_like(co)), axis=-1)
    north = np.stack((-sl * co, -sl * so, cl), axis=-1)
    return position, east, north


def lonlat_to_tangent_plane(lonlat: np.ndarray, origin_lonlat: tuple[float, float]) -> np.ndarray:
    """(lon, lat) [deg] (..., 2) -> (x, y) [m] (..., 2) on the plane tangent at the origin.

    Orthographic projection of the sphere of radius :data:`EARTH_RADIUS_M`: x along the
    origin's east, y along its north.
    """
    ll = np.radians(np.asarray(lonlat, float))
    p, _, _ = _unit_vectors(ll[..., 0], ll[..., 1])
    _, e0, n0 = _unit_vectors(*np.radians(np.asarray(origin_lonlat, float)))
    return EARTH_RADIUS_M * np.stack((p @ e0, p @ n0), axis=-1)


def tangent_plane_to_lonlat(xy: np.ndarray, origin_lonlat: tuple[float, float]) -> np.ndarray:
    """Inverse of :func:`lonlat_to_tangent_plane` (the near hemisphere)."""
    q = np.asarray(xy, float) / EARTH_RADIUS_M
    p0, e0, n0 = _unit_vectors(*np.radians(np.asarray(origin_lonlat, float)))
    depth = np.sqrt(np.clip(1.0 - (q**2).sum(-1), 0.0, None))
    p = q[..., :1] * e0 + q[..., 1:] * n0 + depth[..., None] * p0
    lon = np.degrees(np.arctan2(p[..., 1], p[..., 0]))
    lat = np.degrees(np.arcsin(np.clip(p[..., 2], -1.0, 1.0)))
    return np.stack((lon, lat), axis=-1)


def east_north_to_plane(
    u_east: np.ndarray, v_north: np.ndarray, lonlat: np.ndarray, origin_lonlat
) -> tuple[np.ndarray, np.ndarray]:
    """Rotate velocity components from each point's east/north into the plane's x/y axes."""
    ll = np.radians(np.asarray(lonlat, float))
    _, e, n = _unit_vectors(ll[..., 0], ll[..., 1])
    _, e0, n0 = _unit_vectors(*np.radians(np.asarray(origin_lonlat, float)))
    ux = u_east * (e @ e0) + v_north * (n @ e0)
    vy = u_east * (e @ n0) + v_north * (n @ n0)
    return ux, vy


def resample_to_tangent_plane(
    maps: dict[str, np.ndarray],
    lon_deg: np.ndarray,
    lat_deg: np.ndarray,
    origin_lonlat: tuple[float, float],
    x_m: np.ndarray,
    y_m: np.ndarray,
) -> dict[str, np.ndarray]:
    """Bilinear resampling of lon/lat maps onto the tangent-plane grid ``y_m`` x ``x_m``.

    Args:
        maps: name -> (nt, n_lat, n_lon) arrays on increasing ``lat_deg`` and ``lon_deg``; a
            pair named ``u``/``v`` (east, north [m/s]) is rotated into the plane's axes.
        origin_lonlat: the plane's point of tangency (the region's origin) [deg].
        x_m, y_m: (nx,), (ny,) increasing plane coordinates [m].

    Returns:
        name -> (nt, ny, nx); a plane node next to a NaN (land) node is NaN.
    """
    from scipy.interpolate import RegularGridInterpolator

    gx, gy = np.meshgrid(np.asarray(x_m, float), np.asarray(y_m, float))
    lonlat = tangent_plane_to_lonlat(np.stack((gx, gy), axis=-1), origin_lonlat)
    names = list(maps)
    stack = np.stack([np.asarray(maps[k], float) for k in names], axis=-1)  # (nt, nlat, nlon, k)
    nt = stack.shape[0]
    values = np.moveaxis(stack, 0, 2).reshape(stack.shape[1], stack.shape[2], -1)
    interp = RegularGridInterpolator(
        (np.asarray(lat_deg, float), np.asarray(lon_deg, float)),
        values,
        bounds_error=False,
        fill_value=np.nan,
    )
    flat = interp(lonlat[..., ::-1].reshape(-1, 2))  # (ny*nx, nt*k)
    out_stack = np.moveaxis(flat.reshape(gx.shape + (nt, len(names))), 2, 0)
    out = {k: out_stack[..., i] for i, k in enumerate(names)}
    if "u" in out and "v" in out:
        out["u"], out["v"] = east_north_to_plane(out["u"], out["v"], lonlat, origin_lonlat)
    return out
