"""Issue 14 items 1, 3, 5 (``auvsim.run`` cases) and 7, through the CLI, as a hostile user would.

Every case runs ``python -m auvsim.run`` in its own subprocess and its own empty working
directory; the cases run in parallel on a thread pool, each with a bounded time. A bad input
must exit 2 with exactly one line on stderr naming the problem, write nothing (no run
directory, nothing in the working directory) and print no traceback. The cases of a named
failure (a valid config whose run fails) must exit 0 with that failure in ``metrics.json``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASE_TIMEOUT_S = 240
OW = "scenario=open_water"

# One worker flies every case: the module fixture runs the 80 CLI processes once.
pytestmark = pytest.mark.xdist_group("bad_input")

# (id, overrides, a phrase the one stderr line must contain). "{geo}" is the GeoJSON folder.
REJECTED: list[tuple[str, list[str], str]] = [
    # item 1: a control step >= the 1 s loop tick used to loop forever
    ("control_dt_2.5", ["mission.control_dt_s=2.5"], "mission.control_dt_s must be in (0, 1)"),
    ("control_dt_1", ["mission.control_dt_s=1"], "loop tick"),
    (
        "physics_control_100",
        ["mission.physics_dt_s=100", "mission.control_dt_s=100"],
        "mission.control_dt_s must be in (0, 1)",
    ),
    ("control_dt_0.3", ["mission.control_dt_s=0.3"], "must divide the 1 s loop tick"),
    ("physics_gt_control", ["mission.physics_dt_s=0.2"], "must be <= mission.control_dt_s"),
    ("physics_not_divisor", ["mission.physics_dt_s=0.03"], "whole multiple"),
    # item 5: tracebacks (many after config.yaml was written)
    ("speed_inf", ["scenario.speed_mps=inf"], "scenario.speed_mps must be a finite number"),
    ("speed_nan", ["scenario.speed_mps=nan"], "scenario.speed_mps must be a finite number"),
    ("speed_10", ["scenario.speed_mps=10"], "scenario.speed_mps must be in (0, 2.5]"),
    ("seed_-1", ["seed=-1"], "seed must be in int [0, inf)"),
    ("env_seed_-5", ["env_seed=-5"], "env_seed must be in int [0, inf)"),
    (
        "random_radius_-5",
        ["scenario.obstacles.random.radius_m=-5"],
        "scenario.obstacles.random.radius_m must be in (0, inf)",
    ),
    (
        "spawn_box_inverted",
        ["scenario=dynamic_obstacles", "scenario.obstacles.random.spawn_box=[400,400,150,150]"],
        "xmin < xmax",
    ),
    (
        "spawn_box_3",
        ["scenario=dynamic_obstacles", "scenario.obstacles.random.spawn_box=[1,2,3]"],
        "[xmin, ymin, xmax, ymax]",
    ),
    (
        "spawn_box_outside",
        ["scenario=dynamic_obstacles", "scenario.obstacles.random.spawn_box=[600,600,700,700]"],
        "does not overlap the region",
    ),
    ("region_inf", ["scenario.region=[inf,inf]"], "scenario.region[0] must be a finite number"),
    ("region_negative", [OW, "scenario.region=[-500,500]"], "scenario.region[0] must be in"),
    ("max_time_inf", ["mission.max_time_s=inf"], "mission.max_time_s must be a finite number"),
    ("max_time_0", ["mission.max_time_s=0"], "mission.max_time_s must be in (0, inf)"),
    ("vortex_truth_dt_0", ["scenario.current.truth_dt_s=0"], "scenario.current.truth_dt_s"),
    ("vortex_truth_dt_-1", ["scenario.current.truth_dt_s=-1"], "scenario.current.truth_dt_s"),
    ("obstacle_truth_dt_0", ["scenario.obstacles.truth_dt_s=0"], "scenario.obstacles.truth_dt_s"),
    ("obstacle_truth_dt_-1", ["scenario.obstacles.truth_dt_s=-1"], "obstacles.truth_dt_s"),
    ("truth_dt_1e-300", ["scenario.current.truth_dt_s=1e-300"], "GB of memory"),
    ("truth_dt_inf", ["scenario.current.truth_dt_s=inf"], "must be a finite number"),
    ("sonar_period_0", ["scenario.sensors.sonar.period_s=0"], "sonar.period_s must be in"),
    ("hadcp_period_-10", ["scenario.sensors.hadcp.period_s=-10"], "hadcp.period_s must be in"),
    ("sonar_p_detect_2", ["scenario.sensors.sonar.p_detect=2"], "sonar.p_detect must be in (0, 1]"),
    ("hadcp_p_detect_2", ["scenario.sensors.hadcp.p_detect=2"], "hadcp.p_detect must be in (0, 1]"),
    ("sonar_fov_400", ["scenario.sensors.sonar.fov_deg=400"], "sonar.fov_deg must be in (0, 360]"),
    ("obstacles_q_-1", ["scenario.obstacles.q=-1"], "scenario.obstacles.q must be in [0, inf)"),
    ("physics_dt_inf", ["mission.physics_dt_s=inf"], "mission.physics_dt_s must be a finite"),
    ("control_dt_inf", ["mission.control_dt_s=inf"], "mission.control_dt_s must be a finite"),
    ("physics_dt_1e-300", ["mission.physics_dt_s=1e-300"], "mission.physics_dt_s must be in"),
    ("control_dt_1e-300", ["mission.control_dt_s=1e-300"], "must be <= mission.control_dt_s"),
    ("presense_-1", ["mission.presense_s=-1"], "mission.presense_s must be in [0, inf)"),
    ("goal_radius_0", ["mission.goal_radius_m=0"], "mission.goal_radius_m must be in (0, inf)"),
    ("population_2", ["planner.population=2"], "planner.population must be in int [3, 10000]"),
    ("iterations_inf", ["planner.iterations=1e400"], "planner.iterations"),
    ("margin_too_big", [OW, "scenario.current.random.margin_m=300"], "leaves no room"),
    ("gamma_range_0", [OW, "scenario.current.random.gamma_range=[0,10]"], "gamma_range[0]"),
    ("bearings_0", ["scenario.sensors.hadcp.presense_bearings=0"], "presense_bearings"),
    ("replans_-1", ["mission.replan.max_replans=-1"], "mission.replan.max_replans"),
    ("lat_100", [OW, "scenario.chart_origin_lonlat=[120,100]"], "lat in [-90, 90]"),
    # item 5: GeoJSON charts that used to crash the reader
    ("geojson_features_null", ["chart=features_null"], "scenario.chart"),
    ("geojson_no_coordinates", ["chart=no_coordinates"], "scenario.chart"),
    ("geojson_coordinates_5", ["chart=coordinates_5"], "scenario.chart"),
    ("geojson_deep_nesting", ["chart=deep_nesting"], "scenario.chart"),
    ("geojson_not_json", ["chart=not_json"], "scenario.chart"),
    ("chart_missing", [OW, "scenario.chart=/no/such/chart.geojson"], "scenario.chart"),
    # item 5: memory refused up front, with the figure
    ("max_time_1e9", ["mission.max_time_s=1e9"], "GB of memory"),
    ("region_1e6", [OW, "scenario.region=[1e6,1e6]", "scenario.goal=[450,400]"], "GB of memory"),
    ("resolution_0.001", [OW, "scenario.chart_resolution_m=0.001"], "GB of memory"),
    ("vortices_1e9", [OW, "scenario.current.random.count=1000000000"], "GB of memory"),
    # item 5: run directories that cannot be written
    ("run_dir_under_file", ["hydra.run.dir={file}/run"], "is a file, not a directory"),
    ("run_dir_is_file", ["hydra.run.dir={file}"], "is a file, not a directory"),
    ("run_dir_unwritable", ["hydra.run.dir=/proc/auvsim-run/x"], "is not writable"),
    # item 7: silently wrong acceptances
    ("start_eq_goal", [OW, "scenario.goal=[50,50]"], "must be more than mission.goal_radius_m"),
    ("start_near_goal", [OW, "scenario.goal=[51,50]"], "1 m apart"),
    (
        "obstacle_x_nan",
        [OW, "scenario.obstacles.explicit=[{x:nan,y:200,vx:0,vy:0,radius:4}]"],
        "scenario.obstacles.explicit[0].x must be a finite number",
    ),
    (
        "obstacle_vx_inf",
        [OW, "scenario.obstacles.explicit=[{x:200,y:200,vx:inf,vy:0,radius:4}]"],
        "scenario.obstacles.explicit[0].vx must be a finite number",
    ),
    (
        "obstacle_radius_0",
        [OW, "scenario.obstacles.explicit=[{x:200,y:200,radius:0}]"],
        "scenario.obstacles.explicit[0].radius must be in (0, inf)",
    ),
    (
        "random_radius_0",
        ["scenario.obstacles.random.radius_m=0"],
        "scenario.obstacles.random.radius_m must be in (0, inf)",
    ),
    (
        "vortex_gamma_nan",
        [OW, "scenario.current.vortices=[{x:250,y:225,gamma:nan,delta:30}]"],
        "scenario.current.vortices[0].gamma must be a finite number",
    ),
    (
        "vortex_x_inf",
        [OW, "scenario.current.vortices=[{x:inf,y:225,gamma:100,delta:30}]"],
        "scenario.current.vortices[0].x must be a finite number",
    ),
    (
        "vortex_gamma_missing",
        [OW, "scenario.current.vortices=[{x:250,y:225,delta:30}]"],
        "scenario.current.vortices[0].gamma is required but missing",
    ),
    (
        "static_zone_radius_-1",
        [OW, "scenario.static_zones=[{x:300,y:300,radius:-1}]"],
        "scenario.static_zones[0].radius must be in (0, inf)",
    ),
    (
        "uniform_velocity_inf",
        [OW, "scenario.current.kind=uniform", "scenario.current.velocity=[inf,0]"],
        "scenario.current.velocity[0] must be a finite number",
    ),
    ("obstacle_speed_-1", ["scenario.obstacles.random.speeds_mps=[-1]"], "speeds_mps[0]"),
    # CLI conventions (issue 15): unknown flags and bad override syntax are bad input too
    ("unknown_flag", ["--frobnicate"], "unknown option '--frobnicate'"),
    ("multirun_bad_combo", ["-m", OW, "seed=0,-1"], "seed must be in int [0, inf)"),
    ("cfg_bad_value", ["--cfg", "job", "seed=-1"], "seed must be in int [0, inf)"),
    ("unknown_key", ["scenario.speedd=1"], "unknown config key 'scenario.speedd'"),
    ("cfg_without_value", ["--cfg"], "--cfg needs job, hydra or all"),
    ("launcher_missing", ["-m", "hydra/launcher=joblib", "seed=0,1"], "pip install hydra-joblib"),
    ("multirun_on_land", ["-m", "seed=0,1", "scenario.goal=[1400,1100]"], "is on land"),
    ("config_name_flag", ["-cn", "other"], "-cn is not supported by auvsim.run"),
    ("info_bad_topic", ["--info", "badtopic"], "badtopic"),
]

# (id, overrides, metrics.json failure prefix, a phrase of the failure)
NAMED_FAILURES: list[tuple[str, list[str], str, str]] = [
    # item 3: a numerical blow-up used to be reported as "timeout after 3000 s"
    (
        "vortex_gamma_1e7",
        ["planner=ocip", "scenario.current.vortices=[{x:250,y:225,gamma:1e7,delta:30}]"],
        "divergence",
        "t = ",
    ),
    # item 7: a hull pushed out of the region used to be "a land collision"
    (
        "pushed_out_of_region",
        [
            OW,
            "planner=ocip",
            "scenario.start=[20,3]",
            "scenario.goal=[480,3]",
            "scenario.current.kind=uniform",
            "scenario.current.velocity=[0,-0.9]",
            "mission.presense_s=0",
        ],
        "left_region",
        "outside [0, 500] x [0, 500]",
    ),
]

GEOJSON = {
    "features_null": '{"type": "FeatureCollection", "features": null}',
    "no_coordinates": '{"type": "Feature", "geometry": {"type": "Polygon"}}',
    "coordinates_5": '{"type": "Polygon", "coordinates": 5}',
    "deep_nesting": '{"type": "Polygon", "coordinates": ' + "[" * 5000 + "]" * 5000 + "}",
    "not_json": "{this is not json",
}


def _expand(overrides: list[str], base: Path) -> list[str]:
    out = []
    for o in overrides:
        if o.startswith("chart="):
            name = o.split("=", 1)[1]
            out += [
                OW,
                f"scenario.chart={base / 'geo' / (name + '.geojson')}",
                "scenario.chart_origin_lonlat=[119.9,26.6]",
            ]
        else:
            out.append(o.replace("{file}", str(base / "a_file")))
    return out


def _run_cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), AUVSIM_TRACEBACK="")
    return subprocess.run(
        [sys.executable, "-m", "auvsim.run", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=CASE_TIMEOUT_S,
    )


def _case_dirs(base: Path, case_id: str) -> tuple[Path, Path]:
    cwd = base / case_id / "cwd"
    cwd.mkdir(parents=True)
    return cwd, base / case_id / "run"


@pytest.fixture(scope="module")
def cli_results(tmp_path_factory):
    """Run every case once, in parallel (2 workers: the machine has 2 cores)."""
    base = tmp_path_factory.mktemp("bad_input")
    (base / "geo").mkdir()
    for name, text in GEOJSON.items():
        (base / "geo" / f"{name}.geojson").write_text(text)
    (base / "a_file").write_text("not a directory\n")
    jobs = {}
    for case_id, overrides, *_ in REJECTED + NAMED_FAILURES:
        cwd, run_dir = _case_dirs(base, case_id)
        args = _expand(overrides, base)
        if not any(a.startswith("hydra.run.dir=") for a in args) and "-m" not in args:
            args.append(f"hydra.run.dir={run_dir}")
        jobs[case_id] = (args, cwd, run_dir)
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {k: pool.submit(_run_cli, a, c) for k, (a, c, _) in jobs.items()}
        results = {k: (f.result(), jobs[k][1], jobs[k][2]) for k, f in futures.items()}
    clean = sum(_rejected_cleanly(*results[c[0]], c[2]) for c in REJECTED)
    named = sum(_named_failure_ok(*results[c[0]], c[2], c[3]) for c in NAMED_FAILURES)
    print(
        f"\nbad inputs tried {len(REJECTED) + len(NAMED_FAILURES)}, handled cleanly "
        f"{clean + named} ({clean} one-line rejections, {named} truthful failures)"
    )
    return results


def _rejected_cleanly(proc, cwd: Path, run_dir: Path, phrase: str) -> bool:
    lines = proc.stderr.strip().splitlines()
    return (
        proc.returncode == 2
        and len(lines) == 1
        and phrase in lines[0]
        and "Traceback" not in proc.stderr + proc.stdout
        and not run_dir.exists()
        and not any(cwd.iterdir())
    )


def _named_failure_ok(proc, cwd: Path, run_dir: Path, prefix: str, phrase: str) -> bool:
    if proc.returncode != 0 or not (run_dir / "metrics.json").exists():
        return False
    failure = json.loads((run_dir / "metrics.json").read_text())["failure"] or ""
    return failure.startswith(prefix) and phrase in failure and not any(cwd.iterdir())


@pytest.mark.slow
@pytest.mark.parametrize(("case_id", "overrides", "phrase"), REJECTED, ids=[c[0] for c in REJECTED])
def test_bad_input_exit_2_one_line_nothing_written(cli_results, case_id, overrides, phrase):
    proc, cwd, run_dir = cli_results[case_id]
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-1500:])
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr[-1500:]
    assert lines[0].startswith("error: ") and phrase in lines[0], lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not run_dir.exists(), sorted(p.name for p in run_dir.rglob("*"))
    assert not any(cwd.iterdir()), sorted(p.name for p in cwd.iterdir())


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case_id", "overrides", "prefix", "phrase"), NAMED_FAILURES, ids=[c[0] for c in NAMED_FAILURES]
)
def test_named_failure_is_reported_truthfully(cli_results, case_id, overrides, prefix, phrase):
    proc, cwd, run_dir = cli_results[case_id]
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert "Traceback" not in proc.stderr
    m = json.loads((run_dir / "metrics.json").read_text())
    assert not m["reached_goal"]
    assert m["failure"].startswith(prefix) and phrase in m["failure"], m["failure"]
    assert (run_dir / "trajectory.csv").exists()
    assert not any(cwd.iterdir()), "nothing (e.g. MUJOCO_LOG.TXT) outside the run directory"
