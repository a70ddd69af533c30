"""How the run figures look: colours (the recording's, see :mod:`auvsim.recording.style`),
sizes legible at print size, and the names (``gid``) each drawn layer carries.

Every artist a figure draws has a ``gid`` from :data:`GIDS` (with ``-<k>`` for plan ``k``,
manoeuvre ``k`` or obstacle ``k``), so a test, or a user restyling a figure, finds a layer by
name (``[a for a in ax.get_children() if (a.get_gid() or "").startswith("plan-")]``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from auvsim.recording import style as rec

if TYPE_CHECKING:  # matplotlib loads with the first figure
    from matplotlib.typing import RcKeyType

__all__ = ["FONT_SIZE", "GIDS", "MAP_RC", "count_text", "current_cmap", "plan_colour", "rgb"]


def rgb(c: tuple[int, int, int]) -> tuple[float, float, float]:
    """0-255 RGB -> matplotlib's 0-1."""
    r, g, b = c
    return r / 255.0, g / 255.0, b / 255.0


WATER = rgb((236, 244, 250))
LAND = rgb(rec.LAND_RGB)
COAST = rgb(rec.COAST_RGB)
CAGE = rgb((120, 120, 120))
ZONE = rgb(rec.NO_FLY_RGB)
TRUTH = rgb(rec.TRUTH_RGB)
VEHICLE = rgb(rec.VEHICLE_RGB)
CURRENT_CMAP = "Blues"
SOG_CMAP = "plasma"
FONT_SIZE = 9  # points; the figures are drawn at print width, so they are read at this size
MAP_RC: dict[RcKeyType, Any] = {
    "font.size": FONT_SIZE,
    "axes.titlesize": FONT_SIZE + 1,
    "axes.labelsize": FONT_SIZE,
    "legend.fontsize": FONT_SIZE - 1,
    "xtick.labelsize": FONT_SIZE - 1,
    "ytick.labelsize": FONT_SIZE - 1,
}

#: The layers of the map and the timeline, by gid.
GIDS = {
    "land": "land",
    "cages": "cages",
    "zones": "static-zones",
    "current": "current-at-departure",
    "vortex_tracks": "true-vortex",  # -<k>
    "obstacle_tracks": "true-obstacle",  # -<k>
    "plan": "plan",  # -<k>, k = 0 for departure
    "plan_label": "plan-label",  # -<k>
    "onboard_tracks": "onboard-tracks",  # -<k>: the 2-sigma ellipses of plan k's forecast
    "no_fly": "no-fly",  # -<k>
    "flown": "flown-path",
    "replans": "replan-points",
    "emergency": "emergency",  # -<k>
    "start": "start",
    "goal": "goal",
    "scale_bar": "scale-bar",
    "north": "north-arrow",
    "sog": "speed-over-ground",
    "clearance": "obstacle-clearance",
    "threshold": "safety-threshold",
    "expected": "plan-expected-time",
    "time_left": "time-left",
    "cpu": "planning-cpu",
}


def current_cmap():
    """The current's colour map: the upper 70 % of ``Blues``, so a weak arrow still shows on
    the pale water."""
    import matplotlib as mpl
    from matplotlib.colors import ListedColormap

    return ListedColormap(mpl.colormaps[CURRENT_CMAP](np.linspace(0.3, 1.0, 256)), "current")


def count_text(n: int, what: str) -> str:
    """``"1 re-plan"``, ``"2 re-plans"``."""
    return f"{n} {what}" + ("" if n == 1 else "s")


def plan_colour(k: int) -> tuple[float, float, float]:
    """Plan ``k``'s colour (the recording's palette, in turn)."""
    return rgb(rec.PLAN_PALETTE[k % len(rec.PLAN_PALETTE)])
