"""How the true obstacles move: constant velocity, coordinated turns, or a Markov switch.

``scenario.obstacles.motion`` (issue 24):

* ``cv`` - the paper's Eq. 6-7: constant velocity plus white acceleration noise
  (:func:`auvsim.world.truth.simulate_cv`, unchanged);
* ``ct`` - a coordinated turn: the velocity vector rotates at a constant turn rate ω
  [rad/s] (ω > 0 counter-clockwise), one rate per obstacle (explicit ``turn_rate_rad_s`` or
  drawn from ``turn_rate_range_rad_s`` with a random sign);
* ``switching`` - the classic IMM benchmark: a two-state Markov chain per obstacle between
  straight runs (ω = 0) and turns, exponential sojourn times with means ``mean_straight_s``
  and ``mean_turn_s``; each turn draws its rate magnitude uniformly from
  ``turn_rate_range_rad_s`` and its sign at random.

The same white acceleration noise of Eq. 7 (intensity ``obstacles.q``) is added in every
motion, drawn from the ``world_noise`` stream exactly as the CV truth draws it, so a CV and a
CT world of one seed share their noise. The manoeuvres (turn rates, sojourn times) come from
the ``manoeuvres`` stream, one child generator per obstacle, so obstacle i's manoeuvres do not
depend on how many obstacles there are, and a CV world draws nothing from it.

The turn is integrated exactly over each truth step with complex numbers: velocity
``v' = v e^{iωT}``, position ``p' = p + v (e^{iωT} - 1) / (iω)`` (the arc of the circle the
velocity describes). The onboard CT model (``planner.tracking.imm``) writes the same motion as
a real 4 x 4 transition; this independent form is what its tests compare it with.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from auvsim.world.resumable import drain
from planner.tracking.motion_model import cv_process_noise

__all__ = [
    "MOTIONS", "constant_turn_rates", "simulate_turning", "simulate_turning_steps",
    "switching_turn_rates",
]  # fmt: skip

#: The accepted values of ``scenario.obstacles.motion``.
MOTIONS = ("cv", "ct", "switching")


def _signed_rates(rng: np.random.Generator, n: int, rate_range: tuple[float, float]) -> np.ndarray:
    """``n`` turn rates: magnitude uniform in ``rate_range`` [rad/s], sign ±1 at random."""
    lo, hi = float(rate_range[0]), float(rate_range[1])
    magnitude = rng.uniform(lo, hi, size=n)
    return np.where(rng.random(n) < 0.5, -magnitude, magnitude)


def constant_turn_rates(
    rngs: list[np.random.Generator], n_steps: int, rate_range: tuple[float, float]
) -> np.ndarray:
    """``ct``: one drawn turn rate per obstacle, held over the horizon -> (n_steps, K) [rad/s]."""
    rates = np.array([_signed_rates(g, 1, rate_range)[0] for g in rngs])
    return np.broadcast_to(rates, (n_steps, len(rngs))).copy()


def switching_turn_rates(
    rngs: list[np.random.Generator],
    n_steps: int,
    dt_s: float,
    mean_straight_s: float,
    mean_turn_s: float,
    rate_range: tuple[float, float],
) -> np.ndarray:
    """``switching``: a straight/turn Markov chain per obstacle -> (n_steps, K) [rad/s].

    Row k is the turn rate held over step k (``[k dt, (k+1) dt)``). The first mode is drawn
    from the chain's stationary distribution (straight with probability
    ``mean_straight_s / (mean_straight_s + mean_turn_s)``); sojourns are exponential with the
    given means, rounded to whole truth steps (at least one).
    """
    out = np.zeros((n_steps, len(rngs)))
    p_straight = mean_straight_s / (mean_straight_s + mean_turn_s)
    for k, rng in enumerate(rngs):
        turning = bool(rng.random() >= p_straight)
        step = 0
        while step < n_steps:
            mean = mean_turn_s if turning else mean_straight_s
            length = max(1, int(round(rng.exponential(mean) / dt_s)))
            if turning:
                out[step : step + length, k] = _signed_rates(rng, 1, rate_range)[0]
            step += length
            turning = not turning
    return out


def simulate_turning(
    x0: np.ndarray, turn_rates: np.ndarray, q: float, dt_s: float, rng: np.random.Generator
) -> np.ndarray:
    """Sample turning trajectories with Eq. 7 process noise.

    Args:
        x0: (K, 4) initial states [x, y, vx, vy] [m, m/s].
        turn_rates: (n_steps, K) turn rate over each step [rad/s] (0 = straight).
        q: white acceleration noise intensity [m/s^1.5] (as ``simulate_cv``).
        rng: the noise generator; drawn exactly as ``simulate_cv`` draws it.

    Returns:
        (n_steps + 1, K, 4) states at t = 0, dt, ..., n_steps·dt.
    """
    return drain(simulate_turning_steps(x0, turn_rates, q, dt_s, rng))


#: Steps of a turning trajectory simulated between two pauses of a resumable generation
#: (about 1 ms: a turning step costs some ten times a CV step).
TURNING_STEPS_PER_SLICE = 50


def simulate_turning_steps(
    x0: np.ndarray, turn_rates: np.ndarray, q: float, dt_s: float, rng: np.random.Generator
) -> Generator[None, None, np.ndarray]:
    """:func:`simulate_turning` resumable: pauses (yields None) after each
    ``TURNING_STEPS_PER_SLICE`` steps and returns the same trajectories, to the bit (the noise
    is drawn before the first step)."""
    x0 = np.atleast_2d(np.asarray(x0, float))
    n_steps = turn_rates.shape[0]
    out = np.empty((n_steps + 1,) + x0.shape)
    out[0] = x0
    if q > 0:
        chol = np.linalg.cholesky(cv_process_noise(dt_s, q))
        noise = rng.standard_normal((n_steps,) + x0.shape) @ chol.T
    else:
        noise = np.zeros((n_steps,) + x0.shape)
    rotation = np.exp(1j * turn_rates * dt_s)  # (n_steps, K)
    # (e^{iωT} - 1) / (iω), which tends to T as ω -> 0 (a straight step).
    small = np.abs(turn_rates) < 1e-12
    safe = np.where(small, 1.0, turn_rates)
    arc = np.where(small, dt_s, (rotation - 1.0) / (1j * safe))
    for k in range(n_steps):
        p = out[k, :, 0] + 1j * out[k, :, 1]
        v = out[k, :, 2] + 1j * out[k, :, 3]
        p_next = p + v * arc[k]
        v_next = v * rotation[k]
        out[k + 1] = np.stack([p_next.real, p_next.imag, v_next.real, v_next.imag], axis=-1)
        out[k + 1] += noise[k]
        if (k + 1) % TURNING_STEPS_PER_SLICE == 0:
            yield
    return out
