"""Write the small example ocean-model forecast ``models/currents/gridded_example.nc``.

A synthetic Copernicus-style (CMEMS) file, generated here so that nothing is downloaded:
variables ``uo``/``vo`` [m s-1] on (time, depth, latitude, longitude), CF time axis
("hours since ..."), NaN over a small "land" corner as an ocean model writes it. The flow is
a sheared eastward stream plus a slowly turning semidiurnal tidal part plus one steady eddy,
at most about 0.45 m/s, over a 1.2 km x 1.0 km box south-east of Luxi Island whose south-west
corner is the scenario's chart origin (121.2000 E, 27.9500 N). It is not a real forecast.

    python scripts/make_gridded_example.py [--out models/currents/gridded_example.nc]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ORIGIN_LONLAT = (121.2000, 27.9500)
OUT = Path(__file__).resolve().parents[1] / "models" / "currents" / "gridded_example.nc"


def build_dataset():
    import xarray as xr

    lon = ORIGIN_LONLAT[0] - 0.002 + 0.001 * np.arange(17)  # ~98 m spacing, margin both sides
    lat = ORIGIN_LONLAT[1] + 0.012 - 0.001 * np.arange(14)  # north to south, as CMEMS often is
    hours = np.arange(0.0, 5.0)  # hourly slices, 4 h
    depth = np.array([0.494, 5.078])
    # Local metres (equirectangular about the origin: enough for the shape of a test field).
    lat0 = np.deg2rad(ORIGIN_LONLAT[1])
    x = (lon - ORIGIN_LONLAT[0]) * np.deg2rad(1.0) * 6378137.0 * np.cos(lat0)
    y = (lat - ORIGIN_LONLAT[1]) * np.deg2rad(1.0) * 6378137.0
    X, Y = np.meshgrid(x, y)  # (lat, lon)
    u = np.empty((hours.size, depth.size, lat.size, lon.size))
    v = np.empty_like(u)
    omega = 2.0 * np.pi / 12.42  # M2, per hour
    for k, h in enumerate(hours):
        shear_u = 0.15 + 0.10 * (Y / 1000.0)
        tide = 0.12 * np.cos(omega * h)
        # A steady eddy (Gaussian vortex, anticlockwise) centred at (700, 450) m.
        dx, dy = X - 700.0, Y - 450.0
        swirl = 0.25 * np.exp(-(dx * dx + dy * dy) / (2 * 180.0**2)) / 180.0
        uk = shear_u + tide * np.cos(np.deg2rad(30.0)) - swirl * dy
        vk = tide * np.sin(np.deg2rad(30.0)) + swirl * dx
        for d in range(depth.size):
            u[k, d] = uk * (1.0 - 0.04 * d)
            v[k, d] = vk * (1.0 - 0.04 * d)
    land = (X > 1150.0) & (Y > 950.0)  # a land corner outside the mission box: NaN, as CMEMS
    u[..., land] = np.nan
    v[..., land] = np.nan
    times = np.datetime64("2011-07-01T00:00:00") + (hours * 3600).astype("timedelta64[s]")
    coords = {"time": times, "depth": depth, "latitude": lat, "longitude": lon}
    dims = ("time", "depth", "latitude", "longitude")
    ds = xr.Dataset(
        {
            "uo": (dims, u.astype(np.float32), {"units": "m s-1",
                   "standard_name": "eastward_sea_water_velocity"}),
            "vo": (dims, v.astype(np.float32), {"units": "m s-1",
                   "standard_name": "northward_sea_water_velocity"}),
        },
        coords=coords,
        attrs={
            "Conventions": "CF-1.8",
            "title": "auvsim synthetic example surface current (not a real forecast)",
            "source": "scripts/make_gridded_example.py",
        },
    )  # fmt: skip
    ds["longitude"].attrs = {"units": "degrees_east", "standard_name": "longitude"}
    ds["latitude"].attrs = {"units": "degrees_north", "standard_name": "latitude"}
    ds["depth"].attrs = {"units": "m", "positive": "down"}
    return ds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    ds = build_dataset()
    ds.to_netcdf(args.out, engine="netcdf4", encoding={"time": {"units": "hours since 2011-07-01"}})
    print(f"wrote {args.out} ({args.out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
