# Planner 'fcp'.
# DE settings are the paper's Table 1: population 50, 100 iterations, F 0.5, CR 0.6, 5 control points.
defaults:
  - planner_schema
  - _self_
name: fcp
