"""Backends of a sweep: the task function every backend calls, a process pool and Ray.

``process`` is a local ``ProcessPoolExecutor`` with the ``spawn`` start method (MuJoCo, JAX and
numba do not survive ``fork`` reliably); ``ray`` submits the same task function as a
``ray.remote`` task (local Ray by default, or an existing cluster by address); ``serial`` runs in
the calling process (debugging). All call the same pure function per run, so they give
identical results apart from the timing columns.

Workers die with their parent: every pool worker runs a watchdog thread that ends the process
as soon as its parent process is gone (``kill -9`` of the sweep included), so no orphan keeps a
core busy. Ray tasks are cancelled when the sweep stops; if the driver is killed, Ray itself
ends the job's workers (and a local Ray instance started by the sweep shuts down with it).
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from auvsim.experiment.spec import RunTask
from auvsim.experiment.store import jsonable, one_line

BACKENDS = ("process", "ray", "serial")
#: How often a pool worker checks that its parent is alive [s].
PARENT_CHECK_S = 0.5
#: How long to wait for a Ray cluster's address to answer before giving up [s].
RAY_CONNECT_TIMEOUT_S = 5.0
#: How long a trial connection to a Ray cluster (in a child process) may take [s].
RAY_PROBE_TIMEOUT_S = 20.0
#: The trial connection: prints "ok" or the one-line reason on stdout, nothing else.
_RAY_PROBE = """
import os, sys
os.environ.setdefault("RAY_BACKEND_LOG_LEVEL", "fatal")
try:
    import ray
    ray.init(address=sys.argv[1], include_dashboard=False, log_to_driver=False,
             logging_level="error")
    ray.shutdown()
    print("ok")
except Exception as e:
    print(type(e).__name__ + ": " + " ".join(str(e).split()))
"""

RunFn = Callable[..., Mapping[str, Any]]


def task_record(task: RunTask) -> dict[str, Any]:
    """The identity part of a run's record (what the harness knows before the run)."""
    return {
        "run_id": task.run_id,
        "arm": task.arm,
        "planner": task.planner,
        "scenario": task.scenario,
        "world": task.world,
        "execution": task.execution,
        "seed": task.seed,
        "env_seed": task.env_seed,
        "cell": task.cell,
        # Pairs, not a mapping: the records are stored with sorted keys, the axes keep their order.
        "grid": [[k, v] for k, v in task.grid],
        "overrides": list(task.overrides),
    }


def execute_task(run_fn: RunFn, task: RunTask, run_dir: str | None = None) -> dict[str, Any]:
    """Run one mission and return its record; the task function of every backend.

    A run that raises an ``Exception`` becomes ``status = "error"`` with the one-line reason;
    ``KeyboardInterrupt`` and ``SystemExit`` propagate (they stop the sweep).
    """
    rec = task_record(task)
    t0 = time.perf_counter()
    try:
        rd = None
        if run_dir is not None:
            rd = Path(run_dir)
            rd.mkdir(parents=True, exist_ok=True)
        metrics = run_fn(list(task.overrides), rd)
        if not isinstance(metrics, Mapping):
            raise TypeError(f"run function returned {type(metrics).__name__}, not a mapping")
        rec.update(status="ok", error=None, metrics=jsonable(dict(metrics)))
    except Exception as e:  # noqa: BLE001 - any failure of one run is data, not a crash
        rec.update(status="error", error=one_line(e), metrics=None)
    rec["harness_wall_s"] = time.perf_counter() - t0
    return rec


def error_record(task: RunTask, reason: str) -> dict[str, Any]:
    """The record of a run that could not report for itself (its worker died)."""
    rec = task_record(task)
    rec.update(status="error", error=reason, metrics=None, harness_wall_s=float("nan"))
    return rec


# --------------------------------------------------------------------------------------------
# Workers die with their parent
# --------------------------------------------------------------------------------------------


