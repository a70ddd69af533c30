"""Packaging: the wheel carries the models and runs from an empty directory (issue 15 item 1).

The slow test builds the wheel of this checkout (``pip wheel --no-deps``), installs it into a
fresh virtual environment and runs ``open_water`` and ``luxi`` from an empty working
directory, both as ``python -m auvsim.run`` and through the ``auvsim`` console script.
The fresh venv gets auvsim from the wheel alone; its third-party dependencies are borrowed
from the interpreter running the tests (a ``.pth`` line appends that interpreter's
site-packages), because downloading MuJoCo, numba, SciPy and Rerun again would take minutes
and need the network. ``sys.path`` puts the fresh venv's own site-packages first, and the
test asserts that ``auvsim`` and its models are imported from there, never from the checkout.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from auvsim.resources import models_dir

ROOT = Path(__file__).resolve().parents[1]
#: Every file under models/ must ship; these are the ones the code opens.
NEEDED = (
    "auvsim/models/th_b050r/scene.xml",
    "auvsim/models/th_b050r/auv.xml",
    "auvsim/models/th_b050r/README.md",
    "auvsim/models/charts/luxi/luxi_land_osm.geojson",
    "auvsim/models/charts/luxi/luxi_land_gshhg.geojson",
    "auvsim/models/charts/luxi/luxi_synthetic_cages.geojson",
    "auvsim/models/charts/luxi/README.md",
)


def test_models_dir_is_the_checkout_models_folder():
    d = models_dir()
    assert (d / "th_b050r" / "scene.xml").is_file()
    assert (d / "charts" / "luxi" / "luxi_land_osm.geojson").is_file()
    # In a checkout the packaged folder is the link to models/: the same files, not a copy.
    assert d.resolve() == (ROOT / "models").resolve()


def test_models_dir_falls_back_to_the_checkout_when_the_link_is_a_file(tmp_path, monkeypatch):
    """A checkout without symlink support has a text file at auvsim/models."""
    pkg = tmp_path / "repo" / "auvsim"
    pkg.mkdir(parents=True)
    (pkg / "models").write_text("../models")
    (tmp_path / "repo" / "models" / "th_b050r").mkdir(parents=True)
    import auvsim.resources as res

    monkeypatch.setattr(res.resources, "files", lambda name: pkg)
    monkeypatch.setattr(res, "__file__", str(pkg / "resources.py"))
    assert res.models_dir() == tmp_path / "repo" / "models"
    (tmp_path / "repo" / "models" / "th_b050r").rmdir()
    (tmp_path / "repo" / "models").rmdir()
    with pytest.raises(FileNotFoundError, match="model files are missing"):
        res.models_dir()


def _run(cmd, cwd, env, timeout=600):
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, (
        f"{cmd} -> {out.returncode}\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}"
    )
    return out


@pytest.mark.slow
def test_wheel_installs_into_a_fresh_venv_and_runs_from_an_empty_directory(tmp_path):
    # Build from a clean copy: an in-tree build would reuse a stale build/ folder.
    src = tmp_path / "src"
    shutil.copytree(
        ROOT,
        src,
        symlinks=True,
        ignore=shutil.ignore_patterns(
            ".git",
            ".venv",
            "build",
            "runs",
            "outputs",
            "multirun",
            "*.egg-info",
            "__pycache__",
            ".*_cache",
            ".hypothesis",
        ),
    )
    wheels = tmp_path / "wheels"
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(wheels),
            str(src),
        ],
        cwd=tmp_path,
        env=os.environ,
    )
    (wheel,) = wheels.glob("auvsim-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {n for n in names if n.startswith("auvsim/models/")}
    in_repo = {
        "auvsim/models/" + p.relative_to(ROOT / "models").as_posix()
        for p in (ROOT / "models").rglob("*")
        if p.is_file()
    }
    assert in_repo and in_repo <= shipped, f"missing from the wheel: {sorted(in_repo - shipped)}"
    assert set(NEEDED) <= shipped
    assert any(n.endswith("entry_points.txt") for n in names)

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path, env=os.environ)
    py = venv / "bin" / "python"
    # Dependencies from the test interpreter, after the venv's own site-packages.
    site = Path(
        _run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            cwd=tmp_path,
            env=os.environ,
        ).stdout.strip()
    )
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "zz_borrowed_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "NUMBA_CACHE_DIR")
    }
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    _run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
        cwd=tmp_path,
        env=env,
    )

    work = tmp_path / "empty"
    work.mkdir()
    where = _run(
        [
            str(py),
            "-c",
            "import auvsim, auvsim.resources as r; print(auvsim.__file__); print(r.models_dir())",
        ],
        cwd=work,
        env=env,
    ).stdout.split()
    assert all(Path(p).is_relative_to(site) for p in where), where
    assert not Path(where[1]).is_symlink()

    runs = {
        "open_water": [
            str(py),
            "-m",
            "auvsim.run",
            "scenario=open_water",
            "quiet=true",
            "hydra.run.dir=ow",
        ],
        "luxi": [str(venv / "bin" / "auvsim"), "scenario=luxi", "quiet=true", "hydra.run.dir=luxi"],
    }
    for name, cmd in runs.items():
        _run(cmd, cwd=work, env=env)
        run_dir = work / ("ow" if name == "open_water" else "luxi")
        for f in ("config.yaml", "metrics.json", "trajectory.csv", "recording.rrd"):
            assert (run_dir / f).is_file(), (name, f)
        m = json.loads((run_dir / "metrics.json").read_text())
        assert m["scenario"] == name and m["reached_goal"] is True, m
    assert sorted(p.name for p in work.iterdir()) == ["luxi", "ow"]  # nothing else written

    # numba's cache works for the wheel install: the first run wrote the kernels' machine
    # code beside the installed modules, and a second run loads it instead of compiling
    # (no cache file is rewritten). Cache files, not timings, so the check is load-proof.
    def cache_files():
        return {
            p: p.stat().st_mtime_ns
            for d in (site / "auvsim", site / "planner")  # every room's __pycache__
            for p in d.rglob("__pycache__/*.nb[ic]")
        }

    before = cache_files()
    assert any(p.name.startswith("hydro_kernels.") for p in before), sorted(before)
    assert any(p.name.startswith("evaluate_kernel.") for p in before), sorted(before)
    _run(runs["open_water"][:-1] + ["hydra.run.dir=ow2"], cwd=work, env=env)
    assert cache_files() == before

    # The data files a shipped scenario names as ``models/...`` (a netCDF forecast, the
    # altimetry of issue 27) are found from an empty directory, in the wheel's package data.
    for name, extra in (("gridded_example", []), ("med_eddies", ["seed=24", "planner=fcp"])):
        cmd = [str(py), "-m", "auvsim.run", f"scenario={name}", *extra, "quiet=true"]
        _run(cmd + [f"hydra.run.dir={name}"], cwd=work, env=env)
        m = json.loads((work / name / "metrics.json").read_text())
        assert m["scenario"] == name and m["reached_goal"] is True, m


def test_a_data_file_named_under_models_is_found_from_any_directory(tmp_path, monkeypatch):
    """``scenario.long_range.file: models/currents/...`` resolves into the shipped data folder
    when the working directory is not the checkout (a wheel install run from anywhere)."""
    import auvsim.resources as res

    monkeypatch.chdir(tmp_path)
    name = "models/currents/med_2005/dt_med_allsat_phy_l4_2005T2.nc"
    found = res.data_file(name)
    assert found == res.models_dir() / "currents" / "med_2005" / "dt_med_allsat_phy_l4_2005T2.nc"
    assert found.is_file()
    (tmp_path / "mine.nc").write_bytes(b"")
    assert res.data_file("mine.nc") == Path("mine.nc")  # the working directory's own file
    assert res.data_file(str(tmp_path / "x.nc")) == tmp_path / "x.nc"  # absolute: as given
