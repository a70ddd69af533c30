"""Import-time work (issue 15 item 3): heavy packages load only where they are needed."""

import subprocess
import sys

import pytest

HEAVY = ("jax", "ray", "matplotlib", "rerun", "hj_reachability", "pandas")


def _loaded_after(module: str, depth: int = 1) -> set[str]:
    """Names of the modules loaded by importing ``module``, cut to ``depth`` dotted parts."""
    code = (
        f"import sys; import {module}\n"
        f"print(','.join(sorted({{'.'.join(k.split('.')[:{depth}]) for k in sys.modules}})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.strip().split(","))


@pytest.mark.parametrize(
    "module", ["auvsim.mission.runner", "auvsim.world.truth", "planner.planners"]
)
def test_the_mission_loads_no_plotting_jax_ray_or_rerun(module):
    assert _loaded_after(module).isdisjoint(HEAVY), _loaded_after(module) & set(HEAVY)


def test_the_mission_loads_neither_scipy_stats_nor_dm_control():
    """The main job's start-up: the tracker keeps its own Kalman arrays (filterpy imports all
    of scipy.stats, ~0.3 s) and the hull is edited with mujoco.MjSpec (no dm_control)."""
    loaded = _loaded_after("auvsim.mission.runner", depth=2)
    assert loaded.isdisjoint({"scipy.stats", "filterpy", "dm_control"}), loaded


def test_the_cli_module_loads_no_simulator_before_the_config_is_checked():
    """`python -m auvsim.run` with a bad override must answer without MuJoCo or numba."""
    loaded = _loaded_after("auvsim.run")
    assert loaded.isdisjoint({*HEAVY, "mujoco", "numba", "dm_control", "scipy"}), loaded


def test_the_recorder_child_imports_no_scipy_or_numba():
    """The child recorder unpickles charts, currents, forecasts and tracks: their modules
    import scipy only where it is used, so the child's start-up is Rerun's alone."""
    code = (
        "import sys\n"
        "from auvsim.recording.process import _import_ahead\n"
        "_import_ahead()\n"
        "from auvsim.recording import MissionRecorder\n"
        "print(','.join(sorted({k.split('.')[0] for k in sys.modules})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(out.stdout.strip().split(","))
    assert "rerun" in loaded
    assert loaded.isdisjoint({"scipy", "numba", "mujoco", "filterpy"}), loaded
