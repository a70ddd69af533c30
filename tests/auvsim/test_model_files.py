"""The model folder, as MuJoCo Menagerie's tests: files, compile, zero warnings, names."""

from __future__ import annotations

import dataclasses
import os

import mujoco
import numpy as np
import pytest

from auvsim.vehicle import MODEL_DIR, NAMED_ELEMENTS, HullParams, load_physics


def test_required_files():
    for name in ("auv.xml", "scene.xml", "README.md"):
        assert (MODEL_DIR / name).is_file(), name


def test_scene_compiles_and_steps_60s_without_warnings():
    m = mujoco.MjModel.from_xml_path(os.fspath(MODEL_DIR / "scene.xml"))
    d = mujoco.MjData(m)
    assert m.opt.density == 0.0 and np.all(m.opt.gravity == 0.0)
    d.qvel[:] = (1.0, 0.2, 0.1)
    d.ctrl[:] = (0.3, 600.0)
    mujoco.mj_step(m, d, int(round(60.0 / m.opt.timestep)))
    assert all(w.number == 0 for w in d.warning)
    # No hidden forces: with density 0 and no gravity the hull coasts at constant velocity.
    np.testing.assert_allclose(d.qvel, (1.0, 0.2, 0.1), atol=1e-12)
    # The actuators carry the lagged commands (filterexact) and exert no force.
    np.testing.assert_allclose(d.act, (0.3, 600.0), rtol=1e-9)
    assert np.all(d.actuator_force == 0.0)


def test_every_named_element_used_exists():
    phys = load_physics()
    m = phys.model.ptr
    kinds = {
        "body": mujoco.mjtObj.mjOBJ_BODY,
        "joint": mujoco.mjtObj.mjOBJ_JOINT,
        "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
        "site": mujoco.mjtObj.mjOBJ_SITE,
        "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
    }
    for kind, names in NAMED_ELEMENTS.items():
        for name in names:
            assert mujoco.mj_name2id(m, kinds[kind], name) >= 0, (kind, name)
    assert list(phys.named.data.qpos.axes.row.names) == ["surge_x", "sway_y", "yaw"]


def test_mass_matrix_and_bias_of_the_planar_hull():
    p = HullParams.remus100()
    phys = load_physics(p)
    m, d = phys.model.ptr, phys.data.ptr
    d.qpos[:] = (3.0, -2.0, 0.7)
    d.qvel[:] = (1.0, -0.4, 0.3)
    mujoco.mj_forward(m, d)
    full = np.zeros((3, 3))
    mujoco.mj_fullM(m, d, full)
    np.testing.assert_allclose(full, np.diag([p.mass_kg, p.mass_kg, p.iz_kgm2]), atol=1e-12)
    np.testing.assert_allclose(d.qfrc_bias, 0.0, atol=1e-12)  # compensated effort needs no bias


def test_readme_lists_every_parameter():
    text = (MODEL_DIR / "README.md").read_text()
    for f in dataclasses.fields(HullParams):
        assert f"`{f.name}`" in text, f.name
    assert "REMUS" in text and "stand-in" in text


@pytest.mark.parametrize("dt", [0.01, 0.005])
def test_timestep_is_applied(dt):
    assert load_physics(physics_dt_s=dt).model.opt.timestep == dt
