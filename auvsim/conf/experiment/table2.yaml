# Paper Section 5.1, Table 2: OCIP vs SCP vs FCP in a spatiotemporal current field.
name: table2
title: "Table 2: planners in a spatiotemporal current field (paper Section 5.1)"
scenario: open_water
runs: 30
executions: 1
base_seed: 0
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
  - kind: paths
    file: paths_fig8.png
    title: "Fig. 8: the paths of OCIP, SCP and FCP on one world"
    arms: [ocip, scp, fcp]
notes: >-
  The paper's CPU times are Matlab R2017b on an i7-8700; ours are Python on a shared 2-core
  machine, so compare their ratios, not their values.
