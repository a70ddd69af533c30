"""The Rerun recorder in a child process: the mission only hands over what to draw.

Why: recording a luxi mission in the mission's own process cost about a third of the main
job's wall time on a 2-core machine whose second core sat idle: importing Rerun (with its
pyarrow and pandas) and building its blueprint, about 0.5 s, and the logging calls, 0.2-0.4 s
(``benchmarks/bench_mission.py``). :class:`RecorderProcess` has the methods of
:class:`auvsim.recording.MissionRecorder` (every ``log_*`` and :meth:`close`); each call is
pickled at once (a snapshot of its arguments, so later changes to them cannot leak into the
recording), queued, and sent by a thread to a child interpreter that runs the real
``MissionRecorder``. The mission never waits for the recorder except in :meth:`close`.

Nothing can hang or vanish silently:

* the child is a fresh interpreter (``python -c``, not ``multiprocessing``: nothing of the
  mission is forked, and a user's script is never re-imported), fed over its stdin; it
  ignores Ctrl-C (the mission's process decides when to stop and then closes the file) and
  gets :data:`CLOSE_TIMEOUT_S` to finish the file once the mission is over; past it, it is
  terminated and :attr:`RecorderProcess.error` says so;
* an error in the child (a failing ``log_*`` call, the viewer) stops its logging, keeps what
  was written, and comes back as :attr:`RecorderProcess.error` (one line) at :meth:`close`;
* a child that died (killed, out of memory) is noticed at the next send, or at ``close``.

The file is the same as an in-process recording (the same ``MissionRecorder`` writes it;
``tests/auvsim/recording/test_recording_process.py`` compares the two).
"""

from __future__ import annotations

import os
import pickle
import queue
import re
import signal
import struct
import subprocess
import sys
import threading
from pathlib import Path

__all__ = ["CLOSE_TIMEOUT_S", "RecorderProcess", "open_recorder"]

#: Seconds the child gets after the mission to write out what is queued and close the file.
CLOSE_TIMEOUT_S = 120.0
_STOP_SENDER = None
_LEN = struct.Struct("<Q")  # each message: its length, then the pickled (name, args, kwargs)
_CHILD = "from auvsim.recording.process import serve; serve()"


#: Rerun's file sink reports a failed write on stderr (from Rust, not as an exception), e.g.
#: "ERROR re_log_encoding::rrd::file_sink: Failed to end log stream for /x/recording.rrd:
#: Failed to write: No space left on device (os error 28)".
_SINK_ERROR = re.compile(r"file_sink.*? (?:for|to) (?P<path>/\S+?):.*\(os error (?P<errno>\d+)\)")
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _spawn(capture_stderr: bool) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", _CHILD],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE if capture_stderr else None,
    )


def sink_write_fault(line: str):
    """The :class:`~auvsim.mission.write_faults.WriteFault` a Rerun file-sink error line
    reports, or None for any other line."""
    from auvsim.mission.write_faults import WriteFault

    found = _SINK_ERROR.search(_ANSI.sub("", line))
    if found is None:
        return None
    err = int(found["errno"])
    return WriteFault.of(OSError(err, os.strerror(err)), found["path"])


def open_recorder(path: Path | None, *, recording_name: str = "auvsim", spawn_viewer: bool = False):
    """The mission's Rerun recorder: a :class:`RecorderProcess` when the machine has a second
    core (the mission then never waits for Rerun), else an in-process ``MissionRecorder``."""
    if (os.cpu_count() or 1) >= 2:
        return RecorderProcess(path, recording_name=recording_name, spawn_viewer=spawn_viewer)
    from auvsim.recording.recorder import MissionRecorder

    return MissionRecorder(path, recording_name=recording_name, spawn_viewer=spawn_viewer)


