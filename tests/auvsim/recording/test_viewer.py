"""viewer=true is optional at run time (issue 15 item 2): connect, start, or say why not."""

import json
import os
import socket
import subprocess
import sys
import textwrap

import pytest

import auvsim.recording.viewer as viewer
from auvsim.recording import MissionRecorder, read_entity_rows


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _fake_viewer(tmp_path, lifetime_s: float):
    """A stand-in `rerun`: listens on --port, then exits after lifetime_s (<0: never)."""
    exe = tmp_path / "rerun"
    exe.write_text(
        f"#!{sys.executable}\n"
        + textwrap.dedent(
            f"""
            import socket, sys, time
            port = int(sys.argv[sys.argv.index("--port") + 1])
            s = socket.socket(); s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(("127.0.0.1", port)); s.listen()
            time.sleep({lifetime_s} if {lifetime_s} >= 0 else 30)
            sys.exit(3)
            """
        )
    )
    exe.chmod(0o755)
    return str(exe)


def test_no_display_starts_nothing_and_says_why(monkeypatch):
    started = []
    monkeypatch.setattr(viewer.subprocess, "Popen", lambda *a, **k: started.append(a))
    monkeypatch.setattr(viewer, "viewer_executable", lambda: "/usr/bin/true")
    monkeypatch.setattr(viewer.sys, "platform", "linux")
    url, msg = viewer.open_live_viewer(_free_port(), environ={})
    assert url is None and "no display" in msg and "\n" not in msg
    assert started == []


def test_no_executable_says_why(monkeypatch):
    monkeypatch.setattr(viewer, "viewer_executable", lambda: None)
    url, msg = viewer.open_live_viewer(_free_port(), environ={"DISPLAY": ":0"})
    assert url is None and "no `rerun` executable" in msg


def test_a_viewer_already_listening_is_used_without_starting_one(monkeypatch):
    monkeypatch.setattr(viewer.subprocess, "Popen", lambda *a, **k: pytest.fail("started one"))
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen()
        port = srv.getsockname()[1]
        url, msg = viewer.open_live_viewer(port, environ={})
    assert url == f"rerun+http://127.0.0.1:{port}/proxy" and "already on port" in msg


def test_a_viewer_that_binds_then_dies_is_refused(tmp_path, monkeypatch):
    """What rerun does without a usable display: it listens first, then its window fails."""
    monkeypatch.setattr(viewer, "viewer_executable", lambda: _fake_viewer(tmp_path, 0.2))
    monkeypatch.setattr(viewer, "ALIVE_CHECK_S", 1.5)
    url, msg = viewer.open_live_viewer(_free_port(), environ={**os.environ, "DISPLAY": ":9"})
    assert url is None and "status 3" in msg


# The viewer is started to outlive the run (the user's window): its Popen is dropped while
# the (fake, 10 s) viewer still runs, which Python reports as a ResourceWarning.
@pytest.mark.filterwarnings("ignore:subprocess .* is still running:ResourceWarning")
def test_a_viewer_that_starts_and_stays_is_used(tmp_path, monkeypatch):
    monkeypatch.setattr(viewer, "viewer_executable", lambda: _fake_viewer(tmp_path, 10.0))
    monkeypatch.setattr(viewer, "ALIVE_CHECK_S", 0.2)
    port = _free_port()
    url, msg = viewer.open_live_viewer(port, environ={**os.environ, "DISPLAY": ":9"})
    assert url == f"rerun+http://127.0.0.1:{port}/proxy" and "started" in msg


def test_recorder_without_a_viewer_prints_one_line_and_writes_the_file(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(
        "auvsim.recording.viewer.open_live_viewer", lambda: (None, "viewer: no display (test)")
    )
    path = tmp_path / "rec.rrd"
    rec = MissionRecorder(path, spawn_viewer=True)
    rec.log_event(3.0, "hello")
    rec.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"viewer: no display (test); the recording still goes to {path}"]
    assert not rec.live
    t, rows = read_entity_rows(path, "events", "TextLog:text")
    assert list(t) == [3.0] and rows == [["hello"]]


def test_recorder_without_viewer_or_file_is_off(monkeypatch, capsys):
    monkeypatch.setattr("auvsim.recording.viewer.open_live_viewer", lambda: (None, "viewer: none"))
    rec = MissionRecorder(None, spawn_viewer=True)
    assert rec.enabled is False
    rec.log_event(1.0, "ignored")
    rec.close()
    assert capsys.readouterr().err.strip() == "viewer: none"


@pytest.mark.slow
def test_viewer_true_without_a_display_still_writes_every_output(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    run_dir = tmp_path / "run"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "auvsim.run",
            "scenario=open_water",
            "viewer=true",
            "quiet=true",
            f"hydra.run.dir={run_dir}",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [ln for ln in out.stderr.splitlines() if ln.startswith("viewer:")]
    assert len(lines) == 1, out.stderr
    for name in ("config.yaml", "metrics.json", "trajectory.csv", "recording.rrd"):
        assert (run_dir / name).is_file(), name
    assert json.loads((run_dir / "metrics.json").read_text())["reached_goal"] is True
