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
import logging
import multiprocessing
import os
import signal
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
from auvsim.mission.safeguards import OUT_OF_MEMORY
from auvsim.mission.write_faults import WriteFault, is_machine_fault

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
    so does one that ran out of memory (``MemoryError`` in the run function, or a mission
    whose ``failure`` says ``out of memory``: the machine's fault, not a result; its metrics
    are kept). A run that could not write its files for a reason of the machine (a full disk,
    :func:`auvsim.mission.write_faults.is_machine_fault`) is not a result either: its record
    carries ``write_fault`` and the sweep stops without storing it (it is flown again on
    resume). ``KeyboardInterrupt`` and ``SystemExit`` propagate (they stop the sweep).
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
        failure = str(metrics.get("failure") or "")
        if failure.startswith(OUT_OF_MEMORY):
            rec.update(status="error", error=failure)
    except MemoryError as e:
        rec.update(status="error", error=f"{OUT_OF_MEMORY}: {one_line(e)}", metrics=None)
    except Exception as e:  # noqa: BLE001 - any failure of one run is data, not a crash
        if isinstance(e, OSError) and is_machine_fault(e):
            fault = WriteFault.of(e)
            rec["write_fault"] = [fault.errno, fault.cause, fault.path]
        rec.update(status="error", error=one_line(e), metrics=None)
    rec["harness_wall_s"] = time.perf_counter() - t0
    return rec


def error_record(task: RunTask, reason: str) -> dict[str, Any]:
    """The record of a run that could not report for itself (its worker died)."""
    rec = task_record(task)
    rec.update(status="error", error=reason, metrics=None, harness_wall_s=float("nan"))
    return rec


def death_reason(exitcode: int | None) -> str:
    """Why a worker process ended, from its exit code (negative: the signal that killed it)."""
    if exitcode is None:
        return "worker died (exit status unknown)"
    if exitcode < 0:
        try:
            name = f" ({signal.Signals(-exitcode).name})"
        except ValueError:
            name = ""
        oom = "; the kernel's out-of-memory killer sends it too" if -exitcode == 9 else ""
        return f"worker killed by signal {-exitcode}{name}{oom}"
    return f"worker exited with status {exitcode} in the middle of the run"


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


#: In a pool worker: where it says which run it starts (see :func:`_pool_task`).
_started_queue = None


def worker_init(parent_pid: int, period_s: float = PARENT_CHECK_S, started=None) -> None:
    """Pool initializer: start the watchdog that ends this worker when ``parent_pid`` dies;
    ``started`` is the queue on which the worker names each run it starts."""
    global _started_queue
    if os.getppid() != parent_pid:  # the parent died while this worker was starting
        os._exit(1)
    _started_queue = started
    threading.Thread(
        target=_watch_parent, args=(parent_pid, period_s), name="parent-watch", daemon=True
    ).start()


def _pool_task(run_fn: RunFn, task: RunTask, run_dir: str | None) -> dict[str, Any]:
    """:func:`execute_task` in a pool worker, after saying ``(run_id, pid)`` on the started
    queue (a synchronous pipe write: it is there before the run can kill its worker), so a
    worker that dies is matched to the run it was flying."""
    if _started_queue is not None:
        _started_queue.put((task.run_id, os.getpid()))
    return execute_task(run_fn, task, run_dir)


def _pool(n: int, ctx, started) -> ProcessPoolExecutor:
    """A pool of ``n`` workers that each watch this process (see :func:`worker_init`)."""
    return ProcessPoolExecutor(
        max_workers=n, mp_context=ctx, initializer=worker_init,
        initargs=(os.getpid(), PARENT_CHECK_S, started),
    )  # fmt: skip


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


#: Pools in a row that may break before any run starts; then the runs in flight are recorded
#: as failed (NO_START_REASON) instead of being queued again for ever.
MAX_FRUITLESS_POOLS = 3
NO_START_REASON = (
    "worker died before the run started, in 3 pools in a row (can the run function be "
    "imported in a fresh worker?)"
)


def run_process(run_fn, todo, run_dir, workers, mp_start, record) -> None:
    """Process pool with at most ``workers`` runs submitted at a time.

    A worker that dies (SIGKILL, the out-of-memory killer, a segfault, ``os._exit``) breaks
    the whole pool: every run in flight fails with ``BrokenProcessPool``. The run whose
    worker died is recorded as an error with the reason (:func:`death_reason`: ``worker
    killed by signal 9 (SIGKILL)...``), found from the started queue and the workers' exit
    codes; the others in flight were only stopped by the pool (SIGTERM) and go back to the
    queue, and the sweep goes on in a new pool.
    """
    ctx = multiprocessing.get_context(mp_start)
    started = ctx.SimpleQueue()
    started_pids: dict[str, int] = {}  # run id -> the pid of the worker that started it
    queue = deque(todo)
    saved = _single_thread_env()
    fruitless = 0  # pools in a row that broke before any of their runs started
    try:
        while queue:
            pool = _pool(min(workers, len(queue)), ctx, started)
            inflight: dict = {}
            broken = False
            try:
                while (queue or inflight) and not broken:
                    while queue and len(inflight) < workers and not broken:
                        t = queue.popleft()
                        try:
                            inflight[pool.submit(_pool_task, run_fn, t, run_dir(t))] = t
                        except BrokenProcessPool:
                            # A worker died while the rest were being handed out: this run
                            # never reached a worker; it waits for the next pool.
                            queue.appendleft(t)
                            broken = True
                    finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                    started_pids.update(_drain(started))  # read often: a full pipe would block
                    broken = broken or any(
                        isinstance(f.exception(), BrokenProcessPool) for f in finished
                    )
                    if broken:
                        finished, _ = wait(inflight)  # the others fail (or finished) at once
                    _collect(finished, inflight, record)
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                _terminate_pool(pool)
                raise
            exitcodes = shutdown_reading_exitcodes(pool) if broken else {}
            if not broken:
                pool.shutdown(wait=True)
            if broken:
                started_pids.update(_drain(started))
                if any(t.run_id in started_pids for t in inflight.values()):
                    fruitless = 0
                else:
                    fruitless += 1
                if fruitless >= MAX_FRUITLESS_POOLS:
                    # Workers die before any run starts (e.g. the run function cannot be
                    # loaded in a fresh worker): recording the runs ends what would loop.
                    for t in inflight.values():
                        record(error_record(t, NO_START_REASON))
                    continue
                _attribute_deaths(inflight, started_pids, exitcodes, queue, record)
    finally:
        _restore_env(saved)


