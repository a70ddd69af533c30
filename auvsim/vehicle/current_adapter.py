"""Any current field as the hull kernels see it over one control interval.

The compiled hull loop (:mod:`auvsim.vehicle.hydro_kernels`) takes the current in one of three
forms (``kind``): uniform, exact moving Lamb-Oseen vortex states at every physics step, or a
first-order Taylor expansion. :class:`CurrentAdapter` turns a
:class:`planner.currents.fields.CurrentField` into the right one.
"""

from __future__ import annotations

import numpy as np

from auvsim.vehicle import hydro_kernels as hk
from planner.currents.fields import (
    CurrentField,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
)

__all__ = ["CurrentAdapter"]


class CurrentAdapter:
    """Turns any CurrentField into the kernels' representation for one control interval.

    MovingVortexField (and SumCurrent of vortex fields and uniform/zero currents) becomes
    exact vortex states at every physics-step time (one vectorised ``states_at`` call per
    control interval); UniformCurrent/ZeroCurrent a constant; anything else a first-order
    Taylor expansion (velocity, gradient and ∂/∂t by central differences, one vectorised
    ``velocity`` call per expansion).
    """

    def __init__(self, current: CurrentField) -> None:
        if not hasattr(current, "velocity"):
            raise ValueError(f"current must be a CurrentField; got {type(current).__name__}")
        self.field = current
        self.uniform = np.zeros(2)
        self.vortex_fields: list[MovingVortexField] = []
        self.taylor = np.zeros(11)
        self.nodes = np.zeros((1, 1, 6))
        self._fills: list = []  # per vortex field: how to fill its states (bind)
        self._slots: list = []
        self._fills_k = 0
        self.nodes[..., 5] = 1.0
        flat = self._flatten(current)
        if flat is None:
            self.kind = hk.CURRENT_TAYLOR
        elif self.vortex_fields:
            self.kind = hk.CURRENT_VORTEX
        else:
            self.kind = hk.CURRENT_UNIFORM

    def _flatten(self, f) -> bool | None:
        if isinstance(f, ZeroCurrent):
            return True
        if isinstance(f, UniformCurrent):
            self.uniform = self.uniform + np.asarray(f.velocity_mps, dtype=float)
            return True
        if isinstance(f, MovingVortexField):
            self.vortex_fields.append(f)
            return True
        if isinstance(f, SumCurrent):
            for g in f.fields:
                if self._flatten(g) is None:
                    self.uniform = np.zeros(2)
                    self.vortex_fields = []
                    return None
            return True
        return None

    def prepare(self, t_s: float, offsets_s: np.ndarray) -> None:
        """Vortex states at the physics-step times ``t_s + offsets_s`` (K + 1,) -> ``nodes``."""
        if self.kind != hk.CURRENT_VORTEX:
            return
        if self._fills_k != offsets_s.shape[0]:
            self.bind(offsets_s.shape[0])
        # Called every control period: the per-field work is decided once in bind.
        for constant_velocity, a, b, buf in self._fills:
            if constant_velocity:  # Eq. 11 exactly: a = states at time b
                hk.cv_nodes(a, t_s - b, offsets_s, buf)
            else:  # sampled (noisy) tracks, the compiled twin of states_at: a times, b states
                hk.sampled_nodes(a, b, float(t_s), offsets_s, buf)
        for lo, hi, buf in self._slots:
            self.nodes[:, lo:hi] = buf

    def bind(self, k1: int) -> None:
        """Buffers (K + 1, V, 6) per vortex field, and where each goes in ``nodes`` (which
        then stays the same array, so the hull loop may hold on to it)."""
        if self.kind != hk.CURRENT_VORTEX:
            return
        self._fills, self._slots, self._fills_k = [], [], k1
        lo = 0
        for vf in self.vortex_fields:
            buf = np.empty((k1, vf.n_vortices, 6))
            if vf.times_s.shape[0] == 1:
                self._fills.append((True, vf.states[0], float(vf.times_s[0]), buf))
            else:
                self._fills.append((False, vf.times_s, vf.states, buf))
            self._slots.append((lo, lo + vf.n_vortices, buf))
            lo += vf.n_vortices
        if len(self._fills) == 1:
            self.nodes = self._fills[0][3]  # one field: its buffer is the nodes, no copy
            self._slots = []
        else:
            self.nodes = np.empty((k1, lo, 6))

    def expand(self, x: float, y: float, t_s: float, h_m: float = 0.5, h_s: float = 0.5) -> None:
        """First-order Taylor expansion of a generic field about (x, y, t_s)."""
        pts = np.array([[x, y], [x + h_m, y], [x - h_m, y], [x, y + h_m], [x, y - h_m]] * 1)
        pts = np.concatenate([pts, [[x, y], [x, y]]])
        tt = np.array([t_s] * 5 + [t_s + h_s, t_s - h_s])
        v = np.asarray(self.field.velocity(pts, tt), dtype=float)
        tay = self.taylor
        tay[0:2] = v[0]
        tay[2] = (v[1, 0] - v[2, 0]) / (2 * h_m)
        tay[3] = (v[3, 0] - v[4, 0]) / (2 * h_m)
        tay[4] = (v[1, 1] - v[2, 1]) / (2 * h_m)
        tay[5] = (v[3, 1] - v[4, 1]) / (2 * h_m)
        tay[6:8] = (v[5] - v[6]) / (2 * h_s)
        tay[8], tay[9], tay[10] = x, y, t_s
