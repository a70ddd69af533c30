# Paper Section 5.2: robustness facing dynamic obstacles.
# The 5.1 world plus a static no-fly zone and three CV obstacles at 0.08, 0.08, 0.06 m/s.
defaults:
  - scenario_schema
  - _self_
name: dynamic_obstacles
description: "Paper 5.2: moving vortices, a static no-fly zone, three CV obstacles"
region: [500.0, 500.0]
chart: null
start: [50.0, 50.0]
goal: [450.0, 400.0]
speed_mps: 1.0
current:
  kind: vortices
obstacles:
  random:
    speeds_mps: [0.08, 0.08, 0.06]
    radius_m: 5.0
    spawn_box: [150.0, 150.0, 400.0, 400.0]
static_zones:
  - {x: 300.0, y: 180.0, radius: 40.0}
sensors:
  sonar:
    # Paper 5.2/5.3: the planner knows the moving obstacles before departure ("predicting the
    # location of obstacles in advance"): the detecting sonar covers the 500 m region.
    range_m: 650.0
