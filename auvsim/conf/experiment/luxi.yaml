# Paper Section 5.4, Fig. 15: SEP vs FEP with re-planning at Luxi island.
name: luxi
title: "Fig. 15: execution time at Luxi island, SEP vs FEP with re-planning (paper Section 5.4)"
scenario: luxi
# 10 environments (obstacles and vortices drawn at random) x 5 executions = 50 runs per arm.
runs: 10
executions: 5
base_seed: 0
overrides: []
arms:
  # SEP plans once on the static snapshot; it still re-plans after an emergency manoeuvre
  # (the mission does that in every mode), as in the paper.
  - name: sep
    planner: sep
    overrides: ["mission.replan.mode=none"]
  - name: fep
    planner: fep
    overrides: ["mission.replan.mode=trigger"]
metrics: [execution_time_s, expected_time_s, penalty_time_s, emergency_maneuvers, planning_cpu_s, energy_j]
comparisons:
  # 1190.5 s -> 1135.7 s: 4.6 % saved.
  - {treatment: fep, reference: sep, metric: execution_time_s, paper_saving_pct: 4.6}
  - {treatment: fep, reference: sep, metric: planning_cpu_s}
paper:
  means:
    sep: {execution_time_s: 1190.5}
    fep: {execution_time_s: 1135.7}
figures:
  - kind: box
    file: execution_box.png
    title: "Fig. 15: execution time (per environment: mean of its executions)"
    metrics: [execution_time_s]
  - kind: paths
    file: paths_fig13_14.png
    title: "Figs. 13/14: SEP and FEP with re-planning at Luxi island"
    arms: [sep, fep]
