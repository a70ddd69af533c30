"""Architecture rules: `planner` is onboard code and never sees the simulator or the truth."""

import subprocess
import sys
from pathlib import Path

import planner


def test_planner_never_imports_mujoco_or_auvsim():
    root = Path(planner.__file__).parent
    modules = [f"planner.{p.stem}" for p in sorted(root.glob("*.py")) if p.stem != "__init__"]
    assert len(modules) >= 5
    code = (
        "import sys\n"
        f"for m in {modules!r}:\n"
        "    __import__(m)\n"
        "bad = sorted(k for k in sys.modules if k.split('.')[0] in ('mujoco', 'auvsim', 'dm_control'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"planner pulled in: {out.stdout.strip()}"
