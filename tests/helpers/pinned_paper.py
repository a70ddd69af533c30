"""The pinned experiment: ``experiment=paper`` at 2 worlds x 1 execution per part, flown
serially with the real mission, reduced to every number but the CPU and wall times.

    python tests/helpers/pinned_paper.py     # rewrite tests/auvsim/experiment/data/pinned_paper.json

A change that moves a result moves these numbers; its commit updates the stored file on
purpose (``tests/auvsim/experiment/test_pinned_paper.py`` compares them).
"""

from __future__ import annotations

import csv
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
STORED = ROOT / "tests" / "auvsim" / "experiment" / "data" / "pinned_paper.json"
WORLDS, EXECUTIONS = 2, 1


def _value(text: str) -> Any:
    """A results.csv cell as the number, boolean, None or text it holds."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def _no_cpu(summary: dict) -> dict:
    """A part's summary without the entries that measure the machine (CPU metrics)."""
    out = dict(summary)
    out["means"] = [m for m in summary["means"] if "cpu" not in m["metric"]]
    out["comparisons"] = [c for c in summary["comparisons"] if "cpu" not in c["metric"]]
    return out


def pinned_numbers(out_dir: Path) -> dict[str, Any]:
    """Fly the pinned experiment into ``out_dir``; its rows and summaries without timings."""
    from omegaconf import OmegaConf

    from auvsim import experiment as ex
    from auvsim.experiment import paper

    experiment = OmegaConf.to_container(OmegaConf.load(ex.spec.EXPERIMENT_DIR / "paper.yaml"))
    report = paper.run_paper(
        experiment, out_dir, backend="serial", workers=1, runs=WORLDS,
        executions=EXECUTIONS, progress=False, figures=False,
    )  # fmt: skip
    pinned: dict[str, Any] = {"worlds": WORLDS, "executions": EXECUTIONS, "parts": {}}
    for e in report["experiments"]:
        with open(out_dir / e["experiment"] / "results.csv", newline="", encoding="utf-8") as fh:
            rows = [
                {k: _value(v) for k, v in r.items() if k not in ex.TIMING_COLUMNS}
                for r in csv.DictReader(fh)
            ]
        pinned["parts"][e["experiment"]] = {
            "rows": sorted(rows, key=lambda r: r["run_id"]),
            "summary": _no_cpu(e["summary"]),
        }
    return json.loads(json.dumps(pinned))  # the JSON form: what the stored file holds


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="pinned_paper_") as tmp:
        numbers = pinned_numbers(Path(tmp) / "paper")
    STORED.write_text(json.dumps(numbers, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {STORED}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
