"""Monte Carlo harness: statistics by hand, paired seeds, summaries, failures, resume, backends.

The mission is replaced by ``synthetic_mission.synthetic_run`` (in this directory: deterministic,
module-level, so it pickles for the process and Ray backends).
"""

from __future__ import annotations

import csv
import functools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as st

from auvsim import experiment as ex
from auvsim.experiment import stats as stats
from auvsim.experiment.summary import _failure_kind as failure_kind

HERE = Path(__file__).resolve().parents[3] / "tests" / "helpers"
sys.path.insert(0, str(HERE))  # synthetic_mission; spawned workers inherit sys.path
from synthetic_mission import synthetic_run  # noqa: E402

SYN = synthetic_run
KNOWN = [
    "luxi",
    "med_eddies",
    "paper",
    "replanning",
    "replanning_grid",
    "safety",
    "safety_manoeuvring",
    "sensitivity",
    "sensitivity_obstacles",
    "table2",
    "table2_fixed_layout",
    "table2_hadcp300",
    "table2_scp_departure",
]
SYN_FN = "run_fn=synthetic_mission:synthetic_run"


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def strip_timing(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k not in ex.TIMING_COLUMNS} for r in rows]


def small(name: str, runs: int = 3, executions: int | None = None) -> ex.ExperimentSpec:
    return ex.load_experiment(name).with_sizes(runs=runs, executions=executions)


# ---------------------------------------------------------------------------- statistics


def test_mean_ci_matches_hand_t_interval():
    x = np.array([571.2, 580.4, 566.0, 590.3, 575.5, 569.9])
    n = x.size
    mean = x.sum() / n
    s = math.sqrt(((x - mean) ** 2).sum() / (n - 1))
    half = st.t.ppf(0.975, n - 1) * s / math.sqrt(n)  # t_{0.975, 5} = 2.5706
    ci = stats.mean_ci(np.append(x, np.nan))  # NaN (a failed run) is dropped
    assert ci.n == 6
    assert ci.mean == pytest.approx(mean, rel=1e-12)
    assert ci.std == pytest.approx(s, rel=1e-12)
    assert ci.lo == pytest.approx(mean - half, rel=1e-12)
    assert ci.hi == pytest.approx(mean + half, rel=1e-12)
    assert st.t.ppf(0.975, 5) == pytest.approx(2.5706, abs=1e-4)
    ci90 = stats.mean_ci(x, level=0.9)
    assert ci90.half_width == pytest.approx(st.t.ppf(0.95, 5) * s / math.sqrt(n), rel=1e-12)
    assert math.isnan(stats.mean_ci([3.0]).lo) and stats.mean_ci([3.0]).mean == 3.0
    assert stats.mean_ci([]).n == 0
    with pytest.raises(ValueError, match="level"):
        stats.mean_ci(x, level=95)


def test_paired_difference_by_hand():
    ref = np.array([641.0, 650.0, 630.0, np.nan, 660.0])
    trt = np.array([570.0, 585.0, 566.0, 580.0, 590.0])
    d = np.array([71.0, 65.0, 64.0, 70.0])  # world 3 has no pair
    p = stats.paired_difference(ref, trt)
    assert p.n == 4
    half = st.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
    assert p.diff.mean == pytest.approx(67.5)
    assert p.diff.lo == pytest.approx(67.5 - half)
    assert p.reference_mean == pytest.approx(645.25)
    assert p.treatment_mean == pytest.approx(577.75)
    assert p.saving_pct == pytest.approx(100 * 67.5 / 645.25)
    assert p.saving_hi_pct == pytest.approx(100 * (67.5 + half) / 645.25)
    assert p.ratio == pytest.approx(577.75 / 645.25)
    with pytest.raises(ValueError, match="equal lengths"):
        stats.paired_difference([1.0, 2.0], [1.0])


