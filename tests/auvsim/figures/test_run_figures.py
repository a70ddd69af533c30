"""The run figures read from a hand-made run directory: every layer is checked against the
numbers it must draw (the artists' own data), not just that a PNG exists."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from matplotlib.collections import LineCollection

import auvsim.figures as figures
from auvsim.figures import data as figdata
from auvsim.figures.__main__ import main
from auvsim.figures.map import FLOWN_STEP, draw_map, nice_length
from auvsim.figures.timeline import draw_timeline
from tests.auvsim.figures import run_dir_helpers as h


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return figdata.load_run(h.write_run_dir(tmp_path_factory.mktemp("run")))


@pytest.fixture(scope="module")
def map_ax(run):
    return draw_map(run).axes[0]


@pytest.fixture(scope="module")
def timeline_axes(run):
    return draw_timeline(run).axes


def by_gid(ax, prefix: str) -> list:
    """Every artist of ``ax`` whose gid is ``prefix`` or starts with ``prefix-``."""
    return [
        a
        for a in ax.get_children()
        if (a.get_gid() or "") == prefix or (a.get_gid() or "").startswith(prefix + "-")
    ]


def plan_lines(ax) -> list:
    """The plans' path lines (gid ``plan-<k>``)."""
    return [a for a in ax.get_children() if re.fullmatch(r"plan-\d+", a.get_gid() or "")]


def test_every_plan_is_drawn_numbered_with_its_path_and_trigger(run, map_ax):
    plans = plan_lines(map_ax)
    assert sorted(a.get_gid() for a in plans) == ["plan-0", "plan-1", "plan-2"]
    for a in plans:
        k = int(a.get_gid().split("-")[1])
        np.testing.assert_allclose(np.column_stack(a.get_data()), run.plans[k]["path"])
        assert f"plan {k + 1}: " in a.get_label()
    labels = {a.get_gid(): a.get_text() for a in by_gid(map_ax, "plan-label")}
    assert labels == {"plan-label-0": "1", "plan-label-1": "2", "plan-label-2": "3"}
    legend = [a.get_label() for a in plans]
    assert "departure, t = 0 s, expects 330 s" in legend[0]
    assert "trigger, rest kept, t = 200 s" in legend[2]
    assert plans[2].get_linestyle() == ":"  # a kept rest is dotted


