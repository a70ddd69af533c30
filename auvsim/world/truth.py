"""The truth world: currents, moving obstacles and the chart, from a scenario and a seed.

The current is the sum of the scenario's parts (:mod:`auvsim.world.current_parts`): the moving
vortices simulated here, plus any background, tide and gridded ocean-model field.

The truth is what the vehicle is pushed by and what the sensors measure; it never reaches the
planner directly (the planner sees tracker forecasts, or the truth only through the explicit
``oracle`` forecast used for ablations).

Motion models (paper Sec. 2.2-2.3):

* vortex centres: constant velocity plus process noise, Eq. 11 with F_CV and Q of Eq. 7
  (white-noise acceleration of intensity ``q_centre``); strength Γ and radius δ random-walk with
  intensities ``q_gamma``/``q_delta`` (per sqrt(s));
* obstacles: Eq. 6-7 with intensity ``obstacles.q`` (``obstacles.motion: cv``, the paper's),
  or coordinated turns / a straight-turn Markov switch with the same noise
  (``ct``, ``switching``: :mod:`auvsim.world.obstacle_motion`, issue 24).

Trajectories are sampled every ``truth_dt_s`` over a fixed horizon (``TRUTH_HORIZON_S``, the
default mission limit of 3000 s plus 100 s) when the world is generated, whatever the caller's
mission length, so a state at any time is a pure function of (scenario, seed, env_seed):
linear interpolation between samples, constant-velocity extrapolation past the end (strength
and radius held).
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from auvsim.world.current_parts import build_parts, onboard_prior, resolve_parts
from auvsim.world.obstacle_motion import (
    MOTIONS,
    constant_turn_rates,
    simulate_turning_steps,
    switching_turn_rates,
)
from auvsim.world.resumable import drain
from planner.chart.grid import Chart
from planner.currents.fields import (
    CurrentField,
    LinearCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
    max_speed_on_grid,
)
from planner.tracking.motion_model import cv_process_noise, cv_transition

__all__ = [
    "TRUTH_HORIZON_S", "RandomStreams", "TruthWorld", "build_chart", "drain", "simulate_cv",
    "simulate_cv_steps",
]  # fmt: skip

#: The truth is sampled over this horizon [s] for every world (see the module docstring).
TRUTH_HORIZON_S = 3100.0

# New streams go at the end: SeedSequence.spawn gives the same first children for any count,
# so adding one never changes the draws of the others.
STREAM_NAMES = (
    "layout", "world_noise", "sonar", "hadcp", "navigation", "planner", "misc", "hadcp_bins",
    "vortex_route", "manoeuvres",
)  # fmt: skip


@dataclass(frozen=True)
class RandomStreams:
    """Independent RNG streams spawned from one seed (one per component).

    ``layout`` draws the initial world (vortex and obstacle placement); ``world_noise`` the
    truth process noise. ``env_seed`` (default = ``seed``) seeds only ``world_noise``, so the
    same planned world can be re-run under different environment variations.
    """

    seed: int
    env_seed: int | None = None

    def generator(self, name: str) -> np.random.Generator:
        if name not in STREAM_NAMES:
            raise ValueError(f"unknown RNG stream {name!r}; known: {', '.join(STREAM_NAMES)}")
        root = self.env_seed if (name == "world_noise" and self.env_seed is not None) else self.seed
        children = np.random.SeedSequence(int(root)).spawn(len(STREAM_NAMES))
        return np.random.default_rng(children[STREAM_NAMES.index(name)])


def simulate_cv(
    x0: np.ndarray, q: float, dt_s: float, n_steps: int, rng: np.random.Generator
) -> np.ndarray:
    """Sample CV trajectories with Eq. 7 process noise.

    Args:
        x0: (K, 4) initial states [x, y, vx, vy].
    Returns:
        (n_steps + 1, K, 4) states at t = 0, dt, ..., n_steps·dt.
    """
    return drain(simulate_cv_steps(x0, q, dt_s, n_steps, rng))


#: Steps of a trajectory simulated between two pauses of a resumable generation (about 1 ms).
STEPS_PER_SLICE = 250


def simulate_cv_steps(
    x0: np.ndarray, q: float, dt_s: float, n_steps: int, rng: np.random.Generator
) -> Generator[None, None, np.ndarray]:
    """:func:`simulate_cv` resumable: pauses (yields None) after each ``STEPS_PER_SLICE``
    steps and returns the same trajectories, to the bit (the noise is drawn before the
    first step, so a pause changes no draw)."""
    x0 = np.atleast_2d(np.asarray(x0, float))
    f = cv_transition(dt_s)
    out = np.empty((n_steps + 1,) + x0.shape)
    out[0] = x0
    if q > 0:
        chol = np.linalg.cholesky(cv_process_noise(dt_s, q))
        noise = rng.standard_normal((n_steps,) + x0.shape) @ chol.T
    else:
        noise = np.zeros((n_steps,) + x0.shape)
    for k in range(n_steps):
        out[k + 1] = out[k] @ f.T + noise[k]
        if (k + 1) % STEPS_PER_SLICE == 0:
            yield
    return out


@dataclass(frozen=True)
class TruthWorld:
    """The true environment of one run.

    Attributes:
        chart: land + static obstacles (cages, no-fly zones).
        current: the true current field (absolute time).
        times_s: (T,) sample times of the truth trajectories.
        vortex_track: (T, V, 6) vortex states [x, y, vx, vy, Γ, δ] (empty V = 0 if none).
        obstacle_track: (T, K, 4) obstacle states [x, y, vx, vy].
        obstacle_radii: (K,) [m].
    """

    chart: Chart
    current: CurrentField
    times_s: np.ndarray
    vortex_track: np.ndarray
    obstacle_track: np.ndarray
    obstacle_radii: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    speed_mps: float
    #: The non-vortex parts of ``current`` (background, tide, gridded), summed.
    background: CurrentField = ZeroCurrent()
    #: The parts the vehicle carries as prior knowledge (``onboard: true``), summed.
    prior: CurrentField = ZeroCurrent()

    # ------------------------------------------------------------------ queries
    @property
    def region(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return self.chart.bounds

    @property
    def n_vortices(self) -> int:
        return self.vortex_track.shape[1]

    @property
    def n_obstacles(self) -> int:
        return self.obstacle_track.shape[1]

    def _states_at(self, track: np.ndarray, times_s) -> np.ndarray:
        """Truth states (n, K, d) at times (n,): linear between samples, CV past the ends."""
        t = np.asarray(times_s, float).reshape(-1)
        times = self.times_s
        if track.shape[1] == 0 or t.size == 0:
            return np.zeros((t.size,) + track.shape[1:])
        # minimum(maximum()) is np.clip to the bit, at a third of its call overhead (this runs
        # several times per mission tick on arrays of ten rows).
        k = np.minimum(np.maximum(np.searchsorted(times, t, side="right") - 1, 0), len(times) - 2)
        w = np.minimum(np.maximum((t - times[k]) / (times[k + 1] - times[k]), 0.0), 1.0)
        s = track[k] * (1.0 - w[:, None, None]) + track[k + 1] * w[:, None, None]
        extra = (t - np.minimum(np.maximum(t, times[0]), times[-1]))[:, None]
        s[..., 0] += s[..., 2] * extra
        s[..., 1] += s[..., 3] * extra
        return s

    def obstacle_states_many(self, times_s: np.ndarray) -> np.ndarray:
        """(n, K, 4) true obstacle states at each of ``times_s`` (n,) (vectorised)."""
        return self._states_at(self.obstacle_track, times_s)

    def vortex_states(self, t_s: float) -> np.ndarray:
        """(V, 6) true vortex parameters at ``t_s``."""
        return self._states_at(self.vortex_track, t_s)[0]

    def obstacle_states(self, t_s: float) -> np.ndarray:
        """(K, 4) true obstacle states [x, y, vx, vy] at ``t_s``."""
        return self._states_at(self.obstacle_track, t_s)[0]

    # ------------------------------------------------------------------ construction
    @classmethod
    def generate(
        cls,
        scenario,
        seed: int,
        *,
        env_seed: int | None = None,
        chart: Chart | None = None,
    ) -> TruthWorld:
        """Draw the truth of ``scenario`` (an ``auvsim.config.schema.ScenarioConfig``-like object).

        The same (scenario, seed, env_seed) always gives the same world.
        """
        return drain(cls.generate_steps(scenario, seed, env_seed=env_seed, chart=chart))

    @classmethod
    def generate_steps(
        cls,
        scenario,
        seed: int,
        *,
        env_seed: int | None = None,
        chart: Chart | None = None,
    ) -> Generator[None, None, TruthWorld]:
        """:meth:`generate` resumable, for work spread over idle moments (a vector env's
        worker builds its next episode's world while it waits for a command): pauses
        (yields None) between pieces of about a millisecond (blocks of the vortices' and
        obstacles' simulation, each instant of the speed-cap check) and returns the world of
        :meth:`generate`, to the bit (:func:`drain` runs it through)."""
        horizon_s = TRUTH_HORIZON_S
        streams = RandomStreams(seed, env_seed)
        layout = streams.generator("layout")
        noise = streams.generator("world_noise")
        w, h = float(scenario.region[0]), float(scenario.region[1])
        if chart is None:
            chart = build_chart(scenario)
        start = np.asarray(scenario.start, float)
        goal = np.asarray(scenario.goal, float)

        # Vortices ------------------------------------------------------------
        cur = scenario.current
        dt_v = float(cur.truth_dt_s)
        n_v = int(np.ceil(horizon_s / dt_v))
        times = np.arange(n_v + 1) * dt_v
        vortex0 = np.zeros((0, 6))
        part_names = resolve_parts(cur)
        # The other parts (background, tide, gridded) add to the vortices (issue 11).
        parts = build_parts(scenario, chart)
        yield
        if "vortices" in part_names:
            vortex0 = _initial_vortices(cur, w, h, layout, chart)
            _place_on_route(vortex0, cur, start, goal, streams.generator("vortex_route"), chart)
            if len(vortex0) and "tide" in parts and bool(cur.random.get("drift_with_tide", False)):
                # The stream carries the eddies; over a mission (minutes) the tide is nearly
                # steady, so the CV model of Eq. 11 with this drift stays a good model.
                vortex0[:, 2:4] += parts["tide"].velocity(vortex0[:, :2], 0.0)
            yield
        if len(vortex0):
            kin = yield from simulate_cv_steps(
                vortex0[:, :4], float(cur.q_centre), dt_v, n_v, noise
            )
            steps = noise.standard_normal((n_v, len(vortex0), 2)) * np.sqrt(dt_v)
            walk = np.concatenate([np.zeros((1, len(vortex0), 2)), np.cumsum(steps, axis=0)])
            gamma = vortex0[:, 4] + float(cur.q_gamma) * walk[..., 0]
            delta = np.maximum(vortex0[:, 5] + float(cur.q_delta) * walk[..., 1], 1.0)
            vortex_track = np.concatenate([kin, gamma[..., None], delta[..., None]], axis=-1)
            current: CurrentField = MovingVortexField(times, vortex_track)
            if not (cur.vortices):  # a drawn field: enforce the speed cap over the mission
                current, vortex_track = yield from _cap_speed_steps(
                    vortex_track, times, w, h, float(cur.random.speed_cap_mps)
                )
        else:
            vortex_track = np.zeros((len(times), 0, 6))
            current = ZeroCurrent()
        background: CurrentField = ZeroCurrent()
        if parts:
            fields = tuple(_simplest(f) for f in parts.values())
            background = fields[0] if len(fields) == 1 else SumCurrent(fields)
            current = (
                background
                if isinstance(current, ZeroCurrent)
                else SumCurrent((current, background))
            )

        # Obstacles -----------------------------------------------------------
        obs = scenario.obstacles
        dt_o = float(obs.truth_dt_s)
        n_o = int(np.ceil(horizon_s / dt_o))
        obs_times = np.arange(n_o + 1) * dt_o
        if obs.explicit:
            x0 = np.array([[o.x, o.y, o.vx, o.vy] for o in obs.explicit], float)
            radii = np.array([o.radius for o in obs.explicit], float)
        else:
            x0, radii = _initial_obstacles(obs.random, chart, start, w, h, layout)
        if len(x0):
            yield
            obstacle_track = yield from _simulate_obstacles(obs, x0, dt_o, n_o, noise, streams)
        else:
            obstacle_track = np.zeros((n_o + 1, 0, 4))
        if dt_o != dt_v:  # keep one time base: resample obstacles onto the vortex clock
            obstacle_track = np.stack(
                [
                    np.interp(times, obs_times, obstacle_track[:, k, c])
                    for k in range(obstacle_track.shape[1])
                    for c in range(4)
                ],
                axis=-1,
            ).reshape(len(times), -1, 4)
        return cls(
            chart=chart,
            current=current,
            times_s=times,
            vortex_track=vortex_track,
            obstacle_track=obstacle_track,
            obstacle_radii=radii,
            start=start,
            goal=goal,
            speed_mps=float(scenario.speed_mps),
            background=background,
            prior=onboard_prior(scenario, parts),
        )


def _simulate_obstacles(
    obs, x0: np.ndarray, dt_s: float, n_steps: int, noise: np.random.Generator, streams
) -> Generator[None, None, np.ndarray]:
    """(n_steps + 1, K, 4) obstacle states under ``obs.motion`` (cv | ct | switching),
    resumable as :func:`simulate_cv_steps`.

    The ``manoeuvres`` stream gives one child generator per obstacle; a CV world never
    touches it (so the paper's worlds draw exactly what they drew before issue 24).
    """
    if obs.motion == "cv":
        return (yield from simulate_cv_steps(x0, float(obs.q), dt_s, n_steps, noise))
    rngs = streams.generator("manoeuvres").spawn(len(x0))
    rate_range = (float(obs.turn_rate_range_rad_s[0]), float(obs.turn_rate_range_rad_s[1]))
    if obs.motion == "ct":
        rates = constant_turn_rates(rngs, n_steps, rate_range)
        for k, o in enumerate(obs.explicit or []):  # an explicit rate overrides the draw
            if o.get("turn_rate_rad_s") is not None:
                rates[:, k] = float(o.turn_rate_rad_s)
    elif obs.motion == "switching":
        rates = switching_turn_rates(
            rngs, n_steps, dt_s, float(obs.mean_straight_s), float(obs.mean_turn_s), rate_range
        )
    else:
        raise ValueError(f"unknown obstacle motion {obs.motion!r}; known: {', '.join(MOTIONS)}")
    return (yield from simulate_turning_steps(x0, rates, float(obs.q), dt_s, noise))


def _simplest(f: CurrentField) -> CurrentField:
    """A steady, gradient-free background as :class:`UniformCurrent` (the compiled paths of
    the hull and the evaluator know it; a :class:`LinearCurrent` goes the generic way)."""
    if isinstance(f, LinearCurrent) and not np.any(f.gradient_per_s) and not np.any(f.rate_mps2):
        u, v = (float(c) for c in f.velocity_mps)  # velocity_mps: (2,)
        return UniformCurrent((u, v))
    return f


def build_chart(scenario) -> Chart:
    """The scenario's chart: none (open water), "luxi", or a file; plus static no-fly zones."""
    w, h = float(scenario.region[0]), float(scenario.region[1])
    res = float(scenario.chart_resolution_m)
    if scenario.chart in (None, "", "none"):
        chart = Chart.empty(w, h, res)
    else:
        from auvsim.world.charts import load_chart

        origin = scenario.get("chart_origin_lonlat", None)
        chart = load_chart(
            str(scenario.chart),
            resolution_m=res,
            size_m=(w, h),
            origin_lonlat=tuple(origin) if origin else None,
        )
    zones = list(scenario.static_zones or [])
    if zones:
        chart = chart.with_disks(
            np.array([[z.x, z.y] for z in zones], float), np.array([z.radius for z in zones])
        )
    return chart


def _initial_vortices(
    cur, w: float, h: float, rng: np.random.Generator, chart: Chart
) -> np.ndarray:
    if cur.vortices:
        return np.array([[v.x, v.y, v.vx, v.vy, v.gamma, v.delta] for v in cur.vortices], float)
    g = cur.random
    n = int(g.count)
    m = float(g.margin_m)
    xy = rng.uniform([m, m], [w - m, h - m], size=(n, 2))
    for i in range(n):  # vortex centres over water (redraw those that fall on land)
        for _ in range(1000):
            if bool(chart.is_free(xy[i])):
                break
            xy[i] = rng.uniform([m, m], [w - m, h - m])
    heading = rng.uniform(0.0, 2.0 * np.pi, size=n)
    vel = float(g.drift_speed_mps) * np.stack((np.cos(heading), np.sin(heading)), axis=-1)
    sign = rng.choice([-1.0, 1.0], size=n)
    gamma = sign * rng.uniform(g.gamma_range[0], g.gamma_range[1], size=n)
    delta = rng.uniform(g.delta_range[0], g.delta_range[1], size=n)
    return np.column_stack((xy, vel, gamma, delta))


def _place_on_route(
    vortex0: np.ndarray, cur, start: np.ndarray, goal: np.ndarray, rng, chart: Chart
) -> None:
    """Centre the first ``len(random.route_fractions)`` drawn vortices (V, 6) on the straight
    start-goal line (in place), at those fractions of its length, shifted sideways by a uniform
    draw in ±``route_offset_m`` (redrawn while the centre falls on land; the line itself after
    100 tries). A vortex near the start is one the H-ADCP tracks before departure; one further
    along is met by the re-sensing en route. The offsets come from their own stream
    (``vortex_route``), so every other draw of the layout is what it was without them.
    """
    if cur.vortices or not len(cur.random.get("route_fractions", ())):
        return
    along = goal - start
    normal = np.array([-along[1], along[0]]) / max(float(np.hypot(*along)), 1e-9)
    spread = float(cur.random.get("route_offset_m", 0.0))
    for i, f in enumerate(cur.random.route_fractions):
        on_line = start + float(f) * along
        centre = on_line
        for _ in range(100):
            candidate = on_line + rng.uniform(-spread, spread) * normal
            if bool(chart.is_free(candidate)):
                centre = candidate
                break
        vortex0[i, :2] = centre


def _cap_speed_steps(
    track: np.ndarray, times: np.ndarray, w: float, h: float, cap: float
) -> Generator[None, None, tuple[MovingVortexField, np.ndarray]]:
    """Scale all strengths so the current stays below ``cap`` over the region (paper Sec. 5).

    The peak speed is checked on a 101² grid at several instants across the horizon; the
    Lamb-Oseen field is linear in Γ, so one scale factor makes the whole field compliant.
    Resumable: pauses after each instant's check.
    """
    field = MovingVortexField(times, track)
    peaks = []
    for t in np.linspace(times[0], times[-1], 7):
        yield
        peaks.append(max_speed_on_grid(field, (0.0, 0.0), (w, h), t, n=101))
    peak = max(peaks)
    target = 0.97 * cap  # a little head-room for the grid's sampling of the peak
    if peak > target:
        track = track.copy()
        track[..., 4] *= target / peak
        field = MovingVortexField(times, track)
    return field, track


def _initial_obstacles(
    gen, chart: Chart, start: np.ndarray, w: float, h: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    speeds = np.asarray(list(gen.speeds_mps), float)
    n = len(speeds)
    if n == 0:
        return np.zeros((0, 4)), np.zeros(0)
    box = list(gen.spawn_box) or [0.0, 0.0, w, h]
    out = np.zeros((n, 4))
    for i in range(n):
        for _ in range(1000):  # rejection: on water, away from the start
            p = rng.uniform(box[:2], box[2:])
            if chart.is_free(p) and np.hypot(*(p - start)) >= gen.min_distance_to_start_m:
                break
        heading = rng.uniform(0.0, 2.0 * np.pi)
        out[i] = [p[0], p[1], speeds[i] * np.cos(heading), speeds[i] * np.sin(heading)]
    return out, np.full(n, float(gen.radius_m))
