# Issue 27: does prediction pay in the real ocean? Paired departures through the Algerian
# basin's altimetry (scenario=med_eddies, seed s = departure on 2005-04-07 + s days), every
# arm, both vehicle speeds, both start/goal pairs (scenario.long_range.routes). Run with the
# long-range run function:
#   python -m auvsim.experiment experiment=med_eddies run_fn=long_range workers=2
# runs=60 departures (seeds 0-59, 2005-04-07 .. 06-05) x 4 arms x 2 speeds x 2 routes = 960
# missions; runs=77 covers every departure of the record (2005-04-07 .. 06-22).
name: med_eddies
title: "The real ocean: FCP on tracked altimetry eddies vs SCP, OCIP and the oracle"
scenario: med_eddies
runs: 60
base_seed: 0
overrides: []
arms:
  - {name: ocip, planner: ocip}
  - {name: scp, planner: scp}
  - {name: fcp, planner: fcp}
  - {name: oracle, planner: fcp, overrides: ["planner.forecast=oracle"]}
grid:
  scenario.speed_mps: [1.0, 0.4]
  scenario.long_range.route: [0, 1]
metrics: [expected_time_s, execution_time_s, energy_j]
comparisons:
  - {treatment: fcp, reference: scp, metric: execution_time_s}
  - {treatment: fcp, reference: ocip, metric: execution_time_s}
  - {treatment: oracle, reference: scp, metric: execution_time_s}
  - {treatment: fcp, reference: scp, metric: energy_j}
notes: >-
  Each departure day is one paired world: every arm flies the same truth (the daily maps from
  that day on) from the same start to the same goal. Drift per crossing (displacement_delta in
  FCP's metrics) = median tracked eddy drift x straight-line crossing time / median eddy radius
  delta: the axis of the synthetic sensitivity sweep (experiment=sensitivity).