def _watch_parent(parent_pid: int, period_s: float) -> None:
    while True:
        time.sleep(period_s)
        # Re-parented (to init or a subreaper) means the sweep is gone: end at once, without
        # running any clean-up that could block on the dead parent's pipes.
        if os.getppid() != parent_pid:
            os._exit(1)


def worker_init(parent_pid: int, period_s: float = PARENT_CHECK_S) -> None:
    """Pool initializer: start the watchdog that ends this worker when ``parent_pid`` dies."""
    if os.getppid() != parent_pid:  # the parent died while this worker was starting
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent_pid, period_s), name="parent-watch", daemon=True
    ).start()


def _pool(n: int, ctx) -> ProcessPoolExecutor:
    """A pool of ``n`` workers that each watch this process (see :func:`worker_init`)."""
    return ProcessPoolExecutor(
        max_workers=n, mp_context=ctx, initializer=worker_init, initargs=(os.getpid(),)
    )


def _single_thread_env() -> dict[str, str | None]:
    """Ask the numeric libraries of spawned workers for one thread each (workers are the
    parallelism; oversubscribing 2 cores with BLAS threads only slows them down)."""
    saved = {}
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        saved[k] = os.environ.get(k)
        os.environ.setdefault(k, "1")
    return saved


def _restore_env(saved: Mapping[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def run_process(run_fn, todo, run_dir, workers, mp_start, record) -> None:
    """Process pool with at most ``workers`` runs submitted at a time.

    Keeping the window to the number of processes means a pool broken by a dying worker
    (a segfault, ``os._exit``) implicates only the runs in flight; those are retried one at a
    time in a pool of their own, where a second death is attributable and recorded as an error
    row, and the sweep goes on.
    """
    ctx = multiprocessing.get_context(mp_start)
    queue = deque(todo)
    suspects: list[RunTask] = []
    saved = _single_thread_env()
    try:
        while queue or suspects:
            if suspects:
                t = suspects.pop(0)
                solo = _pool(1, ctx)
                try:
                    f = solo.submit(execute_task, run_fn, t, run_dir(t))
                    exc = f.exception()  # waits; KeyboardInterrupt here propagates
                    if isinstance(exc, BrokenProcessPool):
                        record(error_record(t, "BrokenProcessPool: the worker process died"))
                    elif exc is not None:
                        raise exc
                    else:
                        record(f.result())
                finally:
                    solo.shutdown(wait=True, cancel_futures=True)
                continue
            pool = _pool(min(workers, len(queue)), ctx)
            inflight: dict = {}
            try:
                while queue or inflight:
                    while queue and len(inflight) < workers:
                        t = queue.popleft()
                        inflight[pool.submit(execute_task, run_fn, t, run_dir(t))] = t
                    finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                    if any(isinstance(f.exception(), BrokenProcessPool) for f in finished):
                        finished, _ = wait(inflight)  # the others fail (or finished) at once
                    stop: BaseException | None = None
                    for f in finished:
                        t = inflight.pop(f)
                        exc = f.exception()
                        if isinstance(exc, BrokenProcessPool):
                            suspects.append(t)
                        elif exc is not None:
                            stop = exc  # an interrupt: store the other finished runs first
                        else:
                            record(f.result())
                    if stop is not None:
                        raise stop
                    if suspects:
                        break
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                _terminate_pool(pool)
                raise
            pool.shutdown(wait=True)
    finally:
        _restore_env(saved)


def _terminate_pool(pool: ProcessPoolExecutor) -> None:
    # On an interrupt, runs in flight are abandoned (they are redone on resume); without this
    # the interpreter would wait for them at exit.
    procs = getattr(pool, "_processes", None) or {}
    for p in list(procs.values()):
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass


def run_ray(run_fn, todo, run_dir, workers, address, record) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError("backend=ray needs Ray: pip install 'auvsim[ray]'") from None
    started = not ray.is_initialized()
    if started:
        connect_ray(address, workers)
    try:
        task_fn = _ray_task()
        fn_ref = ray.put(run_fn)
        refs = {task_fn.remote(fn_ref, t, run_dir(t)): t for t in todo}
        try:
            while refs:
                finished, _ = ray.wait(list(refs), num_returns=1)
                for r in finished:
                    t = refs.pop(r)
                    try:
                        rec = ray.get(r)
                    except ray.exceptions.RayTaskError as e:
                        cause = getattr(e, "cause", None)
                        if isinstance(cause, (KeyboardInterrupt, SystemExit)):
                            raise cause from None
                        rec = error_record(t, one_line(cause or e))
                    except ray.exceptions.RayError as e:  # worker died, object lost, ...
                        rec = error_record(t, f"{type(e).__name__}: the Ray task failed")
                    record(rec)
        except BaseException:
            for r in refs:
                ray.cancel(r, force=True)
            raise
    finally:
        if started:
            ray.shutdown()


@functools.lru_cache(maxsize=1)
def _ray_task():
    import ray

    # max_retries: a worker that dies (segfault) is retried once, then reported as an error.
    return ray.remote(num_cpus=1, max_retries=1)(execute_task)


def connect_ray(address: str | None, workers: int) -> None:
    """``ray.init``: an existing cluster at ``address`` (checked first by
    :func:`check_ray_address`) or a local instance with ``workers`` CPUs.

    Raises:
        ValueError: one line, when Ray is missing or the cluster refuses us.
    """
    try:
        import ray
    except ImportError:
        raise ValueError("backend=ray needs Ray: pip install 'auvsim[ray]'") from None
    kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if not address:
        ray.init(num_cpus=workers, logging_level="warning", **kw)
        return
    check_ray_address(address)
    probe_ray_cluster(address)
    try:
        ray.init(address=address, logging_level="warning", **kw)
    except Exception as e:  # noqa: BLE001 - Ray raises several types for one cause
        raise ValueError(f"ray_address={address!r}: {one_line(e)}") from None


def check_ray_address(address: str, timeout_s: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Fail fast, in at most ``timeout_s``, when a Ray address does not answer.

    ``ray.init`` on an unreachable ``host:port`` retries for half a minute or more; a TCP
    connection attempt with a deadline tells the same in seconds. ``"auto"`` and ``"local"``
    are resolved by Ray itself (and fail quickly when there is no cluster).
    """
    if address in ("auto", "local"):
        return
    parts = urlsplit(address if "://" in address else f"ray://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or not port:
        raise ValueError(
            f"ray_address={address!r} must be 'auto', 'host:port' or 'ray://host:port'"
        )
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as e:
        raise ValueError(
            f"ray_address={address!r}: no Ray cluster answers at {host}:{port} within "
            f"{timeout_s:g} s ({one_line(e)})"
        ) from None


def probe_ray_cluster(address: str, timeout_s: float = RAY_PROBE_TIMEOUT_S) -> None:
    """Connect to the Ray cluster at ``address`` once in a child process, within ``timeout_s``.

    Something may accept TCP at the address without being Ray (a proxy, another service); then
    ``ray.init`` retries for a long time and its C++ client writes a warning a second to
    stderr. The child's output is captured and the wait bounded, so the user sees one line.

    Raises:
        ValueError: ``ray_address=...: <reason>`` (or "no answer within ... s").
    """
    import subprocess
    import sys

    try:
        p = subprocess.run(
            [sys.executable, "-c", _RAY_PROBE, address],
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        raise ValueError(
            f"ray_address={address!r}: no Ray cluster answered within {timeout_s:g} s"
        ) from None
    lines = p.stdout.strip().splitlines()
    if lines[-1:] != ["ok"]:
        reason = lines[-1] if lines else f"the trial connection exited with {p.returncode}"
        raise ValueError(f"ray_address={address!r}: {reason}")
