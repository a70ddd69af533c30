"""Vector envs whose waiting workers prepare their next episode (issue 26's throughput).

``gymnasium.vector.AsyncVectorEnv`` steps its workers in lockstep: a vector step returns when
the slowest worker has stepped, and a worker that finishes first waits. With this testbed's
envs two things make those waits long (``benchmarks/bench_env.py`` measures both):

* the step time varies (sensing schedules, the number of tracks, clutter): the sum of the
  slower worker's steps is 1.2x the mean's;
* a reset costs some 30 steps (the world, the hull, 200 s of pre-departure sensing), and in
  lockstep the other worker waits through every reset of this one.

:func:`preparing_worker` is Gymnasium's own worker (``_async_worker``, unchanged) with one
difference: while its pipe holds no command, it calls the env's
:meth:`~auvsim.envs.ocean_env.AUVOceanEnv.prepare_reset`, a slice (at most a few ms) at a
time, so the next auto-reset's world, mission and pre-departure sensing are built in the time
the worker would have waited. The episodes are the same to the bit as without it (a prepared
episode is used only for the seed it was built for); only when the work is done changes.

Use :func:`make_vector_env` (``prepare_resets=False`` gives Gymnasium's plain worker), or
pass ``worker=preparing_worker`` to ``AsyncVectorEnv`` yourself.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, cast

from gymnasium.vector import AsyncVectorEnv

__all__ = ["make_vector_env", "preparing_worker"]


def make_vector_env(
    num_envs: int,
    scenario: str = "open_water",
    *,
    prepare_resets: bool = True,
    context: str | None = None,
    **env_kwargs: Any,
) -> AsyncVectorEnv:
    """``num_envs`` ``auvsim/Scenario-v0`` envs in worker processes (``AsyncVectorEnv``).

    Args:
        num_envs: workers, one env each (>= 1).
        scenario, env_kwargs: as ``gym.make("auvsim/Scenario-v0", scenario=..., ...)``.
        prepare_resets: the workers prepare their next episode while they wait
            (:func:`preparing_worker`); False: Gymnasium's worker.
        context: the multiprocessing start method (None: the platform's default).
    """
    if not (isinstance(num_envs, int) and num_envs >= 1):
        raise ValueError(f"num_envs must be an integer >= 1; got {num_envs!r}")
    make = partial(_make_env, scenario, env_kwargs)
    # Gymnasium's annotation of `worker` names 6 arguments; it calls it with the 8 of
    # its own _async_worker, which preparing_worker takes.
    worker = cast(Any, preparing_worker) if prepare_resets else None
    return AsyncVectorEnv([make] * num_envs, context=context, worker=worker)


def _make_env(scenario: str, env_kwargs: dict[str, Any]):
    import gymnasium as gym

    import auvsim.envs  # noqa: F401  (registers auvsim/Scenario-v0)

    return gym.make("auvsim/Scenario-v0", scenario=scenario, **env_kwargs)


def preparing_worker(
    index, env_fn, pipe, parent_pipe, shared_memory, error_queue, autoreset_mode, semaphore
) -> None:
    """Gymnasium's ``AsyncVectorEnv`` worker, preparing the env's next episode while idle.

    The signature is the one ``AsyncVectorEnv(worker=...)`` requires (Gymnasium >= 1.0). An
    env without ``prepare_reset`` (not this testbed's) runs exactly as with the plain worker.
    """
    from gymnasium.vector.async_vector_env import _async_worker

    made: list = []

    def make():
        env = env_fn()
        made.append(env)
        return env

    _async_worker(
        index, make, cast(Any, _PreparingPipe(pipe, made)), parent_pipe, shared_memory, error_queue,
        autoreset_mode, semaphore,
    )  # fmt: skip


class _PreparingPipe:
    """The worker's end of the pipe; ``recv`` prepares the env's next episode until a command
    arrives (or nothing is left to prepare), then receives it."""

    def __init__(self, pipe, made: list) -> None:
        self._pipe = pipe
        self._made = made
        self._prepare: Callable[[], bool] | None = None

    def recv(self):
        prepare = self._preparer()
        if prepare is not None:
            while not self._pipe.poll():
                if not prepare():
                    break
        return self._pipe.recv()

    def _preparer(self) -> Callable[[], bool] | None:
        if self._prepare is None and self._made:
            self._prepare = getattr(self._made[0].unwrapped, "prepare_reset", None) or (
                lambda: False
            )
        return self._prepare

    def __getattr__(self, name: str):
        return getattr(self._pipe, name)
