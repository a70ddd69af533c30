"""Gymnasium environment benchmark: steps per second and simulated seconds per wall second.

Prints one JSON object, measured side by side in one run on the same scenario and seeds:

* ``single``: one env (no reference planner, continuous sensing, greedy policy), steps/s and
  ``rtf`` = simulated seconds per wall second at the decision period (target >= 1000);
* ``single_sensors_duty_cycle``: the same with the mission's sensing duty cycle (sensors on
  before departure and in emergencies only);
* ``single_fcp_plan_following``: the duty cycle with the FCP reference plan and the
  plan-following policy (the baseline's setting; planning time included);
* ``physics_only``: the hull and guidance alone flying the same world (no sensing, no
  observation): the ceiling of any environment step, and the single env's share of it;
* ``vector_2proc``: two worker processes against one env, over the worlds the vector env flies
  (each env from ``reset(seed=i)``, then its own unseeded auto-resets), in ``--rounds``
  interleaved rounds; each row's ratio is over a baseline flying the same worlds one after the
  other in this process, resets included (``baseline`` names it), and the medians (target
  1.7): ``plain`` (``AsyncVectorEnv``, Gymnasium's worker), ``preparing``
  (``auvsim.envs.vector.make_vector_env``: the worker prepares the next episode while it
  waits) and ``independent`` (each env in a process of its own with its own loop, no vector
  env: the machine's control) over worlds 0, 1; ``grouped_2x2``
  (``make_vector_env(4, envs_per_worker=2)``: a ``GroupedVectorEnv``, 4 envs in 2 worker
  processes) over worlds 0-3; ``dm_control_independent`` (two processes, each its own
  ``auvsim.suite`` loop: dm_env's way, it has no vector API) over the suite's random 0, 1;
  ``pure_python_two_process_scaling``: a pure-Python loop in two processes against one, 3
  pairs a round (what the machine's two cores give code that shares nothing). Each row has
  three figures: ``median_over_single`` (the median of the rounds' ratios),
  ``best_over_single`` (its fastest round over its baseline's fastest: timeit's rule, since
  other work on this shared VM only ever slows a run) and ``occupancy`` (the worker
  processes' CPU seconds over workers x wall seconds of the same timed steps, from
  ``/proc/<pid>/stat``: the share of the time the two processes computed rather than waited,
  the figure that shows where a parallel run serialises whatever the machine's speed);
  ``decomposition`` splits each ratio exactly into the software's stepping efficiency and the
  machine's step speed (:func:`_vector_rounds`), and ``worker_shares`` are the grouped
  workers' ``worker_timings`` shares (stepping, resetting, preparing, waiting);
  ``vector_8_envs``: 8 envs on the 2 cores, ``AsyncVectorEnv`` (8 worker processes, plain and
  preparing) against ``make_vector_env(8, envs_per_worker=4)`` (2 workers), in
  ``min(--rounds, 3)`` interleaved rounds;
  ``vector_2proc_spawn_1thread_preparing_steps_per_s``: the preparing vector env with spawned
  workers whose BLAS/OpenMP/numba pools are held to one thread (environment variables set
  before the workers start);
* ``dm_control_single`` / ``dm_control_fcp_plan_following``: the same two settings through
  ``auvsim.suite.load("auv", scenario)`` (dm_env TimeSteps, the scene posed every step, no
  pixels), and their ratio to the Gymnasium rows (target: >= 1000x per CPU second).

``rtf_cpu`` divides by this process's CPU time instead of wall time: on a shared machine it
is the figure that does not depend on what else runs (the vector env's children are not in
it, so it has wall-time figures only). Only ``step`` calls are timed (the vector env's
include its auto-resets); ``reset_s`` is the mean time of a reset (world, hull, 200 s of
pre-departure sensing).

``cpu_probe_s``: a fixed pure-Python loop timed before and after (bench_mission.py's), to
tell a slow run from a loaded machine.

``single`` is the first of ``--rounds`` rounds of the default env; ``single_rtf_cpu_rounds``
and ``single_rtf_cpu_median`` are all of them (this machine's CPU speed moves within minutes).
``dm_control_single`` is the same env through ``auvsim.suite``, in rounds alternating with
the Gymnasium ones (``dm_control_single_rtf_cpu_rounds``, its median, and the median of the
rounds' dm_control / Gymnasium ratios).

Usage: ``python benchmarks/bench_env.py [--scenario open_water] [--steps 400] [--period 5]
[--rounds 5]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings


def cpu_probe_s() -> float:
    """Wall seconds of a fixed pure-Python loop (as bench_mission.py's): about 0.5 s when the
    machine is quiet, more when other work shares the core."""
    t0 = time.perf_counter()
    sum(i * i for i in range(10**7))
    return round(time.perf_counter() - t0, 3)


def _make(scenario: str, period: float, planner: str | None, sensing: str | None = None):
    import gymnasium as gym

    import auvsim.envs  # noqa: F401

    return gym.make(
        "auvsim/Scenario-v0",
        scenario=scenario,
        decision_period_s=period,
        planner=planner,
        sensing=sensing,
    )


def _single(scenario, period, steps, planner, policy_cls, sensing=None):
    env = _make(scenario, period, planner, sensing)
    policy = policy_cls(env.action_space)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(policy(obs))  # warm-up (numba, first plan)
    sim, wall, cpu, resets = 0.0, 0.0, 0.0, []
    seed = 1
    for _ in range(steps):
        t_sim = env.unwrapped.mission.t_s
        t0, c0 = time.perf_counter(), time.process_time()
        obs, _, term, trunc, _ = env.step(policy(obs))
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += env.unwrapped.mission.t_s - t_sim
        if term or trunc:
            t0 = time.perf_counter()
            obs, _ = env.reset(seed=seed)
            resets.append(time.perf_counter() - t0)
            seed += 1
    return _figures(steps, sim, wall, cpu, resets)


def _figures(steps, sim, wall, cpu, resets):
    return {
        "steps_per_s": round(steps / wall, 1),
        "rtf": round(sim / wall, 1),
        "rtf_cpu": round(sim / cpu, 1),
        "wall_s": round(wall, 2),
        "reset_s": round(sum(resets) / len(resets), 3) if resets else None,
        "steps_per_s_with_resets": round(steps / (wall + sum(resets)), 1),
    }


def _dm_control(scenario, period, steps, planner, policy_cls, sensing=None):
    """The same loop through ``auvsim.suite.load`` (dm_env TimeSteps; resets timed apart)."""
    from auvsim import suite

    kwargs = {"random": 0, "decision_period_s": period, "planner": planner, "sensing": sensing}
    env = suite.load("auv", scenario, task_kwargs=kwargs)
    policy = policy_cls(env.task.env.action_space)
    ts = env.reset()
    ts = env.step(policy(ts.observation))  # warm-up
    sim, wall, cpu, resets = 0.0, 0.0, 0.0, []
    for _ in range(steps):
        t_sim = env.physics.time()
        t0, c0 = time.perf_counter(), time.process_time()
        ts = env.step(policy(ts.observation))
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += env.physics.time() - t_sim
        if ts.last():
            t0 = time.perf_counter()
            ts = env.reset()
            resets.append(time.perf_counter() - t0)
    return _figures(steps, sim, wall, cpu, resets)


def _physics_only(scenario, period, steps):
    """The hull and guidance alone in the same world (the ceiling of any env step)."""
    import numpy as np

    env = _make(scenario, period, None)
    env.reset(seed=0)
    vehicle = env.unwrapped.mission.vehicle
    xy = vehicle.position
    vehicle.set_path(np.stack((xy, xy + [1e4, 1e4])))
    vehicle.advance(period)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        for _ in range(int(period)):
            vehicle.advance(1.0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = steps * period
    return {"rtf": round(sim / wall, 1), "rtf_cpu": round(sim / cpu, 1), "wall_s": round(wall, 2)}


#: The thread pools a worker process could start (BLAS, OpenMP, numba's parallel layer).
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)


def _policy_for(space):
    from auvsim.envs import GreedyHeadingPolicy

    return GreedyHeadingPolicy(space)


def _same_worlds(scenario, period, steps, seeds=(0, 1), api="gymnasium"):
    """The vector env's envs one after the other in this process: each from ``reset(seed=s)``
    then unseeded auto-resets (the worlds the vector env flies), ``steps`` steps each, resets
    included -> ``steps_per_s`` (per wall second), ``stepping_share`` (the share of the wall
    time inside ``step``) and ``step_ms`` (the mean step). ``api="dm_control"``: the same
    through ``auvsim.suite`` (``task_kwargs={"random": s}``, then the task's own resets)."""
    wall = stepping = 0.0
    for s in seeds:
        w, _, st = _loop_times(scenario, period, steps, s, api)
        wall += w
        stepping += st
    n = len(seeds) * steps
    return {
        "steps_per_s": round(n / wall, 1),
        "stepping_share": round(stepping / wall, 3),
        "step_ms": round(1e3 * stepping / n, 3),
    }


def _loop_seconds(scenario, period, steps, seed, api="gymnasium"):
    """Wall seconds of ``steps`` steps of one env from ``reset(seed=seed)``, auto-resets
    (unseeded) included."""
    return _loop_times(scenario, period, steps, seed, api)[0]


def _loop_times(scenario, period, steps, seed, api="gymnasium"):
    """``(wall, CPU, in step)`` seconds of :func:`_loop_seconds`'s timed steps (the last:
    inside the env's ``step`` calls, neither the resets nor the policy)."""
    stepping = 0.0
    if api == "dm_control":
        from auvsim import suite

        kwargs = {"random": seed, "decision_period_s": period}
        denv = suite.load("auv", scenario, task_kwargs=kwargs)
        policy = _policy_for(denv.task.env.action_space)
        ts = denv.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            action = policy(ts.observation)
            ts0 = time.perf_counter()
            ts = denv.step(action)
            stepping += time.perf_counter() - ts0
            if ts.last():
                ts = denv.reset()
        return time.perf_counter() - t0, time.process_time() - c0, stepping
    env = _make(scenario, period, None)
    policy = _policy_for(env.action_space)
    obs, _ = env.reset(seed=seed)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        action = policy(obs)
        ts0 = time.perf_counter()
        obs, _, term, trunc, _ = env.step(action)
        stepping += time.perf_counter() - ts0
        if term or trunc:
            obs, _ = env.reset()
    return time.perf_counter() - t0, time.process_time() - c0, stepping


def _process_cpu_s(pid: int) -> float | None:
    """CPU seconds (user + system) a process has used so far (Linux ``/proc``; None elsewhere)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _occupancy(cpu_s: list[float | None], wall_s: float) -> float | None:
    """The workers' CPU seconds over (workers x wall seconds): 1.0 when every worker computed
    all the time, less by the time they waited (for each other, for the parent, for pipes).
    Unlike a throughput ratio it compares figures taken in the same seconds, so this machine's
    moving CPU speed barely touches it."""
    if not cpu_s or any(c is None for c in cpu_s):
        return None
    return round(sum(cpu_s) / (len(cpu_s) * wall_s), 3)  # type: ignore[arg-type]


def _vector(scenario, period, steps, n, spawn_one_thread=False, prepare=False, per_worker=1):
    """``n`` envs in worker processes (auvsim.envs.vector.make_vector_env: ``AsyncVectorEnv``,
    or a ``GroupedVectorEnv`` of ``per_worker`` envs per worker), reset with seeds 0..n-1,
    ``steps`` vector steps (auto-resets included) -> ``steps_per_s`` of all envs, the workers'
    ``occupancy`` over the timed steps, the parent's CPU share of them and, for a
    ``GroupedVectorEnv``, the workers' ``worker_shares`` of the wall time (stepping,
    preparing, waiting: ``GroupedVectorEnv.worker_timings``)."""
    from auvsim.envs.vector import make_vector_env

    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    if spawn_one_thread:  # read by the spawned workers' numpy/numba at their import
        os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        venv = make_vector_env(
            n, scenario, envs_per_worker=per_worker, prepare_resets=prepare,
            context="spawn" if spawn_one_thread else None, decision_period_s=period,
        )  # fmt: skip
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        policy = _policy_for(venv.single_action_space)
        obs, _ = venv.reset(seed=list(range(n)))
        pids = [p.pid for p in venv.processes]
        timings = getattr(venv, "worker_timings", None)
        before = timings() if timings else None
        cpu0 = [_process_cpu_s(pid) for pid in pids]
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            obs, *_ = venv.step(policy(obs))
        wall, parent_cpu = time.perf_counter() - t0, time.process_time() - c0
        cpu1 = [_process_cpu_s(pid) for pid in pids]
        after = timings() if timings else None
    finally:
        venv.close()
    used = [None if a is None or b is None else b - a for a, b in zip(cpu0, cpu1, strict=True)]
    out = {"steps_per_s": round(steps * n / wall, 1), "occupancy": _occupancy(used, wall)}
    out["parent_cpu_share"] = round(parent_cpu / wall, 3)
    if before is not None and after is not None:
        # GroupedVectorEnv.worker_timings: the workers' mean shares of these wall seconds.
        stepped = sum(b["stepping_s"] - a["stepping_s"] for a, b in zip(before, after, strict=True))
        out["stepping_share"] = round(stepped / (len(pids) * wall), 3)
        out["step_ms"] = round(1e3 * stepped / (steps * n), 3)
        out["worker_shares"] = {
            k.removesuffix("_s"): round(
                sum(b[k] - a[k] for a, b in zip(before, after, strict=True)) / (len(pids) * wall),
                3,
            )
            for k in ("stepping_s", "resetting_s", "preparing_s", "waiting_s")
        }
    return out


def _independent_worker(scenario, period, steps, seed, api, start, out):
    start.wait()
    out.put(_loop_times(scenario, period, steps, seed, api))


def _independent(scenario, period, steps, seeds=(0, 1), api="gymnasium"):
    """Each env in a process of its own with its own policy loop (how dm_env actors run, no
    vector env between them): the same worlds as :func:`_same_worlds`, started together ->
    ``(steps/s of all envs over the slower one's wall time, the processes' occupancy)``."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    start, out = ctx.Event(), ctx.Queue()
    procs = [
        ctx.Process(target=_independent_worker, args=(scenario, period, steps, s, api, start, out))
        for s in seeds
    ]
    for p in procs:
        p.start()
    time.sleep(1.0)  # both built their envs' modules (fork: already imported)
    start.set()
    got = [out.get() for _ in procs]
    for p in procs:
        p.join()
    wall = max(w for w, _, _ in got)
    return {
        "steps_per_s": round(len(seeds) * steps / wall, 1),
        "occupancy": _occupancy([c for _, c, _ in got], wall),
        "stepping_share": round(sum(st for _, _, st in got) / (len(got) * wall), 3),
        "step_ms": round(1e3 * sum(st for _, _, st in got) / (len(seeds) * steps), 3),
    }


def _python_loop_s(_=None) -> float:
    """Wall seconds of a fixed pure-Python loop (no numpy, no memory traffic to speak of)."""
    t0 = time.perf_counter()
    acc = 0
    for i in range(2_000_000):
        acc += i * i % 7
    return time.perf_counter() - t0


def _pure_python_scaling(pairs: int = 3) -> list[float]:
    """The machine's own two-core figure: ``2 x`` (the loop alone) / (the slower of the loop
    in two processes at once), ``pairs`` times."""
    import multiprocessing as mp

    out = []
    with mp.get_context("fork").Pool(2) as pool:
        pool.map(_python_loop_s, [0, 0])  # the workers are up
        for _ in range(pairs):
            alone = _python_loop_s()
            out.append(round(2.0 * alone / max(pool.map(_python_loop_s, [0, 0])), 2))
    return out


def _many_envs(scenario, period, steps, rounds, n=8):
    """``n`` envs on this 2-core machine, ``steps`` vector steps from ``reset(seed=0..n-1)``,
    interleaved ``rounds`` times: ``AsyncVectorEnv`` (``n`` worker processes, Gymnasium's worker
    and the preparing one) against a ``GroupedVectorEnv`` of 2 workers with ``n / 2`` envs each
    -> steps/s of all envs, and the grouped env's ratio over each (same worlds, same steps)."""
    rows: dict[str, list] = {"async_plain": [], "async_preparing": [], "grouped_2_workers": []}
    for _ in range(rounds):
        rows["async_plain"].append(_vector(scenario, period, steps, n)["steps_per_s"])
        rows["async_preparing"].append(
            _vector(scenario, period, steps, n, prepare=True)["steps_per_s"]
        )
        rows["grouped_2_workers"].append(
            _vector(scenario, period, steps, n, prepare=True, per_worker=n // 2)["steps_per_s"]
        )
    g = rows["grouped_2_workers"]
    return {
        "num_envs": n,
        "steps_per_s": rows,
        "grouped_over_async_plain": [
            round(a / b, 2) for a, b in zip(g, rows["async_plain"], strict=True)
        ],
        "grouped_over_async_preparing": [
            round(a / b, 2) for a, b in zip(g, rows["async_preparing"], strict=True)
        ],
    }


def _median(xs):
    import statistics

    return round(statistics.median(xs), 2)


def _vector_rounds(scenario, period, steps, rounds):
    """Interleaved rounds (this machine's speed moves within seconds); each row's ratio is over
    the baseline flying the same worlds one after the other in this process:

    * over ``same_worlds_single`` (worlds 0, 1): the 2-process ``AsyncVectorEnv`` with
      Gymnasium's worker (``plain``) and with the preparing worker (``preparing``), and two
      independent processes (``independent``);
    * over ``same_worlds_single_4`` (worlds 0-3): ``grouped_2x2``, a ``GroupedVectorEnv`` of 4
      envs in 2 worker processes; over ``same_worlds_single_8`` (worlds 0-7):
      ``grouped_2x4``, 8 envs in 2 workers;
    * over ``dm_control_same_worlds_single`` (``auvsim.suite``, random 0, 1):
      ``dm_control_independent``, two processes each with its own dm_env loop (how dm_env
      actors run: dm_env has no vector API).

    Per row: ``median_over_single``, the median of the rounds' ratios; ``best_over_single``,
    the row's best round over its baseline's best (``timeit``'s rule: other work on the
    machine only ever slows a run, so each configuration's fastest round is the one least
    disturbed); ``occupancy``, the workers' CPU seconds over workers x wall seconds in the
    same timed steps (1.0: neither process ever waited).

    ``decomposition`` splits each round's ratio of the rows whose step time is known
    (``grouped_2x2`` from ``GroupedVectorEnv.worker_timings``, the independent processes from
    their own loops) exactly into two factors, ratio = 2 x ``stepping_efficiency`` x
    ``step_speed``: ``stepping_efficiency`` is the share of each process's wall time spent
    inside env steps over the same share of the one-process baseline (the software's part:
    lockstep waits, the parent, the pipes and resets all lower it, and it compares seconds
    measured together, so the machine's speed barely moves it); ``step_speed`` is the
    baseline's mean step time over the processes' (the machine's part: 1.0 when two busy
    cores each run a step as fast as one core ran it alone a moment before).
    """
    baseline = {
        "plain": "same_worlds_single",
        "preparing": "same_worlds_single",
        "independent": "same_worlds_single",
        "grouped_2x2": "same_worlds_single_4",
        "grouped_2x4": "same_worlds_single_8",
        "dm_control_independent": "dm_control_same_worlds_single",
    }
    measured: dict[str, list[dict]] = {
        k: [] for k in (*dict.fromkeys(baseline.values()), *baseline)
    }
    python_scaling: list[float] = []
    for _ in range(rounds):
        python_scaling += _pure_python_scaling()
        measured["same_worlds_single"].append(_same_worlds(scenario, period, steps))
        measured["plain"].append(_vector(scenario, period, steps, 2))
        measured["preparing"].append(_vector(scenario, period, steps, 2, prepare=True))
        measured["independent"].append(_independent(scenario, period, steps))
        measured["same_worlds_single_4"].append(
            _same_worlds(scenario, period, steps, seeds=(0, 1, 2, 3))
        )
        measured["grouped_2x2"].append(
            _vector(scenario, period, steps, 4, prepare=True, per_worker=2)
        )
        measured["same_worlds_single_8"].append(
            _same_worlds(scenario, period, steps, seeds=tuple(range(8)))
        )
        measured["grouped_2x4"].append(
            _vector(scenario, period, steps, 8, prepare=True, per_worker=4)
        )
        measured["dm_control_same_worlds_single"].append(
            _same_worlds(scenario, period, steps, api="dm_control")
        )
        measured["dm_control_independent"].append(
            _independent(scenario, period, steps, api="dm_control")
        )

    def column(name, key):
        return [m[key] for m in measured[name]]

    rows = {k: column(k, "steps_per_s") for k in measured}
    ratios = {
        k: [round(v / b, 2) for v, b in zip(rows[k], rows[base], strict=True)]
        for k, base in baseline.items()
    }
    best = {k: round(max(rows[k]) / max(rows[base]), 2) for k, base in baseline.items()}
    occupancy = {k: column(k, "occupancy") for k in baseline}
    decomposition = {}
    for k in ("grouped_2x2", "grouped_2x4", "independent", "dm_control_independent"):
        base = baseline[k]
        eff = [
            round(a / b, 3)
            for a, b in zip(
                column(k, "stepping_share"), column(base, "stepping_share"), strict=True
            )
        ]
        speed = [
            round(b / a, 3)
            for a, b in zip(column(k, "step_ms"), column(base, "step_ms"), strict=True)
        ]
        decomposition[k] = {
            "stepping_efficiency": eff,
            "step_speed": speed,
            "median_stepping_efficiency": _median(eff),
            "median_step_speed": _median(speed),
            "ratio_at_equal_step_speed_median": _median([2.0 * e for e in eff]),
        }
    shares = {k: column(k, "worker_shares") for k in ("grouped_2x2", "grouped_2x4")}
    return {
        "steps_per_s": rows,
        "baseline": baseline,
        "over_single": ratios,
        "median_over_single": {k: _median(v) for k, v in ratios.items()},
        "best_over_single": best,
        "occupancy": occupancy,
        "median_occupancy": {
            k: _median(v) if None not in v else None for k, v in occupancy.items()
        },
        "decomposition": decomposition,
        "stepping_share": {
            k: column(k, "stepping_share")
            for k in (*decomposition, *dict.fromkeys(baseline.values()))
        },
        "step_ms": {
            k: column(k, "step_ms") for k in (*decomposition, *dict.fromkeys(baseline.values()))
        },
        "parent_cpu_share": {
            k: column(k, "parent_cpu_share")
            for k in ("plain", "preparing", "grouped_2x2", "grouped_2x4")
        },
        "worker_shares": shares,
        "worker_shares_median": {
            g: {k: _median([w[k] for w in v]) for k in v[0]} for g, v in shares.items()
        },
        "pure_python_two_process_scaling": python_scaling,
        "pure_python_two_process_scaling_median": _median(python_scaling),
    }


def main() -> None:
    warnings.filterwarnings("ignore")
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="open_water")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--period", type=float, default=5.0)
    ap.add_argument(
        "--rounds", type=int, default=5, help="rounds of the default env and vector rows"
    )
    args = ap.parse_args()
    if args.steps < 10 or args.rounds < 1 or not args.period >= 1.0:
        ap.error("--steps must be >= 10, --rounds >= 1 and --period >= 1")
    from auvsim.envs import GreedyHeadingPolicy, PlanFollowingPolicy

    probe_before = cpu_probe_s()
    # The default env through both APIs, alternating round by round: the same minutes.
    singles, dm_singles = [], []
    for _ in range(args.rounds):
        singles.append(_single(args.scenario, args.period, args.steps, None, GreedyHeadingPolicy))
        dm_singles.append(
            _dm_control(args.scenario, args.period, args.steps, None, GreedyHeadingPolicy)
        )
    single, dm_single = singles[0], dm_singles[0]
    quiet = _single(
        args.scenario, args.period, args.steps, None, GreedyHeadingPolicy, sensing="duty_cycle"
    )
    duty = _single(args.scenario, args.period, args.steps, "fcp", PlanFollowingPolicy)
    dm_duty = _dm_control(args.scenario, args.period, args.steps, "fcp", PlanFollowingPolicy)
    vector = _vector_rounds(args.scenario, args.period, args.steps // 2, args.rounds)
    many = _many_envs(args.scenario, args.period, args.steps // 2, min(args.rounds, 3))
    spawn = _vector(
        args.scenario, args.period, args.steps // 2, 2, spawn_one_thread=True, prepare=True
    )["steps_per_s"]
    physics = _physics_only(args.scenario, args.period, args.steps)
    single_cpu = [r["rtf_cpu"] for r in singles]
    dm_cpu = [r["rtf_cpu"] for r in dm_singles]
    out = {
        "scenario": args.scenario,
        "decision_period_s": args.period,
        "rounds": args.rounds,
        "single": single,
        "single_rtf_cpu_rounds": single_cpu,
        "single_rtf_cpu_median": _median(single_cpu),
        "single_sensors_duty_cycle": quiet,
        "single_fcp_plan_following": duty,
        "vector_2proc": vector,
        "vector_8_envs": many,
        "vector_2proc_spawn_1thread_preparing_steps_per_s": spawn,
        "dm_control_single": dm_single,
        "dm_control_fcp_plan_following": dm_duty,
        "dm_control_single_rtf_cpu_rounds": dm_cpu,
        "dm_control_single_rtf_cpu_median": _median(dm_cpu),
        "dm_control_over_gymnasium_cpu": round(dm_single["rtf_cpu"] / single["rtf_cpu"], 3),
        "dm_control_over_gymnasium_cpu_median": _median(
            [a / b for a, b in zip(dm_cpu, single_cpu, strict=True)]
        ),
        "dm_control_over_gymnasium_fcp_cpu": round(dm_duty["rtf_cpu"] / duty["rtf_cpu"], 3),
        "dm_control_meets_target_cpu_median": _median(dm_cpu) >= 1000.0,
        "dm_control_fcp_meets_target_cpu": dm_duty["rtf_cpu"] >= 1000.0,
        "physics_only": physics,
        "single_over_physics_only_cpu": round(single["rtf_cpu"] / physics["rtf_cpu"], 2),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_probe_s": [probe_before, cpu_probe_s()],
        "target_rtf": 1000.0,
        "single_meets_target_cpu_median": _median(single_cpu) >= 1000.0,
        "target_vector_over_single": 1.7,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
