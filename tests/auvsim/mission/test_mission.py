"""The closed-loop mission (issue 6): files, metrics, figures, triggers, determinism."""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from auvsim.mission.loop import METRIC_KEYS
from auvsim.mission.runner import run_from_overrides

SCENARIOS = ["open_water", "dynamic_obstacles", "replanning", "luxi"]
TIMING_KEYS = {"wall_s", "planning_cpu_s", "compile_s"}


def _strip_timing(m: dict) -> dict:
    out = {k: v for k, v in m.items() if k not in TIMING_KEYS}
    out["plans"] = [{k: v for k, v in p.items() if k != "cpu_s"} for p in m["plans"]]
    return out


# FCP on every paper scenario, and the other planners on open water: the CLI's files and
# metrics keys do not depend on the planner, and tests/test_registry.py flies every scenario
# with every planner (in process).
CLI_RUNS = [(s, "fcp") for s in SCENARIOS] + [("open_water", "ocip"), ("open_water", "scp")]


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "planner"), CLI_RUNS)
def test_every_scenario_and_planner_runs_headless_from_the_cli(scenario, planner, tmp_path):
    out = tmp_path / planner
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "auvsim.run",
            f"scenario={scenario}",
            f"planner={planner}",
            "seed=0",
            "quiet=true",
            f"hydra.run.dir={out}",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert set(METRIC_KEYS) <= set(m)
    assert (out / "config.yaml").exists() and (out / "trajectory.csv").exists()
    assert (out / "recording.rrd").stat().st_size > 10_000
    if planner == "fcp":
        assert m["reached_goal"], m["failure"]
    if m["reached_goal"]:
        for k in (
            "expected_time_s",
            "execution_time_s",
            "sim_time_s",
            "energy_j",
            "path_length_m",
            "planning_cpu_s",
            "wall_s",
            "min_land_clearance_m",
        ):
            if m[k] is not None or k != "min_land_clearance_m":
                assert math.isfinite(m[k]), k
        assert m["execution_time_s"] == pytest.approx(m["sim_time_s"] + m["penalty_time_s"])
        assert m["energy_j"] > 0 and m["sim_steps"] > 0


def test_fcp_open_water_executes_what_it_expects_and_ocip_expects_the_straight_line():
    fcp = run_from_overrides(["scenario=open_water", "planner=fcp", "seed=0"])
    assert fcp["reached_goal"]
    # Paper Table 2: 571.7 s expected vs 571.6 s executed. Ours within 3 %.
    assert abs(fcp["execution_time_s"] / fcp["expected_time_s"] - 1.0) < 0.03
    ocip = run_from_overrides(["scenario=open_water", "planner=ocip", "seed=0"])
    straight = math.hypot(400.0, 350.0) / 1.0
    assert ocip["expected_time_s"] == pytest.approx(straight, rel=1e-3)
    # Ignoring a 0.6 m/s vortex field costs time in execution.
    assert ocip["execution_time_s"] > fcp["execution_time_s"]


def test_recording_reads_back_and_matches_trajectory_csv(tmp_path):
    from auvsim.recording import entity_paths, read_trajectory_dataframe

    m = run_from_overrides(["scenario=dynamic_obstacles", "planner=fcp", "seed=1"], tmp_path)
    assert m["reached_goal"]
    rrd = tmp_path / "recording.rrd"
    ents = entity_paths(rrd)
    for needed in (
        "vehicle/trajectory",
        "vehicle/pose",
        "plan/0/path",
        "world/current/truth",
        "metrics/speed_mps",
        "metrics/cross_track_m",
        "metrics/energy_j",
        "metrics/planning_cpu_s",
    ):
        assert any(e.strip("/").startswith(needed) for e in ents), (needed, sorted(ents)[:40])
    assert any("chart" in e for e in ents)
    assert any("no_fly" in e for e in ents)
    rec = read_trajectory_dataframe(rrd)  # Rerun's dataframe API
    with open(tmp_path / "trajectory.csv") as fh:
        rows = np.array(
            [[float(r["t_s"]), float(r["x"]), float(r["y"])] for r in csv.DictReader(fh)]
        )
    assert rec.shape == rows.shape
    np.testing.assert_allclose(rec, rows, atol=1e-3)


def test_trigger_low_threshold_replans_and_huge_threshold_never():
    base = ["scenario=replanning", "planner=fcp", "seed=0", "mission.replan.mode=trigger"]
    low = run_from_overrides(base + ["mission.replan.trigger_trace_m2=30"])
    high = run_from_overrides(base + ["mission.replan.trigger_trace_m2=1e12"])
    assert low["replans"] >= 1
    assert any(p["trigger"].startswith("trigger") for p in low["plans"])
    assert high["replans"] == 0 and len(high["plans"]) == 1
    interval = run_from_overrides(
        [
            "scenario=open_water",
            "planner=fcp",
            "seed=0",
            "mission.replan.mode=interval",
            "mission.replan.interval_s=150",
            "mission.replan.sensing_s=10",
        ]
    )
    times = [p["t_s"] for p in interval["plans"]]
    assert len(times) >= 3
    # A re-plan is due every 150 s after the previous one, after 10 s of re-sensing.
    assert np.allclose(np.diff(times), 160.0, atol=1.0)


def test_forced_close_encounter_gives_exactly_one_manoeuvre_and_its_penalty():
    # An obstacle the sonar cannot see at departure (range 100 m) crosses the straight path
    # just as the vehicle gets there; no re-planning, so only the avoidance system reacts.
    m = run_from_overrides(
        [
            "scenario=open_water",
            "planner=fcp",
            "seed=0",
            "scenario.current.kind=none",
            "scenario.obstacles.explicit=[{x:275.6,y:97.4,vx:0,vy:0.5,radius:3}]",
            "scenario.obstacles.q=0",
            "scenario.sensors.sonar.range_m=100",
            "mission.replan.mode=none",
        ]
    )
    assert m["reached_goal"]
    assert m["emergency_maneuvers"] == 1
    assert m["penalty_time_s"] == 30.0
    assert m["execution_time_s"] == pytest.approx(m["sim_time_s"] + 30.0)
    assert [p["trigger"] for p in m["plans"]] == ["departure", "after_emergency"]


def test_same_seed_gives_identical_metrics():
    over = ["scenario=dynamic_obstacles", "planner=fcp", "seed=3"]
    a, b = run_from_overrides(over), run_from_overrides(over)
    assert _strip_timing(a) == _strip_timing(b)
    c = run_from_overrides(["scenario=dynamic_obstacles", "planner=fcp", "seed=4"])
    assert _strip_timing(c) != _strip_timing(a)


def test_an_impossible_world_fails_with_a_reason():
    # A strong vortex on the goal: a ring of current faster than the vehicle (peak 2 m/s)
    # that no path can cross (|c_n| > V_a, Eq. 30).
    m = run_from_overrides(
        [
            "scenario=open_water",
            "planner=fcp",
            "scenario.current.vortices=[{x:450,y:400,gamma:600,delta:30}]",
            "scenario.sensors.hadcp.range_m=800",
        ]
    )
    assert not m["reached_goal"]
    assert "no feasible path" in m["failure"]
