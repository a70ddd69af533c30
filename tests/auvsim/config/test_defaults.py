"""One source of defaults: every config default is its component's settings default.

The schema (``auvsim/config/schema.py``) maps onto the settings dataclasses the components take, and
reads every default from them: the sensors' from ``auvsim.onboard.sensors``, DE's, JADE's and the
polish's from their planner modules, and the evaluator's, forecast's, planner's and testbed
optimiser's from ``planner.settings`` (a light module, so the CLI still answers bad input
before scipy or numba load). Nothing is written twice; these tests compare every pair anyway,
so that a literal default that creeps back into the schema, or a key that maps onto the wrong
field or onto none, is caught. (A default defined twice used to disagree: sonar clutter 2.0 vs
5.0, safety margin 3.0 vs 2.0.)
"""

from __future__ import annotations

import dataclasses

import pytest

from auvsim.config import schema as config
from auvsim.onboard.sensors import HADCPSettings, SonarSettings
from planner import settings as planner_settings
from planner.search.de import DESettings
from planner.search.jade import JADESettings
from planner.search.polish import PolishSettings
from planner.settings import (
    PLANNER_ALIASES,
    PLANNER_NAMES,
    EvaluatorSettings,
    ForecastSettings,
    PlannerSettings,
    TestbedSettings,
)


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
    # the paper optimiser's named additions (issue 23): DE's fields under a paper_ prefix
    "paper_donor_gene": (DESettings, "donor_gene"),
    "paper_bounds": (DESettings, "bounds"),
    "paper_exclude_parent": (DESettings, "exclude_parent"),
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
    """The schema checks names against the planner's own constants, not a copy of them."""
    for name in ("PLANNER_NAMES", "PLANNER_ALIASES", "OPTIMIZERS", "TIME_MODES", "RADIUS_METHODS"):
        assert getattr(config, name) is getattr(planner_settings, name), name
    assert PLANNER_ALIASES["fep"] == "fcp" and set(PLANNER_ALIASES.values()) <= set(PLANNER_NAMES)


def test_the_settings_are_the_ones_the_components_take():
    """The re-exports at the old homes are the classes of planner.settings, not copies."""
    from planner import planners
    from planner.forecast import providers as forecast
    from planner.path import evaluate as evaluate
    from planner.search import testbed as testbed

    assert evaluate.EvaluatorSettings is EvaluatorSettings
    assert forecast.ForecastSettings is ForecastSettings
    assert planners.PlannerSettings is PlannerSettings
    assert planners.PLANNER_NAMES is PLANNER_NAMES and planners.PLANNER_ALIASES is PLANNER_ALIASES
    assert testbed.TestbedSettings is TestbedSettings
