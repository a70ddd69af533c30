"""The run's timeline (``timeline.png``): four panels over the mission's simulated time [s].

1. speed over ground |V_g| [m/s] of the flown rows, beside the commanded water speed;
2. the clearance to the nearest true obstacle surface [m] (centre distance - radius) against
   the threat threshold ``mission.safety_distance_m`` (2 m by default), emergency manoeuvres
   marked;
3. each plan's expected travel time (Algorithm 1 on its forecast) against the time it really
   had left (arrival time - plan time) [s]: where the forecast was right the two agree;
4. the planning CPU of each plan [s], one bar per plan.

Every plan's time is a vertical line across the panels, numbered as on the map.
"""

from __future__ import annotations

import numpy as np

from auvsim.figures import style
from auvsim.figures.data import RunData

__all__ = ["draw_timeline"]

G = style.GIDS
#: Top of the clearance axis [m]: the panel is about the approach to the 2 m threshold.
CLEARANCE_AXIS_M = 60.0


def _speed_panel(ax, run: RunData) -> None:
    t = run.traj["t_s"]
    (ln,) = ax.plot(t, run.speed_over_ground, lw=1.2, color="C0", label="speed over ground")
    ln.set_gid(G["sog"])
    ax.axhline(float(run.cfg.scenario.speed_mps), color="0.4", ls="--", lw=0.9,
               label="water speed (commanded)")  # fmt: skip
    ax.set_ylabel("speed over\nground (m/s)")
    ax.legend(loc="best", ncols=2, framealpha=0.85)


def _clearance_panel(ax, run: RunData) -> None:
    threshold = float(run.cfg.mission.safety_distance_m)
    t = run.traj["t_s"]
    d = run.obstacle_clearance()
    if np.isfinite(d).any():
        (ln,) = ax.plot(t, d, lw=1.2, color=style.TRUTH, label="nearest obstacle")
        ln.set_gid(G["clearance"])
        # Linear near the threshold, where the figure matters; far clearances leave the axis.
        top = CLEARANCE_AXIS_M if float(np.nanmax(d)) > CLEARANCE_AXIS_M else None
        ax.set_ylim(bottom=min(0.0, float(np.nanmin(d))) - 1.0, top=top)

    else:
        ax.text(0.5, 0.5, "no moving obstacles", transform=ax.transAxes, ha="center",
                va="center", color="0.4")  # fmt: skip
    line = ax.axhline(threshold, color="k", ls="--", lw=1.0,
                      label=f"threat threshold {threshold:g} m")  # fmt: skip
    line.set_gid(G["threshold"])
    for i, e in enumerate(run.emergencies):
        ax.axvline(e["t_s"], color=style.TRUTH, lw=2.0, alpha=0.5,
                   label="emergency manoeuvre" if i == 0 else None)  # fmt: skip
    cut = np.isfinite(d).any() and float(np.nanmax(d)) > CLEARANCE_AXIS_M
    ax.set_ylabel(
        "clearance to\nobstacle (m)" + (f"\n(axis to {CLEARANCE_AXIS_M:g} m)" if cut else "")
    )
    ax.legend(loc="best", ncols=3, framealpha=0.85)


def _expected_panel(ax, run: RunData) -> None:
    """Expected travel time of each plan vs the time left from its start to the arrival."""
    t_plan = np.array([p["t_s"] for p in run.plans], float)
    exp = np.array([np.nan if p["expected_time_s"] is None else p["expected_time_s"]
                    for p in run.plans], float)  # fmt: skip
    left = run.arrival_s - t_plan if run.metrics["reached_goal"] else np.full_like(t_plan, np.nan)
    colours = [style.plan_colour(int(p["index"])) for p in run.plans]
    e = ax.scatter(t_plan, exp, s=70, c=colours, marker="o", edgecolors="k", zorder=3,
                   label="plan's expected time")  # fmt: skip
    e.set_gid(G["expected"])
    (ln,) = ax.plot(t_plan, left, "x", ms=8, mew=2.0, color="k", zorder=4,
                    label="time really left (arrival - plan time)")  # fmt: skip
    ln.set_gid(G["time_left"])
    ax.set_ylabel("time to the\ngoal (s)")
    ax.margins(y=0.25)
    ax.legend(loc="best", framealpha=0.85)


def _cpu_panel(ax, run: RunData, width_s: float) -> None:
    t_plan = np.array([p["t_s"] for p in run.plans], float)
    cpu = np.array([p["cpu_s"] for p in run.plans], float)
    colours = [style.plan_colour(int(p["index"])) for p in run.plans]
    bars = ax.bar(t_plan, cpu, width=width_s, color=colours, edgecolor="k", lw=0.5)
    for b in bars:
        b.set_gid(G["cpu"])
    for x, c in zip(t_plan, cpu, strict=True):
        ax.annotate(f"{c:.2f}", (x, c), xytext=(0, 2), textcoords="offset points",
                    ha="center", fontsize=style.FONT_SIZE - 2)  # fmt: skip
    ax.set_ylim(0, max(float(cpu.max()) if cpu.size else 0.0, 1e-3) * 1.3)
    ax.set_ylabel("planning\nCPU (s)")
    ax.set_xlabel("mission time (s)")


def draw_timeline(run: RunData):
    """The run's timeline as a matplotlib Figure (Agg canvas, no pyplot)."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    with mpl.rc_context(style.MAP_RC):
        # A fixed layout (the panels' labels have known sizes): constrained layout measured
        # every tick label again and cost about 0.5 s of CPU here.
        fig = Figure(figsize=(8.0, 7.5))
        fig.subplots_adjust(left=0.12, right=0.98, top=0.92, bottom=0.07, hspace=0.12)
        axes = fig.subplots(4, 1, sharex=True, height_ratios=(1.0, 1.2, 1.0, 0.8))
        end = max(run.arrival_s, float(run.traj["t_s"][-1]) if len(run.traj["t_s"]) else 0.0)
        _speed_panel(axes[0], run)
        _clearance_panel(axes[1], run)
        _expected_panel(axes[2], run)
        _cpu_panel(axes[3], run, width_s=max(end, 1.0) / 80.0)
        for ax in axes:
            ax.grid(alpha=0.3)
            for p in run.plans:
                ax.axvline(p["t_s"], color=style.plan_colour(int(p["index"])), lw=0.8,
                           alpha=0.8, zorder=0)  # fmt: skip
        top = axes[0]
        for p in run.plans:
            top.annotate(str(int(p["index"]) + 1), (p["t_s"], 1.0),
                         xycoords=("data", "axes fraction"), xytext=(0, 2),
                         textcoords="offset points", ha="center", va="bottom",
                         fontsize=style.FONT_SIZE - 1, color=style.plan_colour(int(p["index"])),
                         fontweight="bold")  # fmt: skip
        axes[-1].set_xlim(-0.01 * end, 1.01 * end)
        fig.suptitle(f"{run.label}: timeline (plans numbered as on the map)")
    return fig
