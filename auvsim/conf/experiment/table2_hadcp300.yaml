# A reading of the paper's Section 5.1 (issue 12, item 3): the H-ADCP senses "within 300 meters
# ahead the vehicle" (Sec. 3.2) and there is no full-region sensing before departure: the
# pre-departure turn on the spot reaches only the vortices within 300 m of the start, for every
# planner. Our `table2` instead gives the beam 700 m, so the whole 500 m x 500 m region converges.
name: table2_hadcp300
title: "Table 2 reading: H-ADCP range 300 m, no full-region sensing before departure"
scenario: open_water
runs: 30
executions: 1
base_seed: 0
overrides: ["scenario.sensors.hadcp.range_m=300"]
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
