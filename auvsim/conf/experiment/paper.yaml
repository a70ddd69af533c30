# Issue 12, item 4: every experiment of the paper's Section 5 at the paper's sizes, one report
# (`paper.md`: each figure of the paper beside ours with its interval, the PNG figures, the wall
# time). `runs=` / `executions=` on the command line shrink every part alike (a smoke test).
# The readings of Section 5.1 (issue 12, item 3) are added with `experiment.with_variants=true`.
name: paper
title: "The paper's Section 5, reproduced"
suite:
  - {experiment: table2, runs: 30}
  - {experiment: safety, runs: 100}
  - {experiment: replanning, runs: 50, executions: 5}
  - {experiment: luxi, runs: 10, executions: 5}
with_variants: false
variants:
  - {experiment: table2_hadcp300, runs: 30}
  - {experiment: table2_scp_departure, runs: 30}
  - {experiment: table2_fixed_layout, runs: 30}
