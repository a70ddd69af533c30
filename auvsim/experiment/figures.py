"""Figures of a sweep (matplotlib's object API on the Agg canvas: no pyplot, no display).

``box`` (Fig. 12 / Fig. 15 style), ``safety_rate`` (Fig. 10), ``paths`` (Figs. 8, 9, 11,
13/14: the arms' path maps on one world, :mod:`auvsim.experiment.path_maps`), and for grid sweeps
``saving_vs_displacement`` (the saving of each comparison against the vortex drift during one
crossing, in units of the vortex radius δ, with its interval) and ``saving_heatmap`` (the saving
over the first two grid axes, significant cells marked).
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvsim.experiment.spec import ExperimentSpec, GridAxis
from auvsim.experiment.summary import per_world
from auvsim.experiment.table import grid_cell_text
from auvsim.mission.write_faults import writing

_UNITS = {"s": "s", "m": "m", "j": "J", "mps": "m/s"}


def _label(metric: str) -> tuple[str, str]:
    """``"execution_time_s"`` -> ``("execution time", "s")``."""
    head, _, tail = metric.rpartition("_")
    if head and tail in _UNITS:
        return head.replace("_", " "), _UNITS[tail]
    return metric.replace("_", " "), ""


def draw_figures(
    spec: ExperimentSpec,
    rows: Sequence[Mapping[str, Any]],
    summary: Mapping[str, Any],
    out_dir: Path,
) -> list[Path]:
    """Draw the experiment's figures into ``out_dir``; return their paths."""
    from matplotlib.figure import Figure

    paths = []
    for fs in spec.figures:
        if fs.kind == "box":
            ms = fs.metrics or spec.metrics
            fig = Figure(figsize=(max(6.0, 3.2 * len(ms) + 1.0), 4.2), layout="constrained")
            axes = fig.subplots(1, len(ms), squeeze=False)[0]
            for ax, m in zip(axes, ms, strict=True):
                vals = per_world(spec, rows, m)
                data = [v[np.isfinite(v)] for v in vals.values()]
                pos = np.arange(1, len(data) + 1)
                keep = [i for i, d in enumerate(data) if d.size]
                if keep:
                    # Whiskers to the most extreme point within 1.5 IQR, outliers as 'o' (Fig. 12).
                    ax.boxplot(
                        [data[i] for i in keep],
                        positions=pos[keep],
                        whis=1.5,
                        widths=0.5,
                        flierprops={"marker": "o", "markerfacecolor": "none"},
                    )
                paper = [spec.paper_means.get(a, {}).get(m) for a in vals]
                px = [p for p, v in zip(pos, paper, strict=True) if v is not None]
                py = [v for v in paper if v is not None]
                if py:
                    ax.plot(px, py, "rx", ms=8, mew=2, label="paper mean")
                    ax.legend(loc="best", fontsize="small")
                ax.set_xticks(pos, list(vals))
                ax.set_xlim(0.4, len(data) + 0.6)
                name, unit = _label(m)
                ax.set_title(name)
                ax.set_ylabel(f"{name} ({unit})" if unit else name)
                ax.grid(axis="y", alpha=0.3)
            fig.suptitle(textwrap.fill(fs.title or spec.title or spec.name, 70), fontsize="medium")
        elif fs.kind == "saving_vs_displacement":
            fig = _saving_vs_displacement(spec, summary, fs)
        elif fs.kind == "saving_heatmap":
            fig = _saving_heatmap(spec, summary, fs)
        elif fs.kind == "paths":  # Figs. 8, 9, 11, 13/14: the arms' maps on one world
            from auvsim.experiment.path_maps import draw_paths

            fig = draw_paths(spec, rows, fs, Path(out_dir))
            if fig is None:  # not a mission sweep: no run to fly again
                continue
        else:
            saf = summary.get("safety") or {}
            fig = Figure(figsize=(5.5, 4.0), layout="constrained")
            ax = fig.subplots()
            d = np.asarray(saf.get("distances_m", []), dtype=float)
            markers = "os^vD<>"
            for i, (arm, cur) in enumerate((saf.get("curves") or {}).items()):
                rate = np.array([np.nan if x is None else x for x in cur["rate"]], dtype=float)
                ax.plot(
                    d, 100 * rate, marker=markers[i % len(markers)], ms=4,
                    label=f"{arm} (n={cur['n']})",
                )  # fmt: skip
                paper_rates = spec.paper_safety.get(arm, {})
                if paper_rates:
                    ax.plot(
                        list(paper_rates), list(paper_rates.values()), linestyle="none",
                        marker=markers[i % len(markers)], ms=10, mfc="none", mec="red",
                        label=f"{arm}, paper (read off Fig. 10)",
                    )  # fmt: skip
            ax.set_xlabel("safety distance (m)")
            ax.set_ylabel("safety rate (%)")
            ax.set_ylim(-2, 102)
            ax.grid(alpha=0.3)
            ax.legend(loc="lower left", fontsize="small")
            ax.set_title(textwrap.fill(fs.title or "Safety rate", 60), fontsize="medium")
        p = Path(out_dir) / fs.file
        tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
        with writing(p, tmp):  # a full disk leaves the previous figure, not half a PNG
            fig.savefig(tmp, dpi=120, format=p.suffix.lstrip(".") or "png")
            os.replace(tmp, p)
        paths.append(p)
    return paths


