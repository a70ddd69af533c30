"""Fig. 12 the paper's way (issue 23, item 4): the trigger arm and the grid over the
re-planning parameters, with the paper's 6.8 % placed on the grid."""

from __future__ import annotations

import sys
from pathlib import Path

from auvsim import experiment as ex
from auvsim.experiment.summary import paper_saving_cells

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests" / "helpers"))
from synthetic_mission import synthetic_run  # noqa: E402


def test_replanning_flies_the_eq35_trigger_against_the_paper_figure():
    spec = ex.load_experiment("replanning")
    assert spec.arm_names == ("none", "once", "twice", "trigger")
    trigger = next(a for a in spec.arms if a.name == "trigger")
    assert trigger.overrides == ("mission.replan.mode=trigger",)
    c = next(c for c in spec.comparisons if c.treatment == "trigger")
    assert (c.reference, c.metric, c.paper_saving_pct) == ("none", "execution_time_s", 6.8)


def test_grid_axes_are_the_unspecified_replanning_parameters():
    spec = ex.load_experiment("replanning_grid")
    assert [a.key for a in spec.grid] == [
        "mission.replan.trigger_trace_m2",
        "planner.reuse_rate",
        "planner.interval_s",
    ]
    assert len(spec.cells) == 27 and len(ex.plan_runs(spec)) == 27 * 10 * 3


def test_paper_saving_is_placed_on_the_cells_whose_interval_holds_it():
    def cell(v, lo, hi):
        comp = {"saving_lo_pct": lo, "saving_hi_pct": hi}
        return {"values": {"S": v}, "comparisons": [comp]}

    cells = [cell(25, 1.0, 5.0), cell(100, 4.0, 9.0), cell(400, 6.8, 7.0), cell(800, None, None)]
    assert paper_saving_cells(cells, 0, 6.8) == [{"S": 100}, {"S": 400}]


def test_grid_summary_names_where_the_paper_figure_is_met(tmp_path):
    spec = ex.load_experiment("replanning_grid").with_sizes(runs=3)
    spec = ex.ExperimentSpec.from_mapping(
        {**spec.to_mapping(), "grid": {"planner.reuse_rate": [0.1, 0.3]}}
    )
    ex.run_sweep(spec, tmp_path, run_fn=synthetic_run, backend="serial", progress=False)
    md = (tmp_path / "summary.md").read_text(encoding="utf-8")
    lines = [ln for ln in md.splitlines() if ln.startswith("The paper's saving (6.8 %)")]
    assert len(lines) == 2  # trigger vs none and twice vs none
    assert all("of 2 cells" in ln for ln in lines)
