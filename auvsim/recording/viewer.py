"""The live Rerun viewer for ``viewer=true``: connect to one, or start one, or say why not.

A run never depends on the viewer. The recording file is the product; the live stream is an
extra sink beside it. :func:`open_live_viewer` decides before the mission starts whether a
viewer can take the stream:

1. a viewer already listens on the port (``rerun`` started by hand, or by an earlier run):
   connect to it;
2. otherwise start the ``rerun`` executable (on ``PATH`` or beside the running Python, as a
   virtual environment installs it) with its output discarded, and wait until it listens
   on the port *and* is still alive a moment later: without a display the viewer binds its
   port first and only then fails to open a window (``winit``: no ``DISPLAY``);
3. on Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY`` there is nothing to show a window
   on, so nothing is started.

Each refusal comes back as one short reason; :class:`auvsim.recording.MissionRecorder`
prints it as one line and records to the file only.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["VIEWER_PORT", "display_available", "open_live_viewer", "port_open", "viewer_executable"]

#: Rerun's default gRPC port (``rerun --port``).
VIEWER_PORT = 9876
#: How long a started viewer may take to listen, and how long it must then stay alive [s].
START_TIMEOUT_S = 15.0
ALIVE_CHECK_S = 1.0


def viewer_executable() -> str | None:
    """The ``rerun`` viewer executable (on PATH, else beside ``sys.executable``) or None."""
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    return str(beside) if beside.is_file() else None


def display_available(environ=None) -> bool:
    """Whether a window can open: always on macOS/Windows; on Linux DISPLAY or WAYLAND_DISPLAY."""
    env = os.environ if environ is None else environ
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def port_open(port: int, host: str = "127.0.0.1", timeout_s: float = 0.2) -> bool:
    """Whether something accepts TCP connections on ``host:port``."""
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            return True
    except OSError:
        return False


def open_live_viewer(port: int = VIEWER_PORT, environ=None) -> tuple[str | None, str]:
    """Find or start a viewer on ``port`` -> ``(grpc_url or None, one-line message)``.

    The URL is what :class:`rerun.GrpcSink` takes; None means "no live viewer", and the
    message says why (no executable, no display, the viewer exited or never listened).
    """
    url = f"rerun+http://127.0.0.1:{int(port)}/proxy"
    if port_open(port):
        return url, f"viewer: streaming to the Rerun viewer already on port {port}"
    exe = viewer_executable()
    if exe is None:
        return None, "viewer: no `rerun` executable on PATH or beside Python"
    if not display_available(environ):
        return None, "viewer: no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    proc = subprocess.Popen(
        [exe, "--port", str(int(port)), "--expect-data-soon"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the viewer outlives the run, as `rerun` started by hand
        env=None if environ is None else dict(environ),
    )
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return None, f"viewer: `rerun` exited at start (status {proc.returncode})"
        if port_open(port):
            time.sleep(ALIVE_CHECK_S)
            if proc.poll() is not None:
                return None, f"viewer: `rerun` could not open its window (status {proc.returncode})"
            return url, f"viewer: started the Rerun viewer on port {port}"
        time.sleep(0.1)
    proc.terminate()
    return None, f"viewer: `rerun` did not listen on port {port} within {START_TIMEOUT_S:g} s"
