"""Grid sweeps, the sensitivity experiment, the Table 2 readings and ``experiment=paper``
(issue 12, items 1-4), on the synthetic mission of ``synthetic_mission.py``."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as st

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests" / "helpers"))
from sweep_helpers import SYN_FN, cli, popen, read_csv, strip_timing, wait_for  # noqa: E402
from synthetic_mission import synthetic_run  # noqa: E402

from auvsim import experiment as ex  # noqa: E402
from auvsim.experiment import paper  # noqa: E402

DRIFT = "scenario.current.random.drift_speed_mps"
DELTA = "scenario.current.random.delta_range"
GRID_2X2 = f"grid={{{DRIFT}:[0.05,0.3],{DELTA}:[[20,40],[80,160]]}}"


def assert_one_line_exit_2(p: subprocess.CompletedProcess, *needles: str) -> None:
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr
    for n in needles:
        assert n in lines[0], lines[0]


# ------------------------------------------------------------------------- item 1: grid sweeps


def test_grid_2x2_runs_2_gives_4_cells_of_paired_rows_with_grid_columns(tmp_path):
    out = tmp_path / "sweep"
    p = cli(
        "experiment=table2",
        "runs=2",
        "progress=false",
        SYN_FN,
        GRID_2X2,
        f"out_dir={out}",
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    rows = read_csv(out / "results.csv")
    assert len(rows) == 4 * 2 * 3
    cols = list(rows[0])
    assert cols[: len(ex.TASK_COLUMNS)] == list(ex.TASK_COLUMNS)
    assert cols[len(ex.TASK_COLUMNS) : len(ex.TASK_COLUMNS) + 3] == ["cell", DRIFT, DELTA]
    cells = {}
    for r in rows:
        cells.setdefault(r["cell"], set()).add((r[DRIFT], r[DELTA]))
        # The cell's values are what the run was flown with.
        assert f"{DRIFT}={r[DRIFT]}" in r["overrides"] and f"{DELTA}={r[DELTA]}" in r["overrides"]
    assert cells == {
        "0": {("0.05", "[20,40]")},
        "1": {("0.05", "[80,160]")},
        "2": {("0.3", "[20,40]")},
        "3": {("0.3", "[80,160]")},
    }
    for c in "0123":  # paired: every arm of every cell flies worlds 0 and 1 with seeds 0 and 1
        for arm in ("ocip", "scp", "fcp"):
            got = sorted(
                (r["world"], r["seed"]) for r in rows if r["cell"] == c and r["arm"] == arm
            )
            assert got == [("0", "0"), ("1", "1")]
    s = json.loads((out / "summary.json").read_text())
    assert s["grid"] == {DRIFT: [0.05, 0.3], DELTA: [[20, 40], [80, 160]]}
    assert [c["values"] for c in s["cells"]] == [
        {DRIFT: 0.05, DELTA: [20, 40]},
        {DRIFT: 0.05, DELTA: [80, 160]},
        {DRIFT: 0.3, DELTA: [20, 40]},
        {DRIFT: 0.3, DELTA: [80, 160]},
    ]
    md = (out / "summary.md").read_text()
    assert "## Grid" in md
    # The summary names the function that produced it: a stand-in never passes for the mission.
    assert s["run_fn"] == "synthetic_mission:synthetic_run"
    assert "**Run function: `synthetic_mission:synthetic_run`, not the testbed's mission" in md


def test_grid_cells_summary_matches_results_csv_by_hand(tmp_path):
    spec = ex.load_experiment("table2").with_sizes(runs=4).with_grid({DRIFT: [0.02, 0.4]})
    res = ex.run_sweep(
        spec, tmp_path, run_fn=synthetic_run, backend="serial", progress=False, figures=False
    )
    rows = read_csv(tmp_path / "results.csv")
    for cell in res.summary["cells"]:
        c = cell["cell"]

        def times(arm, c=c):
            return np.array(
                [
                    float(r["execution_time_s"])
                    for r in rows
                    if r["cell"] == str(c) and r["arm"] == arm
                ]
            )

        d = times("scp") - times("fcp")
        half = st.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
        comp = cell["comparisons"][1]
        assert (comp["treatment"], comp["reference"]) == ("fcp", "scp")
        assert comp["diff_mean"] == pytest.approx(d.mean())
        assert comp["saving_pct"] == pytest.approx(100 * d.mean() / times("scp").mean())
        assert comp["significant"] == (d.mean() - half > 0 or d.mean() + half < 0)
    # The synthetic SCP loses more the faster the vortices drift (0.02 m/s: about 1.4 %).
    low, high = (cell["comparisons"][1] for cell in res.summary["cells"])
    assert not low["significant"] and high["significant"] and high["saving_pct"] > 20
    md = (tmp_path / "summary.md").read_text()
    assert "Significant at 95 % (1 of 2 cells): drift_speed_mps=0.4." in md


def test_grid_sweep_killed_then_resumed_finishes_only_the_missing_cells(tmp_path):
    out = tmp_path / "sweep"
    args = [
        "experiment=table2",
        "runs=2",
        "workers=1",
        "progress=false",
        SYN_FN,
        GRID_2X2,
        'extra=["synthetic.work_s=0.2"]',
        f"out_dir={out}",
    ]
    proc = popen(
        *args,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        wait_for(lambda: len(list((out / "results").glob("*.json"))) >= 8, proc=proc)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()  # warnings are errors: an unclosed pipe is a ResourceWarning
    first = {p.name: p.read_bytes() for p in (out / "results").glob("*.json")}
    assert 8 <= len(first) < 24
    # Cell-major order: the first cell is complete, the last has not started.
    assert {f"c000-w{w:04d}-e00-{a}.json" for w in (0, 1) for a in ("ocip", "scp", "fcp")} <= set(
        first
    )
    assert not any(n.startswith("c003-") for n in first)
    p = cli(f"resume={out}", "progress=false", SYN_FN, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    log = (out / "sweep.log").read_text().splitlines()
    assert log[-2].endswith(f"{len(first)}/24 stored, running {24 - len(first)}")
    for name, data in first.items():
        assert (out / "results" / name).read_bytes() == data
    ref = tmp_path / "ref"
    spec = ex.load_experiment("table2").with_sizes(runs=2)
    spec = spec.with_grid({DRIFT: [0.05, 0.3], DELTA: [[20, 40], [80, 160]]})
    ex.run_sweep(
        spec,
        ref,
        run_fn=synthetic_run,
        backend="serial",
        progress=False,
        figures=False,
        extra_overrides=["synthetic.work_s=0.2"],
    )
    assert strip_timing(read_csv(out / "results.csv")) == strip_timing(
        read_csv(ref / "results.csv")
    )


@pytest.mark.parametrize(
    "grid, needle",
    [
        ("grid={scenario.current.random.drift:[0.1]}", "unknown config key"),
        (f"grid={{{DRIFT}:[]}}", "the list of values is empty"),
        (f"grid={{{DRIFT}:[fast,0.1]}}", f"bad grid: cell {DRIFT}=fast"),
        (f"grid={{{DRIFT}:0.1}}", "values must be a list"),
        ("grid=5", "grid must be a mapping"),
        (f"grid={{{DRIFT}:[0.1,0.1]}}", "repeated values"),
        ("grid={seed:[1,2]}", "set by the experiment itself"),
    ],
)
def test_bad_grid_is_one_line_exit_2_and_nothing_written(tmp_path, grid, needle):
    out = tmp_path / "sweep"
    p = cli("experiment=table2", "runs=2", SYN_FN, grid, f"out_dir={out}", cwd=tmp_path)
    assert_one_line_exit_2(p, needle)
    assert not out.exists() and not (tmp_path / "runs").exists()


@pytest.mark.slow
def test_grid_on_process_pool_and_ray_gives_identical_tables(tmp_path):
    import ray  # a hard test dependency (auvsim[ray])

    spec = ex.load_experiment("table2").with_sizes(runs=2).with_grid({DRIFT: [0.05, 0.3]})
    a, b = tmp_path / "process", tmp_path / "ray"
    ex.run_sweep(
        spec, a, run_fn=synthetic_run, backend="process", workers=2, progress=False, figures=False
    )
    # Ray's workers do not inherit sys.path: give them the synthetic mission's directory.
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(Path(__file__).resolve().parents[3] / "tests" / "helpers"), *sys.path]
    )
    try:
        ex.run_sweep(
            spec, b, run_fn=synthetic_run, backend="ray", workers=2, progress=False, figures=False
        )
    finally:
        ray.shutdown()
    ra, rb = read_csv(a / "results.csv"), read_csv(b / "results.csv")
    assert len(ra) == 12 and strip_timing(ra) == strip_timing(rb)


# ------------------------------------------------------------------- item 2: sensitivity


def test_crossing_geometry_by_hand():
    from auvsim.config.schema import compose

    sc = compose(["scenario=open_water"]).scenario
    g = ex.crossing_geometry(sc)
    dist = math.hypot(450 - 50, 400 - 50)  # start (50, 50) -> goal (450, 400), 531.5 m
    assert g["crossing_s"] == pytest.approx(dist / 1.0)
    assert (g["drift_mps"], g["delta_m"]) == (0.1, 60.0)  # delta_range [40, 80]
    assert g["displacement_delta"] == pytest.approx(0.1 * dist / 60.0)  # 0.886 δ
    sc = compose(
        [
            "scenario=open_water",
            "scenario.current.vortices=[{x:1,y:2,vx:0.3,vy:0.4,gamma:100,delta:50}]",
        ]
    ).scenario
    assert ex.crossing_geometry(sc)["displacement_delta"] == pytest.approx(0.5 * dist / 50.0)


def test_sensitivity_experiment_sizes_and_its_grid_composes():
    spec = ex.load_experiment("sensitivity")
    assert [a.key for a in spec.grid] == [DRIFT, DELTA, "scenario.current.random.gamma_range"]
    assert len(spec.cells) == 5 * 3 * 2 and spec.runs == 20
    assert [a.name for a in spec.arms] == ["ocip", "scp", "fcp"]
    ex.check_grid_config(spec)  # every cell is a valid config
    obstacles = ex.load_experiment("sensitivity_obstacles")
    assert obstacles.arm_names == ("sep", "fep") and len(obstacles.cells) == 15
    ex.check_grid_config(obstacles)


def test_sensitivity_figures_and_significant_cells(tmp_path):
    spec = ex.load_experiment("sensitivity").with_sizes(runs=3)
    spec = spec.with_grid({DRIFT: [0.02, 0.4], DELTA: [[20, 40], [80, 160]]})
    res = ex.run_sweep(spec, tmp_path, run_fn=synthetic_run, backend="serial", progress=False)
    geo = res.summary["geometry"]
    dist = math.hypot(400, 350)
    want = [v * dist / d for v in (0.02, 0.4) for d in (30.0, 120.0)]
    assert [g["displacement_delta"] for g in geo] == pytest.approx(want)
    for f in ("saving_vs_displacement.png", "saving_heatmap.png"):
        png = (tmp_path / f).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    sig = ex.significant_cells(res.summary["cells"], 0)  # fcp vs scp
    assert {DRIFT: 0.4, DELTA: [20, 40]} in sig and {DRIFT: 0.02, DELTA: [80, 160]} not in sig
    md = (tmp_path / "summary.md").read_text()
    assert "drift_speed_mps=0.4, delta_range=[20,40]" in md.split("Significant at 95 %")[1]


# ----------------------------------------------------------- item 3: the paper's reading


def test_fixed_layout_flies_one_layout_and_varies_only_env_seed():
    spec = ex.load_experiment("table2_fixed_layout")
    assert spec.runs == 30 and spec.fixed_layout
    tasks = ex.plan_runs(spec)
    assert {t.seed for t in tasks} == {0}
    assert sorted({t.env_seed for t in tasks}) == list(range(30))
    for w in range(30):
        assert {t.env_seed for t in tasks if t.world == w} == {w}
        assert [t.overrides[2:4] for t in tasks if t.world == w] == [
            ("seed=0", f"env_seed={w}")
        ] * 3
    with pytest.raises(ValueError, match="executions must be 1"):
        spec.with_sizes(executions=2)


@pytest.mark.parametrize("name", ["table2_hadcp300", "table2_scp_departure", "table2_fixed_layout"])
def test_table2_readings_compose_and_differ_from_table2_where_they_say(name):
    from auvsim.config.schema import compose

    spec, base = ex.load_experiment(name), ex.load_experiment("table2")
    assert spec.arm_names == base.arm_names and spec.comparisons == base.comparisons
    ranges = {}
    for t in ex.plan_runs(spec.with_sizes(runs=1)):
        cfg = compose(list(t.overrides))
        ranges[t.arm] = cfg.scenario.sensors.hadcp.range_m
    full = compose(["scenario=open_water"]).scenario.sensors.hadcp.range_m
    assert full == 700.0
    want = {
        "table2_hadcp300": {"ocip": 300.0, "scp": 300.0, "fcp": 300.0},
        "table2_scp_departure": {"ocip": 700.0, "scp": 300.0, "fcp": 700.0},
        "table2_fixed_layout": {"ocip": 700.0, "scp": 700.0, "fcp": 700.0},
    }[name]
    assert ranges == want


# -------------------------------------------------------------------- item 4: experiment=paper


def test_paper_suite_sizes_are_the_papers():
    exp = json.loads(json.dumps(_paper_yaml()))
    sizes = {s.name: (s.runs, s.executions) for s in paper.suite_specs(exp)}
    assert sizes == {"table2": (30, 1), "safety": (100, 1), "replanning": (50, 5), "luxi": (10, 5)}
    with_v = [s.name for s in paper.suite_specs(exp, with_variants=True)]
    assert with_v[4:] == ["table2_hadcp300", "table2_scp_departure", "table2_fixed_layout"]
    with pytest.raises(ValueError, match="is a suite"):
        ex.load_experiment("paper")


def _paper_yaml() -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(ex.spec.EXPERIMENT_DIR / "paper.yaml"))


def test_paper_report_sets_every_paper_figure_beside_ours(tmp_path):
    exp = _paper_yaml()
    exp["suite"] = [{"experiment": "table2"}, {"experiment": "safety"}]
    exp["variants"] = [{"experiment": "table2_fixed_layout"}]
    rep = paper.run_paper(
        exp,
        tmp_path,
        run_fn=synthetic_run,
        backend="serial",
        runs=3,
        with_variants=True,
        progress=False,
    )
    md = (tmp_path / "paper.md").read_text()
    assert json.loads((tmp_path / "paper.json").read_text())["wall_s"] == rep["wall_s"] > 0
    assert "not the testbed's mission" in md and "wall time of this session" in md
    for e in rep["experiments"]:
        spec = ex.load_experiment(e["experiment"])
        n_paper = (
            sum(len(m) for m in spec.paper_means.values())
            + sum(
                (c.paper_saving_pct is not None) + (c.paper_ratio is not None)
                for c in spec.comparisons
            )
            + sum(len(v) for v in spec.paper_safety.values())
        )
        assert len(e["paper_figures"]) == n_paper > 0
        for f in e["figures"]:
            assert (tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert f"![{f}]({f})" in md
    assert "| execution_time_s, fcp vs scp: saving % | 6.60 |" in md
    assert "| safety rate % at 2 m, fep | 100.00 |" in md
    # Table 2's combination, measured on the stored rows by hand for the OCIP ratio.
    rows = read_csv(tmp_path / "table2" / "results.csv")
    ratio = [
        float(r["execution_time_s"]) / float(r["expected_time_s"])
        for r in rows
        if r["arm"] == "ocip"
    ]
    reading = rep["table2_readings"][0]
    assert reading["experiment"] == "table2"
    assert reading["figures"][0]["ours"] == pytest.approx(np.mean(ratio))
    assert reading["figures"][0]["paper"] == pytest.approx(641.2 / 532.0)
    assert [r["experiment"] for r in rep["table2_readings"]] == ["table2", "table2_fixed_layout"]
    assert "## Table 2's combination under each reading" in md


def test_paper_cli_smoke(tmp_path):
    out = tmp_path / "paper"
    p = cli(
        "experiment=paper",
        "runs=2",
        "executions=1",
        "progress=false",
        "figures=false",
        SYN_FN,
        f"out_dir={out}",
        cwd=tmp_path,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    rep = json.loads((out / "paper.json").read_text())
    assert [e["experiment"] for e in rep["experiments"]] == [
        "table2",
        "safety",
        "replanning",
        "luxi",
    ]
    assert all(e["worlds"] == 2 and e["executions"] == 1 for e in rep["experiments"])
    p = cli(
        "experiment=paper", "runs=2", SYN_FN, GRID_2X2, f"out_dir={tmp_path / 'x'}", cwd=tmp_path
    )
    assert_one_line_exit_2(p, "takes no grid")
