"""The run's map (``map.png``): what was there, what was known, what was planned and flown.

North-up in world metres (x east, y north, equal aspect), in the paper's map style (Figs. 8,
9, 11, 13, 14: the chart, the current, the paths of the planners):

* the chart: land (and every no-go cell), the luxi cages outlined apart, static no-fly zones;
* the true current at departure, arrows coloured by speed on water cells, with a colour scale;
* the true vortices (centre track dashed, core radius δ at departure) and obstacles (track,
  disk at departure, position at the end), all in red;
* every plan, numbered 1, 2, ... at its start point, its trigger in the legend; the onboard
  tracks of its forecast at the plan time with their 2-sigma ellipses (Eq. 20-24), in the
  plan's colour;
* the flown path coloured by speed over ground (its colour scale below the map), the re-plan
  points, the emergency manoeuvres (star and evasive run), start and goal;
* a scale bar and a north arrow.

Each layer is a function ``draw_<layer>(ax, run)``; :func:`draw_map` composes them. Every artist
carries a ``gid`` (:data:`auvsim.figures.style.GIDS`).
"""

from __future__ import annotations

import math

import numpy as np

from auvsim.figures import style
from auvsim.figures.data import RunData
from auvsim.recording.shapes import covariance_ellipses

__all__ = [
    "draw_chart",
    "draw_current",
    "draw_flown",
    "draw_map",
    "draw_map_axes",
    "draw_plans",
    "draw_scale_and_north",
    "draw_truth",
    "nice_length",
]

G = style.GIDS
#: The flown path is drawn through every FLOWN_STEP-th trajectory row.
FLOWN_STEP = 5


