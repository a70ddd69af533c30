"""Tests of auvsim.onboard.sensors (statistics of sonar / H-ADCP / navigation) and of the chain
H-ADCP -> VortexTracker -> kalman_forecast on the open_water scenario (paper 5.1)."""

from __future__ import annotations

import numpy as np
import pytest

from auvsim.onboard.sensors import (
    HADCP,
    HADCPSettings,
    Navigation,
    NavigationSettings,
    Sonar,
    SonarSettings,
    segment_distance,
)
from planner.forecast.providers import ForecastSettings, kalman_forecast, static_snapshot
from planner.tracking.tracks import TrackerSettings, VortexTracker


def test_sonar_detection_clutter_and_noise_statistics():
    s = SonarSettings(range_m=300.0, p_detect=0.9, clutter_rate=5.0, sigma_m=2.0)
    sonar = Sonar(s, np.random.default_rng(0))
    obs = np.array([[100.0, 0.0], [0.0, -250.0], [400.0, 0.0]])  # the last is out of range
    n = 20000
    det = np.zeros(3)
    errs, n_clutter, r_clutter = [], [], []
    for _ in range(n):
        z, src = sonar.scan(np.zeros(2), 0.0, obs, return_sources=True)
        for j in range(3):
            det[j] += np.sum(src == j)
        errs.append(z[src == 0] - obs[0])
        n_clutter.append(np.sum(src == -1))
        r_clutter.append(np.hypot(*z[src == -1].T))
    p = det / n
    se = np.sqrt(0.9 * 0.1 / n)
    assert abs(p[0] - 0.9) < 4 * se and abs(p[1] - 0.9) < 4 * se and p[2] == 0
    e = np.concatenate(errs)
    assert abs(e.std(axis=0) - 2.0).max() < 0.05 and abs(e.mean(axis=0)).max() < 0.05
    nc = np.array(n_clutter)
    # Poisson: mean = variance = rate.
    assert abs(nc.mean() - 5.0) < 0.07 and abs(nc.var() - 5.0) < 0.25
    r = np.concatenate(r_clutter)
    # Uniform over the disk: E[r] = 2R/3, all inside.
    assert abs(r.mean() - 200.0) < 1.0 and r.max() <= 300.0
    assert s.clutter_density == pytest.approx(5.0 / (np.pi * 300.0**2))


def test_sonar_sector_and_shuffle_and_determinism():
    s = SonarSettings(fov_deg=90.0, clutter_rate=20.0)
    sonar = Sonar(s, np.random.default_rng(1))
    heading = np.pi / 2  # looking north
    z = np.concatenate([sonar.scan(np.zeros(2), heading, np.zeros((0, 2))) for _ in range(200)])
    bearing = np.degrees(np.arctan2(z[:, 1], z[:, 0]))
    assert bearing.min() >= 45.0 - 1e-9 and bearing.max() <= 135.0 + 1e-9
    cov = sonar.covers(np.zeros(2), heading, np.array([[0, 100.0], [100.0, 0], [0, -100.0]]))
    np.testing.assert_array_equal(cov, [True, False, False])
    assert s.area_m2 == pytest.approx(np.pi * 300**2 / 4)

    obs = np.array([[0.0, 50.0], [10.0, 80.0], [-5, 120.0]])
    a = Sonar(s, np.random.default_rng(9)).scan(np.zeros(2), heading, obs, return_sources=True)
    b = Sonar(s, np.random.default_rng(9)).scan(np.zeros(2), heading, obs, return_sources=True)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    # Shuffled: over many scans a target's detection is not always the first row.
    son = Sonar(SonarSettings(p_detect=1.0, clutter_rate=5.0), np.random.default_rng(3))
    first = [son.scan(np.zeros(2), 0.0, obs[:1], return_sources=True)[1][0] for _ in range(200)]
    assert 0.05 < np.mean(np.array(first) == 0) < 0.6


def test_duty_cycle_and_validation():
    sonar = Sonar(SonarSettings(period_s=2.0), np.random.default_rng(0))
    due = [sonar.due(t) for t in np.arange(0.0, 8.0, 1.0)]
    assert due == [True, False, True, False, True, False, True, False]
    sonar.enabled = False
    assert not sonar.due(10.0)
    sonar.enabled = True
    assert sonar.due(10.5)  # back from standby: due at once
    with pytest.raises(ValueError, match="p_detect"):
        SonarSettings(p_detect=1.5)
    with pytest.raises(ValueError, match="Generator"):
        Sonar(SonarSettings(), 42)
    with pytest.raises(ValueError, match="own_xy"):
        sonar.scan(np.zeros(3), 0.0, np.zeros((0, 2)))


