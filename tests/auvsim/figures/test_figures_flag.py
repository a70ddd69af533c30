"""``figures=true`` on ``python -m auvsim.run``: the run directory gets map.png and
timeline.png drawn from its own plans.json and truth.json."""

from __future__ import annotations

import json
import subprocess
import sys

from auvsim.config.prepare import OUTPUT_FILES


def test_figures_true_draws_the_run_figures(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "auvsim.run", "scenario=open_water", "seed=1", "quiet=true",
           "mission.record=false", "figures=true", f"hydra.run.dir={out}"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == str(out) and "figures:" not in proc.stderr
    names = {p.name for p in out.iterdir()}
    assert {"map.png", "timeline.png", "plans.json", "truth.json"} <= names <= set(OUTPUT_FILES)
    m = json.loads((out / "metrics.json").read_text())
    plans = json.loads((out / "plans.json").read_text())["plans"]
    assert [p["trigger"] for p in plans] == [p["trigger"] for p in m["plans"]]
    # overwrite=true removes the old run's figures with its other files before flying again.
    (out / "map.png").write_bytes(b"stale")
    again = [c for c in cmd if c != "figures=true"] + ["overwrite=true"]
    proc = subprocess.run(again, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert not (out / "map.png").exists() and not (out / "timeline.png").exists()
    assert (out / "plans.json").is_file()
