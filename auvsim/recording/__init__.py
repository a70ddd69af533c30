"""Rerun recording of a mission (issue 6 item 3): what a person watches after a run.

:class:`MissionRecorder` writes one ``recording.rrd`` per mission on a ``sim_time``
timeline (a *duration* timeline in seconds of simulated mission time, not wall time), with
a default blueprint that puts the map (a 2-D view in world metres) beside the time series
and the event log. It owns a dedicated :class:`rerun.RecordingStream` (never the global
one), so several missions in one process (experiments, tests) never mix their data.

The package, one job per module. None imports Rerun at import time: it is imported where
it is used (a recorder switched on, a blueprint built, a file read), so a mission without
recording never pays for it (``tests/test_import_cost.py``).

- :mod:`~auvsim.recording.entities`: the timeline and every entity path, with the layout
  of what is logged where and the north-up mirror;
- :mod:`~auvsim.recording.recorder`: :class:`MissionRecorder`, the one writer;
- :mod:`~auvsim.recording.process`: :class:`RecorderProcess`, the same writer in a child
  process (what a mission uses on a machine with a second core: :func:`open_recorder`);
- :mod:`~auvsim.recording.stream`: opening its stream (file sink, live viewer);
- :mod:`~auvsim.recording.scene`: the static scene (chart image, coastline, start, goal);
- :mod:`~auvsim.recording.arrows`: current fields as arrows (one scale, origins once);
- :mod:`~auvsim.recording.columns`: rows batched and sent as columns;
- :mod:`~auvsim.recording.shapes`: covariance ellipses, grids, coastlines (NumPy only);
- :mod:`~auvsim.recording.names`: track names after the true objects they follow;
- :mod:`~auvsim.recording.style`: colours, the default blueprint, the playback speed;
- :mod:`~auvsim.recording.reading`: reading a saved recording back.

The names below are the package's interface: import them from ``auvsim.recording``.
"""

from auvsim.recording.entities import ENTITY_PATHS, TIMELINE, Bounds, plan_indices
from auvsim.recording.names import TruthNames
from auvsim.recording.process import RecorderProcess, open_recorder
from auvsim.recording.reading import (
    entity_paths,
    query_dataframe,
    read_entity_rows,
    read_trajectory,
    read_trajectory_dataframe,
)
from auvsim.recording.recorder import MissionRecorder
from auvsim.recording.shapes import covariance_ellipses
from auvsim.recording.style import PLAYBACK_TARGET_S, playback_speed

__all__ = [
    "ENTITY_PATHS",
    "PLAYBACK_TARGET_S",
    "TIMELINE",
    "Bounds",
    "MissionRecorder",
    "RecorderProcess",
    "TruthNames",
    "covariance_ellipses",
    "entity_paths",
    "open_recorder",
    "plan_indices",
    "playback_speed",
    "query_dataframe",
    "read_entity_rows",
    "read_trajectory",
    "read_trajectory_dataframe",
]
