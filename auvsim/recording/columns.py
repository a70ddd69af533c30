"""Rows that wait and go out as columns: the recorder's two batches for ``send_columns``.

Why batch: every ``RecordingStream.log`` call builds Arrow arrays and a chunk in Python
(about 0.1-0.3 ms), and every chunk costs about 1 kB of Arrow schema in the file. The
vehicle writes a row at 10 Hz and the world's truth and estimates are logged every 5 s
on seven entities, so both wait here and are sent with one ``send_columns`` per entity
per flush. When to flush is the recorder's decision; these classes only hold and send.

Both take the Rerun module ``rr`` and the stream ``rec`` as arguments when they send, so
importing this module does not import Rerun.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auvsim.recording.entities import TIMELINE, path_for
from auvsim.recording.style import VEHICLE_RGB


class WorldRows:
    """Rows of any archetype, per entity key, each at its own time.

    ``components`` of a row are per-item sequences (n items in this row); a single colour
    or radius (a tuple or a float) applies to every item of the row.
    """

    def __init__(self) -> None:
        self._by_key: dict[str, tuple[Any, list]] = {}  # rerun archetype class, rows
        self.count = 0  # rows waiting, over every entity

    def add(self, key: str, t: float, archetype: Any, **components) -> None:
        """One row of ``archetype`` for the entity ``key`` at time ``t`` [s] (already checked)."""
        n = None
        for name in ("positions", "centers", "strips"):
            if name in components:
                n = len(components[name])
        rows = self._by_key.setdefault(key, (archetype, []))[1]
        rows.append((t, n, components))
        self.count += 1

    def send(self, rec, rr) -> None:
        """Send every waiting row: one ``send_columns`` per entity (rows partitioned by item)."""
        for key, (archetype, rows) in self._by_key.items():
            if not rows:
                continue
            times = np.array([t for t, _, _ in rows])
            lengths = np.array([n for _, n, _ in rows], dtype=np.int64)
            columns: dict[str, Any] = {}
            for name in rows[0][2]:
                parts = []
                for _, n, comp in rows:
                    v = comp[name]
                    if isinstance(v, (tuple, float, int)):  # one value for the whole row
                        v = [v] * n
                    parts.extend(list(v))
                if name == "labels":
                    columns[name] = [str(x) for x in parts]
                elif name == "strips":
                    columns[name] = parts
                else:
                    width = 3 if name == "colors" else (1 if name == "radii" else 2)
                    arr = np.asarray(parts, dtype=np.uint8 if name == "colors" else float)
                    columns[name] = arr.reshape(-1) if width == 1 else arr.reshape(-1, width)
            rec.send_columns(
                path_for(key),
                indexes=[rr.TimeColumn(TIMELINE, duration=times)],
                columns=archetype.columns(**columns).partition(lengths),
            )
            rows.clear()
        self.count = 0


class VehicleRows:
    """The executed trajectory and its scalars, plus one pose arrow per call of ``add``."""

    def __init__(self) -> None:
        self._calls: list[tuple[np.ndarray, ...]] = []
        self.count = 0  # trajectory rows waiting

    def add(self, t, xy, speed, cross_track, energy, heading) -> None:
        """n checked rows: times (n,), positions (n, 2), three scalars (n,) each, and the
        pose arrow's vector (2,) drawn at the last row."""
        self._calls.append((t, xy, speed, cross_track, energy, t[-1:], xy[-1:], heading[None]))
        self.count += t.shape[0]

    def send(self, rec, rr) -> tuple[float, float] | None:
        """Send every waiting row; returns the first and last time sent, or None if none."""
        if not self._calls:
            return None
        t, p, speed, xte, energy, pose_t, pose_xy, pose_v = (
            np.concatenate(c) for c in zip(*self._calls, strict=True)
        )
        self._calls.clear()
        self.count = 0
        index = [rr.TimeColumn(TIMELINE, duration=t)]
        rec.send_columns(
            path_for("trajectory"), indexes=index, columns=rr.Points2D.columns(positions=p)
        )
        for key, c in (("speed", speed), ("cross_track", xte), ("energy", energy)):
            rec.send_columns(path_for(key), indexes=index, columns=rr.Scalars.columns(scalars=c))
        rec.send_columns(
            path_for("pose"),
            indexes=[rr.TimeColumn(TIMELINE, duration=pose_t)],
            columns=rr.Arrows2D.columns(
                origins=pose_xy, vectors=pose_v, colors=np.tile(VEHICLE_RGB, (len(pose_t), 1))
            ),
        )
        return float(t[0]), float(t[-1])