def test_wilson_and_safety_rate_by_hand():
    # Wilson score interval for 9/10 at 95 %, written out.
    z = st.norm.ppf(0.975)
    k, n = 9, 10
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    w = stats.wilson_interval(k, n)
    assert (w.rate, w.lo, w.hi) == pytest.approx((0.9, c - h, c + h))
    # All safe: the upper bound is 1 and the lower n / (n + z^2) (not the Wald interval's 1).
    assert stats.wilson_interval(10, 10).hi == 1.0
    assert stats.wilson_interval(10, 10).lo == pytest.approx(10 / (10 + z * z))
    with pytest.raises(ValueError):
        stats.wilson_interval(11, 10)
    clear = [0.5, 1.5, 2.0, 3.0, np.inf, np.nan]  # NaN dropped; inf is always safe
    rate, kk = stats.safety_rate(clear, [0.0, 1.0, 2.0, 5.0])
    assert kk.tolist() == [5, 4, 2, 1]  # strictly greater than d: 2.0 is threatened at d = 2
    assert rate.tolist() == pytest.approx([1.0, 0.8, 0.4, 0.2])
    with pytest.raises(ValueError, match="safety distances"):
        stats.safety_rate(clear, [-1.0])


# ---------------------------------------------------------------------------- specs and plans


def test_known_experiments_and_paired_seeds():
    assert ex.known_experiments() == KNOWN
    spec = small("replanning", runs=2, executions=3)
    tasks = ex.plan_runs(spec, extra_overrides=["mission.x=1"])
    assert len(tasks) == 2 * 3 * 4
    assert len({t.run_id for t in tasks}) == len(tasks)
    for w in range(2):
        for j in range(3):
            group = [t for t in tasks if t.world == w and t.execution == j]
            # Paired design: every arm flies the same world and environment seeds.
            assert {t.seed for t in group} == {w}
            assert {t.env_seed for t in group} == {1000 * w + j}
            assert [t.arm for t in group] == ["none", "once", "twice", "trigger"]
    t = next(t for t in tasks if t.run_id == "w0001-e02-twice")
    assert t.overrides == (
        "scenario=replanning",
        "planner=fcp",
        "seed=1",
        "env_seed=1002",
        "mission.replan.mode=interval",
        "mission.replan.max_replans=2",
        "mission.x=1",
    )
    # One execution per world: no env_seed override at all (the mission's default).
    assert all(t.env_seed is None for t in ex.plan_runs(small("table2", 2)))
    # The spec round-trips through its mapping (what sweep.json stores).
    for name in set(ex.known_experiments()) - {"paper"}:  # paper is a suite, not one spec
        s = ex.load_experiment(name)
        assert ex.ExperimentSpec.from_mapping(json.loads(json.dumps(s.to_mapping()))) == s


@pytest.mark.parametrize(
    "name",
    [
        "table2", "safety", "replanning", "luxi", "table2_hadcp300", "table2_scp_departure",
        "replanning_grid",
    ],
)  # fmt: skip
def test_experiment_overrides_compose_under_the_app_schema(name):
    """The arms' override keys (opaque strings to the harness) exist in auvsim's config."""
    from auvsim.config import schema as config

    spec = small(name, runs=1, executions=2)
    for t in ex.plan_runs(spec)[: len(spec.arms)]:
        cfg = config.compose(list(t.overrides))
        assert cfg.scenario.name == spec.scenario
        assert cfg.seed == 0 and cfg.env_seed == 0  # env_seed = 1000 * seed + execution
        for o in t.overrides[4:]:
            key, _, value = o.partition("=")
            got = cfg
            for part in key.split("."):
                got = got[part]
            assert str(got) == value or float(got) == float(value)


def test_spec_validation_names_the_bad_value():
    base = ex.load_experiment("table2").to_mapping()
    with pytest.raises(ValueError, match="unknown keys \\['bogus'\\]"):
        ex.ExperimentSpec.from_mapping({**base, "bogus": 1})
    with pytest.raises(ValueError, match="runs must be an integer >= 1, got 0"):
        ex.ExperimentSpec.from_mapping({**base, "runs": 0})
    bad = {**base, "comparisons": [{"treatment": "fcp", "reference": "xyz"}]}
    with pytest.raises(ValueError, match="unknown arm 'xyz'"):
        ex.ExperimentSpec.from_mapping(bad)
    with pytest.raises(ValueError, match="unknown experiment 'nope'"):
        ex.load_experiment("nope")
    with pytest.raises(ValueError, match="backend must be one of"):
        ex.run_sweep(small("table2", 1), "/nonexistent/x", run_fn=SYN, backend="mpi")


