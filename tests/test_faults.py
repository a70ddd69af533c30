"""Faults of the machine (issue 25): a full disk, a read-only or vanished directory, a quota, a
worker killed or out of memory; and the one metrics builder that keeps a stopped run's record
truthful (issue 22 item 2).

Every fault is provoked for real where the machine allows it: a 256 KiB tmpfs (we are root in
the test container; without ``mount`` those tests skip and the ENOSPC-raising file object of
:func:`test_enospc_leaves_no_temporary_file_and_names_the_file` still runs), a remount
read-only in the middle of a sweep, ``shutil.rmtree`` of the results directory under a running
sweep, ``os.kill(SIGKILL)`` of a pool worker and of a Ray worker, ``resource.setrlimit`` in a
worker.
"""

from __future__ import annotations

import errno
import functools
import json
import math
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "helpers"))
from fault_runs import faulty_run  # noqa: E402
from sweep_helpers import SYN_FN, cli, cli_env, read_csv, strip_timing  # noqa: E402
from synthetic_mission import synthetic_run  # noqa: E402

from auvsim import experiment as ex  # noqa: E402
from auvsim.experiment.store import ResultStore  # noqa: E402
from auvsim.mission.write_faults import EXIT_WRITE_FAULT, WriteFault  # noqa: E402

SWEEP = ["experiment=table2", "runs=30", "workers=2", "progress=false", "figures=false", SYN_FN]


# ---------------------------------------------------------------------- a small disk
@dataclass(frozen=True)
class SmallDisk:
    path: Path

    def remount(self, options: str) -> None:
        """``mount -o remount,<options>``: ``size=16m`` frees space, ``ro`` / ``rw``."""
        subprocess.run(["mount", "-o", f"remount,{options}", str(self.path)], check=True)


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs at ``tmp_path/disk``."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    p = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
        capture_output=True,
        text=True,
    )
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({p.stderr.strip()})")

    try:
        yield SmallDisk(mnt)
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def _temporary_files(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if p.name.endswith(".tmp")]


def _error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if "error" in ln.lower()]


