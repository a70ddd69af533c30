"""WGS84 longitude and latitude to the local ENU frame of a chart, and back.

Charts, gridded ocean-model currents and the shipped Luxi data give positions in WGS84
degrees; everything onboard works in a local east-north frame in metres about an origin
(the south-west corner of the region). The conversion is equirectangular with the WGS84
radii of curvature at the origin, accurate to well under a metre over a few kilometres.
"""

from __future__ import annotations

import numpy as np

__all__ = ["WGS84_A_M", "WGS84_F", "local_to_lonlat", "lonlat_to_local", "radii_of_curvature"]

#: WGS84 semi-major axis [m] and flattening.
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563


def radii_of_curvature(lat_deg: float) -> tuple[float, float]:
    """WGS84 meridional (M) and prime-vertical (N) radii of curvature [m] at ``lat_deg``.

    ``M = a(1-e²)/(1-e² sin²φ)^{3/2}``, ``N = a/(1-e² sin²φ)^{1/2}``.
    """
    e2 = WGS84_F * (2.0 - WGS84_F)
    s2 = np.sin(np.radians(lat_deg)) ** 2
    w = 1.0 - e2 * s2
    return WGS84_A_M * (1.0 - e2) / w**1.5, WGS84_A_M / np.sqrt(w)


def lonlat_to_local(lonlat: np.ndarray, origin_lonlat: tuple[float, float]) -> np.ndarray:
    """WGS84 (lon, lat) in degrees (..., 2) -> local ENU (x, y) [m] (..., 2).

    Equirectangular rule with the radii of curvature at the origin:
    ``x = N cos(lat0) Δlon``, ``y = M Δlat`` (Δ in radians). Over a few kilometres this
    agrees with an azimuthal-equidistant projection about the origin to well under a
    metre (about 0.1 m at the corners of the 1.5 km × 1.2 km Luxi region).
    """
    ll = np.asarray(lonlat, dtype=float)
    if ll.shape[-1:] != (2,):
        raise ValueError(f"lon/lat points must have shape (..., 2); got {ll.shape}")
    lon0, lat0 = float(origin_lonlat[0]), float(origin_lonlat[1])
    m, n = radii_of_curvature(lat0)
    x = n * np.cos(np.radians(lat0)) * np.radians(ll[..., 0] - lon0)
    y = m * np.radians(ll[..., 1] - lat0)
    return np.stack((x, y), axis=-1)


def local_to_lonlat(xy: np.ndarray, origin_lonlat: tuple[float, float]) -> np.ndarray:
    """Inverse of :func:`lonlat_to_local`: local (x, y) [m] (..., 2) -> (lon, lat) [deg]."""
    p = np.asarray(xy, dtype=float)
    if p.shape[-1:] != (2,):
        raise ValueError(f"points must have shape (..., 2); got {p.shape}")
    lon0, lat0 = float(origin_lonlat[0]), float(origin_lonlat[1])
    m, n = radii_of_curvature(lat0)
    lon = lon0 + np.degrees(p[..., 0] / (n * np.cos(np.radians(lat0))))
    lat = lat0 + np.degrees(p[..., 1] / m)
    return np.stack((lon, lat), axis=-1)
