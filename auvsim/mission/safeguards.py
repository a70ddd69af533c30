"""What a run does when something goes wrong: interruption, a crash, leaving the region (issue 14).

The mission loop (``auvsim.mission.loop``) calls these through a few one-line hooks, so they
survive a restructuring of the loop:

* :func:`left_region` after each loop tick: a hull pushed out of the chart's bounds ends the run
  with failure ``left_region`` (not "collision with land", which is what the chart's
  out-of-bounds cells used to report);
* :func:`partial_metrics` when the run stops early, by an unexpected exception (failure
  ``internal error: <type>: <message>``) or by SIGINT/SIGTERM (failure ``interrupted``): the
  metrics of the part flown so far, so ``metrics.json`` and ``trajectory.csv`` are still written;
* :func:`interrupt_signals` turns SIGTERM into the same :class:`RunInterrupted` as Ctrl-C
  (``KeyboardInterrupt``), and :func:`signals_deferred` keeps a second signal from cutting the
  writing of the files that record the first;
* :func:`presense_progress` is the progress bar of the pre-departure sensing (minutes with many
  vortices or a long ``mission.presense_s``).
"""

from __future__ import annotations

import contextlib
import math
import signal
import time

import numpy as np

from auvsim.mission.metrics import build_metrics

__all__ = [
    "INTERRUPTED",
    "RunInterrupted",
    "StallGuard",
    "interrupt_signals",
    "left_region",
    "partial_metrics",
    "presense_progress",
    "signals_deferred",
]

#: ``metrics.json`` failure of a run stopped by SIGINT or SIGTERM.
INTERRUPTED = "interrupted"
#: Exit status of an interrupted run (128 + SIGINT, the shell convention).
EXIT_INTERRUPTED = 130
#: ``metrics.json`` failure (prefix) of a run that ran out of memory.
OUT_OF_MEMORY = "out of memory"

#: The failure of a run whose hull leaves the charted region (the world is not defined there).
LEFT_REGION = "left_region"


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` says which."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_interrupted(signum, _frame) -> None:
    raise RunInterrupted(signum)


@contextlib.contextmanager
def interrupt_signals():
    """Inside: SIGINT and SIGTERM raise :class:`RunInterrupted` (main thread only)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in old:
        signal.signal(s, _raise_interrupted)
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def signals_deferred():
    """Inside: SIGINT/SIGTERM are held back, then delivered as one interruption on exit.

    Used while the files of a stopping run are written, so a second Ctrl-C (or the SIGTERM a
    supervisor sends after SIGINT) cannot leave a half-written ``metrics.json``.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in old:
        signal.signal(s, lambda signum, _f: pending.append(signum))
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
    if pending:
        raise RunInterrupted(pending[0])


def first_outside(x: np.ndarray, y: np.ndarray, bounds) -> int | None:
    """Index of the first of the (n,) points (x, y) [m] outside ``bounds``, or None."""
    (x0, y0), (x1, y1) = bounds
    out = np.flatnonzero((x < x0) | (x > x1) | (y < y0) | (y > y1))
    return int(out[0]) if out.size else None


def left_region(x: np.ndarray, y: np.ndarray, t_s: np.ndarray, bounds) -> str | None:
    """The ``left_region`` failure of the first row outside ``bounds``, or None.

    Args:
        x, y, t_s: (n,) trajectory rows of one tick [m, m, s].
        bounds: ((xmin, ymin), (xmax, ymax)) of the region [m] (``Chart.bounds``).
    """
    i = first_outside(x, y, bounds)
    if i is None:
        return None
    (x0, y0), (x1, y1) = bounds
    return (
        f"{LEFT_REGION}: at t = {t_s[i]:.1f} s the hull is at ({x[i]:.1f}, {y[i]:.1f}) m, outside "
        f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]"
    )


class StallGuard:
    """Ends a loop whose simulated time stopped moving (issue 14: "nothing hangs").

    The mission loop advances the hull one tick at a time; a tick that flies nothing (a path
    that ends at once, re-planned again and again) leaves the time where it was, and the
    ``max_time_s`` timeout can then never fire. After ``max_ticks`` such ticks in a row
    :meth:`check` returns the failure ``stalled: ...``.
    """

    def __init__(self, max_ticks: int = 10) -> None:
        self.max_ticks = int(max_ticks)
        self._last_t = -math.inf
        self._still = 0

    def check(self, t_s: float) -> str | None:
        """Call once per loop tick with the simulated time [s]; a failure text or None."""
        if t_s > self._last_t:
            self._last_t, self._still = t_s, 0
            return None
        self._still += 1
        if self._still < self.max_ticks:
            return None
        return (
            f"stalled: simulated time stuck at t = {t_s:.2f} s for {self._still} loop ticks "
            "(nothing was flown)"
        )


def partial_metrics(
    mission, failure: str, wall0: float | None = None, *, ending: str | None = None
) -> dict:
    """``metrics.json`` of a run that stopped early: what was flown up to the stop.

    Through the one builder (:func:`auvsim.mission.metrics.build_metrics`): the collisions,
    emergency manoeuvres and penalty come from the mission's threat monitor, times, energy,
    path length and clearances from the vehicle and the trajectory rows recorded so far
    (``mission.trajectory``), including rows flown in the tick the stop cut short; the goal
    counts as not reached. ``ending`` defaults to ``interrupted`` for :data:`INTERRUPTED` and
    ``crashed`` for anything else.
    """
    if ending is None:
        ending = "interrupted" if failure == INTERRUPTED else "crashed"
    wall_s = None if wall0 is None else time.perf_counter() - wall0
    return build_metrics(mission, ending=ending, failure=str(failure), wall_s=wall_s)


def record_stop(mission, stop: BaseException) -> None:
    """Set ``mission.metrics`` and ``mission.trajectory_all`` of a run stopped by ``stop``.

    ``KeyboardInterrupt`` (SIGINT, or SIGTERM as :class:`RunInterrupted`) -> failure
    ``interrupted`` and an ERROR event in the recording saying it is incomplete; any other
    exception -> failure ``internal error: ...``.
    """
    from auvsim.vehicle.trajectory import Trajectory

    if isinstance(stop, KeyboardInterrupt):
        failure = INTERRUPTED
        recorder = getattr(mission, "recorder", None)
        if recorder is not None:
            t_s = float(mission.vehicle.t_s) if getattr(mission, "vehicle", None) else 0.0
            with contextlib.suppress(Exception):
                recorder.log_event(t_s, f"run interrupted ({stop}): recording incomplete", "ERROR")
    else:
        failure = crash_failure(stop)
    mission.metrics = partial_metrics(mission, failure)
    parts = [p for p in getattr(mission, "trajectory", []) if len(p.t_s)]
    mission.trajectory_all = Trajectory.concatenate(parts) if parts else None


def crash_failure(exc: BaseException) -> str:
    """The failure text of an unexpected exception inside a mission (one line).

    ``MemoryError`` reads ``out of memory: ...``: the machine's fault, not the code's.
    """
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    if isinstance(exc, MemoryError):
        return f"{OUT_OF_MEMORY}: MemoryError: {first}".rstrip(": ")
    return f"internal error: {type(exc).__name__}: {first}".rstrip(": ")


def presense_progress(total_s: float, enabled: bool):
    """A tqdm bar over the pre-departure sensing [simulated s], or None when not enabled."""
    if not enabled or total_s <= 0:
        return None
    from tqdm import tqdm

    return tqdm(
        total=float(total_s), unit="sim s", desc="pre-departure sensing", leave=False,
        mininterval=0.5,
    )  # fmt: skip
