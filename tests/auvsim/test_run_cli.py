"""``python -m auvsim.run`` conventions (issues 14 and 15): run directories are never
overwritten, quiet prints the run directory, Hydra's flags, interrupted runs, internal errors,
divergence and left_region, in-process where possible (fast) and through the CLI otherwise."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from auvsim import run
from auvsim.config.schema import ConfigError
from auvsim.mission import safeguards as safeguards

ROOT = Path(__file__).resolve().parents[2]
#: A short, cheap mission: open water, straight-line planner, no pre-departure sensing.
SHORT = [
    "scenario=open_water",
    "planner=ocip",
    "mission.presense_s=0",
    "mission.max_time_s=30",
    "mission.record=false",
]


def _cli(args, cwd, timeout=300, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-m", "auvsim.run", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


# ------------------------------------------------------------------------ run directory
def test_run_dir_checks(tmp_path):
    run.check_run_dir(tmp_path / "new" / "deeper", overwrite=False)  # fine, nothing created
    assert not (tmp_path / "new").exists()
    assert not any(tmp_path.iterdir())  # the writability probe left nothing
    (tmp_path / "empty").mkdir()
    run.check_run_dir(tmp_path / "empty", overwrite=False)  # an empty directory is fine
    full = tmp_path / "full"
    full.mkdir()
    (full / "metrics.json").write_text("{}")
    with pytest.raises(ConfigError, match="already exists and holds files.*overwrite=true"):
        run.check_run_dir(full, overwrite=False)
    run.check_run_dir(full, overwrite=True)
    (tmp_path / "f").write_text("x")
    with pytest.raises(ConfigError, match="is a file, not a directory"):
        run.check_run_dir(tmp_path / "f" / "run", overwrite=True)
    with pytest.raises(ConfigError, match="is not writable"):
        run.check_run_dir(Path("/proc/auvsim-test/run"), overwrite=True)


def test_existing_run_dir_refused_then_overwritten_quiet_prints_it(tmp_path):
    out = tmp_path / "run"
    first = _cli([*SHORT, "quiet=true", f"hydra.run.dir={out}"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    assert first.stdout.strip().splitlines() == [str(out)]  # quiet: the run directory only
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {
        "config.yaml", "metrics.json", "trajectory.csv", "plans.json", "truth.json"
    }  # fmt: skip
    again = _cli([*SHORT, "seed=1", "quiet=true", f"hydra.run.dir={out}"], tmp_path)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [
        f"error: run directory {out} already exists and holds files; choose another "
        "hydra.run.dir or pass overwrite=true"
    ]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # untouched
    (out / "recording.rrd").write_text("stale")  # a file of the old run the new one won't write
    forced = _cli(
        [*SHORT, "seed=1", "quiet=true", "overwrite=true", f"hydra.run.dir={out}"], tmp_path
    )
    assert forced.returncode == 0, forced.stderr[-2000:]
    assert json.loads((out / "metrics.json").read_text())["seed"] == 1
    assert not (out / "recording.rrd").exists()  # the old run's files do not mix in


# ------------------------------------------------------------------------ Hydra flags
@pytest.mark.slow
def test_multirun_sweeps_into_multirun_directories(tmp_path):
    proc = _cli(["-m", *SHORT, "planner=ocip,scp", "seed=0,1", "quiet=true"], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    sweeps = list((tmp_path / "multirun").glob("*/*"))
    assert len(sweeps) == 1
    jobs = sorted(p.name for p in sweeps[0].iterdir() if p.is_dir())
    assert jobs == [
        "0-open_water-ocip-seed0",
        "1-open_water-ocip-seed1",
        "2-open_water-scp-seed0",
        "3-open_water-scp-seed1",
    ]
    for job in jobs:
        m = json.loads((sweeps[0] / job / "metrics.json").read_text())
        assert (m["planner"], m["seed"]) == (job.split("-")[2], int(job[-1]))
    assert (sweeps[0] / "multirun.yaml").exists()
    # the same sweep directory again is refused, whole, before any job
    again = _cli(["-m", *SHORT, "seed=0,1", f"hydra.sweep.dir={sweeps[0]}"], tmp_path)
    assert again.returncode == 2 and "already exists and holds files" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1


def test_sweep_combinations_are_hydras_basic_sweeper_product():
    combos = run.sweep_combinations(["scenario=open_water", "planner=ocip,fcp", "seed=range(0,3)"])
    assert len(combos) == 6
    assert combos[0] == ["scenario=open_water", "planner=ocip", "seed=0"]
    assert combos[-1] == ["scenario=open_water", "planner=fcp", "seed=2"]
    with pytest.raises(ConfigError, match="bad override"):
        run.sweep_combinations(["seed=[0,"])


def test_split_arguments():
    assert run.split_arguments(["--cfg", "job", "seed=1"]) == (["--cfg", "job"], ["seed=1"])
    assert run.split_arguments(["--info", "seed=1"]) == (["--info"], ["seed=1"])
    assert run.split_arguments(["--info", "plugins"]) == (["--info", "plugins"], [])
    assert run.split_arguments(["-m", "seed=0,1"]) == (["-m"], ["seed=0,1"])
    with pytest.raises(ConfigError, match="unknown option '-x'"):
        run.split_arguments(["-x"])
    assert run.split_arguments(["--cfg=hydra", "-p", "hydra.run"]) == (
        ["--cfg=hydra", "-p", "hydra.run"],
        [],
    )
    with pytest.raises(ConfigError, match="--cfg needs job, hydra or all; got None"):
        run.split_arguments(["--cfg"])
    with pytest.raises(ConfigError, match="--config-dir is not supported"):
        run.split_arguments(["--config-dir", "/tmp"])


def test_cfg_info_and_help(tmp_path):
    job = _cli(["--cfg", "job", "scenario=replanning", "seed=4"], tmp_path)
    assert job.returncode == 0, job.stderr
    assert "name: replanning" in job.stdout and "seed: 4" in job.stdout
    assert "hydra:" not in job.stdout
    hyd = _cli(["--cfg", "hydra"], tmp_path)
    assert hyd.returncode == 0 and "subdir: ${hydra.job.num}-${scenario.name}" in hyd.stdout
    info = _cli(["--info"], tmp_path)
    assert info.returncode == 0 and "Hydra" in info.stdout + info.stderr
    helped = _cli(["--help"], tmp_path)
    assert helped.returncode == 0
    groups = helped.stdout.split("== Config groups (group=option) ==")[1].split("==")[0]
    # Every option file of a group, sorted (the groups grow as scenarios and experiments land).
    from auvsim.config.schema import CONF_DIR

    def options(group: str) -> str:
        return ", ".join(sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml")))

    assert "luxi" in options("scenario") and "table2" in options("experiment")
    assert f"scenario: {options('scenario')}   (default luxi)" in groups
    assert "planner: fcp, fep, ocip, scp, sep" in groups
    assert f"experiment: {options('experiment')}" in groups
    assert "schema" not in groups
    assert not any(tmp_path.iterdir())  # none of these writes anything


# ------------------------------------------------------------------------ failures in a run
def test_left_region_names_the_row_outside():
    t = np.array([1.0, 1.1, 1.2])
    bounds = ((0.0, 0.0), (500.0, 400.0))
    assert safeguards.left_region(np.array([1.0, 2, 3]), np.array([1.0, 1, 1]), t, bounds) is None
    msg = safeguards.left_region(np.array([1.0, 2, 3]), np.array([1.0, -0.5, -1]), t, bounds)
    assert msg == (
        "left_region: at t = 1.1 s the hull is at (2.0, -0.5) m, outside [0, 500] x [0, 400]"
    )


def test_mujoco_bad_acceleration_is_a_divergence_with_time_and_value(tmp_path, monkeypatch):
    """A relative water speed of 1e6 m/s: MuJoCo flags QACC and resets the hull; we raise."""
    from auvsim.vehicle.simulator import SimulationDiverged, VehicleSimulator
    from planner.currents.fields import UniformCurrent

    monkeypatch.chdir(tmp_path)
    sim = VehicleSimulator(
        UniformCurrent((1e6, 0.0)), (50.0, 50.0), 0.0, start_ground_velocity=(0.0, 0.0)
    )
    sim.set_path(np.array([[50.0, 50.0], [450.0, 50.0]]))
    with pytest.raises(SimulationDiverged) as info:
        sim.advance(1.0)
    msg = str(info.value)
    assert "t = 0.10 s" in msg, msg
    assert "QACC" in msg or "diverged" in msg
    assert "e+" in msg  # the huge value is printed
    assert not any(tmp_path.iterdir())  # no MUJOCO_LOG.TXT


def _short_mission(tmp_path):
    from auvsim.mission.loop import Mission

    cfg, world, _ = run.prepare([*SHORT, "mission.max_time_s=200", "mission.record=true"])
    return cfg, world, Mission(cfg, world, progress=False)


def test_interrupted_mission_writes_what_was_flown(tmp_path):
    """KeyboardInterrupt on the 60th tick: files written, failure interrupted, re-raised."""
    from auvsim.mission.runner import run_mission
    from auvsim.recording import ENTITY_PATHS, read_entity_rows, read_trajectory

    cfg, world, mission = _short_mission(tmp_path)
    advance, ticks = mission.vehicle.advance, []

    def advance_then_interrupt(duration_s):
        ticks.append(duration_s)
        if len(ticks) == 60:
            raise safeguards.RunInterrupted(signal.SIGTERM)
        return advance(duration_s)

    mission.vehicle.advance = advance_then_interrupt
    with pytest.raises(KeyboardInterrupt):
        run_mission(cfg, world, tmp_path, mission=mission)
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["failure"] == "interrupted" and not m["reached_goal"]
    assert m["sim_time_s"] == pytest.approx(59.0)
    rows = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows[-1, 0] == pytest.approx(59.0) and len(rows) == 590
    # path length of the rows, as the metrics say
    assert m["path_length_m"] == pytest.approx(np.hypot(*np.diff(rows[:, 1:3], axis=0).T).sum())
    _, events = read_entity_rows(tmp_path / "recording.rrd", ENTITY_PATHS["events"], "TextLog:text")
    assert events[-1] == ["run interrupted (SIGTERM): recording incomplete"]
    assert read_trajectory(tmp_path / "recording.rrd")[-1, 0] == pytest.approx(59.0)


def test_internal_error_inside_the_mission_is_a_failed_run(tmp_path):
    from auvsim.mission.runner import run_mission

    cfg, world, mission = _short_mission(tmp_path)
    advance, ticks = mission.vehicle.advance, []

    def advance_then_fail(duration_s):
        ticks.append(duration_s)
        if len(ticks) == 11:
            raise ZeroDivisionError("float division by zero\nsecond line")
        return advance(duration_s)

    mission.vehicle.advance = advance_then_fail
    m = run_mission(cfg, world, tmp_path, mission=mission).metrics
    assert m["failure"] == "internal error: ZeroDivisionError: float division by zero"
    assert m["sim_time_s"] == pytest.approx(10.0)
    assert json.loads((tmp_path / "metrics.json").read_text()) == m


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_to_the_cli_exits_130_with_an_interrupted_run(tmp_path, sig):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    slow = ["mission.physics_dt_s=0.0001", "mission.max_time_s=3000", "mission.record=true"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvsim.run", *SHORT, *slow, "quiet=true", f"hydra.run.dir={out}"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not (out / "config.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(3.0)  # let it fly a little (the assertions hold whenever the signal lands)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith(f"interrupted ({signal.Signals(sig).name})")
    m = json.loads((out / "metrics.json").read_text())
    assert m["failure"] == "interrupted"
    assert (out / "trajectory.csv").read_text().startswith("t_s,x,y")
    from auvsim.recording import ENTITY_PATHS, read_entity_rows

    _, events = read_entity_rows(out / "recording.rrd", ENTITY_PATHS["events"], "TextLog:text")
    assert events[-1][0].startswith("run interrupted")


def test_pre_departure_sensing_shows_progress(capsys):
    from auvsim.mission.loop import Mission

    cfg, world, _ = run.prepare([*SHORT, "mission.presense_s=30"])
    Mission(cfg, world, progress=True)._presense()
    err = capsys.readouterr().err
    assert "pre-departure sensing" in err and "/30" in err
    Mission(cfg, world, progress=False)._presense()
    assert "pre-departure sensing" not in capsys.readouterr().err


def test_stall_guard():
    guard = safeguards.StallGuard(max_ticks=3)
    assert guard.check(0.0) is None and guard.check(1.0) is None
    assert guard.check(1.0) is None and guard.check(1.0) is None
    assert guard.check(1.0) == (
        "stalled: simulated time stuck at t = 1.00 s for 3 loop ticks (nothing was flown)"
    )
    assert guard.check(1.1) is None  # time moves again: the count restarts


def test_a_mission_whose_time_stops_moving_fails_as_stalled():
    """The hull flies nothing from the 5th tick on (for 40 ticks): the run must end, stalled."""
    from auvsim.mission.runner import run_mission
    from auvsim.vehicle.simulator import Trajectory

    cfg, world, mission = _short_mission(None)
    advance, calls = mission.vehicle.advance, []

    def advance_or_nothing(duration_s):
        calls.append(duration_s)
        return Trajectory.empty() if 5 <= len(calls) < 45 else advance(duration_s)

    mission.vehicle.advance = advance_or_nothing
    m = run_mission(cfg, world, None, mission=mission).metrics
    assert m["failure"] == (
        "stalled: simulated time stuck at t = 4.00 s for 10 loop ticks (nothing was flown)"
    )


def test_a_first_run_says_that_it_compiles(tmp_path, monkeypatch, capsys):
    """Without the notice a first run sat silent for seconds after the summary."""
    import auvsim.mission.warmup as w

    for cached, runs in ((False, "first"), (True, "warm")):
        monkeypatch.setattr(w, "kernels_cached", lambda cached=cached: cached)
        assert run.main([*SHORT, f"hydra.run.dir={tmp_path / runs}"]) == 0
        out = capsys.readouterr().out
        assert (run.FIRST_RUN_NOTICE in out) is not cached
    assert run.main([*SHORT, "quiet=true", f"hydra.run.dir={tmp_path / 'quiet'}"]) == 0
    assert run.FIRST_RUN_NOTICE not in capsys.readouterr().out


@pytest.mark.slow
def test_kernels_cached_reads_numbas_cache_index(tmp_path):
    """False on an empty cache directory, True once a warm-up has filled it."""
    probe = "from auvsim.mission.warmup import kernels_cached, warm_up; print(kernels_cached()); "
    probe += "warm_up(); print(kernels_cached())"
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env=env, timeout=600, check=True)  # fmt: skip
    assert out.stdout.split() == ["False", "True"]
