"""How a recording looks in the viewer: the colours, the default layout, the playback speed.

The layout (a Rerun *blueprint*) puts the map, a 2-D view in world metres mirrored to
north-up, beside the time series, the planning-CPU bars and the event log. Rerun is
imported only when a blueprint is built, so importing this module stays cheap.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auvsim.recording.entities import ENTITY_PATHS, SPATIAL_ROOTS, TIMELINE, Bounds

# Colours (RGB).
WATER_RGB = (205, 228, 245)
LAND_RGB = (196, 178, 128)
COAST_RGB = (110, 90, 50)
TRUTH_CURRENT_RGB = (70, 110, 200)
FORECAST_CURRENT_RGB = (235, 140, 40)
TRUTH_RGB = (200, 30, 30)
ESTIMATE_RGB = (30, 150, 60)
NO_FLY_RGB = (230, 60, 200)
VEHICLE_RGB = (20, 20, 20)
FORECAST_RGB = (235, 140, 40)  # the forecast's predicted positions and their 2-sigma circles
#: One colour per plan, in turn (plan ``i`` gets ``PLAN_PALETTE[i % 10]``).
PLAN_PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)

#: The default playback speed makes a mission last about this long in the viewer [s].
PLAYBACK_TARGET_S = 60.0


def playback_speed(duration_s: float, target_s: float = PLAYBACK_TARGET_S) -> float:
    """Default viewer playback speed: simulated seconds per wall second so that a mission of
    ``duration_s`` plays in about ``target_s``; a whole number, at least 1."""
    if not np.isfinite(duration_s) or duration_s <= 0:
        return 1.0
    return float(max(1, round(duration_s / target_s)))


def blueprint(bounds: Bounds | None = None, speed: float = 1.0):
    """The default layout: the map (2-D, world metres) beside metrics and events.

    ``speed`` is the default playback speed (simulated seconds per second; see
    :func:`playback_speed`). Planning CPU is a bar per plan, not a time series: a
    mission has one to a few plans, and a one-point time series shows nothing.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    # The trajectory is drawn from the mission's start up to the time cursor, so the
    # path flown so far shows while the timeline plays.
    trail = rrb.VisibleTimeRanges(
        rr.VisibleTimeRange(
            TIMELINE,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
    )
    map_kwargs: dict[str, Any] = {}
    if bounds is not None:
        (x0, y0), (x1, y1) = bounds
        # Display coordinates are mirrored in y (north-up), hence the negated range.
        map_kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=[x0, x1], y_range=[-y1, -y0])
    map_view = rrb.Spatial2DView(
        origin="/",
        contents=[f"/{r}/**" for r in SPATIAL_ROOTS],
        name="map (ENU, m, north up)",
        overrides={"/" + ENTITY_PATHS["trajectory"]: trail},
        **map_kwargs,
    )
    series = [
        rrb.TimeSeriesView(origin="/" + ENTITY_PATHS[k], name=ENTITY_PATHS[k].split("/")[-1])
        for k in ("speed", "cross_track", "energy")
    ]
    cpu = rrb.BarChartView(
        origin="/" + ENTITY_PATHS["planning_cpu_bars"], name="planning CPU per plan (s)"
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            map_view,
            rrb.Vertical(*series, cpu, rrb.TextLogView(origin="/events", name="events")),
            column_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, playback_speed=float(speed)),
    )
