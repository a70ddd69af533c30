"""Trace one boat's IMM track against the truth on ``manoeuvring_obstacles`` (issue 24).

Every ``--every`` seconds, prints the truth's turn rate beside the nearest confirmed IMM
track's CT-mode probability, each mode's turn rate, and the track's position and velocity
errors with its own velocity standard deviation and its 4-state NEES. This is how the
overconfident long turns behind the turn-rate noise calibration were found (README, "the
turn-rate noise is calibrated").

    python scripts/trace_imm_track.py SEED BOAT T_END [--every 10] [--turn-rate-q Q]

e.g. ``python scripts/trace_imm_track.py 3 1 1500 --turn-rate-q 1e-4``: world 3, boat 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seed", type=int)
    ap.add_argument("boat", type=int)
    ap.add_argument("t_end", type=float)
    ap.add_argument("--every", type=float, default=10.0)
    ap.add_argument("--turn-rate-q", type=float, default=None, help="tracker.imm_turn_rate_q")
    args = ap.parse_args()

    import bench_imm_prediction as bench

    from auvsim.config.schema import compose
    from auvsim.onboard.sensors import Sonar, SonarSettings
    from auvsim.world.truth import RandomStreams, TruthWorld

    overrides = ["scenario=manoeuvring_obstacles", f"seed={args.seed}"]
    if args.turn_rate_q is not None:
        overrides.append(f"tracker.imm_turn_rate_q={args.turn_rate_q}")
    cfg = compose(overrides)
    world = TruthWorld.generate(cfg.scenario, args.seed)
    n_boats = world.obstacle_states(0.0).shape[0]
    if not 0 <= args.boat < n_boats:
        sys.exit(f"error: boat must be in 0..{n_boats - 1}; got {args.boat}")
    son = cfg.scenario.sensors.sonar
    keys = ("range_m", "p_detect", "sigma_m", "clutter_rate")
    settings = SonarSettings(**{k: float(son[k]) for k in keys})
    sonar = Sonar(settings, RandomStreams(args.seed).generator("sonar"))
    centre = np.asarray(cfg.scenario.region, float) / 2.0
    tracker = bench._trackers(cfg, settings.clutter_density)["imm"]
    k = args.boat
    for t in np.arange(bench.SCAN_S, args.t_end + 1e-9, bench.SCAN_S):
        tracker.step(float(t), sonar.scan(centre, 0.0, world.obstacle_states(float(t))[:, :2]))
        if abs(t / args.every - round(t / args.every)) > 1e-9:
            continue
        now, before = world.obstacle_states(float(t)), world.obstacle_states(float(t) - 1.0)
        turn = np.angle(np.exp(1j * (np.arctan2(now[k, 3], now[k, 2]) -
                                     np.arctan2(before[k, 3], before[k, 2]))))  # fmt: skip
        tracks = [tr for tr in tracker.tracks if tr.modes is not None]
        if not tracks:
            print(f"{t:7.0f} s  truth rate {turn:+.4f} rad/s | no confirmed track")
            continue
        tr = min(tracks, key=lambda tr: float(np.hypot(*(tr.position - now[k, :2]))))
        e = now[k] - tr.x
        print(
            f"{t:7.0f} s  truth rate {turn:+.4f} rad/s | track {tr.id} P(CT) "
            f"{tr.modes.probabilities[1]:.2f}  CT rate {tr.modes.x[1, 4]:+.4f} "
            f"(sd {np.sqrt(tr.modes.P[1, 4, 4]):.4f}) | position error {np.hypot(*e[:2]):.2f} m"
            f"  velocity error {np.hypot(*e[2:]):.4f} m/s (sd {np.sqrt(tr.P[2, 2]):.4f})  "
            f"NEES {e @ np.linalg.solve(tr.P, e):.1f}"
        )


if __name__ == "__main__":
    main()
