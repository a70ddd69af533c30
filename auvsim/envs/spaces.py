"""The actions and observations of the testbed's environments, defined once for both APIs.

:class:`auvsim.envs.AUVOceanEnv` (Gymnasium) and :mod:`auvsim.suite` (dm_control / dm_env)
read the same arrays from here: :func:`action_bounds` and :func:`observation_fields` give the
shape, dtype and bounds of every array, :func:`gym_action_space` /
:func:`gym_observation_space` wrap them as Gymnasium spaces and :func:`dm_action_spec` /
:func:`dm_observation_spec` as ``dm_env.specs.BoundedArray`` (the same ``low``/``high`` arrays,
so the two can never disagree). The meaning and units of each field are in
:mod:`auvsim.envs.ocean_env`'s module docstring.

Nothing here imports Gymnasium or dm_env at module level: each wrapper imports its library.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from gymnasium import spaces as gym_spaces

__all__ = [
    "ACTION_KINDS",
    "LAND_CLEARANCE_CAP_M",
    "Field",
    "action_bounds",
    "dm_action_spec",
    "dm_observation_spec",
    "gym_action_space",
    "gym_observation_space",
    "observation_fields",
]

ACTION_KINDS = ("course", "course_speed", "waypoint", "line")
LAND_CLEARANCE_CAP_M = 1000.0


@dataclass(frozen=True)
class Field:
    """One observation array: ``low``/``high`` have the field's full shape and dtype.

    ``binary`` marks a 0/1 flag array (Gymnasium ``MultiBinary``, int8).
    """

    low: np.ndarray
    high: np.ndarray
    binary: bool = False

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.low.shape)

    @property
    def dtype(self) -> np.dtype:
        return self.low.dtype


def action_bounds(
    kind: str, speed_range_mps: tuple[float, float], waypoint_range_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float32 arrays of the action ``kind`` (one of :data:`ACTION_KINDS`).

    course (1,): χ in [-π, π] rad; course_speed (2,): χ and water speed in
    [v_min, v_max] m/s; waypoint (2,): an (east, north) offset in [-R, R] m; line (2, 2): two
    such offsets.
    """
    f32 = np.float32
    if kind == "course":
        return np.full(1, -np.pi, f32), np.full(1, np.pi, f32)
    if kind == "course_speed":
        lo, hi = (float(v) for v in speed_range_mps)
        return np.array([-np.pi, lo], f32), np.array([np.pi, hi], f32)
    r = float(waypoint_range_m)
    if kind == "waypoint":
        return np.full(2, -r, f32), np.full(2, r, f32)
    if kind == "line":
        return np.full((2, 2), -r, f32), np.full((2, 2), r, f32)
    raise ValueError(f"action must be one of {', '.join(ACTION_KINDS)}; got {kind!r}")


def observation_fields(n_obstacles: int, grid_size: int) -> OrderedDict[str, Field]:
    """Every observation array, in the order of the observation table (K, G as given)."""
    inf = np.inf
    k, g = int(n_obstacles), int(grid_size)

    def box(shape, low=-inf, high=inf) -> Field:
        return Field(np.full(shape, low, np.float32), np.full(shape, high, np.float32))

    def flags(n: int) -> Field:
        return Field(np.zeros(n, np.int8), np.ones(n, np.int8), binary=True)

    pose = Field(
        np.array([-inf, -inf, -np.pi], np.float32), np.array([inf, inf, np.pi], np.float32)
    )
    return OrderedDict(
        pose=pose,
        velocity=box((3,)),
        goal=box((2,)),
        current=box((2,)),
        current_grid=box((g, g, 2)),
        obstacles=box((k, 4)),
        obstacle_cov=box((k, 2, 2)),
        obstacle_mask=flags(k),
        land_clearance=box((1,), 0.0, LAND_CLEARANCE_CAP_M),
        plan=box((2, 2)),
        plan_valid=flags(1),
        emergency=flags(1),
        time=box((1,), 0.0),
    )


# ---------------------------------------------------------------------- Gymnasium
def gym_action_space(kind: str, speed_range_mps, waypoint_range_m) -> gym_spaces.Box:
    """The action as a ``gymnasium.spaces.Box`` (float32)."""
    from gymnasium import spaces

    low, high = action_bounds(kind, speed_range_mps, waypoint_range_m)
    return spaces.Box(low, high, dtype=np.float32)


def gym_observation_space(n_obstacles: int, grid_size: int) -> gym_spaces.Dict:
    """The observation as a ``gymnasium.spaces.Dict`` of ``Box`` / ``MultiBinary``."""
    from gymnasium import spaces

    out: dict[str, Any] = {}
    for name, f in observation_fields(n_obstacles, grid_size).items():
        out[name] = spaces.MultiBinary(f.shape[0]) if f.binary else spaces.Box(f.low, f.high)
    return spaces.Dict(out)


# ---------------------------------------------------------------------- dm_env
def dm_action_spec(kind: str, speed_range_mps, waypoint_range_m):
    """The action as a ``dm_env.specs.BoundedArray`` (float32, the Gymnasium bounds)."""
    from dm_env import specs

    low, high = action_bounds(kind, speed_range_mps, waypoint_range_m)
    return specs.BoundedArray(low.shape, np.float32, low, high, name=kind)


def dm_observation_spec(n_obstacles: int, grid_size: int) -> OrderedDict:
    """The observation as an ordered dict of ``dm_env.specs.BoundedArray``."""
    from dm_env import specs

    return OrderedDict(
        (name, specs.BoundedArray(f.shape, f.dtype, f.low, f.high, name=name))
        for name, f in observation_fields(n_obstacles, grid_size).items()
    )
