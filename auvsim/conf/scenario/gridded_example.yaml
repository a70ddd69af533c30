# An ocean-model forecast flown end to end (issue 11): the truth current is the gridded field of
# models/currents/gridded_example.nc (a SYNTHETIC Copernicus-style file written by
# scripts/make_gridded_example.py: uo/vo on lon/lat/depth/time), interpolated linearly in space
# and time. The vehicle carries the same forecast (onboard: true) and the H-ADCP estimates the
# mean flow it does not explain. The file's south-west corner region is placed at the chart
# origin below (lon/lat -> local metres about it).
defaults:
  - scenario_schema
  - _self_
name: gridded_example
description: "Ocean-model forecast from a netCDF file (synthetic CMEMS-style example)"
region: [1200.0, 1000.0]
chart: null
chart_origin_lonlat: [121.2, 27.95]
start: [100.0, 100.0]
goal: [1100.0, 850.0]
speed_mps: 1.0
current:
  parts: [gridded]
  gridded:
    file: models/currents/gridded_example.nc
    start_time: "2011-07-01T00:30:00"
    onboard: true
obstacles:
  random:
    speeds_mps: []