# --------------------------------------------------------------------------------------------
# Grid sweeps
# --------------------------------------------------------------------------------------------


def crossing_geometry(scenario) -> dict[str, float]:
    """What one crossing of a scenario means for the vortices (paper Sec. 5.1 geometry).

    Args:
        scenario: the composed ``cfg.scenario`` (start, goal [m], speed_mps [m/s], current).

    Returns:
        ``crossing_s`` = |goal - start| / speed (the still-water time of the straight line, s),
        ``drift_mps`` (vortex drift speed: the generator's, or the mean of an explicit list),
        ``delta_m`` (mean vortex radius δ: the middle of ``delta_range``, or the list's mean) and
        ``displacement_delta`` = drift_mps * crossing_s / delta_m, how many radii a vortex moves
        while the vehicle crosses: the scale on which a frozen snapshot goes stale.
    """
    start = np.asarray(scenario.start, float)
    goal = np.asarray(scenario.goal, float)
    crossing_s = float(np.hypot(*(goal - start))) / float(scenario.speed_mps)
    cur = scenario.current
    if cur.vortices:
        drift = float(np.mean([math.hypot(v.vx, v.vy) for v in cur.vortices]))
        delta = float(np.mean([v.delta for v in cur.vortices]))
    else:
        drift = float(cur.random.drift_speed_mps)
        delta = float(np.mean(cur.random.delta_range))
    return {
        "crossing_s": crossing_s,
        "drift_mps": drift,
        "delta_m": delta,
        "displacement_delta": drift * crossing_s / delta,
    }


def cell_geometry(spec: ExperimentSpec) -> list[dict[str, float]]:
    """:func:`crossing_geometry` of every grid cell (composes the app config of each cell)."""
    from auvsim.config.schema import compose

    out = []
    for cell in spec.cells:
        over = [f"scenario={spec.scenario}", *spec.overrides]
        over += [GridAxis(k, ()).override(v) for k, v in cell]
        out.append(crossing_geometry(compose(over).scenario))
    return out


def _other_axes_label(values: Mapping[str, Any], skip: Sequence[str]) -> str:
    return ", ".join(
        f"{k.rsplit('.', 1)[-1]}={grid_cell_text(v)}" for k, v in values.items() if k not in skip
    )


