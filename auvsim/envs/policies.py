"""Baseline policies for :class:`auvsim.envs.AUVOceanEnv` (observation -> action, no state).

* :class:`PlanFollowingPolicy` follows the reference plan of ``obs["plan"]`` (make the env
  with ``planner="fcp"``: the paper's planner keeps that plan up to date on the mission's
  schedule). It reproduces ``python -m auvsim.run planner=fcp`` for the same seed. With no
  valid plan (a failed departure plan) it heads for the goal.
* :class:`GreedyHeadingPolicy` heads straight for the goal, ignoring currents, obstacles and
  land: the floor a learned policy should beat.

Both work for every action kind and take the batched observations of a vector env as well
(a leading axis).
"""

from __future__ import annotations

import numpy as np

__all__ = ["GreedyHeadingPolicy", "PlanFollowingPolicy"]


def _action_kind(action_space) -> str:
    shape = tuple(action_space.shape)
    if shape == (1,):
        return "course"
    if shape == (2, 2):
        return "line"
    if shape == (2,):
        return "course_speed" if float(action_space.low[1]) > 0.0 else "waypoint"
    raise ValueError(f"not an AUVOceanEnv action space: {action_space}")


class _LinePolicy:
    """Fly a line given as two points a -> b relative to the hull (east, north) [m].

    ``course`` actions get the LOS course to that line, χ = π_ab - atan(y_e/Δ) (the
    guidance's law, ``auvsim.vehicle.guidance``; y_e the hull's signed offset left of the line, Δ
    the
    lookahead); ``waypoint`` actions get b; ``line`` actions get (a, b).
    """

    def __init__(self, action_space, speed_mps: float = 1.0, lookahead_m: float = 15.0) -> None:
        self.action_space = action_space
        self.kind = _action_kind(action_space)
        self.speed_mps = float(speed_mps)
        self.lookahead_m = float(lookahead_m)

    def _line(self, obs: dict) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def __call__(self, obs: dict) -> np.ndarray:
        a, b = (np.asarray(p, dtype=np.float64) for p in self._line(obs))  # (..., 2) each
        r = float(np.max(self.action_space.high))
        if self.kind == "line":
            return np.clip(np.stack((a, b), -2), -r, r).astype(np.float32)
        if self.kind == "waypoint":
            n = np.hypot(b[..., 0], b[..., 1])[..., None]
            return np.where(n > r, b * (r / np.maximum(n, 1e-9)), b).astype(np.float32)
        d = b - a
        angle = np.arctan2(d[..., 1], d[..., 0])
        length = np.maximum(np.hypot(d[..., 0], d[..., 1]), 1e-9)
        # The hull is at the origin: its offset left of the line a->b is cross(d, -a)/|d|.
        y_e = (d[..., 0] * -a[..., 1] - d[..., 1] * -a[..., 0]) / length
        chi = (angle - np.arctan(y_e / self.lookahead_m))[..., None]
        chi = (chi + np.pi) % (2.0 * np.pi) - np.pi
        if self.kind == "course":
            return chi.astype(np.float32)
        return np.concatenate((chi, np.full_like(chi, self.speed_mps)), -1).astype(np.float32)


class GreedyHeadingPolicy(_LinePolicy):
    """Head for the goal: the line from the hull to ``obs["goal"]``."""

    def _line(self, obs: dict):
        goal = np.asarray(obs["goal"], dtype=np.float64)
        return np.zeros_like(goal), goal


class PlanFollowingPolicy(_LinePolicy):
    """Follow the reference plan: the line through ``obs["plan"]`` (its point at the hull's
    progress and the one ``plan_lookahead_m`` ahead); the goal when no plan is kept."""

    def _line(self, obs: dict):
        plan = np.asarray(obs["plan"], dtype=np.float64)  # (..., 2, 2)
        goal = np.asarray(obs["goal"], dtype=np.float64)
        valid = np.asarray(obs["plan_valid"])[..., :1].astype(bool)
        a = np.where(valid, plan[..., 0, :], 0.0)
        b = np.where(valid, plan[..., 1, :], goal)
        return a, b
