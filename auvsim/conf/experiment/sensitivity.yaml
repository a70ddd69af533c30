# Issue 12, item 2: when does a forecast pay? FCP vs SCP vs OCIP over vortex drift speed x vortex
# size x field strength, 20 paired worlds per cell (the same seeds in every cell).
# 5 x 3 x 2 = 30 cells x 20 worlds x 3 arms = 1800 missions: hours of CPU; run it with
# workers=2 and resume it with out_dir= if it is stopped. The planner's optimiser is a grid or
# arm override (`planner.optimizer=testbed|paper` once the planner has that key), e.g. the
# paper's DE on a coarser grid:
#   python -m auvsim.experiment experiment=sensitivity runs=10 \
#     'grid={scenario.current.random.drift_speed_mps:[0.05,0.2,0.4],planner.optimizer:[paper]}'
name: sensitivity
title: "Sensitivity: FCP vs SCP vs OCIP over vortex drift, size and strength (issue 12)"
scenario: open_water
runs: 20
executions: 1
base_seed: 0
overrides: []
arms:
  - {name: ocip, planner: ocip}
  - {name: scp, planner: scp}
  - {name: fcp, planner: fcp}
grid:
  scenario.current.random.drift_speed_mps: [0.05, 0.1, 0.2, 0.3, 0.4]
  scenario.current.random.delta_range: [[20.0, 40.0], [40.0, 80.0], [80.0, 160.0]]
  scenario.current.random.gamma_range: [[150.0, 300.0], [1000.0, 2000.0]]
metrics: [expected_time_s, execution_time_s, energy_j]
comparisons:
  - {treatment: fcp, reference: scp, metric: execution_time_s, paper_saving_pct: 6.6}
  - {treatment: fcp, reference: ocip, metric: execution_time_s, paper_saving_pct: 10.9}
figures:
  - kind: saving_vs_displacement
    file: saving_vs_displacement.png
    title: "Execution-time saving vs vortex drift per crossing (units of δ), 95 % intervals"
    metrics: [execution_time_s]
  - kind: saving_heatmap
    file: saving_heatmap.png
    title: "FCP vs SCP: execution-time saving (%) over drift x vortex size; * significant"
    metrics: [execution_time_s]
notes: >-
  Drift displacement per crossing = drift speed x (straight-line distance / vehicle speed) / mean
  vortex radius δ: how many radii a vortex moves while the vehicle crosses, the scale on which a
  frozen snapshot goes stale. A cell is significant when the 95 % interval of its paired
  difference excludes zero.
