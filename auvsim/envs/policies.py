"""Baseline policies for :class:`auvsim.envs.AUVOceanEnv` (observation -> action, no state).

* :class:`PlanFollowingPolicy` steers to ``obs["plan"]``, the reference plan's point
  ``plan_lookahead_m`` ahead of the hull (make the env with ``planner="fcp"``: the paper's
  planner keeps that plan up to date on the mission's schedule). It reproduces
  ``python -m auvsim.run planner=fcp`` for the same seed. With no valid plan (a failed
  departure plan) it falls back to the greedy heading.
* :class:`GreedyHeadingPolicy` heads straight for the goal (pure pursuit of ``obs["goal"]``),
  ignoring currents, obstacles and land: the lower bound a learned policy should beat.

Both work for every action kind (``course``, ``course_speed`` at the scenario speed,
``waypoint``) and take batched observations of a vector env as well (leading axis).
"""

from __future__ import annotations

import numpy as np

__all__ = ["GreedyHeadingPolicy", "PlanFollowingPolicy"]


class _TargetPolicy:
    """Steer towards a target vector (east, north) [m] relative to the hull."""

    def __init__(self, action_space, speed_mps: float = 1.0) -> None:
        self.action_space = action_space
        self.speed_mps = float(speed_mps)
        shape = action_space.shape
        if shape == (1,):
            self.kind = "course"
        elif shape == (2,) and float(action_space.low[1]) > 0.0:
            self.kind = "course_speed"
        elif shape == (2,):
            self.kind = "waypoint"
        else:
            raise ValueError(f"unsupported action space {action_space}")

    def _target(self, obs: dict) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, obs: dict) -> np.ndarray:
        vec = np.asarray(self._target(obs), dtype=np.float64)  # (..., 2)
        if self.kind == "waypoint":
            r = float(self.action_space.high[0])
            n = np.hypot(vec[..., 0], vec[..., 1])[..., None]
            vec = np.where(n > r, vec * (r / np.maximum(n, 1e-9)), vec)
            return vec.astype(np.float32)
        chi = np.arctan2(vec[..., 1], vec[..., 0])[..., None]
        if self.kind == "course":
            return chi.astype(np.float32)
        speed = np.full_like(chi, self.speed_mps)
        return np.concatenate((chi, speed), -1).astype(np.float32)


class GreedyHeadingPolicy(_TargetPolicy):
    """Head for the goal: the course is the bearing of ``obs["goal"]``."""

    def _target(self, obs: dict) -> np.ndarray:
        return obs["goal"]


class PlanFollowingPolicy(_TargetPolicy):
    """Follow the reference plan: steer to ``obs["plan"]`` (the goal when no plan is kept)."""

    def _target(self, obs: dict) -> np.ndarray:
        valid = np.asarray(obs["plan_valid"])[..., :1].astype(bool)
        return np.where(valid, obs["plan"], obs["goal"])
