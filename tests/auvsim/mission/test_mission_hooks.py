"""The hooks of main re-attached to the Fig. 1 mission loop (the house/main integration).

Each test fails if one hook is lost: the builder's planner settings
(``auvsim.config.planner_settings.planner_settings``), the beam H-ADCP's measurement covariances on
their way to the vortex tracker, the re-sensing trigger in the re-plan decision, and the
``left_region`` failure of the loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.config.planner_settings import planner_settings
from auvsim.config.prepare import prepare
from auvsim.mission.loop import Mission
from auvsim.onboard.builder import build_onboard
from planner.interfaces import PlanRequest, PlanResult


def test_the_builder_takes_every_planner_key_through_planner_config():
    cfg, world, _ = prepare(
        [
            "scenario=open_water",
            "planner.optimizer=paper",
            "planner.lattice_spacing_m=35",
            "planner.testbed_population=12",
            "planner.testbed_iterations=7",
            "planner.polish_iterations=0",
            "planner.strategy=rand1",
        ]
    )
    built = build_onboard(cfg, world).planner.settings
    assert built == planner_settings(cfg.planner, float(cfg.scenario.speed_mps))
    assert built.optimizer == "paper" and built.de.strategy == "rand1"
    assert built.testbed.lattice_spacing_m == 35.0
    assert (built.testbed.de.population, built.testbed.de.iterations) == (12, 7)
    assert built.testbed.polish.iterations == 0


class CovSpy:
    """A vortex tracker that records the measurement covariances of every scan."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.scans: list[tuple[np.ndarray, np.ndarray | None]] = []

    @property
    def tracks(self):
        return self.inner.tracks

    def step(self, t_s, measurements, in_view=None, measurement_covs=None):
        self.scans.append((np.asarray(measurements), measurement_covs))
        self.inner.step(t_s, measurements, in_view, measurement_covs=measurement_covs)


@pytest.mark.parametrize("model", ["beams", "parameters"])
def test_the_hadcp_scan_model_and_its_covariances_reach_the_vortex_tracker(model):
    cfg, world, _ = prepare(
        ["scenario=tidal_vortices", "seed=0", f"scenario.sensors.hadcp.model={model}"]
    )
    onboard = build_onboard(cfg, world)
    spy = onboard.vortex_tracker = CovSpy(onboard.vortex_tracker)
    mission = Mission(cfg, world, onboard=onboard)
    mission._presense()
    assert len(spy.scans) == int(cfg.mission.presense_s / cfg.scenario.sensors.hadcp.period_s)
    with_rows = [(z, c) for z, c in spy.scans if len(z)]
    assert with_rows  # the pre-departure sweep sees vortices
    if model == "parameters":  # the tracker's own noise (Sec. 5.1 variances)
        assert all(c is None for _, c in spy.scans)
    else:  # one (4, 4) covariance per fitted vortex row, from the beam fit
        for z, c in with_rows:
            assert c is not None and c.shape == (len(z), 4, 4)
            assert np.all(np.linalg.eigvalsh(c) > 0)


@pytest.mark.parametrize(("unexplored", "due"), [("on", True), ("off", False)])
def test_an_old_plan_with_resensing_on_is_a_replan_trigger(unexplored, due):
    """luxi: no track before the pre-departure sensing, so Eq. 35 cannot fire; only the
    re-sensing rule (plan older than ``max_interval_s``) can."""
    cfg, world, _ = prepare(
        ["scenario=luxi", "mission.replan.mode=trigger", f"mission.replan.unexplored={unexplored}"]
    )
    mission = Mission(cfg, world)
    assert mission.resense.enabled is due
    late = float(cfg.mission.replan.max_interval_s) + 1.0
    assert mission._replan_due(late) is due
    assert not mission._replan_due(1.0)  # a fresh plan: neither rule


class SouthPlanner:
    """Plans due south from wherever it is, out of the region (a stub PathPlanner)."""

    def plan(self, request: PlanRequest) -> PlanResult:
        a = np.asarray(request.start_xy, float)
        path = a + np.linspace(0.0, 1.0, 51)[:, None] * np.array([0.0, -200.0])
        return PlanResult(
            path=path,
            control_points=path[10:50:10],
            expected_time_s=200.0,
            feasible=True,
            population=None,
            costs=None,
            cpu_s=0.0,
            n_evaluations=1,
            message="south",
        )


def test_the_loop_ends_with_left_region_when_the_hull_leaves_the_chart():
    cfg, world, _ = prepare(
        ["scenario=open_water", "scenario.current.kind=none", "mission.record=false"]
    )
    onboard = build_onboard(cfg, world)
    onboard.planner = SouthPlanner()
    m = Mission(cfg, world, onboard=onboard).run()
    assert m["failure"].startswith("left_region: at t = ")
    assert m["failure"].endswith("outside [0, 500] x [0, 500]")
    # The start is 50 m north of the edge; at about 1 m/s, after turning from the goal's
    # heading to south (the loop ends at the first row outside, so t is that row's time).
    t_out = float(m["failure"].split("t = ")[1].split(" s")[0])
    assert 50.0 < t_out < 120.0
    assert m["sim_time_s"] == pytest.approx(t_out, abs=1.0)
    assert not m["reached_goal"] and math.isfinite(m["execution_time_s"])
