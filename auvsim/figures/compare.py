"""Several runs of one world side by side: the paper's path comparisons (Figs. 8, 9, 11, 13/14).

One map panel per run (:func:`auvsim.figures.map.draw_map_axes`, same layers and gids), one
colour scale of the departure current and one of the speed over ground for the whole figure
(the same limits in every panel), each panel titled with its arm and its executed and
expected times, its plans listed under it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auvsim.figures import style
from auvsim.figures.data import RunData
from auvsim.figures.map import draw_map_axes

__all__ = ["draw_paths_figure"]


def _panel_title(name: str, run: RunData) -> str:
    m = run.metrics
    exp = m["expected_time_s"]
    head = f"{name.upper()}: executed {m['execution_time_s']:.1f} s"
    tail = f"expected {exp:.1f} s" if exp is not None else "no feasible plan"
    extra = []
    if m["replans"]:
        extra.append(style.count_text(m["replans"], "re-plan"))
    if m["emergency_maneuvers"]:
        extra.append(style.count_text(m["emergency_maneuvers"], "manoeuvre"))
    if not m["reached_goal"]:
        extra.append(f"failed: {m['failure']}")
    return f"{head}\n{tail}" + (f", {', '.join(extra)}" if extra else "")


def draw_paths_figure(runs: Sequence[tuple[str, RunData]], title: str):
    """``runs``: (arm name, run) pairs on the same world -> one Figure, a panel per run."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    if not runs:
        raise ValueError("draw_paths_figure needs at least one run")
    with mpl.rc_context(style.MAP_RC):
        (x0, y0), (x1, y1) = runs[0][1].chart.bounds
        aspect = (y1 - y0) / (x1 - x0)
        width = 4.6 * len(runs) + 1.0
        fig = Figure(figsize=(width, 4.6 * aspect + 1.9), layout="constrained")
        axes = fig.subplots(1, len(runs), squeeze=False)[0]
        sog = np.concatenate([r.speed_over_ground for _, r in runs])
        lo, hi = (float(sog.min()), float(sog.max())) if sog.size else (0.0, 1.0)
        for ax, (name, run) in zip(axes, runs, strict=True):
            draw_map_axes(ax, run, colourbars=False)
            ax.set_title(_panel_title(name, run))
            plans = [a for a in ax.get_lines() if (a.get_gid() or "").startswith("plan-")]
            ax.legend(handles=plans, loc="upper center", bbox_to_anchor=(0.5, -0.12),
                      frameon=False, fontsize=style.FONT_SIZE - 2)  # fmt: skip
            flown = next(c for c in ax.collections if c.get_gid() == style.GIDS["flown"])
            flown.set_clim(lo, hi)
        q = next(c for c in axes[0].collections if c.get_gid() == style.GIDS["current"])
        fig.colorbar(q, ax=list(axes), shrink=0.8, pad=0.01,
                     label="true current at departure (m/s)")  # fmt: skip
        fig.colorbar(flown, ax=list(axes), shrink=0.8, pad=0.01,
                     label="flown path: speed over ground (m/s)")  # fmt: skip
        handles, labels = axes[0].get_legend_handles_labels()
        common = [(h, lab) for h, lab in zip(handles, labels, strict=True)
                  if not lab.startswith("plan ")]  # fmt: skip
        if common:
            fig.legend(*zip(*common, strict=True), loc="outside lower center",
                       ncols=min(6, len(common)), frameon=False)  # fmt: skip
        fig.suptitle(title)
    return fig
