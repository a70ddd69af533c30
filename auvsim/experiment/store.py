"""Storage of a sweep: one atomically renamed JSON file per finished run, and the lock.

Each finished run is written to ``results/<run_id>.json`` through a temporary file, ``fsync``
and an atomic rename, so a killed sweep loses at most the runs in flight. A record that is
nevertheless damaged (edited by hand, a disk error, a copy cut short) is not trusted: it is
reported and the run is flown again.

``<out_dir>/.lock`` is held with ``flock`` for the whole session, so two sweeps can never write
into one directory; the kernel releases it when the holder dies (even by ``kill -9``), so a
crashed sweep leaves no stale lock. The file names the holder (pid, host, start time) for the
one-line refusal the second sweep prints.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import socket
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from auvsim.errors import one_line
from auvsim.mission.write_faults import writing

#: Keys every stored record has (see ``backends.task_record``); ``metrics`` is a mapping when
#: ``status == "ok"``.
RECORD_KEYS = ("run_id", "arm", "world", "execution", "overrides", "status")
STATUSES = ("ok", "error")


def jsonable(o: Any) -> Any:
    """Plain Python types (numpy scalars and arrays, tuples, Paths converted) for JSON."""
    if isinstance(o, Mapping):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    return o


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON through a temporary file and a rename."""
    write_text_atomic(path, json.dumps(jsonable(obj), indent=2, sort_keys=True))


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` through a temporary file and a rename.

    Raises:
        WriteFault: one line naming ``path`` and the cause; no temporary file is left and
            ``path`` keeps its previous content.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with writing(path, tmp):
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)


def log(out_dir: Path, msg: str) -> None:
    """Append a time-stamped line to ``<out_dir>/sweep.log`` (WriteFault when it cannot)."""
    stamp = _dt.datetime.now().isoformat(timespec="seconds")
    path = Path(out_dir) / "sweep.log"
    with writing(path), open(path, "a", encoding="utf-8") as fh:
        fh.write(f"{stamp} {msg}\n")


def default_out_dir(name: str, root: Path | str = "runs/experiments") -> Path:
    """``runs/experiments/<name>/<YYYYmmdd-HHMMSS>``."""
    return Path(root) / name / _dt.datetime.now().strftime("%Y%m%d-%H%M%S")


def prepare_out_dir(out_dir: Path) -> None:
    """Create ``out_dir`` (and its parents) or raise ``ValueError`` with one line saying why not:
    it is a file, a parent is a file, or it cannot be written."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {str(out_dir)!r} is a file, not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ValueError(f"out_dir {str(out_dir)!r}: a parent of it is a file") from None
    except OSError as e:
        raise ValueError(f"out_dir {str(out_dir)!r} cannot be created ({one_line(e)})") from None
    probe = out_dir / f".write-probe-{os.getpid()}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise ValueError(f"out_dir {str(out_dir)!r} is not writable ({one_line(e)})") from None


class SweepLock:
    """An exclusive ``flock`` on ``<out_dir>/.lock`` for the life of one sweep session.

    Raises ``ValueError`` (one line naming the holder's pid, host and start time) when another
    sweep holds it. Use as a context manager.
    """

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / ".lock"
        self._fd: int | None = None

    def acquire(self) -> None:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            os.close(fd)
            raise ValueError(
                f"out_dir {str(self.path.parent)!r} is in use by another sweep ({holder}); "
                "wait for it to finish or use another out_dir"
            ) from None
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": _dt.datetime.now().isoformat(timespec="seconds"),
        }
        try:
            with writing(self.path):  # a full disk: one line, not a traceback
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(info).encode(), 0)
        except BaseException:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
            raise
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.ftruncate(fd, 0)  # no holder any more; the file itself stays (harmless)
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    def __enter__(self) -> SweepLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _read_holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
        return f"pid {info['pid']} on host {info['host']}, started {info['started']}"
    except (ValueError, KeyError, TypeError, OSError):
        return "holder unknown"


def record_problem(rec: Any, run_id: str) -> str | None:
    """Why a loaded record cannot be trusted, or None if it is sound."""
    if not isinstance(rec, Mapping):
        return f"not a JSON object ({type(rec).__name__})"
    missing = [k for k in RECORD_KEYS if k not in rec]
    if missing:
        return f"missing keys {missing}"
    if rec["run_id"] != run_id:
        return f"run_id {rec['run_id']!r} does not match the file name"
    if rec["status"] not in STATUSES:
        return f"status {rec['status']!r} is not one of {STATUSES}"
    if not isinstance(rec["overrides"], list):
        return "overrides is not a list"
    if rec["status"] == "ok" and not isinstance(rec.get("metrics"), Mapping):
        return "an ok record without a metrics object"
    return None


class ResultStore:
    """Per-run JSON files in ``<out_dir>/results/``, each written by tmp + fsync + rename."""

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self.dir = self.out_dir / "results"
        with writing(self.dir):
            self.dir.mkdir(parents=True, exist_ok=True)

    def path(self, run_id: str) -> Path:
        return self.dir / f"{run_id}.json"

    def write(self, record: Mapping[str, Any]) -> None:
        final = self.path(record["run_id"])
        tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
        with writing(final, tmp):  # a full disk: no half record, no temporary file left
            with open(tmp, "w", encoding="utf-8") as fh:
                json.dump(jsonable(record), fh, sort_keys=True)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, final)
        # The rename is durable only once the directory entry is on disk too.
        try:
            fd = os.open(self.dir, os.O_RDONLY)
        except OSError:  # pragma: no cover - platforms without directory fds
            return
        try:
            os.fsync(fd)
        except OSError:  # pragma: no cover
            pass
        finally:
            os.close(fd)

    def load(self) -> dict[str, dict[str, Any]]:
        """All sound stored records by run id (damaged ones left out; see :meth:`scan`)."""
        return self.scan()[0]

    def scan(self) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
        """``(records, damaged)``: sound records by run id, and ``{file name: problem}`` for the
        files that cannot be trusted (unreadable, not JSON, or not a record of their run).
        Leftover temporary files (``.<name>.tmp``) are not records and are ignored."""
        out: dict[str, dict[str, Any]] = {}
        damaged: dict[str, str] = {}
        for p in sorted(self.dir.glob("*.json")):
            try:
                rec = json.loads(p.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
                damaged[p.name] = one_line(e)
                continue
            problem = record_problem(rec, p.stem)
            if problem is not None:
                damaged[p.name] = problem
                continue
            out[rec["run_id"]] = rec
        return out, damaged