# ---------------------------------------------------------------------------- summaries


@pytest.mark.parametrize("name", ["table2", "safety", "replanning", "luxi"])
def test_each_experiment_summary_has_its_rows_and_columns(name, tmp_path):
    spec = small(name, runs=3, executions=2 if name in ("replanning", "luxi") else None)
    res = ex.run_sweep(spec, tmp_path, run_fn=SYN, backend="serial", progress=False)
    n_arms = len(spec.arms)
    rows = read_csv(tmp_path / "results.csv")
    assert len(rows) == spec.runs * spec.executions * n_arms
    cols = list(rows[0])
    for k in ex.METRIC_KEYS:
        assert (k in cols) == (k != "plans")
    assert cols[: len(ex.TASK_COLUMNS)] == list(ex.TASK_COLUMNS)
    assert set(ex.PLAN_COLUMNS) <= set(cols) and cols[-1] == "harness_wall_s"
    s = res.summary
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(s))
    assert [r["arm"] for r in s["runs"]] == list(spec.arm_names)
    assert all(r["done"] == r["ok"] == spec.runs * spec.executions for r in s["runs"])
    assert [(r["metric"], r["arm"]) for r in s["means"]] == [
        (m, a) for m in spec.metrics for a in spec.arm_names
    ]
    assert [(r["treatment"], r["reference"], r["metric"]) for r in s["comparisons"]] == [
        (c.treatment, c.reference, c.metric) for c in spec.comparisons
    ]
    md = (tmp_path / "summary.md").read_text()
    assert "| metric | arm | n | mean | 95 % CI | paper |" in md
    # Rows of the markdown tables: header + separator + one per (metric, arm).
    assert sum(line.startswith("|") for line in md.splitlines()) == (
        (2 + n_arms)
        + (2 + len(s["means"]))
        + (2 + len(s["comparisons"]) if s["comparisons"] else 0)
        + (2 + len(s["safety"]["table"]) if s["safety"] else 0)
        + (2 + len(s["energy"]) if s["energy"] else 0)
    )
    # Energy beside every execution-time comparison (issue 23, item 5).
    timed = [c for c in spec.comparisons if c.metric == "execution_time_s"]
    assert [(e["treatment"], e["reference"]) for e in s["energy"]] == [
        (c.treatment, c.reference) for c in timed
    ]
    assert timed and "## Energy beside time" in md
    for r in s["means"]:
        paper = spec.paper_means.get(r["arm"], {}).get(r["metric"])
        assert r["paper"] == paper
        assert r["n"] == spec.runs  # worlds, not executions
    if name == "safety":
        table = s["safety"]["table"]
        assert [(r["distance_m"], r["arm"]) for r in table] == [
            (float(d), a) for a in spec.arm_names for d in spec.safety_table_m
        ]
        assert len(s["safety"]["distances_m"]) == 21  # 0, 0.5, ..., 10 m
        assert s["safety"]["distances_m"][-1] == 10.0
        fep2 = next(r for r in table if r["arm"] == "fep" and r["distance_m"] == 2.0)
        assert fep2["paper_pct"] == 100.0
        assert "## Safety rate (Fig. 10)" in md
    else:
        assert s["safety"] is None
    for f in spec.figures:
        if f.kind == "paths":  # path maps re-fly missions: none with SYN (test_path_maps.py)
            assert not (tmp_path / f.file).exists()
            continue
        png = (tmp_path / f.file).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    if name == "table2":
        fcp_ocip = s["comparisons"][0]
        assert fcp_ocip["paper_saving_pct"] == 10.9
        assert "| execution_time_s | fcp vs ocip | 3 |" in md


