"""Compile (or load from numba's on-disk cache) every numba kernel a mission calls, up front.

Why: numba compiles a kernel at its first call. Without a warm-up that first call falls
inside the first DE plan, so the first run's ``planning_cpu_s`` carried about 3 s of
compilation (3.3 s against 0.4 s on later runs), and the first ``advance`` of the hull
carried the hull kernels' compilation. :func:`warm_up` makes those first calls on a tiny
problem built from the same public classes a mission uses (a :class:`planner.chart.grid.Chart`
with land, forecast maps of a moving Lamb-Oseen vortex and one obstacle, a DE plan from
rest and a re-plan with a heading, the travel time of a kept path, a hull flying a path in
a vortex current), so every argument type matches the mission's and the mission itself
compiles nothing. Its wall time is the run's ``compile_s``.

Every kernel is declared with ``cache=True``: the machine code is kept on disk (by numba in
``__pycache__`` beside the module, or in its per-user cache directory when the installed
package is read-only; ``NUMBA_CACHE_DIR`` overrides both), so only the first run after an
install compiles and later runs load (``compile_s`` of a few tenths of a second).

The first run compiles in two processes: when the hull kernels are not in the cache yet
(:func:`hull_kernels_cached`) and the machine has a second core, a child interpreter
compiles them (and writes the cache) while this process compiles the planner's; this
process then loads the hull kernels from the cache. The CLI starts that child even
earlier (:func:`start_hull_compiler_early`, once the configuration is checked), so that the
child's work also overlaps the world and mission set-up; ``compile_s`` is then the time the
run still waits for compilation. The two halves take about the same
time, so the first run's compilation takes about half as long (``benchmarks/
bench_mission.py``, ``first_run_compile_s``). If the child fails or overruns
:data:`CHILD_TIMEOUT_S`, this process compiles them itself: slower, never wrong.
"""

from __future__ import annotations

import atexit
import inspect
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

__all__ = [
    "hull_kernels_cached",
    "kernels_cached",
    "numba_kernels",
    "start_hull_compiler_early",
    "stop_hull_compiler_early",
    "warm_tracker",
    "warm_up",
]

#: The child compiling the hull kernels is given this long [s] (a few seconds is typical).
CHILD_TIMEOUT_S = 300.0
_CHILD_CODE = "from auvsim.mission.warmup import _warm_vehicle; _warm_vehicle()"

_DONE = False
#: The hull compiler started by :func:`start_hull_compiler_early`, for :func:`warm_up` to join.
_EARLY_CHILD: subprocess.Popen | None = None


def numba_kernels() -> dict:
    """Every numba dispatcher a mission calls, by qualified name (tests count signatures)."""
    from auvsim.vehicle import guidance_kernels as gk
    from auvsim.vehicle import hydro_kernels as hk
    from planner.path import evaluate as evaluate
    from planner.path import evaluate_kernel as evaluate_kernel
    from planner.path import spline as spline
    from planner.search import lattice as lattice
    from planner.tracking import pmht_kernel

    found = {}
    loop = pmht_kernel.compiled_loop()  # binds the EM's dispatchers (compiled on first call)
    found[f"{pmht_kernel.__name__}._newest_scan_weights_loop"] = loop
    for mod in (hk, gk, evaluate, evaluate_kernel, lattice, spline, pmht_kernel):
        for name, obj in vars(mod).items():
            if hasattr(obj, "signatures") and hasattr(obj, "py_func"):
                found[f"{mod.__name__}.{name}"] = obj
    return found


def warm_tracker() -> float:
    """Compile (or load) the PMHT EM's kernel (``tracker.compiled_em=true``; the Gymnasium env
    and the dm_control suite call this when they are built) -> wall seconds spent.

    A small window of two tracks: a vortex tracker's arrays have the same types, so one call
    covers both. Not part of :func:`warm_up`: the main job runs the numpy EM by default, and
    compiling this kernel (about 5 s once per install) would double its first run.
    """
    from planner.tracking.tracks import ObstacleTracker, TrackerSettings

    t0 = time.perf_counter()
    tracker = ObstacleTracker(TrackerSettings(clutter_density=1e-4), compiled=True)
    for k in range(4):
        tracker.step(2.0 * k, np.array([[10.0 + k, 5.0], [60.0, 40.0 - k], [30.0, 30.0]]))
    return time.perf_counter() - t0


