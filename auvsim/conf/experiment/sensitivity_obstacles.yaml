# Issue 12, item 2, with obstacles: FEP vs SEP (no re-planning, so the forecast is all that
# differs) over vortex drift speed x vortex size in the moving-obstacle scenario, 20 paired worlds
# per cell. 5 x 3 = 15 cells x 20 worlds x 2 arms = 600 missions.
name: sensitivity_obstacles
title: "Sensitivity with moving obstacles: FEP vs SEP over vortex drift and size (issue 12)"
scenario: dynamic_obstacles
runs: 20
executions: 1
base_seed: 0
overrides: ["mission.replan.mode=none"]
arms:
  - {name: sep, planner: sep}
  - {name: fep, planner: fep}
grid:
  scenario.current.random.drift_speed_mps: [0.05, 0.1, 0.2, 0.3, 0.4]
  scenario.current.random.delta_range: [[20.0, 40.0], [40.0, 80.0], [80.0, 160.0]]
metrics: [execution_time_s, min_obstacle_clearance_m, collisions, energy_j]
comparisons:
  - {treatment: fep, reference: sep, metric: execution_time_s}
figures:
  - kind: saving_vs_displacement
    file: saving_vs_displacement.png
    title: "FEP vs SEP: execution-time saving vs vortex drift per crossing (units of δ)"
    metrics: [execution_time_s]
  - kind: saving_heatmap
    file: saving_heatmap.png
    title: "FEP vs SEP: execution-time saving (%) over drift x vortex size; * significant"
    metrics: [execution_time_s]
