# Paper Section 5.1: energy saving in a spatiotemporal current field.
# 500 m x 500 m, four moving Lamb-Oseen vortices (0.1 m/s drift, current < 0.6 m/s), no obstacles.
defaults:
  - scenario_schema
  - _self_
name: open_water
description: "Paper 5.1: four moving vortices in open water, no obstacles"
region: [500.0, 500.0]
chart: null
start: [50.0, 50.0]
goal: [450.0, 400.0]
speed_mps: 1.0
current:
  kind: vortices
  random:
    count: 4
    gamma_range: [150.0, 300.0]
    delta_range: [40.0, 80.0]
    drift_speed_mps: 0.1
    speed_cap_mps: 0.6
obstacles:
  random:
    speeds_mps: []
sensors:
  hadcp:
    # Paper 5.1: "the current field is sensed by the H-ADCP for several intervals, and that
    # guarantees the convergence of the current estimation": the beam covers the region.
    range_m: 700.0
