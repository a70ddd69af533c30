"""auvsim: the simulated side of the testbed (everything the vehicle cannot know).

Rooms by role, each a sub-package:

- ``auvsim.config``: the Hydra schema, the accepted intervals, composing a run;
- ``auvsim.world``: the truth (vortices, obstacles, current parts, charts);
- ``auvsim.vehicle``: the MuJoCo hull, its hydrodynamic kernels and the path follower;
- ``auvsim.onboard``: what the vehicle carries (sensors, current sensing, the builder that
  wires sensors to the ``planner`` package's trackers, forecasts and planners);
- ``auvsim.mission``: the closed loop (one tick), re-planning, threats, metrics, outputs;
- ``auvsim.recording``: the Rerun recording and the live viewer;
- ``auvsim.experiment``: Monte Carlo sweeps, statistics, summaries and the paper's tables;
- ``auvsim.envs``: the Gymnasium environments.

The command line is ``python -m auvsim.run`` (``auvsim.run``); the model files are found by
``auvsim.resources``. Nothing heavy is imported here.
"""
