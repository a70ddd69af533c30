"""One rule table: every accepted interval is written once, in the settings class it configures
(``RULES``, :mod:`planner.intervals`), and both the settings' ``__post_init__`` and the command
line's validation obey it, boundary by boundary."""

from __future__ import annotations

import dataclasses
import math

import pytest
from omegaconf import OmegaConf

from auvsim.config import validation
from auvsim.config.schema import ConfigError, compose
from auvsim.onboard.sensors import HADCPSettings, SonarSettings
from planner.intervals import check_intervals, in_interval, parse_interval
from planner.search.de import DESettings
from planner.search.jade import JADESettings
from planner.search.polish import PolishSettings
from planner.settings import EvaluatorSettings, ForecastSettings, TestbedSettings

SETTINGS = (
    SonarSettings,
    HADCPSettings,
    DESettings,
    JADESettings,
    PolishSettings,
    EvaluatorSettings,
    ForecastSettings,
    TestbedSettings,
)


def _probes(spec: str) -> list[float]:
    """Values at and just beyond each finite bound of ``spec``."""
    whole, lo, hi, _, _ = parse_interval(spec)
    out = []
    for b in (lo, hi):
        if math.isinf(b):
            continue
        eps = 1.0 if whole else max(abs(b) * 1e-6, 1e-6)
        out += [b - eps, b, b + eps]
    return out


def test_interval_arithmetic_by_hand():
    assert in_interval(0.5, "(0, 1]") and in_interval(1.0, "(0, 1]")
    assert not in_interval(0.0, "(0, 1]") and not in_interval(1.0, "[0, 1)")
    assert in_interval(3, "int [3, 10]") and not in_interval(3.5, "int [3, 10]")
    assert not in_interval(math.nan, "(-inf, inf)") and not in_interval(math.inf, "(0, inf)")
    assert in_interval(math.inf, "(0, inf]")
    with pytest.raises(ValueError, match="bad interval"):
        parse_interval("0..1")


@pytest.mark.parametrize("cls", SETTINGS, ids=lambda c: c.__name__)
def test_every_settings_field_obeys_its_rule_at_every_bound(cls):
    """The constructor accepts a value exactly when the table's interval holds it: a check
    written a second time in ``__post_init__`` with another bound fails here."""
    assert cls.RULES, cls
    base = cls()
    for name, spec in cls.RULES.items():
        for v in _probes(spec):
            value = (v,) if isinstance(getattr(base, name), tuple) else v
            if parse_interval(spec)[0]:
                value = int(v) if not isinstance(value, tuple) else value
            if in_interval(v, spec):
                dataclasses.replace(base, **{name: value})
            else:
                with pytest.raises(ValueError, match=name):
                    dataclasses.replace(base, **{name: value})


def test_the_config_reads_the_settings_rules():
    for key, (cls, name) in validation.SETTINGS_RULE_SOURCES.items():
        assert validation.NUMERIC_RULES[key] == cls.RULES[name], key
    # every numeric field of these settings that the config exposes comes from the table
    assert len(validation.SETTINGS_RULE_SOURCES) >= 30


def test_config_and_settings_agree_at_every_bound_of_a_shared_key():
    """The command line refuses a value exactly when the settings class would."""
    cfg0 = compose(["scenario=open_water"])
    for key, (cls, name) in validation.SETTINGS_RULE_SOURCES.items():
        spec = cls.RULES[name]
        for v in _probes(spec):
            if "[*]" in key:
                continue
            cfg = cfg0.copy()
            OmegaConf.update(cfg, key, int(v) if parse_interval(spec)[0] else v)
            settings_ok = in_interval(v, spec)
            try:
                validation.check_numbers(cfg)
                config_ok = True
            except ConfigError:
                config_ok = False
            assert config_ok == settings_ok, (key, v)


def test_check_intervals_names_the_owner_field_and_interval():
    with pytest.raises(ValueError, match=r"^sonar sigma_m must be in \(0, inf\); got -1$"):
        SonarSettings(sigma_m=-1)
    with pytest.raises(ValueError, match="s a must be a number in"):
        check_intervals(type("S", (), {"a": "text"})(), {"a": "(0, 1)"}, "s")
