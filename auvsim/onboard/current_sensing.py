"""Onboard current sensing: the H-ADCP scan, the mean-flow estimate and its forecast (issue 11).

:class:`CurrentSensing` is what the mission loop calls when the H-ADCP is due; it returns
the vortex-parameter scan for the vortex tracker (PMHT + Kalman, unchanged) and, on the
side, keeps

* the background mean-flow Kalman filter (:class:`planner.tracking.background.MeanFlowFilter`),
  fed with the water velocity the vortices and the onboard prior do not explain;
* the map of the water the H-ADCP has covered (:class:`auvsim.onboard.resense.CoverageMap`), which
  the re-sensing trigger reads.

Two sensor models (``sensors.hadcp.model``):

* ``parameters`` (the paper's): :meth:`auvsim.onboard.sensors.HADCP.measure` returns noisy vortex
  parameters; the mean flow is read as the beam-averaged non-vortex water velocity plus
  noise (``background_std_mps``). The vortex scan uses exactly the same random draws as
  before this module existed, so the paper's scenarios are unchanged;
* ``beams``: :meth:`auvsim.onboard.sensors.HADCP.ping` simulates along-beam velocity cells from the
  whole truth field; :func:`planner.tracking.beam_estimator.fit_beams` fits mean flow + vortex
  parameters to them, starting from the tracker's predicted vortices, and its covariances
  go to the tracker (per measurement) and to the mean-flow filter.

The forecast part (:meth:`CurrentSensing.forecast_background`) is ``prior + b(t0) + ḃ (t -
t0)``; the static snapshot freezes it at ``t0``.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import TYPE_CHECKING

import numpy as np

from auvsim.onboard.resense import CoverageMap
from auvsim.onboard.sensors import HADCP
from auvsim.world.current_parts import resolve_parts
from auvsim.world.resumable import drain
from auvsim.world.truth import RandomStreams, TruthWorld
from planner.currents.fields import CurrentField, SumCurrent, ZeroCurrent
from planner.forecast.providers import predict_tracks
from planner.tracking.background import MeanFlowFilter, MeanFlowSettings

if TYPE_CHECKING:  # the beam estimator loads with the first fit (scipy.optimize)
    from omegaconf import DictConfig

    from planner.tracking.beam_estimator import BeamFit

__all__ = ["CurrentSensing"]


class _FrozenField:
    """A field held at its value at ``t_ref_s`` (what a static snapshot plans against)."""

    def __init__(self, field: CurrentField, t_ref_s: float) -> None:
        self.field, self.t_ref_s = field, float(t_ref_s)

    def velocity(self, xy: np.ndarray, t_s=0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        shape = np.broadcast_shapes(xy.shape[:-1], np.shape(t_s))
        return np.broadcast_to(self.field.velocity(xy, self.t_ref_s), shape + (2,)).copy()


#: Bearings of an H-ADCP sweep measured between two pauses of a resumable scan (about 1 ms).
BEARINGS_PER_SLICE = 8


class CurrentSensing:
    """The H-ADCP side of the onboard system (see the module docstring)."""

    def __init__(
        self, cfg: DictConfig, world: TruthWorld, hadcp: HADCP, streams: RandomStreams
    ) -> None:
        sc = cfg.scenario
        self.world = world
        self.hadcp = hadcp
        self.model = str(hadcp.settings.model)
        mode = str(hadcp.settings.mean_flow)
        has_background = any(p != "vortices" for p in resolve_parts(sc.current))
        self.estimate_mean_flow = mode == "on" or (mode == "auto" and has_background)
        self.rng = streams.generator("hadcp_bins")
        self.prior: CurrentField = world.prior
        self.mean_flow = MeanFlowFilter(MeanFlowSettings(), t0_s=-float(cfg.mission.presense_s))
        self.coverage = CoverageMap(
            world.chart.bounds, float(cfg.mission.replan.get("coverage_cell_m", 20.0))
        )
        self.footprint_half_width_m = _footprint_half_width(sc)
        self.last_fit: BeamFit | None = None  # the beam model's last fit (diagnostics)

    # ------------------------------------------------------------------ scans
    def vortex_scan(
        self, t_s: float, xy: np.ndarray, bearings, tracks, in_flight: bool = True
    ) -> np.ndarray:
        """One H-ADCP period at ``t_s`` from ``xy`` over ``bearings`` [rad] -> (m, 4) scan.

        One bearing in flight (the heading); the pre-departure sweep passes all of them and a
        vortex seen on several bearings is measured once (its first bearing).
        """
        return drain(self.vortex_scan_steps(t_s, xy, bearings, tracks))

    def vortex_scan_steps(
        self, t_s: float, xy: np.ndarray, bearings, tracks
    ) -> Generator[None, None, np.ndarray]:
        """:meth:`vortex_scan` resumable: pauses (yields None) after each
        ``BEARINGS_PER_SLICE`` bearings of a sweep (a pre-departure sweep of 36 bearings is
        some 4 ms of work) and returns the same scan, to the bit (a pause changes no draw)."""
        w = self.world
        bearings = [float(b) for b in np.atleast_1d(bearings)]
        if self.model == "beams":
            scan = yield from self._beam_scan(t_s, xy, bearings, tracks)
        else:
            truth = w.vortex_states(t_s)
            if len(bearings) == 1:
                scan = np.asarray(self.hadcp.measure(xy, bearings[0], truth), float)
            else:
                rows: dict[int, np.ndarray] = {}
                for i, b in enumerate(bearings, 1):
                    z, src = self.hadcp.measure(xy, b, truth, return_sources=True)
                    for zi, si in zip(z, src, strict=True):
                        rows.setdefault(int(si), zi)
                    if i % BEARINGS_PER_SLICE == 0:
                        yield
                scan = np.array(list(rows.values())).reshape(-1, 4)
            if self.estimate_mean_flow:
                pts = np.concatenate(
                    [self.hadcp.beam_geometry(xy, b)[0].reshape(-1, 2) for b in bearings]
                )
                z, R = self.hadcp.measure_mean_flow(pts, w.background.velocity(pts, t_s), self.rng)
                z = z - self.prior.velocity(pts, t_s).mean(axis=0)
                self.mean_flow.update(t_s, z, R)
        reach = float(self.hadcp.settings.range_m)
        for i, b in enumerate(bearings, 1):
            self.coverage.mark_beam(xy, b, reach, self.footprint_half_width_m)
            if i % BEARINGS_PER_SLICE == 0 and i < len(bearings):
                yield
        return scan

    def _beam_scan(self, t_s, xy, bearings, tracks) -> Generator[None, None, np.ndarray]:
        from planner.tracking.beam_estimator import BeamData, fit_beams

        pts, dirs, vals = [], [], []
        for i, b in enumerate(bearings, 1):
            p, d, v = self.hadcp.ping(xy, b, self.world.current, t_s, self.rng)
            pts.append(p.reshape(-1, 2))
            dirs.append(np.repeat(d, p.shape[1], axis=0))
            vals.append(v.reshape(-1))
            if i % BEARINGS_PER_SLICE == 0:
                yield
        s = self.hadcp.settings
        pts_a = np.concatenate(pts)
        data = BeamData(
            pts_a,
            np.concatenate(dirs),
            np.concatenate(vals)
            - np.einsum("nj,nj->n", self.prior.velocity(pts_a, t_s), np.concatenate(dirs)),
            noise_std_mps=max(float(s.cell_noise_mps), 1e-6),
            common_std_mps=float(s.nav_velocity_sigma_mps),
        )
        # The tracker's vortices predicted to now start the fit (new ones are searched for).
        start = predict_tracks(tracks, t_s)[0][:, [0, 1, 4, 5]] if tracks else np.zeros((0, 4))
        mf, _ = self.mean_flow.predicted(t_s)
        fit = fit_beams(
            data,
            start,
            background_start=mf[:2] if self.estimate_mean_flow else None,
            fit_background=self.estimate_mean_flow,
            influence_factor=float(s.influence_factor),
        )
        self.last_fit = fit
        if self.estimate_mean_flow and fit.background is not None:
            assert fit.background_cov is not None, "a fitted background comes with its covariance"
            self.mean_flow.update(t_s, fit.background, fit.background_cov)
        self._last_covs = fit.vortex_covs
        return fit.vortices

    @property
    def last_measurement_covs(self) -> np.ndarray | None:
        """Covariances (m, 4, 4) of the last beam scan's rows (None for the parameter model)."""
        return getattr(self, "_last_covs", None) if self.model == "beams" else None

    # ------------------------------------------------------------------ forecast
    def forecast_background(self, t0_s: float, frozen: bool = False) -> CurrentField:
        """The non-vortex part of the forecast from ``t0_s``: prior + mean flow (+ trend)."""
        parts: list[CurrentField] = []
        if not isinstance(self.prior, ZeroCurrent):
            parts.append(_FrozenField(self.prior, t0_s) if frozen else self.prior)
        if self.estimate_mean_flow:
            mf = self.mean_flow.forecast_field(t0_s, with_trend=not frozen)
            if any(mf.velocity_mps) or any(mf.rate_mps2):
                parts.append(mf)
        if not parts:
            return ZeroCurrent()
        return parts[0] if len(parts) == 1 else SumCurrent(tuple(parts))


def _footprint_half_width(sc) -> float:
    """Half-width of the water one H-ADCP beam covers: influence_factor × the smallest vortex
    radius the scenario expects (a vortex centred farther from the beam is not sensed)."""
    cur = sc.current
    if cur.get("vortices", None):
        delta = min(float(v.delta) for v in cur.vortices)
    else:
        delta = float(cur.random.delta_range[0])
    return float(sc.sensors.hadcp.influence_factor) * delta
