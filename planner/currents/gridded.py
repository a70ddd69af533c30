"""Read an ocean-model current forecast from a CF netCDF file into a :class:`GriddedCurrent`.

What is accepted (checked in this order; each failure is one :class:`GriddedDataError`
line that names the file, the problem and what is accepted):

* velocity variables, the first pair found of ``uo``/``vo`` (Copernicus Marine),
  ``ugos``/``vgos`` (the Copernicus SEALEVEL altimetry products' geostrophic velocity),
  ``water_u``/``water_v`` (HYCOM) or ``u``/``v``; eastward and northward components;
  else ``adt`` alone (absolute dynamic topography [m] on a lon/lat grid), turned into the
  surface geostrophic velocity by :func:`planner.currents.altimetry.geostrophic_velocity`;
* their ``units``: metres per second (``m s-1``, ``m/s``, ``m s**-1``, ``m.s-1``,
  ``meter second-1``, ``meters/second``) or centimetres per second (``cm s-1``, ``cm/s``,
  scaled by 0.01);
* horizontal coordinates ``longitude``/``latitude`` (or ``lon``/``lat``) in degrees,
  converted to the chart's local metres with :func:`planner.chart.lonlat.lonlat_to_local` about the
  chart's origin (needs ``origin_lonlat``), or ``x``/``y`` in metres (``units`` ``m``);
  either may be ascending or descending;
* optionally a ``time`` axis (CF ``... since ...`` units, decoded by xarray); mission time
  ``t = 0`` is ``start_time`` (an ISO date-time; default: the file's first time);
* optionally a ``depth`` axis: the shallowest level is used (the vehicle runs near the
  surface in the scenarios here); any other extra axis is rejected.

Missing values (land cells in an ocean model) become 0 m/s: the chart keeps the vehicle off
land, and a NaN would poison the interpolation of the water cells next to it.

Interpolation and extrapolation: linear in x, y and t between nodes (exact on nodes);
outside the grid the edge value is held (no extrapolation of a trend), before the first time
and after the last time the first / last slice is held. :func:`check_coverage` makes a
scenario refuse a file that does not cover its region and mission time, so holding only ever
applies beyond the region or past the planner's horizon.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.chart.lonlat import lonlat_to_local
from planner.currents.altimetry import geostrophic_velocity, resample_to_tangent_plane
from planner.currents.fields import GriddedCurrent

__all__ = [
    "AltimetryMaps",
    "GriddedDataError",
    "check_coverage",
    "load_altimetry_maps",
    "load_netcdf_current",
]

VARIABLE_PAIRS = (("uo", "vo"), ("ugos", "vgos"), ("water_u", "water_v"), ("u", "v"))
_MPS_UNITS = {"m s-1", "m/s", "m s**-1", "m.s-1", "m s^-1", "meter second-1", "meters/second",
              "meter/second", "metre/second", "metres/second", "m sec-1"}  # fmt: skip
_CMPS_UNITS = {"cm s-1", "cm/s", "cm s**-1", "cm.s-1", "centimeter/second"}


class GriddedDataError(ValueError):
    """A gridded current file the user must fix; its message is one line."""


def _units_scale(path: Path, name: str, units: str | None) -> float:
    u = (units or "").strip().lower()
    if u in _MPS_UNITS:
        return 1.0
    if u in _CMPS_UNITS:
        return 0.01
    raise GriddedDataError(
        f"{path}: variable {name!r} has units {units!r}; accepted: m s-1 (m/s) or cm s-1"
    )


def _coord(ds, names: tuple[str, ...]):
    for n in names:
        if n in ds.variables or n in ds.coords:
            return n
    return None


def _open_dataset(path: Path):
    import xarray as xr

    if not path.is_file():
        raise GriddedDataError(f"gridded current file {str(path)!r} does not exist")
    try:
        return xr.open_dataset(path)
    except Exception as exc:  # netCDF4 / h5netcdf raise many types
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise GriddedDataError(f"{path}: not a readable netCDF file ({first})") from None


def _velocity_names(path: Path, ds) -> tuple[str, str | None]:
    """The velocity pair to read, or ``("adt", None)`` for a sea-level map (geostrophy)."""
    pair = next((p for p in VARIABLE_PAIRS if p[0] in ds and p[1] in ds), None)
    if pair is not None:
        return pair
    if "adt" in ds:
        return "adt", None
    found = ", ".join(sorted(str(v) for v in ds.data_vars)) or "none"
    raise GriddedDataError(
        f"{path}: no current variables; accepted pairs: "
        + ", ".join("/".join(p) for p in VARIABLE_PAIRS)
        + f", or adt alone (geostrophy) (found: {found})"
    )


def _horizontal_dims(path: Path, ds, origin_lonlat) -> tuple[tuple[str, str], bool]:
    """(y-like, x-like) dimension names and whether they are latitude/longitude."""
    lon = _coord(ds, ("longitude", "lon"))
    lat = _coord(ds, ("latitude", "lat"))
    xn, yn = _coord(ds, ("x",)), _coord(ds, ("y",))
    if lon and lat:
        if origin_lonlat is None:
            raise GriddedDataError(
                f"{path}: a lon/lat grid needs the chart's origin "
                "(scenario.chart_origin_lonlat or a named chart)"
            )
        return (lat, lon), True
    if xn and yn:
        for n in (xn, yn):
            units = str(ds[n].attrs.get("units", "")).strip().lower()
            if units not in ("m", "meter", "meters", "metre", "metres"):
                raise GriddedDataError(
                    f"{path}: coordinate {n!r} has units {units or None!r}; accepted: m"
                )
        return (yn, xn), False
    raise GriddedDataError(
        f"{path}: no horizontal coordinates; accepted: longitude/latitude (lon/lat) "
        "in degrees or x/y in metres"
    )


def _read_map(path: Path, ds, name: str, t_name, h_dims) -> np.ndarray:
    """Variable ``name`` as a float (nt, ny, nx) array (shallowest depth; nt = 1 if steady)."""
    da = ds[name]
    depth = _coord(ds, ("depth", "lev", "z"))
    if depth and depth in da.dims:
        da = da.isel({depth: int(np.argmin(np.abs(ds[depth].values)))})
    dims = ((t_name,) if t_name and t_name in da.dims else ()) + tuple(h_dims)
    extra = [d for d in da.dims if d not in dims]
    if extra or len(da.dims) != len(dims):
        raise GriddedDataError(
            f"{path}: variable {name!r} has dimensions {tuple(da.dims)}; accepted: "
            "(time,) (depth,) latitude, longitude or (time,) y, x"
        )
    values = np.asarray(da.transpose(*dims).values, dtype=float)
    return values if len(dims) == 3 else values[None]


def _time_axis_s(path: Path, ds, t_name, var: str, start_time: str | None) -> np.ndarray:
    """Mission time [s] of each slice of ``var`` (t = 0 at ``start_time``)."""
    if not (t_name and t_name in ds[var].dims):
        return np.zeros(1)
    times = ds[t_name].values
    if np.issubdtype(times.dtype, np.datetime64):
        t0 = np.datetime64(start_time) if start_time else times[0]
        return np.asarray((times - t0) / np.timedelta64(1, "s"), dtype=float)
    if start_time:
        raise GriddedDataError(f"{path}: start_time needs a CF time axis ('<unit> since <date>')")
    t_s = times.astype(float)
    return np.asarray(t_s - t_s[0], dtype=float)


def _surface_velocity(path: Path, ds, names, t_name, h_dims, is_lonlat: bool):
    """(u, v) [m/s] as (nt, ny, nx): the file's pair, or the geostrophy of its ``adt``."""
    u_name, v_name = names
    if v_name is None:
        if not is_lonlat:
            raise GriddedDataError(f"{path}: adt needs a longitude/latitude grid (geostrophy)")
        scale = _height_scale(path, ds["adt"].attrs.get("units"))
        eta = _read_map(path, ds, "adt", t_name, h_dims) * scale
        lat = np.asarray(ds[h_dims[0]].values, float)
        lon = np.asarray(ds[h_dims[1]].values, float)
        return geostrophic_velocity(eta, lon, lat)
    scale_u = _units_scale(path, u_name, ds[u_name].attrs.get("units"))
    scale_v = _units_scale(path, v_name, ds[v_name].attrs.get("units"))
    u = _read_map(path, ds, u_name, t_name, h_dims) * scale_u
    v = _read_map(path, ds, v_name, t_name, h_dims) * scale_v
    return u, v