def _warm_planner() -> None:
    from planner.chart.grid import Chart
    from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent
    from planner.forecast.providers import ForecastSettings, oracle_forecast
    from planner.path.evaluate import EvaluatorSettings, path_travel_times
    from planner.planners import PlannerSettings, plan_path
    from planner.search.de import DESettings
    from planner.search.jade import JADESettings
    from planner.settings import TestbedSettings

    water = np.ones((20, 20), bool)
    water[8:12, 8:12] = False  # land in the middle: the grid branch of the evaluator runs
    chart = Chart(water, (0.0, 0.0), 5.0)
    bounds = chart.bounds
    vortex = MovingVortexField(np.array([0.0]), np.array([[[30.0, 70.0, 0.05, 0.0, 20.0, 10.0]]]))
    current = SumCurrent((vortex, UniformCurrent((0.05, 0.0))))

    def obstacles(t):
        return np.array([[80.0, 20.0 + 0.05 * t, 0.0, 0.05]])

    # One problem is enough: a kernel's compiled signature depends on argument types and
    # layouts, not on values (piecewise or continuous maps, obstacles or none, are flags and
    # sizes), and every caller passes C-contiguous float64 arrays and a read-only water grid.
    # Small populations and few generations for both optimisers: the shapes change, the
    # argument types do not (the testbed's defaults, 30 x 60, cost 0.1 s of every run here).
    settings = PlannerSettings(
        de=DESettings(population=6, iterations=2, control_points=3),
        evaluator=EvaluatorSettings(speed_mps=1.0),
        testbed=TestbedSettings(de=JADESettings(population=6, iterations=2)),
    )
    forecast = oracle_forecast(current, obstacles, np.array([3.0]), 0.0, ForecastSettings(n_maps=4))
    rng = np.random.default_rng(0)  # its own stream: the mission's streams are untouched
    first = plan_path((5.0, 5.0), (95.0, 95.0), 0.0, forecast, chart, bounds, settings, rng)
    plan_path(
        (5.0, 5.0), (95.0, 95.0), 10.0, forecast, chart, bounds, settings, rng,
        warm_start=(first.population, first.costs) if first.population is not None else None,
        seed_control_points=np.array([[[30.0, 20.0], [60.0, 40.0], [80.0, 70.0]]]),
        start_heading_rad=0.3,
    )  # fmt: skip
    path_travel_times(  # one path (a re-plan's "carry on" check)
        np.array([[[5.0, 5.0], [50.0, 5.0], [95.0, 95.0]]]), 0.0, forecast, chart,
        settings.evaluator,
    )  # fmt: skip


def _warm_vehicle() -> None:
    from auvsim.vehicle.simulator import VehicleSimulator
    from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent

    # A constant-velocity vortex (cv_nodes), a sampled one (sampled_nodes, as the truth's
    # noisy vortices) and a uniform part; the kernels' signatures do not depend on the values.
    state = [40.0, 30.0, 0.05, 0.0, 20.0, 10.0]
    vortex = MovingVortexField(np.array([0.0]), np.array([[state]]))
    sampled = MovingVortexField(np.array([0.0, 50.0]), np.array([[state], [state]]))
    current = SumCurrent((vortex, sampled, UniformCurrent((0.05, 0.0))))
    sim = VehicleSimulator(current, np.zeros(2), 0.0, start_speed_mps=1.0)
    sim.set_path(np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 10.0]]))
    sim.advance(2.0)


def hull_kernels_cached() -> bool:
    """True when numba's on-disk cache holds the hull loop's kernels for their present source.

    Reads the cache index the way numba's loader does (an index is dropped when the source
    file changed); numba has no public call for this, so any surprise answers True (then
    nothing runs in parallel, which is only slower).
    """
    from auvsim.vehicle import hydro_kernels as hk

    return _in_cache((hk.guide_and_predict, hk.finish_interval, hk.cv_nodes, hk.sampled_nodes))


