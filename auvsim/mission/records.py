"""What the mission loop keeps and reports: its clock, plans, duty cycle and tick events.

Small records shared by :mod:`auvsim.mission.loop` and what drives it (the environments):
the loop tick ``TICK_S``, the sensing modes, one :class:`PlanLog` per plan, the
:class:`DutyCycle` of the sensors (Sec. 4.1) and the :class:`TickEvents` of one tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SENSING_MODES", "TICK_S", "DutyCycle", "NoProgressBar", "PlanLog", "TickEvents"]

TICK_S = 1.0  # the loop tick [s]: sensing, threat checks and re-plan triggers
#: ``duty_cycle``: the mission's (Sec. 4.1); ``continuous``: the sensors never sleep.
SENSING_MODES = ("duty_cycle", "continuous")


@dataclass
class PlanLog:
    """One plan of the mission: when, its CPU cost [s], expected travel time [s], why."""

    t_s: float
    cpu_s: float
    expected_time_s: float
    trigger: str
    feasible: bool
    path: np.ndarray = field(repr=False)


@dataclass
class DutyCycle:
    """When the sensors are awake and when the next re-plan is due (Sec. 4.1).

    ``sensing_until_s``: the sensors scan while the clock is at or before it;
    ``replan_at_s``: the pending re-plan's time (None: none pending) and ``reason`` its trigger.
    """

    sensing_until_s: float = -math.inf
    replan_at_s: float | None = None
    reason: str = ""

    def awake(self, t_s: float) -> bool:
        return t_s <= self.sensing_until_s

    def replan_at(self, t_s: float, reason: str) -> None:
        self.replan_at_s, self.reason = t_s, reason


class NoProgressBar:
    """The progress bar of a run without one (same calls as tqdm's)."""

    def update(self, n: float) -> None:
        pass

    def close(self) -> None:
        pass


@dataclass
class TickEvents:
    """What happened in one tick (the environments turn it into reward and termination)."""

    elapsed_s: float = 0.0  # simulated time flown in the tick (to the arrival row at the goal)
    new_manoeuvres: int = 0
    new_collisions: int = 0
    reached_goal: bool = False
    failure: str | None = None  # land, region left, divergence, stall, timeout, no path
    emergency_ended: bool = False
    plan_changed: bool = False  # a new plan (not the kept rest of the old one) is in force