def test_map_png_is_the_figure_with_the_plans(tmp_path, monkeypatch):
    """draw_run_figures saves the map drawn with the plans (the mutation 'map.png without the
    plans' fails here)."""
    saved = {}
    real = figures.save_png

    def spy(fig, path, dpi=figures.DPI):
        saved[path.name] = fig
        real(fig, path, dpi)

    monkeypatch.setattr(figures, "save_png", spy)
    paths = figures.draw_run_figures(h.write_run_dir(tmp_path / "r"))
    assert [p.name for p in paths] == ["map.png", "timeline.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    ax = saved["map.png"].axes[0]
    assert len(plan_lines(ax)) == 3


def test_onboard_tracks_are_two_sigma_ellipses_at_the_plan_time(run, map_ax):
    (lc,) = by_gid(map_ax, "onboard-tracks-0")
    assert isinstance(lc, LineCollection)
    vortex, obstacle = lc.get_segments()
    P = np.array(h.TRACK_COV)
    d = obstacle - np.array(h.TRACK_XY)
    maha = np.einsum("ni,ij,nj->n", d, np.linalg.inv(P), d)
    np.testing.assert_allclose(maha, 4.0, rtol=1e-9)  # Mahalanobis distance 2
    # Plan 2's vortex track is 20 m further north (0.1 m/s over 200 s): semi-axes 10 and 8 m.
    v2 = by_gid(map_ax, "onboard-tracks-2")[0].get_segments()[0]
    np.testing.assert_allclose(v2[:, 1].max() - v2[:, 1].min(), 16.0, rtol=1e-3)
    np.testing.assert_allclose(v2[:, 1].mean(), 320.0, atol=0.5)
    assert len(by_gid(map_ax, "onboard-tracks")) == 3


def test_truth_tracks_current_chart_and_markers(run, map_ax):
    (vort,) = [a for a in by_gid(map_ax, "true-vortex-0") if a.get_gid() == "true-vortex-0"]
    x, y = vort.get_data()
    np.testing.assert_allclose(y[[0, -1]], [300.0, 300.0 + 0.1 * 300.0])
    (obst,) = by_gid(map_ax, "true-obstacle-0")
    np.testing.assert_allclose(np.column_stack(obst.get_data())[0], h.OBSTACLE_XY)
    (q,) = by_gid(map_ax, "current-at-departure")
    np.testing.assert_allclose(q.U, 0.2)
    # v = 0.01 x-index on the 12-node grid, every second node drawn.
    ix = np.rint((q.X - 500 / 24) / (500 / 12)).astype(int)
    np.testing.assert_allclose(q.V, 0.01 * ix)
    # No arrow inside the static zone (300, 180) r 40 (land for the figure).
    assert np.all(np.hypot(q.X - 300.0, q.Y - 180.0) > 40.0)
    np.testing.assert_allclose(q.get_array(), np.hypot(0.2, 0.01 * ix))  # coloured by speed
    assert set(ix) == set(range(0, 12, 2))
    (zone,) = by_gid(map_ax, "static-zones")
    assert zone.center == (300.0, 180.0) and zone.radius == 40.0
    (land,) = by_gid(map_ax, "land")
    water = np.asarray(run.chart.water) > 0
    np.testing.assert_array_equal(np.isnan(land.get_array().filled(np.nan)), water)
    (start,) = by_gid(map_ax, "start")
    (goal,) = by_gid(map_ax, "goal")
    assert np.column_stack(start.get_data()).tolist() == [[50.0, 50.0]]
    assert np.column_stack(goal.get_data()).tolist() == [[450.0, 400.0]]
    assert map_ax.get_aspect() == 1.0 and map_ax.get_ylabel() == "north (m)"


def test_flown_path_replans_and_emergency(run, map_ax):
    (flown,) = by_gid(map_ax, "flown-path")
    segs = flown.get_segments()
    # Every FLOWN_STEP-th row: 3001 rows -> 601 points -> 600 segments, from start to end.
    assert len(segs) == -(-h.N_ROWS // FLOWN_STEP) - 1 == 600
    np.testing.assert_allclose(segs[0][0], [50.0, 50.0])
    np.testing.assert_allclose(segs[-1][1], [50.0 + 1.2 * h.ARRIVAL_S, 50.0])
    np.testing.assert_allclose(flown.get_array(), 1.2)  # speed over ground 1 + 0.2 m/s
    (re,) = by_gid(map_ax, "replan-points")
    np.testing.assert_allclose(np.column_stack(re.get_data()), [[150.0, 50.0], [250.0, 50.0]])
    (ev,) = by_gid(map_ax, "emergency-0")
    np.testing.assert_allclose(np.column_stack(ev.get_data())[-1], [234.0, 30.0])


@pytest.mark.parametrize(("span", "bar"), [(500, 100), (1500, 250), (1200, 200), (80, 10)])
def test_scale_bar_is_a_round_fifth_of_the_width(span, bar):
    assert nice_length(span) == bar


def test_scale_bar_and_north_arrow_on_the_map(map_ax):
    (bar,) = by_gid(map_ax, "scale-bar")
    assert bar.txt_label.get_text() == "100 m"
    (north,) = by_gid(map_ax, "north-arrow")
    assert north.get_text() == "N"


def test_timeline_panels_draw_the_run(run, timeline_axes):
    speed, clear, expected, cpu = timeline_axes
    (sog,) = by_gid(speed, "speed-over-ground")
    np.testing.assert_allclose(sog.get_ydata(), 1.2)
    (cl,) = by_gid(clear, "obstacle-clearance")
    x = 50.0 + 1.2 * np.asarray(cl.get_xdata())
    np.testing.assert_allclose(cl.get_ydata(), np.hypot(x - 200.0, 10.0) - 5.0, atol=2e-5)
    (thr,) = by_gid(clear, "safety-threshold")
    assert thr.get_ydata()[0] == 2.0
    (exp,) = by_gid(expected, "plan-expected-time")
    np.testing.assert_allclose(exp.get_offsets(), np.column_stack((h.PLAN_TIMES, h.PLAN_EXPECTED)))
    (left,) = by_gid(expected, "time-left")
    np.testing.assert_allclose(left.get_ydata(), h.ARRIVAL_S - np.array(h.PLAN_TIMES))
    bars = by_gid(cpu, "planning-cpu")
    assert [b.get_height() for b in bars] == list(h.PLAN_CPU)
    np.testing.assert_allclose([b.get_x() + 0.5 * b.get_width() for b in bars], h.PLAN_TIMES)


def test_nearest_clearance_takes_the_nearest_obstacle():
    times = np.array([0.0, 10.0])
    obst = np.array([[[0.0, 0.0, 0, 0], [100.0, 0.0, 0, 0]], [[0.0, 10.0, 0, 0], [100.0, 0, 0, 0]]])
    d = figdata.nearest_clearance([0.0, 5.0], [90.0, 0.0], [0.0, 0.0], times, obst, [1.0, 2.0])
    np.testing.assert_allclose(d, [8.0, 4.0])  # 10 - 2 (the second); |(0, 5)| - 1 (the first)


def test_cli_refuses_a_directory_without_the_run_files(tmp_path, capsys):
    (tmp_path / "config.yaml").write_text("seed: 0\n")
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lacks metrics.json, trajectory.csv, plans.json, truth.json" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["config.yaml"]
    assert main([str(tmp_path / "nowhere")]) == 2
    assert "is not a run directory" in capsys.readouterr().err


def test_cli_names_an_unreadable_file(tmp_path, capsys):
    run_dir = h.write_run_dir(tmp_path / "r")
    (run_dir / "plans.json").write_text("{not json")
    assert main([str(run_dir)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: cannot read {run_dir / 'plans.json'}: JSONDecodeError")
    assert not (run_dir / "map.png").exists()


def test_cli_writes_both_figures(tmp_path, capsys):
    run_dir = h.write_run_dir(tmp_path / "r")
    assert main([str(run_dir), "--out", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["map.png", "timeline.png"]
    assert json.loads((run_dir / "metrics.json").read_text())["replans"] == 2


def test_a_run_stopped_before_its_first_row_still_draws(tmp_path):
    """A divergence at departure leaves a header-only trajectory.csv: both figures draw it
    (no flown path, no warning), the plans still there."""
    run_dir = h.write_run_dir(tmp_path / "r")
    header = (run_dir / "trajectory.csv").read_text().splitlines()[0]
    (run_dir / "trajectory.csv").write_text(header + "\n")
    run = figdata.load_run(run_dir)
    assert run.traj["x"].shape == (0,)
    ax = draw_map(run).axes[0]
    assert len(by_gid(ax, "flown-path")[0].get_segments()) == 0
    assert len(plan_lines(ax)) == 3
    assert len(draw_timeline(run).axes) == 4
