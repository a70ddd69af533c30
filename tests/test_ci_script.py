"""`.ci/run` builds a fresh virtual environment every time (issue 15 item 6)."""

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_removes_an_existing_venv_before_creating_one(tmp_path):
    """Run the script up to the venv creation with `python3` stubbed: the stale marker
    inside an existing .venv must be gone when `python3 -m venv` is called."""
    repo = tmp_path / "repo"
    (repo / ".ci").mkdir(parents=True)
    shutil.copy(ROOT / ".ci" / "run", repo / ".ci" / "run")
    stale = repo / ".venv" / "stale-marker"
    stale.parent.mkdir()
    stale.write_text("from an earlier run")
    stub_dir = tmp_path / "bin"
    stub_dir.mkdir()
    log = tmp_path / "calls.txt"
    stub = stub_dir / "python3"
    # The stub records whether the stale marker still exists, then fails to stop the script.
    stub.write_text(
        f'#!/bin/sh\nif [ -e "{stale}" ]; then echo stale; else echo fresh; fi >> "{log}"\nexit 7\n'
    )
    stub.chmod(0o755)
    env = {**os.environ, "PATH": f"{stub_dir}{os.pathsep}{os.environ['PATH']}"}
    out = subprocess.run(
        ["bash", str(repo / ".ci" / "run")], env=env, capture_output=True, text=True
    )
    assert out.returncode == 7
    assert log.read_text().split() == ["fresh"]
