"""Helpers shared by the experiment-runner and CLI tests (not a test module)."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))  # synthetic_mission; spawned workers inherit sys.path

SYN_FN = "run_fn=synthetic_mission:synthetic_run"
TIMING = ("wall_s", "planning_cpu_s", "plans_cpu_s", "harness_wall_s")


def assert_cli_rejects(overrides: list[str], expected: str, out: Path) -> None:
    """``python -m auvsim.run`` with ``overrides`` into ``out``: exit 2, one stderr line that
    contains ``expected``, no traceback, and nothing written."""
    proc = subprocess.run(
        [sys.executable, "-m", "auvsim.run", *overrides, f"hydra.run.dir={out}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def strip_timing(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def cli_env(extra_path: Path | None = None) -> dict[str, str]:
    """A CLI subprocess's environment: this checkout and the synthetic mission importable."""
    parts = [str(ROOT), str(HERE), *([str(extra_path)] if extra_path else [])]
    old = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (*parts, old) if p)}


def cli(*args: str, cwd: Path, timeout: float = 120, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvsim.experiment", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env or cli_env(),
    )


def popen(*args: str, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "auvsim.experiment", *args],
        cwd=cwd,
        env=cli_env(),
        **kw,
    )


def wait_for(cond, timeout_s: float = 60.0, proc: subprocess.Popen | None = None) -> None:
    """Poll ``cond()`` until true; fail if ``proc`` ends first or the deadline passes."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if proc is not None and proc.poll() is not None:
            out = proc.stderr.read() if proc.stderr else ""
            raise AssertionError(f"process ended early ({proc.returncode}): {out}")
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.05)


def alive(pid: int) -> bool:
    """True if ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"
