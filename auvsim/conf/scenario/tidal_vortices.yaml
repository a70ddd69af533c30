# A semidiurnal tidal stream (M2 + S2, rectilinear, flooding toward 110-120 deg ENU) under the
# paper's moving vortices (issue 11). The vehicle has no tide table: the H-ADCP's mean-flow
# filter estimates the stream and its trend over the pre-departure sensing, and FCP's forecast
# carries it (SCP freezes it at departure, OCIP ignores all current). The eddies drift with
# the stream (drift_with_tide) plus a small random drift. Vortex strengths are capped at
# 0.45 m/s so that vortices + tide stay below 0.9 m/s.
defaults:
  - scenario_schema
  - _self_
name: tidal_vortices
description: "Tidal stream (M2 + S2) plus four moving vortices in open water"
region: [500.0, 500.0]
chart: null
start: [50.0, 50.0]
goal: [450.0, 400.0]
speed_mps: 1.0
current:
  parts: [vortices, tide]
  random:
    count: 4
    gamma_range: [150.0, 300.0]
    delta_range: [40.0, 80.0]
    drift_speed_mps: 0.05
    speed_cap_mps: 0.45
    drift_with_tide: true
  tide:
    constituents:
      - {name: M2, amplitude_mps: 0.3, direction_deg: 120.0, phase_deg: 30.0}
      - {name: S2, amplitude_mps: 0.1, direction_deg: 110.0, phase_deg: 20.0}
obstacles:
  random:
    speeds_mps: []
sensors:
  hadcp:
    range_m: 700.0