def draw_chart(ax, run: RunData) -> None:
    """Land and every no-go cell; the luxi cages and the static zones drawn over them."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle, Polygon

    chart = run.chart
    (x0, y0), (x1, y1) = chart.bounds
    land = np.where(np.asarray(chart.water) > 0, np.nan, 1.0)
    ax.set_facecolor(style.WATER)
    im = ax.imshow(
        land, origin="lower", extent=(x0, x1, y0, y1), cmap=ListedColormap([style.LAND]),
        vmin=0, vmax=1, interpolation="nearest", zorder=1,
    )  # fmt: skip
    im.set_gid(G["land"])
    for i, poly in enumerate(run.cage_polygons()):
        patch = Polygon(
            poly, closed=True, facecolor=style.CAGE, edgecolor="0.25", lw=0.5, hatch="////",
            alpha=0.9, zorder=2, label="cages (synthetic)" if i == 0 else None,
        )  # fmt: skip
        patch.set_gid(G["cages"])
        ax.add_patch(patch)
    for i, (x, y, r) in enumerate(run.static_zones()):
        c = Circle(
            (x, y), r, facecolor=(*style.ZONE, 0.25), edgecolor=style.ZONE, lw=1.2, zorder=2,
            label="static no-fly zone" if i == 0 else None,
        )  # fmt: skip
        c.set_gid(G["zones"])
        ax.add_patch(c)


def draw_current(ax, run: RunData, fig=None, every: int = 2):
    """The true current at departure as arrows (every ``every``-th grid node, water only),
    coloured by speed [m/s]; returns the quiver (its colour scale's mappable)."""
    cur = run.truth["current_at_departure"]
    xs, ys = np.asarray(cur["x_m"]), np.asarray(cur["y_m"])
    u, v = np.asarray(cur["u_mps"]), np.asarray(cur["v_mps"])
    gx, gy = np.meshgrid(xs, ys)
    keep = np.zeros(gx.shape, bool)
    keep[::every, ::every] = True
    keep &= run.chart.is_free(np.stack((gx, gy), -1).reshape(-1, 2)).reshape(gx.shape)
    speed = np.hypot(u, v)
    vmax = max(float(speed.max()) if speed.size else 0.0, 1e-3)
    step = float(xs[1] - xs[0]) * every if xs.size > 1 else 1.0
    q = ax.quiver(
        gx[keep], gy[keep], u[keep], v[keep], speed[keep], cmap=style.current_cmap(),
        clim=(0.0, vmax), angles="xy", scale_units="xy", scale=vmax / (0.9 * step),
        width=0.0028, headwidth=3.5, zorder=3,
    )  # fmt: skip
    q.set_gid(G["current"])
    return q


def draw_truth(ax, run: RunData) -> None:
    """True vortex centre tracks (dashed) with the core radius δ at departure; true obstacle
    tracks with their disk at departure and their position at the end of the run."""
    from matplotlib.patches import Circle

    t = run.truth
    vort, obst, radii = t["vortices"], t["obstacles"], t["obstacle_radii_m"]
    for k in range(vort.shape[1]):
        (ln,) = ax.plot(vort[:, k, 0], vort[:, k, 1], ls="--", lw=1.2, color=style.TRUTH,
                        zorder=4, label="true vortex centre" if k == 0 else None)  # fmt: skip
        ln.set_gid(f"{G['vortex_tracks']}-{k}")
        core = Circle(vort[0, k, :2], vort[0, k, 5], fill=False, ec=style.TRUTH, lw=0.8,
                      ls=":", zorder=4)  # fmt: skip
        core.set_gid(f"{G['vortex_tracks']}-{k}-core")
        ax.add_patch(core)
        ax.plot(*vort[0, k, :2], "o", ms=3, color=style.TRUTH, zorder=4)
    for k in range(obst.shape[1]):
        (ln,) = ax.plot(obst[:, k, 0], obst[:, k, 1], lw=1.6, color=style.TRUTH, zorder=5,
                        label="true obstacle track" if k == 0 else None)  # fmt: skip
        ln.set_gid(f"{G['obstacle_tracks']}-{k}")
        ax.add_patch(Circle(obst[0, k, :2], max(radii[k], 4.0), color=style.TRUTH, zorder=5))
        ax.plot(*obst[-1, k, :2], ">", ms=4, color=style.TRUTH, zorder=5)
        ax.annotate(f"O{k}", obst[0, k, :2], xytext=(4, 4), textcoords="offset points",
                    color=style.TRUTH, fontsize=style.FONT_SIZE - 2, zorder=6)  # fmt: skip


def _trigger_text(trigger: str) -> str:
    kept = trigger.endswith(":kept")
    base = trigger.removesuffix(":kept").replace("_", " ")
    return f"{base}, rest kept" if kept else base


def draw_plans(ax, run: RunData) -> None:
    """Every plan (numbered from 1 at its start, trigger and expected time in the legend) and
    its forecast's onboard tracks at the plan time: 2-sigma ellipses in the plan's colour."""
    for p in run.plans:
        k = int(p["index"])
        colour = style.plan_colour(k)
        path = np.asarray(p["path"], float).reshape(-1, 2)
        exp = p["expected_time_s"]
        label = f"plan {k + 1}: {_trigger_text(p['trigger'])}, t = {p['t_s']:.0f} s"
        label += f", expects {exp:.0f} s" if exp is not None else ", infeasible"
        ls = ":" if p["trigger"].endswith(":kept") else "-"
        (ln,) = ax.plot(path[:, 0], path[:, 1], ls=ls, lw=1.3, color=colour, zorder=6,
                        label=label)  # fmt: skip
        ln.set_gid(f"{G['plan']}-{k}")
        sx, sy = p["start_xy"]
        txt = ax.annotate(
            str(k + 1), (sx, sy), xytext=(-9, 7), textcoords="offset points", zorder=9,
            fontsize=style.FONT_SIZE - 1, color="white", fontweight="bold", ha="center",
            bbox={"boxstyle": "circle,pad=0.15", "fc": colour, "ec": "none"},
        )  # fmt: skip
        txt.set_gid(f"{G['plan_label']}-{k}")
        _draw_forecast_tracks(ax, p, colour)


def _draw_forecast_tracks(ax, plan: dict, colour) -> None:
    from matplotlib.collections import LineCollection

    fc = plan["forecast"]
    rows = fc["vortex_tracks"] + fc["obstacle_tracks"]
    if not rows:
        return
    means = np.array([r["x"][:2] for r in rows], float)
    covs = np.array([r["position_cov"] for r in rows], float)
    outlines = covariance_ellipses(means, covs)
    lc = LineCollection(list(outlines), colors=[colour], linewidths=1.0, zorder=7)
    lc.set_gid(f"{G['onboard_tracks']}-{plan['index']}")
    ax.add_collection(lc)
    nv = len(fc["vortex_tracks"])
    ax.plot(means[:nv, 0], means[:nv, 1], "+", ms=6, mew=1.2, color=colour, zorder=7)
    ax.plot(means[nv:, 0], means[nv:, 1], "x", ms=4, mew=1.0, color=colour, zorder=7)


def draw_flown(ax, run: RunData):
    """The flown path coloured by speed over ground; the re-plan points, the emergency
    manoeuvres, start and goal. Returns the path's LineCollection (its colour scale)."""
    from matplotlib.collections import LineCollection

    # Every FLOWN_STEP-th 10 Hz row (0.5 s, under a metre): the same line to the eye, and a
    # fifth of the segments to draw on a 15-minute luxi run.
    x, y = run.traj["x"][::FLOWN_STEP], run.traj["y"][::FLOWN_STEP]
    sog = run.speed_over_ground[::FLOWN_STEP]
    pts = np.column_stack((x, y))
    segs = np.stack((pts[:-1], pts[1:]), axis=1) if len(pts) > 1 else np.zeros((0, 2, 2))
    lc = LineCollection(list(segs), cmap=style.SOG_CMAP, linewidths=3.5, zorder=5.5,
                        capstyle="round")  # fmt: skip
    lc.set_array(0.5 * (sog[:-1] + sog[1:]) if len(sog) > 1 else np.zeros(0))
    lc.set_gid(G["flown"])
    ax.add_collection(lc)
    re = np.array([p["start_xy"] for p in run.plans[1:]], float).reshape(-1, 2)
    (pts_re,) = ax.plot(re[:, 0], re[:, 1], "D", ms=5, mfc="white", mec="k", mew=1.0,
                        zorder=10, label="re-plan point", ls="none")  # fmt: skip
    pts_re.set_gid(G["replans"])
    for i, e in enumerate(run.emergencies):
        ev = np.asarray(e["path"], float).reshape(-1, 2)
        (ln,) = ax.plot(ev[:, 0], ev[:, 1], lw=3.0, color=style.TRUTH, zorder=10)
        ln.set_gid(f"{G['emergency']}-{i}")
        ax.plot(*e["xy"], "*", ms=13, mfc="yellow", mec=style.TRUTH, zorder=11,
                label="emergency manoeuvre" if i == 0 else None)  # fmt: skip
    (s,) = ax.plot(*run.start, "^", ms=10, mfc="limegreen", mec="k", zorder=11, label="start")
    s.set_gid(G["start"])
    (g,) = ax.plot(*run.goal, "*", ms=15, mfc="gold", mec="k", zorder=11, label="goal")
    g.set_gid(G["goal"])
    return lc


def nice_length(span_m: float) -> float:
    """A round scale-bar length near a fifth of ``span_m``: 1, 2, 2.5 or 5 times a power of 10."""
    target = max(span_m, 1e-9) / 5.0
    p = 10.0 ** math.floor(math.log10(target))
    return max(m * p for m in (1.0, 2.0, 2.5, 5.0) if m * p <= target)


def draw_scale_and_north(ax, run: RunData) -> None:
    """A scale bar (lower right) and a north arrow (upper left): the map is north-up."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    (x0, _), (x1, _) = run.chart.bounds
    length = nice_length(x1 - x0)
    bar = AnchoredSizeBar(
        ax.transData, length, f"{length:g} m", "lower right", pad=0.5, sep=4, color="k",
        frameon=True, size_vertical=(x1 - x0) / 250, fontproperties={"size": style.FONT_SIZE},
    )  # fmt: skip
    bar.patch.set_alpha(0.8)
    bar.set_gid(G["scale_bar"])
    ax.add_artist(bar)
    arrow = ax.annotate(
        "N", xy=(0.04, 0.96), xytext=(0.04, 0.86), xycoords="axes fraction", ha="center",
        va="center", fontweight="bold", zorder=12,
        arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.5},
    )  # fmt: skip
    arrow.set_gid(G["north"])


def draw_map_axes(ax, run: RunData, fig=None, colourbars: bool = True) -> None:
    """Every layer of the map on ``ax`` (the experiments' panels call it with
    ``colourbars=False``, one scale for the whole figure)."""
    draw_chart(ax, run)
    q = draw_current(ax, run)
    draw_truth(ax, run)
    draw_plans(ax, run)
    lc = draw_flown(ax, run)
    draw_scale_and_north(ax, run)
    (x0, y0), (x1, y1) = run.chart.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    if colourbars and fig is not None:
        fig.colorbar(q, ax=ax, shrink=0.9, pad=0.01, label="true current at departure (m/s)")
        fig.colorbar(lc, ax=ax, orientation="horizontal", shrink=0.6, pad=0.01, aspect=40,
                     label="flown path: speed over ground (m/s)")  # fmt: skip


def draw_map(run: RunData):
    """The run's map as a matplotlib Figure (Agg canvas, no pyplot)."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    with mpl.rc_context(style.MAP_RC):
        (x0, y0), (x1, y1) = run.chart.bounds
        aspect = (y1 - y0) / (x1 - x0)
        fig = Figure(figsize=(8.0, 2.3 + 6.6 * aspect), layout="constrained")
        ax = fig.subplots()
        draw_map_axes(ax, run, fig)
        m = run.metrics
        reached = "reached the goal" if m["reached_goal"] else f"failed: {m['failure']}"
        exp = m["expected_time_s"]
        ax.set_title(
            f"{run.label}: {reached}\nexecuted {m['execution_time_s']:.1f} s"
            + (f" (expected {exp:.1f} s)" if exp is not None else "")
            + f", {style.count_text(m['replans'], 're-plan')}"
            + f", {style.count_text(m['emergency_maneuvers'], 'emergency manoeuvre')}"
        )
        fig.legend(loc="outside lower center", ncols=2, frameon=False)
    return fig
