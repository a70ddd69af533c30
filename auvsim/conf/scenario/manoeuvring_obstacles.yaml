# Issue 24: the paper's Section 5.2 world (moving vortices, a static no-fly zone, three
# obstacles) with boats that manoeuvre: a Markov chain of straight runs and coordinated turns
# per boat (auvsim/world/obstacle_motion.py), the classic IMM benchmark. The boats are work
# boats at 0.15-0.2 m/s (the paper's 0.06-0.08 m/s barely turn within a mission); a turn lasts
# 100 s on average at 0.005-0.02 rad/s (radii 8-40 m), a straight run 150 s.
defaults:
  - scenario_schema
  - _self_
name: manoeuvring_obstacles
description: "Issue 24: the 5.2 world with three boats switching between straight runs and turns"
region: [500.0, 500.0]
chart: null
start: [50.0, 50.0]
goal: [450.0, 400.0]
speed_mps: 1.0
current:
  kind: vortices
obstacles:
  motion: switching
  turn_rate_range_rad_s: [0.005, 0.02]
  mean_straight_s: 150.0
  mean_turn_s: 100.0
  random:
    speeds_mps: [0.2, 0.2, 0.15]
    radius_m: 5.0
    spawn_box: [150.0, 150.0, 400.0, 400.0]
static_zones:
  - {x: 300.0, y: 180.0, radius: 40.0}
sensors:
  sonar:
    range_m: 650.0