def _height_scale(path: Path, units: str | None) -> float:
    u = (units or "").strip().lower()
    if u in ("m", "meter", "meters", "metre", "metres"):
        return 1.0
    if u in ("cm", "centimeter", "centimeters"):
        return 0.01
    raise GriddedDataError(f"{path}: variable 'adt' has units {units!r}; accepted: m or cm")


def _sorted_axes(path: Path, u, v, x_m, y_m, t_s):
    """Sort every axis ascending (latitude is often stored north to south)."""
    for axis, coord in ((2, x_m), (1, y_m), (0, t_s)):
        if coord.size > 1 and np.any(np.diff(coord) <= 0):
            order = np.argsort(coord)
            if np.any(np.diff(coord[order]) <= 0):
                raise GriddedDataError(f"{path}: repeated coordinate values on axis {axis}")
            u, v = np.take(u, order, axis=axis), np.take(v, order, axis=axis)
            if axis == 2:
                x_m = x_m[order]
            elif axis == 1:
                y_m = y_m[order]
            else:
                t_s = t_s[order]
    return u, v, x_m, y_m, t_s


def load_netcdf_current(
    path: str | Path,
    origin_lonlat: tuple[float, float] | None = None,
    start_time: str | None = None,
) -> GriddedCurrent:
    """Open ``path`` and return its surface current as a :class:`GriddedCurrent`.

    Args:
        path: a CF netCDF file (see the module docstring for what it must hold).
        origin_lonlat: (lon, lat) [deg] of the chart's local origin; needed for lon/lat grids.
        start_time: ISO date-time of mission ``t = 0``; None = the file's first time.

    Returns:
        The field on (t, y, x) nodes: x, y [m] in the chart frame, t [s] mission time.

    Raises:
        GriddedDataError: one line (missing file or variable, wrong units, bad axes).
    """
    path = Path(path)
    with _open_dataset(path) as ds:
        names = _velocity_names(path, ds)
        h_dims, is_lonlat = _horizontal_dims(path, ds, origin_lonlat)
        t_name = _coord(ds, ("time",))
        u, v = _surface_velocity(path, ds, names, t_name, h_dims, is_lonlat)
        ycoord = np.asarray(ds[h_dims[0]].values, dtype=float)
        xcoord = np.asarray(ds[h_dims[1]].values, dtype=float)
        t_s = _time_axis_s(path, ds, t_name, names[0], start_time)
    if is_lonlat:
        assert origin_lonlat is not None  # checked with the axes above
        o = (float(origin_lonlat[0]), float(origin_lonlat[1]))
        x_m = lonlat_to_local(np.column_stack((xcoord, np.full_like(xcoord, o[1]))), o)[:, 0]
        y_m = lonlat_to_local(np.column_stack((np.full_like(ycoord, o[0]), ycoord)), o)[:, 1]
    else:
        x_m, y_m = xcoord, ycoord
    u, v, x_m, y_m, t_s = _sorted_axes(path, u, v, x_m, y_m, t_s)
    if x_m.size < 2 or y_m.size < 2:
        raise GriddedDataError(f"{path}: the grid needs at least 2 nodes in x and in y")
    u = np.nan_to_num(u, nan=0.0)
    v = np.nan_to_num(v, nan=0.0)
    return GriddedCurrent(x_m, y_m, t_s, u, v)


