"""scripts/med_eddies_figures.py: the experiment=med_eddies table from its per-run records."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "scripts"))

import med_eddies_figures as mef  # noqa: E402


def _record(tmp: Path, seed: int, arm: str, time_s: float, expected_s: float, drift: float,
            reached: bool = True):  # fmt: skip
    metrics = {
        "execution_time_s": time_s, "expected_time_s": expected_s, "energy_j": 10.0 * time_s,
        "reached_goal": reached, "displacement_delta": drift,
    }  # fmt: skip
    rec = {
        "status": "ok", "arm": arm, "seed": seed, "metrics": metrics,
        "grid": [["scenario.speed_mps", 1.0], ["scenario.long_range.route", 1]],
    }  # fmt: skip
    (tmp / "results" / f"{seed}-{arm}.json").write_text(json.dumps(rec))


def test_the_table_pairs_the_arms_of_each_departure(tmp_path):
    (tmp_path / "results").mkdir()
    times = {0: {"ocip": 200.0, "scp": 100.0, "fcp": 90.0, "oracle": 95.0},
             1: {"ocip": 220.0, "scp": 110.0, "fcp": 104.5, "oracle": 100.0}}  # fmt: skip
    for seed, arms in times.items():
        for arm, t in arms.items():
            _record(tmp_path, seed, arm, t, t * (1.02 if seed else 1.10), 0.3 + seed)
    rows = mef.summarise(mef.load_records(tmp_path))
    (row,) = rows.values()
    assert row["departures"] == 2 and row["missions"] == 8 and row["route"] == 1
    # FCP vs SCP: differences 10 and 5.5 over a reference mean of 105 -> 7.38 %
    assert row["fcp_vs_scp_execution_time_s"][0] == pytest.approx(100 * 7.75 / 105, abs=0.01)
    assert row["fcp_vs_ocip_execution_time_s"][0] == pytest.approx(100 * 112.75 / 210, abs=0.01)
    assert row["fcp_expected_error_median_pct"] == pytest.approx(6.0, abs=0.01)  # 10 %, 2 %
    assert row["fcp_expected_within_5pct"] == [1, 2]
    assert row["drift_per_crossing"] == [0.3, 1.3]
    assert row["reached_goal"]["ocip"] == [2, 2]
    mef.write_table(rows, tmp_path / "t.md")
    assert "| 1 m/s, route 1 | 2 | 2 / 2 / 2 / 2 | +7.4 %" in (tmp_path / "t.md").read_text()


def test_a_mission_that_did_not_arrive_is_counted_and_left_out_of_its_pairs(tmp_path):
    """An arm that timed out has no finishing time: its pairs drop that departure (a timeout
    at the 8-day cap would otherwise count as a flown time)."""
    (tmp_path / "results").mkdir()
    times = {0: {"ocip": 200.0, "scp": 100.0, "fcp": 90.0, "oracle": 95.0},
             1: {"ocip": 220.0, "scp": 110.0, "fcp": 104.5, "oracle": 100.0},
             2: {"ocip": 691200.0, "scp": 120.0, "fcp": 108.0, "oracle": 110.0}}  # fmt: skip
    for seed, arms in times.items():
        for arm, t in arms.items():
            _record(tmp_path, seed, arm, t, t, 0.3, reached=not (seed == 2 and arm == "ocip"))
    (row,) = mef.summarise(mef.load_records(tmp_path)).values()
    assert row["reached_goal"]["ocip"] == [2, 3] and row["reached_goal"]["fcp"] == [3, 3]
    assert row["fcp_vs_ocip_execution_time_s_n"] == 2
    assert row["fcp_vs_ocip_execution_time_s"][0] == pytest.approx(100 * 112.75 / 210, abs=0.01)
    # FCP vs SCP keeps all three: differences 10, 5.5, 12 over a reference mean of 110
    assert row["fcp_vs_scp_execution_time_s_n"] == 3
    assert row["fcp_vs_scp_execution_time_s"][0] == pytest.approx(100 * 27.5 / 3 / 110, abs=0.01)
    mef.write_table({"r": row}, tmp_path / "t.md")
    assert "| r | 3 | 2 / 3 / 3 / 3 |" in (tmp_path / "t.md").read_text()
    assert "(n = 2)" in (tmp_path / "t.md").read_text()


def test_a_directory_without_results_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["med_eddies_figures.py", str(tmp_path)])
    assert mef.main() == 2
    assert capsys.readouterr().err.count("\n") == 1
