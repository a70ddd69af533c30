# Planner 'fep' (the paper's name of 'fcp' when obstacles are present).
# The search is the testbed optimiser by default (lattice route -> JADE -> polish; its budgets are
# planner.testbed_*). planner.optimizer=paper is the paper's DE: Table 1 (population 50, 100
# iterations, F 0.5, K 0.6, 5 control points), Eq. 13-15, random initialisation, J = inf for
# infeasible paths (Eq. 31); its additions are the planner.paper_* keys (README).
defaults:
  - planner_schema
  - _self_
name: fcp