def check_coverage(
    grid: GriddedCurrent,
    lower_xy: tuple[float, float],
    upper_xy: tuple[float, float],
    t_start_s: float,
    t_end_s: float,
    what: str = "gridded current",
) -> None:
    """Raise :class:`GriddedDataError` unless the grid spans the region and the time window.

    A steady grid (one time slice) covers any time.
    """
    x, y, t = grid.x_m, grid.y_m, np.atleast_1d(grid.t_s)
    tol = 1e-6
    if x[0] > lower_xy[0] + tol or x[-1] < upper_xy[0] - tol:
        raise GriddedDataError(
            f"{what} spans x [{x[0]:.0f}, {x[-1]:.0f}] m, the region needs "
            f"[{lower_xy[0]:.0f}, {upper_xy[0]:.0f}] m"
        )
    if y[0] > lower_xy[1] + tol or y[-1] < upper_xy[1] - tol:
        raise GriddedDataError(
            f"{what} spans y [{y[0]:.0f}, {y[-1]:.0f}] m, the region needs "
            f"[{lower_xy[1]:.0f}, {upper_xy[1]:.0f}] m"
        )
    if t.size > 1 and (t[0] > t_start_s + tol or t[-1] < t_end_s - tol):
        raise GriddedDataError(
            f"{what} spans t [{t[0]:.0f}, {t[-1]:.0f}] s of mission time, the mission needs "
            f"[{t_start_s:.0f}, {t_end_s:.0f}] s"
        )


