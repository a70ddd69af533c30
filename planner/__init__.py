"""planner: the onboard algorithms, what would run on the vehicle (numpy, scipy, numba).

Never imports ``mujoco``, ``dm_control`` or ``auvsim``. Rooms by role:

- ``planner.settings``: every settings dataclass and the names the planner accepts (light);
- ``planner.interfaces``: the ``ForecastProvider`` and ``PathPlanner`` protocols and the
  ``PlanRequest`` / ``PlanResult`` records they exchange (imports nothing heavy);
- ``planner.currents``: current fields (Lamb-Oseen vortices, Eq. 10-11; uniform, tidal,
  gridded ocean-model forecasts);
- ``planner.chart``: the water grid, its raster geometry and files, lon/lat, the shortest
  water route;
- ``planner.tracking``: the CV motion model (Eq. 6-7), Kalman tracks, PMHT association, the
  background mean-flow filter and the H-ADCP beam estimator;
- ``planner.forecast``: the forecast maps (the contract with the evaluator) and the
  providers that make them (FCP's Kalman forecast, SCP's snapshot, the oracle);
- ``planner.path``: the B-spline path (Eq. 12) and Algorithm 1's travel time (Eq. 26-31);
- ``planner.search``: DE (Eq. 13-15, Table 1, Eq. 34), the testbed optimiser (lattice,
  JADE, polish);
- ``planner.planners``: ``plan_path``, the one planner that OCIP/SCP/FCP share;
- ``planner.optimal``: the minimum-time references (Zermelo closed forms, level set).
"""
