"""The pinned experiment (issue 23, item 3): ``experiment=paper`` at 2 worlds x 1 execution per
part with the real mission must give the stored numbers, every one but the CPU and wall
times. A commit that moves a result regenerates the file on purpose with
``python tests/helpers/pinned_paper.py``.

Floats are compared to 1e-9 relative: the runs are deterministic, but numba's cached kernels
can differ in the last bits between two builds (two checkouts of one commit on this machine
gave metrics 1e-14 apart); anything a planner or a world changes moves them by far more.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests" / "helpers"))
from pinned_paper import STORED, pinned_numbers  # noqa: E402

REL = 1e-9


def differences(got, want, path="") -> list[str]:
    """Every place where ``got`` and ``want`` differ (floats to ``REL``)."""
    if isinstance(want, dict) and isinstance(got, dict):
        out = [f"{path}.{k}: missing" for k in want if k not in got]
        out += [f"{path}.{k}: unexpected" for k in got if k not in want]
        for k in want.keys() & got.keys():
            out += differences(got[k], want[k], f"{path}.{k}")
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{path}: {len(got)} items, stored {len(want)}"]
        return [
            d
            for i, (g, w) in enumerate(zip(got, want, strict=True))
            for d in differences(g, w, f"{path}[{i}]")
        ]
    both_float = isinstance(want, float) and isinstance(got, (int, float))
    if (
        both_float
        and not isinstance(got, bool)
        and math.isclose(got, want, rel_tol=REL, abs_tol=1e-12)
    ):
        return []
    return [] if got == want else [f"{path}: {got!r}, stored {want!r}"]


def test_differences_see_a_moved_number():
    want = {"a": [1.0, {"b": 2}], "c": "x"}
    assert differences(json.loads(json.dumps(want)), want) == []
    assert differences({"a": [1.0 + 1e-15, {"b": 2}], "c": "x"}, want) == []
    assert differences({"a": [1.000001, {"b": 2}], "c": "x"}, want) == [
        ".a[0]: 1.000001, stored 1.0"
    ]
    assert differences({"a": [1.0, {"b": 3}], "c": "x"}, want) == [".a[1].b: 3, stored 2"]


@pytest.mark.slow
def test_pinned_paper_experiment_gives_the_stored_numbers(tmp_path):
    want = json.loads(STORED.read_text(encoding="utf-8"))
    got = pinned_numbers(tmp_path / "paper")
    diff = differences(got, want)
    assert not diff, f"{len(diff)} numbers moved, first: {diff[:8]}"
    # What the file pins: every part, every arm, energy beside time.
    assert set(got["parts"]) == {"table2", "safety", "replanning", "luxi"}
    assert len(got["parts"]["replanning"]["rows"]) == 2 * 4
    assert all(r["energy_j"] > 0 for p in got["parts"].values() for r in p["rows"])