def test_summary_statistics_match_results_csv_by_hand(tmp_path):
    spec = small("replanning", runs=4, executions=3)
    res = ex.run_sweep(spec, tmp_path, run_fn=SYN, backend="serial", progress=False)
    rows = read_csv(tmp_path / "results.csv")

    def world_means(arm, metric):
        return np.array(
            [
                np.mean(
                    [float(r[metric]) for r in rows if r["arm"] == arm and r["world"] == str(w)]
                )
                for w in range(4)
            ]
        )

    none = world_means("none", "execution_time_s")
    twice = world_means("twice", "execution_time_s")
    row = next(
        r for r in res.summary["means"] if r["arm"] == "twice" and r["metric"] == "execution_time_s"
    )
    half = st.t.ppf(0.975, 3) * twice.std(ddof=1) / 2.0
    assert row["mean"] == pytest.approx(twice.mean(), rel=1e-12)
    assert (row["lo"], row["hi"]) == pytest.approx((twice.mean() - half, twice.mean() + half))
    comp = res.summary["comparisons"][0]
    assert (comp["treatment"], comp["reference"]) == ("twice", "none")
    d = none - twice
    dh = st.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
    assert comp["diff_mean"] == pytest.approx(d.mean())
    assert (comp["diff_lo"], comp["diff_hi"]) == pytest.approx((d.mean() - dh, d.mean() + dh))
    assert comp["saving_pct"] == pytest.approx(100 * d.mean() / none.mean())
    cpu = res.summary["comparisons"][2]
    assert cpu["ratio"] == pytest.approx(3.0)  # initial plan + two re-plans, equal CPU each


def test_safety_curve_matches_clearances_by_hand(tmp_path):
    spec = small("safety", runs=8)
    res = ex.run_sweep(spec, tmp_path, run_fn=SYN, backend="serial", progress=False)
    rows = read_csv(tmp_path / "results.csv")
    for arm in spec.arm_names:
        c = np.array([float(r["min_obstacle_clearance_m"]) for r in rows if r["arm"] == arm])
        want = [float(np.mean(c > d)) for d in spec.safety_distances_m]
        assert res.summary["safety"]["curves"][arm]["rate"] == pytest.approx(want)


# ---------------------------------------------------------------------------- robustness


def test_failing_run_is_a_failed_row_and_the_sweep_goes_on(tmp_path):
    spec = small("table2", runs=3)
    res = ex.run_sweep(
        spec,
        tmp_path,
        run_fn=SYN,
        backend="process",
        workers=2,
        extra_overrides=["synthetic.fail_seeds=1", "synthetic.unreached_seeds=2"],
        progress=False,
        figures=False,
    )
    rows = {r["run_id"]: r for r in read_csv(tmp_path / "results.csv")}
    assert len(rows) == 9
    bad = [r for r in rows.values() if r["status"] == "error"]
    assert sorted(r["run_id"] for r in bad) == [f"w0001-e00-{a}" for a in ("fcp", "ocip", "scp")]
    for r in bad:
        reason = "ValueError: impossible world: seed 1 puts the goal on land"
        assert r["error"] == r["failure"] == reason
        assert r["reached_goal"] == "False" and r["expected_time_s"] == ""
    # A mission that fails (not an exception) is an ok row with its own failure reason.
    assert rows["w0002-e00-fcp"]["status"] == "ok"
    assert rows["w0002-e00-fcp"]["failure"] == "timeout"
    runs = {r["arm"]: r for r in res.summary["runs"]}
    assert runs["fcp"]["errors"] == 1 and runs["fcp"]["reached"] == 1
    assert runs["fcp"]["failures"] == {"timeout": 1}
    means = {(r["metric"], r["arm"]): r for r in res.summary["means"]}
    assert means[("execution_time_s", "fcp")]["n"] == 1  # only world 0 reached the goal


def test_failure_reasons_are_counted_by_kind():
    kinds = [
        "no feasible path at departure (best candidate: 245.1 m of path crosses land)",
        "no feasible path at departure (best candidate: 42.3 m of path crosses land)",
        "divergence: NaN in qvel at t=12.5",
        "timeout after 3000 s",
    ]
    assert [failure_kind(k) for k in kinds] == [
        "no feasible path at departure",
        "no feasible path at departure",
        "divergence",
        "timeout after # s",
    ]


