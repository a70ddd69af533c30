"""plans.json and truth.json: what a run keeps for its figures (auvsim.mission.plan_record)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from auvsim.mission.plan_record import PLAN_FILES, TRUTH_SAMPLE_S, PlanRecord
from planner.tracking.tracks import Track


def _track(track_id: int, t_s: float, x, P, q: float = 0.0) -> Track:
    x, P = np.asarray(x, float), np.asarray(P, float)
    x.flags.writeable = P.flags.writeable = False
    return Track(track_id, t_s, x, P, True, 5, 0, 5, q=q)


def test_tracks_are_predicted_to_the_plan_time():
    """A track last scanned 10 s before the plan: CV prediction (Eq. 20-24) with q = 0 moves
    the mean by v T and adds T² var(v) to the position variance: 1 + 100 * 0.01 = 2 m²."""
    rec = PlanRecord()
    tr = _track(7, 90.0, [10.0, 20.0, 0.5, -0.25], np.diag([1.0, 1.0, 0.01, 0.01]))
    fresh = _track(8, 100.0, [0.0, 0.0, 0.0, 0.0], np.diag([4.0, 9.0, 1.0, 1.0]))
    result = SimpleNamespace(feasible=True, expected_time_s=123.0, cpu_s=0.5,
                             path=np.array([[0.0, 0.0], [1.0, 1.0]]))  # fmt: skip
    forecast = SimpleNamespace(
        kind="kalman", no_fly_at=lambda t: (np.array([[15.0, 17.5]]), np.array([9.0]))
    )
    rec.add_plan(100.0, np.array([1.0, 2.0]), result, "trigger", forecast, [], [tr, fresh])
    rec.add_emergency(120.0, np.array([3.0, 4.0]), 2, np.array([[3.0, 4.0], [5.0, 6.0]]))
    (p,) = rec.to_dict()["plans"]
    a, b = p["forecast"]["obstacle_tracks"]
    assert a["id"] == 7 and a["x"][:2] == [15.0, 17.5]
    np.testing.assert_allclose(a["position_cov"], [[2.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(b["position_cov"], [[4.0, 0.0], [0.0, 9.0]])  # no gap
    assert p["forecast"]["no_fly_radius_m"] == [9.0] and p["forecast"]["vortex_tracks"] == []
    assert (p["t_s"], p["trigger"], p["expected_time_s"], p["cpu_s"]) == (100.0, "trigger", 123.0,
                                                                          0.5)  # fmt: skip
    assert rec.emergencies == [
        {"t_s": 120.0, "xy": [3.0, 4.0], "obstacle": 2, "path": [[3.0, 4.0], [5.0, 6.0]]}
    ]
    infeasible = SimpleNamespace(feasible=False, expected_time_s=np.inf, cpu_s=0.1, path=None)
    rec.add_plan(130.0, np.zeros(2), infeasible, "trigger", None, [], [])
    assert rec.plans[1]["expected_time_s"] is None and rec.plans[1]["path"] == []


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    from auvsim.mission.runner import run_from_overrides

    run_dir = tmp_path_factory.mktemp("dyn")
    over = ["scenario=dynamic_obstacles", "planner=fcp", "seed=0", "mission.record=false"]
    metrics = run_from_overrides(over, run_dir)
    return run_dir, metrics


def test_a_run_saves_every_plan_and_the_truth(flown):
    from auvsim.config.prepare import prepare

    run_dir, metrics = flown
    assert all((run_dir / n).is_file() for n in PLAN_FILES)
    plans = json.loads((run_dir / "plans.json").read_text())["plans"]
    assert [(p["t_s"], p["cpu_s"], p["trigger"]) for p in plans] == [
        (m["t_s"], m["cpu_s"], m["trigger"]) for m in metrics["plans"]
    ]
    first = np.asarray(plans[0]["path"])
    np.testing.assert_allclose(first[0], [50.0, 50.0], atol=1e-3)
    assert plans[0]["forecast"]["kind"] == "kalman"
    cfg, world, _ = prepare(["scenario=dynamic_obstacles", "planner=fcp", "seed=0"])
    truth = json.loads((run_dir / "truth.json").read_text())
    times = np.asarray(truth["times_s"])
    assert times[1] - times[0] == TRUTH_SAMPLE_S and times[-1] >= metrics["sim_time_s"]
    np.testing.assert_allclose(truth["obstacles"], world.obstacle_states_many(times), atol=1e-4)
    np.testing.assert_allclose(truth["vortices"][-1], world.vortex_states(times[-1]), atol=1e-4)
    cur = truth["current_at_departure"]
    xy = np.array([[cur["x_m"][5], cur["y_m"][7]]])
    uv = world.current.velocity(xy, 0.0)[0]
    np.testing.assert_allclose([cur["u_mps"][7][5], cur["v_mps"][7][5]], uv, atol=1e-6)
    # Every onboard obstacle track at departure is near a true obstacle: within its own
    # 99.9 % ellipse (chi² 2 dof 13.8) of the nearest one, given the truth at the plan time.
    true_xy = world.obstacle_states(0.0)[:, :2]
    for tr in plans[0]["forecast"]["obstacle_tracks"]:
        d = true_xy - np.asarray(tr["x"][:2])
        P = np.asarray(tr["position_cov"])
        maha = np.einsum("ni,ij,nj->n", d, np.linalg.inv(P), d)
        assert maha.min() < 13.8, (tr, true_xy)
