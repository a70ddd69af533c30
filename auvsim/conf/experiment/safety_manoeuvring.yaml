# Issue 24: Fig. 10's experiment on boats that turn (scenario manoeuvring_obstacles): FEP's safety
# rate against the safety distance with the paper's CV tracker and with the IMM (CV + coordinated
# turn, filterpy), SEP as the reference. As in `safety`, nothing re-plans and the online collision
# avoidance is off, so the clearance is that of the planned path as flown. 20 worlds keep it to a
# few minutes on two quiet cores (6-12 min on a loaded machine; `runs=100` for the paper's count).
name: safety_manoeuvring
title: "Safety rate against safety distance on manoeuvring boats: FEP with CV vs IMM tracks"
scenario: manoeuvring_obstacles
runs: 20
executions: 1
base_seed: 0
overrides: ["mission.replan.mode=none", "mission.safety_distance_m=0"]
arms:
  - {name: sep, planner: sep}
  - {name: fep_cv, planner: fep, overrides: ["tracker.obstacle_model=cv"]}
  - {name: fep_imm, planner: fep, overrides: ["tracker.obstacle_model=imm"]}
metrics: [min_obstacle_clearance_m, collisions, execution_time_s]
reached_only: false
comparisons:
  - {treatment: fep_imm, reference: fep_cv, metric: execution_time_s}
  - {treatment: fep_imm, reference: fep_cv, metric: min_obstacle_clearance_m}
safety:
  distances_m: {start: 0.0, stop: 10.0, step: 0.5}
  table_m: [0, 1, 2, 4, 6, 8, 10]
figures:
  - {kind: safety_rate, file: safety_rate.png, title: "Safety rate on manoeuvring boats (Fig. 10 style)"}
  - kind: box
    file: clearance_box.png
    title: "Minimum obstacle clearance per run"
    metrics: [min_obstacle_clearance_m]
