# Issue 23, item 4: where does re-planning pay? The paper leaves the re-planning parameters
# unspecified: the trigger threshold S of Eq. 35 (mission.replan.trigger_trace_m2, m²), the
# reuse rate λ of Eq. 34 (planner.reuse_rate) and the forecast maps' interval T_s
# (planner.interval_s; N = planner.n_maps stays 30, so the horizon T_s x N is 750-3000 s, at
# least the 550 s crossing). Every cell flies the same worlds without re-planning, with two
# interval re-plans and with the trigger; the summary names the cells whose interval holds the
# paper's 6.8 %. 3 x 3 x 3 = 27 cells x 10 worlds x 3 arms = 810 missions:
#   python -m auvsim.experiment experiment=replanning_grid workers=2
name: replanning_grid
title: "Where re-planning pays: trigger threshold S x reuse rate λ x map interval T_s (issue 23)"
scenario: replanning
runs: 10
executions: 1
base_seed: 0
overrides: []
arms:
  - name: none
    planner: fcp
    overrides: ["mission.replan.mode=none"]
  - name: twice
    planner: fcp
    overrides: ["mission.replan.mode=interval", "mission.replan.max_replans=2"]
  - name: trigger
    planner: fcp
    overrides: ["mission.replan.mode=trigger"]
grid:
  mission.replan.trigger_trace_m2: [25.0, 100.0, 400.0]
  planner.reuse_rate: [0.1, 0.3, 0.6]
  planner.interval_s: [25.0, 50.0, 100.0]
metrics: [execution_time_s, planning_cpu_s, replans, energy_j]
comparisons:
  - {treatment: trigger, reference: none, metric: execution_time_s, paper_saving_pct: 6.8}
  - {treatment: twice, reference: none, metric: execution_time_s, paper_saving_pct: 6.8}
  - {treatment: trigger, reference: none, metric: planning_cpu_s, paper_ratio: 3.0}
figures:
  - kind: saving_heatmap
    file: trigger_saving_heatmap.png
    title: "Trigger (Eq. 35) vs no re-plan: execution-time saving (%) over S x λ, panels T_s; * significant (paper: 6.8 %)"
    metrics: [execution_time_s]
notes: >-
  S only acts on the trigger arm and λ only on the re-planning arms (the `none` arm is the same
  in every cell of a T_s); T_s changes every arm's forecast maps.
