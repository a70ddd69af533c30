"""First run: numba compiles before the mission, never inside it (issue 15 item 3)."""

import json
import os
import subprocess
import sys

import pytest

from auvsim.mission.warmup import numba_kernels, warm_up

#: Runs in a fresh interpreter, so no earlier test has compiled anything: warm up, note every
#: kernel's compiled signatures, fly the missions, print the signatures the missions added.
_PROBE = """
import json, sys
from auvsim.mission.warmup import numba_kernels, warm_up
compile_s = warm_up()
kernels = numba_kernels()
before = {name: set(map(str, k.signatures)) for name, k in kernels.items()}
from auvsim.mission.runner import run_from_overrides
metrics = [run_from_overrides(over.split()) for over in sys.argv[1:]]
added = {name: sorted(set(map(str, k.signatures)) - before[name]) for name, k in kernels.items()}
print(json.dumps({"compile_s": compile_s, "added": {k: v for k, v in added.items() if v},
                  "counts": {k: len(v) for k, v in before.items()},
                  "second": warm_up(), "metrics_compile_s": [m["compile_s"] for m in metrics]}))
"""


def test_every_mission_kernel_is_known():
    names = set(numba_kernels())
    for must in (
        "auvsim.vehicle.hydro_kernels.predict_interval",
        "auvsim.vehicle.hydro_kernels.current_at",
        "auvsim.vehicle.hydro_kernels.project_on_path",
        "auvsim.vehicle.hydro_kernels.guide_and_predict",
        "auvsim.vehicle.hydro_kernels.finish_interval",
        "auvsim.vehicle.guidance_kernels.follow_path",
        "planner.path.evaluate_kernel._algorithm1_compiled",
        "planner.path.spline._curvature_and_resample",
        "planner.tracking.pmht_kernel._newest_scan_weights_loop",
    ):
        assert must in names


def test_warm_up_is_idempotent_in_a_process():
    warm_up()
    assert warm_up() == 0.0


@pytest.mark.slow
def test_missions_after_the_warm_up_compile_nothing(tmp_path):
    """Luxi (chart, FEP re-planning) and the replanning scenario (obstacles, SEP-free FCP):
    after warm_up() neither adds a compiled specialisation to any kernel, so neither the
    first plan's planning_cpu_s nor the physics contain compilation. An empty numba cache
    (a first run): this process compiles the planner's kernels, so their helpers show every
    specialisation they were compiled for."""
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, "scenario=luxi mission.record=false",
         "scenario=replanning planner=scp mission.record=false"],
        capture_output=True, text=True, check=True, timeout=900,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")},
    )  # fmt: skip
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["added"] == {}, res["added"]
    # At most one specialisation per kernel: each extra layout of an argument would be another
    # full compile on the first run. (Kernels only called from other kernels, and step_force,
    # used by force_hold=per_step alone, may show 0: a cached caller carries them inside.)
    counts = res["counts"]
    assert max(counts.values()) == 1, counts
    # The hull loop's compiled calls from Python: the fused interval kernels and the vortex
    # states (predict_interval, current_at and follow_path are called inside the fused ones).
    for top in ("guide_and_predict", "finish_interval", "cv_nodes"):
        assert counts[f"auvsim.vehicle.hydro_kernels.{top}"] == 1
    assert counts["planner.path.evaluate_kernel._algorithm1_compiled"] == 1
    assert counts["planner.path.spline._curvature_and_resample"] == 1
    assert res["compile_s"] > 0.0 and res["second"] == 0.0
    assert res["metrics_compile_s"] == [0.0, 0.0]  # warmed up before: nothing left to do


class _FakeChild:
    """Stands in for the compiler child: records whether it was waited for or killed."""

    def __init__(self):
        self.waited = self.killed = False

    def poll(self):
        return 0 if (self.waited or self.killed) else None

    def wait(self, timeout=None):
        self.waited = True
        return 0

    def kill(self):
        self.killed = True


@pytest.fixture
def fake_compiler(monkeypatch):
    """The hull compiler child replaced by a fake (counted); the warm-up's own work a no-op."""
    import auvsim.mission.warmup as w

    started = []

    def start():
        started.append(_FakeChild())
        return started[-1]

    monkeypatch.setattr(w, "_start_hull_compiler", start)
    monkeypatch.setattr(w, "_warm_planner", lambda: None)
    monkeypatch.setattr(w, "_warm_vehicle", lambda: None)
    monkeypatch.setattr(w, "_DONE", False)
    monkeypatch.setattr(w, "_EARLY_CHILD", None)
    return started


def test_the_early_compiler_is_started_once_and_joined_by_the_warm_up(fake_compiler):
    import auvsim.mission.warmup as w

    assert w.start_hull_compiler_early() and w.start_hull_compiler_early()
    assert len(fake_compiler) == 1  # a second call does not start a second child
    w.warm_up()
    assert len(fake_compiler) == 1 and fake_compiler[0].waited  # joined, not started again
    w.stop_hull_compiler_early()  # nothing left to stop
    assert not fake_compiler[0].killed


