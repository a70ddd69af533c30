# Paper Section 5.4: the cage farming area of Luxi Island (real OSM coastline, SYNTHETIC cages).
# 1500 m x 1200 m, start in the south-west open water, goal the data node at the centre of cage
# block A; five moving obstacles; random vortices; re-planning on.
defaults:
  - scenario_schema
  - _self_
name: luxi
description: "Paper 5.4: Luxi Island cage area, five moving obstacles, random vortices"
region: [1500.0, 1200.0]
chart: luxi
chart_resolution_m: 5.0
start: [40.0, 60.0]
goal: [850.0, 500.0]
speed_mps: 1.0
replanning: true
# Issue 11: re-sense when the path ahead leaves the water the H-ADCP has covered (the 300 m
# beam sees few of the vortices from the start; the paper's AUV approaches the undetected area
# gradually and re-senses, Sec. 4.1).
resense_unexplored: true
current:
  kind: vortices
  random:
    count: 5
    gamma_range: [250.0, 500.0]
    delta_range: [60.0, 120.0]
    margin_m: 100.0
    # Issue 23: the chain at work in every world, by design: one vortex on the route 20 % of
    # the way out (about 190 m from the start, inside the 300 m H-ADCP's reach, so it is
    # tracked before departure) and one half-way (beyond it, met by the re-sensing en route),
    # each shifted up to 60 m off the line; the other three anywhere over water.
    route_fractions: [0.2, 0.5]
    route_offset_m: 60.0
obstacles:
  random:
    speeds_mps: [0.08, 0.08, 0.06, 0.1, 0.05]
    radius_m: 5.0
    spawn_box: [150.0, 50.0, 1000.0, 500.0]
sensors:
  sonar:
    # "hundreds of metres": the paper's SEP meets an obstacle it had seen but not predicted.
    range_m: 800.0
