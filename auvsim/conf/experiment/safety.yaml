# Paper Section 5.2, Fig. 10: safety rate of SEP vs FEP against the safety distance.
name: safety
title: "Fig. 10: safety rate against safety distance, SEP vs FEP (paper Section 5.2)"
scenario: dynamic_obstacles
runs: 100
executions: 1
base_seed: 0
# The paper measures how reliable the *planned* path is: nothing re-plans, and the online
# collision avoidance is off (safety_distance_m = 0 disables the emergency manoeuvre), so the
# minimum clearance is that of the planned path as flown; a run is "threatened" at d when it
# came within d of an obstacle (the manoeuvre the paper would then count).
overrides: ["mission.replan.mode=none", "mission.safety_distance_m=0"]
arms:
  - {name: sep, planner: sep}
  - {name: fep, planner: fep}
metrics: [min_obstacle_clearance_m, collisions, execution_time_s, energy_j]
# Every run counts for the clearance (a collision is the least safe outcome, not a missing value).
reached_only: false
comparisons:
  - {treatment: fep, reference: sep, metric: execution_time_s}
safety:
  distances_m: {start: 0.0, stop: 10.0, step: 0.5}
  table_m: [0, 1, 2, 4, 6, 8, 10]
paper:
  # Read off Fig. 10 (the text: FEP "guarantees security almost all the time", SEP "the risk of
  # 10 % at the safety distance of 2 m").
  safety_pct:
    sep: {2.0: 90}
    fep: {2.0: 100}
figures:
  - {kind: safety_rate, file: safety_rate.png, title: "Safety rate (Fig. 10 style)"}
  - kind: box
    file: clearance_box.png
    title: "Minimum obstacle clearance per run"
    metrics: [min_obstacle_clearance_m]
  - kind: paths
    file: paths_fig9.png
    title: "Fig. 9: SEP and FEP among moving obstacles (planned paths flown, no avoidance)"
    arms: [sep, fep]
