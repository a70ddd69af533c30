"""The sweep under faults and bad input (issue 14, sweep items 2, 4, 5, 6, 8).

Each fault is provoked for real: two sweeps racing for one ``out_dir`` in subprocesses, a
``sweep.json`` that names foreign code, damaged result files, ``kill -9`` of the sweep's main
process with its workers busy, and bad ``out_dir`` / ``ray_address`` / ``runs`` values.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests" / "helpers"))
from sweep_helpers import (  # noqa: E402
    SYN_FN,
    alive,
    cli,
    cli_env,
    popen,
    read_csv,
    strip_timing,
    wait_for,
)
from synthetic_mission import synthetic_run  # noqa: E402

from auvsim import experiment as ex  # noqa: E402


def small(name: str, runs: int = 2) -> ex.ExperimentSpec:
    return ex.load_experiment(name).with_sizes(runs=runs)


def assert_one_line_exit_2(p: subprocess.CompletedProcess, *needles: str) -> str:
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("auvsim.experiment: ") and "Traceback" not in p.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------------------- item 2: the lock


def test_lock_refuses_a_second_holder_and_names_the_first(tmp_path):
    first = ex.SweepLock(tmp_path)
    first.acquire()
    try:
        with pytest.raises(ValueError) as err:
            ex.SweepLock(tmp_path).acquire()
        msg = str(err.value)
        assert f"pid {os.getpid()} on host {socket.gethostname()}, started 20" in msg
        assert "\n" not in msg and "use another out_dir" in msg
    finally:
        first.release()
    with ex.SweepLock(tmp_path):  # released: the next sweep may take it
        pass


def test_second_sweep_on_a_busy_out_dir_refuses_and_the_first_is_not_mixed(tmp_path):
    out = tmp_path / "sweep"
    common = ["experiment=table2", "runs=3", "workers=1", "progress=false", SYN_FN]
    first = popen(
        *common,
        'extra=["synthetic.sleep_s=0.3"]',
        f"out_dir={out}",
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(lambda: (out / "sweep.json").exists(), proc=first)
        p = cli(*common, 'extra=["planner.iterations=5"]', f"out_dir={out}", cwd=tmp_path)
        assert_one_line_exit_2(p, "in use by another sweep", f"pid {first.pid} on host")
        assert first.wait(timeout=120) == 0
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
        first.stderr.close()  # warnings are errors: an unclosed pipe is a ResourceWarning
    rows = read_csv(out / "results.csv")
    assert len(rows) == 9
    assert all("synthetic.sleep_s=0.3" in r["overrides"] for r in rows)
    assert not any("planner.iterations=5" in r["overrides"] for r in rows)
    # Once the first has finished, the other settings are refused for what they are.
    p = cli(*common, 'extra=["planner.iterations=5"]', f"out_dir={out}", cwd=tmp_path)
    assert_one_line_exit_2(p, "use another out_dir")


# ------------------------------------------------------- item 4: the directory never picks code


def _sweep_with_run_fn(tmp_path: Path, run_fn: str) -> Path:
    out = tmp_path / "sweep"
    ex.run_sweep(small("table2", 1), out, run_fn=synthetic_run, backend="serial", progress=False)
    meta = json.loads((out / "sweep.json").read_text())
    meta["run_fn"] = run_fn
    (out / "sweep.json").write_text(json.dumps(meta))
    (out / "results" / "w0000-e00-fcp.json").unlink()  # something left to do
    return out


@pytest.mark.parametrize("foreign", ["evil_plugin:boom", "subprocess:run", "os:system"])
def test_resume_does_not_import_the_run_fn_named_in_sweep_json(tmp_path, foreign):
    plugin = tmp_path / "plugins"
    plugin.mkdir()
    marker = tmp_path / "imported"
    (plugin / "evil_plugin.py").write_text(
        f"open({str(marker)!r}, 'w').write('x')\ndef boom(o, d):\n    return {{}}\n"
    )
    out = _sweep_with_run_fn(tmp_path, foreign)
    p = cli(f"resume={out}", "progress=false", cwd=tmp_path, env=cli_env(plugin))
    assert_one_line_exit_2(p, f"sweep.json names run_fn {foreign!r}", "not in the registry")
    assert not marker.exists()
    assert not (out / "results" / "w0000-e00-fcp.json").exists()
    # The user may choose the function on the command line.
    p = cli(f"resume={out}", "progress=false", SYN_FN, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert (out / "results" / "w0000-e00-fcp.json").exists()


def test_registry_names_resolve_and_others_need_the_command_line():
    from auvsim.mission.runner import run_from_overrides

    assert ex.RUN_FUNCTIONS == {
        "mission": "auvsim.mission.runner:run_from_overrides",
        "long_range": "auvsim.mission.long_range_outputs:run_from_overrides",
    }
    assert ex.run_fn_for_resume(None, "mission") is run_from_overrides
    assert (
        ex.run_fn_for_resume(None, "auvsim.mission.runner:run_from_overrides") is run_from_overrides
    )
    assert ex.run_fn_for_resume(None, None) is run_from_overrides
    assert ex.run_fn_for_resume("synthetic_mission:synthetic_run", "os:system") is synthetic_run
    with pytest.raises(ValueError, match="not in the registry"):
        ex.run_fn_for_resume(None, "synthetic_mission:synthetic_run")


# ------------------------------------------------------------ item 6: damaged records are redone


def test_damaged_records_are_redone_with_a_warning_naming_them(tmp_path, capsys):
    spec = small("table2", 2)
    out, ref = tmp_path / "out", tmp_path / "ref"
    ex.run_sweep(spec, ref, run_fn=synthetic_run, backend="serial", progress=False, figures=False)
    ex.run_sweep(spec, out, run_fn=synthetic_run, backend="serial", progress=False, figures=False)
    res_dir = out / "results"
    damage = {
        "w0000-e00-ocip.json": "{}",
        "w0000-e00-scp.json": "null",
        "w0000-e00-fcp.json": json.dumps({"run_id": "w0000-e00-fcp"}),
        "w0001-e00-ocip.json": '{"run_id": "w0001-e00-oc',  # cut short
        "w0001-e00-scp.json": (res_dir / "w0001-e00-fcp.json").read_text(),  # another's record
    }
    for name, text in damage.items():
        (res_dir / name).write_text(text)
    capsys.readouterr()
    res = ex.run_sweep(
        spec, out, run_fn=synthetic_run, backend="serial", progress=False, figures=False
    )
    assert res.damaged == tuple(sorted(damage))
    assert sorted(res.executed) == sorted(n.removesuffix(".json") for n in damage)
    warning = capsys.readouterr().err.strip().splitlines()
    assert len(warning) == 1 and warning[0].startswith(
        "auvsim.experiment: warning: damaged result records, flown again: "
    )
    for name in damage:
        assert name in warning[0]
    assert "missing keys" in warning[0] and "does not match the file name" in warning[0]
    assert strip_timing(read_csv(out / "results.csv")) == strip_timing(
        read_csv(ref / "results.csv")
    )
    assert "damaged result records" in (out / "sweep.log").read_text()


# ------------------------------------------------------------ item 8: workers die with the parent


def test_kill_9_of_the_sweep_ends_its_workers(tmp_path):
    out, pids = tmp_path / "sweep", tmp_path / "pids"
    proc = popen(
        "experiment=table2",
        "runs=4",
        "workers=2",
        "progress=false",
        SYN_FN,
        f'extra=["synthetic.sleep_s=120","synthetic.pid_dir={pids}"]',
        f"out_dir={out}",
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    workers: list[int] = []
    try:
        wait_for(lambda: pids.exists() and len(list(pids.iterdir())) >= 2, proc=proc)
        workers = [int(p.name) for p in pids.iterdir()]
        assert all(alive(w) for w in workers) and proc.pid not in workers
        os.kill(proc.pid, signal.SIGKILL)  # the main process only, no chance to clean up
        proc.wait()
        wait_for(lambda: not any(alive(w) for w in workers), timeout_s=30)
    finally:
        for w in workers:  # never leave a busy orphan behind, whatever failed
            if alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()  # warnings are errors: an unclosed pipe is a ResourceWarning


def test_worker_watchdog_ends_a_process_whose_parent_died(tmp_path):
    # The watchdog itself, in a grandchild whose parent exits at once.
    code = (
        "import os, sys, time\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parents[3])!r})\n"
        "from auvsim.experiment.backends import worker_init\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    worker_init(os.getppid(), period_s=0.05)\n"
        f"    open({str(tmp_path / 'child')!r}, 'w').write(str(os.getpid()))\n"
        "    time.sleep(120)\n"
        "    os._exit(0)\n"
        f"while not os.path.exists({str(tmp_path / 'child')!r}): time.sleep(0.01)\n"
        "os._exit(0)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    child = int((tmp_path / "child").read_text())
    try:
        wait_for(lambda: not alive(child), timeout_s=20)
    finally:
        if alive(child):
            os.kill(child, signal.SIGKILL)


# ------------------------------------------------------------------- item 5: one line and exit 2


def test_out_dir_that_is_a_file_or_under_a_file_is_one_line(tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep me")
    base = ["experiment=table2", "runs=1", "progress=false", SYN_FN]
    assert_one_line_exit_2(cli(*base, f"out_dir={f}", cwd=tmp_path), "is a file, not a directory")
    assert_one_line_exit_2(cli(*base, f"out_dir={f}/sub", cwd=tmp_path), "a parent of it is a file")
    assert f.read_text() == "keep me"
    with pytest.raises(ValueError, match="is a file"):
        ex.run_sweep(small("table2", 1), f, run_fn=synthetic_run, backend="serial")


def test_unwritable_out_dir_is_one_line(tmp_path):
    if os.geteuid() == 0:  # root writes through permission bits; /sys refuses everyone
        target = Path(f"/sys/auvsim-test-{os.getpid()}")
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        target = locked / "sweep"
    p = cli("experiment=table2", "runs=1", SYN_FN, f"out_dir={target}", cwd=tmp_path)
    assert_one_line_exit_2(p, str(target))
    assert not target.exists()


@pytest.mark.parametrize("address", ["127.0.0.1:9", "ray://127.0.0.1:9", "10.255.255.1:6379"])
def test_unreachable_ray_address_fails_fast_with_one_line(tmp_path, address):
    out = tmp_path / "sweep"
    # subprocess timeout bounds the time (5 s connect deadline + start-up), not an assertion.
    p = cli(
        "experiment=table2", "runs=1", "backend=ray", f"ray_address={address}", SYN_FN,
        f"out_dir={out}", cwd=tmp_path, timeout=60,
    )  # fmt: skip
    line = assert_one_line_exit_2(p, f"ray_address={address!r}")
    if address.startswith("127."):  # nothing listens there: refused by the TCP probe
        assert "no Ray cluster answers" in line
    assert not out.exists()
    with pytest.raises(ValueError, match="must be 'auto'"):
        ex.check_ray_address("no-port-here")


@pytest.mark.parametrize(
    "arg, needle",
    [
        ("runs=1.5", "runs must be a whole number >= 1, got 1.5"),
        ("runs=0", "runs must be a whole number >= 1, got 0"),
        ("runs=true", "runs must be a whole number >= 1, got True"),
        ("executions=2.5", "executions must be a whole number >= 1, got 2.5"),
        ("workers=0", "workers must be a whole number >= 1, got 0"),
    ],
)
def test_sizes_that_are_not_whole_numbers_are_rejected_not_truncated(tmp_path, arg, needle):
    out = tmp_path / "sweep"
    p = cli("experiment=table2", arg, SYN_FN, f"out_dir={out}", cwd=tmp_path)
    assert_one_line_exit_2(p, needle)
    assert not out.exists()
    with pytest.raises(ValueError, match="whole number"):
        ex.load_experiment("table2").with_sizes(runs=1.5)


@pytest.mark.slow
def test_kill_9_of_a_ray_sweep_ends_its_ray_workers(tmp_path):
    """Local Ray started by the sweep: the driver's death ends the job's task processes."""
    out, pids = tmp_path / "sweep", tmp_path / "pids"
    proc = popen(
        "experiment=table2",
        "runs=2",
        "workers=2",
        "backend=ray",
        "progress=false",
        SYN_FN,
        f'extra=["synthetic.sleep_s=300","synthetic.pid_dir={pids}"]',
        f"out_dir={out}",
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    workers: list[int] = []
    try:
        wait_for(lambda: pids.exists() and len(list(pids.iterdir())) >= 2, 180, proc=proc)
        workers = [int(p.name) for p in pids.iterdir()]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        wait_for(lambda: not any(alive(w) for w in workers), timeout_s=90)
    finally:
        for w in workers:
            if alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()  # warnings are errors: an unclosed pipe is a ResourceWarning
