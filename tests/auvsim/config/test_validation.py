"""Validation of every numeric key (issue 14): coverage of the schema, intervals, relations,
the memory estimate (hand computations), and the paper's scenarios still pass."""

import copy
import math

import pytest
from omegaconf import OmegaConf

from auvsim.config import schema as schema
from auvsim.config import validation as validation
from auvsim.config.schema import ConfigError, compose, known_scenarios
from planner.intervals import parse_interval


def test_every_numeric_key_of_the_schema_has_a_rule():
    keys = set(schema.numeric_keys())
    # a few we know must be there (nested, list items, optional)
    assert {
        "seed",
        "env_seed",
        "scenario.current.vortices[*].gamma",
        "mission.replan.sensing_s",
    } <= keys
    missing = sorted(keys - set(validation.NUMERIC_RULES))
    assert not missing, f"numeric keys without an accepted interval in NUMERIC_RULES: {missing}"
    # (A rule for a key this schema lacks is harmless: other branches add keys, and the rule
    # waits for them; every rule must still parse.)
    for spec in validation.NUMERIC_RULES.values():
        validation.in_interval(1.0, spec)


@pytest.mark.parametrize(
    ("value", "spec", "inside"),
    [
        (0.0, "(0, 1]", False),
        (1e-300, "(0, 1]", True),
        (1.0, "(0, 1]", True),
        (1.0 + 1e-12, "(0, 1]", False),
        (1.0, "[0, 1)", False),
        (0.0, "[0, 1)", True),
        (3.0, "int [0, inf)", True),
        (1.5, "int [0, inf)", False),
        (-1.0, "int [0, inf)", False),
        (-1e308, "(-inf, inf)", True),
        (360.0, "(0, 360]", True),
        (2.5, "(0, 2.5]", True),
    ],
)
def test_interval_membership(value, spec, inside):
    assert validation.in_interval(value, spec) is inside


@pytest.mark.parametrize("name", known_scenarios())
def test_the_shipped_scenarios_and_planners_pass(name):
    for planner in ("ocip", "scp", "fcp", "sep", "fep"):
        compose([f"scenario={name}", f"planner={planner}"])


def test_every_rule_rejects_a_value_just_outside_it():
    """For each scalar key with a finite bound, a value just past the bound is refused.

    The config is composed once and each bad value set into a copy, which the validation
    then reads (Hydra's compose is 0.17 s a call; the command line's own path, overrides
    through Hydra, is tested case by case in tests/test_bad_input.py)."""
    schema_keys = set(schema.numeric_keys())
    base = compose(["scenario=open_water"])
    tried = 0
    for key, spec in validation.NUMERIC_RULES.items():
        if "[*]" in key or key in ("env_seed",) or key not in schema_keys:
            continue
        whole, lo, hi, lo_closed, hi_closed = parse_interval(spec)
        for bound, inclusive, step in ((lo, lo_closed, -1), (hi, hi_closed, +1)):
            b = float(bound)
            if math.isinf(b):
                continue
            bad = b + step * (1 if whole else (1e-9 if inclusive else 0.0))
            if not whole and inclusive:
                bad = b + step * max(abs(b) * 1e-6, 1e-6)
            cfg = copy.deepcopy(base)
            OmegaConf.update(cfg, key, int(bad) if whole else bad)
            with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
                schema.validate(cfg)
            tried += 1
    assert tried >= 30


def test_memory_estimate_by_hand():
    cfg = compose(
        [
            "scenario=open_water",
            "scenario.region=[1000,600]",
            "scenario.chart_resolution_m=5",
            "mission.max_time_s=900",
            "mission.control_dt_s=0.1",
            "scenario.current.truth_dt_s=2",
            "scenario.obstacles.truth_dt_s=1",
            "scenario.current.random.count=3",
            "scenario.obstacles.random.speeds_mps=[0.1,0.1]",
        ]
    )
    parts = validation.estimate_memory_bytes(cfg)
    assert parts["chart"] == 64 * 200 * 120
    # horizon 1000 s: 501 vortex steps, 1001 obstacle steps; 3 vortices, 2 obstacles
    assert parts["truth"] == 3 * 8 * (501 * 6 * 3 + (1001 + 501) * 4 * 2 + 501)
    assert parts["trajectory"] == pytest.approx(2 * 8 * 18 * 9000)


def test_memory_refusal_names_the_figure_and_the_limit(monkeypatch):
    monkeypatch.setattr(validation, "memory_limit_bytes", lambda: 2.0**30)
    # 2000 m x 2000 m at 1 m: 4e6 cells x 64 B = 0.238 GB: accepted under 1 GB
    compose(["scenario=open_water", "scenario.region=[2000,2000]", "scenario.chart_resolution_m=1"])
    # 2200 m at 0.5 m: 4400² cells x 64 B = 1.239e9 B (1.154 GB), trajectory 2·8·18·30000 B,
    # truth 24·(3101·6·4 + 3101) B: 1.2495e9 B = 1.164 GB in all
    with pytest.raises(ConfigError) as info:
        compose(
            [
                "scenario=open_water",
                "scenario.region=[2200,2200]",
                "scenario.chart_resolution_m=0.5",
            ]
        )
    msg = str(info.value)
    assert "about 1.16 GB of memory (chart 1.15 GB)" in msg and "the limit 1 GB" in msg


def test_clock_relations():
    compose(["mission.physics_dt_s=0.05", "mission.control_dt_s=0.5"])
    compose(["mission.physics_dt_s=0.0001", "mission.control_dt_s=0.1"])
    for over, phrase in [
        (
            ["mission.physics_dt_s=0.001", "mission.control_dt_s=0.3"],
            "must divide the 1 s loop tick",
        ),
        (["mission.physics_dt_s=0.04", "mission.control_dt_s=0.1"], "whole multiple"),
        (["mission.physics_dt_s=0.5", "mission.control_dt_s=0.25"], "must be <="),
    ]:
        with pytest.raises(ConfigError, match=phrase):
            compose(over)


def test_control_step_must_be_shorter_than_the_loop_tick():
    """Issue 14 item 1: control_dt_s >= 1 s made advance(1 s) round to 0 steps (no progress)."""
    for value in ("1", "2.5", "100"):
        with pytest.raises(ConfigError, match=r"mission\.control_dt_s must be in \(0, 1\)"):
            compose([f"mission.control_dt_s={value}", "mission.physics_dt_s=0.01"])


def test_non_finite_numbers_are_refused_even_without_a_rule(monkeypatch):
    rules = dict(validation.NUMERIC_RULES)
    del rules["scenario.sensors.sonar.sigma_m"]
    monkeypatch.setattr(validation, "NUMERIC_RULES", rules)
    for value in ("nan", "inf", "-inf"):
        with pytest.raises(ConfigError, match=r"sonar\.sigma_m must be a finite number"):
            compose([f"scenario.sensors.sonar.sigma_m={value}"])
    compose(["scenario.sensors.sonar.sigma_m=-3"])  # no rule: only finiteness is checked
