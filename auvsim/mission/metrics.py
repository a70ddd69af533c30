"""The ``metrics.json`` contract (``docs/architecture.md``): its keys, in a fixed order.

All values are SI: times in seconds, energy in joules, distances in metres. ``plans`` is a
list of ``{t_s, cpu_s, expected_time_s, trigger}``; ``failure`` is null or a short reason;
``compile_s`` is the wall time of :func:`auvsim.mission.warmup.warm_up` before the mission (numba
compiling its kernels, or loading them from its disk cache; 0 when this process had already
done it; on a CLI first run, the hull kernels' compiler child starts earlier, with the world
set-up, and ``compile_s`` is what the run still waited for), so ``planning_cpu_s`` and
``wall_s`` never contain compilation;
clearances are null when there is nothing to clear (no obstacles, no land). The definitions
are in :mod:`auvsim.mission.loop`; :mod:`auvsim.experiment` writes one ``results.csv`` row per run
with these columns.
"""

METRIC_KEYS = (
    "scenario",
    "planner",
    "seed",
    "reached_goal",
    "failure",
    "expected_time_s",
    "execution_time_s",
    "sim_time_s",
    "penalty_time_s",
    "energy_j",
    "path_length_m",
    "min_obstacle_clearance_m",
    "min_land_clearance_m",
    "collisions",
    "emergency_maneuvers",
    "replans",
    "planning_cpu_s",
    "plans",
    "wall_s",
    "sim_steps",
    "compile_s",
)
