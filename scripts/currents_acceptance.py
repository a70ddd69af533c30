"""The figures of issue 11's acceptance, printed as one JSON object.

* ``uniform``: FCP in uniform currents (the whole sensing chain) against the Zermelo closed
  form (``planner.optimal.zermelo_uniform_time``);
* ``tidal``: tidal stream + vortices, seeds 0-9, FCP / SCP / OCIP: expected and flown times;
* ``luxi``: seeds 0-9, FCP with re-sensing for the unexplored water: expected / flown - 1.

    python scripts/currents_acceptance.py [--parts uniform,tidal,luxi] [--seeds 10]

Each mission is a default run (``mission.record=false``); about 5-15 s of CPU each.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from auvsim.mission.runner import run_from_overrides

UNIFORM = [(0.3, 0.1), (-0.45, 0.2), (0.0, -0.5), (0.35, 0.35)]


def zermelo_time(c, d, speed: float = 1.0) -> float:
    c, d = np.asarray(c, float), np.asarray(d, float)
    cd, c2, d2 = c @ d, c @ c, d @ d
    return float((-cd + math.sqrt(cd * cd + (speed**2 - c2) * d2)) / (speed**2 - c2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="uniform,tidal,luxi")
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    parts = args.parts.split(",")
    out: dict = {}
    if "uniform" in parts:
        rows = []
        for c in UNIFORM:
            m = run_from_overrides(
                ["scenario=open_water", "planner=fcp", "scenario.current.kind=uniform",
                 f"scenario.current.velocity=[{c[0]},{c[1]}]"]
            )  # fmt: skip
            closed = zermelo_time(c, (400.0, 350.0))
            rows.append(
                {
                    "current": c,
                    "closed_form_s": closed,
                    "expected_s": m["expected_time_s"],
                    "flown_s": m["execution_time_s"],
                    "expected_over_closed": m["expected_time_s"] / closed,
                    "flown_over_closed": m["execution_time_s"] / closed,
                }
            )
        out["uniform"] = rows
    if "tidal" in parts:
        rows = []
        for seed in range(args.seeds):
            row = {"seed": seed}
            for p in ("fcp", "scp", "ocip"):
                m = run_from_overrides(["scenario=tidal_vortices", f"planner={p}", f"seed={seed}"])
                row[p] = {"expected_s": m["expected_time_s"], "flown_s": m["execution_time_s"]}
            rows.append(row)
        f = np.array([r["fcp"]["flown_s"] for r in rows])
        out["tidal"] = {
            "runs": rows,
            "fcp_expected_over_flown_max_abs": float(
                max(abs(r["fcp"]["expected_s"] / r["fcp"]["flown_s"] - 1) for r in rows)
            ),
            "fcp_faster_than_scp": int(np.sum(f < [r["scp"]["flown_s"] for r in rows])),
            "fcp_faster_than_ocip": int(np.sum(f < [r["ocip"]["flown_s"] for r in rows])),
            "fcp_not_slower_than_ocip": int(np.sum(f <= [r["ocip"]["flown_s"] for r in rows])),
            "fcp_faster_than_both": int(
                np.sum(
                    (f < [r["scp"]["flown_s"] for r in rows])
                    & (f < [r["ocip"]["flown_s"] for r in rows])
                )
            ),
        }
    if "luxi" in parts:
        rows = []
        for seed in range(args.seeds):
            m = run_from_overrides(["scenario=luxi", "planner=fcp", f"seed={seed}"])
            rows.append(
                {
                    "seed": seed,
                    "expected_s": m["expected_time_s"],
                    "flown_s": m["execution_time_s"],
                    "ratio_minus_1": m["expected_time_s"] / m["execution_time_s"] - 1.0,
                    "replans": m["replans"],
                    "reached_goal": m["reached_goal"],
                }
            )
        out["luxi"] = {
            "runs": rows,
            "median_abs_ratio_minus_1": float(np.median([abs(r["ratio_minus_1"]) for r in rows])),
        }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
