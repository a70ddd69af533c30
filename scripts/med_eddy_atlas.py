"""Our eddy tracks over the 91 days of 2005 against the real atlas (``network_med.nc``).

The atlas (pyEddyTracker's network of the Mediterranean DT product) holds, for 1 April -
30 June 2005, 675 observations on 26 segments, nearly all in the Levantine basin (24-35 E,
32-35.5 N; the few elsewhere are left out). Over that box this script runs our chain
(:mod:`planner.tracking.eddies`: Okubo-Weiss cores on the geostrophy of each daily map,
the Lamb-Oseen fit, the PMHT/Kalman vortex tracker) on the tangent plane about
(24 E, 31.5 N), and matches each atlas observation to the nearest of our confirmed tracks
updated that day within the atlas eddy's effective radius. It reports:

* matched share of the atlas observations;
* centre distance [km] (median, p90);
* radius: our speed radius (1.1209 δ, where a Lamb-Oseen vortex's speed peaks) vs the
  atlas ``speed_radius`` (median relative error);
* amplitude: |ADT at our centre - mean ADT on our speed-radius circle| vs the atlas
  ``amplitude`` (median relative error; the atlas measures to the outermost closed contour,
  so ours is expected lower);
* track continuity: of the consecutive-day pairs of an atlas segment that are both matched,
  the share matched to the same one of our tracks.

and writes ``docs/med_eddy_atlas.png`` (atlas vs our centres on the mean ADT) and one JSON
object on stdout.

    python scripts/med_eddy_atlas.py [--spacing-m 10000] [--figure docs/med_eddy_atlas.png]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "models" / "currents" / "med_2005"
ORIGIN_LONLAT = (24.0, 31.5)
BOX_M = ((0.0, 0.0), (1_050e3, 480e3))
SPEED_RADIUS_PER_DELTA = 1.1209


def atlas_2005(maps) -> dict:
    """The atlas observations of the maps' days, on our tangent plane."""
    import xarray as xr

    from planner.currents.altimetry import lonlat_to_tangent_plane

    with xr.open_dataset(DATA / "network_med.nc") as ds:
        t = ds.time.values
        keep = (t >= maps.dates[0]) & (t <= maps.dates[-1])
        lonlat = np.stack((ds.longitude.values[keep], ds.latitude.values[keep]), -1)
        day = ((t[keep] - maps.dates[0]) / np.timedelta64(1, "D")).astype(int)
        out = {
            "day": day,
            "xy": lonlat_to_tangent_plane(lonlat, ORIGIN_LONLAT),
            "segment": ds.segment.values[keep].astype(int),
            "speed_radius_m": ds.speed_radius.values[keep].astype(float),
            "effective_radius_m": ds.effective_radius.values[keep].astype(float),
            "amplitude_m": ds.amplitude.values[keep].astype(float),
        }
    # Only the observations inside the box our tracker covers (a few lie elsewhere in the Med).
    (x0, y0), (x1, y1) = BOX_M
    inside = (out["xy"][:, 0] >= x0) & (out["xy"][:, 0] <= x1)
    inside &= (out["xy"][:, 1] >= y0) & (out["xy"][:, 1] <= y1)
    return {k: v[inside] for k, v in out.items()}


def our_tracks(maps) -> list[list[tuple[int, np.ndarray, float]]]:
    """Per day: (track id, state [x, y, vx, vy, Γ, δ], amplitude [m]) of confirmed tracks."""
    from planner.tracking.eddies import EddyTracker

    tracker = EddyTracker()
    out = []
    for k in range(maps.t_s.size):
        tracker.add_map(maps.t_s[k], maps.x_m, maps.y_m, maps.u[k], maps.v[k])
        day = []
        for tr in tracker.tracker.tracks:
            if tr.confirmed and tr.misses == 0:
                day.append((tr.id, np.asarray(tr.x), _amplitude(maps, k, tr.x)))
        out.append(day)
    return out