def _collect(finished, inflight: dict, record) -> None:
    """Record the finished runs; leave the broken ones in ``inflight``; re-raise a stop
    (an interrupt, a write fault) after the other finished runs are stored."""
    stop: BaseException | None = None
    for f in finished:
        exc = f.exception()
        if isinstance(exc, BrokenProcessPool):
            continue
        inflight.pop(f)
        if exc is not None:
            stop = exc
        else:
            try:
                record(f.result())
            except BaseException as e:  # noqa: BLE001 - a write fault: store the rest first
                stop = e
    if stop is not None:
        raise stop


def shutdown_reading_exitcodes(pool: ProcessPoolExecutor) -> dict[int, int | None]:
    """Shut a broken pool down and return ``{pid: exit code}`` of its workers.

    The workers are taken from the pool before :meth:`~ProcessPoolExecutor.shutdown` (which
    forgets them) and their codes are read after it. The order matters: a broken pool's
    manager thread SIGTERMs and joins (reaps) the workers itself, and a ``join`` from this
    thread that races it can see the child already reaped while its return code is not yet
    stored, i.e. an exit code ``None`` for a worker that was SIGKILLed (a CI run saw
    "worker died (exit status unknown)" for it). After ``shutdown(wait=True)`` the manager
    thread has finished and every worker's code is stored.
    """
    procs = dict(getattr(pool, "_processes", None) or {})
    pool.shutdown(wait=True)
    out = {}
    for pid, p in procs.items():
        p.join(timeout=5.0)  # normally a no-op: the manager thread joined it
        out[pid] = p.exitcode
    return out


def _drain(started) -> dict[str, int]:
    """``{run_id: pid}`` of every run the workers said they started."""
    out = {}
    while not started.empty():
        run_id, pid = started.get()
        out[run_id] = pid
    return out


def _attribute_deaths(inflight: dict, started: dict, exitcodes: dict, queue, record) -> None:
    """The runs a broken pool left: the one whose worker died -> an error record with the
    reason; one stopped only because the pool was (SIGTERM), or never started -> queued again.
    If no run can be blamed (the reason is unknown), every started one is recorded as such,
    so a death is never silent and never flown again unseen."""
    blamed: list[tuple[RunTask, int | None]] = []
    innocent: list[RunTask] = []
    for t in inflight.values():
        pid = started.get(t.run_id)
        code = exitcodes.get(pid) if pid is not None else None
        if pid is None or code == -signal.SIGTERM:
            innocent.append(t)
        else:
            blamed.append((t, code))
    if not blamed:  # nobody died visibly: blame every started run rather than fly them again
        blamed = [(t, exitcodes.get(started[t.run_id])) for t in innocent if t.run_id in started]
        innocent = [t for t in innocent if t.run_id not in started]
    for t, code in blamed:
        record(error_record(t, death_reason(code)))
    queue.extendleft(reversed(innocent))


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
                        rec = error_record(t, ray_failure_reason(e))
                    record(rec)
        except BaseException:
            for r in refs:
                ray.cancel(r, force=True)
            raise
    finally:
        if started:
            ray.shutdown()


def ray_failure_reason(exc: BaseException) -> str:
    """One line for a Ray task that could not report for itself (its worker died)."""
    name = type(exc).__name__
    if "OutOfMemory" in name:
        return f"{OUT_OF_MEMORY}: Ray's memory monitor killed the worker ({name})"
    if "WorkerCrashed" in name or "ActorDied" in name:
        return f"worker died: Ray {name} (killed, e.g. by SIGKILL or the out-of-memory killer)"
    return f"{name}: the Ray task failed"


@functools.lru_cache(maxsize=1)
def _ray_task():
    import ray

    # max_retries=0: a worker that dies (SIGKILL, the out-of-memory killer, a segfault) is
    # reported as an error record with the reason, never flown again unseen.
    return ray.remote(num_cpus=1, max_retries=0)(execute_task)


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
        ray.init(num_cpus=workers, logging_level=logging.WARNING, **kw)
        return
    check_ray_address(address)
    probe_ray_cluster(address)
    try:
        ray.init(address=address, logging_level=logging.WARNING, **kw)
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
