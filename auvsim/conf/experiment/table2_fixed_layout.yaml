# A reading of the paper's Section 5.1 (issue 12, item 3): the 30 Monte Carlo runs are flown on
# one fixed vortex layout (the "typical experiment" of Fig. 8) and only the noise varies: sample i
# has seed 0 (layout, sensors, planner) and env_seed 0 + i (the truth world's noise). Intervals
# are then over noise draws of one ocean, not over oceans.
name: table2_fixed_layout
title: "Table 2 reading: 30 runs on one fixed vortex layout, only the noise varying (env_seed)"
scenario: open_water
runs: 30
executions: 1
base_seed: 0
fixed_layout: true
overrides: []
arms:
  - {name: ocip, planner: ocip}
  - {name: scp, planner: scp}
  - {name: fcp, planner: fcp}
metrics: [expected_time_s, execution_time_s, planning_cpu_s, energy_j]
comparisons:
  # FCP saves 10.9 % vs OCIP and 6.6 % vs SCP of the execution time (Table 2:
  # (641.2 - 571.6) / 641.2 = 10.9 %, (612.1 - 571.6) / 612.1 = 6.6 %).
  - {treatment: fcp, reference: ocip, metric: execution_time_s, paper_saving_pct: 10.9}
  - {treatment: fcp, reference: scp, metric: execution_time_s, paper_saving_pct: 6.6}
  - {treatment: fcp, reference: ocip, metric: planning_cpu_s, paper_ratio: 1.82}
  - {treatment: fcp, reference: scp, metric: planning_cpu_s, paper_ratio: 1.14}
paper:
  means:
    ocip: {expected_time_s: 532.0, execution_time_s: 641.2, planning_cpu_s: 1.63}
    scp: {expected_time_s: 540.8, execution_time_s: 612.1, planning_cpu_s: 2.59}
    fcp: {expected_time_s: 571.7, execution_time_s: 571.6, planning_cpu_s: 2.96}
figures:
  - kind: box
    file: times_box.png
    title: "Table 2: expected and executed time per planner (red x: paper mean)"
    metrics: [expected_time_s, execution_time_s]
notes: >-
  The paper's CPU times are Matlab R2017b on an i7-8700; ours are Python on a shared 2-core
  machine, so compare their ratios, not their values.