def _amplitude(maps, k: int, state: np.ndarray) -> float:
    """|ADT(centre) - mean ADT on the circle of the speed radius| of map ``k`` [m]."""
    from scipy.interpolate import RegularGridInterpolator

    f = RegularGridInterpolator((maps.y_m, maps.x_m), maps.adt[k], bounds_error=False)
    r = SPEED_RADIUS_PER_DELTA * state[5]
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack((state[1] + r * np.sin(ang), state[0] + r * np.cos(ang)), -1)
    return float(abs(f([[state[1], state[0]]])[0] - np.nanmean(f(ring))))


def compare(atlas: dict, ours) -> tuple[dict, np.ndarray]:
    """The table's numbers, and per atlas observation the matched track id (-1: none)."""
    n = atlas["day"].size
    match_id = np.full(n, -1)
    dist, rad_err, amp_err, our_xy = [], [], [], np.full((n, 2), np.nan)
    for i in range(n):
        day = ours[atlas["day"][i]]
        if not day:
            continue
        d = [np.hypot(*(s[:2] - atlas["xy"][i])) for _, s, _ in day]
        j = int(np.argmin(d))
        if d[j] > atlas["effective_radius_m"][i]:
            continue
        tid, s, amp = day[j]
        match_id[i], our_xy[i] = tid, s[:2]
        dist.append(d[j])
        rad_err.append(SPEED_RADIUS_PER_DELTA * s[5] / atlas["speed_radius_m"][i] - 1.0)
        amp_err.append(amp / atlas["amplitude_m"][i] - 1.0)
    pairs = same = 0
    order = np.lexsort((atlas["day"], atlas["segment"]))
    for a, b in zip(order[:-1], order[1:], strict=True):
        if atlas["segment"][a] != atlas["segment"][b] or atlas["day"][b] != atlas["day"][a] + 1:
            continue
        if match_id[a] >= 0 and match_id[b] >= 0:
            pairs += 1
            same += int(match_id[a] == match_id[b])
    dist = np.asarray(dist)
    table = {
        "atlas_observations": int(n),
        "atlas_segments": int(np.unique(atlas["segment"]).size),
        "matched_share": float(np.mean(match_id >= 0)),
        "centre_error_km_median": float(np.median(dist) / 1e3) if dist.size else None,
        "centre_error_km_p90": float(np.percentile(dist, 90) / 1e3) if dist.size else None,
        "speed_radius_rel_error_median": float(np.median(rad_err)) if rad_err else None,
        "amplitude_rel_error_median": float(np.median(amp_err)) if amp_err else None,
        "continuity_share": same / pairs if pairs else None,
        "consecutive_matched_pairs": pairs,
        "our_tracks_per_day_mean": float(np.mean([len(d) for d in ours])),
    }
    return table, our_xy


def draw(maps, atlas: dict, our_xy: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    km = 1e-3
    fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
    mesh = ax.pcolormesh(maps.x_m * km, maps.y_m * km, np.nanmean(maps.adt, axis=0),
                         cmap="RdBu_r", shading="auto")  # fmt: skip
    fig.colorbar(mesh, ax=ax, label="mean ADT, Apr-Jun 2005 [m]")
    ax.scatter(*(atlas["xy"].T * km), s=6, c="k", label="atlas (network_med.nc) centres")
    ok = np.isfinite(our_xy[:, 0])
    ax.scatter(*(our_xy[ok].T * km), s=6, c="gold", label="our matched track centres")
    for a, b in zip(atlas["xy"][ok] * km, our_xy[ok] * km, strict=True):
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", c="gold", lw=0.5)
    ax.set_xlabel("x east of 24 E [km]")
    ax.set_ylabel("y north of 31.5 N [km]")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("Levantine eddies, 1 Apr - 30 Jun 2005: our tracks vs the atlas")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from planner.currents.gridded import load_altimetry_maps

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing-m", type=float, default=10_000.0)
    ap.add_argument("--figure", type=Path, default=ROOT / "docs" / "med_eddy_atlas.png")
    args = ap.parse_args(argv)
    maps = load_altimetry_maps(
        DATA / "dt_med_allsat_phy_l4_2005T2.nc", ORIGIN_LONLAT, BOX_M[0], BOX_M[1],
        args.spacing_m,
    )  # fmt: skip
    atlas = atlas_2005(maps)
    table, our_xy = compare(atlas, our_tracks(maps))
    draw(maps, atlas, our_xy, args.figure)
    print(json.dumps(table, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
