"""Issue 11 in the testbed: composed truth currents, bad input, re-sensing, FCP in real seas."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "helpers"))
from acceptance import worlds  # noqa: E402
from sweep_helpers import assert_cli_rejects  # noqa: E402

from auvsim.config.schema import ConfigError, compose
from auvsim.onboard.resense import CoverageMap, ResenseTrigger, unexplored_share
from auvsim.run import prepare
from planner.currents.fields import MovingVortexField, SumCurrent, TidalCurrent, UniformCurrent

EXAMPLE = "models/currents/gridded_example.nc"


def zermelo_time(c, d, speed=1.0) -> float:
    """Closed-form straight-line time in a uniform current (shared/reference/algorithms.md)."""
    c, d = np.asarray(c, float), np.asarray(d, float)
    cd, c2, d2 = c @ d, c @ c, d @ d
    return float((-cd + math.sqrt(cd * cd + (speed**2 - c2) * d2)) / (speed**2 - c2))


# ----------------------------------------------------------------------------- composition
def test_old_uniform_override_keeps_working(tmp_path):
    cfg, world, _ = prepare(
        [
            "scenario=open_water",
            "scenario.current.kind=uniform",
            "scenario.current.velocity=[0.3,0.1]",
        ]
    )
    assert world.current == UniformCurrent((0.3, 0.1)) and world.n_vortices == 0


def test_tide_plus_vortices_is_the_sum_of_the_parts():
    cfg, world, _ = prepare(["scenario=tidal_vortices", "seed=2"])
    assert isinstance(world.current, SumCurrent) and isinstance(world.background, TidalCurrent)
    vort = MovingVortexField(world.times_s, world.vortex_track)
    xy = np.random.default_rng(0).uniform(0, 500, (50, 2))
    for t in (0.0, 333.3, 1200.0):
        np.testing.assert_allclose(
            world.current.velocity(xy, t), vort.velocity(xy, t) + world.background.velocity(xy, t)
        )
    # The tide as configured: M2 0.3 m/s toward 120°, phase 30°, plus S2 0.1 m/s toward 110°, phase 20°.
    m2 = 2 * np.pi / (12.4206012 * 3600)
    s2 = 2 * np.pi / (12.0 * 3600)
    t = 500.0
    a = 0.3 * np.cos(m2 * t - np.deg2rad(30.0))
    b = 0.1 * np.cos(s2 * t - np.deg2rad(20.0))
    expect = a * np.array([np.cos(np.deg2rad(120)), np.sin(np.deg2rad(120))]) + b * np.array(
        [np.cos(np.deg2rad(110)), np.sin(np.deg2rad(110))]
    )
    np.testing.assert_allclose(world.background.velocity(np.zeros(2), t), expect, atol=1e-12)


def test_gridded_example_is_the_file_and_the_prior():
    cfg, world, _ = prepare(["scenario=gridded_example"])
    assert world.current is world.prior  # truth = the ocean model the vehicle carries
    assert world.n_vortices == 0
    v = world.current.velocity(np.array([600.0, 500.0]), 0.0)
    assert 0.05 < np.hypot(*v) < 0.6


def test_coast_shape_silences_the_tide_at_the_shore():
    cfg, world, _ = prepare(
        [
            "scenario=luxi",
            "scenario.current.kind=null",
            "scenario.current.parts=[tide]",
            "scenario.current.tide.constituents=[{name: M2, amplitude_mps: 0.4}]",
            "scenario.current.tide.shape=coast",
            "scenario.current.tide.coast_width_m=100",
        ]
    )
    chart = world.chart
    centres = chart.cell_centres()
    clear = chart.clearance(centres)
    land_edge = centres[(clear > 0) & (clear < 6)][:20]
    open_sea = centres[clear > 300][:20]
    t = 0.0
    assert np.all(np.hypot(*world.current.velocity(land_edge, t).T) < 0.4 * 0.1)
    np.testing.assert_allclose(np.hypot(*world.current.velocity(open_sea, t).T), 0.4 * np.cos(0.0))


# ----------------------------------------------------------------------------- bad input
def _bad(tmp_path):
    return [
        (["scenario=open_water", "scenario.current.kind=null", "scenario.current.parts=[vortices,swell]"],
         "scenario.current.parts: unknown part 'swell'; accepted: vortices, background, tide, gridded"),
        (["scenario=gridded_example", "scenario.current.gridded.file=/no/such.nc"],
         "scenario.current.gridded.file '/no/such.nc' does not exist"),
        (["scenario=tidal_vortices", "scenario.current.tide.constituents.0.amplitude_mps=-0.2"],
         "scenario.current.tide.constituents[0].amplitude_mps must be in [0, inf); got -0.2"),
        (["scenario=gridded_example", "scenario.region=[3000,1000]", "scenario.goal=[2900,900]"],
         "spans x [-197, 1378] m, the region needs [0, 3000] m"),
        (["scenario=gridded_example", "mission.max_time_s=20000"],
         "the mission needs [-200, 20000] s"),
        (["scenario=gridded_example", f"scenario.current.gridded.file={tmp_path / 'novar.nc'}"],
         "no current variables; accepted pairs: uo/vo, ugos/vgos, water_u/water_v, u/v"),
        (["scenario=open_water", "scenario.current.parts=[tide]"],
         "scenario.current.kind and scenario.current.parts are exclusive"),
        (["scenario.sensors.hadcp.model=doppler"],
         "scenario.sensors.hadcp: H-ADCP model 'doppler' unknown; accepted: parameters, beams"),
        (["scenario.sensors.hadcp.n_cells=0"], "scenario.sensors.hadcp.n_cells must be in int [1, 1000]; got 0"),
        (["mission.replan.unexplored=maybe"],
         "mission.replan.unexplored 'maybe' unknown; accepted: auto, on, off"),
    ]  # fmt: skip


def _novar(tmp_path):
    import xarray as xr

    x = np.array([0.0, 2000.0])
    ds = xr.Dataset({"temp": (("y", "x"), np.zeros((2, 2)))}, coords={"x": x, "y": x})
    ds.to_netcdf(tmp_path / "novar.nc")


@pytest.mark.parametrize("case", range(10))
def test_bad_current_input_is_one_line(case, tmp_path):
    _novar(tmp_path)
    overrides, expected = _bad(tmp_path)[case]
    with pytest.raises(ConfigError) as info:
        compose(overrides)
    assert expected in str(info.value), str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("case", [0, 1, 2, 3, 5])
def test_cli_bad_current_input_exit_2_nothing_written(case, tmp_path):
    _novar(tmp_path)
    overrides, expected = _bad(tmp_path)[case]
    assert_cli_rejects(overrides, expected, tmp_path / "run")


# ----------------------------------------------------------------------------- re-sensing
def test_coverage_map_marks_the_beam_footprint():
    cov = CoverageMap(((0.0, 0.0), (1000.0, 1000.0)), cell_m=10.0)
    cov.mark_beam(np.array([100.0, 500.0]), 0.0, 300.0, 50.0)
    assert cov.is_covered(np.array([[105.0, 505.0], [395.0, 545.0], [60.0, 500.0]])).all()
    assert not cov.is_covered(np.array([[455.0, 500.0], [250.0, 565.0], [-5.0, 500.0]])).any()
    # Footprint: a 300 x 100 rectangle with two half-disc caps, area 300·100 + π 50².
    assert cov.covered.sum() * 100.0 == pytest.approx(300 * 100 + np.pi * 50**2, rel=0.03)


def test_unexplored_share_of_the_path_ahead():
    cov = CoverageMap(((0.0, 0.0), (1000.0, 1000.0)), cell_m=10.0)
    cov.mark_beam(np.array([0.0, 500.0]), 0.0, 300.0, 20.0)  # covers x in [0, 320] along y = 500
    path = np.array([[0.0, 500.0], [1000.0, 500.0]])
    assert unexplored_share(path, cov, lookahead_m=400.0) == pytest.approx(0.2, abs=0.02)
    assert unexplored_share(path, cov, lookahead_m=300.0) == 0.0
    trig = ResenseTrigger(True, share=0.1, max_interval_s=300.0, lookahead_m=400.0, min_gap_s=60.0)
    assert not trig.due(30.0, 0.0, path, cov)  # too soon after the plan
    assert trig.due(61.0, 0.0, path, cov) and trig.last_reason.startswith("unexplored")
    assert not ResenseTrigger(True, 0.3, 300.0, 400.0).due(100.0, 0.0, path, cov)
    assert ResenseTrigger(True, 0.3, 300.0, 400.0).due(300.0, 0.0, path, cov)  # max interval
    assert not ResenseTrigger(False, 0.0, 1.0, 400.0).due(300.0, 0.0, path, cov)


def test_resense_is_on_for_luxi_and_off_for_the_open_water_tables():
    from auvsim.mission.loop import Mission

    for name, on in (("luxi", True), ("open_water", False), ("replanning", False)):
        cfg, world, _ = prepare([f"scenario={name}"])
        assert Mission(cfg, world).resense.enabled is on


# ----------------------------------------------------------------------------- acceptance
@pytest.mark.slow
@pytest.mark.parametrize(
    "velocity", [(0.3, 0.1), (-0.45, 0.2), (0.0, -0.5), (0.35, 0.35)], ids=lambda v: str(v)
)
def test_fcp_in_a_uniform_current_expects_zermelo_and_flies_it(velocity):
    """Through the whole chain (H-ADCP -> mean-flow filter -> forecast -> DE -> hull)."""
    from auvsim.mission.runner import run_from_overrides

    m = run_from_overrides(
        [
            "scenario=open_water",
            "planner=fcp",
            "scenario.current.kind=uniform",
            f"scenario.current.velocity=[{velocity[0]},{velocity[1]}]",
        ]
    )
    closed = zermelo_time(velocity, (400.0, 350.0))
    assert m["reached_goal"]
    assert m["expected_time_s"] == pytest.approx(closed, rel=0.01)
    assert m["sim_time_s"] == pytest.approx(closed, rel=0.03)


def test_kalman_forecast_carries_the_background_and_the_snapshot_freezes_it():
    from auvsim.mission.loop import Mission
    from auvsim.onboard.current_sensing import CurrentSensing

    cfg, world, _ = prepare(["scenario=tidal_vortices", "seed=1"])
    mission = Mission(cfg, world)
    mission._presense()
    cs: CurrentSensing = mission.currents
    assert cs.estimate_mean_flow and cs.mean_flow.n_updates == 20
    truth0 = world.background.velocity(np.zeros(2), 0.0)
    est = cs.forecast_background(0.0)
    # The pre-departure estimate of the tide: within 4 standard deviations (about 2 cm/s).
    sd = cs.mean_flow.velocity_std(0.0)
    assert np.all(np.abs(est.velocity(np.zeros(2), 0.0) - truth0) < 4 * sd + 1e-3)
    ob = mission.onboard
    fc = ob.forecast(ob.obstacle_tracker.tracks, ob.vortex_tracker.tracks, 0.0)
    xy = np.array([[250.0, 250.0], [100.0, 400.0]])
    from planner.forecast.providers import kalman_forecast

    bare = kalman_forecast(
        ob.obstacle_tracker.tracks,
        ob.vortex_tracker.tracks,
        0.0,
        ob.forecast.settings,
    )
    for t in (0.0, 600.0):
        np.testing.assert_allclose(
            fc.current.velocity(xy, t), bare.current.velocity(xy, t) + est.velocity(xy, t)
        )
    frozen = cs.forecast_background(0.0, frozen=True)
    np.testing.assert_allclose(frozen.velocity(xy, 900.0), est.velocity(xy, 0.0))


@pytest.mark.slow
def test_tidal_stream_plus_vortices_fcp_expects_what_it_flies():
    """FCP's expected time within 3 % of the flown time on seeds 0-9 (issue 11 acceptance;
    seeds 0-2 unless ``AUVSIM_ACCEPTANCE=full``)."""
    from auvsim.mission.runner import run_from_overrides

    ratios = []
    for seed in worlds(full=10, default=3):
        m = run_from_overrides(["scenario=tidal_vortices", "planner=fcp", f"seed={seed}"])
        assert m["reached_goal"], m["failure"]
        ratios.append(m["expected_time_s"] / m["execution_time_s"] - 1.0)
    assert np.max(np.abs(ratios)) <= 0.03, ratios


@pytest.mark.slow
def test_luxi_fcp_median_expected_over_flown_within_3_percent():
    """Seeds 0-9 with re-sensing for the unexplored water (issue 11 acceptance; seeds 0-2
    unless ``AUVSIM_ACCEPTANCE=full``)."""
    from auvsim.mission.runner import run_from_overrides

    errs, replans = [], []
    for seed in worlds(full=10, default=3):
        m = run_from_overrides(["scenario=luxi", "planner=fcp", f"seed={seed}"])
        assert m["reached_goal"], m["failure"]
        errs.append(abs(m["expected_time_s"] / m["execution_time_s"] - 1.0))
        replans.append(m["replans"])
    assert np.median(errs) <= 0.03, errs
    assert min(replans) >= 1  # re-sensing fires on every seed (it never did with no tracks)


@pytest.mark.slow
def test_gridded_example_flies_end_to_end_from_the_cli(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "auvsim.run", "scenario=gridded_example", "quiet=true",
         f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    import json

    m = json.loads((out / "metrics.json").read_text())
    assert m["reached_goal"]
    assert m["expected_time_s"] == pytest.approx(m["execution_time_s"], rel=0.02)


@pytest.mark.slow
def test_beam_hadcp_mission_tracks_the_vortices_and_the_tide():
    from auvsim.mission.loop import Mission

    cfg, world, _ = prepare(
        ["scenario=tidal_vortices", "seed=0", "scenario.sensors.hadcp.model=beams"]
    )
    mission = Mission(cfg, world)
    m = mission.run()
    assert m["reached_goal"]
    truth0 = world.background.velocity(np.zeros(2), 0.0)
    assert np.all(np.abs(mission.currents.mean_flow.x[:2] - truth0) < 0.05)
    # Every vortex track sits on a true vortex (within 20 m) at the end of the run.
    t = mission.onboard.vortex_tracker.t_s
    truth = world.vortex_states(t)
    for tr in mission.onboard.vortex_tracker.tracks:
        assert np.min(np.hypot(*(truth[:, :2] - tr.position).T)) < 20.0
    assert m["expected_time_s"] == pytest.approx(m["execution_time_s"], rel=0.05)


def test_mark_beam_covers_exactly_the_cells_within_the_footprint():
    """The windowed update equals the footprint test on every centre of the grid (beams
    inside, across the edge and off the grid; zero range)."""
    from auvsim.onboard.resense import CoverageMap

    rng = np.random.default_rng(3)
    for _ in range(60):
        cov = CoverageMap(((0.0, 0.0), (1500.0, 1200.0)), cell_m=20.0)
        a = rng.uniform(-200.0, 1700.0, 2)
        heading, reach, half = rng.uniform(-np.pi, np.pi), rng.choice([0.0, 150.0, 400.0]), 45.0
        cov.mark_beam(a, heading, reach, half)
        b = a + reach * np.array([np.cos(heading), np.sin(heading)])
        ap = cov._centres - a
        ab = b - a
        u = np.clip((ap @ ab) / (ab @ ab), 0.0, 1.0) if reach > 0 else np.zeros(cov.shape)
        d = ap - u[..., None] * ab
        expected = np.hypot(d[..., 0], d[..., 1]) <= half
        np.testing.assert_array_equal(cov.covered, expected)
