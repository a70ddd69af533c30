"""scripts/med_eddies_figures.py: the experiment=med_eddies table from its per-run records."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "scripts"))

import med_eddies_figures as mef  # noqa: E402


def _record(tmp: Path, seed: int, arm: str, time_s: float, expected_s: float, drift: float):
    metrics = {
        "execution_time_s": time_s, "expected_time_s": expected_s, "energy_j": 10.0 * time_s,
        "reached_goal": True, "displacement_delta": drift,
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
    mef.write_table(rows, tmp_path / "t.md")
    assert "| 1 m/s, route 1 | 2 | +7.4 %" in (tmp_path / "t.md").read_text()


def test_a_directory_without_results_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["med_eddies_figures.py", str(tmp_path)])
    assert mef.main() == 2
    assert capsys.readouterr().err.count("\n") == 1
