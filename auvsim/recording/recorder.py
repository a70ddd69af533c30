"""The recorder: :class:`MissionRecorder` writes one mission to a Rerun stream.

It owns the stream (file sink, and a live viewer when one listens), the simulated-time
cursor, and the order in which things are sent; how each thing is drawn comes from its
neighbours: the stream's sinks (:mod:`~auvsim.recording.stream`), entity paths
(:mod:`~auvsim.recording.entities`), colours and the layout (:mod:`~auvsim.recording.style`),
the static scene (:mod:`~auvsim.recording.scene`), shapes (:mod:`~auvsim.recording.shapes`),
current arrows (:mod:`~auvsim.recording.arrows`), track names
(:mod:`~auvsim.recording.names`) and the batches sent as columns
(:mod:`~auvsim.recording.columns`).

Rerun is imported only when a recorder is switched on, so a mission without recording
(the experiments) never pays its import.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np

from auvsim.recording.arrows import CurrentArrows
from auvsim.recording.columns import VehicleRows, WorldRows
from auvsim.recording.entities import FORECAST_KEYS, TIMELINE, Bounds, path_for
from auvsim.recording.names import TruthNames, vortex_estimate_names
from auvsim.recording.scene import log_scene
from auvsim.recording.shapes import covariance_ellipses, vortex_field_states
from auvsim.recording.stream import open_stream
from auvsim.recording.style import (
    ESTIMATE_RGB,
    FORECAST_CURRENT_RGB,
    FORECAST_RGB,
    NO_FLY_RGB,
    PLAN_PALETTE,
    TRUTH_CURRENT_RGB,
    TRUTH_RGB,
    blueprint,
    playback_speed,
)

#: The levels Rerun's text log knows.
_LEVELS = {"TRACE", "DEBUG", "INFO", "WARN", "ERROR", "CRITICAL"}


def _as_rows(a: np.ndarray, cols: int, what: str) -> np.ndarray:
    """``a`` as an (n, cols) float array (empty input -> (0, cols)); else a ValueError."""
    arr = np.asarray(a, float)
    if arr.size == 0:
        return np.zeros((0, cols))
    if arr.ndim != 2 or arr.shape[1] != cols:
        raise ValueError(f"{what} must have shape (n, {cols}); got {arr.shape}")
    return arr


class MissionRecorder:
    """Rerun recording of one mission (the entity layout: :mod:`auvsim.recording.entities`).

    Args:
        path: the ``.rrd`` file to write, or ``None`` for no file.
        recording_name: human-readable name of the recording shown by the viewer
            (the application id is always ``"auvsim"``, so every mission shares one
            blueprint family).
        spawn_viewer: also stream live to a Rerun viewer: one already listening, or one
            started now (:func:`auvsim.recording.viewer.open_live_viewer`). If none can show, one
            line
            on stderr says why and the file is still written.
        vehicle_flush_rows: vehicle rows buffered before they are sent (default 1000 =
            100 s at 10 Hz to a file, 50 when a viewer watches live); see :meth:`log_vehicle`.

    With ``path=None`` and ``spawn_viewer=False`` recording is off: no stream is created
    and every method returns at once (experiments use this).
    """

    def __init__(
        self,
        path: pathlib.Path | None,
        *,
        recording_name: str = "auvsim",
        spawn_viewer: bool = False,
        vehicle_flush_rows: int | None = None,
    ) -> None:
        self.path = None if path is None else pathlib.Path(path)
        self.enabled = self.path is not None or spawn_viewer
        #: True while a live viewer takes the stream; the reason when it cannot (one line).
        self.live = False
        self.viewer_message = ""
        self._rec = None
        self._closed = False
        self._arrows = CurrentArrows()  # one display scale for every current of the mission
        self._pose_len_m = 10.0
        self._forecast_times: dict[int, np.ndarray] = {}
        self._obstacle_names = TruthNames("obstacle")
        self._cpu_per_plan: list[float] = []
        self._expected_arrival: dict[int, float] = {}  # per plan, from log_plan [s]
        self._bounds: Bounds | None = None
        self._t_first, self._t_last = np.inf, -np.inf  # logged sim-time span [s]
        self._vehicle_first, self._vehicle_last = np.inf, -np.inf  # the vehicle's rows [s]
        # Vehicle and world rows wait here and go out as one chunk per entity (see columns).
        if vehicle_flush_rows is None:
            vehicle_flush_rows = 50 if spawn_viewer else 1000
        if vehicle_flush_rows < 1:
            raise ValueError(f"vehicle_flush_rows must be >= 1; got {vehicle_flush_rows}")
        self._flush_rows = int(vehicle_flush_rows)
        self._vehicle_rows = VehicleRows()
        self._world_rows = WorldRows()
        if not self.enabled:
            return
        import rerun as rr

        self._rr = rr
        self._rec, self.live, self.viewer_message = open_stream(
            rr, self.path, recording_name, spawn_viewer
        )
        if self._rec is None:
            self.enabled = False

    # ------------------------------------------------------------------ helpers
    def _span(self, t_s: float) -> float:
        """``t_s`` as a float, checked finite, and counted in the logged sim-time span."""
        t = float(t_s)
        if not np.isfinite(t):
            raise ValueError(f"recording time t_s must be finite; got {t_s}")
        self._t_first, self._t_last = min(self._t_first, t), max(self._t_last, t)
        return t

    def _at(self, t_s: float) -> None:
        """Move the stream's time cursor to ``t_s``: the next ``log`` calls are at that time."""
        assert self._rec is not None, "_at is called only while the stream is open"
        self._rec.set_time(TIMELINE, duration=self._span(t_s))

    def _queue(self, key: str, t_s: float, archetype, **components) -> None:
        """One row of ``archetype`` for entity ``key`` at ``t_s``, sent later in a column
        (:class:`~auvsim.recording.columns.WorldRows` says why and how)."""
        self._world_rows.add(key, self._span(t_s), archetype, **components)

    def _queue_estimates(self, key, cov_key, t_s, means, covs, radius, names) -> None:
        """Estimated centres as points of ``radius`` (negative: UI points) labelled ``names``
        at ``key``, and their 2-sigma ellipses at ``cov_key``, in the estimate colour; shared
        by the vortex estimates and the obstacle tracks."""
        rr = self._rr
        self._queue(
            key, t_s, rr.Points2D, positions=means, colors=ESTIMATE_RGB, radii=radius,
            labels=names,
        )  # fmt: skip
        self._queue(
            cov_key, t_s, rr.LineStrips2D, strips=list(covariance_ellipses(means, covs)),
            colors=ESTIMATE_RGB,
        )  # fmt: skip

    # ------------------------------------------------------------------ static scene
    def log_setup(self, chart, start_xy, goal_xy) -> None:
        """Chart (image + coastline), region outline, start and goal (see
        :mod:`auvsim.recording.scene`); a live viewer gets the default blueprint now."""
        if self._rec is None:
            return
        self._arrows.chart = chart  # no current arrows on land
        (x0, y0), (x1, y1) = chart.bounds
        # The pose arrow is 3 % of the region's diagonal: visible at any zoom that shows it all.
        self._pose_len_m = 0.03 * float(np.hypot(x1 - x0, y1 - y0))
        log_scene(self._rec, self._rr, chart, start_xy, goal_xy)
        self._bounds = chart.bounds
        if self.live:  # a live viewer needs its layout now; a file gets it at close()
            self._rec.send_blueprint(
                self.blueprint(chart.bounds), make_active=True, make_default=True
            )

    def blueprint(self, bounds: Bounds | None = None, speed: float = 1.0):
        """The default layout (:func:`auvsim.recording.style.blueprint`)."""
        return blueprint(bounds, speed)

    # ------------------------------------------------------------------ environment
    def log_current(
        self,
        t_s: float,
        field,
        bounds: Bounds,
        entity: str = "world/current/truth",
        grid_n: int = 15,
    ) -> None:
        """A current field (any ``CurrentField``) at ``t_s`` as arrows on a grid.

        ``bounds`` is ``((xmin, ymin), (xmax, ymax))`` [m] as :attr:`Chart.bounds`. Arrow
        length = speed × a display scale fixed at the first call (not metres).
        """
        if self._rec is None:
            return
        pts, vec = self._arrows.sample(field, bounds, t_s, grid_n)
        self._at(t_s)
        self._arrows.log(self._rec, self._rr, entity, pts, vec, TRUTH_CURRENT_RGB)

    def log_forecast(
        self,
        plan_index: int,
        forecast,
        bounds: Bounds,
        grid_n: int = 12,
        max_maps: int | None = None,
        vortex_tracks=None,
        obstacle_tracks=None,
        truth_obstacle_xy=None,
    ) -> None:
        """The forecast maps of plan ``plan_index`` (all, or the first ``max_maps``), each at
        its map time, so playing the timeline animates what the planner expects.

        Map ``j`` is logged at ``t_j = start_time_s + j T_s`` (Section 3.3):

        * ``plan/{i}/forecast/current``: arrows of the predicted current at ``t_j``;
        * ``plan/{i}/forecast/no_fly``: the no-fly disks of map ``j`` (Eq. 8 radii);
        * ``plan/{i}/forecast/vortices`` and ``.../obstacles``: the predicted vortex centres
          (from the forecast's current field) and obstacle centres, and under
          ``.../vortex_cov`` and ``.../obstacle_cov`` their 2-sigma ellipses. The
          covariances come from the tracks at plan time (``vortex_tracks``,
          ``obstacle_tracks``: :class:`planner.tracking.tracks.Track` lists in the forecast's
          order):
          predicted to ``t_j`` for a Kalman forecast (Eq. 20-24: the circles grow), held at
          their plan-time value for the static snapshot (SCP/SEP freeze the environment);
          none for the oracle. ``truth_obstacle_xy`` (K, 2), the true obstacle centres at
          plan time, lets the tracks be named after the obstacles they follow
          (:class:`TruthNames`) from the first plan on.

        Without ``max_maps``, maps after the plan's expected arrival (known when
        :meth:`log_plan` came first) are left out. A forecast without any vortex has a zero
        current, which draws no arrows; a note on the map and a line in the event log say so.
        Forecasts of other plans are cleared from ``start_time_s`` on (at that time and at each
        of their own later map times, so only the newest forecast is ever shown).
        """
        if self._rec is None:
            return
        from planner.forecast.providers import predict_tracks

        rr = self._rr
        rec = self._rec
        n = int(forecast.n_maps if max_maps is None else min(forecast.n_maps, max_maps))
        t0 = float(forecast.start_time_s)
        arrival = self._expected_arrival.get(int(plan_index))
        if max_maps is None and arrival is not None and np.isfinite(arrival):
            # Maps after the plan's expected arrival show nothing the vehicle meets, and
            # would stretch the timeline far past the mission's end.
            n = min(n, int(np.floor(max(arrival - t0, 0.0) / float(forecast.interval_s))) + 1)
        times = t0 + np.arange(n) * float(forecast.interval_s)
        for k, old_times in list(self._forecast_times.items()):
            if k == plan_index:
                continue
            for t in np.concatenate(([t0], old_times[old_times > t0])):
                self._at(t)
                # Flat clears on each forecast entity (recursive clears are deprecated).
                for key in FORECAST_KEYS:
                    rec.log(path_for(key, k), rr.Clear(recursive=False))
            del self._forecast_times[k]
            self._arrows.forget(path_for("forecast_current", k))
        self._forecast_times[plan_index] = times
        cur = path_for("forecast_current", plan_index)
        nf = path_for("forecast_no_fly", plan_index)
        kind = str(getattr(forecast, "kind", ""))
        grows = kind.startswith("kalman")
        frozen = kind.startswith("static")
        vt = list(vortex_tracks or [])
        ot = list(obstacle_tracks or [])
        ids = [tr.id for tr in ot]
        if ot and truth_obstacle_xy is not None:
            x_now, p_now = predict_tracks(ot, t0)
            self._obstacle_names.names(ids, x_now[:, :2], p_now[:, :2, :2], truth_obstacle_xy)
        n_vortex = vortex_field_states(forecast.current, t0).shape[0]
        if n_vortex == 0:
            note = f"plan {plan_index}: the forecast knows no vortex, its current is zero"
            self._at(t0)
            rec.log(path_for("events"), rr.TextLog(note, level="INFO"))
            (x0, y0), (x1, y1) = bounds
            # Labels are centred on their point: top centre, a little inside the region.
            at = (0.5 * (x0 + x1), y1 - 0.03 * (y1 - y0))
            rec.log(
                path_for("forecast_note", plan_index),
                rr.Points2D([at], radii=0.5, colors=FORECAST_RGB, labels=[note]),
            )
        for j, t in enumerate(times):
            pts, vec = self._arrows.sample(forecast.current, bounds, t, grid_n)
            self._at(t)
            self._arrows.log(rec, rr, cur, pts, vec, FORECAST_CURRENT_RGB)
            r = forecast.no_fly_radius[j]
            rec.log(
                nf,
                rr.Ellipses2D(
                    centers=forecast.obstacle_xy[j],
                    half_sizes=np.column_stack((r, r)),
                    colors=NO_FLY_RGB,
                ),
            )
            t_cov = t if grows else t0
            centres = vortex_field_states(forecast.current, t)[:, :2]
            rec.log(
                path_for("forecast_vortices", plan_index),
                rr.Points2D(
                    centres, colors=FORECAST_RGB, radii=-3.0,
                    labels=[f"forecast vortex {v}" for v in range(len(centres))],
                ),
            )  # fmt: skip
            if (grows or frozen) and len(vt) == len(centres) and len(vt):
                _, P = predict_tracks(vt, t_cov)
                rec.log(
                    path_for("forecast_vortex_cov", plan_index),
                    rr.LineStrips2D(
                        covariance_ellipses(centres, P[:, :2, :2]), colors=FORECAST_RGB
                    ),
                )
            oxy = np.asarray(forecast.obstacle_xy[j], float).reshape(-1, 2)
            cov = None
            if (grows or frozen) and len(ot) == len(oxy) and len(ot):
                cov = predict_tracks(ot, t_cov)[1][:, :2, :2]
            names = (
                self._obstacle_names.names(ids, oxy, cov, np.zeros((0, 2)))
                if cov is not None
                else [f"forecast obstacle {k}" for k in range(len(oxy))]
            )
            rec.log(
                path_for("forecast_obstacles", plan_index),
                rr.Points2D(oxy, colors=FORECAST_RGB, radii=-3.0, labels=names),
            )
            if cov is not None:
                rec.log(
                    path_for("forecast_obstacle_cov", plan_index),
                    rr.LineStrips2D(covariance_ellipses(oxy, cov), colors=FORECAST_RGB),
                )

    def log_vortices(self, t_s: float, truth_states, est_means, est_covs) -> None:
        """True vortex centres and estimates with their 2-sigma ellipses.

        Args:
            truth_states: (V, 6) rows of ``planner.currents.fields.VORTEX_STATE``.
            est_means: (M, 2) estimated centres [m]; est_covs: (M, 2, 2) their covariance [m²].
        """
        if self._rec is None:
            return
        rr = self._rr
        truth = _as_rows(truth_states, 6, "truth_states")
        means = _as_rows(est_means, 2, "est_means")
        covs = np.asarray(est_covs, float).reshape(-1, 2, 2)
        # Numbered as the terminal's summary numbers them ("vortex 2"); an estimate carries
        # the number of the true vortex inside its 99 % gate, if any.
        self._queue(
            "vortices_truth",
            t_s,
            rr.Points2D,
            positions=truth[:, :2],
            colors=TRUTH_RGB,
            radii=-4.0,
            labels=[f"vortex {i} Γ={g:.3g}" for i, g in enumerate(truth[:, 4])],
        )
        names = vortex_estimate_names(means, covs, truth[:, :2])
        self._queue_estimates(
            "vortices_estimate", "vortices_estimate_cov", t_s, means, covs, -4.0, names
        )

    def log_obstacles(
        self,
        t_s: float,
        truth_states,
        radii,
        track_ids,
        track_means,
        track_covs,
        no_fly_centres,
        no_fly_radii,
    ) -> None:
        """True obstacle disks (K, 4 rows x, y, vx, vy; radii (K,)), tracks (M,) with 2-sigma
        ellipses, and the no-fly circles (J, 2), (J,) in force."""
        if self._rec is None:
            return
        rr = self._rr
        truth = _as_rows(truth_states, 4, "truth_states")
        r = np.asarray(radii, float).reshape(-1)
        means = _as_rows(track_means, 2, "track_means")
        ids = np.asarray(track_ids).reshape(-1)
        nfc = _as_rows(no_fly_centres, 2, "no_fly_centres")
        nfr = np.asarray(no_fly_radii, float).reshape(-1)
        if (
            r.shape[0] != truth.shape[0]
            or ids.shape[0] != means.shape[0]
            or nfr.shape[0] != nfc.shape[0]
        ):
            raise ValueError(
                f"log_obstacles: sizes disagree: truth {truth.shape} vs radii {r.shape}, "
                f"track_ids {ids.shape} vs track_means {means.shape}, "
                f"no_fly_centres {nfc.shape} vs radii {nfr.shape}"
            )
        self._queue(
            "obstacles_truth", t_s, rr.Ellipses2D, centers=truth[:, :2],
            half_sizes=np.column_stack((r, r)), colors=TRUTH_RGB,
        )  # fmt: skip
        names = self._obstacle_names.names(ids, means, track_covs, truth[:, :2])
        self._queue_estimates(
            "obstacles_tracks", "obstacles_track_cov", t_s, means, track_covs, -3.0, names
        )
        self._queue(
            "obstacles_no_fly", t_s, rr.Ellipses2D, centers=nfc,
            half_sizes=np.column_stack((nfr, nfr)), colors=NO_FLY_RGB,
        )  # fmt: skip

    # ------------------------------------------------------------------ plans and vehicle
    def log_plan(
        self, t_s: float, plan_index: int, path, trigger: str, expected_time_s: float
    ) -> None:
        """Plan ``plan_index`` (an (n, 2) polyline [m]) at ``plan/{i}/path``, plus an event and
        its expected time as the scalar ``metrics/plan_expected_time_s``."""
        if self._rec is None:
            return
        rr = self._rr
        # An infeasible plan may come without a path: log an empty strip (the event says so).
        p = np.zeros((0, 2)) if path is None else _as_rows(path, 2, "path")
        self._expected_arrival[int(plan_index)] = float(t_s) + float(expected_time_s)
        colour = PLAN_PALETTE[int(plan_index) % len(PLAN_PALETTE)]
        self._at(t_s)
        self._rec.log(
            path_for("plan_path", plan_index),
            rr.LineStrips2D([p], colors=colour, labels=[f"plan {plan_index} ({trigger})"]),
        )
        self._rec.log(path_for("plan_expected_time"), rr.Scalars(float(expected_time_s)))
        self._rec.log(
            path_for("events"),
            rr.TextLog(
                f"plan {plan_index}: trigger {trigger}, expected time "
                f"{expected_time_s:.1f} s, {len(p)} points",
                level="INFO",
            ),
        )

    def log_vehicle(self, t_s, xy, psi, speed_mps, cross_track_m, energy_j) -> None:
        """A chunk of executed trajectory rows: times (n,) [s], positions (n, 2) [m], yaw (n,)
        [rad, CCW from east], speed (n,) [m/s], cross-track error (n,) [m], energy (n,) [J].

        Rows are buffered and sent with ``send_columns`` once ``vehicle_flush_rows`` rows
        have gathered (and at :meth:`close`): one Arrow chunk per entity per flush instead
        of one per call, because each chunk costs about 1 kB of schema in the file. The
        pose arrow is the last row of each call (one pose per call).
        """
        if self._rec is None:
            return
        t = np.asarray(t_s, float).reshape(-1)
        n = t.shape[0]
        p = np.asarray(xy, float).reshape(-1, 2)
        yaw = np.asarray(psi, float).reshape(-1)
        speed, cross, energy = cols = [
            np.asarray(c, float).reshape(-1) for c in (speed_mps, cross_track_m, energy_j)
        ]
        if p.shape[0] != n or yaw.shape[0] != n or any(c.shape[0] != n for c in cols):
            raise ValueError(
                f"log_vehicle: every column needs {n} rows (len(t_s)); got xy {p.shape}, psi "
                f"{yaw.shape}, speed/cross-track/energy {[c.shape for c in cols]}"
            )
        if n == 0:
            return
        if not np.all(np.isfinite(t)):
            raise ValueError("log_vehicle: t_s must be finite")
        heading = self._pose_len_m * np.array([np.cos(yaw[-1]), np.sin(yaw[-1])])
        self._vehicle_rows.add(t, p, speed, cross, energy, heading)
        if self._vehicle_rows.count >= self._flush_rows:
            self._send_waiting_rows()

    def _send_waiting_rows(self) -> None:
        """Send the waiting world rows, then the waiting vehicle rows."""
        if self._world_rows.count:
            self._world_rows.send(self._rec, self._rr)
        sent = self._vehicle_rows.send(self._rec, self._rr)
        if sent is not None:
            self._vehicle_first = min(self._vehicle_first, sent[0])
            self._vehicle_last = max(self._vehicle_last, sent[1])

    def log_planning_time(self, t_s: float, cpu_s: float) -> None:
        """CPU time of one (re-)plan [s]: the scalar ``metrics/planning_cpu_s`` at ``t_s``, the
        bar chart ``metrics/planning_cpu_per_plan_s`` of every plan so far, and an event."""
        if self._rec is None:
            return
        rr = self._rr
        self._at(t_s)
        self._rec.log(path_for("planning_cpu"), rr.Scalars(float(cpu_s)))
        # The readable form: one bar per plan so far (plan index on the x axis), and a line.
        self._cpu_per_plan.append(float(cpu_s))
        self._rec.log(
            path_for("planning_cpu_bars"),
            rr.BarChart(np.array(self._cpu_per_plan), color=PLAN_PALETTE[0]),
        )
        self._rec.log(
            path_for("events"),
            rr.TextLog(
                f"plan {len(self._cpu_per_plan) - 1}: planning CPU {cpu_s:.3f} s", level="INFO"
            ),
        )

    def log_event(self, t_s: float, text: str, level: str = "INFO") -> None:
        """A line in the ``events`` text log (level: TRACE, DEBUG, INFO, WARN, ERROR, CRITICAL)."""
        if self._rec is None:
            return
        lvl = str(level).upper()
        if lvl not in _LEVELS:
            raise ValueError(f"log_event level must be one of {sorted(_LEVELS)}; got {level!r}")
        self._at(t_s)
        self._rec.log(path_for("events"), self._rr.TextLog(str(text), level=lvl))

    def close(self) -> None:
        """Flush and finalise the file (footer written); idempotent; later calls are no-ops."""
        if self._rec is None or self._closed:
            return
        self._closed = True
        self._send_waiting_rows()
        if not self.live:  # now the span is known: a playback speed for about a minute
            # The mission is the vehicle's rows; forecast maps reach past the arrival.
            span = self._vehicle_last - self._vehicle_first
            if not np.isfinite(span):
                span = self._t_last - self._t_first
            self._rec.send_blueprint(
                self.blueprint(self._bounds, speed=playback_speed(span)),
                make_active=True,
                make_default=True,
            )
        try:
            self._rec.flush()
        except RuntimeError as exc:  # only the live stream can fail: the file sink has its rows
            if not self.live:
                raise
            print(
                f"viewer: the live stream failed ({str(exc).splitlines()[0]}); "
                f"the recording file is complete",
                file=sys.stderr,
                flush=True,
            )
        self._rec.disconnect()
        self._rec = None

    def __enter__(self) -> MissionRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
