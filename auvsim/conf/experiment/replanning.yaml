# Paper Section 5.3, Fig. 12: no re-plan vs one vs two re-plans.
name: replanning
title: "Fig. 12: re-planning, costs in simulation and execution (paper Section 5.3)"
scenario: replanning
runs: 50
# The paper executes each plan 30 times "in which the variation of the environment is random";
# we fly each world `executions` times with env_seed = 1000 * seed + j (same planning seed).
# 5 keeps a full sweep affordable on two cores; `executions=30` is the paper's setting
# (python -m auvsim.experiment experiment=replanning executions=30 workers=2: 6000 missions).
executions: 5
base_seed: 0
overrides: []
arms:
  - name: none
    planner: fcp
    overrides: ["mission.replan.mode=none"]
  - name: once
    planner: fcp
    overrides: ["mission.replan.mode=interval", "mission.replan.max_replans=1"]
  - name: twice
    planner: fcp
    overrides: ["mission.replan.mode=interval", "mission.replan.max_replans=2"]
  # The paper's own rule, Eq. 35: re-plan when trace P(k+i|k) > S (mission.replan.
  # trigger_trace_m2, S = 100 m² by default; the paper gives no value).
  - name: trigger
    planner: fcp
    overrides: ["mission.replan.mode=trigger"]
metrics: [expected_time_s, execution_time_s, planning_cpu_s, replans, energy_j]
comparisons:
  # 770.7 s -> 718.3 s: 6.8 % saved "at the cost of tripling the computation".
  - {treatment: twice, reference: none, metric: execution_time_s, paper_saving_pct: 6.8}
  - {treatment: once, reference: none, metric: execution_time_s}
  - {treatment: twice, reference: none, metric: planning_cpu_s, paper_ratio: 3.0}
  - {treatment: once, reference: none, metric: planning_cpu_s}
  - {treatment: trigger, reference: none, metric: execution_time_s, paper_saving_pct: 6.8}
  - {treatment: trigger, reference: none, metric: planning_cpu_s, paper_ratio: 3.0}
paper:
  means:
    none: {execution_time_s: 770.7}
    twice: {execution_time_s: 718.3}
figures:
  - kind: box
    file: times_box.png
    title: "Fig. 12: expected and executed time (per world: mean of its executions)"
    metrics: [expected_time_s, execution_time_s]
  - kind: paths
    file: paths_fig11.png
    title: "Fig. 11: the initial and the re-planned paths"
    arms: [none, once, twice]
notes: >-
  The paper gives the executed means of the initial path (770.7 s) and of the re-planned path
  (718.3 s); we set them beside `none` and `twice` (its Fig. 11 shows two re-plans) and compare
  the trigger arm (Eq. 35) with `none` against the same 6.8 %.
