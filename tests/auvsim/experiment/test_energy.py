"""Energy beside time (issue 23, item 5): every summary sets the shaft energy of each
execution-time comparison beside its time saving, with paired intervals, by hand here."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as st

from auvsim import experiment as ex
from auvsim.experiment.paper import render_paper
from auvsim.experiment.summary import render_markdown, summarise

EXPERIMENTS = ["luxi", "replanning", "safety", "table2", "sensitivity", "sensitivity_obstacles"]


def hand_rows(n: int = 5):
    """table2 rows where FCP's energy saving exceeds its time saving by a known amount."""
    rng = np.random.default_rng(0)
    t_scp = 600.0 + 20.0 * rng.standard_normal(n)
    t_fcp = t_scp * (0.97 + 0.01 * rng.standard_normal(n))
    e_scp = 60.0 * t_scp * (1.0 + 0.01 * rng.standard_normal(n))
    e_fcp = 60.0 * t_fcp * (0.95 + 0.01 * rng.standard_normal(n))  # less power too
    rows = []
    for w in range(n):
        for arm, t, e in (("ocip", 650.0, 39000.0), ("scp", t_scp[w], e_scp[w])):
            rows.append(_row(arm, w, t, e))
        rows.append(_row("fcp", w, t_fcp[w], e_fcp[w]))
    return rows, (t_scp, t_fcp, e_scp, e_fcp)


def _row(arm, w, t, e):
    return {
        "arm": arm, "world": w, "status": "ok", "reached_goal": True,
        "execution_time_s": float(t), "expected_time_s": float(t), "energy_j": float(e),
        "planning_cpu_s": 0.1,
    }  # fmt: skip


def test_energy_saving_and_its_gap_to_the_time_saving_by_hand():
    spec = ex.load_experiment("table2").with_sizes(runs=5)
    rows, (t_scp, t_fcp, e_scp, e_fcp) = hand_rows()
    summary = summarise(spec, rows)
    entry = next(e for e in summary["energy"] if (e["treatment"], e["reference"]) == ("fcp", "scp"))
    n = 5
    half = st.t.ppf(0.975, n - 1) / np.sqrt(n)
    de = e_scp - e_fcp
    assert entry["n"] == n
    assert entry["reference_energy_j"] == pytest.approx(e_scp.mean(), rel=1e-12)
    assert entry["treatment_energy_j"] == pytest.approx(e_fcp.mean(), rel=1e-12)
    lo = e_fcp.mean() - half * e_fcp.std(ddof=1)
    assert entry["treatment_energy_lo_j"] == pytest.approx(lo, rel=1e-12)
    assert entry["energy_saving_pct"] == pytest.approx(100 * de.mean() / e_scp.mean())
    assert entry["energy_saving_lo_pct"] == pytest.approx(
        100 * (de.mean() - half * de.std(ddof=1)) / e_scp.mean()
    )
    time_saving = 100 * (t_scp - t_fcp).mean() / t_scp.mean()
    assert entry["time_saving_pct"] == pytest.approx(time_saving)
    d_w = 100 * (de / e_scp.mean() - (t_scp - t_fcp) / t_scp.mean())
    assert entry["energy_minus_time_pct"] == pytest.approx(entry["energy_saving_pct"] - time_saving)
    assert entry["energy_minus_time_hi_pct"] == pytest.approx(d_w.mean() + half * d_w.std(ddof=1))
    assert entry["energy_minus_time_pct"] > 3.0 and entry["differs"] is True
    # Energy is a mean of every arm too, with its interval.
    means = {(m["metric"], m["arm"]) for m in summary["means"]}
    assert {("energy_j", a) for a in ("ocip", "scp", "fcp")} <= means


def test_energy_proportional_to_time_gives_no_gap():
    # The paper's assumption (E = c t): the two savings agree to rounding.
    spec = ex.load_experiment("table2").with_sizes(runs=5)
    rows, _ = hand_rows()
    for r in rows:
        r["energy_j"] = 57.0 * r["execution_time_s"]
    for e in summarise(spec, rows)["energy"]:
        assert e["energy_saving_pct"] == pytest.approx(e["time_saving_pct"], abs=1e-9)
        assert e["energy_minus_time_pct"] == pytest.approx(0.0, abs=1e-9)
        assert e["differs"] is False


def test_summary_md_and_paper_md_print_the_energy():
    spec = ex.load_experiment("table2").with_sizes(runs=5)
    rows, _ = hand_rows()
    summary = summarise(spec, rows)
    entry = next(e for e in summary["energy"] if e["reference"] == "scp")
    md = render_markdown(spec, summary)
    assert "## Energy beside time" in md
    line = next(x for x in md.splitlines() if x.startswith("| fcp vs scp | 5 |"))
    assert f"{entry['energy_saving_pct']:.1f}" in line
    assert f"{entry['treatment_energy_j'] / 1000:.2f}" in line
    report = {
        "title": "t", "run_fn": "x:y", "backend": "serial", "workers": 1, "wall_s": 1.0,
        "experiments": [
            {"experiment": "table2", "worlds": 5, "executions": 1, "runs": 15, "ran": 15,
             "wall_s": 1.0, "figures": [], "paper_figures": [], "energy": summary["energy"]}
        ],
    }  # fmt: skip
    assert f"{entry['energy_minus_time_pct']:.2f}" in render_paper(report)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_sets_energy_beside_its_time_comparisons(name):
    spec = ex.load_experiment(name)
    assert "energy_j" in spec.metrics
    assert any(c.metric == "execution_time_s" for c in spec.comparisons)