def test_a_run_stopped_by_bad_input_after_the_early_start_stops_the_compiler(
    fake_compiler, tmp_path, capsys
):
    """The start on land is only found once the world is built, after the config checks
    that let the early compiler start: the CLI exits 2 and leaves no child compiling."""
    from auvsim.run import main

    code = main(["scenario=luxi", "scenario.start=[1400,1100]", "quiet=true",
                 f"hydra.run.dir={tmp_path / 'run'}"])  # fmt: skip
    assert code == 2 and "is on land" in capsys.readouterr().err
    assert len(fake_compiler) == 1 and fake_compiler[0].killed
    assert not (tmp_path / "run").exists()


_COMPILED_PROBE = """
import sys
from numba.core import event
from auvsim.mission import warmup as warmup
with event.install_recorder("numba:compile") as rec:
    getattr(warmup, sys.argv[1])()
for _, ev in rec.buffer:
    if ev.is_start:
        f = ev.data["dispatcher"].py_func
        print(f"{f.__module__}.{f.__qualname__}")
"""


@pytest.mark.slow
def test_the_planner_kernels_compile_no_numpy_library_code(tmp_path):
    """On a first run the planner's half of the compilation is the critical path: numpy's
    allocation and search overloads (full, zeros, empty, searchsorted) and the builtin
    min/max cost 1.2 s of it when called inside the kernels. Only the kernels themselves and
    int() are compiled (numba's compile events, an empty cache)."""
    compiled = _compiled_on_an_empty_cache("_warm_planner", tmp_path)
    library = {name for name in compiled if not name.startswith("planner.")}
    assert library == {"numba.cpython.builtins.ol_int.<locals>.impl"}, library
    assert {
        "planner.search.lattice._search",
        "planner.path.evaluate_kernel._algorithm1_loop",
    } <= compiled


@pytest.mark.slow
def test_the_hull_kernels_compile_only_numpy_empty_and_int(tmp_path):
    """The hull's half of a first run (the longer one) has the same rule: the guidance's
    window search is a written-out bisection because ``np.searchsorted`` cost it a second of
    typing; only ``np.empty`` (two scratch arrays) and int() come from numpy/numba."""
    compiled = _compiled_on_an_empty_cache("_warm_vehicle", tmp_path)
    library = {name.split("<locals>")[0] for name in compiled if not name.startswith("auvsim.")}
    allowed = {"numba.cpython.builtins.ol_int.", "numba.np.arrayobj.ol_np_empty.",
               "numba.np.arrayobj._ol_array_allocate."}  # fmt: skip
    assert library == allowed, library
    assert "auvsim.vehicle.hydro_kernels.guide_and_predict" in compiled


def _compiled_on_an_empty_cache(warm: str, tmp_path) -> set[str]:
    """Qualified names of every function numba compiles for ``auvsim.mission.warmup.<warm>()``."""
    out = subprocess.run(
        [sys.executable, "-c", _COMPILED_PROBE, warm], capture_output=True, text=True,
        check=True, timeout=600,
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")},
    )  # fmt: skip
    return set(out.stdout.split())


def test_the_compiler_child_runs_without_mujoco_gl(monkeypatch):
    """The child renders nothing: MUJOCO_GL=disable spares it importing mujoco's GL bindings
    (0.06 s of the longer half of a first run)."""
    import auvsim.mission.warmup as w

    seen = {}

    class Popen:
        def __init__(self, args, **kw):
            seen.update(kw, args=args)

    monkeypatch.setattr(w, "hull_kernels_cached", lambda: False)
    monkeypatch.setattr(w.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(w.subprocess, "Popen", Popen)
    assert isinstance(w._start_hull_compiler(), Popen)
    assert seen["env"]["MUJOCO_GL"] == "disable" and seen["args"][-1] == w._CHILD_CODE


def test_the_recorder_opens_after_the_warm_up(monkeypatch, tmp_path):
    """A recorder child starting during a first run's compilation takes a core from it, so
    run_mission warms up first (then the second core is idle for the recorder)."""
    import auvsim.mission.warmup as w
    import auvsim.recording.process as rp
    from auvsim.mission.runner import run_mission
    from auvsim.run import prepare

    order = []
    monkeypatch.setattr(w, "warm_up", lambda: order.append("warm_up") or 0.0)
    real_open = rp.open_recorder

    def open_recorder(*a, **kw):
        order.append("open_recorder")
        return real_open(*a, **kw)

    monkeypatch.setattr(rp, "open_recorder", open_recorder)
    cfg, world, _ = prepare(["scenario=open_water", "planner=ocip", "mission.presense_s=0",
                             "mission.max_time_s=20"])  # fmt: skip
    run_mission(cfg, world, tmp_path / "run")
    assert order == ["warm_up", "open_recorder"]
    assert (tmp_path / "run" / "recording.rrd").is_file()
