"""Faults of the machine while writing (issue 25): a full disk, a quota, a read-only file
system, a directory removed under a running job.

The run and the sweep write every file through :func:`writing`, which turns the ``OSError``
into a :class:`WriteFault` naming the file and the cause in words, after removing the
temporary file the write went through; the CLIs catch it and print one line (no traceback),
exit with :data:`EXIT_WRITE_FAULT`, and keep every file that was complete before.

A directory refused before anything is written (``hydra.run.dir``, ``out_dir``) is bad input
instead (exit status 2, ``auvsim.run.check_run_dir``, ``auvsim.experiment.store.prepare_out_dir``).
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path

__all__ = ["EXIT_WRITE_FAULT", "MACHINE_ERRNOS", "WriteFault", "is_machine_fault", "writing"]

#: Exit status of ``auvsim.run`` and ``auvsim.experiment`` stopped by a write fault
#: (``EX_IOERR`` of BSD's sysexits.h, "an error occurred while doing I/O on some file").
EXIT_WRITE_FAULT = 74

#: Errors that only the machine causes: writing anything anywhere on that file system fails.
MACHINE_ERRNOS = {
    errno.ENOSPC: "no space left on device (the disk is full)",
    errno.EDQUOT: "disk quota exceeded",
    errno.EROFS: "read-only file system",
    errno.EFBIG: "file too large for the file system",
    errno.EIO: "input/output error of the device",
}
#: Other causes, in words, when the write was our own (the path is ours to write).
_CAUSES = {
    errno.EACCES: "permission denied (the directory is read-only)",
    errno.EPERM: "operation not permitted (the directory is read-only)",
    errno.ENOENT: "its directory does not exist any more (removed while the job ran?)",
    errno.ENOTDIR: "a part of its path is not a directory any more",
}


class WriteFault(OSError):
    """Writing ``path`` failed for a reason of the machine; :meth:`line` says it in one line.

    An ``OSError`` (the original ``errno`` is kept), so code that handles ``OSError`` still
    does; picklable, so a pool worker's fault reaches the sweep.
    """

    def __init__(self, err: int | None, cause: str, path: str) -> None:
        super().__init__(err, cause, path)
        self.cause = cause
        self.path = path

    def __reduce__(self):
        return (type(self), (self.errno, self.cause, self.path))

    def __str__(self) -> str:
        return self.line()

    def line(self) -> str:
        return f"cannot write {self.path}: {self.cause}"

    @classmethod
    def of(cls, exc: OSError, path: Path | str | None = None) -> WriteFault:
        """The fault of ``exc`` while writing ``path`` (None: the file the error names)."""
        if isinstance(exc, WriteFault):
            return exc
        where = exc.filename if path is None and exc.filename is not None else path
        code = exc.errno if exc.errno is not None else -1
        cause = MACHINE_ERRNOS.get(code) or _CAUSES.get(code)
        if cause is None:
            cause = (exc.strerror or type(exc).__name__).lower()
        return cls(exc.errno, cause, str(where if where is not None else "a file"))


def is_machine_fault(exc: BaseException) -> bool:
    """True for a :class:`WriteFault` or an ``OSError`` whose errno only the machine causes
    (:data:`MACHINE_ERRNOS`): a run that fails so is not a result and is not stored."""
    return isinstance(exc, WriteFault) or (isinstance(exc, OSError) and exc.errno in MACHINE_ERRNOS)


@contextlib.contextmanager
def writing(path: Path | str, tmp: Path | str | None = None):
    """Inside: writing ``path`` (through the temporary file ``tmp``, renamed at the end).

    Any exception removes ``tmp`` (no half-written file is left behind); an ``OSError``
    becomes the :class:`WriteFault` of ``path``.
    """
    try:
        yield
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(exc, OSError):
            raise WriteFault.of(exc, path) from None
        raise
