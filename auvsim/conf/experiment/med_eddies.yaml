# Issue 27: does prediction pay in the real ocean? Paired departures through the Algerian
# basin's altimetry (scenario=med_eddies, seed = departure day), every arm, both vehicle
# speeds. Run with the long-range run function:
#   python -m auvsim.experiment experiment=med_eddies run_fn=long_range workers=2
# runs=3 departures (days 10-12, 2005-04-11 .. 04-13) x 4 arms x 2 speeds = 24 missions: the
# size this loaded shared machine could run (README "The real ocean"); more departures:
# runs=70 base_seed=6 (days 6-75) fits the record (departure days 6..82).
name: med_eddies
title: "The real ocean: FCP on tracked altimetry eddies vs SCP, OCIP and the oracle"
scenario: med_eddies
runs: 3
base_seed: 10
overrides: []
arms:
  - {name: ocip, planner: ocip}
  - {name: scp, planner: scp}
  - {name: fcp, planner: fcp}
  - {name: oracle, planner: fcp, overrides: ["planner.forecast=oracle"]}
grid:
  scenario.speed_mps: [1.0, 0.4]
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
