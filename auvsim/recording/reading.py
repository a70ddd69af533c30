"""Reading a saved recording back: rows of an entity, the executed trajectory, entity paths.

Two ways in, both over the ``.rrd`` file only (no viewer):

* :func:`read_entity_rows`, :func:`read_trajectory` and :func:`entity_paths` read the
  file's chunks with ``rerun.chunk.RrdReader`` (Arrow record batches);
* :func:`query_dataframe` and :func:`read_trajectory_dataframe` use Rerun's dataframe API
  (DataFusion, from the ``rerun-sdk[catalog]`` dependency), as a user's notebook would.

Positions come back as they were logged: ENU world metres (float32 in the file), times in
seconds of the ``sim_time`` timeline (exact to the nanosecond). Rerun is imported inside
each function, so importing this module stays cheap.
"""

from __future__ import annotations

import numpy as np

from auvsim.recording.entities import ENTITY_PATHS, TIMELINE


def read_entity_rows(path, entity: str, component: str) -> tuple[np.ndarray, list]:
    """Rows of one component of one entity in a saved recording, sorted by ``sim_time``.

    Returns ``(t_s (n,), values)`` where ``values[k]`` is the Python value of row k (e.g. a
    list of [x, y] for ``Points2D:positions``). Static rows have time NaN. Rows where the
    component is null (e.g. cleared) are skipped.
    """
    from rerun.chunk import RrdReader

    want = "/" + entity.lstrip("/")
    times: list[np.ndarray] = []
    values: list = []
    for chunk in RrdReader(str(path)).stream().filter(content=want):
        if chunk.entity_path != want:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        col = batch.column(component)
        if TIMELINE in batch.schema.names:
            t = batch.column(TIMELINE).cast("int64").to_numpy(zero_copy_only=False) * 1e-9
        else:
            t = np.full(batch.num_rows, np.nan)
        keep = ~np.asarray(col.is_null().to_numpy(zero_copy_only=False), bool)
        times.append(np.asarray(t, float)[keep])
        values.extend(v for v, k in zip(col.to_pylist(), keep, strict=True) if k)
    if not times:
        return np.zeros(0), []
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], [values[k] for k in order]


def read_trajectory(path) -> np.ndarray:
    """The executed trajectory of a saved recording -> (n, 3) [t_s, x, y] sorted by time.

    Positions are float32 in the file (Rerun's Vec2D), times exact to the nanosecond.
    """
    t, rows = read_entity_rows(path, ENTITY_PATHS["trajectory"], "Points2D:positions")
    if not rows:
        return np.zeros((0, 3))
    xy = np.array([r[-1] for r in rows], dtype=float)  # one point per row
    return np.column_stack((t, xy))


def query_dataframe(path, entity: str, index: str = "sim_time"):
    """Rerun's dataframe API on a saved recording: one entity's rows on a timeline.

    Serves the ``.rrd`` from a local in-process Rerun server (``rerun.server.Server``, no
    network beyond loopback) and reads it through the catalog dataset reader; needs
    ``rerun-sdk[catalog]`` (DataFusion). Returns a ``pyarrow.Table`` with the index column
    and one column per component, e.g. ``/vehicle/trajectory:Points2D:positions``.
    """
    import rerun as rr

    entity = "/" + entity.strip("/")
    with rr.server.Server(datasets={"recording": [str(path)]}) as server:
        dataset = server.client().get_dataset("recording")
        return dataset.filter_contents([entity]).reader(index=index).to_arrow_table()


def read_trajectory_dataframe(path) -> np.ndarray:
    """:func:`read_trajectory` through Rerun's dataframe API (:func:`query_dataframe`)."""
    entity = ENTITY_PATHS["trajectory"]
    table = query_dataframe(path, entity)
    col = f"/{entity.strip('/')}:Points2D:positions"
    t = table.column("sim_time").cast("int64").to_numpy() * 1e-9
    pts = table.column(col).to_pylist()
    keep = [i for i, p in enumerate(pts) if p]
    xy = np.array([pts[i][-1] for i in keep], dtype=float).reshape(-1, 2)
    out = np.column_stack((t[keep], xy))
    return out[np.argsort(out[:, 0], kind="stable")]


def entity_paths(path) -> set[str]:
    """Entity paths (without the leading ``/``, recording properties excluded) in a recording."""
    from rerun.chunk import RrdReader

    names = RrdReader(str(path)).store().schema().entity_paths()
    return {p.lstrip("/") for p in names if not p.startswith("/__")}