@dataclass(frozen=True)
class AltimetryMaps:
    """Daily sea-level maps and their geostrophic current on the region's tangent plane.

    Attributes:
        x_m, y_m: (nx,), (ny,) plane coordinates of the nodes [m] (about ``origin_lonlat``).
        t_s: (nt,) mission time of each map [s] (t = 0 at ``start_time``).
        adt: (nt, ny, nx) absolute dynamic topography [m] (NaN on land).
        u, v: (nt, ny, nx) geostrophic velocity in the plane's axes [m/s] (NaN on land/coast).
        dates: (nt,) the maps' dates (numpy datetime64).
        origin_lonlat: the point of tangency [deg].
    """

    x_m: np.ndarray
    y_m: np.ndarray
    t_s: np.ndarray
    adt: np.ndarray
    u: np.ndarray
    v: np.ndarray
    dates: np.ndarray
    origin_lonlat: tuple[float, float]

    def current(self, days: slice | None = None) -> GriddedCurrent:
        """The maps (all, or ``days``) as a current linear in time between them (land = 0)."""
        k = slice(None) if days is None else days
        return GriddedCurrent(
            self.x_m, self.y_m, self.t_s[k],
            np.nan_to_num(self.u[k], nan=0.0), np.nan_to_num(self.v[k], nan=0.0),
        )  # fmt: skip

    def frozen(self, day: int) -> GriddedCurrent:
        """Map ``day`` held for all time (persistence)."""
        return GriddedCurrent(
            self.x_m, self.y_m, np.zeros(1),
            np.nan_to_num(self.u[day], nan=0.0), np.nan_to_num(self.v[day], nan=0.0),
        )  # fmt: skip


def load_altimetry_maps(
    path: str | Path,
    origin_lonlat: tuple[float, float],
    lower_xy: tuple[float, float],
    upper_xy: tuple[float, float],
    spacing_m: float,
    start_time: str | None = None,
) -> AltimetryMaps:
    """ADT maps of an L4 file -> geostrophy on lon/lat -> resampled onto the tangent plane.

    The plane grid spans ``lower_xy`` .. ``upper_xy`` [m] at ``spacing_m``; the geostrophy is
    computed on the file's own grid first (centred differences in metres on the sphere,
    :func:`planner.currents.altimetry.geostrophic_velocity`), then interpolated.
    """
    path = Path(path)
    with _open_dataset(path) as ds:
        if "adt" not in ds:
            raise GriddedDataError(f"{path}: no 'adt' variable (absolute dynamic topography)")
        h_dims, is_lonlat = _horizontal_dims(path, ds, origin_lonlat)
        if not is_lonlat:
            raise GriddedDataError(f"{path}: adt needs a longitude/latitude grid (geostrophy)")
        t_name = _coord(ds, ("time",))
        eta = _read_map(path, ds, "adt", t_name, h_dims)
        eta = eta * _height_scale(path, ds["adt"].attrs.get("units"))
        lat = np.asarray(ds[h_dims[0]].values, float)
        lon = np.asarray(ds[h_dims[1]].values, float)
        t_s = _time_axis_s(path, ds, t_name, "adt", start_time)
        dates = np.asarray(ds[t_name].values) if t_name else np.array([], "datetime64[s]")
    lat_order, lon_order = np.argsort(lat), np.argsort(lon)
    eta = eta[:, lat_order][:, :, lon_order]
    lat, lon = lat[lat_order], lon[lon_order]
    u, v = geostrophic_velocity(eta, lon, lat)
    x = np.arange(lower_xy[0], upper_xy[0] + 0.5 * spacing_m, spacing_m)
    y = np.arange(lower_xy[1], upper_xy[1] + 0.5 * spacing_m, spacing_m)
    plane = resample_to_tangent_plane({"adt": eta, "u": u, "v": v}, lon, lat, origin_lonlat, x, y)
    o = (float(origin_lonlat[0]), float(origin_lonlat[1]))
    return AltimetryMaps(x, y, t_s, plane["adt"], plane["u"], plane["v"], dates, o)
