"""Rerun recording of a mission: the package's interface (the recorder is in ``recorder``)."""

from auvsim.recording.recorder import (
    ENTITY_PATHS,
    PLAYBACK_TARGET_S,
    TIMELINE,
    Bounds,
    MissionRecorder,
    TruthNames,
    covariance_ellipses,
    entity_paths,
    plan_indices,
    playback_speed,
    query_dataframe,
    read_entity_rows,
    read_trajectory,
    read_trajectory_dataframe,
)

__all__ = [
    "ENTITY_PATHS",
    "PLAYBACK_TARGET_S",
    "TIMELINE",
    "Bounds",
    "MissionRecorder",
    "TruthNames",
    "covariance_ellipses",
    "entity_paths",
    "plan_indices",
    "playback_speed",
    "query_dataframe",
    "read_entity_rows",
    "read_trajectory",
    "read_trajectory_dataframe",
]