class RecorderProcess:
    """A :class:`~auvsim.recording.MissionRecorder` in a child process (module docstring).

    Args: those of ``MissionRecorder``: the ``.rrd`` path (None: no file), the recording's
    name, and whether to spawn or connect a live viewer.

    Attributes:
        error: None, or one line saying what went wrong in the recorder (set by ``close``,
            or as soon as the child is found dead).
        live, viewer_message: as ``MissionRecorder``'s, known after :meth:`close`.
    """

    def __init__(
        self, path: Path | None, *, recording_name: str = "auvsim", spawn_viewer: bool = False
    ) -> None:
        self.path = None if path is None else Path(path)
        self.error: str | None = None
        self.live = False
        self.viewer_message = ""
        self._closed = False
        #: A write of the file that failed (a full disk, ...): read from the child's stderr,
        #: where Rerun reports it; the recording is then incomplete.
        self.write_fault = None
        # A viewer spawned by the child inherits its stderr: keep that the terminal's.
        self._proc = _spawn(capture_stderr=not spawn_viewer)
        self._stderr_reader = None
        if self._proc.stderr is not None:
            self._stderr_reader = threading.Thread(
                target=self._read_stderr, name="auvsim-recorder-stderr", daemon=True
            )
            self._stderr_reader.start()
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._submit("__init__", (self.path,), {"recording_name": recording_name,
                                                "spawn_viewer": spawn_viewer})  # fmt: skip
        self._sender = threading.Thread(target=self._send_loop, name="auvsim-recorder-send")
        self._sender.daemon = True
        self._sender.start()

    def __getattr__(self, name: str):
        from auvsim.recording.recorder import MissionRecorder  # no Rerun at import

        if not name.startswith("log_") or not hasattr(MissionRecorder, name):
            raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

        def call(*args, **kwargs) -> None:
            self._submit(name, args, kwargs)

        call.__name__ = name
        setattr(self, name, call)  # found directly from now on: a mission makes ~1000 calls
        return call

    def _submit(self, name: str, args: tuple, kwargs: dict) -> None:
        if self._closed or self.error is not None:
            return
        try:
            blob = pickle.dumps((name, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001 - an argument that cannot cross processes
            self.error = f"{name}: its arguments cannot be sent to the recorder ({exc})"
            return
        self._queue.put(blob)

    def _send_loop(self) -> None:
        pipe = self._proc.stdin
        assert pipe is not None  # spawned with stdin=PIPE
        while True:
            blob = self._queue.get()
            if blob is _STOP_SENDER:
                break
            try:
                pipe.write(_LEN.pack(len(blob)))
                pipe.write(blob)
            except (OSError, ValueError):  # the child is gone: drop the rest
                if self.error is None:
                    self.error = f"the recorder process ended early (exit code {self._proc.poll()})"
                break
        try:
            pipe.close()  # end of input: the child closes the file and answers
        except OSError:
            pass

    def _read_stderr(self) -> None:
        """Forward the child's stderr, except Rerun's file-sink errors: the first becomes
        :attr:`write_fault` (reported once, as one line, at :meth:`close`)."""
        pipe = self._proc.stderr
        if pipe is None:
            return
        try:
            for raw in pipe:
                line = raw.decode(errors="replace")
                fault = sink_write_fault(line)
                if fault is None:
                    sys.stderr.write(line)
                elif self.write_fault is None:
                    self.write_fault = fault
        except (OSError, ValueError):  # closed under us: nothing more to read
            pass
        finally:
            pipe.close()

    def close(self, timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        """Send the rest, let the child close the file, and collect its status; idempotent.

        An error is not raised (the mission's other files must still be written): it is kept
        in :attr:`error` and printed as one line on stderr.
        """
        if self._closed:
            return
        self._closed = True
        self._finish(timeout_s)
        if self._stderr_reader is not None:
            self._stderr_reader.join(timeout=2.0)  # the child has exited: its stderr ends
        if self.write_fault is not None:
            self.error = self.error or f"{self.write_fault.line()}; the recording is incomplete"
        if self.error is not None:
            print(f"recording: {self.error}", file=sys.stderr, flush=True)

    def _finish(self, timeout_s: float) -> None:
        self._queue.put(_STOP_SENDER)
        self._sender.join(timeout_s)
        out = b""
        try:
            if not self._sender.is_alive() and self._proc.stdout is not None:  # input closed:
                out = self._proc.stdout.read()  # the status, then the exit
            self._proc.wait(timeout_s)
        except (OSError, subprocess.TimeoutExpired):
            pass
        finally:
            if self._proc.poll() is None:
                self._proc.kill()
                self._proc.wait()
                self.error = self.error or (
                    f"the recorder did not finish within {timeout_s:g} s; "
                    f"{self.path or 'the recording'} may be incomplete"
                )
            for pipe in (self._proc.stdout, self._proc.stdin):  # stderr: its reader's
                try:
                    if pipe is not None:
                        pipe.close()
                except OSError:
                    pass
        if self.error is not None and not out:
            return
        try:
            reply = pickle.loads(out)
        except Exception:  # noqa: BLE001 - nothing readable came back
            self.error = self.error or (
                f"the recorder process ended without a status (exit code "
                f"{self._proc.returncode}); {self.path or 'the recording'} may be incomplete"
            )
            return
        self.live = bool(reply.get("live", False))
        self.viewer_message = str(reply.get("viewer_message", ""))
        if self.error is None and reply.get("error"):
            self.error = str(reply["error"])

    def __enter__(self) -> RecorderProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: What the child imports before its first message: Rerun (with pyarrow and pandas, which
#: pyarrow loads at its first conversion) and the modules of the objects it is sent (charts,
#: current fields, forecast maps, tracks), about 1 s. Done while the mission warms up and
#: starts, instead of inside the first calls, where the backlog would grow.
_AHEAD = (
    "rerun",
    "planner.chart.grid",
    "planner.currents.fields",
    "planner.forecast.maps",
    "planner.tracking.tracks",
)


def _import_ahead() -> None:
    import importlib

    for name in _AHEAD:
        importlib.import_module(name)
    import numpy as np
    import pyarrow as pa

    pa.array(np.zeros(1))


def _messages(stream):
    """The (name, args, kwargs) of each message on ``stream``, until its end."""
    while True:
        head = stream.read(_LEN.size)
        if len(head) < _LEN.size:
            return
        (n,) = _LEN.unpack(head)
        blob = stream.read(n)
        if len(blob) < n:
            return
        yield pickle.loads(blob)


def serve() -> None:
    """The child: a MissionRecorder driven by the messages on stdin; the status on stdout."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent ends the recording, not Ctrl-C
    # stdout carries the status alone: anything else printed here (by Rerun too) goes to
    # stderr, so it can neither corrupt the status nor fill a pipe nobody reads yet.
    status = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    _import_ahead()
    from auvsim.recording.recorder import MissionRecorder

    error = None
    rec = None
    for name, args, kwargs in _messages(sys.stdin.buffer):
        if error is not None:
            continue  # keep reading, so the sender never blocks on a full pipe
        try:
            if name == "__init__":
                rec = MissionRecorder(*args, **kwargs)
            else:
                getattr(rec, name)(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - the first error stops the logging
            error = f"recorder {name}: {type(exc).__name__}: {exc}"
    if rec is None and error is None:  # never used (the parent ended first): no file
        return
    live, message = (rec.live, rec.viewer_message) if rec is not None else (False, "")
    if rec is not None:
        try:
            rec.close()
        except Exception as exc:  # noqa: BLE001
            error = error or f"recorder close: {type(exc).__name__}: {exc}"
    try:  # the parent may be gone (it then has nothing to hear)
        status.write(pickle.dumps({"error": error, "live": live, "viewer_message": message}))
        status.close()
    except OSError:
        pass
    if not live:
        # The file is closed (footer written) and the status sent: nothing is left to do,
        # yet the interpreter's normal exit (module teardown, Rerun's exit hooks, with Rerun,
        # pyarrow and pandas loaded) took 0.16 s, which the mission waits for in close().
        # A live stream keeps the normal exit: Rerun's hooks may still be sending to the
        # viewer.
        sys.stderr.flush()
        os._exit(0)
