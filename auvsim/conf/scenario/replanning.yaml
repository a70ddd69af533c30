# Paper Section 5.3: path planning with re-sensing and re-planning.
# Three moving obstacles, a static no-fly zone standing in for land, re-planning on.
defaults:
  - scenario_schema
  - _self_
name: replanning
description: "Paper 5.3: three moving obstacles, re-sensing and re-planning on"
region: [500.0, 500.0]
chart: null
start: [50.0, 50.0]
goal: [450.0, 400.0]
speed_mps: 1.0
replanning: true
current:
  kind: vortices
obstacles:
  random:
    speeds_mps: [0.08, 0.08, 0.06]
    radius_m: 5.0
    spawn_box: [150.0, 150.0, 400.0, 400.0]
static_zones:
  - {x: 180.0, y: 330.0, radius: 60.0}
sensors:
  sonar:
    # Paper 5.2/5.3: the planner knows the moving obstacles before departure ("predicting the
    # location of obstacles in advance"): the detecting sonar covers the 500 m region.
    range_m: 650.0
