"""The settings of a PMHT + Kalman tracker (:mod:`planner.tracking.tracks`): noise intensities,
measurement noise, assignment priors, gates, the M-of-N logic and the PMHT window, with their
checks and the paper's two presets (obstacles, vortices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TrackerSettings"]


@dataclass(frozen=True)
class TrackerSettings:
    """Settings of a PMHT + Kalman tracker.

    Attributes:
        q: CV process-noise intensity of Eq. 7 [m/s^1.5] (centre of an obstacle or vortex).
        random_walk_q: intensities of the extra random-walk states (vortex Γ [m²/s^1.5],
            δ [m/s^0.5]); empty for obstacles.
        measurement_std: standard deviations of the measured components (R is diagonal):
            ``(σx, σy)`` for the sonar, ``(σx, σy, σΓ, σδ)`` for the H-ADCP.
        p_detect: detection probability used by PMHT's assignment priors.
        clutter_density: false alarms per scan per unit measurement-space volume
            (sonar: clutter rate / covered area [1/m²]).
        gate_prob: chi-square gate probability of a hard assignment and of the birth
            suppression (0.9999 -> d² <= 18.4 in 2-D). Loose on purpose: PMHT's weights
            already weigh a return against clutter; a tight gate (0.99) throws away 1 % of
            true returns, biases NEES low and spawns duplicate tracks.
        tentative_gate_prob: the tighter gate of a tentative track's hard assignment
            (0.99 -> 9.21 in 2-D): halves the gate area per scan, so clutter confirms
            about 4 times less often over an M-of-N window.
        confirm_m, confirm_n: a tentative track is confirmed with ``confirm_m`` hits in its
            first ``confirm_n`` scans (birth included), otherwise deleted.
        delete_misses: a confirmed track is deleted after this many consecutive missed
            scans (scans in which it was in view and got no measurement).
        max_position_var_m2: ... or when trace of its position covariance exceeds this.
        init_speed_std_mps: prior standard deviation of a new track's velocity per axis.
        init_diffuse_std: prior standard deviation of the measured states of a new track
            (large: the first measurement sets them).
        pmht_window: scans in PMHT's sliding batch (1 = single-scan association).
        pmht_iterations: maximum EM iterations per scan (stops early once no weight
            moves by more than 1e-3).
    """

    q: float = 1e-3
    random_walk_q: tuple[float, ...] = ()
    measurement_std: tuple[float, ...] = (1.0, 1.0)
    p_detect: float = 0.9
    clutter_density: float = 5.0 / (np.pi * 300.0**2)
    gate_prob: float = 0.9999
    tentative_gate_prob: float = 0.99
    confirm_m: int = 3
    confirm_n: int = 5
    delete_misses: int = 5
    max_position_var_m2: float = 1.0e4
    init_speed_std_mps: float = 1.0
    init_diffuse_std: float = 1.0e3
    pmht_window: int = 4
    pmht_iterations: int = 4

    def __post_init__(self) -> None:
        if self.q < 0 or any(v < 0 for v in self.random_walk_q):
            raise ValueError(f"process noise must be >= 0; got q={self.q}, {self.random_walk_q}")
        if len(self.measurement_std) < 2 or any(s <= 0 for s in self.measurement_std):
            raise ValueError(
                f"measurement_std must be >= 2 positive values; got {self.measurement_std}"
            )
        if len(self.measurement_std) != 2 + len(self.random_walk_q):
            raise ValueError(
                "measurement_std must cover x, y and each random-walk state; got "
                f"{self.measurement_std} with random_walk_q {self.random_walk_q}"
            )
        if not 0 < self.p_detect <= 1:
            raise ValueError(f"p_detect must be in (0, 1]; got {self.p_detect}")
        if not self.clutter_density > 0:
            raise ValueError(f"clutter_density must be > 0; got {self.clutter_density}")
        if not 0 < self.gate_prob < 1 or not 0 < self.tentative_gate_prob < 1:
            raise ValueError(
                f"gate probabilities must be in (0, 1); got {self.gate_prob}, "
                f"{self.tentative_gate_prob}"
            )
        if not 1 <= self.confirm_m <= self.confirm_n:
            raise ValueError(
                f"need 1 <= confirm_m <= confirm_n; got {self.confirm_m}/{self.confirm_n}"
            )
        if self.delete_misses < 1 or self.pmht_window < 1 or self.pmht_iterations < 1:
            raise ValueError(
                "delete_misses, pmht_window and pmht_iterations must be >= 1; got "
                f"{self.delete_misses}, {self.pmht_window}, {self.pmht_iterations}"
            )

    @classmethod
    def paper(cls) -> TrackerSettings:
        """Obstacle tracker for the paper's sonar (σ 1 m, Pd 0.9, 5 false alarms per scan)."""
        return cls()

    @classmethod
    def vortices(cls) -> TrackerSettings:
        """Vortex tracker for the paper's H-ADCP noise (variances 1, 0.5, 0.5; Section 5.1).

        Process noise matches the truth model of ``auvsim.world.truth`` (centre 5e-4 m/s^1.5,
        Γ 0.05 m²/s^1.5, δ 0.01 m/s^0.5). The H-ADCP has no clutter model, so the clutter
        density is a tiny floor (it only keeps the assignment normalisation finite); a
        vortex is confirmed on 2 of 3 scans.
        """
        return cls(
            q=5e-4,
            random_walk_q=(0.05, 0.01),
            measurement_std=(1.0, 1.0, 0.5**0.5, 0.5**0.5),
            p_detect=0.95,
            clutter_density=1e-12,
            confirm_m=2,
            confirm_n=3,
            delete_misses=3,
            max_position_var_m2=1.0e4,
            init_speed_std_mps=0.3,
        )

    @property
    def gate(self) -> float:
        # Imported here: the recorder's child unpickles tracks and needs no scipy (~0.1 s).
        from scipy.special import chdtri  # chdtri(k, 1 - p) is chi2.ppf(p, k)

        return float(chdtri(len(self.measurement_std), 1.0 - self.gate_prob))

    @property
    def tentative_gate(self) -> float:
        from scipy.special import chdtri

        return float(chdtri(len(self.measurement_std), 1.0 - self.tentative_gate_prob))
