"""One source of defaults: every config default is its component's settings default.

Most schema defaults are read from the settings classes; those of classes in planner
modules that load scipy/numba are written in the schema (the CLI answers bad input before
loading them), and these tests are what keeps them equal.

The schema (``auvsim/config.py``) maps onto the settings dataclasses the components take; a
default defined twice used to disagree (sonar clutter 2.0 vs 5.0, safety margin 3.0 vs 2.0).
"""

from __future__ import annotations

import dataclasses

import pytest

from auvsim import config
from auvsim.sensors import HADCPSettings, SonarSettings
from planner.de import DESettings
from planner.evaluate import EvaluatorSettings
from planner.forecast import ForecastSettings
from planner.jade import JADESettings
from planner.planners import PLANNER_ALIASES, PLANNER_NAMES, PlannerSettings
from planner.polish import PolishSettings
from planner.testbed import TestbedSettings


def _defaults(cls) -> dict:
    out = {}
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            out[f.name] = f.default_factory()
        if isinstance(out.get(f.name), list):  # a config list is a settings tuple
            out[f.name] = tuple(out[f.name])
    return out


#: Config keys of the testbed optimiser whose settings field has another name (the config is
#: flat: ``planner.testbed_population`` is ``TestbedSettings.de.population``).
RENAMED = {
    "testbed_population": (JADESettings, "population"),
    "testbed_iterations": (JADESettings, "iterations"),
    "polish_iterations": (PolishSettings, "iterations"),
}


#: (config section, its settings dataclasses, config keys that belong to no settings class)
SECTIONS = [
    (config.SonarConfig, (SonarSettings,), ()),
    (config.HADCPConfig, (HADCPSettings,), ("presense_bearings",)),
    (
        config.PlannerConfig,
        (DESettings, EvaluatorSettings, ForecastSettings, PlannerSettings, TestbedSettings),
        ("name", "_target_", "forecast"),
    ),
]


@pytest.mark.parametrize(
    ("section", "settings", "own"), SECTIONS, ids=lambda x: getattr(x, "__name__", "")
)
def test_every_config_default_is_the_settings_default(section, settings, own):
    cfg = _defaults(section)
    mapped = 0
    for key, value in cfg.items():
        if key in own:
            continue
        if key in RENAMED:
            cls, name = RENAMED[key]
            assert _defaults(cls)[name] == value, (section.__name__, key, cls.__name__)
            mapped += 1
            continue
        holders = [s for s in settings if key in _defaults(s)]
        assert holders, f"{section.__name__}.{key} maps onto no settings field"
        for s in holders:
            assert _defaults(s)[key] == value, (section.__name__, key, s.__name__)
        mapped += 1
    assert mapped == len(cfg) - len(own)


def test_the_sensor_sections_hold_every_sensor_setting():
    """The builder passes the sections to the settings by name: nothing may be missing."""
    assert set(_defaults(SonarSettings)) == set(_defaults(config.SonarConfig))
    assert set(_defaults(HADCPSettings)) == set(_defaults(config.HADCPConfig)) - {
        "presense_bearings"
    }


def test_the_formerly_disagreeing_defaults():
    assert config.SonarConfig().clutter_rate == SonarSettings().clutter_rate == 2.0
    assert config.PlannerConfig().safety_margin_m == ForecastSettings().safety_margin_m == 3.0


def test_planner_names_are_defined_once():
    assert set(config.PLANNER_ALIASES) == set(PLANNER_NAMES) | set(PLANNER_ALIASES)
    assert config.PLANNER_ALIASES["fep"] == PLANNER_ALIASES["fep"] == "fcp"
    assert config.PLANNER_ALIASES == {**{n: n for n in PLANNER_NAMES}, **PLANNER_ALIASES}
