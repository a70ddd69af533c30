"""Issue 3 benchmark: real-time factor of the full hull + hydrodynamics + guidance loop.

Prints one JSON object. All speeds are simulated seconds per wall second, measured side by
side in one run (interleaved rounds, best round reported; the machine is shared):

* ``full_loop_rtf``: VehicleSimulator.advance, physics 100 Hz, control 10 Hz, four moving
  Lamb-Oseen vortices, lawnmower path, default force hold ("interval_mean").
* ``full_loop_per_step_rtf``: the same with forces evaluated in Python every physics step.
* ``bare_step_rtf``: ``mujoco.mj_step(m, d)`` in a Python loop, same model, same dt.
* ``bare_nstep_rtf``: ``mujoco.mj_step(m, d, 10)`` in a Python loop.
* ``ratio``: bare_step_rtf / full_loop_rtf (cost of the full loop relative to bare stepping);
  ``ratio_nstep``: bare_nstep_rtf / full_loop_rtf.
* ``hold_error_m``: max position difference over the run of "interval_mean" and "zoh"
  against "per_step" forces.
* ``profile_us_per_control_step``: guidance, current preparation, force prediction and
  mj_step(m, d, 10) timed separately.
* ``guidance_laws``: steady cross-track error in a 0.3 m/s cross current and RMS error on
  the lawnmower in the vortex field, per law.

Run: ``python benchmarks/bench_vehicle.py`` (about a minute).
"""

from __future__ import annotations

import json
import time

import mujoco
import numpy as np

from auvsim.vehicle import hydro_kernels as hk
from auvsim.vehicle.guidance import GUIDANCE_LAWS, GuidanceSettings, lawnmower_path
from auvsim.vehicle.simulator import VehicleSimulator, fly_path, load_physics
from planner.currents.fields import MovingVortexField, UniformCurrent

SIM_S = 600.0


def lawnmower(length=300.0, spacing=50.0, lanes=8, ds=1.0):
    return lawnmower_path(length, spacing, lanes, ds)


def four_vortices():
    st = np.array(
        [
            [40, 60, 0.05, 0.02, 120, 30],
            [160, 20, -0.04, 0.03, -100, 25],
            [100, 140, 0.02, -0.05, 90, 35],
            [220, 300, -0.03, 0.0, -110, 30],
        ],
        float,
    )
    return MovingVortexField.constant_velocity(st, 0.0)


def full_loop(force_hold: str, sim_s: float = SIM_S):
    path = lawnmower()
    sim = VehicleSimulator(four_vortices(), path[0], 0.0, force_hold=force_hold)
    sim.set_path(path)
    t = time.perf_counter()
    tr = sim.advance(sim_s)
    wall = time.perf_counter() - t
    return tr.t_s[-1] / wall, tr


def bare(nstep: int, sim_s: float = SIM_S):
    m, d = load_physics()
    d.qvel[0] = 1.0
    n = int(round(sim_s / m.opt.timestep / nstep))
    t = time.perf_counter()
    if nstep == 1:
        for _ in range(n):
            mujoco.mj_step(m, d)
    else:
        for _ in range(n):
            mujoco.mj_step(m, d, nstep)
    wall = time.perf_counter() - t
    return n * nstep * m.opt.timestep / wall


def profile(n: int = 3000):
    path = lawnmower()
    sim = VehicleSimulator(four_vortices(), path[0], 0.0)
    sim.set_path(path)
    sim.advance(1.0)
    out = {}
    t = time.perf_counter()
    for _ in range(n):
        sim._guidance_commands()
    out["guidance"] = (time.perf_counter() - t) / n * 1e6
    t = time.perf_counter()
    for _ in range(n):
        sim._cur.prepare(sim.t_s, sim._offsets)
    out["current_states"] = (time.perf_counter() - t) / n * 1e6
    acc = np.zeros(3)
    aux = np.zeros(hk.N_AUX)
    c = sim._cur
    t = time.perf_counter()
    for _ in range(n):
        hk.predict_interval(sim._qpos, sim._qvel, sim._act, sim._ctrl, 10, 0.01, c.kind, c.nodes,
                            c.uniform, c.taylor, sim._p, 0, acc, aux)  # fmt: skip
    out["force_prediction"] = (time.perf_counter() - t) / n * 1e6
    sim._qfrc[:] = 0.0
    t = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(sim.model, sim.data, 10)
    out["mj_step_x10"] = (time.perf_counter() - t) / n * 1e6
    return {k: round(v, 2) for k, v in out.items()}


def guidance_laws():
    res = {}
    path_s = np.stack((np.linspace(0, 400, 401), np.zeros(401)), -1)
    lm = lawnmower(200.0, 50.0, 4)
    for law in GUIDANCE_LAWS:
        g = GuidanceSettings(law=law)
        tr = fly_path(path_s, UniformCurrent((0.0, 0.3)), guidance=g)
        k = tr.t_s > 200.0
        tr2 = fly_path(lm, four_vortices(), guidance=g)
        res[law] = {
            "cross_current_steady_max_abs_ye_m": round(float(np.abs(tr.cross_track_m[k]).max()), 4),
            "lawnmower_rms_ye_m": round(float(np.sqrt(np.mean(tr2.cross_track_m**2))), 3),
            "lawnmower_max_abs_ye_m": round(float(np.abs(tr2.cross_track_m).max()), 3),
            "lawnmower_reached_end": bool(tr2.reached_end),
        }
    return res


def main() -> None:
    full_loop("interval_mean", 5.0)  # compile / warm caches
    full_loop("per_step", 5.0)
    rounds = {"full": [], "per_step": [], "bare": [], "bare_n": []}
    for _ in range(3):
        rounds["full"].append(full_loop("interval_mean")[0])
        rounds["per_step"].append(full_loop("per_step", 200.0)[0])
        rounds["bare"].append(bare(1))
        rounds["bare_n"].append(bare(10))
    full, per_step, bare1, baren = (max(rounds[k]) for k in ("full", "per_step", "bare", "bare_n"))
    _, ref = full_loop("per_step")
    errs = {}
    for hold in ("interval_mean", "zoh"):
        _, tr = full_loop(hold)
        errs[hold] = float(np.max(np.hypot(tr.x - ref.x, tr.y - ref.y)))
    print(
        json.dumps(
            {
                "full_loop_rtf": round(full, 1),
                "bare_step_rtf": round(bare1, 1),
                "ratio": round(bare1 / full, 3),
                "bare_nstep_rtf": round(baren, 1),
                "ratio_nstep": round(baren / full, 3),
                "full_loop_per_step_rtf": round(per_step, 1),
                "rounds": {k: [round(v, 1) for v in vs] for k, vs in rounds.items()},
                "sim_s_per_round": SIM_S,
                "physics_hz": 100,
                "control_hz": 10,
                "vortices": 4,
                "hold_error_m": {k: float(f"{v:.3g}") for k, v in errs.items()},
                "profile_us_per_control_step": profile(),
                "guidance_laws": guidance_laws(),
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