def test_dying_worker_is_recorded_and_the_sweep_goes_on(tmp_path):
    d = small("table2", runs=2).to_mapping()
    spec = ex.ExperimentSpec.from_mapping(
        {**d, "arms": d["arms"][2:], "comparisons": [], "figures": []}
    )
    ex.run_sweep(
        spec,
        tmp_path,
        run_fn=SYN,
        backend="process",
        workers=1,
        extra_overrides=["synthetic.crash_seeds=0"],
        progress=False,
        figures=False,
    )
    rows = {r["run_id"]: r for r in read_csv(tmp_path / "results.csv")}
    assert rows["w0000-e00-fcp"]["status"] == "error"
    # The status is read from the dead worker; on a loaded machine the pool can forget the
    # process before it is read, and the record then says so rather than guess.
    assert rows["w0000-e00-fcp"]["error"] in (
        "worker exited with status 3 in the middle of the run",
        "worker died (exit status unknown)",
    )
    assert rows["w0001-e00-fcp"]["status"] == "ok"


def test_interrupted_sweep_resumes_only_the_missing_runs(tmp_path):
    spec = small("table2", runs=4)  # 12 runs
    counter = tmp_path / "counter"
    interrupting = functools.partial(SYN, interrupt_after=5, counter_dir=str(counter))
    out = tmp_path / "sweep"
    with pytest.raises(KeyboardInterrupt):
        ex.run_sweep(spec, out, run_fn=interrupting, backend="process", workers=2, progress=False)
    first = {p.name: p.read_bytes() for p in (out / "results").glob("*.json")}
    assert 1 <= len(first) <= 5  # the runs started before the interrupt, minus those in flight
    # Outputs were rebuilt from what had finished.
    assert len(read_csv(out / "results.csv")) == len(first)
    res = ex.run_sweep(spec, out, run_fn=SYN, backend="process", workers=2, progress=False)
    assert len(res.executed) == 12 - len(first)
    assert not set(res.executed) & {n.removesuffix(".json") for n in first}
    for name, data in first.items():  # finished runs were neither redone nor lost
        assert (out / "results" / name).read_bytes() == data
    assert not list((out / "results").glob(".*tmp"))
    # The resumed table equals an uninterrupted sweep's, apart from timing.
    ref = tmp_path / "ref"
    ex.run_sweep(spec, ref, run_fn=SYN, backend="serial", progress=False, figures=False)
    assert strip_timing(read_csv(out / "results.csv")) == strip_timing(
        read_csv(ref / "results.csv")
    )
    # A third session has nothing left to do.
    again = ex.run_sweep(spec, out, run_fn=SYN, backend="serial", progress=False, figures=False)
    assert again.executed == ()
    log = (out / "sweep.log").read_text().splitlines()
    assert f"{len(first)}/12 stored, running {12 - len(first)}" in log[2]


def test_retry_errors_and_saved_run_dirs(tmp_path):
    spec = small("table2", runs=2)
    failing = functools.partial(SYN, fail_seeds=[1])
    ex.run_sweep(spec, tmp_path, run_fn=failing, backend="serial", progress=False, figures=False)
    assert [r["status"] for r in read_csv(tmp_path / "results.csv")] == ["ok"] * 3 + ["error"] * 3
    # A plain resume keeps the stored errors (they are results) ...
    res = ex.run_sweep(spec, tmp_path, run_fn=SYN, backend="serial", progress=False)
    assert res.executed == ()
    # ... retry_errors redoes exactly them, here with each mission's own run directory.
    res = ex.run_sweep(
        spec,
        tmp_path,
        run_fn=SYN,
        backend="serial",
        progress=False,
        retry_errors=True,
        save_runs=True,
    )
    assert sorted(res.executed) == [f"w0001-e00-{a}" for a in ("fcp", "ocip", "scp")]
    assert all(r["status"] == "ok" for r in read_csv(tmp_path / "results.csv"))
    m = json.loads((tmp_path / "runs" / "w0001-e00-scp" / "metrics.json").read_text())
    assert (m["planner"], m["seed"]) == ("scp", 1)


def test_out_dir_of_another_sweep_is_refused(tmp_path):
    ex.run_sweep(small("table2", 1), tmp_path, run_fn=SYN, backend="serial", progress=False)
    other = ex.load_experiment("table2").with_sizes(runs=1)
    other = ex.ExperimentSpec.from_mapping({**other.to_mapping(), "overrides": ["mission.dt=0.1"]})
    with pytest.raises(ValueError, match="use another out_dir"):
        ex.run_sweep(other, tmp_path, run_fn=SYN, backend="serial", progress=False)


