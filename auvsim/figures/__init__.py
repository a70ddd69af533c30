"""The paper's figures for one run: ``map.png`` and ``timeline.png`` from a run directory.

``python -m auvsim.figures RUN_DIR`` (or ``figures=true`` on ``python -m auvsim.run``) reads the
run directory's own files (:mod:`auvsim.figures.data`; ``plans.json`` and ``truth.json`` are
written by :mod:`auvsim.mission.plan_record`) and draws

* :func:`draw_map` (:mod:`auvsim.figures.map`): chart, true current at departure, true vortex
  and obstacle tracks, every plan with its forecast's 2-sigma track ellipses, the flown path
  coloured by speed over ground, re-plan points, emergency manoeuvres, start, goal, scale bar;
* :func:`draw_timeline` (:mod:`auvsim.figures.timeline`): speed over ground, clearance to the
  nearest obstacle against the threat threshold, each plan's expected time against the time
  left, planning CPU per plan.

matplotlib's object API on the Agg canvas (no pyplot, no display); imported only here.
"""

from __future__ import annotations

import os
from pathlib import Path

from auvsim.figures.data import RunData, RunFilesError, load_run

__all__ = [
    "FIGURE_FILES",
    "RunData",
    "RunFilesError",
    "draw_map",
    "draw_run_figures",
    "draw_timeline",
    "load_run",
    "save_png",
]

#: The files :func:`draw_run_figures` writes into the run directory.
FIGURE_FILES = ("map.png", "timeline.png")
DPI = 150


def draw_map(run: RunData):
    from auvsim.figures.map import draw_map as _draw

    return _draw(run)


def draw_timeline(run: RunData):
    from auvsim.figures.timeline import draw_timeline as _draw

    return _draw(run)


def draw_run_figures(run_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Draw ``map.png`` and ``timeline.png`` of the run in ``run_dir`` into ``out_dir``
    (default: the run directory) -> their paths.

    Raises:
        RunFilesError: the run directory lacks a file (one line naming it).
    """
    run = load_run(run_dir)
    out = Path(run_dir if out_dir is None else out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in zip(FIGURE_FILES, (draw_map, draw_timeline), strict=True):
        save_png(draw(run), out / name)
        paths.append(out / name)
    return paths


def save_png(fig, path: Path, dpi: int = DPI) -> None:
    """Save ``fig`` as a PNG through a temporary file and a rename (never half a file)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fig.savefig(fh, format="png", dpi=dpi)
    os.replace(tmp, path)
