# Issue 27: the real ocean. A long-range mission across the Algerian basin (western
# Mediterranean) through 91 days of CMEMS DUACS altimetry (1 April - 30 June 2005, daily,
# models/currents/med_2005/): the truth is the surface geostrophic current of the daily ADT
# maps on the tangent plane at the region's south-west corner, linear in time between maps.
# seed s departs on 2005-04-07 + s days (0..76); the vehicle knows the map of day d-1 at
# departure on day d (NRT latency) and gets a new map each day en route (a re-plan).
# Open water: the box lies between the Algerian coast (south of 37.0 N) and the Balearic
# Islands (north of 38.6 N east of 4 E is open sea). About 185 km from start to goal: two
# days at the TH-B050R's 1 m/s cruise, 4-5 days for the slow setting (scenario.speed_mps=0.4).
defaults:
  - scenario_schema
  - _self_
name: med_eddies
description: "Algerian basin, 185 km through real altimetry eddies (CMEMS DUACS, spring 2005)"
region: [210000.0, 150000.0]
chart: null
chart_resolution_m: 500.0  # open water: the chart only bounds the region
speed_mps: 1.0
start: [20000.0, 20000.0]  # overwritten by long_range.routes[route] (checked inside the region)
goal: [170000.0, 130000.0]
current:
  parts: []
obstacles:
  random:
    speeds_mps: []
long_range:
  enabled: true
  file: models/currents/med_2005/dt_med_allsat_phy_l4_2005T2.nc
  origin_lonlat: [4.0, 37.3]
  # Start/goal pairs [lon, lat, lon, lat] (deg), about 185 km each; route picks one.
  routes:
    - [4.25, 37.48, 5.95, 38.47]  # 0: south-west -> north-east
    - [4.25, 38.45, 5.95, 37.55]  # 1: north-west -> south-east (crosses route 0 mid-box)
  route: 0
  grid_spacing_m: 5000.0
  margin_m: 40000.0
  latency_days: 1
  history_days: 6
  max_days: 8.0
  step_s: 60.0
  lookahead_m: 1000.0
  goal_radius_m: 1000.0
  # The planner at 200 km: forecast maps every 6 h for 8 days (the evaluator groups the
  # points of a path by map: 32 maps cost a sixth of 192 hourly ones), a 2 km lattice.
  interval_s: 21600.0
  n_maps: 32
  lattice_spacing_m: 2000.0
