"""The static scene of a recording: the chart, the coastline, the region, start and goal.

Logged once, as static rows (on no timeline), so they show at every time. The chart image
is ``chart.water`` in chart order (row 0 = south) as RGB (water light blue, land tan) at
``world/chart/image``, placed in world metres by a static
``Transform3D(translation=(x0, y0, 0), scale=(res, res, 1))``: image pixel (column i,
row j) then covers exactly the cell [x0 + i res, x0 + (i+1) res] × [y0 + j res,
y0 + (j+1) res] of :class:`planner.chart.grid.Chart`.
"""

from __future__ import annotations

import numpy as np

from auvsim.recording.entities import path_for
from auvsim.recording.shapes import coastline
from auvsim.recording.style import COAST_RGB, LAND_RGB, WATER_RGB


def log_scene(rec, rr, chart, start_xy, goal_xy) -> None:
    """Chart image and coastline, region outline, start and goal (with labels) into ``rec``;
    ``rr`` is the Rerun module, passed in so that importing this module stays cheap."""
    water = np.asarray(chart.water, bool)
    (x0, y0), (x1, y1) = chart.bounds
    res = float(chart.resolution_m)
    img = np.where(water[..., None], np.array(WATER_RGB, np.uint8), np.array(LAND_RGB, np.uint8))
    rec.log(
        path_for("chart_image"),
        rr.Transform3D(translation=(x0, y0, 0.0), scale=(res, res, 1.0)),
        static=True,
    )
    rec.log(
        path_for("chart_image"),
        rr.Image(img, color_model="RGB", draw_order=-10.0, magnification_filter="Nearest"),
        static=True,
    )
    rec.log(
        path_for("chart_coast"),
        rr.LineStrips2D(coastline(chart), colors=COAST_RGB),
        static=True,
    )
    rec.log(
        path_for("region"),
        rr.LineStrips2D([[(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]], colors=(0, 0, 0)),
        static=True,
    )
    s = np.asarray(start_xy, float).reshape(2)
    g = np.asarray(goal_xy, float).reshape(2)
    marker = 0.01 * float(np.hypot(x1 - x0, y1 - y0))
    rec.log(
        path_for("start"),
        rr.Points2D([s], radii=marker, colors=(0, 160, 0)),
        static=True,
    )
    rec.log(
        path_for("goal"),
        rr.Points2D([g], radii=marker, colors=(200, 0, 0)),
        static=True,
    )
    # The viewer writes a point's label over the point itself, where a large marker
    # hides it: the labels sit on tiny points 2.5 marker radii north of the markers.
    for key, p, text, colour in (
        ("start_label", s, "start", (0, 110, 0)),
        ("goal_label", g, "goal", (160, 0, 0)),
    ):
        rec.log(
            path_for(key),
            rr.Points2D(
                [p + (0.0, 2.5 * marker)], radii=0.5, colors=colour, labels=[text],
                show_labels=True,
            ),
            static=True,
        )  # fmt: skip