def test_same_seeds_same_table_across_backends_and_workers(tmp_path):
    spec = small("luxi", runs=2, executions=2)
    a, b = tmp_path / "a", tmp_path / "b"
    ex.run_sweep(spec, a, run_fn=SYN, backend="serial", progress=False, figures=False)
    ex.run_sweep(spec, b, run_fn=SYN, backend="process", workers=2, progress=False, figures=False)
    ra, rb = read_csv(a / "results.csv"), read_csv(b / "results.csv")
    assert len(ra) == 8 and strip_timing(ra) == strip_timing(rb)
    assert (a / "summary.md").read_text() == (b / "summary.md").read_text()


@pytest.mark.slow
def test_process_and_ray_give_identical_results(tmp_path):
    import ray  # a hard test dependency (auvsim[ray]); fail loudly if missing

    # Ray's workers do not inherit sys.path: give them the synthetic mission's directory.
    os.environ["PYTHONPATH"] = os.pathsep.join([str(HERE), *sys.path])
    spec = small("table2", runs=2)
    p, r = tmp_path / "process", tmp_path / "ray"
    extra = ["synthetic.fail_seeds=1"]
    ex.run_sweep(
        spec, p, run_fn=SYN, backend="process", workers=2, extra_overrides=extra, progress=False
    )
    try:
        res = ex.run_sweep(
            spec, r, run_fn=SYN, backend="ray", workers=2, extra_overrides=extra, progress=False
        )
    finally:
        ray.shutdown()
    assert len(res.executed) == 6
    rp, rr = read_csv(p / "results.csv"), read_csv(r / "results.csv")
    assert len(rp) == 6 and sum(x["status"] == "error" for x in rr) == 3
    assert strip_timing(rp) == strip_timing(rr)
    assert (p / "summary.md").read_text() == (r / "summary.md").read_text()


# ---------------------------------------------------------------------------- CLI


def cli_env() -> dict[str, str]:
    """The environment of a CLI subprocess: this checkout and the synthetic mission importable."""
    root = str(HERE.parents[1])
    old = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, str(HERE), old) if p)}


def cli(*args: str, cwd: Path, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvsim.experiment", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env=cli_env(),
        **kw,
    )


def test_cli_bad_name_is_one_line_and_exit_2(tmp_path):
    p = cli("experiment=tabel2", cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "auvsim.experiment: unknown experiment 'tabel2'; known experiments: " + ", ".join(KNOWN)
    ]
    p = cli("experiment=table2", "backend=mpi", SYN_FN, cwd=tmp_path)
    assert p.returncode == 2 and "backend must be one of" in p.stderr
    assert not (tmp_path / "runs").exists()


def test_cli_killed_midway_then_resumed(tmp_path):
    out = tmp_path / "sweep"
    args = [
        "experiment=table2",
        "runs=4",
        "workers=1",
        "progress=false",
        SYN_FN,
        'extra=["synthetic.work_s=0.25"]',
        f"out_dir={out}",
    ]
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvsim.experiment", *args],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env=cli_env(),
    )
    try:
        deadline = time.monotonic() + 60
        while len(list((out / "results").glob("*.json"))) < 3:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
    finally:
        os.killpg(
            proc.pid, signal.SIGKILL
        )  # the sweep and its worker, without a chance to clean up
        proc.wait()
    n_first = len(list((out / "results").glob("*.json")))
    assert 3 <= n_first < 12
    p = cli(f"resume={out}", "progress=false", SYN_FN, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    log = (out / "sweep.log").read_text().splitlines()
    assert log[-2].endswith(f"{n_first}/12 stored, running {12 - n_first}")
    assert log[-1].endswith(f"ran {12 - n_first}, 12/12 stored")
    rows = read_csv(out / "results.csv")
    assert [r["run_id"] for r in rows] == [t.run_id for t in ex.plan_runs(small("table2", 4))]
    assert all(r["status"] == "ok" for r in rows)
    assert "| execution_time_s | fcp vs ocip | 4 |" in p.stdout
