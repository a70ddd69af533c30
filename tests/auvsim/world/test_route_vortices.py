"""Vortices on the route (``scenario.current.random.route_fractions``, issue 23 item 7): the
luxi main job meets a vortex it tracks before departure, in every world, by design."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.config.prepare import prepare
from auvsim.config.schema import ConfigError, compose
from auvsim.mission.loop import Mission


def _route_frame(world):
    along = world.goal - world.start
    length = float(np.hypot(*along))
    unit = along / length
    return unit, np.array([-unit[1], unit[0]]), length


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_luxi_puts_two_vortices_on_the_route_and_leaves_the_rest(seed):
    cfg, world, _ = prepare(["scenario=luxi", f"seed={seed}"])
    fractions = list(cfg.scenario.current.random.route_fractions)
    offset = float(cfg.scenario.current.random.route_offset_m)
    assert fractions == [0.2, 0.5] and offset == 60.0
    unit, normal, length = _route_frame(world)
    v0 = world.vortex_track[0]
    for i, f in enumerate(fractions):
        d = v0[i, :2] - world.start
        assert float(d @ unit) == pytest.approx(f * length, abs=1e-9)
        assert abs(float(d @ normal)) <= offset
        assert bool(world.chart.is_free(v0[i, :2]))
    # The offsets have their own stream: the other vortices and every obstacle are drawn as
    # in the same scenario without route vortices (the strength cap may rescale Γ alike).
    _, plain, _ = prepare(
        ["scenario=luxi", f"seed={seed}", "scenario.current.random.route_fractions=[]"]
    )
    np.testing.assert_array_equal(world.obstacle_track, plain.obstacle_track)
    np.testing.assert_array_equal(
        v0[2:, [0, 1, 2, 3, 5]], plain.vortex_track[0][2:, [0, 1, 2, 3, 5]]
    )
    assert not np.array_equal(v0[:2, :2], plain.vortex_track[0][:2, :2])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_luxi_tracks_a_vortex_before_departure(seed):
    cfg, world, _ = prepare(["scenario=luxi", f"seed={seed}", "mission.record=false"])
    mission = Mission(cfg, world)
    mission._presense()
    tracks = mission.onboard.vortex_tracker.tracks
    assert sum(t.confirmed for t in tracks) >= 1
    # The track follows the route vortex 20 % out: within 15 m of its true centre at t = 0.
    true0 = world.vortex_states(0.0)[0, :2]
    assert min(np.hypot(*(t.position - true0)) for t in tracks) < 15.0


@pytest.mark.parametrize(
    ("override", "phrase"),
    [
        (
            "scenario.current.random.route_fractions=[0.2,1.5]",
            r"route_fractions\[1\] must be in \(0, 1\)",
        ),
        ("scenario.current.random.route_offset_m=-1", r"route_offset_m must be in \[0, inf\)"),
        ("scenario.current.random.count=1", "route_fractions has 2 entries but"),
    ],
)
def test_bad_route_settings_are_one_line(override, phrase):
    with pytest.raises(ConfigError, match=phrase) as info:
        compose(["scenario=luxi", override])
    assert "\n" not in str(info.value)
