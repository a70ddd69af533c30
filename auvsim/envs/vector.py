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
:meth:`~auvsim.envs.ocean_env.AUVOceanEnv.prepare_reset`, a slice (about a millisecond, the
longest a few ms: ``benchmarks/bench_prepare.py``) at a time, so the next auto-reset's
world, mission and pre-departure sensing are built in the time the worker would have waited.
A command that arrives during a slice waits for its end, which is why the slices are short:
the world is generated in pieces (``TruthWorld.generate_steps``) and each H-ADCP sweep is
cut in pieces of 8 bearings. The episodes are the same to the bit as without it (a prepared
episode is used only for the seed it was built for); only when the work is done changes.

Use :func:`make_vector_env` (``prepare_resets=False`` gives Gymnasium's plain worker), or
pass ``worker=preparing_worker`` to ``AsyncVectorEnv`` yourself.

:class:`GroupedVectorEnv` (``make_vector_env(..., envs_per_worker=K)``) runs ``K`` envs in each
worker process, stepped one after the other there. A vector step then costs the parent one
message per worker instead of one per env, and a worker's step time is the sum of ``K`` env
steps, whose spread is smaller relative to its mean, so the lockstep waits shrink; its workers
prepare resets while they wait, as :func:`preparing_worker` does. Its auto-reset is
Gymnasium's ``NEXT_STEP`` mode, and its results are those of a ``SyncVectorEnv`` of the same
envs, to the bit. :meth:`GroupedVectorEnv.worker_timings` tells where each worker's time went
(stepping its envs, finishing their auto-resets, preparing their next episodes, waiting for
a command), the figures that show where a parallel run serialises whatever the machine's
speed that minute.
"""

from __future__ import annotations

import multiprocessing
import time
import traceback
from collections.abc import Callable, Sequence
from copy import deepcopy
from functools import partial
from typing import Any, cast

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, VectorEnv
from gymnasium.vector.utils import (
    batch_space,
    create_shared_memory,
    iterate,
    read_from_shared_memory,
    write_to_shared_memory,
)

__all__ = ["GroupedVectorEnv", "make_vector_env", "preparing_worker"]


def make_vector_env(
    num_envs: int,
    scenario: str = "open_water",
    *,
    envs_per_worker: int = 1,
    prepare_resets: bool = True,
    context: str | None = None,
    **env_kwargs: Any,
) -> AsyncVectorEnv | GroupedVectorEnv:
    """``num_envs`` ``auvsim/Scenario-v0`` envs in worker processes.

    Args:
        num_envs: envs in all (>= 1).
        scenario, env_kwargs: as ``gym.make("auvsim/Scenario-v0", scenario=..., ...)``.
        envs_per_worker: 1: Gymnasium's ``AsyncVectorEnv``, one worker per env; K > 1: a
            :class:`GroupedVectorEnv` of ``num_envs / K`` workers with K envs each
            (``num_envs`` must be a multiple of K).
        prepare_resets: the workers prepare their next episodes while they wait
            (:func:`preparing_worker`); False: Gymnasium's worker (with K = 1), or none.
        context: the multiprocessing start method (None: the platform's default).
    """
    if not (isinstance(num_envs, int) and num_envs >= 1):
        raise ValueError(f"num_envs must be an integer >= 1; got {num_envs!r}")
    if not (isinstance(envs_per_worker, int) and 1 <= envs_per_worker <= num_envs):
        raise ValueError(
            f"envs_per_worker must be an integer in [1, num_envs={num_envs}]; "
            f"got {envs_per_worker!r}"
        )
    if num_envs % envs_per_worker:
        raise ValueError(
            f"num_envs ({num_envs}) must be a multiple of envs_per_worker ({envs_per_worker})"
        )
    make = partial(_make_env, scenario, env_kwargs)
    if envs_per_worker > 1:
        groups = [[make] * envs_per_worker] * (num_envs // envs_per_worker)
        return GroupedVectorEnv(groups, prepare_resets=prepare_resets, context=context)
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


# --------------------------------------------------------------------------------------------
# Several envs per worker process
# --------------------------------------------------------------------------------------------


class GroupedVectorEnv(VectorEnv):
    """A Gymnasium vector env whose worker processes each run a group of envs.

    ``env_fn_groups[w]`` are the env constructors of worker ``w``; env ``i`` of the vector is
    the ``i``-th in the groups' order. A vector step sends each worker its envs' actions in one
    message and gets their rewards, flags and infos in one (the observations in shared memory,
    as ``AsyncVectorEnv``'s); the worker steps its envs one after the other,
    auto-resetting as Gymnasium's ``NEXT_STEP`` mode does (the step after an episode's last
    returns the reset's observation, reward 0, not terminated, not truncated). With
    ``prepare_resets`` a worker calls its envs' ``prepare_reset`` while no command waits
    (see :func:`preparing_worker`). Observations and infos are those of a ``SyncVectorEnv``
    over the same envs, merged the same way.

    Args:
        env_fn_groups: one sequence of env constructors per worker (picklable under the
            ``spawn`` and ``forkserver`` start methods).
        prepare_resets: prepare each env's next episode while the worker waits.
        context: the multiprocessing start method (None: the platform's default).
    """

    def __init__(
        self,
        env_fn_groups: Sequence[Sequence[Callable[[], Any]]],
        *,
        prepare_resets: bool = True,
        context: str | None = None,
    ) -> None:
        groups = [list(g) for g in env_fn_groups]
        if not groups or not all(groups):
            raise ValueError("env_fn_groups must be non-empty sequences of env constructors")
        self._sizes = [len(g) for g in groups]
        self.num_envs = sum(self._sizes)
        self.closed = False
        self._pipes: list[Any] = []
        self._procs: list[Any] = []
        probe = groups[0][0]()  # the spaces and metadata, as AsyncVectorEnv reads them
        try:
            self.single_observation_space = probe.observation_space
            self.single_action_space = probe.action_space
            self.metadata = dict(probe.metadata)
            self.render_mode = probe.render_mode
        finally:
            probe.close()
        self.metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        ctx: Any = multiprocessing.get_context(context)
        # The observations travel through shared memory, as AsyncVectorEnv's do: a worker
        # writes its envs' rows, and the pipes carry only rewards, flags and infos.
        space = self.single_observation_space
        self._shared = create_shared_memory(space, n=self.num_envs, ctx=ctx)
        self._shared_obs = read_from_shared_memory(space, self._shared, n=self.num_envs)
        offset = 0
        for g in groups:
            parent, child = ctx.Pipe()
            proc = ctx.Process(
                target=_group_worker,
                args=(child, parent, g, prepare_resets, self._shared, offset, self.num_envs),
                daemon=True,
            )
            offset += len(g)
            proc.start()
            child.close()
            self._pipes.append(parent)
            self._procs.append(proc)

    @property
    def processes(self) -> list[Any]:
        """The worker processes, one per group (as ``AsyncVectorEnv.processes``): their pids
        for CPU accounting or core affinity."""
        return list(self._procs)

    # ------------------------------------------------------------------ VectorEnv API
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None
    ) -> tuple[Any, dict]:
        """Reset every env: ``seed`` None (each env its own), an int (env ``i`` gets
        ``seed + i``) or one seed per env, as Gymnasium's vector envs take it."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed must give {self.num_envs} seeds; got {len(seeds)}")
        if options is not None and "reset_mask" in options:
            raise ValueError("GroupedVectorEnv does not take options['reset_mask']")
        results = self._call("reset", self._split(seeds), options)
        infos: dict[str, Any] = {}
        i = 0
        for group in results:
            for info in group:
                infos = self._add_info(infos, info, i)
                i += 1
        return self._observations(), infos

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        acts = list(iterate(self.action_space, actions))
        if len(acts) != self.num_envs:
            raise ValueError(f"actions must hold {self.num_envs} actions; got {len(acts)}")
        results = self._call("step", self._split(acts))
        infos: dict[str, Any] = {}
        i = 0
        rewards = np.zeros(self.num_envs, np.float64)
        terms = np.zeros(self.num_envs, np.bool_)
        truncs = np.zeros(self.num_envs, np.bool_)
        for group in results:
            for r, te, tr, info in group:
                rewards[i], terms[i], truncs[i] = r, te, tr
                infos = self._add_info(infos, info, i)
                i += 1
        return self._observations(), rewards, terms, truncs, infos

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each env's attribute ``name`` (through its wrappers), called with the arguments if
        it is callable -> one result per env (as ``AsyncVectorEnv.call``)."""
        results = self._call("call", [[None] * n for n in self._sizes], (name, args, kwargs))
        return tuple(r for group in results for r in group)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each env's attribute ``name`` (called if callable, as ``AsyncVectorEnv``)."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every env: one value for all, or a list of one per env."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values must hold {self.num_envs} values; got {len(values)}")
        self._call("set_attr", self._split(list(values)), name)

    def worker_timings(self) -> list[dict[str, float]]:
        """Where each worker's time went since it started, in wall seconds (one dict per
        worker): ``stepping_s`` in its envs' ``step`` calls, ``resetting_s`` in their
        auto-resets (a prepared one finishes in about a millisecond), ``preparing_s``
        preparing their next episodes while no command waited, ``waiting_s`` blocked on the
        pipe with nothing left to prepare (for the slower worker, the parent's policy, the
        pipes), and ``elapsed_s``; the rest is messaging (shared memory, pickling).

        Take it before and after a stretch of steps and subtract: the shares of the same
        seconds show where a parallel run serialises whatever the machine's speed that
        minute (``benchmarks/bench_env.py`` reports them)."""
        results = self._call("timings", [[None]] * len(self._procs))
        return [group[0] for group in results]

    def close_extras(self, **kwargs: Any) -> None:
        for pipe in self._pipes:
            try:
                pipe.send(("close", None, None))
            except (BrokenPipeError, OSError):
                pass
        for proc in self._procs:
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.terminate()
                proc.join()
        for pipe in self._pipes:
            pipe.close()

    # ------------------------------------------------------------------ internals
    def _split(self, items: list) -> list[list]:
        out, start = [], 0
        for n in self._sizes:
            out.append(items[start : start + n])
            start += n
        return out

    def _call(self, command: str, per_worker: list, extra=None) -> list:
        """Send each worker its part of ``command`` and gather the answers; a worker that
        failed or died closes the vector env and raises ``RuntimeError`` with the reason."""
        if self.closed:
            raise RuntimeError(f"{command}() on a closed GroupedVectorEnv")
        errors: list[str] = []
        sent = []
        for w, (pipe, data) in enumerate(zip(self._pipes, per_worker, strict=True)):
            try:
                pipe.send((command, data, extra))
                sent.append(w)
            except (BrokenPipeError, OSError):
                errors.append(self._death(w))
        results = []
        for w in sent:
            try:
                ok, payload = self._pipes[w].recv()
            except (EOFError, OSError):
                ok, payload = False, self._death(w)
            if ok:
                results.append(payload)
            else:
                errors.append(payload)
        if errors:
            self.close()
            raise RuntimeError(f"GroupedVectorEnv worker failed: {errors[0]}")
        return results

    def _death(self, w: int) -> str:
        proc = self._procs[w]
        proc.join(timeout=1.0)  # its exit code, once the process is gone
        return f"worker {w} died (exit code {proc.exitcode})"

    def _observations(self):
        # A copy of the shared rows: an observation the caller keeps is never overwritten by
        # the next step (AsyncVectorEnv's copy=True).
        return deepcopy(self._shared_obs)


def _row_writer(space, shared, offset: int, num_envs: int) -> Callable[[int, Any], None]:
    """``put(k, obs)``: write env ``k``'s observation into row ``offset + k`` of the shared
    memory. A ``Dict`` of array spaces (this testbed's ``Box`` and ``MultiBinary``) is
    written through numpy views made once, where Gymnasium's ``write_to_shared_memory``
    rebuilds them every call (some 20 times slower, ``benchmarks/bench_prepare.py``); any other
    space goes through that function."""
    arrays = (spaces.Box, spaces.MultiBinary, spaces.MultiDiscrete, spaces.Discrete)
    if isinstance(space, spaces.Dict) and all(isinstance(s, arrays) for s in space.spaces.values()):
        views: dict[str, np.ndarray] = read_from_shared_memory(space, shared, n=num_envs)  # type: ignore[assignment]
        keys = list(space.spaces)

        def put(k: int, obs) -> None:
            row = offset + k
            for key in keys:
                views[key][row] = obs[key]

        return put

    def put_any(k: int, obs) -> None:
        write_to_shared_memory(space, offset + k, obs, shared)

    return put_any


def _group_worker(
    pipe, parent_end, env_fns, prepare_resets: bool, shared, offset: int, num_envs: int
) -> None:
    """A :class:`GroupedVectorEnv` worker: its envs, stepped in order on each command; env
    ``k``'s observation goes to row ``offset + k`` of the shared memory (``num_envs`` rows)."""
    parent_end.close()
    envs: list[Any] = []
    try:
        envs = [fn() for fn in env_fns]
        put = _row_writer(envs[0].observation_space, shared, offset, num_envs)

        found = [getattr(e.unwrapped, "prepare_reset", None) for e in envs]
        preparers: list[Callable[[], bool]] = (
            [p for p in found if p is not None] if prepare_resets else []
        )
        autoreset = [False] * len(envs)
        clock = dict.fromkeys(("stepping_s", "resetting_s", "preparing_s", "waiting_s"), 0.0)
        started = time.perf_counter()
        while True:
            t1 = time.perf_counter()
            if preparers:
                for prepare in preparers:  # one env's next episode after the other's
                    while not pipe.poll() and prepare():
                        pass
                t0, t1 = t1, time.perf_counter()
                clock["preparing_s"] += t1 - t0
            command, data, extra = pipe.recv()
            clock["waiting_s"] += time.perf_counter() - t1
            if command == "close":
                return
            try:
                if command == "reset":
                    out: list = []
                    for k, (env, seed) in enumerate(zip(envs, data, strict=True)):
                        o, info = env.reset(seed=seed, options=extra)
                        put(k, o)
                        out.append(info)
                    autoreset = [False] * len(envs)
                elif command == "step":
                    out = []
                    for k, (env, action) in enumerate(zip(envs, data, strict=True)):
                        ts = time.perf_counter()
                        if autoreset[k]:  # Gymnasium's NEXT_STEP auto-reset
                            o, info = env.reset()
                            autoreset[k] = False
                            clock["resetting_s"] += time.perf_counter() - ts
                            put(k, o)
                            out.append((0.0, False, False, info))
                        else:
                            o, r, te, tr, info = env.step(action)
                            autoreset[k] = bool(te or tr)
                            clock["stepping_s"] += time.perf_counter() - ts
                            put(k, o)
                            out.append((r, te, tr, info))
                elif command == "timings":
                    out = [{**clock, "elapsed_s": time.perf_counter() - started}]
                elif command == "call":
                    name, args, kwargs = extra
                    out = []
                    for env in envs:
                        attr = env.get_wrapper_attr(name)
                        out.append(attr(*args, **kwargs) if callable(attr) else attr)
                elif command == "set_attr":
                    for env, value in zip(envs, data, strict=True):
                        env.set_wrapper_attr(extra, value)
                    out = [None] * len(envs)
                else:
                    raise ValueError(f"unknown command {command!r}")
            except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises
                pipe.send((False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
                continue
            pipe.send((True, out))
    except (EOFError, KeyboardInterrupt):
        return  # the parent is gone or interrupted
    finally:
        for env in envs:
            env.close()
        pipe.close()
