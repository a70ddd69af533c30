"""Experiment path maps (``kind: paths``, Figs. 8, 9, 11, 13/14): which world, which runs, the
panels drawn; a real sweep re-flies its chosen world to the same numbers."""

from __future__ import annotations

import json
import re

import pytest

import auvsim.experiment as ex
from auvsim.experiment.path_maps import choose_world, draw_paths, run_dirs_for_world
from auvsim.figures import load_run
from auvsim.figures.compare import draw_paths_figure
from tests.auvsim.figures import run_dir_helpers as h


def _rows(savings):
    """table2-like rows: OCIP 600 s in every world, FCP 600 - saving."""
    rows = []
    for w, s in enumerate(savings):
        for arm, t in (("ocip", 600.0), ("scp", 590.0), ("fcp", 600.0 - s)):
            rows.append({"run_id": f"w{w:04d}-e00-{arm}", "arm": arm, "world": w, "status": "ok",
                         "reached_goal": True, "execution_time_s": t})  # fmt: skip
    return rows


def test_the_experiments_declare_their_path_maps():
    want = {
        "table2": ("paths_fig8.png", ("ocip", "scp", "fcp")),
        "safety": ("paths_fig9.png", ("sep", "fep")),
        "replanning": ("paths_fig11.png", ("none", "once", "twice")),
        "luxi": ("paths_fig13_14.png", ("sep", "fep")),
    }
    for name, (file, arms) in want.items():
        spec = ex.load_experiment(name)
        (fs,) = [f for f in spec.figures if f.kind == "paths"]
        assert (fs.file, fs.arms, fs.world) == (file, arms, "median")
        again = ex.ExperimentSpec.from_mapping(spec.to_mapping())
        assert again.figures == spec.figures


def test_a_bad_paths_declaration_is_refused():
    base = ex.load_experiment("table2").to_mapping()
    bad = {**base, "figures": [{"kind": "paths", "file": "p.png", "arms": ["fcp", "xyz"]}]}
    with pytest.raises(ValueError, match=r"names unknown arms \['xyz'\]"):
        ex.ExperimentSpec.from_mapping(bad)
    bad = {**base, "figures": [{"kind": "paths", "file": "p.png", "world": "best"}]}
    with pytest.raises(ValueError, match="world must be 'median' or a world index"):
        ex.ExperimentSpec.from_mapping(bad)


def test_the_median_world_is_the_median_paired_saving():
    spec = ex.load_experiment("table2").with_sizes(runs=5)  # first comparison: fcp vs ocip
    fs = next(f for f in spec.figures if f.kind == "paths")
    # Savings 5, 1, 3, 9, -2 s: sorted -2, 1, 3, 5, 9 -> the median 3 s is world 2.
    assert choose_world(spec, _rows([5.0, 1.0, 3.0, 9.0, -2.0]), fs) == 2
    # Four worlds: the lower of the middle two (sorted 1, 3, 7, 9 -> 3 s, world 2).
    assert choose_world(spec.with_sizes(runs=4), _rows([1.0, 7.0, 3.0, 9.0]), fs) == 2
    fixed = ex.ExperimentSpec.from_mapping(
        {**spec.to_mapping(), "figures": [{"kind": "paths", "file": "p.png", "world": 3}]}
    )
    assert choose_world(fixed, _rows([5.0, 1.0, 3.0, 9.0, -2.0]), fixed.figures[0]) == 3


def test_saved_run_directories_are_drawn_without_flying(tmp_path, monkeypatch):
    spec = ex.load_experiment("table2").with_sizes(runs=3)
    for arm in ("ocip", "fcp"):
        h.write_run_dir(tmp_path / "runs" / f"w0001-e00-{arm}")

    def no_flight(*a, **k):
        raise AssertionError("flew a run that was saved")

    monkeypatch.setattr("auvsim.mission.runner.run_from_overrides", no_flight)
    got = run_dirs_for_world(spec, tmp_path, 1, ["ocip", "fcp"])
    assert [(arm, d.name, t.seed) for arm, d, t in got] == [
        ("ocip", "w0001-e00-ocip", 1),
        ("fcp", "w0001-e00-fcp", 1),
    ]


def test_a_sweep_of_another_run_function_draws_no_path_map(tmp_path):
    spec = ex.load_experiment("table2").with_sizes(runs=2)
    (tmp_path / "sweep.json").write_text(json.dumps({"run_fn": "tests.x:synthetic_run"}))
    assert draw_paths(spec, _rows([1.0, 2.0]), spec.figures[-1], tmp_path) is None


def test_panels_share_the_speed_scale_and_draw_every_plan(tmp_path):
    a = load_run(h.write_run_dir(tmp_path / "a"))
    b_dir = h.write_run_dir(tmp_path / "b")
    traj = (b_dir / "trajectory.csv").read_text().splitlines()
    header = traj[0].split(",")
    k = header.index("vg_x")
    rows = [r.split(",") for r in traj[1:]]
    for r in rows:
        r[k] = "0.8"  # run b is slower over ground
    (b_dir / "trajectory.csv").write_text("\n".join([traj[0], *[",".join(r) for r in rows]]))
    b = load_run(b_dir)
    fig = draw_paths_figure([("scp", a), ("fcp", b)], "two runs")
    maps = [ax for ax in fig.axes if ax.get_xlabel() == "east (m)"]
    assert [ax.get_title().split(":")[0] for ax in maps] == ["SCP", "FCP"]
    for ax in maps:
        plans = [x for x in ax.get_children() if re.fullmatch(r"plan-\d+", x.get_gid() or "")]
        assert len(plans) == 3
        flown = next(c for c in ax.collections if c.get_gid() == "flown-path")
        assert flown.get_clim() == pytest.approx((0.8, 1.2))


@pytest.mark.slow
def test_a_real_sweep_reflies_its_median_world_to_the_stored_numbers(tmp_path):
    spec = ex.load_experiment("table2").with_sizes(runs=1)
    ex.run_sweep(spec, tmp_path, backend="serial", progress=False)
    assert (tmp_path / "paths_fig8.png").stat().st_size > 20_000
    for arm in ("ocip", "scp", "fcp"):
        m = json.loads((tmp_path / "maps" / f"w0000-e00-{arm}" / "metrics.json").read_text())
        stored = json.loads((tmp_path / "results" / f"w0000-e00-{arm}.json").read_text())
        assert m["execution_time_s"] == stored["metrics"]["execution_time_s"]
        assert len(m["plans"]) == len(stored["metrics"]["plans"])
    # Drawn again from the kept directories (nothing flown), and the re-flight agrees.
    rows = [{"run_id": f"w0000-e00-{a}", "arm": a, "world": 0, "status": "ok",
             "reached_goal": True, "execution_time_s": json.loads(
                 (tmp_path / "results" / f"w0000-e00-{a}.json").read_text()
             )["metrics"]["execution_time_s"]} for a in ("ocip", "scp", "fcp")]  # fmt: skip
    fig = draw_paths(spec, rows, spec.figures[-1], tmp_path)
    assert "world 0 (seed 0)" in fig.get_suptitle() and "differ" not in fig.get_suptitle()
