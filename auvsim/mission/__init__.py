"""The closed loop of the paper's Fig. 1.

- ``loop``: ``Mission`` and its one tick (``depart``, ``tick``, ``finish``);
- ``records``: the loop tick, plan logs, the sensors' duty cycle, a tick's events;
- ``steering``: who supplies the path (the plan, or an agent);
- ``replanning``: when to re-plan (Eq. 35, interval, unexplored water) and the request;
- ``threats``: clearances, collisions and the emergency manoeuvre;
- ``safeguards``: stops, signals, leaving the region, the stall guard;
- ``metrics``, ``outputs``: the ``metrics.json`` contract and the run's files;
- ``runner``: the entry points that fly a mission and write its run directory;
- ``warmup``: the numba kernels compiled (or loaded) before a mission.

``auvsim.mission.run_from_overrides`` and ``auvsim.mission.run_mission`` (documented entry
points) are the ``runner`` module's, ``Mission`` the ``loop`` module's, imported on first use.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    if name in ("run_from_overrides", "run_mission", "run_and_report"):
        from auvsim.mission import runner

        return getattr(runner, name)
    if name == "Mission":
        from auvsim.mission import loop

        return loop.Mission
    raise AttributeError(f"module 'auvsim.mission' has no attribute {name!r}")