def test_hadcp_visibility_and_paper_noise_variances():
    st = np.array(
        [
            [200.0, 10.0, 0.1, 0.0, 200.0, 50.0],  # 10 m off the beam: sensed
            [200.0, 150.0, 0.0, 0.1, -150.0, 60.0],  # 150 m off, 2δ = 120 m: not sensed
            [420.0, 0.0, 0.0, 0.0, 100.0, 50.0],  # 120 m beyond the 300 m tip, 2δ = 100 m
            [-60.0, 0.0, 0.0, 0.0, 100.0, 40.0],  # 60 m behind, 2δ = 80 m: sensed
        ]
    )
    h = HADCP(HADCPSettings(), np.random.default_rng(0))
    np.testing.assert_array_equal(h.senses(np.zeros(2), 0.0, st), [True, False, False, True])
    assert segment_distance(np.array([420.0, 0.0]), np.zeros(2), np.array([300.0, 0])) == 120.0
    errs = []
    for _ in range(20000):
        z, src = h.measure(np.zeros(2), 0.0, st, return_sources=True)
        order = np.argsort(src)
        errs.append(z[order] - st[np.sort(src)][:, [0, 1, 4, 5]])
    e = np.concatenate(errs)
    # Variances (not standard deviations): centre 1 m², Γ 0.5, δ 0.5.
    np.testing.assert_allclose(e.var(axis=0), [1.0, 1.0, 0.5, 0.5], rtol=0.03)
    assert HADCPSettings().measurement_std[2] == pytest.approx(0.5**0.5)


def test_hadcp_estimator_is_a_strategy():
    class Exact:
        def estimate(self, own_xy, own_heading_rad, vortex_states, sensed, rng):
            return vortex_states[sensed][:, [0, 1, 4, 5]]

    st = np.array([[100.0, 0.0, 0.0, 0.0, 80.0, 30.0]])
    h = HADCP(HADCPSettings(), np.random.default_rng(0), estimator=Exact())
    np.testing.assert_array_equal(h.measure(np.zeros(2), 0.0, st), [[100.0, 0.0, 80.0, 30.0]])


def test_navigation_noise():
    nav = Navigation(NavigationSettings(), np.random.default_rng(0))
    xy, v = nav.measure(np.array([1.0, 2.0]), np.array([0.5, 0.0]))
    np.testing.assert_array_equal(xy, [1.0, 2.0])
    np.testing.assert_array_equal(v, [0.5, 0.0])
    nav = Navigation(
        NavigationSettings(position_sigma_m=3.0, velocity_sigma_mps=0.1), np.random.default_rng(1)
    )
    out = np.array([np.r_[nav.measure(np.zeros(2), np.zeros(2))] for _ in range(20000)])
    np.testing.assert_allclose(out.std(axis=0), [3.0, 3.0, 0.1, 0.1], rtol=0.03)


# --------------------------------------------------------------------------------------
# Paper 5.1: vortex forecasting on open_water
# --------------------------------------------------------------------------------------


def open_water_forecast_rms(seed: int, sense_scans: int = 30, lead_s: float = 300.0):
    """Sense the open_water vortices before departure, forecast, compare at +lead_s.

    The vehicle waits at the start and sweeps the H-ADCP over ``presense_bearings``
    bearings spread over the quadrant that holds the region (the start is its south-west
    corner; one bearing per 10 s period, range 700 m), as
    the paper's "sensed by the H-ADCP for several intervals" before departure. Returns
    (RMS of the Kalman forecast, RMS of the static snapshot) of the current-vector error
    over a 51 × 51 grid of the region at ``t0 + lead_s`` [m/s].
    """
    from auvsim.config.schema import compose
    from auvsim.world.truth import RandomStreams, TruthWorld

    cfg = compose(["scenario=open_water"]).scenario
    world = TruthWorld.generate(cfg, seed)
    hc = cfg.sensors.hadcp
    hs = HADCPSettings(
        range_m=hc.range_m,
        influence_factor=hc.influence_factor,
        p_detect=hc.p_detect,
        centre_var_m2=hc.centre_var_m2,
        gamma_var=hc.gamma_var,
        delta_var=hc.delta_var,
        period_s=hc.period_s,
    )
    hadcp = HADCP(hs, RandomStreams(seed).generator("hadcp"))
    trk = VortexTracker(TrackerSettings.vortices())
    start = np.asarray(cfg.start, float)
    for k in range(sense_scans):
        t = k * hs.period_s
        heading = 0.5 * np.pi * (k % hc.presense_bearings) / (hc.presense_bearings - 1)
        z = hadcp.measure(start, heading, world.vortex_states(t))
        trk.step(t, z, in_view=lambda x, h=heading: hadcp.senses(start, h, x))
    t0 = (sense_scans - 1) * hs.period_s
    fs = ForecastSettings()
    fm = kalman_forecast([], trk.tracks, t0, fs)
    sm = static_snapshot([], trk.tracks, t0, fs)
    g = np.linspace(0.0, 500.0, 51)
    xy = np.stack(np.meshgrid(g, g), axis=-1)
    t1 = t0 + lead_s
    truth = world.current.velocity(xy, t1)

    def rms(f):
        return float(np.sqrt(np.mean(np.sum((f.velocity(xy, t1) - truth) ** 2, axis=-1))))

    return rms(fm.current), rms(sm.current), len(trk.tracks), world.n_vortices


@pytest.mark.slow
def test_open_water_vortex_forecast_rms_at_300_s_below_5_cm_s():
    out = [open_water_forecast_rms(seed) for seed in range(5)]
    kal = np.array([o[0] for o in out])
    sta = np.array([o[1] for o in out])
    print(
        f"open_water +300 s forecast RMS [m/s]: kalman {kal.round(4)} mean {kal.mean():.4f}; "
        f"static {sta.round(4)} mean {sta.mean():.4f}"
    )
    assert all(o[2] == o[3] for o in out), "every vortex tracked"
    assert kal.max() < 0.05
    assert np.all(kal < sta)  # predicting beats freezing the field
