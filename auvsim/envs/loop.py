"""The mission driven from outside one tick at a time: what the environments step.

:class:`SteppedMission` is a :class:`auvsim.mission.loop.Mission` (the same constructor, so the
same world, hull, guidance, sensors, trackers and RNG streams as ``python -m auvsim.run``) run
through its own three steps, :meth:`~auvsim.mission.loop.Mission.depart`,
:meth:`~auvsim.mission.loop.Mission.tick` and :meth:`~auvsim.mission.loop.Mission.finish`:
there is one tick and no copy of any of its steps here. What differs is the seam of who
supplies the path (:mod:`auvsim.mission.steering`):

* ``steering="agent"``: the environment's action is the path
  (:meth:`SteppedMission.command_path`); the configured planner's plan, when kept
  (``reference_planner=True``), is only offered (:meth:`SteppedMission.plan_points`);
* ``steering="plan"``: the plan itself is flown, so the episode is ``python -m auvsim.run``'s
  mission tick for tick (same metrics to the bit).

Sensing: ``"duty_cycle"`` is the mission's (pre-departure, then only before a re-plan and
during an emergency); ``"continuous"`` keeps the sensors on all the time (what a learned
policy that reads the estimates needs).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from auvsim.mission.loop import SENSING_MODES, Mission, TickEvents
from auvsim.mission.metrics import METRIC_KEYS
from auvsim.mission.steering import STEERING_MODES, PlanCursor
from auvsim.world.truth import TruthWorld

__all__ = ["SENSING_MODES", "STEERING_MODES", "PlanCursor", "SteppedMission", "TickEvents"]


class SteppedMission(Mission):
    """The mission loop one tick at a time, with the path to fly given from outside.

    Args:
        cfg: the composed config (``auvsim.config.schema.compose``); ``cfg.seed`` is the world's.
        world: the truth world for that seed.
        reference_planner: keep the configured planner's plan up to date on the mission's
            schedule (departure, re-plan triggers, after emergencies, at the path end).
        sensing: one of :data:`SENSING_MODES`.
        steering: ``"agent"`` (the default: the environment's actions steer) or ``"plan"``
            (the plan is flown; needs ``reference_planner``).
        recorder: a Rerun recorder (``auvsim.recording.open_recorder``) or None.
        onboard: the onboard system (``auvsim.onboard.builder.build_onboard(cfg, world)``,
            built here when None).
    """

    def __init__(
        self,
        cfg,
        world: TruthWorld,
        *,
        reference_planner: bool,
        sensing: str,
        steering: str = "agent",
        recorder=None,
        onboard=None,
    ) -> None:
        super().__init__(
            cfg,
            world,
            recorder=recorder,
            onboard=onboard,
            steering=steering,
            planning=reference_planner,
            sensing=sensing,
        )
        self.reference_planner = reference_planner

    def start(self) -> None:
        """Pre-departure sensing, then (with a reference planner) the departure plan."""
        self.depart()

    def start_steps(self) -> Iterator[bool | None]:
        """:meth:`start` resumable: yields True after each pre-departure sensing second, None
        at a pause inside one, and False before the departure plan (which the last
        resumption runs)."""
        return self.depart_steps()

    @property
    def in_emergency(self) -> bool:
        return self.threats.in_emergency

    @property
    def collisions(self) -> int:
        return self.threats.collisions

    @property
    def manoeuvres(self) -> int:
        return self.threats.manoeuvres

    @property
    def penalty_s(self) -> float:
        return self.threats.penalty_total_s

    def plan_points(self, lookahead_m: float) -> np.ndarray | None:
        """The reference plan's points at the hull's progress and ``lookahead_m`` beyond it
        -> (2, 2) [m], or None without a plan."""
        return self.reference_points(lookahead_m)

    def metrics_record(self, planner_name: str | None = None) -> dict:
        """The ``metrics.json`` record of the episode so far (the mission's one builder);
        ``planner_name`` names who flew when it is not the configured planner."""
        out = dict.fromkeys(METRIC_KEYS)  # every key, None where this run measured nothing
        out.update(self.finish())
        if planner_name is not None:
            out["planner"] = planner_name
        return out
