"""The long-range hull mode against the full MuJoCo hull on 10 km legs through real altimetry.

Four legs in the `med_eddies` region (the Algerian basin, 2005-04-10 maps): two directions at
the TH-B050R's cruise speed (1 m/s) and two at the glider-like 0.4 m/s. Each leg is flown by
the full hull (:func:`auvsim.vehicle.fly_path`, 100 Hz physics) and by the crab model
(:func:`auvsim.vehicle.long_range.fly_path_long_range`, 30 s steps); the JSON holds the
largest along- and cross-track differences (m and % of the leg), times, energies and the wall
time of each model. The full hull through a gridded field costs about 1.5 ms per control
step here (the Taylor expansion of the field, 7 evaluations per 0.1 s): a 10 km leg at
1 m/s takes minutes; the crab model, a fraction of a second.

``--mission`` times whole missions instead (issue 27's "one 2-day mission <= 60 s warm"):
``python -m auvsim.run scenario=med_eddies seed=24 planner=fcp``'s mission in this process,
first (the 91 maps read and resampled, the eddies of each map detected, numba's kernels
loaded), then warm: the same departure again and the next day's (seed 25: one more map to
detect), each with its planning CPU.

Usage: ``python benchmarks/bench_long_range.py [--speeds 1.0 0.4] [--mission]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

ORIGIN_LONLAT = (4.0, 37.3)
LEGS = (((20e3, 20e3), (30e3, 20e3)), ((100e3, 80e3), (107.07e3, 87.07e3)))


def _cpu_probe() -> float:
    """Wall seconds of a fixed pure-Python loop (about 0.5 s when the machine is quiet)."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return time.perf_counter() - t0


def main() -> None:
    from auvsim.resources import models_dir
    from auvsim.vehicle.long_range import compare_with_full_hull, fly_path_long_range
    from planner.currents.gridded import load_altimetry_maps

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[1.0, 0.4])
    ap.add_argument("--mission", action="store_true", help="time whole med_eddies missions")
    args = ap.parse_args()
    probe0 = _cpu_probe()
    if args.mission:
        out = _missions()
        out["cpu_probe_s"] = [probe0, _cpu_probe()]
        print(json.dumps(out, indent=1))
        return
    maps = load_altimetry_maps(
        models_dir() / "currents" / "med_2005" / "dt_med_allsat_phy_l4_2005T2.nc",
        ORIGIN_LONLAT, (-20e3, -20e3), (240e3, 180e3), 5000.0, start_time="2005-04-10",
    )  # fmt: skip
    current = maps.current()
    out: dict = {"legs": []}
    for speed in args.speeds:
        for a, b in LEGS:
            path = np.linspace(a, b, 101)
            t0 = time.perf_counter()
            row = compare_with_full_hull(path, current, speed)
            both = time.perf_counter() - t0
            t0 = time.perf_counter()
            fly_path_long_range(path, current, speed_mps=speed)
            row["wall_long_range_s"] = time.perf_counter() - t0
            row["wall_full_s"] = both - row["wall_long_range_s"]
            row["speed_mps"] = speed
            out["legs"].append(row)
    out["worst_pct"] = max(
        max(r["along_track_max_pct"], r["cross_track_max_pct"]) for r in out["legs"]
    )
    out["cpu_probe_s"] = [probe0, _cpu_probe()]
    print(json.dumps(out, indent=1))


def _missions() -> dict:
    from auvsim.mission.long_range_outputs import run_from_overrides

    out = {}
    for key, seed in (("first", 24), ("warm_same_departure", 24), ("warm_next_departure", 25)):
        t0 = time.perf_counter()
        m = run_from_overrides(["scenario=med_eddies", f"seed={seed}", "planner=fcp"])
        out[f"mission_{key}_s"] = round(time.perf_counter() - t0, 2)
        out[f"mission_{key}_planning_cpu_s"] = round(m["planning_cpu_s"], 2)
        out[f"mission_{key}_sim_days"] = round(m["sim_time_s"] / 86400.0, 2)
    return out


if __name__ == "__main__":
    main()