def _saving_vs_displacement(spec: ExperimentSpec, summary: Mapping[str, Any], fs):
    from matplotlib.figure import Figure

    cells = summary.get("cells") or []
    geo = summary.get("geometry") or cell_geometry(spec)
    comps = [i for i, c in enumerate(spec.comparisons) if not fs.metrics or c.metric in fs.metrics]
    fig = Figure(figsize=(6.5, 4.5), layout="constrained")
    ax = fig.subplots()
    markers = "os^vD<>"
    for n, i in enumerate(comps):
        c = spec.comparisons[i]
        x = np.array([g["displacement_delta"] for g in geo], dtype=float)
        y = np.array([_nan(cl["comparisons"][i]["saving_pct"]) for cl in cells], dtype=float)
        lo = np.array([_nan(cl["comparisons"][i]["saving_lo_pct"]) for cl in cells], dtype=float)
        hi = np.array([_nan(cl["comparisons"][i]["saving_hi_pct"]) for cl in cells], dtype=float)
        order = np.argsort(x, kind="stable")
        ax.errorbar(
            x[order], y[order], yerr=[y[order] - lo[order], hi[order] - y[order]],
            marker=markers[n % len(markers)], ms=5, capsize=3, linestyle="none",
            label=f"{c.treatment} vs {c.reference}",
        )  # fmt: skip
        if c.paper_saving_pct is not None:
            ax.axhline(c.paper_saving_pct, color=f"C{n}", ls=":", lw=1)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("vortex drift during one crossing (units of δ)")
    ax.set_ylabel(f"saving of {spec.comparisons[comps[0]].metric} (%)" if comps else "saving (%)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    lvl = int(round(100 * spec.level))
    ax.set_title(
        textwrap.fill(fs.title or f"Saving vs drift displacement ({lvl} % intervals)", 60),
        fontsize="medium",
    )
    return fig


def _saving_heatmap(spec: ExperimentSpec, summary: Mapping[str, Any], fs):
    """One panel per combination of the grid axes beyond the first two (rows: axis 0)."""
    from matplotlib.figure import Figure

    cells = summary.get("cells") or []
    i = next(
        (k for k, c in enumerate(spec.comparisons) if not fs.metrics or c.metric in fs.metrics), 0
    )
    comp = spec.comparisons[i]
    ax0 = spec.grid[0]
    ax1 = spec.grid[1] if len(spec.grid) > 1 else GridAxis("", ("",))
    n0, n1 = len(ax0.values), len(ax1.values)
    n_panels = max(1, len(cells) // (n0 * n1))
    fig = Figure(figsize=(1.6 + 1.3 * n1 * n_panels, 1.4 + 0.8 * n0), layout="constrained")
    axes = fig.subplots(1, n_panels, squeeze=False)[0]
    saving = np.array([_nan(c["comparisons"][i]["saving_pct"]) for c in cells], dtype=float)
    finite = saving[np.isfinite(saving)]
    vmax = float(np.max(np.abs(finite))) if finite.size else 1.0
    image = None
    for p, ax in enumerate(axes):
        # Cells are ordered with axis 0 slowest: panel p holds every n_panels-th cell.
        block = [c for k, c in enumerate(cells) if k % n_panels == p]
        z = np.full((n0, n1), np.nan)
        for k, c in enumerate(block):
            z[k // n1, k % n1] = _nan(c["comparisons"][i]["saving_pct"])
            mark = "*" if c["comparisons"][i].get("significant") else ""
            if math.isfinite(z[k // n1, k % n1]):
                ax.text(k % n1, k // n1, f"{z[k // n1, k % n1]:.1f}{mark}", ha="center",
                        va="center", fontsize="small")  # fmt: skip
        image = ax.imshow(z, cmap="RdBu", vmin=-vmax, vmax=vmax, aspect="auto", origin="lower")
        ax.set_yticks(range(n0), [str(grid_cell_text(v)) for v in ax0.values])
        ax.set_xticks(range(n1), [str(grid_cell_text(v)) for v in ax1.values])
        ax.set_ylabel(ax0.key.rsplit(".", 1)[-1])
        ax.set_xlabel(ax1.key.rsplit(".", 1)[-1])
        if block and n_panels > 1:
            ax.set_title(_other_axes_label(block[0]["values"], (ax0.key, ax1.key)),
                         fontsize="small")  # fmt: skip
    if image is not None:
        fig.colorbar(image, ax=list(axes), label=f"saving of {comp.metric} (%)")
    fig.suptitle(
        textwrap.fill(
            fs.title or f"{comp.treatment} vs {comp.reference}: saving (%), * significant", 70
        ),
        fontsize="medium",
    )
    return fig


def _nan(v: Any) -> float:
    return float("nan") if v is None else float(v)
