"""Run functions that meet a fault of the machine, for ``tests/test_faults.py`` (not a test).

Each wraps the synthetic mission (``synthetic_mission.synthetic_run``) and, on one world,
does for real what a machine does to a worker: SIGKILL it, or hold it to a memory limit that
its allocation exceeds. Importable by spawned pool workers and Ray tasks (this directory is
on ``sys.path``; see ``sweep_helpers``).
"""

from __future__ import annotations

import os
import resource
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from synthetic_mission import parse_overrides, synthetic_run


def _seed(overrides: Sequence[str]) -> int:
    return int(parse_overrides(overrides).get("seed", "0"))


def killed_once_run(
    overrides: Sequence[str], run_dir: Path | None = None, *, marker_dir: str, kill_seed: int
) -> dict[str, Any]:
    """The first run of world ``kill_seed`` (any arm) kills its own worker with SIGKILL; a
    marker file in ``marker_dir`` remembers it, so a run flown again would succeed (which is
    how a silent retry would hide the death)."""
    marker = Path(marker_dir) / f"killed-seed{kill_seed}"
    if _seed(overrides) == kill_seed and not marker.exists():
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return synthetic_run(overrides, run_dir)


def memory_hungry_run(
    overrides: Sequence[str],
    run_dir: Path | None = None,
    *,
    hungry_seed: int,
    headroom_bytes: int = 256 << 20,
    want_bytes: int = 2 << 30,
) -> dict[str, Any]:
    """On world ``hungry_seed`` the worker's address space is limited to what it uses now
    plus ``headroom_bytes`` (``resource.setrlimit(RLIMIT_AS)``) and the run then asks for
    ``want_bytes``; the limit is lifted again afterwards (the worker flies other runs)."""
    if _seed(overrides) != hungry_seed:
        return synthetic_run(overrides, run_dir)
    with open("/proc/self/statm") as fh:
        used = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    old = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (used + headroom_bytes, old[1]))
    try:
        block = np.ones(want_bytes // 8)  # raises MemoryError under the limit
        return {"allocated": float(block[0])}
    finally:
        resource.setrlimit(resource.RLIMIT_AS, old)


def faulty_run(overrides, run_dir=None, *, marker_dir):
    """World 2 runs out of memory; world 1 kills its worker once; the others are synthetic."""
    if "seed=2" in overrides:
        return memory_hungry_run(overrides, run_dir, hungry_seed=2)
    return killed_once_run(overrides, run_dir, marker_dir=marker_dir, kill_seed=1)
