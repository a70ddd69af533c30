"""Figures and a table for a finished ``experiment=med_eddies`` sweep (issue 27).

From the sweep's per-run records (``results/*.json``) this writes into ``--out``:

* ``med_eddies.md``: per speed and route, the paired savings of the executed time (FCP vs SCP,
  FCP vs OCIP, oracle vs SCP, FCP vs SCP in energy; mean over departures with the 95 %
  Student-t interval, :func:`auvsim.experiment.stats.paired_difference`), FCP's
  ``|expected/flown - 1|`` (median, share within 5 %), the range of the drift per crossing,
  and how many missions of each arm reached the goal (the savings pair only the departures
  where both arms arrived: a timed-out mission has no finishing time);
* ``saving_vs_drift.png``: FCP's saving against SCP for each departure against its drift per
  crossing in eddy radii (``displacement_delta``, the axis of ``experiment=sensitivity``'s
  ``saving_vs_displacement.png``), one colour per speed, one marker per route;
* ``paths_<speed>.png``: the departure nearest the median FCP-vs-SCP saving on route 0, its
  four arms flown again (the missions are deterministic: the same tracks as in the sweep)
  and drawn on the ADT of the departure day with its geostrophic current.

    python scripts/med_eddies_figures.py SWEEP_DIR [--out docs/results/med_eddies]

One JSON object on stdout: the table's numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ARMS = ("ocip", "scp", "fcp", "oracle")
COMPARISONS = (
    ("fcp", "scp", "execution_time_s"),
    ("fcp", "ocip", "execution_time_s"),
    ("oracle", "scp", "execution_time_s"),
    ("fcp", "scp", "energy_j"),
)


def load_records(sweep: Path) -> dict:
    """{(speed, route): {seed: {arm: metrics}}} of the runs that finished."""
    table: dict = defaultdict(lambda: defaultdict(dict))
    for f in sorted((sweep / "results").glob("*.json")):
        rec = json.loads(f.read_text())
        if rec.get("status") != "ok":
            continue
        grid = dict(rec["grid"])
        key = (float(grid["scenario.speed_mps"]), int(grid.get("scenario.long_range.route", 0)))
        table[key][int(rec["seed"])][rec["arm"]] = rec["metrics"]
    return table


def summarise(table: dict) -> dict:
    from auvsim.experiment.stats import paired_difference

    out = {}
    for (speed, route), worlds in sorted(table.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        full = {s: arms for s, arms in worlds.items() if all(a in arms for a in ARMS)}
        row: dict = {"speed_mps": speed, "route": route, "departures": len(full)}
        row["missions"] = sum(len(arms) for arms in worlds.values())
        # Arrivals per arm: a mission that timed out or left the region has no finishing
        # time, so the paired savings below are over the departures where both arms arrived
        # (the count beside each), and the non-arrivals are reported as such.
        row["reached_goal"] = {
            arm: [sum(bool(full[s][arm]["reached_goal"]) for s in full), len(full)] for arm in ARMS
        }
        for treat, ref, metric in COMPARISONS:
            both = [s for s in sorted(full) if _arrived(full[s], treat, ref)]
            key = f"{treat}_vs_{ref}_{metric}"
            row[key + "_n"] = len(both)
            if len(both) < 2:
                row[key] = None
                continue
            d = paired_difference([full[s][ref][metric] for s in both],
                                  [full[s][treat][metric] for s in both])  # fmt: skip
            row[key] = [round(d.saving_pct, 2), round(d.saving_lo_pct, 2),
                        round(d.saving_hi_pct, 2)]  # fmt: skip
        arrived = [s for s in sorted(full) if _arrived(full[s], "fcp")]
        err = np.array(
            [full[s]["fcp"]["expected_time_s"] / full[s]["fcp"]["execution_time_s"] - 1.0
             for s in arrived]
        )  # fmt: skip
        row["fcp_expected_error_median_pct"] = (
            round(100 * float(np.median(np.abs(err))), 2) if err.size else None
        )
        row["fcp_expected_within_5pct"] = [int((np.abs(err) <= 0.05).sum()), int(err.size)]
        drift = np.array([full[s]["fcp"]["displacement_delta"] for s in sorted(full)], float)
        row["drift_per_crossing"] = [round(float(np.nanmin(drift)), 2),
                                     round(float(np.nanmax(drift)), 2)]  # fmt: skip
        days = np.array([full[s]["fcp"]["execution_time_s"] for s in arrived]) / 86400.0
        row["fcp_days"] = [round(float(days.min()), 2), round(float(days.max()), 2)]
        out[f"{speed:g} m/s, route {route}"] = row
    return out


def _arrived(arms: dict, *names: str) -> bool:
    return all(bool(arms[n]["reached_goal"]) for n in names)


def write_table(rows: dict, path: Path) -> None:
    def ci(r, key):
        v, n = r[key], r[key + "_n"]
        if v is None:
            return f"- (n = {n})"
        text = f"{v[0]:+.1f} % [{v[1]:+.1f}, {v[2]:+.1f}]"
        return text if n == r["departures"] else f"{text} (n = {n})"

    lines = [
        "| speed, route | departures | arrived: ocip / scp / fcp / oracle | FCP vs SCP "
        "| FCP vs OCIP | oracle vs SCP | FCP vs SCP, energy "
        "| FCP \\|expected/flown - 1\\|: median, within 5 % | drift per crossing (δ) "
        "| days (FCP) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, r in rows.items():
        w = r["fcp_expected_within_5pct"]
        drift, days = r["drift_per_crossing"], r["fcp_days"]
        arrived = " / ".join(str(r["reached_goal"][a][0]) for a in ARMS)
        median = r["fcp_expected_error_median_pct"]
        lines.append(
            f"| {name} | {r['departures']} | {arrived} | "
            f"{ci(r, 'fcp_vs_scp_execution_time_s')} | {ci(r, 'fcp_vs_ocip_execution_time_s')} | "
            f"{ci(r, 'oracle_vs_scp_execution_time_s')} | {ci(r, 'fcp_vs_scp_energy_j')} | "
            f"{median if median is None else f'{median:.1f}'} %, {w[0]}/{w[1]} | "
            f"{drift[0]:.2f}-{drift[1]:.2f} | {days[0]:.2f}-{days[1]:.2f} |"
        )
    lines.append("")
    lines.append("Savings: paired over departures (reference - treatment) / reference mean, "
                 "95 % Student-t; positive = the treatment is faster; over the departures "
                 "where both arms reached the goal (n given when that is not all of them). "
                 "A mission that does not arrive timed out (8 days) or was pushed off the "
                 "region by a current stronger than the vehicle.")  # fmt: skip
    path.write_text("\n".join(lines) + "\n")


def draw_saving_vs_drift(table: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    colours = {1.0: "tab:blue", 0.4: "tab:orange"}
    markers = {0: "o", 1: "^"}
    for (speed, route), worlds in sorted(table.items()):
        xs, ys = [], []
        for arms in worlds.values():
            if "fcp" in arms and "scp" in arms and _arrived(arms, "fcp", "scp"):
                xs.append(arms["fcp"]["displacement_delta"])
                scp = arms["scp"]["execution_time_s"]
                ys.append(100.0 * (scp - arms["fcp"]["execution_time_s"]) / scp)
        style = {"color": colours.get(speed, "k"), "marker": markers.get(route, "s")}
        ax.scatter(xs, ys, s=18, alpha=0.7, label=f"{speed:g} m/s, route {route}", **style)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("drift of the tracked eddies during one crossing [eddy radii δ]")
    ax.set_ylabel("FCP saving vs SCP, executed time [%]")
    ax.set_title("Real eddies on the sensitivity axis: each point one departure")
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _save(fig, path: Path) -> None:
    from auvsim.mission.write_faults import writing

    tmp = path.with_name(path.name + ".tmp")
    with writing(path, tmp):
        fig.savefig(tmp, format="png")
        tmp.replace(path)


def draw_paths(table: dict, speed: float, path: Path) -> dict:
    """The four arms of the median departure (route 0) on its departure day's ADT."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from auvsim.config.schema import compose
    from auvsim.mission.long_range import build_med_world, run_long_range

    worlds = {s: a for s, a in table[(speed, 0)].items()
              if all(x in a for x in ARMS) and _arrived(a, "fcp", "scp")}  # fmt: skip
    saving = {s: (a["scp"]["execution_time_s"] - a["fcp"]["execution_time_s"])
              / a["scp"]["execution_time_s"] for s, a in worlds.items()}  # fmt: skip
    median = float(np.median(list(saving.values())))
    seed = min(saving, key=lambda s: (abs(saving[s] - median), s))
    fig, ax = plt.subplots(figsize=(8.5, 6), dpi=110)
    colours = {"ocip": "0.5", "scp": "tab:green", "fcp": "k", "oracle": "tab:purple"}
    flown = {}
    world = None
    for arm in ARMS:
        over = ["scenario=med_eddies", f"seed={seed}", f"scenario.speed_mps={speed}",
                "scenario.long_range.route=0"]  # fmt: skip
        over += (
            ["planner=fcp", "planner.forecast=oracle"] if arm == "oracle" else [f"planner={arm}"]
        )
        cfg = compose(over)
        world = world or build_med_world(cfg)
        m = run_long_range(cfg, world)
        flown[arm] = float(m["execution_time_s"])
        xy = np.asarray(m["_flight"].xy) / 1e3
        days = m["execution_time_s"] / 86400
        label = (
            f"{arm}: {days:.2f} days"
            if m["reached_goal"]
            else (f"{arm}: not arrived after {days:.2f} days ({str(m['failure']).split(':')[0]})")
        )
        ax.plot(xy[:, 0], xy[:, 1], color=colours[arm], lw=1.6, label=label)
    maps, k = world.maps, world.local(world.departure_day)
    mesh = ax.pcolormesh(maps.x_m / 1e3, maps.y_m / 1e3, maps.adt[k], cmap="RdBu_r",
                         shading="auto", zorder=0)  # fmt: skip
    fig.colorbar(mesh, ax=ax, label="ADT of the departure day [m]")
    ax.quiver(maps.x_m[::2] / 1e3, maps.y_m[::2] / 1e3, maps.u[k][::2, ::2], maps.v[k][::2, ::2],
              scale=8.0, width=0.002, color="0.25", zorder=1)  # fmt: skip
    w, h = world.region
    ax.plot([0, w / 1e3, w / 1e3, 0, 0], [0, 0, h / 1e3, h / 1e3, 0], "k--", lw=0.8)
    ax.plot(*(world.start_xy / 1e3), "go", ms=7)
    ax.plot(*(world.goal_xy / 1e3), "r*", ms=11)
    date = str(maps.dates[k])[:10]
    ax.set_title(f"{speed:g} m/s, departing {date} (seed {seed}: the median FCP-vs-SCP saving)")
    ax.set_xlabel("x east [km]")
    ax.set_ylabel("y north [km]")
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return {"seed": int(seed), "date": date, "execution_time_s": flown}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "med_eddies")
    args = ap.parse_args()
    if not (args.sweep / "results").is_dir():
        print(f"error: {args.sweep} has no results/ (not a sweep directory)", file=sys.stderr)
        return 2
    table = load_records(args.sweep)
    if not table:
        print(f"error: {args.sweep}/results holds no finished run", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    rows = summarise(table)
    write_table(rows, args.out / "med_eddies.md")
    draw_saving_vs_drift(table, args.out / "saving_vs_drift.png")
    maps = {}
    for speed in sorted({k[0] for k in table}, reverse=True):
        if (speed, 0) in table:
            maps[f"{speed:g}"] = draw_paths(table, speed, args.out / f"paths_{speed:g}.png")
    print(json.dumps({"rows": rows, "path_maps": maps}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
