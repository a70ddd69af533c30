"""The onboard sensors and trackers as the mission loop sees them (paper Sec. 3.2, 4.1).

Structural protocols (``typing.Protocol``): :class:`auvsim.onboard.sensors.Sonar`,
:class:`auvsim.onboard.sensors.HADCP` and the PMHT trackers of :mod:`planner.tracking.tracks` fit
them
without inheriting; a stub in a test only needs the same methods. The planning side (the
forecast provider and the path planner) is in :mod:`planner.interfaces`.

Units: SI, ENU frame (x east, y north), headings counter-clockwise from east [rad].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from planner.tracking.tracks import Track

__all__ = ["CurrentSensor", "ObstacleSensor", "Tracker"]


class _RangeSettings(Protocol):
    # Read-only members: a sensor's frozen settings dataclass fits (a plain attribute here
    # would ask for a writable one of exactly this type).
    @property
    def range_m(self) -> float: ...


@runtime_checkable
class ObstacleSensor(Protocol):
    """A detecting sonar: obstacle positions within range and field of view."""

    @property
    def settings(self) -> _RangeSettings:
        """``range_m`` [m] decides which tracks re-sensing can correct."""
        ...

    def due(self, t_s: float) -> bool:
        """Whether a scan is due at ``t_s`` [s] (the sensor's period, Sec. 4.1)."""
        ...

    def covers(self, own_xy: np.ndarray, own_heading_rad: float, xy: np.ndarray) -> np.ndarray:
        """(M, 2) points -> (M,) bool: inside the sensor's coverage from the own pose."""
        ...

    def scan(self, own_xy: np.ndarray, own_heading_rad: float, obstacles_xy: np.ndarray):
        """True obstacle positions (K, 2) [m] -> detections (m, 2) [m] (clutter included)."""
        ...


@runtime_checkable
class CurrentSensor(Protocol):
    """An H-ADCP read as vortex parameters ``[x, y, Γ, δ]`` (paper Sec. 3.2, 5.1)."""

    @property
    def settings(self) -> _RangeSettings: ...

    def due(self, t_s: float) -> bool: ...

    def senses(self, own_xy: np.ndarray, own_heading_rad: float, vortices: np.ndarray):
        """(M, >=4) vortex states -> (M,) bool: the beam is within reach of the vortex."""
        ...

    def measure(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        vortices: np.ndarray,
        return_sources: bool = False,
    ):
        """True vortex states (V, 6) -> measurements (m, 4) [m, m, m²/s, m]."""
        ...


@runtime_checkable
class Tracker(Protocol):
    """A multi-target tracker fed one scan at a time (the PMHT of
    :mod:`planner.tracking.tracks`)."""

    @property
    def tracks(self) -> Sequence[Track]:
        """The confirmed tracks."""
        ...

    def step(
        self,
        t_s: float,
        measurements: np.ndarray,
        in_view: Callable[[np.ndarray], np.ndarray] | None = None,
        measurement_covs: np.ndarray | None = None,
    ) -> None:
        """One scan at ``t_s`` [s]; ``measurement_covs`` (m, d, d): per-row noise (the beam
        H-ADCP's fit), None: the tracker's own measurement noise."""
        ...
