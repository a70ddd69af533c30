"""The model folder, as MuJoCo Menagerie's tests: files, compile, zero warnings, names."""

from __future__ import annotations

import dataclasses
import os

import mujoco
import numpy as np
import pytest

from auvsim.vehicle.simulator import MODEL_DIR, NAMED_ELEMENTS, HullParams, load_physics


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
    m = load_physics().model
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
    assert [m.joint(j).qposadr[0] for j in ("surge_x", "sway_y", "yaw")] == [0, 1, 2]


def test_parameters_are_written_into_the_compiled_model():
    """load_physics overwrites the XML's inertial and actuator values from HullParams."""
    p = dataclasses.replace(
        HullParams.remus100(), mass_kg=35.0, iz_kgm2=5.0, length_m=1.8, diameter_m=0.2,
        rudder_tau_s=0.2, rpm_tau_s=0.7, rudder_max_rad=0.4, rpm_max=1400.0,
    )  # fmt: skip
    m = load_physics(p).model
    hull = m.body("hull")
    assert hull.mass[0] == 35.0
    # Solid prolate spheroid about its long axis: I_xx = 2/5 m b^2, b = 0.1 m.
    np.testing.assert_allclose(hull.inertia, (0.4 * 35.0 * 0.01, 5.0, 5.0), rtol=1e-12)
    np.testing.assert_allclose(m.geom("hull_shell").size, (0.9, 0.1, 0.1), rtol=1e-12)
    rudder, prop = m.actuator("rudder"), m.actuator("propeller")
    assert rudder.dynprm[0] == 0.2 and prop.dynprm[0] == 0.7
    assert np.all(rudder.dynprm[1:] == 0.0) and np.all(prop.dynprm[1:] == 0.0)
    np.testing.assert_allclose(rudder.ctrlrange, (-0.4, 0.4))
    np.testing.assert_allclose(prop.ctrlrange, (-1400.0, 1400.0))
    np.testing.assert_allclose(prop.actrange, (-1400.0, 1400.0))


def test_mass_matrix_and_bias_of_the_planar_hull():
    p = HullParams.remus100()
    m, d = load_physics(p)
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