def test_full_disk_sweep_is_one_line_keeps_the_records_and_resumes_to_a_clean_run(
    small_disk, tmp_path
):
    """Issue 25's reproduction: table2 runs=30 workers=2 into a 256 KiB tmpfs."""
    out = small_disk.path / "sweep"
    p = cli(*SWEEP, f"out_dir={out}", cwd=tmp_path, timeout=300)
    assert p.returncode == EXIT_WRITE_FAULT, p.stderr
    assert "Traceback" not in p.stderr
    (line,) = _error_lines(p.stderr)
    stored = sorted((out / "results").glob("*.json"))
    assert line.startswith(f"auvsim.experiment: error: cannot write {out}/"), line
    assert "no space left on device (the disk is full)" in line
    assert f"the {len(stored)} run(s) stored in {out / 'results'} are kept" in line
    assert f"resume={out}" in line
    assert not _temporary_files(out)
    records, damaged = ResultStore(out).scan()
    assert damaged == {} and 0 < len(records) < 90
    assert all(r["status"] == "ok" for r in records.values())
    before = {q.name: q.read_bytes() for q in stored}

    small_disk.remount("size=16m")  # space freed
    p = cli(f"resume={out}", "progress=false", "figures=false", SYN_FN, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    for name, data in before.items():  # kept as they were, not flown again
        assert (out / "results" / name).read_bytes() == data
    clean = tmp_path / "clean"
    p = cli(*SWEEP, f"out_dir={clean}", cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    resumed_rows = strip_timing(read_csv(out / "results.csv"))
    assert len(resumed_rows) == 90
    assert resumed_rows == strip_timing(read_csv(clean / "results.csv"))
    assert not _temporary_files(out)


def test_full_disk_run_is_one_line_and_keeps_its_config(small_disk, tmp_path):
    """``auvsim.run`` whose trajectory.csv (about 90 KB) does not fit in 64 KiB."""
    small_disk.remount("size=64k")
    run_dir = small_disk.path / "run"
    p = subprocess.run(
        [
            sys.executable, "-m", "auvsim.run", "scenario=open_water", "planner=ocip",
            "mission.presense_s=0", "mission.max_time_s=60", "mission.record=false",
            "quiet=true", f"hydra.run.dir={run_dir}",
        ],
        capture_output=True, text=True, timeout=300, env=cli_env(), cwd=tmp_path,
    )  # fmt: skip
    assert p.returncode == EXIT_WRITE_FAULT, p.stderr
    assert p.stderr.strip().splitlines() == [
        f"error: cannot write {run_dir / 'trajectory.csv'}: no space left on device (the disk "
        f"is full); kept in {run_dir}: config.yaml"
    ]
    assert sorted(q.name for q in run_dir.iterdir()) == ["config.yaml"]  # no .tmp left
    assert "scenario:" in (run_dir / "config.yaml").read_text()


def test_full_disk_under_the_recorder_is_one_line_per_file(small_disk, tmp_path):
    """The recording fills the disk first (Rerun reports it on the child's stderr, in Rust's
    words; the recorder turns it into one line), then trajectory.csv cannot be written."""
    small_disk.remount("size=200k")
    run_dir = small_disk.path / "run"
    p = subprocess.run(
        [
            sys.executable, "-m", "auvsim.run", "scenario=open_water", "planner=ocip",
            "mission.presense_s=0", "mission.max_time_s=30", "mission.record=true",
            "quiet=true", f"hydra.run.dir={run_dir}",
        ],
        capture_output=True, text=True, timeout=300, env=cli_env(), cwd=tmp_path,
    )  # fmt: skip
    assert p.returncode == EXIT_WRITE_FAULT, p.stderr
    full = "no space left on device (the disk is full)"
    assert p.stderr.strip().splitlines() == [
        f"recording: cannot write {run_dir / 'recording.rrd'}: {full}; the recording is incomplete",
        f"error: cannot write {run_dir / 'trajectory.csv'}: {full}; kept in {run_dir}: config.yaml",
    ]
    assert not _temporary_files(run_dir)


def _serial_sweep(out: Path, run_fn, runs: int = 4):
    spec = ex.load_experiment("table2").with_sizes(runs=runs)
    return ex.run_sweep(spec, out, run_fn=run_fn, backend="serial", progress=False, figures=False)


def _fault_after(n_runs: int, fault, overrides, run_dir=None, *, counter: list):
    """synthetic_run, and after ``n_runs`` runs the machine changes under the sweep."""
    counter.append(1)
    if len(counter) == n_runs + 1:
        fault()
    return synthetic_run(overrides, run_dir)


def _read_only(directory: Path) -> None:
    """Bind-mount ``directory`` read-only over itself (root writes through permission bits,
    and the sweep's open lock file keeps the whole tmpfs from a read-only remount)."""
    subprocess.run(["mount", "--bind", str(directory), str(directory)], check=True)
    subprocess.run(["mount", "-o", "remount,bind,ro", str(directory)], check=True)


def test_read_only_directory_under_a_running_sweep(small_disk, tmp_path):
    out = small_disk.path / "sweep"
    results = out / "results"
    # The 4th run finds its results directory read-only when its record is stored.
    run_fn = functools.partial(_fault_after, 3, lambda: _read_only(results), counter=[])
    try:
        with pytest.raises(WriteFault) as info:
            _serial_sweep(out, run_fn)
        records, damaged = ResultStore(out).scan()
    finally:
        subprocess.run(["umount", str(results)], capture_output=True)
    assert info.value.line() == (
        f"cannot write {results / 'w0001-e00-ocip.json'}: read-only file system"
    )
    assert info.value.errno == errno.EROFS
    assert sorted(records) == ["w0000-e00-fcp", "w0000-e00-ocip", "w0000-e00-scp"]
    assert damaged == {} and not _temporary_files(out)
    res = _serial_sweep(out, synthetic_run)
    assert len(res.executed) == 12 - 3 and len(res.records) == 12
    clean = _serial_sweep(tmp_path / "clean", synthetic_run)
    assert strip_timing(read_csv(out / "results.csv")) == strip_timing(
        read_csv(clean.out_dir / "results.csv")
    )


def test_a_figure_that_does_not_fit_keeps_the_previous_one(small_disk):
    small_disk.remount("size=16m")
    out = small_disk.path / "sweep"
    spec = ex.load_experiment("table2").with_sizes(runs=2)
    ex.run_sweep(spec, out, run_fn=synthetic_run, backend="serial", progress=False)
    png = out / "times_box.png"
    before = png.read_bytes()
    assert len(before) > 24 << 10
    free = shutil.disk_usage(small_disk.path).free
    (small_disk.path / "filler").write_bytes(b"\0" * (free - (24 << 10)))  # 24 KiB left
    with pytest.raises(WriteFault) as info:  # a resume with nothing to fly redraws
        ex.run_sweep(spec, out, run_fn=synthetic_run, backend="serial", progress=False)
    assert info.value.line() == f"cannot write {png}: no space left on device (the disk is full)"
    assert png.read_bytes() == before and not _temporary_files(out)
    assert len(read_csv(out / "results.csv")) == 6  # rewritten before the figure, complete


def test_results_directory_removed_under_a_running_sweep_is_one_line(tmp_path):
    out = tmp_path / "sweep"
    run_fn = functools.partial(_fault_after, 2, lambda: shutil.rmtree(out / "results"), counter=[])
    with pytest.raises(WriteFault) as info:
        _serial_sweep(out, run_fn)
    assert info.value.line() == (
        f"cannot write {out / 'results' / 'w0000-e00-fcp.json'}: its directory does not exist "
        "any more (removed while the job ran?)"
    )
    assert not _temporary_files(out)


def test_enospc_leaves_no_temporary_file_and_names_the_file(tmp_path, monkeypatch):
    """An ENOSPC-raising file object (for machines where no tmpfs can be mounted), and the
    handler's contract: a WriteFault naming the final file, no temporary file, the old
    content kept. (Mutation: the handler re-raises the OSError -> this test fails.)"""
    from auvsim.experiment import store, table
    from auvsim.mission import outputs

    class FullDisk:
        def __init__(self, fh):
            self.fh = fh

        def write(self, _text):
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(self.fh, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    real_open = open

    def full_open(path, mode="r", *a, **kw):
        fh = real_open(path, mode, *a, **kw)
        return FullDisk(fh) if "w" in mode else fh

    target = tmp_path / "metrics.json"
    target.write_text("previous\n")
    monkeypatch.setattr("builtins.open", full_open)
    writers = [
        lambda: outputs.atomic_write(target, "{}"),
        lambda: table.write_results_csv(target, [{"a": 1}]),
        lambda: ResultStore(tmp_path).write({"run_id": "metrics"}),
    ]
    for write in writers:
        with pytest.raises(WriteFault) as info:
            write()
        assert info.value.cause == "no space left on device (the disk is full)"
        assert info.value.errno == errno.ENOSPC
        assert not _temporary_files(tmp_path), list(tmp_path.rglob("*"))
        assert target.read_text() == "previous\n"
    assert info.value.line().startswith(f"cannot write {tmp_path / 'results' / 'metrics.json'}: ")

    def quota(*_a, **_kw):
        raise OSError(errno.EDQUOT, "Disk quota exceeded")

    monkeypatch.setattr(store.os, "replace", quota)
    with pytest.raises(WriteFault, match="disk quota exceeded"):
        store.write_text_atomic(target, "new")
    assert not _temporary_files(tmp_path) and target.read_text() == "previous\n"


def test_a_run_that_cannot_write_its_files_stops_the_sweep_unstored(tmp_path):
    """A worker's own write fault (save_runs on a full disk) is not a result: the sweep stops
    with the fault and the run is not stored, so a resume flies it."""

    def full(overrides, run_dir=None):
        if "seed=1" in overrides:
            raise OSError(errno.ENOSPC, "No space left on device", str(run_dir))
        return synthetic_run(overrides, run_dir)

    out = tmp_path / "sweep"
    with pytest.raises(WriteFault, match="no space left on device"):
        _serial_sweep(out, full, runs=2)
    records, _ = ResultStore(out).scan()
    assert len(records) == 3 and all(r["world"] == 0 for r in records.values())


# ---------------------------------------------------------------------- dying workers
def _one_arm(runs: int) -> ex.ExperimentSpec:
    d = ex.load_experiment("table2").with_sizes(runs=runs).to_mapping()
    return ex.ExperimentSpec.from_mapping(
        {**d, "arms": d["arms"][2:], "comparisons": [], "figures": []}
    )


def _check_killed_and_hungry(res, n_runs: int, killed_reason: str) -> None:
    rows = {r["run_id"]: r for r in read_csv(res.out_dir / "results.csv")}
    assert len(rows) == n_runs  # the sweep completed: every run recorded once
    killed, hungry = rows["w0001-e00-fcp"], rows["w0002-e00-fcp"]
    assert killed["status"] == "error" and killed["error"].startswith(killed_reason)
    assert hungry["status"] == "error"
    assert hungry["error"].startswith("out of memory: MemoryError")
    others = [r for k, r in rows.items() if k not in ("w0001-e00-fcp", "w0002-e00-fcp")]
    assert all(r["status"] == "ok" for r in others)
    (fcp,) = res.summary["runs"]
    assert fcp["errors"] == 2 and fcp["ok"] == n_runs - 2


# The run function lives in tests/helpers (on every worker's sys.path): a function of this
# test module could not be imported by a spawned worker, whose pool would then break forever.
_faulty_run = faulty_run


def test_killed_and_out_of_memory_pool_workers_are_recorded_with_the_reason(tmp_path):
    """(Mutation: the killed worker's run flown again silently -> this test fails.)"""
    run_fn = functools.partial(_faulty_run, marker_dir=str(tmp_path / "markers"))
    res = ex.run_sweep(
        _one_arm(5), tmp_path / "sweep", run_fn=run_fn, backend="process", workers=2,
        progress=False, figures=False,
    )  # fmt: skip
    _check_killed_and_hungry(res, 5, "worker killed by signal 9 (SIGKILL)")
    (fcp,) = res.summary["runs"]
    assert fcp["failed_runs"] == {"out of memory": 1, "worker killed by signal #": 1}
    md = (res.out_dir / "summary.md").read_text()
    assert "| 2 (out of memory ×1, worker killed by signal # ×1) |" in md
    # Retrying the failed runs (the machine is sane again) completes the sweep.
    again = ex.run_sweep(
        _one_arm(5), tmp_path / "sweep", run_fn=synthetic_run, backend="process", workers=2,
        retry_errors=True, progress=False, figures=False,
    )  # fmt: skip
    assert sorted(again.executed) == ["w0001-e00-fcp", "w0002-e00-fcp"]
    assert all(r["status"] == "ok" for r in again.records.values())


@pytest.mark.slow
def test_killed_and_out_of_memory_ray_workers_are_recorded_with_the_reason(tmp_path):
    ray = pytest.importorskip("ray")
    import fault_runs
    import synthetic_mission

    # Ray's workers do not get the driver's sys.path (tests/helpers): the helper modules
    # travel with the task, pickled by value.
    for module in (fault_runs, synthetic_mission):
        ray.cloudpickle.register_pickle_by_value(module)
    run_fn = functools.partial(_faulty_run, marker_dir=str(tmp_path / "markers"))
    res = ex.run_sweep(
        _one_arm(4), tmp_path / "sweep", run_fn=run_fn, backend="ray", workers=2,
        progress=False, figures=False,
    )  # fmt: skip
    _check_killed_and_hungry(res, 4, "worker died: Ray WorkerCrashedError")


# ---------------------------------------------------------------------- truthful metrics
CHASED = [
    "scenario=open_water", "seed=0", "mission.record=false", "mission.max_time_s=150",
    "mission.presense_s=10",
    # An obstacle from behind, faster than the vehicle and unseen by its forward sonar: at
    # t = 19 s it is within the safety distance (an emergency manoeuvre) and touches the hull.
    "scenario.obstacles.explicit=[{x:5,y:10.6,vx:2.256,vy:1.974,radius:20}]",
]  # fmt: skip


def test_interrupted_run_with_a_collision_and_a_manoeuvre_reports_both(tmp_path):
    """SIGINT at t = 40 s, after a collision and an emergency manoeuvre at t = 19 s.
    (Mutation: partial metrics hard-code zero collisions -> this test fails.)"""
    from auvsim.config.prepare import prepare
    from auvsim.mission.loop import Mission
    from auvsim.mission.runner import run_mission
    from auvsim.mission.safeguards import interrupt_signals

    cfg, world, _ = prepare(CHASED)
    mission = Mission(cfg, world)
    check = mission.threats.check

    def check_then_sigint(t_s, traj, log_event):
        k = check(t_s, traj, log_event)
        if t_s >= 40.0:
            signal.raise_signal(signal.SIGINT)  # a real Ctrl-C, in the middle of the tick
        return k

    mission.threats.check = check_then_sigint
    with interrupt_signals(), pytest.raises(KeyboardInterrupt):
        run_mission(cfg, world, tmp_path, mission=mission)
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["failure"] == "interrupted" and m["reached_goal"] is False
    assert (m["collisions"], m["emergency_maneuvers"]) == (1, 1)
    assert (mission.threats.collisions, mission.threats.manoeuvres) == (1, 1)
    assert m["penalty_time_s"] == 30.0
    assert m["sim_time_s"] == pytest.approx(40.0)
    assert m["execution_time_s"] == pytest.approx(70.0)
    assert m["min_obstacle_clearance_m"] < 0.0  # the contact
    assert m["energy_j"] == pytest.approx(mission.vehicle.energy_j) and m["energy_j"] > 0
    assert m["planner"] == "fcp" and m["replans"] == len(m["plans"]) - 1


def test_one_builder_for_every_ending(tmp_path):
    """A finished run's record through the builder equals the loop's; a crashed run carries
    the same threat counts; an unknown ending is refused."""
    from auvsim.config.prepare import prepare
    from auvsim.mission.loop import Mission
    from auvsim.mission.metrics import ENDINGS, build_metrics
    from auvsim.mission.safeguards import partial_metrics

    cfg, world, _ = prepare(CHASED)
    mission = Mission(cfg, world)
    finished = mission.run()  # timeout after 150 s, one collision, one manoeuvre
    rebuilt = build_metrics(mission, ending="failed", failure=finished["failure"])
    timing = ("wall_s", "compile_s")
    assert {k: v for k, v in rebuilt.items() if k not in timing} == {
        k: v for k, v in finished.items() if k not in timing
    }
    assert (finished["collisions"], finished["emergency_maneuvers"]) == (1, 1)
    crashed = partial_metrics(mission, "internal error: ValueError: boom")
    assert crashed["failure"] == "internal error: ValueError: boom"
    for k in ("collisions", "emergency_maneuvers", "penalty_time_s", "energy_j", "sim_time_s"):
        assert crashed[k] == finished[k], k
    assert crashed["min_obstacle_clearance_m"] == finished["min_obstacle_clearance_m"]
    assert "env" in ENDINGS
    with pytest.raises(ValueError, match="ending must be one of"):
        build_metrics(mission, ending="exploded", failure="x")
    assert math.isclose(crashed["execution_time_s"], 150.0 + 30.0)


def test_the_builder_gives_the_env_episode_its_metrics():
    """The Gymnasium env's episode (``SteppedMission``) through the same builder: every
    metrics.json key equals the env's own record, collisions and manoeuvres included."""
    gym = pytest.importorskip("gymnasium")
    import auvsim.envs  # noqa: F401 - registers the env ids
    from auvsim.envs import PlanFollowingPolicy
    from auvsim.mission.metrics import METRIC_KEYS, build_metrics

    env = gym.make(
        "auvsim/Scenario-v0", scenario="open_water", planner="fcp", action="line",
        overrides=[o for o in CHASED if not o.startswith(("scenario=", "seed="))],
    )  # fmt: skip
    policy = PlanFollowingPolicy(env.action_space)
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
    stepped = env.unwrapped.mission
    built = build_metrics(
        stepped,
        ending="env",
        failure=stepped.failure,
        arrival_t_s=stepped.arrival_t_s if stepped.reached else None,
        wall_s=info["wall_s"],
        planner="fcp",
    )
    env.close()
    assert list(built) == list(METRIC_KEYS)
    assert {k: info[k] for k in METRIC_KEYS} == built
    assert (built["collisions"], built["emergency_maneuvers"]) == (1, 1)


def test_a_mission_out_of_memory_is_a_failed_run_with_the_reason():
    """A MemoryError inside the mission is recorded by the mission (``out of memory: ...``,
    exit 1 from the CLI like a crash); the sweep's record of it is an error, its metrics kept."""
    from auvsim.experiment.backends import death_reason, execute_task
    from auvsim.experiment.spec import plan_runs
    from auvsim.mission.safeguards import crash_failure

    failure = crash_failure(MemoryError("Unable to allocate 8.00 GiB for an array"))
    assert failure == "out of memory: MemoryError: Unable to allocate 8.00 GiB for an array"
    task = plan_runs(ex.load_experiment("table2").with_sizes(runs=1))[0]

    def oom_mission(overrides, run_dir=None):
        return {**synthetic_run(overrides, run_dir), "failure": failure, "reached_goal": False}

    rec = execute_task(oom_mission, task)
    assert (rec["status"], rec["error"]) == ("error", failure)
    assert rec["metrics"]["failure"] == failure
    assert death_reason(-9).startswith("worker killed by signal 9 (SIGKILL)")
    assert death_reason(-11) == "worker killed by signal 11 (SIGSEGV)"
    assert death_reason(3) == "worker exited with status 3 in the middle of the run"


def test_a_broken_pools_exit_codes_are_read_after_its_manager_thread_reaped_them():
    """The codes of a broken pool's workers are read after ``shutdown(wait=True)``: before it,
    the pool's manager thread may be reaping the very worker (its code not yet stored), which
    made a CI run record a SIGKILLed worker as "exit status unknown". The fake pool stores
    the codes only in ``shutdown``, as the manager thread does.
    (Mutation: codes read before shutdown -> None -> this test fails.)"""
    from auvsim.experiment.backends import shutdown_reading_exitcodes

    class Worker:
        exitcode = None

        def join(self, timeout=None):
            pass

    class BrokenPool:
        def __init__(self):
            self._processes = {11: Worker(), 12: Worker()}

        def shutdown(self, wait=True):
            self._processes[11].exitcode, self._processes[12].exitcode = -9, -15
            self._processes = None  # as ProcessPoolExecutor.shutdown forgets its workers

    assert shutdown_reading_exitcodes(BrokenPool()) == {11: -9, 12: -15}


def test_figures_true_on_a_full_disk_is_a_write_fault(tmp_path, monkeypatch, capsys):
    """``figures=true``: a figure that cannot be written is one line naming the file and the
    cause, and the run's exit status is the write fault's."""
    import errno

    import auvsim.figures
    from auvsim import run
    from auvsim.mission.write_faults import EXIT_WRITE_FAULT

    target = tmp_path / "map.png"

    def full(run_dir):
        raise OSError(errno.ENOSPC, "No space left on device", str(target))

    monkeypatch.setattr(auvsim.figures, "draw_run_figures", full)
    assert run._draw_figures(tmp_path) == EXIT_WRITE_FAULT
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(target) in err and "no space left" in err.lower()


def _unimportable_in_a_worker(overrides, run_dir=None):
    """Defined in this test module, which a spawned worker cannot import."""
    return synthetic_run(overrides, run_dir)


def test_a_run_function_no_worker_can_load_is_recorded_not_retried_for_ever(tmp_path):
    """Workers that die before any run starts (here: the run function cannot be unpickled in
    a fresh worker) break pool after pool; after three the runs are recorded as failed with
    the reason instead of being queued again for ever."""
    from auvsim.experiment.backends import NO_START_REASON

    res = ex.run_sweep(
        _one_arm(2), tmp_path / "sweep", run_fn=_unimportable_in_a_worker, backend="process",
        workers=2, progress=False, figures=False,
    )  # fmt: skip
    rows = read_csv(res.out_dir / "results.csv")
    assert len(rows) == 2 and all(r["status"] == "error" for r in rows)
    assert all(r["error"].startswith(NO_START_REASON) for r in rows)


def test_a_pool_that_breaks_while_runs_are_handed_out_loses_no_run(tmp_path, monkeypatch):
    """A worker dies between two submissions: ``submit`` itself raises ``BrokenProcessPool``.
    That run never reached a worker; it waits for the next pool, and the sweep completes with
    every run recorded once (a race the killed-worker test met only now and then)."""
    from concurrent.futures.process import BrokenProcessPool

    from auvsim.experiment import backends

    made = []

    class BreaksOnSecondSubmit:
        """The first pool refuses its second run as a broken pool does."""

        def __init__(self, pool):
            self._pool, self._submits = pool, 0
            self._processes = pool._processes

        def submit(self, *args, **kwargs):
            self._submits += 1
            if len(made) == 1 and self._submits == 2:
                raise BrokenProcessPool("a child process terminated abruptly")
            return self._pool.submit(*args, **kwargs)

        def shutdown(self, *args, **kwargs):
            return self._pool.shutdown(*args, **kwargs)

    real_pool = backends._pool

    def pool(n, ctx, started):
        made.append(n)
        return BreaksOnSecondSubmit(real_pool(n, ctx, started))

    monkeypatch.setattr(backends, "_pool", pool)
    res = ex.run_sweep(
        _one_arm(4), tmp_path / "sweep", run_fn=synthetic_run, backend="process", workers=2,
        progress=False, figures=False,
    )  # fmt: skip
    rows = read_csv(res.out_dir / "results.csv")
    assert len(made) >= 2  # the broken pool was replaced
    assert sorted(r["run_id"] for r in rows) == [f"w{i:04d}-e00-fcp" for i in range(4)]
    assert all(r["status"] == "ok" for r in rows)
