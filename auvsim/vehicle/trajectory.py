"""A flown trajectory: the rows the hull loop records, one per control period."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Trajectory"]


@dataclass
class Trajectory:
    """A flown trajectory, one row per control step, recorded at the end of the step.

    Attributes (n rows): t_s [s]; x, y [m]; psi [rad] (unwrapped hinge angle); u, v [m/s]
    body-frame velocity over ground; r [rad/s]; vg (n, 2) ground velocity [m/s];
    current (n, 2) current at the hull [m/s]; u_r (n,) water-relative surge [m/s];
    cross_track_m [m]; energy_j cumulative shaft energy [J]; rpm (actual); rudder_rad
    (actual); progress_m [m] arc length along the path; reached_end: path end detected.
    """

    t_s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    vg: np.ndarray
    current: np.ndarray
    u_r: np.ndarray
    cross_track_m: np.ndarray
    energy_j: np.ndarray
    rpm: np.ndarray
    rudder_rad: np.ndarray
    progress_m: np.ndarray
    reached_end: bool = False

    _ARRAYS = (
        "t_s x y psi u v r vg current u_r cross_track_m energy_j rpm rudder_rad progress_m"
    ).split()

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def xy(self) -> np.ndarray:
        """Positions (n, 2) [m]."""
        return np.stack((self.x, self.y), axis=-1)

    @classmethod
    def empty(cls) -> Trajectory:
        z = np.zeros(0)
        z2 = np.zeros((0, 2))
        kw: dict[str, Any] = {k: (z2 if k in ("vg", "current") else z) for k in cls._ARRAYS}
        return cls(**kw)

    @classmethod
    def concatenate(cls, parts) -> Trajectory:
        """Join trajectories in time order; ``reached_end`` is that of the last part."""
        parts = list(parts)
        if not parts:
            return cls.empty()
        kw = {k: np.concatenate([getattr(p, k) for p in parts]) for k in cls._ARRAYS}
        return cls(**kw, reached_end=parts[-1].reached_end)
