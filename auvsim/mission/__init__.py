"""The closed loop of the paper's Fig. 1: ``Mission`` and its tick (``loop``), when to re-plan
(``replanning``), clearances and the emergency manoeuvre (``threats``), stops, signals and the
stall guard (``safeguards``), the ``metrics.json`` contract (``metrics``), the run's files
(``outputs``) and the kernels' warm-up (``warmup``).

``auvsim.mission.run_from_overrides`` and ``auvsim.mission.run_mission`` (documented entry
points) are the ``loop`` module's, imported on first use.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    if name in ("run_from_overrides", "run_mission", "Mission"):
        from auvsim.mission import loop

        return getattr(loop, name)
    raise AttributeError(f"module 'auvsim.mission' has no attribute {name!r}")