def kernels_cached() -> bool:
    """True when the on-disk cache holds every kernel a mission calls from Python, the hull's
    (:func:`hull_kernels_cached`) and the planner's: False on the first run after an install
    or a change of their source, when the warm-up compiles (the CLI says so first)."""
    from planner.path import evaluate_kernel as evaluate_kernel
    from planner.path import spline as spline
    from planner.search import lattice as lattice

    planner_kernels = (
        *evaluate_kernel.COMPILED_KERNELS,
        *lattice.COMPILED_KERNELS,
        *spline.COMPILED_KERNELS,
    )
    return hull_kernels_cached() and _in_cache(planner_kernels)


def _in_cache(kernels) -> bool:
    """Whether each kernel's cache index is on disk and newer than its source file.

    numba writes one index per function, ``<module>.<qualname>-<first line>.py<ver>.nbi``, in
    the dispatcher's cache directory (``stats.cache_path``: ``__pycache__`` beside the source,
    or the user's cache when that is read-only), and drops an index whose source changed
    since; an index older than its source is therefore stale.
    """
    for kernel in kernels:
        source = Path(inspect.getsourcefile(kernel.py_func) or "")
        name = f"{source.stem}.{kernel.py_func.__qualname__}-*.nbi"
        try:
            stamps = [p.stat().st_mtime for p in Path(kernel.stats.cache_path).glob(name)]
            if not stamps or max(stamps) < source.stat().st_mtime:
                return False
        except OSError:  # a cache directory or source that cannot be read: not cached
            return False
    return True


def _start_hull_compiler() -> subprocess.Popen | None:
    """A child interpreter compiling the hull kernels into the cache, or None (not needed)."""
    if (os.cpu_count() or 1) < 2 or hull_kernels_cached():
        return None
    try:
        # MUJOCO_GL=disable: the child renders nothing, and mujoco then skips importing
        # its GL bindings (glfw, cffi: 0.06 s of the child's start-up on the first run).
        return subprocess.Popen(
            [sys.executable, "-c", _CHILD_CODE],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env={**os.environ, "MUJOCO_GL": "disable"},
        )  # fmt: skip
    except OSError:
        return None


def _join(child: subprocess.Popen | None) -> None:
    if child is None:
        return
    try:
        child.wait(timeout=CHILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()


def start_hull_compiler_early() -> bool:
    """Start the hull kernels' compiler child now, for the next :func:`warm_up` to join.

    The CLI calls this as soon as the configuration is checked, so that the child's start-up
    and compilation overlap the world and mission set-up (about 0.6 s on luxi) instead of
    following it: on the first run the child is the longer of the two halves. Nothing happens
    when the kernels are cached, the machine has one core or a child is running already. A
    child left unjoined (the run stopped before its warm-up) is stopped at exit. Returns True
    when a child is running.
    """
    global _EARLY_CHILD
    if _EARLY_CHILD is None and not _DONE:
        _EARLY_CHILD = _start_hull_compiler()
        if _EARLY_CHILD is not None:
            atexit.register(stop_hull_compiler_early)
    return _EARLY_CHILD is not None


def stop_hull_compiler_early() -> None:
    """Stop a child started by :func:`start_hull_compiler_early` that no warm-up joined
    (the run ended before its mission, e.g. on a configuration error)."""
    global _EARLY_CHILD
    child, _EARLY_CHILD = _EARLY_CHILD, None
    if child is not None and child.poll() is None:
        child.kill()  # numba writes a cache file whole (temporary file, then rename)
        child.wait()


def warm_up(force: bool = False, parallel: bool = True) -> float:
    """Make the first call of every mission kernel now -> wall seconds spent (``compile_s``).

    Idempotent within a process: a second call returns 0.0 at once (the kernels are
    compiled) unless ``force``. Uses its own random generator and touches no global state.
    ``parallel``: compile the hull kernels in a child process when they are not cached
    (module docstring).
    """
    global _DONE, _EARLY_CHILD
    if _DONE and not force:
        return 0.0
    t0 = time.perf_counter()
    child, _EARLY_CHILD = _EARLY_CHILD, None
    if child is None and parallel:
        child = _start_hull_compiler()
    try:
        _warm_planner()
    finally:
        _join(child)
    _warm_vehicle()  # loads what the child cached, or compiles
    _DONE = True
    return time.perf_counter() - t0
