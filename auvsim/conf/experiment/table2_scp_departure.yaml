# A reading of the paper's Section 5.1 (issue 12, item 3): SCP's static snapshot is taken with
# the sensing of the departure point only (the H-ADCP's 300 m reach from the start), while FCP's
# Kalman forecast starts from the converged full-region sensing the paper describes ("sensed by
# the H-ADCP for several intervals, and that guarantees the convergence").
name: table2_scp_departure
title: "Table 2 reading: SCP's snapshot from the departure point's sensing only (300 m)"
scenario: open_water
runs: 30
executions: 1
base_seed: 0
overrides: []
arms:
  - {name: ocip, planner: ocip}
  # SCP's snapshot holds only what the H-ADCP senses from the departure point (300 m reach);
  # OCIP needs no current and FCP keeps the full-region pre-departure sensing of `table2`.
  - {name: scp, planner: scp, overrides: ["scenario.sensors.hadcp.range_m=300"]}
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
